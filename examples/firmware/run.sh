#!/usr/bin/env bash
# Runs the f32 ES-SOSMC loop on an emulated Cortex-M4F (QEMU mps2-an386) over the recorded
# error sequence errors.txt and checks that every output equals, bit for bit, the host's f32
# core on the same sequence; then reports the controller's size and instruction count.
# Installs what it needs (QEMU from Debian, the Rust target) with timeouts. Exits non-zero on
# any failure or mismatch.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
host_target="${CARGO_TARGET_DIR:-$root/target}"
fw_target="$host_target/firmware"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT

echo "== tools"
if ! command -v qemu-system-arm > /dev/null; then
    sudo=""
    [ "$(id -u)" -eq 0 ] || sudo="sudo"
    timeout 600 $sudo apt-get update -q || true
    DEBIAN_FRONTEND=noninteractive timeout 600 $sudo apt-get install -y -q qemu-system-arm
fi
qemu-system-arm --version | head -1
timeout 300 rustup target add thumbv7em-none-eabihf
# llvm-size/llvm-nm/llvm-objdump for the size report (optional)
timeout 300 rustup component add llvm-tools > /dev/null 2>&1 || true
llvm="$(rustc --print sysroot)/lib/rustlib/$(rustc -vV | sed -n 's/^host: //p')/bin"

echo "== host: the f32 core on the recorded errors (crates/smcbench-ffi example replay)"
(cd "$root" && CARGO_TARGET_DIR="$host_target" timeout 900 cargo build --release -p smcbench-ffi --example replay)
timeout 120 "$host_target/release/examples/replay" f32 < "$here/errors.txt" > "$work/host.txt"

echo "== firmware: thumbv7em-none-eabihf"
(cd "$here" && CARGO_TARGET_DIR="$fw_target" timeout 900 cargo build --release)
elf="$fw_target/thumbv7em-none-eabihf/release/smcbench-firmware"

echo "== QEMU mps2-an386 (Cortex-M4F), semihosting, -icount shift=0"
timeout 300 qemu-system-arm -machine mps2-an386 -cpu cortex-m4 -nographic \
    -semihosting-config enable=on,target=native -icount shift=0 -kernel "$elf" \
    > "$work/target.txt"
grep '^#' "$work/target.txt" || true
if grep -q '^# FAIL' "$work/target.txt"; then
    echo "FAIL: the firmware reported a failure" >&2
    exit 1
fi
grep -v '^#' "$work/target.txt" > "$work/outputs.txt"
n=$(wc -l < "$work/outputs.txt")
if [ "$n" -ne "$(wc -l < "$here/errors.txt")" ]; then
    echo "FAIL: the firmware printed $n outputs for $(wc -l < "$here/errors.txt") errors" >&2
    exit 1
fi
if ! cmp "$work/outputs.txt" "$work/host.txt"; then
    echo "FAIL: target and host f32 outputs differ; first differing lines:" >&2
    diff "$work/outputs.txt" "$work/host.txt" | head -6 >&2 || true
    exit 1
fi
echo "ok: $n samples, Cortex-M4F outputs == host f32 outputs, bit for bit"

echo "== the README's minimal no_std program (src/bin/minimal.rs) under QEMU"
timeout 120 qemu-system-arm -machine mps2-an386 -cpu cortex-m4 -nographic \
    -semihosting-config enable=on,target=native \
    -kernel "$fw_target/thumbv7em-none-eabihf/release/minimal"

echo "== cost of one update"
grep '^# samples' "$work/target.txt" | awk '{
    for (i = 1; i <= NF; i++) {
        if ($i == "timed") n = $(i + 1);
        if ($i == "updates:") upd = $(i + 1);
        if ($i == "baseline") base = $(i + 2);
        if ($i == "slowest") worst = $(i + 2);
        if ($i == "calibration") { cal = $(i + 1); calt = $(i + 3) }
    }
    ipt = cal / calt;
    mean = (upd - base) * ipt / n;
    printf "instructions per update: mean %.0f, slowest <= %.0f (%.1f instructions per SysTick tick)\n", mean, (worst + 1) * ipt, ipt;
    # a Cortex-M4F retires most instructions in 1 cycle (loads 2, taken branches 2-4, vdiv 14)
    printf "at 168 MHz and 10 kHz (16800 cycles per period), at 1 to 3 cycles per instruction: mean %.1f-%.1f %%, slowest %.1f-%.1f %% of the period\n", 100 * mean / 16800, 300 * mean / 16800, 100 * (worst + 1) * ipt / 16800, 300 * (worst + 1) * ipt / 16800;
}'
if [ -x "$llvm/llvm-nm" ]; then
    "$llvm/llvm-size" "$elf"
    size=$("$llvm/llvm-nm" -S --defined-only "$elf" | awk '$4 == "smc_update_f32" { print $2 }')
    echo "smc_update_f32 (the whole loop update, inlined): $((16#$size)) bytes of flash"
    if "$llvm/llvm-nm" "$elf" | grep -q '__aeabi_d'; then
        echo "note: software double routines are linked:"; "$llvm/llvm-nm" "$elf" | grep '__aeabi_d'
    else
        echo "no software double routine (__aeabi_d*) in the firmware"
    fi
fi

echo "== the C library for thumbv7em-none-eabihf: builds, and links no panic path"
(cd "$root" && CARGO_TARGET_DIR="$host_target" timeout 900 cargo build --release -p smcbench-ffi \
    --target thumbv7em-none-eabihf)
lib="$host_target/thumbv7em-none-eabihf/release/libsmcbench_ffi.a"
if [ -x "$llvm/llvm-ar" ]; then
    mkdir "$work/ar"
    (cd "$work/ar" && "$llvm/llvm-ar" x "$lib")
    for sym in smc_loop_update_f32 smc_loop_init_f32; do
        size=$("$llvm/llvm-nm" -S --defined-only "$work"/ar/smcbench_ffi*.o | awk -v s="$sym" '$4 == s { print $2 }')
        echo "C library $sym: $((16#$size)) bytes of flash"
    done
    if "$llvm/llvm-nm" -u "$work"/ar/smcbench_ffi*.o | grep -i panicking; then
        echo "FAIL: the C library's entry points reference a panic routine" >&2
        exit 1
    fi
    echo "no panic routine referenced by the C library's entry points"
fi
