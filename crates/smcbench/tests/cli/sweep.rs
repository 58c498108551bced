//! `smcbench sweep` and `smcbench merge`: kill and resume a real process, shards, threads.

use std::collections::BTreeSet;
use std::path::Path;
use std::time::{Duration, Instant};

use crate::common::*;

const SHORT: [&str; 4] = ["--set", "duration=0.1", "--set", "metrics.steady_from=0.05"];

fn grid(out: &str, extra: &[&str]) -> Vec<String> {
    let mut v: Vec<String> = [
        "sweep",
        "--param",
        "controller.beta1=0.6:0.9:12",
        "--param",
        "controller.beta2=0:0.5:12",
        "--seeds",
        "4",
        "--out",
        out,
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    v.extend(SHORT.iter().map(|s| s.to_string()));
    v.extend(extra.iter().map(|s| s.to_string()));
    v
}

fn rows(dir: &Path) -> (String, BTreeSet<String>) {
    let text = std::fs::read_to_string(dir.join("results.csv")).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().to_string();
    let all: Vec<String> = lines.map(String::from).collect();
    let set: BTreeSet<String> = all.iter().cloned().collect();
    assert_eq!(set.len(), all.len(), "no duplicate rows");
    (header, set)
}

fn run_args(dir: &Path, args: &[String]) -> std::process::Output {
    let a: Vec<&str> = args.iter().map(String::as_str).collect();
    run_in(dir, &a)
}

#[test]
fn killed_sweep_resumes_to_the_same_rows_as_an_uninterrupted_one() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // uninterrupted reference, on one thread
    let o = run_args(d, &grid("full", &["--threads", "1"]));
    assert!(o.status.success(), "{}", stderr(&o));
    let (h_full, full) = rows(&d.join("full"));
    assert_eq!(full.len(), 576);
    // a real process, killed once some rows are on disk
    let args = grid("killed", &["--threads", "2"]);
    let mut child = bin()
        .current_dir(d)
        .args(&args)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let results = d.join("killed/results.csv");
    let t0 = Instant::now();
    loop {
        let n = std::fs::read_to_string(&results)
            .map(|t| t.lines().count())
            .unwrap_or(0);
        if n > 40 || t0.elapsed() > Duration::from_secs(60) {
            break;
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    child.kill().unwrap();
    let status = child.wait().unwrap();
    let text = std::fs::read_to_string(&results).unwrap();
    let partial = text.lines().count() - 1;
    assert!(!status.success(), "the sweep was killed, not finished");
    assert!(partial > 0 && partial < 576, "killed with {partial} rows");
    // only complete rows: every line has every field
    let fields = text.lines().next().unwrap().split(',').count();
    assert!(text.ends_with('\n'));
    for l in text.lines() {
        assert_eq!(l.split(',').count(), fields, "torn row: {l}");
    }
    // without --resume the directory is protected
    let o = run_args(d, &grid("killed", &[]));
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    // resume finishes it: same rows as a set, no duplicates, no gaps
    let o = run_args(d, &grid("killed", &["--resume"]));
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stdout(&o).contains(&format!("{partial} were already done")),
        "{}",
        stdout(&o)
    );
    let (h, resumed) = rows(&d.join("killed"));
    assert_eq!(h, h_full);
    assert!(
        resumed == full,
        "resumed rows differ from the uninterrupted sweep"
    );
    // a resumed sweep whose definition differs is refused
    let o = run_args(d, &grid("killed", &["--resume", "--seeds", "5"]));
    assert_eq!(o.status.code(), Some(2));
    // the aggregates and heat maps exist
    for f in [
        "cells.csv",
        "manifest.json",
        "map-energy.png",
        "map-settling_time.svg",
        "map-ss_rms.png",
        "map-settled_share.png",
    ] {
        assert!(d.join("killed").join(f).is_file(), "{f}");
    }
    let cells = std::fs::read_to_string(d.join("killed/cells.csv")).unwrap();
    assert_eq!(cells.lines().count(), 1 + 144);
    assert!(cells.lines().next().unwrap().contains("energy_ci95_lo"));
}

#[test]
fn two_shards_merge_to_the_same_rows() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let small = |out: &str, extra: &[&str]| {
        let mut v: Vec<String> = [
            "sweep",
            "--param",
            "controller.beta1=0.7,0.85",
            "--param",
            "sensor.noise_std=0,4.58e-5",
            "--seeds",
            "3",
            "--out",
            out,
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        v.extend(SHORT.iter().map(|s| s.to_string()));
        v.extend(extra.iter().map(|s| s.to_string()));
        v
    };
    assert!(run_args(d, &small("all", &[])).status.success());
    assert!(
        run_args(d, &small("s1", &["--shard", "1/2", "--threads", "1"]))
            .status
            .success()
    );
    assert!(run_args(d, &small("s2", &["--shard", "2/2"]))
        .status
        .success());
    let (_, r1) = rows(&d.join("s1"));
    let (_, r2) = rows(&d.join("s2"));
    assert!(r1.is_disjoint(&r2));
    let o = run_in(d, &["merge", "s1", "s2", "--out", "merged"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (_, merged) = rows(&d.join("merged"));
    let (_, all) = rows(&d.join("all"));
    assert!(merged == all);
    let same = std::fs::read(d.join("merged/cells.csv")).unwrap()
        == std::fs::read(d.join("all/cells.csv")).unwrap();
    assert!(
        same,
        "cells.csv of the merge differs from the unsharded sweep's"
    );
    // a missing shard and a doubled shard are refused
    assert_bad_input(&run_in(d, &["merge", "s1", "--out", "m2"]), &["missing"]);
    assert_bad_input(
        &run_in(d, &["merge", "s1", "s1", "s2", "--out", "m3"]),
        &["doubled"],
    );
}

#[test]
fn bad_sweep_input() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    assert_bad_input(
        &run_in(
            d,
            &["sweep", "--param", "controller.nope=1,2", "--out", "x"],
        ),
        &["controller.nope"],
    );
    assert_bad_input(
        &run_in(
            d,
            &["sweep", "--param", "controller.beta1=0:1:0", "--out", "x"],
        ),
        &["n = 0"],
    );
    assert_bad_input(
        &run_in(
            d,
            &[
                "sweep",
                "--param",
                "controller.beta1=0.5",
                "--out",
                "x",
                "--shard",
                "3/2",
            ],
        ),
        &["--shard"],
    );
    assert_bad_input(
        &run_in(
            d,
            &[
                "sweep",
                "--param",
                "controller.beta1=0.5",
                "--out",
                "x",
                "--seeds",
                "0",
            ],
        ),
        &["--seeds"],
    );
    assert_bad_input(
        &run_in(
            d,
            &[
                "sweep",
                "--param",
                "controller.beta1=0.5",
                "--out",
                "x",
                "--threads",
                "0",
            ],
        ),
        &["--threads"],
    );
}

#[test]
fn bench_json_reports_the_figures() {
    let dir = tempfile::tempdir().unwrap();
    let o = run_in(
        dir.path(),
        &["bench", "--quick", "--json", "--reference-ms", "2.5"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    // the ratios to the reference's 2.5 ms a run, from the figures beside them
    let r = &v["reference"];
    let f = |k: &str| v[k].as_f64().unwrap();
    assert_eq!(r["c_ms"].as_f64(), Some(2.5));
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs();
    assert!(close(
        r["run_ratio"].as_f64().unwrap(),
        v["run_ms"]["es-sosmc"].as_f64().unwrap() / 2.5
    ));
    assert!(close(
        r["runs_per_s_1_ratio"].as_f64().unwrap(),
        f("runs_per_s_1") / 400.0
    ));
    assert!(close(
        r["runs_per_s_all_per_thread_ratio"].as_f64().unwrap(),
        f("runs_per_s_all") / f("threads") / 400.0
    ));
    for k in [
        "run_ms",
        "runs_per_s_1",
        "runs_per_s_all",
        "lanes",
        "threads",
        "step_ns",
        "accuracy_m",
    ] {
        assert!(v.get(k).is_some(), "{k}");
    }
    assert!(v["run_ms"]["es-sosmc"].as_f64().unwrap() > 0.0);
    assert!(v["runs_per_s_1"].as_f64().unwrap() > 0.0);
    assert_eq!(v["lanes"].as_u64(), Some(16));
    assert!(v["single_runs_per_s_1"].as_f64().unwrap() > 0.0);
    // the accuracy at the default setting is the validated 1e-9 m (see smcbench-sim)
    assert!(v["accuracy_m"].as_f64().unwrap() < 1e-9);
    // the step-halving study: fourth order (validated in smcbench-sim at > 10× per halving)
    let h = v["halving_m"].as_array().unwrap();
    let e: Vec<f64> = h.iter().map(|p| p[1].as_f64().unwrap()).collect();
    assert!(e[0] / e[1] > 10.0 && e[1] / e[2] > 10.0, "{e:?}");
    // a reference time that is no time is refused
    let o = run_in(dir.path(), &["bench", "--reference-ms", "0"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--reference-ms"), "{}", stderr(&o));
}
