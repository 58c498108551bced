//! `smcbench config` and `smcbench run`, tested as a user runs them.

use crate::common::*;

const SUMMARY_FIELDS: [&str; 17] = [
    "controller",
    "seed",
    "scenario",
    "duration",
    "energy",
    "energy_total",
    "on_fraction",
    "commutations",
    "settling_time",
    "ss_rms",
    "ss_max",
    "ss_rms_measured",
    "final_error",
    "chatter_freq",
    "chatter_amp",
    "disturbance_bound",
    "sigma_m_updates",
];

#[test]
fn config_prints_the_default_and_it_loads_back_identical() {
    let dir = tempfile::tempdir().unwrap();
    let o = run_in(dir.path(), &["config"]);
    assert!(o.status.success());
    std::fs::write(dir.path().join("s.toml"), &o.stdout).unwrap();
    // resolve both and compare the canonical forms
    let a = run_in(dir.path(), &["config", "--seed", "1"]);
    let b = run_in(
        dir.path(),
        &["config", "--scenario", "s.toml", "--seed", "1"],
    );
    assert!(a.status.success() && b.status.success());
    assert_eq!(stdout(&a), stdout(&b));
    assert!(stdout(&o).contains("beta1 = 0.85"));
}

#[test]
fn run_json_is_one_complete_summary_for_both_controllers() {
    let dir = tempfile::tempdir().unwrap();
    for c in ["tsm", "es-sosmc"] {
        let o = run_in(dir.path(), &["run", "--controller", c, "--json"]);
        assert!(o.status.success(), "{}", stderr(&o));
        let v: serde_json::Value =
            serde_json::from_slice(&o.stdout).expect("stdout is exactly one JSON object");
        for f in SUMMARY_FIELDS {
            assert!(v.get(f).is_some(), "{c}: missing {f}");
        }
        assert_eq!(v["controller"], c);
        assert_eq!(v["seed"], 1);
        assert_eq!(v["scenario"]["seed"], 1);
        assert!(v["settling_time"].as_f64().is_some(), "{c} settles");
        assert!(v["energy"].as_f64().unwrap() > 0.0);
    }
}

#[test]
fn run_out_writes_trace_and_summary_atomically() {
    let dir = tempfile::tempdir().unwrap();
    let o = run_in(
        dir.path(),
        &[
            "run",
            "--seed",
            "5",
            "--out",
            "res",
            "--set",
            "duration=0.05",
            "--set",
            "metrics.steady_from=0.04",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("seed 5"));
    let res = dir.path().join("res");
    let names: Vec<String> = std::fs::read_dir(&res)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    let mut sorted = names.clone();
    sorted.sort();
    assert_eq!(
        sorted,
        vec!["summary.json", "trace.csv"],
        "no temporary files left"
    );
    let mut rdr = csv::Reader::from_path(res.join("trace.csv")).unwrap();
    let header: Vec<String> = rdr.headers().unwrap().iter().map(String::from).collect();
    assert_eq!(
        &header[..11],
        &["t", "x", "xdot", "force", "x_meas", "w", "sigma", "sigma_m", "u_sm", "u", "energy"]
    );
    let rows: Vec<csv::StringRecord> = rdr.records().map(|r| r.unwrap()).collect();
    assert_eq!(rows.len(), 500);
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(res.join("summary.json")).unwrap()).unwrap();
    // the trace's last energy equals the summary's E; the seed is in both
    let last_e: f64 = rows[499][10].parse().unwrap();
    assert_eq!(last_e, summary["energy"].as_f64().unwrap());
    assert_eq!(&rows[0][13], "5");
    assert_eq!(summary["seed"], 5);
}

#[test]
fn a_summary_reproduces_its_run() {
    let dir = tempfile::tempdir().unwrap();
    let o = run_in(
        dir.path(),
        &[
            "run",
            "--json",
            "--seed",
            "9",
            "--set",
            "duration=0.2",
            "--set",
            "steady_from=0.1",
        ],
    );
    // steady_from is not a top-level key: rejected
    assert_bad_input(&o, &["steady_from"]);
    let o = run_in(
        dir.path(),
        &[
            "run",
            "--json",
            "--seed",
            "9",
            "--set",
            "duration=0.2",
            "--set",
            "metrics.steady_from=0.1",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let toml = toml::to_string(&v["scenario"]).unwrap();
    std::fs::write(dir.path().join("again.toml"), toml).unwrap();
    let again = run_in(dir.path(), &["run", "--json", "--scenario", "again.toml"]);
    assert!(again.status.success(), "{}", stderr(&again));
    assert_eq!(o.stdout, again.stdout);
}

#[test]
fn bad_input_is_exit_code_2_with_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let default = stdout(&run_in(d, &["config"]));
    std::fs::write(d.join("bad.toml"), "name = \"x\"\nduration = = 1\n").unwrap();
    std::fs::write(
        d.join("unknown.toml"),
        default.replace("[sensor]\n", "[sensor]\nnoise_sdt = 1.0\n"),
    )
    .unwrap();
    std::fs::write(
        d.join("beta.toml"),
        default.replace("beta1 = 0.85 ", "beta1 = 1.5 "),
    )
    .unwrap();
    let beta_line = (default
        .lines()
        .position(|l| l.starts_with("beta1"))
        .unwrap()
        + 1)
    .to_string();
    let cases: Vec<(Vec<&str>, Vec<&str>)> = vec![
        (
            vec!["run", "--scenario", "missing.toml"],
            vec!["missing.toml"],
        ),
        (
            vec!["run", "--scenario", "bad.toml"],
            vec!["bad.toml", "line 2"],
        ),
        (
            vec!["run", "--scenario", "unknown.toml"],
            vec!["noise_sdt", "line"],
        ),
        (
            vec!["run", "--scenario", "beta.toml"],
            vec!["controller.beta1", "1.5", "[0, 1)", &beta_line],
        ),
        (
            vec!["run", "--set", "controller.beta1=1.5"],
            vec!["controller.beta1", "1.5", "[0, 1)"],
        ),
        (
            vec!["run", "--set", "plant.mass=nan"],
            vec!["plant.mass", "NaN", "finite"],
        ),
        (
            vec!["run", "--set", "plant.mass=-0.5"],
            vec!["plant.mass", "-0.5", "(0, inf)"],
        ),
        (
            vec!["run", "--set", "sensor.rate=0"],
            vec!["sensor.rate", "(0, inf)"],
        ),
        (vec!["run", "--set", "sensor.rate=-5"], vec!["sensor.rate"]),
        (
            vec!["run", "--set", "estimator.cutoff=5000"],
            vec!["estimator.cutoff", "5000", "rate/2"],
        ),
        (
            vec!["run", "--set", "duration=0"],
            vec!["duration", "(0, inf)"],
        ),
        (vec!["run", "--set", "duration=-1"], vec!["duration"]),
        (
            vec!["run", "--set", "duration=1e12"],
            vec!["duration", "samples"],
        ),
        (
            vec!["compare", "--set", "duration=1000"],
            vec!["duration", "compare", "run"],
        ),
        (vec!["run", "--controller", "pid"], vec!["pid", "tsm"]),
        (vec!["run", "--seed", "abc"], vec!["abc"]),
        (vec!["run", "--set", "nokey"], vec!["nokey"]),
        (vec!["compare", "--seeds", "0"], vec!["--seeds", "0"]),
        (vec!["frobnicate"], vec!["frobnicate"]),
    ];
    for (args, needles) in cases {
        let o = run_in(d, &args);
        assert_bad_input(&o, &needles);
    }
}

/// A scenario is read once, so a pipe works: `--scenario /dev/stdin` (and a FIFO, as the lock
/// test uses) gives the same run as the file, and a run's summary.json piped in reruns it.
#[test]
fn a_scenario_piped_on_stdin_is_read_once() {
    use std::io::Write;
    use std::process::Stdio;
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let toml = "seed = 7\n[controller]\nbeta2 = 0.2\n";
    std::fs::write(d.join("s.toml"), toml).unwrap();
    let piped = |args: &[&str], input: &[u8]| {
        let mut c = bin()
            .current_dir(d)
            .args(args)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        c.stdin.take().unwrap().write_all(input).unwrap();
        c.wait_with_output().unwrap()
    };
    let file = run_in(d, &["run", "--scenario", "s.toml", "--json"]);
    assert!(file.status.success(), "{}", stderr(&file));
    let pipe = piped(
        &["run", "--scenario", "/dev/stdin", "--json"],
        toml.as_bytes(),
    );
    assert!(pipe.status.success(), "{}", stderr(&pipe));
    let strip = |o: &std::process::Output| {
        let mut v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        v.as_object_mut().unwrap().remove("scenario_origin");
        v
    };
    let (a, b) = (strip(&file), strip(&pipe));
    assert_eq!(a["seed"], 7);
    assert_eq!(a["energy"], b["energy"]);
    assert_eq!(a["scenario"], b["scenario"]);
    // a summary piped back reruns bit for bit
    let again = piped(&["run", "--scenario", "/dev/stdin", "--json"], &file.stdout);
    assert!(again.status.success(), "{}", stderr(&again));
    assert_eq!(strip(&again)["energy"], a["energy"]);
    assert_eq!(strip(&again)["seed"], 7);
}
