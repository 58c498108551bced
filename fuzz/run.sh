#!/usr/bin/env bash
# Coverage-guided fuzzing of every file and argument parser smcbench reads, with libFuzzer
# (the libfuzzer-sys crate, the engine behind cargo-fuzz), built with the same
# instrumentation cargo-fuzz uses (SanitizerCoverage: 8-bit counters, PC table, comparison
# tracing) plus debug assertions and overflow checks, on the stable toolchain.
#
#   FUZZ_JOBS=2 fuzz/run.sh [SECONDS_PER_TARGET] [TARGET…]   (default: 25 s each, every target, 1 at a time)
#
# Targets (fuzz/fuzz_targets/): scenario (TOML + --set), scenario_json (summary.json as a
# scenario), param (--param specs and the grid), sweep_store (results.csv beside a manifest
# through finalize and merge), manifest (manifest.json through resume and merge), rig_log
# (experiment logs with --columns/--scale through replay), roundtrip (a scenario TOML written
# out as every artifact kind and loaded back through the one rerun loader, Invocation).
# The committed seeds are in fuzz/corpus/TARGET; what the run adds goes to a temporary
# directory (FUZZ_WORK, default a new one), so the checkout stays clean. A crash stops the
# run with the input saved under FUZZ_WORK/artifacts/TARGET/ and exit 1.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
secs="${1:-25}"
shift || true
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
    targets=(scenario scenario_json param sweep_store manifest rig_log roundtrip)
fi
work="${FUZZ_WORK:-$(mktemp -d -t smcbench-fuzz.XXXXXX)}"
host="$(rustc -vV | sed -n 's/^host: //p')"

# --target keeps build scripts and proc macros uninstrumented, as cargo-fuzz does
export RUSTFLAGS="-Cpasses=sancov-module -Cllvm-args=-sanitizer-coverage-level=4 \
-Cllvm-args=-sanitizer-coverage-inline-8bit-counters -Cllvm-args=-sanitizer-coverage-pc-table \
-Cllvm-args=-sanitizer-coverage-trace-compares --cfg fuzzing -Cdebug-assertions -Coverflow-checks"
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$here/target}"
build_status=0
timeout 1200 cargo build --release --locked --manifest-path "$here/Cargo.toml" --target "$host" \
    $(printf -- '--bin %s ' "${targets[@]}") || build_status=$?
if [ "$build_status" -ne 0 ]; then
    if [ "$build_status" -eq 124 ]; then
        echo "fuzz: building the targets took over 1200 s; stopped" >&2
    else
        echo "fuzz: building the targets failed (exit $build_status)" >&2
    fi
    exit 1
fi

# FUZZ_JOBS targets at a time (default 1; CI runs 2, one a core): each still fuzzes for
# SECONDS_PER_TARGET of its own
jobs="${FUZZ_JOBS:-1}"
fuzz_one() {
    local t=$1
    mkdir -p "$work/corpus/$t" "$work/artifacts/$t"
    # -timeout: an input taking over 10 s is a hang; -rss_limit_mb: over 2 GB is a leak
    timeout $((secs + 120)) "$CARGO_TARGET_DIR/$host/release/$t" \
        -max_total_time="$secs" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
        -artifact_prefix="$work/artifacts/$t/" "$work/corpus/$t" "$here/corpus/$t" \
        > "$work/$t.log" 2>&1
}
report() {
    local t=$1 status=$2
    printf '\n== fuzz %s for %s s\n' "$t" "$secs"
    grep -E '^(#[0-9]+[[:space:]]+(INITED|DONE)|Done |stat::number_of_executed_units|stat::peak_rss_mb|SUMMARY)|panicked at' \
        "$work/$t.log" || true
    if [ "$status" -ne 0 ] || [ -n "$(ls -A "$work/artifacts/$t")" ]; then
        tail -40 "$work/$t.log" >&2
        echo "fuzz $t FAILED (exit $status); inputs in $work/artifacts/$t/" >&2
        ls -l "$work/artifacts/$t" >&2 || true
        return 1
    fi
}
failed=0
for ((k = 0; k < ${#targets[@]}; k += jobs)); do
    batch=("${targets[@]:k:jobs}")
    pids=()
    for t in "${batch[@]}"; do
        fuzz_one "$t" &
        pids+=($!)
    done
    for n in "${!batch[@]}"; do
        status=0
        wait "${pids[$n]}" || status=$?
        report "${batch[$n]}" "$status" || failed=1
    done
    [ "$failed" -eq 0 ] || exit 1
done
echo "fuzzing passed: ${targets[*]} (${secs} s each), 0 crashes"
