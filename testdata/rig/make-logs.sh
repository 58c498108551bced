#!/usr/bin/env bash
# Writes rig-tsm.csv and rig-es-sosmc.csv (see README.md): closed-loop runs of the simulator on
# a plant off the default scenario, each with its own noise realization (seeds 42 and 43),
# converted to a rig's units: time in ms (0.1 ms), position in mm (0.1 µm), u in V (10 mV).
#
#   testdata/rig/make-logs.sh [SMCBENCH]     (default: smcbench on PATH)
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
smcbench="${1:-smcbench}"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
for pair in tsm:42 es-sosmc:43; do
    controller="${pair%:*}" seed="${pair#*:}"
    "$smcbench" run --controller "$controller" --seed "$seed" --set plant.gain=3.0 \
        --set plant.lag=0.002 --set disturbance.coulomb=0.35 --set disturbance.viscous=1.5 \
        --out "$tmp/$controller" >/dev/null
    python3 - "$tmp/$controller/trace.csv" "$here/rig-$controller.csv" <<'PY'
import csv, sys
src, dst = sys.argv[1:3]
with open(src, newline="") as f, open(dst + ".tmp", "w", newline="") as g:
    g.write("time_ms,pos_mm,u_V\n")
    for row in csv.DictReader(f):
        t, x, u = float(row["t"]) * 1e3, float(row["x_meas"]) * 1e3, float(row["u"])
        g.write(f"{t:.1f},{x:.4f},{u:.2f}\n")
import os
os.replace(dst + ".tmp", dst)
PY
done
echo "wrote $here/rig-tsm.csv (seed 42) and $here/rig-es-sosmc.csv (seed 43)"
