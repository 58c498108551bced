"""The paper's Fig. 6 from Python: position and control energy of TSM vs ES-SOSMC on the
paper's scenario (seed 1), as in a notebook.

    python python/examples/paper.py [OUT.png]

Draws with matplotlib (headless Agg backend) when it is installed; prints the numbers either way.
"""

import sys

import smcbench

scenario = smcbench.Scenario.default()
runs = {name: smcbench.run(scenario, controller=name, seed=1) for name in ("tsm", "es-sosmc")}

for name, r in runs.items():
    m = r.metrics
    print(
        f"{name:9s} energy = {m['energy']:.6g} V·s, settling time = {m['settling_time']:.4g} s, "
        f"steady-state max |e| = {m['ss_max'] * 1e6:.3g} µm"
    )
saving = 1 - runs["es-sosmc"].metrics["energy"] / runs["tsm"].metrics["energy"]
print(f"ES-SOSMC saves {100 * saving:.1f} % of TSM's energy")

try:
    import matplotlib
except ImportError:
    print("matplotlib is not installed: no figure")
    sys.exit(0)

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

out = sys.argv[1] if len(sys.argv) > 1 else "fig5.png"
fig, (ax_x, ax_e) = plt.subplots(2, 1, sharex=True, figsize=(7, 6))
for name, r in runs.items():
    t = r.trace["t"]
    ax_x.plot(t, r.trace["x"] * 1e3, label=name.upper())
    ax_e.plot(t, r.trace["energy"], label=name.upper())
ax_x.axhline(scenario.get("reference") * 1e3, color="gray", lw=0.8, ls="--", label="reference")
ax_x.set_ylabel("position x [mm]")
ax_e.set_ylabel("energy E [V·s]")
ax_e.set_xlabel("time t [s]")
ax_x.legend()
ax_e.legend()
ax_x.set_title("Fig. 6: TSM vs ES-SOSMC (paper's scenario, seed 1)")
fig.tight_layout()
fig.savefig(out, dpi=120)
print(f"wrote {out}")
