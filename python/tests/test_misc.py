import os
import pickle
import pathlib
import subprocess
import sys

import pytest

import smcbench

HERE = pathlib.Path(__file__).resolve().parent


def test_design_equals_cli_design_json(cli_json):
    assert smcbench.design(d_over_u=0.381, beta1=0.85) == cli_json(
        "design", "--json", "--ratio", 0.381, "--beta1", 0.85
    )
    assert smcbench.design() == cli_json("design", "--json")
    s = smcbench.Scenario.default().replace({"controller.beta2": 0.2})
    assert smcbench.design(scenario=s) == cli_json("design", "--json", "--set", "controller.beta2=0.2")


def test_chatter_equals_cli_chatter_json(cli_json):
    assert smcbench.chatter(0.85, 0.3, 0.002) == cli_json(
        "chatter", "--json", "--beta1", 0.85, "--beta2", 0.3, "--lag", 0.002
    )
    assert smcbench.chatter(0.85, 0.3, 0.002, gain=5.0, amplitude=1.0) == cli_json(
        "chatter", "--json", "--beta1", 0.85, "--beta2", 0.3, "--lag", 0.002, "--gain", 5, "--amplitude", 1
    )


def test_scenario_round_trips_through_toml_dict_and_pickle(tmp_path):
    s = smcbench.Scenario.default().replace({"controller.beta1": 0.9, "name": "mine"})
    p = tmp_path / "s.toml"
    p.write_text(s.to_toml())
    assert smcbench.Scenario.from_toml(p) == s
    assert smcbench.Scenario.from_dict(s.to_dict()) == s
    assert pickle.loads(pickle.dumps(s)) == s
    assert s.get("controller.beta1") == 0.9 and s.get("name") == "mine"
    assert s.copy() == s and s.copy() is not s


def test_partial_dict_takes_the_defaults():
    s = smcbench.Scenario.from_dict({"controller": {"beta2": 0.1}})
    d = smcbench.Scenario.default().replace({"controller.beta2": 0.1})
    assert s == d


def test_set_changes_in_place_and_returns_none():
    s = smcbench.Scenario.default()
    assert s.set("duration", 0.5) is None
    assert s.to_dict()["duration"] == 0.5
    # the steady-state window must start inside the run: [0, duration)
    # the key set last (duration) is blamed, and the rule's other key is named with its value
    with pytest.raises(
        ValueError, match=r"duration = 0.5 makes metrics.steady_from = 0.6 out of range"
    ):
        s.validate()
    s.set("metrics.steady_from", 0.3)
    # interdependent keys can be set one after the other: ranges are checked at the run
    s.set("controller.beta1", 0.3)
    s.set("controller.beta2", 0.2)
    s.validate()
    # a chain fails loudly instead of changing one scenario through two names
    with pytest.raises(AttributeError):
        s.set("seed", 2).set("seed", 3)


def test_a_refused_set_leaves_the_scenario_as_it_was():
    s = smcbench.Scenario.default()
    before = s.to_dict()
    with pytest.raises(ValueError):
        s.set("duration", "abc")
    with pytest.raises(ValueError):
        s.set("controller.nope", 1)
    assert s.to_dict() == before


def test_replace_returns_a_changed_copy_and_leaves_the_original():
    base = smcbench.Scenario.default()
    s2 = base.replace({"controller.beta1": 0.7}, duration=0.5, seed=9)
    assert s2 is not base
    assert (s2.get("controller.beta1"), s2.get("duration"), s2.get("seed")) == (0.7, 0.5, 9)
    assert base == smcbench.Scenario.default()
    assert base.replace() == base and base.replace() is not base
    # all or nothing: a refused key raises and returns no half-changed copy
    with pytest.raises(ValueError, match="controller.nope"):
        base.replace({"controller.beta1": 0.6, "controller.nope": 1})
    with pytest.raises(TypeError, match="key must be a str"):
        base.replace({1: 2})
    assert base == smcbench.Scenario.default()
    # a replaced key is located as a --set in the error of a later run, as with set
    bad = base.replace({"controller.beta1": 2})
    with pytest.raises(ValueError, match=r"--set: controller.beta1 = 2 is out of range"):
        bad.validate()


def test_summary_json_of_a_run_reloads_the_scenario(tmp_path, cli):
    s = smcbench.Scenario.default().replace({"controller.beta1": 0.88})
    r = smcbench.run(s, trace=False)
    p = tmp_path / "summary.json"
    import json

    p.write_text(json.dumps(r.metrics))
    assert smcbench.Scenario.from_toml(p).get("controller.beta1") == 0.88


def test_paper_example_runs_headless(tmp_path):
    out = tmp_path / "fig5.png"
    env = dict(os.environ, MPLBACKEND="Agg")
    p = subprocess.run(
        [sys.executable, str(HERE.parent / "examples" / "paper.py"), str(out)],
        capture_output=True, text=True, env=env, timeout=300,
    )
    assert p.returncode == 0, p.stderr
    assert "ES-SOSMC saves" in p.stdout
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        assert "no figure" in p.stdout
        return
    assert out.stat().st_size > 10_000


def test_one_version_everywhere(cli):
    """The package's version (pyproject's is dynamic: maturin takes rust/Cargo.toml's) is the
    extension's, the workspace's and the CLI's."""
    import importlib.metadata
    import re

    root = pathlib.Path(__file__).resolve().parents[2]

    def cargo_version(path):
        text = (root / path).read_text(encoding="utf-8")
        return re.search(r'^version = "([^"]+)"', text, re.M).group(1)

    v = smcbench.__version__
    assert importlib.metadata.version("smcbench") == v
    assert cargo_version("python/rust/Cargo.toml") == v == cargo_version("Cargo.toml")
    assert cli("--version").stdout.split() == ["smcbench", v]
