import csv
import math

import numpy as np
import pytest

import smcbench


@pytest.mark.parametrize("controller", ["tsm", "es-sosmc", "sosmc", "super-twisting", "pd"])
@pytest.mark.parametrize("seed", [1, 7])
def test_metrics_equal_cli_run_json_bit_for_bit(cli_json, controller, seed):
    r = smcbench.run(smcbench.Scenario.default(), controller=controller, seed=seed)
    want = cli_json("run", "--json", "--controller", controller, "--seed", seed)
    assert list(r.metrics.keys()) == list(want.keys())
    assert r.metrics == want
    # bit for bit, not just ==: the float texts are the same shortest round-trip forms
    for k, v in want.items():
        if isinstance(v, float):
            assert v.hex() == r.metrics[k].hex(), k


def test_metrics_with_set_keys_equal_cli(cli_json):
    s = smcbench.Scenario.default().replace({"controller.beta1": 0.9}, duration=0.5)
    s.set("metrics.steady_from", 0.3)
    r = smcbench.run(s, seed=3, trace=False)
    want = cli_json(
        "run", "--json", "--controller", "es-sosmc", "--seed", 3,
        "--set", "controller.beta1=0.9", "--set", "duration=0.5", "--set", "metrics.steady_from=0.3",
    )
    assert r.metrics == want
    assert r.trace == {}


def test_the_done_when_one_liner_prints_the_cli_energy(cli_json):
    energy = smcbench.run(smcbench.Scenario.default()).metrics["energy"]
    assert energy == cli_json("run", "--json", "--controller", "es-sosmc", "--seed", "1")["energy"]


def test_trace_columns_and_values_equal_trace_csv(cli, tmp_path):
    s = smcbench.Scenario.default()
    r = smcbench.run(s, controller="tsm", seed=2)
    cli("run", "--controller", "tsm", "--seed", 2, "--out", tmp_path)
    with open(tmp_path / "trace.csv", newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    assert list(r.trace.keys()) == header
    n = r.metrics["samples"]
    assert n == len(body) == 10_000
    for i, name in enumerate(header):
        col = r.trace[name]
        assert col.ndim == 1 and len(col) == n, name
        if name in smcbench.TRACE_COLUMNS:
            assert col.dtype == np.float64
            want = np.array([float(row[i]) for row in body])
            assert np.array_equal(col, want, equal_nan=True), name
    assert list(r.trace["branch"]) == [row[header.index("branch")] for row in body]
    assert r.trace["sigma_m_updated"].dtype == bool
    assert r.trace["energy"][-1] == r.metrics["energy"]


def test_seed_none_takes_the_scenarios_seed():
    s = smcbench.Scenario.default().replace({"seed": 5})
    assert smcbench.run(s, seed=None, trace=False).metrics == smcbench.run(s, seed=5, trace=False).metrics
    assert smcbench.run(s, seed=None, trace=False).metrics["seed"] == 5


def test_controller_none_takes_the_scenarios_kind():
    s = smcbench.Scenario.default().replace({"controller.kind": "tsm"})
    assert smcbench.run(s, controller=None, trace=False).metrics["controller"] == "tsm"


def test_to_pandas_has_the_trace():
    pd = pytest.importorskip("pandas")
    df = smcbench.run(smcbench.Scenario.default().replace({"duration": 0.1, "metrics.steady_from": 0.05}), trace=True).to_pandas()
    assert isinstance(df, pd.DataFrame) and len(df) == 1000 and "energy" in df.columns


def boundary_layer(e, w):
    """u = −U·sat(σ/φ) on σ = e + w/50 (a smooth relay)."""
    sigma = e + w / 50.0
    return -0.8 * max(-1.0, min(1.0, sigma / 5e-5))


def test_python_callable_controller_runs_and_is_deterministic():
    s = smcbench.Scenario.default()
    a = smcbench.run(s, controller=boundary_layer, seed=1)
    b = smcbench.run(s, controller=boundary_layer, seed=1)
    assert a.metrics == b.metrics
    assert a.metrics["controller"] == "boundary_layer"
    assert a.metrics["energy"] > 0
    assert np.all(np.abs(a.trace["u_sm"]) <= 0.8)
    assert set(np.unique(a.trace["branch"])) <= {"continuous", "saturated"}


def test_python_callable_that_returns_zero_spends_no_energy():
    r = smcbench.run(smcbench.Scenario.default().replace({"duration": 0.1, "metrics.steady_from": 0.05}), controller=("zero", lambda e, w: 0.0))
    assert r.metrics["controller"] == "zero" and r.metrics["energy"] == 0.0


def test_python_callable_exception_is_raised():
    def broken(e, w):
        raise ZeroDivisionError("boom")

    with pytest.raises(ZeroDivisionError, match="boom"):
        smcbench.run(smcbench.Scenario.default(), controller=broken)


def test_python_callable_returning_nan_is_a_value_error():
    with pytest.raises(ValueError, match="returned u = NaN"):
        smcbench.run(smcbench.Scenario.default(), controller=("nanny", lambda e, w: math.nan))


def test_python_callable_reset_is_called_before_each_run():
    class Counting:
        __name__ = "counting"

        def __init__(self):
            self.resets = 0
            self.calls = 0

        def reset(self):
            self.resets += 1
            self.calls = 0

        def __call__(self, e, w):
            self.calls += 1
            return 0.0

    c = Counting()
    s = smcbench.Scenario.default().replace({"duration": 0.01, "metrics.steady_from": 0.005})
    smcbench.run(s, controller=c)
    smcbench.run(s, controller=c)
    assert c.resets == 2 and c.calls == 100
