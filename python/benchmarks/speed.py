"""What calling smcbench from Python costs: a run and a sweep timed from Python next to the
same work timed by the Rust binary, interleaved in rounds so that both see the same load.

    python python/benchmarks/speed.py [path/to/smcbench] [--json]

Rust side: `smcbench bench --json` (the median time of the default 1 s run, measured inside
the binary) and `smcbench sweep` (runs per second from its start to its exit). Python side: the median wall
time of `smcbench.run(scenario, trace=False)` and of `smcbench.sweep(...)` on the same grid.
"""

import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

import smcbench

GRID = {"controller.beta1": (0.5, 0.95, 20)}
SPEC = "controller.beta1=0.5:0.95:20"
SEEDS = 10


def rust_run_ms(exe):
    out = subprocess.run([exe, "bench", "--json", "--quick"], capture_output=True, text=True, check=True)
    return json.loads(out.stdout)["run_ms"]


def rust_sweep_runs_per_s(exe, threads):
    """Runs per second of `smcbench sweep` on the grid, from its start to its exit (its files
    and heat maps included)."""
    d = tempfile.mkdtemp()
    try:
        t = time.perf_counter()
        subprocess.run(
            [exe, "sweep", "--param", SPEC, "--seeds", str(SEEDS), "--threads", str(threads), "--out", d],
            capture_output=True, text=True, check=True,
        )
        return 20 * SEEDS / (time.perf_counter() - t)
    finally:
        shutil.rmtree(d, ignore_errors=True)


def python_run_ms(scenario, controller, reps=9):
    """Median wall time of a run called from Python, and the median ratio of each call's wall
    time to the engine's own time in that call (`Run.seconds`): the calling overhead, immune
    to the machine's load."""
    times, ratios = [], []
    for _ in range(reps):
        t = time.perf_counter()
        r = smcbench.run(scenario, controller=controller, trace=False)
        dt = time.perf_counter() - t
        times.append(dt)
        ratios.append(dt / r.seconds)
    return 1e3 * statistics.median(times), statistics.median(ratios)


def python_sweep_runs_per_s(scenario, threads):
    t = time.perf_counter()
    rows = smcbench.sweep(scenario, GRID, seeds=SEEDS, threads=threads)
    return rows.nrows / (time.perf_counter() - t)


def measure(exe, rounds=3):
    s = smcbench.Scenario.default()
    threads = os.cpu_count() or 1
    r_run, p_run, p_call, r_sweep, p_sweep = {}, {}, {}, [], []
    for _ in range(rounds):
        for k, v in rust_run_ms(exe).items():
            r_run.setdefault(k, []).append(v)
        for k in ("es-sosmc", "tsm"):
            ms, call = python_run_ms(s, k)
            p_run.setdefault(k, []).append(ms)
            p_call.setdefault(k, []).append(call)
        r_sweep.append(rust_sweep_runs_per_s(exe, threads))
        p_sweep.append(python_sweep_runs_per_s(s, threads))
    med = statistics.median
    return {
        "run_ms": {k: {"rust": med(r_run[k]), "python": med(p_run[k]),
                       "ratio": med(p_run[k]) / med(r_run[k]),
                       "call_over_engine": med(p_call[k])} for k in p_run},
        "sweep_runs_per_s": {"rust": med(r_sweep), "python": med(p_sweep),
                             "ratio": med(p_sweep) / med(r_sweep), "threads": threads,
                             "runs": 20 * SEEDS},
    }


def main():
    args = [a for a in sys.argv[1:] if a != "--json"]
    exe = args[0] if args else shutil.which("smcbench")
    if not exe:
        sys.exit("usage: speed.py path/to/smcbench (or put smcbench on PATH)")
    m = measure(exe)
    if "--json" in sys.argv:
        print(json.dumps(m, indent=2))
        return
    for k, v in m["run_ms"].items():
        print(f"1 s run, {k:<9} Rust {v['rust']:.3f} ms   Python {v['python']:.3f} ms   ({v['ratio']:.3f}x; "
              f"call / engine time {v['call_over_engine']:.4f})")
    w = m["sweep_runs_per_s"]
    print(f"sweep, {w['runs']} runs, {w['threads']} threads   Rust {w['rust']:.0f} runs/s   "
          f"Python {w['python']:.0f} runs/s   ({w['ratio']:.3f}x)")


if __name__ == "__main__":
    main()
