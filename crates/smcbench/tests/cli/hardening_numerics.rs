//! No wrong numbers from diverged simulations or extreme design inputs: a run whose state
//! goes non-finite says so (and exits 3 unless `--allow-diverged`), compare finishes and
//! fails the findings of a diverged controller, and design/chatter answer finite numbers or
//! refuse the input.

use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use crate::common::*;

/// Runs `cmd` and kills it if it has not finished after `limit`.
fn run_with_timeout(mut cmd: Command, limit: Duration) -> Output {
    let mut child = cmd
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary runs");
    let start = Instant::now();
    loop {
        if child.try_wait().expect("wait").is_some() {
            return child.wait_with_output().expect("output");
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{cmd:?} did not finish within {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
}

fn json(o: &Output) -> serde_json::Value {
    serde_json::from_slice(&o.stdout)
        .unwrap_or_else(|e| panic!("stdout is not JSON ({e}): {}", stdout(o)))
}

const DIVERGING: [&str; 6] = [
    "disturbance.viscous=2e4",
    "plant.mass=1e-5",
    "plant.gravity=1e308",
    "plant.gravity=-1e308",
    "disturbance.cogging_period=1e-310",
    "disturbance.viscous=1e308",
];

#[test]
fn diverged_run_is_never_reported_as_settled() {
    let dir = tempfile::tempdir().unwrap();
    for set in DIVERGING {
        let o = run_in(dir.path(), &["run", "--set", set, "--json"]);
        let err = stderr(&o);
        // the values may also be refused as bad input (exit 2) by scenario validation
        if o.status.code() == Some(2) {
            assert_bad_input(&o, &[]);
            continue;
        }
        assert_eq!(o.status.code(), Some(3), "{set}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{set}: {err}");
        assert!(
            err.starts_with("smcbench: error: the simulation diverged")
                && err.contains("t = ")
                && err.contains("--allow-diverged"),
            "{set}: {err}"
        );
        let v = json(&o);
        let t = v["diverged_at"].as_f64().expect("diverged_at is a number");
        assert!(t.is_finite() && (0.0..=v["duration"].as_f64().unwrap()).contains(&t));
        for key in [
            "settling_time",
            "ss_rms",
            "ss_max",
            "ss_rms_measured",
            "ss_max_measured",
            "final_error",
            "chatter_freq",
            "chatter_amp",
        ] {
            assert!(v[key].is_null(), "{set}: {key} = {}", v[key]);
        }
        // --allow-diverged: the same summary, exit 0
        let a = run_in(
            dir.path(),
            &["run", "--set", set, "--json", "--allow-diverged"],
        );
        assert_eq!(a.status.code(), Some(0), "{set}: {}", stderr(&a));
        assert_eq!(json(&a), v);
    }
}

#[test]
fn diverged_run_table_names_the_time_and_exits_3() {
    let dir = tempfile::tempdir().unwrap();
    let o = run_in(dir.path(), &["run", "--set", "disturbance.viscous=2e4"]);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    assert!(stdout(&o).contains("DIVERGED"), "{}", stdout(&o));
    let a = run_in(
        dir.path(),
        &[
            "run",
            "--set",
            "disturbance.viscous=2e4",
            "--allow-diverged",
        ],
    );
    assert_eq!(a.status.code(), Some(0));
    assert!(stderr(&a).is_empty(), "{}", stderr(&a));
}

#[test]
fn finite_run_has_no_diverged_at_key() {
    let dir = tempfile::tempdir().unwrap();
    let o = run_in(dir.path(), &["run", "--json"]);
    assert!(o.status.success());
    let v = json(&o);
    assert!(v.get("diverged_at").is_none());
    assert!(v["ss_rms"].as_f64().is_some() && v["settling_time"].as_f64().is_some());
}

#[test]
fn huge_reference_gives_finite_steady_state_numbers() {
    // |x − x_r| ≈ 1e300: the sum of squares overflows, the RMS must not
    let dir = tempfile::tempdir().unwrap();
    let o = run_in(dir.path(), &["run", "--set", "reference=1e300", "--json"]);
    if o.status.code() == Some(2) {
        return assert_bad_input(&o, &["reference"]);
    }
    assert!(o.status.success(), "{}", stderr(&o));
    let v = json(&o);
    assert!(v["settling_time"].is_null());
    let rms = v["ss_rms"].as_f64().expect("ss_rms is a number");
    assert!((rms / 1e300 - 1.0).abs() < 1e-9, "{rms}");
    assert_eq!(v["ss_max"].as_f64(), Some(1e300));
}

#[test]
fn compare_with_a_diverged_run_finishes_and_fails_its_findings() {
    for set in ["disturbance.viscous=2e4", "plant.mass=1e-5"] {
        let dir = tempfile::tempdir().unwrap();
        let mut cmd = bin();
        cmd.current_dir(dir.path()).args([
            "compare",
            "--set",
            set,
            "--no-robustness",
            "--json",
            "--out",
            "out",
        ]);
        let o = run_with_timeout(cmd, Duration::from_secs(60));
        assert_eq!(o.status.code(), Some(0), "{set}: {}", stderr(&o));
        let err = stderr(&o);
        assert!(
            err.contains("diverged") && err.contains("t = "),
            "{set}: {err}"
        );
        let v = json(&o);
        let findings = v["findings"].as_array().unwrap();
        assert_eq!(findings.len(), 5);
        for f in findings {
            assert_eq!(f["holds"], false, "{set}: {f}");
            assert_eq!(f["share"].as_f64(), Some(0.0), "{set}: {f}");
        }
        for (name, r) in v["runs"].as_object().unwrap() {
            if r.get("diverged_at").is_some() {
                assert!(r["settling_time"].is_null(), "{name}");
                assert_eq!(v["settled"][name].as_u64(), Some(0), "{name}");
            }
        }
        // the outputs are written
        for f in ["summary.json", "report.html", "position.png", "phase.svg"] {
            assert!(dir.path().join("out").join(f).is_file(), "{set}: {f}");
        }
    }
}

#[test]
fn compare_statistics_over_diverged_seeds_hold_no_nan() {
    let dir = tempfile::tempdir().unwrap();
    let mut cmd = bin();
    cmd.current_dir(dir.path()).args([
        "compare",
        "--set",
        "disturbance.viscous=2e4",
        "--seeds",
        "3",
        "--no-robustness",
        "--json",
        "--out",
        "out",
    ]);
    let o = run_with_timeout(cmd, Duration::from_secs(120));
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let v = json(&o);
    for (name, per) in v["statistics"].as_object().unwrap() {
        for (metric, st) in per.as_object().unwrap() {
            if st.is_null() {
                continue;
            }
            for (k, x) in st.as_object().unwrap() {
                assert!(x.is_number(), "{name} {metric} {k} = {x}");
            }
        }
        // a diverged run has no settling time: none of its seeds counts as settled
        assert!(
            per["settling_time"].is_null(),
            "{name}: {}",
            per["settling_time"]
        );
    }
}

#[test]
fn sweep_rows_carry_diverged_at_and_cells_do_not_count_them_settled() {
    let dir = tempfile::tempdir().unwrap();
    let o = run_in(
        dir.path(),
        &[
            "sweep",
            "--param",
            "disturbance.viscous=0,2e4",
            "--seeds",
            "2",
            "--out",
            "sw",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let mut rd = csv::Reader::from_path(dir.path().join("sw/results.csv")).unwrap();
    let h = rd.headers().unwrap().clone();
    let col = |name: &str| h.iter().position(|c| c == name).unwrap();
    let (visc, div, settle) = (
        col("disturbance.viscous"),
        col("diverged_at"),
        col("settling_time"),
    );
    let mut seen = 0;
    for r in rd.records() {
        let r = r.unwrap();
        if r[visc].parse::<f64>().unwrap() > 0.0 {
            assert!(r[div].parse::<f64>().unwrap() > 0.0, "{r:?}");
            assert!(r[settle].is_empty(), "{r:?}");
            seen += 1;
        } else {
            assert!(r[div].is_empty(), "{r:?}");
        }
    }
    assert_eq!(seen, 2);
    let mut rd = csv::Reader::from_path(dir.path().join("sw/cells.csv")).unwrap();
    let h = rd.headers().unwrap().clone();
    let col = |name: &str| h.iter().position(|c| c == name).unwrap();
    let (visc, settled, div) = (
        col("disturbance.viscous"),
        col("settled"),
        col("diverged_at_mean"),
    );
    for r in rd.records() {
        let r = r.unwrap();
        if r[visc].parse::<f64>().unwrap() > 0.0 {
            assert_eq!(&r[settled], "0", "{r:?}");
            assert!(r[div].parse::<f64>().unwrap() > 0.0, "{r:?}");
        } else {
            assert_eq!(&r[settled], "2", "{r:?}");
        }
    }
}

/// Every number in `v` (recursively).
fn numbers(v: &serde_json::Value, path: &str, out: &mut Vec<(String, f64)>) {
    match v {
        serde_json::Value::Number(n) => out.push((path.into(), n.as_f64().unwrap())),
        serde_json::Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                numbers(x, &format!("{path}[{i}]"), out);
            }
        }
        serde_json::Value::Object(o) => {
            for (k, x) in o {
                numbers(x, &format!("{path}.{k}"), out);
            }
        }
        _ => {}
    }
}

/// Keys that are numbers whenever the command answers (NaN and ∞ serialize as null).
const DESIGN_NUMBERS: [&str; 7] = [
    "ratio",
    "u",
    "d",
    "beta1",
    "beta2",
    "beta1_min_j_hat",
    "j_hat_min",
];

fn assert_finite_or_refused(o: &Output, always: &[&str], what: &str) -> bool {
    if o.status.code() == Some(2) {
        assert_bad_input(o, &[]);
        return false;
    }
    assert!(o.status.success(), "{what}: {}", stderr(o));
    let v = json(o);
    let mut all = Vec::new();
    numbers(&v, "", &mut all);
    for (p, x) in &all {
        assert!(x.is_finite(), "{what}: {p} = {x}");
    }
    for k in always {
        assert!(v[*k].is_number(), "{what}: {k} = {}", v[*k]);
    }
    true
}

#[test]
fn design_json_never_holds_nan_or_inf() {
    let dir = tempfile::tempdir().unwrap();
    let extremes = [
        "5e-324",
        "1e-310",
        "1e-300",
        "9.9e-301",
        "1e-17",
        "0.999999999",
        "0.9999999991",
        "0.9999999999999999",
        "1e300",
    ];
    let mut answered = 0;
    for r in extremes {
        let o = run_in(dir.path(), &["design", &format!("--ratio={r}"), "--json"]);
        if assert_finite_or_refused(&o, &DESIGN_NUMBERS, r) {
            answered += 1;
            let v = json(&o);
            let w = &v["alpha_window"];
            assert!(w[0].is_number() && w[1].is_number(), "{r}: alpha_window");
        }
    }
    assert!(answered >= 3, "{answered}");
    // the reproducer is refused, naming the input and the range
    assert_bad_input(
        &run_in(dir.path(), &["design", "--ratio=5e-324"]),
        &["ratio", "5e-324", "1e-300"],
    );
    for b in [
        "5e-324",
        "-0.9999999999999999",
        "0.9999999999999999",
        "1e-300",
    ] {
        for flag in ["--beta1", "--beta2", "--jhat-max"] {
            let o = run_in(
                dir.path(),
                &["design", "--ratio=0.3", &format!("{flag}={b}"), "--json"],
            );
            assert_finite_or_refused(&o, &DESIGN_NUMBERS, &format!("{flag}={b}"));
        }
    }
}

#[test]
fn chatter_json_never_holds_nan_or_inf() {
    let dir = tempfile::tempdir().unwrap();
    let always = [
        "omega",
        "freq_hz",
        "amplitude_paper",
        "amplitude",
        "on_fraction",
    ];
    let mut answered = 0;
    for lag in [
        "5e-324", "1e-310", "1e-300", "1e-13", "1e-12", "0.0012", "1e3", "1001", "1e300",
    ] {
        for (b1, b2) in [
            ("0.85", "0.1"),
            ("0.5", "-0.4999999999999"),
            ("0.9999999999999999", "0"),
        ] {
            let o = run_in(
                dir.path(),
                &[
                    "chatter",
                    "--beta1",
                    b1,
                    "--beta2",
                    b2,
                    &format!("--lag={lag}"),
                    "--json",
                ],
            );
            answered += assert_finite_or_refused(&o, &always, lag) as usize;
        }
    }
    assert!(answered >= 6, "{answered}");
    for (flag, v) in [
        ("--gain", "1e300"),
        ("--amplitude", "5e-324"),
        ("--gain", "1e-300"),
    ] {
        let o = run_in(
            dir.path(),
            &[
                "chatter", "--beta1", "0.85", "--beta2", "0.1", "--lag", "0.0012", flag, v,
                "--json",
            ],
        );
        assert_finite_or_refused(&o, &always, flag);
    }
    assert_bad_input(
        &run_in(
            dir.path(),
            &[
                "chatter",
                "--beta1",
                "0.85",
                "--beta2",
                "0.1",
                "--lag=1e300",
            ],
        ),
        &["lag = 1e300", "1e3"],
    );
}
