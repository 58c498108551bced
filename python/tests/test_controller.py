import numpy as np
import pytest

import smcbench

KEYS = ["u_sm", "sigma", "w", "sigma_m", "branch", "valid"]


@pytest.mark.parametrize("kind", smcbench.controllers())
def test_vectorized_controller_equals_per_sample(kind):
    rng = np.random.default_rng(3)
    e = np.concatenate([np.linspace(-0.015, 0.002, 3000), rng.normal(0, 1e-4, 2000)])
    e[100] = np.nan  # a missing sample
    e[101] = np.inf
    s = smcbench.Scenario.default()
    vec = smcbench.Controller(kind, s).run(e)
    one = smcbench.Controller(kind, s)
    steps = [one.update(float(x)) for x in e]
    assert list(vec.keys()) == KEYS
    for k in KEYS:
        assert list(steps[0].keys()) == KEYS
        want = np.array([st[k] for st in steps])
        got = vec[k]
        assert len(got) == len(e)
        if got.dtype.kind == "f":
            assert got.dtype == np.float64
            assert np.array_equal(got, want, equal_nan=True), k
        else:
            assert list(got) == list(want), k
    assert not vec["valid"][100] and vec["u_sm"][100] == 0.0


def test_controller_replays_the_engines_control_from_its_measurements():
    s = smcbench.Scenario.default()
    r = smcbench.run(s, controller="es-sosmc", seed=1)
    e = r.trace["x_meas"] - s.get("reference")
    out = smcbench.Controller("es-sosmc", s).run(e)
    assert np.array_equal(out["u_sm"], r.trace["u_sm"])
    assert np.array_equal(out["sigma_m"], r.trace["sigma_m"])
    assert list(out["branch"]) == list(r.trace["branch"])


def test_controller_reset_and_continuation():
    c = smcbench.Controller("tsm")
    e = np.linspace(-0.01, 0.0, 200)
    a = c.run(e)
    c.reset()
    b1 = c.run(e[:120])
    b2 = c.run(e[120:])
    assert np.array_equal(a["u_sm"], np.concatenate([b1["u_sm"], b2["u_sm"]]))
    assert c.kind == "tsm" and c.amplitude == 0.8


def test_controller_run_refuses_a_2d_array():
    with pytest.raises(ValueError, match="allowed a 1-D array"):
        smcbench.Controller().run(np.zeros((2, 2)))
