#!/usr/bin/env bash
# Regenerates include/smcbench.h with cbindgen and fails when the committed header differs.
#   crates/smcbench-ffi/check-header.sh           check (CI)
#   crates/smcbench-ffi/check-header.sh --write   regenerate in place
set -euo pipefail
cd "$(dirname "$0")/../.."
if ! command -v cbindgen > /dev/null; then
    echo "check-header: cbindgen not found (install: timeout 900 cargo install cbindgen --version 0.29.0 --locked)" >&2
    exit 2
fi
if [ "$(cbindgen --version)" != "cbindgen 0.29.0" ]; then
    echo "check-header: $(cbindgen --version) found; the header is pinned to cbindgen 0.29.0 (install: timeout 900 cargo install cbindgen --version 0.29.0 --locked --force)" >&2
    exit 2
fi
out=$(mktemp)
trap 'rm -f "$out"' EXIT
timeout 300 cbindgen --quiet --config crates/smcbench-ffi/cbindgen.toml \
    --crate smcbench-ffi --output "$out" crates/smcbench-ffi
if [ "${1:-}" = "--write" ]; then
    mkdir -p include
    cp "$out" include/smcbench.h
    echo "include/smcbench.h written"
elif ! diff -u include/smcbench.h "$out"; then
    echo "check-header: include/smcbench.h is out of date: run crates/smcbench-ffi/check-header.sh --write" >&2
    exit 1
else
    echo "include/smcbench.h is up to date"
fi
