//! Undefined is null, never a number, in every output of the CLI (issue 22, class 3): the
//! JSON summary, summary.json, the terminal tables and report.html. The per-metric rules are
//! tested in the library (smcbench-sim `existence_tests`, smcbench-analysis `findings`); these
//! check the reproducers end to end.

use crate::common::*;

#[test]
fn an_empty_steady_window_is_null_and_finding_2_is_not_evaluated() {
    // the reproducer (`metrics.steady_from=0.99995` on the 1 s default) at half the duration:
    // ⌈0.49995 · 10⁴⌉ = N leaves [t_ss, T] empty; before, ss_rms = ss_max = 0 and finding 2 held
    let dir = tempfile::tempdir().unwrap();
    let set = [
        "--set",
        "duration=0.5",
        "--set",
        "metrics.steady_from=0.49995",
        "--no-robustness",
    ];
    // one run: the terminal text, and the files it writes
    let o = run_in(dir.path(), &[&["compare", "--out", "o"][..], &set].concat());
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(!text.contains("never"), "{text}");
    assert!(text.contains("no steady window"), "{text}");
    assert!(text.contains("NOT EVALUATED"), "{text}");
    let v: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("o/summary.json")).unwrap()).unwrap();
    for c in ["tsm", "es-sosmc"] {
        for k in ["ss_rms", "ss_max", "ss_rms_measured", "chatter_amp"] {
            assert!(v["runs"][c][k].is_null(), "{c}.{k} = {}", v["runs"][c][k]);
        }
    }
    let f2 = &v["findings"][1];
    assert_eq!(f2["status"], "not_evaluated", "{f2}");
    assert_eq!(f2["holds"], false);
    assert_eq!(f2["undefined"]["ss_rms_tsm"], "no_steady_window");
    assert!(f2["reason"]
        .as_str()
        .unwrap()
        .contains("steady-state window"));
    let html = std::fs::read_to_string(dir.path().join("o/report.html")).unwrap();
    assert!(html.contains("not evaluated"), "report.html");
    assert!(html.contains("no steady window"), "report.html metrics");
}

#[test]
fn a_diverged_run_shares_over_the_samples_it_simulated() {
    // 47 samples simulated of 10 000 scheduled, u_sm on at 43: 43/47, not 43/10 000
    let dir = tempfile::tempdir().unwrap();
    let o = run_in(
        dir.path(),
        &[
            "run",
            "--json",
            "--allow-diverged",
            "--set",
            "disturbance.viscous=2e4",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let simulated = v["samples_simulated"].as_u64().expect("samples_simulated");
    assert_eq!((v["samples"].as_u64(), simulated), (Some(10_000), 47));
    let on = v["on_fraction"].as_f64().unwrap();
    assert_eq!((on * simulated as f64).round(), 43.0, "{on}");
    assert!(on > 0.5, "{on}");
    assert!(v["ss_rms"].is_null() && v["final_error"].is_null());
}

#[test]
fn an_inadmissible_pair_prints_not_applicable_not_never() {
    let dir = tempfile::tempdir().unwrap();
    let o = run_in(dir.path(), &["design", "--beta1", "0.5", "--beta2", "0.1"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(text.contains("NOT admissible"), "{text}");
    assert!(text.contains("J = n/a (inadmissible)"), "{text}");
    assert!(!text.contains("never"), "{text}");
}
