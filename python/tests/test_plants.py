"""Plants other than the voice coil: the built-in kinds checked against an independent
integration (scipy's RK45 on the ODE written here from docs/model.md §2.2–§2.3), and user
plants from Python (``smcbench.Plant``) in run, compare, sweep and on a Dask cluster."""

import json
import math

import numpy as np
import pytest

import smcbench

scipy_integrate = pytest.importorskip("scipy.integrate")


def short(**extra):
    s = {"duration": 0.3, "metrics.steady_from": 0.2}
    s.update(extra)
    return smcbench.Scenario.default().replace(s)


# --- the built-in kinds against scipy ------------------------------------------------------

# the default [disturbance] as a torque (docs/model.md §3): friction, cogging, no load
FC, VS, B, FCOG, PCOG = 0.25, 1e-3, 1.0, 0.2, 0.01


def disturbance(theta, omega):
    return -FC * math.tanh(omega / VS) - B * omega + FCOG * math.sin(2 * math.pi * theta / PCOG)


def dc_motor(t, y, u):
    J, KT, KE, R, L = 0.5, 3.0, 3.0, 1.0, 1.2e-3
    theta, omega, i = y
    return [omega, (KT * i + disturbance(theta, omega)) / J, (u - R * i - KE * omega) / L]


def pendulum(t, y, u):
    J, M, G, LEN, K, MU = 0.5, 1.0, 9.81, 0.5, 3.0, 1.2e-3
    theta, omega, tau = y
    return [
        omega,
        (tau - M * G * LEN * math.sin(theta) + disturbance(theta, omega)) / J,
        (K * u - tau) / MU,
    ]


@pytest.mark.parametrize("kind, rhs", [("dc-motor", dc_motor), ("pendulum", pendulum)])
def test_a_built_in_plant_matches_an_independent_integration(kind, rhs):
    # a closed-loop run records the held input of every period; replaying it open loop
    # through scipy's adaptive RK45 (tolerances far below the step's error) gives the plant's
    # trajectory independently of smcbench's integrator
    s = short(**{"plant.kind": kind, "duration": 0.2, "metrics.steady_from": 0.1})
    r = smcbench.run(s, controller="es-sosmc", seed=1)
    t, x, u, force = (r.trace[k] for k in ("t", "x", "u", "force"))
    assert r.metrics["scenario"]["plant"]["kind"] == kind
    ts = t[1] - t[0]
    y = [0.0, 0.0, 0.0]
    worst = 0.0
    for k in range(len(t) - 1):
        sol = scipy_integrate.solve_ivp(
            rhs, (0.0, ts), y, method="RK45", args=(u[k],), rtol=1e-11, atol=1e-14
        )
        y = list(sol.y[:, -1])
        worst = max(worst, abs(y[0] - x[k + 1]))
    # the 15 mrad step is resolved to well below a nanoradian
    assert worst < 1e-9, f"{kind}: max |θ − θ_scipy| = {worst:.3e} rad"
    # and the trace's force is the actuator's: K_t·i, or τ
    last = 3.0 * y[2] if kind == "dc-motor" else y[2]
    assert abs(force[-1] - last) < 1e-6


# the arm's weight at the 15 mrad target, m·g·l·sin θ_r / K, as a feedforward [V]
ARM_FF = 1.0 * 9.81 * 0.5 * math.sin(0.015) / 3.0


@pytest.mark.parametrize("kind, extra", [("dc-motor", {}), ("pendulum", {"pendulum.feedforward": ARM_FF})])
def test_the_benchmark_on_a_built_in_plant_holds_its_findings(kind, extra):
    c = smcbench.compare(smcbench.Scenario.default().replace({"plant.kind": kind, **extra}), robustness=False)
    assert [f["status"] for f in c["findings"]] == ["holds"] * 5
    # the scenario records the plant's whole section, so the summary reruns what ran
    section = kind.replace("-", "_")
    assert c["scenario"][section]["inertia"] == 0.5
    assert smcbench.Scenario.from_dict(c).get("plant.kind") == kind


def test_on_the_arm_gravity_defeats_es_sosmcs_accuracy_unless_compensated():
    # the arm's weight persists at the target; ES-SOSMC's zero-control phases let it sag
    # (finding 2 fails), as the paper's voice coil would without its gravity compensation
    c = smcbench.compare(smcbench.Scenario.default().replace({"plant.kind": "pendulum"}), robustness=False)
    f2 = c["findings"][1]
    assert f2["status"] == "fails"
    assert f2["values"]["ss_rms_es_sosmc"] > f2["values"]["noise_std"] > f2["values"]["ss_rms_tsm"]


# --- a user plant from Python --------------------------------------------------------------


def flexure(t, y, u, d):
    """The flexure stage of the Rust example: m ẍ = v − k x − k₃ x³ + d, μ v̇ = K u − v."""
    x, xdot, v = y
    return np.array([xdot, (v - 20.0 * x - 5.0e4 * x**3 + d) / 0.538, (3.28 * u - v) / 1.2e-3])


def stage(**kw):
    ff = (20.0 * 0.015 + 5.0e4 * 0.015**3) / 3.28
    args = dict(y0=[0.0, 0.0, 0.0], mass=0.538, gain=3.28, lag=1.2e-3, feedforward=ff,
                force=lambda y, u: y[2], name="flexure")
    args.update(kw)
    return smcbench.Plant(flexure, **args)


def test_a_python_plant_runs_the_benchmark_with_its_findings():
    c = smcbench.compare(smcbench.Scenario.default(), plant=stage(), seeds=2, robustness=False)
    assert c["custom_plant"] == "flexure"
    assert [f["status"] for f in c["findings"]] == ["holds"] * 5
    for name in ("tsm", "es-sosmc"):
        assert c["runs"][name]["custom_plant"] == "flexure"
        assert c["runs"][name]["settling_time"] is not None
        # what f adds to the nominal model is unknown: no bound, no flag, not a number
        for k in ("disturbance_bound", "disturbance_components", "disturbance_exceeds_authority",
                  "disturbance_exceeds_design_bound"):
            assert c["runs"][name][k] is None, k
    # it cannot be rerun: the scenario inside is not the plant that ran
    with pytest.raises(ValueError, match=r"user plant 'flexure'.*cannot be rerun"):
        smcbench.Scenario.from_dict(c)
    with pytest.raises(ValueError, match=r"user plant 'flexure'"):
        smcbench.Scenario.from_dict(c["runs"]["tsm"])


def test_a_python_plant_equals_the_same_plant_in_rust_to_rounding():
    # the flexure stage without its springs is the voice coil's linear part: the same
    # closed loop as the built-in plant with gravity, friction and cogging off
    off = {"plant.gravity": 0.0, "plant.gravity_compensation": 0.0, "disturbance.coulomb": 0.0,
           "disturbance.viscous": 0.0, "disturbance.cogging": 0.0, "duration": 0.05,
           "metrics.steady_from": 0.02}
    s = short(**off)

    def free(t, y, u, d):
        return [y[1], (y[2] + d) / 0.538, (3.28 * u - y[2]) / 1.2e-3]

    mine = smcbench.run(s, controller="tsm", plant=smcbench.Plant(free, [0.0, 0.0, 0.0], mass=0.538,
                                                                   gain=3.28, lag=1.2e-3, force=lambda y, u: y[2]))
    builtin = smcbench.run(s, controller="tsm")
    # RK4 against the exact flow: the same input sequence until a relay decision near σ = 0
    # differs; over the reaching phase the trajectories agree to the integrator's error
    n = 200
    assert np.array_equal(mine.trace["u"][:n], builtin.trace["u"][:n])
    assert np.max(np.abs(mine.trace["x"][:n] - builtin.trace["x"][:n])) < 1e-10


def test_a_python_plant_with_a_three_argument_f_needs_the_disturbance_off():
    def f3(t, y, u):
        return [y[1], 3.28 * u / 0.538]

    p = smcbench.Plant(f3, [0.0, 0.0], mass=0.538, gain=3.28)
    with pytest.raises(ValueError, match=r"disturbance\.coulomb = 0\.25.*takes no disturbance d"):
        smcbench.run(short(), plant=p)
    quiet = short(**{"disturbance.coulomb": 0.0, "disturbance.viscous": 0.0, "disturbance.cogging": 0.0})
    r = smcbench.run(quiet, controller="tsm", plant=p, trace=False)
    assert r.metrics["custom_plant"] == "python-plant"
    assert r.metrics["settling_time"] is not None


def test_bad_plants_are_refused_naming_the_field():
    ok = dict(mass=1.0, gain=1.0)
    f = flexure
    with pytest.raises(ValueError, match=r"Plant gain: -1 is out of range: allowed \(0, inf\)"):
        smcbench.Plant(f, [0, 0, 0], mass=1.0, gain=-1.0)
    with pytest.raises(ValueError, match=r"Plant y0: 1 state variables: allowed 2 \.\.= 16"):
        smcbench.Plant(f, [0.0], **ok)
    with pytest.raises(ValueError, match=r"Plant y0\[1\]: NaN: allowed a finite number"):
        smcbench.Plant(f, [0.0, float("nan")], **ok)
    with pytest.raises(ValueError, match=r"Plant velocity: 3 is out of range: allowed 0 \.\.= 2"):
        smcbench.Plant(f, [0, 0, 0], velocity=3, **ok)
    with pytest.raises(TypeError, match=r"not callable"):
        smcbench.Plant(42, [0, 0], **ok)
    with pytest.raises(TypeError, match=r"allowed f\(t, y, u, d\)"):
        smcbench.Plant(lambda a, b: 0, [0, 0], **ok)
    # a start that is not the scenario's plant.x0: the settling band would be wrong
    with pytest.raises(ValueError, match=r"plant\.x0 = 0 .*y0\[0\] = 0\.001"):
        smcbench.run(short(), plant=stage(y0=[0.001, 0.0, 0.0]))


def test_a_python_plant_that_fails_raises_and_one_that_blows_up_diverges():
    def boom(t, y, u, d):
        if t > 0.01:
            raise RuntimeError("the model broke")
        return flexure(t, y, u, d)

    with pytest.raises(RuntimeError, match="the model broke"):
        smcbench.run(short(), plant=stage().__class__(boom, [0.0, 0.0, 0.0], mass=0.538, gain=3.28, lag=1.2e-3))

    def short_answer(t, y, u, d):
        return [y[1]]

    with pytest.raises(ValueError, match=r"Plant f: returned 1 values at t = 0: allowed 3"):
        smcbench.run(short(), plant=smcbench.Plant(short_answer, [0.0, 0.0, 0.0], gain=1.0))

    def blow_up(t, y, u, d):
        dy = list(flexure(t, y, u, d))
        return [v if t < 0.1 else math.inf for v in dy]

    r = smcbench.run(short(), plant=smcbench.Plant(blow_up, [0.0, 0.0, 0.0], mass=0.538, gain=3.28, lag=1.2e-3))
    # the period that evaluates f at t = 0.1 s ends there: the state at 0.1 s is not finite
    assert r.metrics["diverged_at"] == pytest.approx(0.1, abs=1.5e-4)
    assert r.metrics["settling_time"] is None


def test_a_python_plant_in_a_sweep_and_on_a_local_dask_cluster():
    import smcbench.dask

    params = {"controller.beta1": [0.8, 0.9]}
    rows = smcbench.sweep(short(), params, seeds=2, plant=stage())
    assert rows.nrows == 4
    assert np.all(rows["error"] == "")
    assert np.all(np.isfinite(rows["settling_time"]))
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, distributed.Client(cluster) as client:
        remote = smcbench.dask.sweep(client, short(), params, seeds=2, shards=2, plant=stage())
    for k in rows:
        if rows[k].dtype.kind == "f":
            assert np.array_equal(rows[k], remote[k], equal_nan=True), k
        else:
            assert list(rows[k]) == list(remote[k]), k


def test_a_sweep_manifest_records_the_python_plant(tmp_path):
    out = tmp_path / "sw"
    smcbench.sweep(short(), {"controller.beta1": [0.8]}, seeds=1, out=out, plant=stage())
    m = json.loads((out / "manifest.json").read_text())
    assert m["custom_plant"]["name"] == "flexure"
    assert m["custom_plant"]["nominal"]["gain"] == 3.28
    with pytest.raises(ValueError, match=r"user plant 'flexure'"):
        smcbench.Scenario.from_toml(out / "manifest.json")


def test_the_python_example_benchmarks_a_user_plant():
    import importlib.util
    import pathlib

    path = pathlib.Path(__file__).resolve().parents[1] / "examples" / "user_plant.py"
    spec = importlib.util.spec_from_file_location("user_plant", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    report = mod.main(2)
    assert report["custom_plant"] == "flexure-stage"
    assert [f["status"] for f in report["findings"]] == ["holds"] * 5
    st = report["statistics"]
    assert st["es-sosmc"]["energy"]["mean"] < st["tsm"]["energy"]["mean"]


def test_the_readmes_user_plant_block_runs_as_its_comment_says(capsys):
    import pathlib
    import re

    text = (pathlib.Path(__file__).resolve().parents[2] / "README.md").read_text(encoding="utf-8")
    section = text[text.index("## Your plant"):]
    section = section[: section.index("\n## ", 1)]
    (code,) = re.findall(r"```python\n(.*?)```", section, re.S)
    ns = {}
    exec(compile(code, "README.md (your plant)", "exec"), ns)
    assert ns["report"]["custom_plant"] == "flexure-stage"
    assert capsys.readouterr().out.strip() == str(["holds"] * 5)


def test_a_python_controller_on_a_python_plant():
    # both sides in Python: the law's own parameters, the plant's feedforward
    def law(e, w):
        return -0.8 * max(-1.0, min(1.0, (w + 40.0 * e) / 0.05))

    r = smcbench.run(smcbench.Scenario.default(), controller=("sat", law), plant=stage(), trace=False)
    assert r.metrics["controller"] == "sat" and r.metrics["custom"] is True
    assert r.metrics["custom_plant"] == "flexure"
    assert r.metrics["settling_time"] is not None
    c = smcbench.compare(short(), controllers=["tsm", ("sat", law)], plant=stage(), robustness=False)
    assert c["custom_plant"] == "flexure" and set(c["runs"]) == {"tsm", "sat"}
