//! `smcbench design` and `smcbench chatter`, as a user runs them.

use crate::common::*;

#[test]
fn chatter_reproduces_the_papers_numbers() {
    let dir = tempfile::tempdir().unwrap();
    let o = run_in(
        dir.path(),
        &[
            "chatter", "--beta1", "0.85", "--beta2", "0.1", "--lag", "0.0012", "--json",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    for k in [
        "omega",
        "freq_hz",
        "amplitude_paper",
        "amplitude",
        "on_fraction",
    ] {
        assert!(v[k].as_f64().is_some(), "{k}");
    }
    // Sec. IV: 520.2 rad/s and A ≈ 3.1e-6 (the paper rounds to these digits)
    assert!((v["omega"].as_f64().unwrap() - 520.2).abs() < 0.05);
    assert!((v["amplitude_paper"].as_f64().unwrap() - 3.1e-6).abs() < 0.05e-6);
    // in metres for the voice coil (g = K/m, U = 0.8): (2gU/π)·√(…)·3.134e-6 = 17.46 µm
    assert!(
        (v["amplitude"].as_f64().unwrap() - 1.746e-5).abs() < 0.005e-5,
        "{}",
        v["amplitude"]
    );
    let human = stdout(&run_in(
        dir.path(),
        &[
            "chatter", "--beta1", "0.85", "--beta2", "0.1", "--lag", "0.0012",
        ],
    ));
    assert!(
        human.contains("520.2 rad/s") && human.contains(" m "),
        "{human}"
    );
}

#[test]
fn chatter_simulate_reports_relative_errors() {
    let dir = tempfile::tempdir().unwrap();
    let o = run_in(
        dir.path(),
        &[
            "chatter",
            "--beta1",
            "0.85",
            "--beta2",
            "0.1",
            "--lag",
            "0.0012",
            "--simulate",
            "--json",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let s = &v["simulated"];
    // validated in smcbench-analysis: 2.2 % and 4.8 % for this pair
    assert!(s["omega_rel_error"].as_f64().unwrap() < 0.04);
    assert!(s["amplitude_rel_error"].as_f64().unwrap() < 0.08);
    assert!(s["omega"].as_f64().unwrap() > 0.0 && s["periods"].as_u64().unwrap() >= 10);
}

#[test]
fn design_on_the_default_scenario() {
    let dir = tempfile::tempdir().unwrap();
    let o = run_in(dir.path(), &["design", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    for k in [
        "admissible",
        "reason",
        "r_min",
        "r_max",
        "rho",
        "rho_hat",
        "j",
        "j_hat",
        "beta2_opt",
        "j_opt",
    ] {
        assert!(v.get(k).is_some(), "{k}");
    }
    assert_eq!(v["admissible"], true);
    assert!(v["reason"].is_null());
    assert!((v["ratio"].as_f64().unwrap() - 1.0 / 2.624).abs() < 1e-12);
    assert!(v["rho"].as_f64().unwrap() < 1.0);
    assert!(
        v["j"].as_f64().unwrap() < v["j_hat"].as_f64().unwrap(),
        "the paper's pair saves on-time"
    );
    assert!(
        v["j_opt"].as_f64().unwrap() <= v["j"].as_f64().unwrap(),
        "the optimum is at least as good"
    );
    assert_eq!(v["alpha_in_window"], true);
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios/default.toml");
    let o = run_in(dir.path(), &["design", "--scenario", path]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(
        text.contains("derived bound") && text.contains("optimum") && text.contains("J_hat"),
        "{text}"
    );
}

#[test]
fn design_figures_and_inadmissible_pairs() {
    let dir = tempfile::tempdir().unwrap();
    let o = run_in(
        dir.path(),
        &["design", "--ratio", "0.3", "--out", "fig", "--json"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    for name in ["admissible", "j_hat", "j_map"] {
        assert!(dir.path().join(format!("fig/{name}.svg")).is_file());
        let f = std::fs::File::open(dir.path().join(format!("fig/{name}.png"))).unwrap();
        let mut r = png::Decoder::new(f).read_info().unwrap();
        let mut buf = vec![0; r.output_buffer_size()];
        let info = r.next_frame(&mut buf).unwrap();
        assert!(info.width >= 800 && info.height >= 500);
        let dark = buf[..info.buffer_size()]
            .chunks(3)
            .filter(|p| p.iter().any(|&c| c < 200))
            .count();
        assert!(dark > 10_000, "{name} is not blank");
    }
    let o = run_in(
        dir.path(),
        &[
            "design", "--ratio", "0.3", "--beta1", "0.5", "--beta2", "0.05", "--json",
        ],
    );
    assert!(o.status.success());
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["admissible"], false);
    assert!(v["reason"].as_str().unwrap().contains("eq. (14)"));
}

#[test]
fn bad_design_and_chatter_input() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let cases: Vec<(Vec<&str>, Vec<&str>)> = vec![
        (
            vec!["design", "--ratio", "1.5"],
            vec!["ratio", "1.5", "(0, 1)"],
        ),
        (vec!["design", "--ratio", "0"], vec!["ratio"]),
        (vec!["design", "--ratio", "NaN"], vec!["ratio", "NaN"]),
        (
            vec!["design", "--ratio", "0.3", "--beta1", "1.5"],
            vec!["beta1", "1.5"],
        ),
        (
            vec!["design", "--ratio", "0.3", "--jhat-max", "0.1"],
            vec!["jhat-max"],
        ),
        (
            vec!["design", "--ratio", "0.3", "--scenario", "x.toml"],
            vec!["--ratio"],
        ),
        (
            vec!["design", "--set", "disturbance.bound=5"],
            vec!["D/(K*U)"],
        ),
        (
            vec![
                "chatter", "--beta1", "1.5", "--beta2", "0.1", "--lag", "0.001",
            ],
            vec!["beta1", "1.5"],
        ),
        (
            vec!["chatter", "--beta1", "0.85", "--beta2", "0.1", "--lag", "0"],
            vec!["lag", "0"],
        ),
        (
            vec![
                "chatter", "--beta1", "0.85", "--beta2", "0.1", "--lag", "-1",
            ],
            vec!["lag", "-1"],
        ),
        (
            vec![
                "chatter", "--beta1", "NaN", "--beta2", "0.1", "--lag", "0.001",
            ],
            vec!["beta1", "NaN"],
        ),
        (
            vec![
                "chatter", "--beta1", "0.1", "--beta2", "-0.5", "--lag", "0.001",
            ],
            vec!["beta2"],
        ),
        (
            vec!["chatter", "--beta2", "0.1", "--lag", "0.001"],
            vec!["beta1"],
        ),
    ];
    for (args, needles) in cases {
        assert_bad_input(&run_in(d, &args), &needles);
    }
}
