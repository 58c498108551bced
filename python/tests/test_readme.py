"""The README's Python examples run as written (the tour of the API and the Dask
LocalCluster sweep, checked here for their values; python/readme-blocks.py runs every block
as a script after the README's own install line)."""

import pathlib
import re

README = pathlib.Path(__file__).resolve().parents[2] / "README.md"


def blocks():
    text = README.read_text(encoding="utf-8")
    section = text[text.index("## From Python"):]
    section = section[: section.index("\n## ", 1)]
    return re.findall(r"```python\n(.*?)```", section, re.S)


def test_readme_api_tour_runs(tmp_path, monkeypatch):
    # the tour writes a sweep directory (out="b1"): in a scratch directory, not the checkout
    monkeypatch.chdir(tmp_path)
    ns = {}
    exec(compile(blocks()[0], "README.md (Python tour)", "exec"), ns)
    assert ns["r"].metrics["seed"] == 3
    assert ns["rows"].nrows == 10 * 2 * 10
    # set changed s in place; replace gave a copy and left s as it was
    assert ns["s"].get("controller.beta2") == 0.2
    assert ns["s"].get("sensor.noise_std") != 5e-6 and ns["quiet"].get("sensor.noise_std") == 5e-6
    assert (tmp_path / "smcbench-out" / "b1" / "results.csv").is_file()


def test_readme_dask_example_runs_and_equals_a_local_sweep(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    # as a script: the block's `if __name__ == "__main__":` guard runs, and it closes its client
    ns = {"__name__": "__main__"}
    code = next(b for b in blocks() if "LocalCluster" in b)
    exec(compile(code, "README.md (Dask)", "exec"), ns)
    import smcbench

    local = smcbench.sweep(smcbench.Scenario.default(), {"controller.beta1": (0.5, 0.95, 40)}, seeds=20)
    rows = ns["rows"]
    assert rows.nrows == local.nrows == 800
    for k in ("cell", "seed", "energy"):
        assert (rows[k].tobytes() == local[k].tobytes()), k
    assert ns["client"].status == "closed"
