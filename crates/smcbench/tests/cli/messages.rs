//! Messages blame the key the user set (issue 22, class 8), end to end through the CLI: the
//! mechanism is tested in-process in `smcbench-sim` (scenario tests); these pin what a user
//! reads.

use crate::common::*;

#[test]
fn a_twisting_key_is_blamed_for_twisting_and_does_not_block_es_sosmc() {
    let dir = tempfile::tempdir().unwrap();
    let short = [
        "--set",
        "duration=0.05",
        "--set",
        "metrics.steady_from=0.01",
    ];
    let mut args = vec![
        "run",
        "--controller",
        "twisting",
        "--set",
        "controller.r2=1",
    ];
    args.extend(short);
    let o = run_in(dir.path(), &args);
    assert_bad_input(
        &o,
        &["--set: controller.r2 = 1 makes the derived controller.r1 = 0.5333"],
    );
    assert!(!stderr(&o).contains("line"), "{}", stderr(&o));
    let mut args = vec![
        "run",
        "--controller",
        "es-sosmc",
        "--set",
        "controller.r2=1",
    ];
    args.extend(short);
    let o = run_in(dir.path(), &args);
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn design_numbers_are_compact_and_flags_are_spelled_as_clap_does() {
    let dir = tempfile::tempdir().unwrap();
    let o = run_in(
        dir.path(),
        &[
            "design", "--ratio", "1e-300", "--beta1", "0", "--beta2", "-1e-300",
        ],
    );
    let out = stdout(&o);
    assert!(out.lines().all(|l| l.len() < 120), "{out}");
    assert!(out.contains("beta1 + beta2 = -1e-300"), "{out}");
    let o = run_in(
        dir.path(),
        &["design", "--ratio", "0.3", "--jhat-max", "-1"],
    );
    assert_bad_input(&o, &["--jhat-max = -1"]);
    assert!(!stderr(&o).contains("jhat_max"), "{}", stderr(&o));
}

#[test]
fn an_out_that_is_a_file_is_not_a_directory() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("f"), "x").unwrap();
    let o = run_in(
        dir.path(),
        &[
            "run",
            "--set",
            "duration=0.05",
            "--set",
            "metrics.steady_from=0.01",
            "--out",
            "f",
        ],
    );
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(e.contains("f: is a regular file, not a directory"), "{e}");
    assert!(!e.contains("File exists"), "{e}");
}

/// A flag's bad value is refused naming the flag once: clap names the flag and the value,
/// so every value parser gives the reason alone (the class of `--shard 0/2` and
/// `--cogging-period-search 1`, which named theirs twice).
#[test]
fn a_flags_bad_value_names_the_flag_once() {
    let dir = tempfile::tempdir().unwrap();
    let sweep = ["sweep", "--param", "controller.beta1=0.8"];
    let identify = ["identify", "f.csv", "--mass", "1"];
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["sweep", "--param", "x"], "--param"),
        ([&sweep[..], &["--shard", "0/2"]].concat(), "--shard"),
        ([&sweep[..], &["--shard", "x"]].concat(), "--shard"),
        (
            vec!["pil", "--firmware", "f.elf", "--deadline", "0"],
            "--deadline",
        ),
        (
            vec!["pil", "--firmware", "f.elf", "--clock-mhz=-5"],
            "--clock-mhz",
        ),
        (vec!["bench", "--reference-ms=-1"], "--reference-ms"),
        (vec!["replay", "f.csv", "--columns", "t"], "--columns"),
        (vec!["replay", "f.csv", "--scale", "t"], "--scale"),
        (
            [&identify[..], &["--cogging-period-search", "1"]].concat(),
            "--cogging-period-search",
        ),
        ([&identify[..], &["--fix", "bogus"]].concat(), "--fix"),
        (
            [&identify[..], &["--delay-search", "99"]].concat(),
            "--delay-search",
        ),
    ];
    for (args, flag) in cases {
        let o = run_in(dir.path(), &args);
        assert_bad_input(&o, &[flag]);
        let err = stderr(&o);
        assert_eq!(err.matches(flag).count(), 1, "{args:?}: {err}");
    }
}
