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
    s = smcbench.Scenario.default().set("controller.beta2", 0.2)
    assert smcbench.design(scenario=s) == cli_json("design", "--json", "--set", "controller.beta2=0.2")


def test_chatter_equals_cli_chatter_json(cli_json):
    assert smcbench.chatter(0.85, 0.3, 0.002) == cli_json(
        "chatter", "--json", "--beta1", 0.85, "--beta2", 0.3, "--lag", 0.002
    )
    assert smcbench.chatter(0.85, 0.3, 0.002, gain=5.0, amplitude=1.0) == cli_json(
        "chatter", "--json", "--beta1", 0.85, "--beta2", 0.3, "--lag", 0.002, "--gain", 5, "--amplitude", 1
    )


def test_scenario_round_trips_through_toml_dict_and_pickle(tmp_path):
    s = smcbench.Scenario.default().set("controller.beta1", 0.9).set("name", "mine")
    p = tmp_path / "s.toml"
    p.write_text(s.to_toml())
    assert smcbench.Scenario.from_toml(p) == s
    assert smcbench.Scenario.from_dict(s.to_dict()) == s
    assert pickle.loads(pickle.dumps(s)) == s
    assert s.get("controller.beta1") == 0.9 and s.get("name") == "mine"
    assert s.copy() == s and s.copy() is not s


def test_partial_dict_takes_the_defaults():
    s = smcbench.Scenario.from_dict({"controller": {"beta2": 0.1}})
    d = smcbench.Scenario.default().set("controller.beta2", 0.1)
    assert s == d


def test_set_changes_in_place_and_chains():
    s = smcbench.Scenario.default()
    assert s.set("duration", 0.5) is s
    assert s.to_dict()["duration"] == 0.5
    # the steady-state window must start inside the run: [0, duration)
    # the key set last (duration) is blamed, and the rule's other key is named with its value
    with pytest.raises(
        ValueError, match=r"duration = 0.5 makes metrics.steady_from = 0.6 out of range"
    ):
        s.validate()
    s.set("metrics.steady_from", 0.3)
    # interdependent keys can be set one after the other: ranges are checked at the run
    s.set("controller.beta1", 0.3).set("controller.beta2", 0.2)
    s.validate()


def test_summary_json_of_a_run_reloads_the_scenario(tmp_path, cli):
    s = smcbench.Scenario.default().set("controller.beta1", 0.88)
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
