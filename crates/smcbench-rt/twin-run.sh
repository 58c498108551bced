#!/usr/bin/env bash
# The real-time runner against the digital twin in another process (docs/rig.md):
#  1. a 10 s run at 10 kHz: its deadline statistics printed (reported, not asserted: a shared
#     machine is no real-time system); asserted: every period logged, the log replays through
#     `smcbench replay` to the energy and commutations of the twin's own record, and it equals
#     `smcbench run` of the same scenario sample for sample (x_meas, u_sm, u);
#  2. the stop paths with real processes: SIGINT (exit 130, the output put to zero, the log
#     of the periods before), the position limit, and a twin that stops answering.
#   crates/smcbench-rt/twin-run.sh [BIN_DIR]     (default target/debug: smcbench, smcbench-rt)
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
bin="$(realpath "${1:-$root/target/debug}")"
work="$(mktemp -d)"
twin_pid=""
trap '[ -z "$twin_pid" ] || kill "$twin_pid" 2> /dev/null || true; rm -rf "$work"' EXIT
sock="$work/twin.sock"

# starts the twin with the given flags and waits for its socket
twin() {
    "$bin/smcbench" twin --socket "$sock" --record "$work/twin.json" "$@" 2> "$work/twin.err" &
    twin_pid=$!
    for _ in $(seq 200); do
        [ -S "$sock" ] && return 0
        sleep 0.05
    done
    echo "FAIL: the twin did not listen on $sock: $(cat "$work/twin.err")" >&2
    exit 1
}
join_twin() {
    wait "$twin_pid"
    twin_pid=""
}
json() { python3 -c "import json, sys; d = json.load(open(sys.argv[1])); print(eval(sys.argv[2]))" "$@"; }

echo "== a 10 s run at 10 kHz against the twin (a CI machine shares its cores: misses are expected)"
ten=(--set duration=10)
twin "${ten[@]}"
# the watchdog is generous (5 s): this is a shared machine, not a rig, and a CI lane beside
# it may stall the twin for a tenth of a second (a 100 ms watchdog stopped a run once)
timeout 120 "$bin/smcbench-rt" --twin "$sock" "${ten[@]}" --watchdog-ms 5000 --out "$work/rt"
join_twin
rows=$(($(wc -l < "$work/rt/log.csv") - 1))
[ "$rows" -eq 100000 ] || { echo "FAIL: $rows periods logged, 100000 expected" >&2; exit 1; }
timeout 120 "$bin/smcbench" replay "$work/rt/log.csv" "${ten[@]}" --json > "$work/replay.json"
timeout 120 "$bin/smcbench" replay "$work/rt/log.csv" "${ten[@]}" --columns u=u --json > "$work/replay-u.json"
for f in replay replay-u; do
    got=$(json "$work/$f.json" "(d['logs'][0]['energy'], d['logs'][0]['commutations'])")
    want=$(json "$work/twin.json" "(d['energy'], d['commutations'])")
    if [ "$got" != "$want" ]; then
        echo "FAIL: $f: replay (energy, commutations) $got, the twin's record $want" >&2
        exit 1
    fi
done
echo "ok: replay of log.csv (u_sm, and u - u_gr) = the twin's record: (energy, commutations) = $want"
timeout 120 "$bin/smcbench" run "${ten[@]}" --out "$work/run" > /dev/null
python3 - "$work/rt/log.csv" "$work/run/trace.csv" <<'PY'
import csv, sys
log, trace = (list(csv.DictReader(open(p))) for p in sys.argv[1:])
cols = ("t", "x_meas", "u_sm", "u")
bad = [i for i, (a, b) in enumerate(zip(log, trace)) if any(a[c] != b[c] for c in cols)]
if len(log) != len(trace) or bad:
    sys.exit(f"FAIL: the log differs from smcbench run's trace ({len(log)} vs {len(trace)} rows; first differing row {bad[:1]})")
print(f"ok: log.csv = smcbench run's trace.csv in t, x_meas, u_sm, u, all {len(log)} rows")
PY

echo
echo "== stop: SIGINT puts the output to zero and keeps the log"
twin
timeout 60 "$bin/smcbench-rt" --twin "$sock" --watchdog-ms 5000 --out "$work/int" > /dev/null 2> "$work/int.err" &
rt=$!
sleep 0.3
kill -INT "$rt"
status=0
wait "$rt" || status=$?
join_twin
stopped=$(json "$work/int/rt.json" "(d['stopped']['reason']['kind'], d['zeroed'], d['logged'])")
periods=$(json "$work/twin.json" "(d['periods'], d['stopped_cleanly'])")
logged=$(json "$work/int/rt.json" "d['logged']")
if [ "$status" -ne 130 ] || [[ "$stopped" != "('interrupted', True, "* ]] \
    || [ "$periods" != "($logged, True)" ] || [ "$logged" -ge 10000 ] || [ "$logged" -eq 0 ]; then
    echo "FAIL: SIGINT: exit $status, rt.json $stopped, twin $periods; $(cat "$work/int.err")" >&2
    exit 1
fi
echo "ok: exit 130 after $logged periods, the output put to zero, the twin received exactly the $logged logged: $(cat "$work/int.err")"

echo
echo "== stop: the position limit"
twin
status=0
timeout 60 "$bin/smcbench-rt" --twin "$sock" --watchdog-ms 5000 --position-limit=-0.001:0.005 \
    --out "$work/pos" > /dev/null 2> "$work/pos.err" || status=$?
join_twin
kind=$(json "$work/pos/rt.json" "d['stopped']['reason']['kind']")
if [ "$status" -ne 1 ] || [ "$kind" != "position-limit" ] || ! grep -q "left its limits" "$work/pos.err"; then
    echo "FAIL: position limit: exit $status, $kind, $(cat "$work/pos.err")" >&2
    exit 1
fi
echo "ok: exit 1: $(cat "$work/pos.err")"

echo
echo "== stop: a twin that stops answering (the link's timeout, then no answer to the stop)"
twin --fault stall@500
status=0
timeout 60 "$bin/smcbench-rt" --twin "$sock" --watchdog-ms 20 --out "$work/stall" > /dev/null 2> "$work/stall.err" || status=$?
join_twin
if [ "$status" -ne 1 ] || ! grep -q "stopped at period 500 .*did not answer in time.*NOT put to zero" "$work/stall.err"; then
    echo "FAIL: stall: exit $status, $(cat "$work/stall.err")" >&2
    exit 1
fi
echo "ok: exit 1: $(cat "$work/stall.err")"
