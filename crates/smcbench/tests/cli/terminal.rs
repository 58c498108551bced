//! What the terminal shows: tables fit the width, flags, plural counts, help without a
//! command.

use std::process::Output;

use crate::common::*;

const ALL: &str = "tsm,es-sosmc,sosmc,twisting,super-twisting,smc1,pd";

/// `smcbench args…` in a fresh directory, with `$COLUMNS` set to `columns` (or unset).
fn with_columns(columns: Option<&str>, args: &[&str]) -> Output {
    let dir = tempfile::tempdir().unwrap();
    let mut c = bin();
    c.current_dir(dir.path()).args(args);
    match columns {
        Some(v) => c.env("COLUMNS", v),
        None => c.env_remove("COLUMNS"),
    };
    c.output().expect("the binary runs")
}

fn widest(text: &str) -> usize {
    text.lines().map(|l| l.chars().count()).max().unwrap_or(0)
}

#[test]
fn a_seven_controller_compare_fits_columns_else_100_when_piped() {
    let args = [
        "compare",
        "--controllers",
        ALL,
        "--seeds",
        "3",
        "--no-robustness",
    ];
    for (columns, limit) in [(Some("80"), 80), (Some("100"), 100), (None, 100)] {
        let o = with_columns(columns, &args);
        assert!(o.status.success(), "{}", stderr(&o));
        let out = stdout(&o);
        assert!(
            widest(&out) <= limit,
            "COLUMNS={columns:?}: {} columns wide:\n{out}",
            widest(&out)
        );
        // every controller and every statistic is still there
        for name in ALL.split(',') {
            assert!(out.contains(name), "{name} missing:\n{out}");
        }
        assert!(out.contains("95 % CI of the mean"));
    }
    // a wide terminal gets the side-by-side tables on one block each
    let o = with_columns(Some("400"), &args);
    let out = stdout(&o);
    let header = out
        .lines()
        .find(|l| l.starts_with("metric (seed 1)"))
        .unwrap();
    assert!(header.ends_with("pd"), "{header}");
    assert_eq!(out.matches("metric (seed 1)").count(), 1);
}

#[test]
fn a_constant_metric_prints_std_zero() {
    let o = with_columns(Some("200"), &["compare", "--seeds", "3", "--no-robustness"]);
    let out = stdout(&o);
    // TSM is always on: on_fraction is 1 on every seed
    let row = out
        .lines()
        .filter(|l| l.starts_with("on_fraction"))
        .nth(1)
        .unwrap();
    assert!(row.contains("1.000 ± 0 [1.000, 1.000]"), "{row}");
    assert!(!out.contains("e-16") && !out.contains("e-17"), "{out}");
}

#[test]
fn counts_are_pluralized_and_the_rate_is_per_second() {
    let o = with_columns(None, &["compare", "--no-robustness"]);
    assert!(stdout(&o).contains("compare: scenario \"paper-default\", 1 seed from 1"));
    let o = with_columns(
        None,
        &[
            "sweep",
            "--param",
            "controller.beta1=0.7,0.8",
            "--seeds",
            "1",
            "--threads",
            "1",
            "--out",
            "s",
            "--set",
            "duration=0.1",
            "--set",
            "metrics.steady_from=0.05",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(
        out.contains("2 cells x 1 seed = 2 runs; 2 runs simulated now in "),
        "{out}"
    );
    assert!(
        out.contains(" runs/s on 1 thread), 0 were already done"),
        "{out}"
    );
}

#[test]
fn the_sweep_rate_counts_only_simulated_runs() {
    // β₂ = 0.95 > β₁: refused by validation, listed apart, not in runs/s
    let o = with_columns(
        None,
        &[
            "sweep",
            "--param",
            "controller.beta2=0.1,0.95",
            "--seeds",
            "3",
            "--threads",
            "1",
            "--out",
            "s",
            "--set",
            "duration=0.1",
            "--set",
            "metrics.steady_from=0.05",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(
        out.contains("2 cells x 3 seeds = 6 runs; 3 runs simulated now in "),
        "{out}"
    );
    assert!(
        out.contains(" thread), 3 runs refused by validation, 0 were already done"),
        "{out}"
    );
}

#[test]
fn the_run_table_flags_a_chattering_peak_at_the_band_edge() {
    // with the paper's sensor noise the steady-state peak sits at the 10 Hz edge
    let o = with_columns(None, &["run"]);
    let out = stdout(&o);
    let freq = out.lines().find(|l| l.starts_with("chatter_freq")).unwrap();
    assert!(freq.contains("(edge*)"), "{freq}");
    assert!(out.contains("* chatter_at_edge:"), "{out}");
    assert!(widest(&out) <= 100, "{out}");
    // without noise TSM chatters well above it: no flag
    let o = with_columns(
        None,
        &["run", "--controller", "tsm", "--set", "sensor.noise_std=0"],
    );
    let out = stdout(&o);
    assert!(!out.contains("edge*"), "{out}");
}

#[test]
fn smcbench_without_a_command_prints_the_help_and_exits_2() {
    let o = with_columns(None, &[]);
    assert_eq!(o.status.code(), Some(2));
    let err = stderr(&o);
    assert!(err.contains("Usage: smcbench <COMMAND>"), "{err}");
    assert!(err.contains("compare"), "{err}");
    assert!(o.stdout.is_empty());
}
