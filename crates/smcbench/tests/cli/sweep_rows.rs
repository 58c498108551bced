//! End to end: an edited `results.csv` row with a value the tool never writes is refused by
//! `sweep --resume` and by `merge`, naming the file, line and column, and changes nothing
//! (the full table of corruptions runs in-process: smcbench-analysis/tests/sweep_rows.rs).

use std::path::Path;

use crate::common::*;

/// `sweep` of 2 cells × 2 seeds on a 0.2 s run into `d/out`, plus `extra`.
fn args(out: &str, extra: &[&str]) -> Vec<String> {
    let mut v: Vec<String> = [
        "sweep",
        "--param",
        "controller.beta1=0.6,0.8",
        "--seeds",
        "2",
        "--out",
        out,
        "--set",
        "duration=0.2",
        "--set",
        "metrics.steady_from=0.1",
        "--set",
        "metrics.band=0.5",
    ]
    .map(String::from)
    .to_vec();
    v.extend(extra.iter().map(|s| s.to_string()));
    v
}

fn run(d: &Path, a: &[String]) -> std::process::Output {
    let a: Vec<&str> = a.iter().map(String::as_str).collect();
    run_in(d, &a)
}

/// `text` with field `col` of data row `row` (0-based) set to `value`; returns the text and
/// the 1-based column.
fn with_field(text: &str, row: usize, col: &str, value: &str) -> (String, usize) {
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let i = lines[0].split(',').position(|h| h == col).unwrap();
    let mut f: Vec<String> = lines[row + 1].split(',').map(String::from).collect();
    f[i] = value.to_string();
    lines[row + 1] = f.join(",");
    (lines.join("\n") + "\n", i + 1)
}

#[test]
fn resume_refuses_an_energy_of_nan_naming_line_and_column() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let a = args("o", &[]);
    let o = run(d, &a);
    assert!(o.status.success(), "{}", stderr(&o));
    let good = std::fs::read_to_string(d.join("o/results.csv")).unwrap();
    let cells = std::fs::read(d.join("o/cells.csv")).unwrap();
    let (bad, c) = with_field(&good, 1, "energy", "NaN");
    std::fs::write(d.join("o/results.csv"), &bad).unwrap();
    let mut resume = a.clone();
    resume.push("--resume".into());
    let o = run(d, &resume);
    assert_bad_input(
        &o,
        &[
            &format!("results.csv line 3, column {c} (energy)"),
            "energy = NaN is not a finite number",
        ],
    );
    assert_eq!(
        std::fs::read_to_string(d.join("o/results.csv")).unwrap(),
        bad
    );
    assert_eq!(
        std::fs::read(d.join("o/cells.csv")).unwrap(),
        cells,
        "cells.csv kept"
    );
}

#[test]
fn merge_refuses_a_settling_time_beyond_t_naming_line_and_column() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    for (name, shard) in [("s1", "1/2"), ("s2", "2/2")] {
        let o = run(d, &args(name, &["--shard", shard]));
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let good = std::fs::read_to_string(d.join("s2/results.csv")).unwrap();
    let (bad, c) = with_field(&good, 0, "settling_time", "0.5");
    std::fs::write(d.join("s2/results.csv"), bad).unwrap();
    let o = run_in(d, &["merge", "s1", "s2", "--out", "m"]);
    assert_bad_input(
        &o,
        &[
            &format!("s2/results.csv line 2, column {c} (settling_time)"),
            "settling_time = 0.5 is out of range: allowed 0 ..= T = 0.2",
        ],
    );
    assert!(!d.join("m/results.csv").exists(), "no merged rows written");
    assert!(!d.join("m/cells.csv").exists());
}
