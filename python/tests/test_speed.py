"""The speed benchmark of the Python skin (python/benchmarks/speed.py) runs and reports every
figure: a run's wall time from Python and from the CLI, the call's cost over the engine's own
time, and a sweep's throughput from both. The figures themselves are benchmarks, read from
the script's output, never bounds of a test (a loaded machine would fail them)."""

import math
import pathlib
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "benchmarks"))

import speed  # noqa: E402

from conftest import cli_path  # noqa: E402


def test_the_speed_benchmark_reports_every_figure():
    m = speed.measure(str(cli_path()), rounds=1)
    assert sorted(m["run_ms"]) == ["es-sosmc", "tsm"]
    for k, v in m["run_ms"].items():
        for f in ("rust", "python", "ratio", "call_over_engine"):
            assert math.isfinite(v[f]) and v[f] > 0, (k, f, v)
        # a call's wall time includes the engine's own: the ratio is at least 1
        assert v["call_over_engine"] >= 1.0, (k, v)
    w = m["sweep_runs_per_s"]
    for f in ("rust", "python", "ratio"):
        assert math.isfinite(w[f]) and w[f] > 0, (f, w)
    assert w["runs"] == 20 * speed.SEEDS and w["threads"] >= 1
