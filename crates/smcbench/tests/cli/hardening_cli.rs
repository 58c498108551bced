//! The CLI under hostile input and hostile output: a closed or full stdout, seeds above
//! i64::MAX, bad values for every scenario key, files that are not scenarios.

use std::fs::File;
use std::process::{Output, Stdio};
use std::time::{Duration, Instant};

use crate::common::*;

const SHORT: [&str; 4] = ["--set", "duration=0.1", "--set", "metrics.steady_from=0.05"];
const BIG_SEED: &str = "18446744073709551615";

/// Runs `smcbench args…` with stdout on `/dev/full`.
fn to_dev_full(args: &[&str]) -> Output {
    let full = File::create("/dev/full").expect("/dev/full exists on Linux");
    bin()
        .args(args)
        .stdout(Stdio::from(full))
        .stderr(Stdio::piped())
        .output()
        .expect("the binary runs")
}

/// Runs `smcbench args…` with stdout on a pipe whose reading end is already closed.
fn to_closed_pipe(args: &[&str]) -> Output {
    let (reader, writer) = std::io::pipe().expect("a pipe");
    drop(reader);
    bin()
        .args(args)
        .stdout(Stdio::from(writer))
        .stderr(Stdio::piped())
        .output()
        .expect("the binary runs")
}

fn no_panic(o: &Output) {
    let err = stderr(o);
    assert_ne!(o.status.code(), Some(101), "panicked: {err}");
    assert!(
        !err.contains("panicked") && !err.contains("internal error"),
        "{err}"
    );
}

#[test]
fn full_stdout_is_exit_1_with_one_line() {
    let cases: &[&[&str]] = &[
        &["config"],
        &["config", "--seed", "5"],
        &["run", "--json", SHORT[0], SHORT[1], SHORT[2], SHORT[3]],
        &[
            "run",
            "--json",
            "--controller",
            "pd",
            SHORT[0],
            SHORT[1],
            SHORT[2],
            SHORT[3],
        ],
        &["design"],
        &["design", "--json"],
        &[
            "chatter", "--beta1", "0.85", "--beta2", "0.1", "--lag", "0.0012",
        ],
        &["--help"],
    ];
    for args in cases {
        let o = to_dev_full(args);
        no_panic(&o);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
        assert!(err.starts_with("smcbench: error: "), "{args:?}: {err}");
        assert!(err.contains("stdout"), "{args:?}: {err}");
    }
}

#[test]
fn closed_stdout_pipe_ends_quietly_with_exit_0() {
    let cases: &[&[&str]] = &[
        &["config"],
        &["config", "--set", "controller.beta1=0.9"],
        &["run", "--json", SHORT[0], SHORT[1], SHORT[2], SHORT[3]],
        &["design"],
        &["design", "--json"],
        &[
            "chatter", "--beta1", "0.85", "--beta2", "0.1", "--lag", "0.0012",
        ],
        &["--help"],
    ];
    for args in cases {
        let o = to_closed_pipe(args);
        no_panic(&o);
        assert_eq!(o.status.code(), Some(0), "{args:?}: {}", stderr(&o));
        assert!(o.stderr.is_empty(), "{args:?}: {}", stderr(&o));
    }
}

#[test]
fn bad_input_wins_over_a_closed_stdout() {
    // the error is reported on stderr with exit 2 whatever stdout is
    let o = to_closed_pipe(&["config", "--set", "controller.beta1=2"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("controller.beta1"));
}

#[test]
fn seed_above_i64_max_round_trips_through_config() {
    let dir = tempfile::tempdir().unwrap();
    let o = run_in(dir.path(), &["config", "--seed", BIG_SEED]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(text.contains(&format!("seed = \"{BIG_SEED}\"")), "{text}");
    std::fs::write(dir.path().join("big.toml"), &text).unwrap();
    // loads back identical: printing it again gives the same text
    let back = run_in(dir.path(), &["config", "--scenario", "big.toml"]);
    assert!(back.status.success(), "{}", stderr(&back));
    assert_eq!(stdout(&back), text);
    // and the integer form of a seed at i64::MAX stays an integer
    let o = run_in(dir.path(), &["config", "--seed", &i64::MAX.to_string()]);
    assert!(stdout(&o).contains(&format!("seed = {}", i64::MAX)));
    // a negative or fractional seed is bad input naming the key
    for bad in [
        "seed=-1",
        "seed=1.5",
        "seed=\"x\"",
        "seed=\"18446744073709551616\"",
    ] {
        let o = run_in(dir.path(), &["config", "--set", bad]);
        assert_bad_input(&o, &["seed"]);
    }
}

#[test]
fn seed_above_i64_max_runs_and_its_summary_loads_back() {
    let dir = tempfile::tempdir().unwrap();
    let mut args = vec!["run", "--json", "--seed", BIG_SEED];
    args.extend(SHORT);
    let o = run_in(dir.path(), &args);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["seed"].as_u64(), Some(u64::MAX));
    assert_eq!(v["scenario"]["seed"], serde_json::json!(BIG_SEED));
    std::fs::write(dir.path().join("summary.json"), &o.stdout).unwrap();
    let back = run_in(dir.path(), &["run", "--json", "--scenario", "summary.json"]);
    assert!(back.status.success(), "{}", stderr(&back));
    assert_eq!(back.stdout, o.stdout, "the same run again");
}

#[test]
fn normal_seed_is_still_a_json_integer() {
    let mut args = vec!["run", "--json"];
    args.extend(SHORT);
    let o = run_in(std::env::temp_dir().as_path(), &args);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["scenario"]["seed"], serde_json::json!(1));
}

#[test]
fn seed_above_i64_max_sweeps_and_resumes() {
    let dir = tempfile::tempdir().unwrap();
    let mut args = vec![
        "sweep",
        "--seed",
        BIG_SEED,
        "--param",
        "controller.beta1=0.8,0.85",
        "--seeds",
        "2",
        "--out",
        "s",
    ];
    args.extend(SHORT);
    let o = run_in(dir.path(), &args);
    assert!(o.status.success(), "{}", stderr(&o));
    let rows = std::fs::read_to_string(dir.path().join("s/results.csv")).unwrap();
    assert!(rows.contains(&format!(",{BIG_SEED},")), "{rows}");
    args.push("--resume");
    let o = run_in(dir.path(), &args);
    assert!(o.status.success(), "resume: {}", stderr(&o));
}

#[test]
fn type_error_via_set_names_the_key() {
    let o = run_in(
        std::env::temp_dir().as_path(),
        &["config", "--set", "controller.beta1=abc"],
    );
    assert_bad_input(&o, &["controller.beta1: invalid type", "--set"]);
}

#[test]
fn type_error_in_a_file_names_the_file_the_key_and_the_line() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("bad.toml"),
        "name = \"x\"\n\n[controller]\nbeta1 = \"abc\"\n",
    )
    .unwrap();
    let o = run_in(dir.path(), &["config", "--scenario", "bad.toml"]);
    assert_bad_input(
        &o,
        &["bad.toml", "line 4", "controller.beta1", "invalid type"],
    );
    // an out-of-range value too
    std::fs::write(dir.path().join("range.toml"), "[plant]\n\nmass = -1\n").unwrap();
    let o = run_in(dir.path(), &["config", "--scenario", "range.toml"]);
    assert_bad_input(&o, &["range.toml", "line 3", "plant.mass = -1", "(0, inf)"]);
}

#[test]
fn derived_gain_error_blames_the_key_that_was_set() {
    let dir = tempfile::tempdir().unwrap();
    // slope 0 makes the super-twisting rule divide by zero: k1 = inf
    let o = run_in(dir.path(), &["config", "--set", "controller.slope=0"]);
    assert_bad_input(
        &o,
        &[
            "--set: controller.slope = 0 makes the derived controller.k1 = inf",
            "set controller.k1",
        ],
    );
    // a mass so small that the terminal surface's delta underflows to 0
    let o = run_in(dir.path(), &["config", "--set", "plant.mass=5e-324"]);
    assert_bad_input(&o, &["--set: plant.mass = 5e-324 makes the derived"]);
    // the same from a file: the file, the line and the key
    std::fs::write(dir.path().join("d.toml"), "[controller]\nslope = 0.0\n").unwrap();
    let o = run_in(dir.path(), &["config", "--scenario", "d.toml"]);
    assert_bad_input(
        &o,
        &["d.toml line 2: controller.slope = 0 makes the derived"],
    );
    // a gain that is set is named as itself, not as derived
    let o = run_in(
        dir.path(),
        &[
            "config",
            "--set",
            "controller.slope=0",
            "--set",
            "controller.k1=2",
        ],
    );
    assert_bad_input(&o, &["controller.k2"]);
}

#[test]
fn numbers_in_messages_are_compact() {
    let o = run_in(
        std::env::temp_dir().as_path(),
        &["config", "--set", "plant.mass=-1e300"],
    );
    assert_bad_input(&o, &["plant.mass = -1e300 is out of range"]);
    let o = run_in(
        std::env::temp_dir().as_path(),
        &["config", "--set", "duration=1e300"],
    );
    assert_bad_input(&o, &["duration = 1e300"]);
    assert!(stderr(&o).len() < 200, "{}", stderr(&o));
}

/// Every key of the default scenario (and the optional peer gains).
fn every_key() -> Vec<String> {
    let text = smcbench_sim::DEFAULT_SCENARIO;
    let table: toml::Table = text.parse().unwrap();
    let mut keys = Vec::new();
    for (k, v) in &table {
        match v {
            toml::Value::Table(t) => keys.extend(t.keys().map(|k2| format!("{k}.{k2}"))),
            _ => keys.push(k.clone()),
        }
    }
    for k in ["r1", "r2", "k1", "k2", "slope", "kp", "kd", "ki"] {
        keys.push(format!("controller.{k}"));
    }
    keys
}

#[test]
fn every_key_with_a_bad_value_is_exit_0_or_2_naming_the_key() {
    let keys = every_key();
    assert!(keys.len() > 50, "{keys:?}");
    let dir = tempfile::tempdir().unwrap();
    for key in &keys {
        for bad in ["abc", "nan", "1e400", "-1e300", "true", "[1]", "{}"] {
            let arg = format!("{key}={bad}");
            let o = run_in(dir.path(), &["config", "--set", &arg]);
            no_panic(&o);
            match o.status.code() {
                Some(0) => {}
                Some(2) => {
                    let err = stderr(&o);
                    assert_eq!(err.trim_end().lines().count(), 1, "{arg}: {err}");
                    assert!(err.contains(key.as_str()), "{arg}: {err}");
                }
                other => panic!("{arg}: exit {other:?}: {}", stderr(&o)),
            }
        }
    }
}

#[test]
fn dev_zero_as_scenario_is_refused_quickly() {
    let t = Instant::now();
    let o = run_in(
        std::env::temp_dir().as_path(),
        &["config", "--scenario", "/dev/zero"],
    );
    assert_bad_input(&o, &["/dev/zero"]);
    assert!(t.elapsed() < Duration::from_secs(10), "{:?}", t.elapsed());
}

#[test]
fn directory_as_scenario_is_bad_input_naming_it() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir(dir.path().join("adir")).unwrap();
    let o = run_in(dir.path(), &["config", "--scenario", "adir"]);
    assert_bad_input(&o, &["adir"]);
    let o = run_in(dir.path(), &["run", "--scenario", "missing.toml"]);
    assert_bad_input(&o, &["missing.toml"]);
}

#[test]
fn binary_scenario_file_is_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("b.toml"), [0xff, 0xfe, 0, 1, 2]).unwrap();
    let o = run_in(dir.path(), &["config", "--scenario", "b.toml"]);
    assert_bad_input(&o, &["b.toml", "UTF-8"]);
}

#[test]
fn control_characters_in_keys_arguments_and_values_stay_on_one_line() {
    // found by fuzzing (scenario target): a newline in a --set key, value or a file's key
    // broke the one-line message
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("nl.toml");
    std::fs::write(&file, "duration = 0.2\n[controller]\n\"be\\nta\" = 1\n").unwrap();
    let f = file.to_str().unwrap();
    for args in [
        vec!["run", "--set", "controller.\n"],
        vec!["run", "--set", "controller.beta1=0.5\n0"],
        vec!["run", "--scenario", f],
    ] {
        let o = run_in(dir.path(), &args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        let err = stderr(&o);
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
        assert!(
            err.contains("\\n"),
            "{args:?}: the newline is shown escaped: {err}"
        );
    }
}

#[test]
fn a_number_that_overflows_f64_is_refused_as_such_not_as_a_string() {
    let dir = tempfile::tempdir().unwrap();
    for (args, prefix) in [
        (vec!["run", "--set", "controller.beta1=1e400"], "--set"),
        (
            vec![
                "sweep",
                "--param",
                "controller.beta1=1e400,0.5",
                "--out",
                "s",
            ],
            "--param",
        ),
    ] {
        let o = run_in(dir.path(), &args);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        let err = stderr(&o);
        assert!(
            err.contains(prefix)
                && err.contains("controller.beta1 = 1e400")
                && err.contains("overflows f64")
                && !err.contains("string"),
            "{err}"
        );
    }
}
