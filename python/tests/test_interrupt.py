"""Ctrl-C stops a long call: KeyboardInterrupt within a moment, complete rows on disk."""

import csv
import signal
import subprocess
import sys
import textwrap
import time


SWEEP = textwrap.dedent(
    """
    import sys, smcbench
    s = smcbench.Scenario.default()
    print("start", flush=True)
    try:
        smcbench.sweep(s, {"controller.beta1": (0.5, 0.95, 400)}, seeds=100, out=sys.argv[1])
    except KeyboardInterrupt:
        print("interrupted", flush=True)
        sys.exit(3)
    """
)

COMPARE = textwrap.dedent(
    """
    import sys, smcbench
    print("start", flush=True)
    try:
        smcbench.compare(smcbench.Scenario.default(), seeds=100000, robustness=False)
    except KeyboardInterrupt:
        print("interrupted", flush=True)
        sys.exit(3)
    """
)

RUN = textwrap.dedent(
    """
    import sys, smcbench
    s = smcbench.Scenario.default().replace({"duration": 20000.0})
    print("start", flush=True)
    try:
        smcbench.run(s, trace=False)
    except KeyboardInterrupt:
        print("interrupted", flush=True)
        sys.exit(3)
    """
)


def interrupt(script, *args):
    p = subprocess.Popen([sys.executable, "-c", script, *args], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    assert p.stdout.readline().strip() == "start"
    time.sleep(1.5)
    p.send_signal(signal.SIGINT)
    t0 = time.monotonic()
    out, err = p.communicate(timeout=60)
    return p.returncode, out, err, time.monotonic() - t0


def test_ctrl_c_interrupts_a_sweep_and_leaves_complete_rows(tmp_path):
    rc, out, err, dt = interrupt(SWEEP, str(tmp_path))
    assert rc == 3 and "interrupted" in out, err
    assert dt < 5.0
    with open(tmp_path / "results.csv", newline="") as f:
        rows = list(csv.reader(f))
    assert 1 < len(rows) < 1 + 40_000
    assert all(len(r) == len(rows[0]) for r in rows)
    assert not (tmp_path / "cells.csv").exists()


def test_ctrl_c_interrupts_compare():
    rc, out, err, dt = interrupt(COMPARE)
    assert rc == 3 and "interrupted" in out, err
    assert dt < 5.0


def test_ctrl_c_interrupts_a_long_run():
    rc, out, err, dt = interrupt(RUN)
    assert rc == 3 and "interrupted" in out, err
    assert dt < 5.0
