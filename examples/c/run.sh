#!/usr/bin/env bash
# Builds the C closed loop against the static library, runs it in f64 and f32, and checks
# that the controller's outputs over the run equal, bit for bit, the Rust core driven by the
# same error sequence. Exits non-zero on any build error or mismatch.
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
cd "$root"
target="${CARGO_TARGET_DIR:-$root/target}"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT

echo "== static library and the Rust replay"
timeout 900 cargo build --release -p smcbench-ffi --lib --example replay
lib="$target/release/libsmcbench_ffi.a"
replay="$target/release/examples/replay"

echo "== cc: the C closed loop against include/smcbench.h and $lib"
# the libraries Rust's std needs on Linux (rustc --print native-static-libs)
timeout 120 cc -std=c99 -O2 -Wall -Wextra -Werror -pedantic -Iinclude examples/c/closed_loop.c \
    "$lib" -lm -lpthread -ldl -o "$work/closed_loop"

echo "== the README's minimal C program, built with exactly the README's flags"
timeout 120 cc examples/c/minimal.c -Iinclude "$lib" -lm -lpthread -ldl -o "$work/minimal"
timeout 60 "$work/minimal"

status=0
for p in f64 f32; do
    echo "== $p: C closed loop, then the Rust core on the C program's error sequence"
    timeout 120 "$work/closed_loop" "$p" > "$work/c-$p.txt"
    timeout 120 "$replay" "$p" < "$work/c-$p.txt" > "$work/rust-$p.txt"
    n=$(wc -l < "$work/c-$p.txt")
    if [ "$n" -lt 10000 ]; then
        echo "FAIL: $p: the C program logged $n samples, expected 10000" >&2
        status=1
    elif cmp "$work/c-$p.txt" "$work/rust-$p.txt"; then
        echo "ok: $p: $n samples, C outputs == Rust core outputs, bit for bit"
    else
        echo "FAIL: $p: C and Rust outputs differ; first differing lines:" >&2
        diff "$work/c-$p.txt" "$work/rust-$p.txt" | head -6 >&2 || true
        status=1
    fi
done
exit $status
