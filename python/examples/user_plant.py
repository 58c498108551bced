"""The paper's benchmark on your own plant, from Python: TSM against ES-SOSMC on a
flexure-guided positioning stage (a mover on leaf springs that stiffen with the stroke,
driven by a lagged voice coil), a plant smcbench does not ship.

The plant is its ODE ẏ = f(t, y, u, d) and its nominal model (what the surface and the
design formulas see); the controllers stay the built-in Rust ones, the sensor, noise,
disturbance and estimator are the scenario's. Prints the metrics and the five findings.

    python python/examples/user_plant.py [seeds]
"""

import sys

import numpy as np

import smcbench

MASS, GAIN, LAG = 0.538, 3.28, 1.2e-3  # kg, N/V, s: the voice coil's
K1, K3 = 20.0, 5.0e4  # N/m, N/m³: the flexure, 0.47 N at the 15 mm target


def spring(x):
    return K1 * x + K3 * x**3


def flexure(t, y, u, d):
    """m ẍ = v − k x − k₃ x³ + d,  μ v̇ = K u − v  (y = x, ẋ, v)."""
    x, xdot, v = y
    return np.array([xdot, (v - spring(x) + d) / MASS, (GAIN * u - v) / LAG])


def main(seeds: int = 4) -> dict:
    scenario = smcbench.Scenario.default()  # the paper's experiment: a 15 mm step
    target = scenario.get("reference")
    stage = smcbench.Plant(
        flexure,
        y0=[0.0, 0.0, 0.0],
        mass=MASS,
        gain=GAIN,
        lag=LAG,
        # as the paper compensates gravity: hold the flexure's force at the target
        feedforward=spring(target) / GAIN,
        force=lambda y, u: y[2],  # the coil force, for the trace
        name="flexure-stage",
    )
    report = smcbench.compare(scenario, ("tsm", "es-sosmc"), seeds=seeds, robustness=False, plant=stage)
    print(f"TSM vs ES-SOSMC on a user plant ({report['custom_plant']}), {seeds} seeds")
    print(f"{'':10} {'settling s':>12} {'energy V·s':>12} {'ss_rms m':>12}")
    for name in report["controllers"]:
        st = report["statistics"][name]
        print(f"{name:10} {st['settling_time']['mean']:12.4f} {st['energy']['mean']:12.4f} {st['ss_rms']['mean']:12.3e}")
    for f in report["findings"]:
        print(f"  {f['id']}. {f['title']}: {f['status']} ({100 * f['share']:.0f} % of seeds)")
    return report


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 4)
