#!/usr/bin/env bash
# Processor in the loop (docs/pil.md): `smcbench pil` runs the simulated plant against the
# firmware's f32 loop on an emulated Cortex-M4F, and each run must equal `smcbench run --set
# controller.precision=f32` on the same scenario and seed bit for bit (summary.json and
# trace.csv); then the stop paths with a firmware that fails on purpose at sample 100.
#   examples/firmware/pil.sh [SMCBENCH] [FIRMWARE]
# SMCBENCH: the CLI (default target/debug/smcbench). FIRMWARE: another PIL ELF to check (the
# C firmware's, from examples/firmware-c/run.sh): then the three cases that cover both
# benchmark controllers and two detectors, and not the stop paths (the host's, tested here
# with the Rust firmware).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
smcbench="$(realpath "${1:-$root/target/debug/smcbench}")"
fw_target="${CARGO_TARGET_DIR:-$root/target}/firmware"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT

(cd "$here" && CARGO_TARGET_DIR="$fw_target" timeout 900 cargo build --release --bin pil --bin pil-faulty)
elf="$(realpath "${2:-$fw_target/thumbv7em-none-eabihf/release/pil}")"
only=""
[ -z "${2:-}" ] || only="es-sosmc-stall es-sosmc-sample tsm"
faulty="$fw_target/thumbv7em-none-eabihf/release/pil-faulty"

echo "== PIL runs equal the f32 simulation bit for bit ($(basename "$elf"))"
n=0
while read -r name args; do
    if [ -n "$only" ] && ! grep -qw -- "$name" <<< "$only"; then
        continue
    fi
    # shellcheck disable=SC2086 # the case's flags, word-split on purpose
    timeout 300 "$smcbench" pil --firmware "$elf" $args --out "$work/pil-$name" > "$work/pil-$name.txt"
    # shellcheck disable=SC2086
    timeout 300 "$smcbench" run --set controller.precision=f32 $args --out "$work/run-$name" > /dev/null
    for f in summary.json trace.csv; do
        if ! cmp "$work/pil-$name/$f" "$work/run-$name/$f"; then
            echo "FAIL: $name: pil's $f differs from run's" >&2
            diff "$work/pil-$name/$f" "$work/run-$name/$f" | head -6 >&2 || true
            exit 1
        fi
    done
    printf '%-26s %s\n' "$name" "$(grep 'updates (smc_loop_update_f32)' "$work/pil-$name.txt" | sed 's/^ *//')"
    n=$((n + 1))
done <<'CASES'
es-sosmc-stall          --controller es-sosmc
es-sosmc-sample         --controller es-sosmc --set controller.detector="sample" --seed 7
es-sosmc-adaptive       --controller es-sosmc --set controller.detector="adaptive" --set sensor.noise_std=2e-5
tsm                     --controller tsm
sosmc-hysteresis        --controller sosmc --set controller.detector="hysteresis" --set controller.hysteresis=2e-5
super-twisting          --controller super-twisting --seed 3
CASES
echo "ok: $n PIL runs == run --set controller.precision=f32, summary.json and trace.csv byte for byte"
echo
sed -n '/^target:/,$p' "$work/pil-es-sosmc-stall.txt"
[ -z "$only" ] || exit 0

echo
echo "== stop paths: a firmware that fails at sample 100 (src/bin/pil-faulty.rs)"
while read -r controller expected; do
    status=0
    timeout 120 "$smcbench" pil --firmware "$faulty" --controller "$controller" --deadline 2 \
        --out "$work/fault-$controller" > /dev/null 2> "$work/fault-$controller.err" || status=$?
    msg="$(cat "$work/fault-$controller.err")"
    rows=$(($(grep -vc '^#' "$work/fault-$controller/trace.csv") - 1))
    if [ "$status" -ne 1 ] || ! grep -q "sample 100 (t = 0.01 s): the firmware $expected" <<< "$msg" \
        || [ "$rows" -ne 100 ] || [ -e "$work/fault-$controller/summary.json" ] \
        || ! grep -q '"sample": 100' "$work/fault-$controller/pil.json"; then
        echo "FAIL: $controller: exit $status, $rows trace rows, message: $msg" >&2
        exit 1
    fi
    echo "ok: $controller: exit 1, the 100 samples before it kept, no summary: $msg"
done <<'CASES'
tsm did not answer within the deadline
sosmc answered a frame tagged 'g'
es-sosmc answered a non-finite control output u_sm = NaN
CASES
status=0
timeout 120 "$smcbench" pil --firmware "$fw_target/thumbv7em-none-eabihf/release/minimal" --deadline 2 \
    > /dev/null 2> "$work/minimal.err" || status=$?
if [ "$status" -ne 1 ] || ! grep -q "did not say hello" "$work/minimal.err"; then
    echo "FAIL: a firmware that does not speak the protocol: exit $status, $(cat "$work/minimal.err")" >&2
    exit 1
fi
echo "ok: a firmware that does not speak the protocol (minimal): exit 1, \"did not say hello\""
