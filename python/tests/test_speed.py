"""Calling overhead: a run from Python costs about what the Rust engine takes, and a sweep from
Python runs as fast as the CLI's (python/benchmarks/speed.py gives the numbers)."""

import pathlib
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "benchmarks"))

import speed  # noqa: E402

from conftest import cli_path  # noqa: E402


def test_python_run_and_sweep_cost_about_what_rust_does():
    m = speed.measure(str(cli_path()), rounds=2)
    # a call costs at most 10 % over the engine's own time in that same call (immune to load)
    for k, v in m["run_ms"].items():
        assert v["call_over_engine"] < 1.10, (k, v)
    # a sweep from Python against `smcbench sweep`, start to finish, timed in alternation
    # (equal in a quiet machine; the bound leaves room for a loaded CI machine)
    assert m["sweep_runs_per_s"]["ratio"] > 0.7, m["sweep_runs_per_s"]
