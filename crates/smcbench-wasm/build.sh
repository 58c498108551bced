#!/usr/bin/env bash
# Rebuilds the tuner's wasm module, crates/smcbench/assets/tuner.wasm, which the smcbench
# binary embeds (`smcbench tuner`). Run it after changing the simulator, the analysis or this
# crate:  crates/smcbench-wasm/build.sh
# With --check it builds into a temporary file and fails when that differs from the
# committed module (CI). The bytes do not depend on the checkout path or the user
# (--remap-path-prefix), only on the toolchain and the sources.
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
cd "$root"
timeout 300 rustup target add wasm32-unknown-unknown > /dev/null 2>&1 \
    || rustup target list --installed | grep -qx wasm32-unknown-unknown
target="${CARGO_TARGET_DIR:-$root/target}"
cargo_home="${CARGO_HOME:-$HOME/.cargo}"
RUSTFLAGS="--remap-path-prefix=$root=/smcbench --remap-path-prefix=$cargo_home=/cargo --remap-path-prefix=$HOME=/home" \
    timeout 1200 cargo build --offline --locked -q -p smcbench-wasm --lib \
    --target wasm32-unknown-unknown --profile wasm
built="$target/wasm32-unknown-unknown/wasm/smcbench_wasm.wasm"
committed=crates/smcbench/assets/tuner.wasm
if [ "${1:-}" = "--check" ]; then
    if cmp -s "$built" "$committed"; then
        echo "tuner.wasm: the committed module is what this checkout builds ($(wc -c < "$built") bytes)"
    else
        echo "tuner.wasm differs from a fresh build: run crates/smcbench-wasm/build.sh and commit it" >&2
        exit 1
    fi
else
    cp "$built" "$committed"
    echo "wrote $committed ($(wc -c < "$committed") bytes)"
fi
