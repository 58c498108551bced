//! The library and the CLI give one answer: the library compare equals `compare --json`, a
//! custom controller runs through the same engine, compare and sweep as the built-in kinds,
//! and partial scenarios and summaries rerun bit for bit.

use crate::common::*;
use smcbench_analysis::compare::{compare, CompareOptions};
use smcbench_analysis::sweep::{run_sweep, Param, SweepDef, SweepOptions};
use smcbench_analysis::{Contender, CustomController};
use smcbench_core::{AnyController, Controller, Step};
use smcbench_sim::{ControllerKind, Engine, Scenario, ScenarioError, ValidScenario};

fn json(o: &std::process::Output) -> serde_json::Value {
    assert!(o.status.success(), "{}", stderr(o));
    serde_json::from_slice(&o.stdout).expect("one JSON object")
}

#[test]
fn library_compare_equals_the_cli_json_for_8_seeds() {
    let dir = tempfile::tempdir().unwrap();
    let cli = json(&run_in(
        dir.path(),
        &["compare", "--seeds", "8", "--json", "--out", "out"],
    ));
    let lib = compare(
        &ValidScenario::paper_default(),
        &[ControllerKind::Tsm.into(), ControllerKind::EsSosmc.into()],
        &CompareOptions {
            seeds: 8,
            traces: false,
            ..CompareOptions::default()
        },
    )
    .unwrap();
    let lib = serde_json::to_value(&lib.summary).unwrap();
    assert_eq!(
        lib, cli,
        "the library's report is the CLI's summary, bit for bit"
    );
    // and the findings' shares in particular (what the example prints)
    let shares = |v: &serde_json::Value| -> Vec<f64> {
        v["findings"]
            .as_array()
            .unwrap()
            .iter()
            .map(|f| f["share"].as_f64().unwrap())
            .collect()
    };
    assert_eq!(shares(&lib).len(), 5);
    assert_eq!(shares(&lib), shares(&cli));
}

/// A built-in controller wrapped as a user would wrap their own: it must give the built-in's
/// runs bit for bit through every path (engine, compare, sweep).
#[derive(Clone, Debug)]
struct Wrapped(AnyController);

impl Controller for Wrapped {
    fn update(&mut self, e: f64, w: f64) -> Step {
        self.0.update(e, w)
    }
    fn reset(&mut self) {
        self.0.reset()
    }
    fn amplitude(&self) -> f64 {
        self.0.amplitude()
    }
}

fn wrapped_es(s: &ValidScenario) -> Result<Wrapped, ScenarioError> {
    ControllerKind::EsSosmc
        .build(s.parts())
        .map(Wrapped)
        .map_err(ScenarioError::from_param)
}

#[test]
fn a_custom_controller_runs_exactly_like_the_builtin_it_wraps() {
    let s = ValidScenario::paper_default();
    let builtin = Engine::new(&s, ControllerKind::EsSosmc).unwrap();
    let custom = Engine::custom(&s, "mine", wrapped_es(&s).unwrap()).unwrap();
    for seed in [1, 7, 1234] {
        let (a, b) = (builtin.run(seed, &mut ()), custom.run(seed, &mut ()));
        assert_eq!(a, b, "seed {seed}");
    }
    let r = custom.summarize(1, &mut ());
    assert_eq!(r.controller, "mine");
    assert_eq!(
        r.energy,
        builtin.summarize(1, &mut ()).energy,
        "same energy bits"
    );
}

#[test]
fn compare_accepts_a_custom_controller_beside_the_builtins() {
    let s = ValidScenario::paper_default();
    let mine = CustomController::new("mine", wrapped_es);
    let opts = CompareOptions {
        seeds: 3,
        traces: false,
        robustness: true,
        ..CompareOptions::default()
    };
    let with: Vec<Contender> = vec![
        ControllerKind::Tsm.into(),
        ControllerKind::EsSosmc.into(),
        mine.clone().into(),
    ];
    let c = compare(&s, &with, &opts).unwrap().summary;
    assert_eq!(c.controllers, ["tsm", "es-sosmc", "mine"]);
    assert_eq!(
        serde_json::to_value(&c.statistics["mine"]).unwrap(),
        serde_json::to_value(&c.statistics["es-sosmc"]).unwrap(),
        "the wrapped ES-SOSMC has ES-SOSMC's statistics"
    );
    assert_eq!(c.runs["mine"].energy, c.runs["es-sosmc"].energy);
    assert_eq!(
        c.findings.len(),
        5,
        "findings still compare tsm with es-sosmc"
    );
    assert_eq!(
        c.robustness.len(),
        3,
        "variants rebuild the custom controller"
    );
    // a custom name may not shadow a built-in, nor be listed twice
    let clash = CustomController::new("tsm", wrapped_es);
    let e = compare(&s, &[clash.into()], &opts).unwrap_err();
    assert!(e.is_bad_input() && e.to_string().contains("tsm"), "{e}");
    let e = compare(&s, &[mine.clone().into(), mine.into()], &opts).unwrap_err();
    assert!(e.to_string().contains("listed twice"), "{e}");
}

#[test]
fn a_sweep_with_a_custom_controller_equals_the_builtin_sweep_but_its_name() {
    let mut s = Scenario::paper_default();
    s.duration = 0.2;
    s.metrics.steady_from = 0.1;
    let s = s.validate().unwrap();
    let def = SweepDef::new(
        &s,
        vec![Param::parse("controller.beta2=0.0,0.2").unwrap()],
        2,
    )
    .unwrap();
    let dir = tempfile::tempdir().unwrap();
    let mine = CustomController::new("mine", wrapped_es);
    let (a, b) = (dir.path().join("builtin"), dir.path().join("custom"));
    run_sweep(&def, &a, &SweepOptions::default()).unwrap();
    let opts = SweepOptions {
        custom: Some(&mine),
        plant: None,
        ..SweepOptions::default()
    };
    let r = run_sweep(&def, &b, &opts).unwrap();
    assert_eq!(r.manifest.controller.as_deref(), Some("mine"));
    let read = |d: &std::path::Path| {
        let mut rows: Vec<String> = std::fs::read_to_string(d.join("results.csv"))
            .unwrap()
            .lines()
            .skip(1)
            .map(String::from)
            .collect();
        rows.sort();
        rows
    };
    let custom: Vec<String> = read(&b)
        .into_iter()
        .map(|r| r.replace(",mine,", ",es-sosmc,"))
        .collect();
    assert_eq!(
        custom,
        read(&a),
        "same rows, only the controller's name differs"
    );
    assert!(read(&b).iter().all(|r| r.contains(",mine,")));
}

#[test]
fn a_partial_scenario_takes_the_paper_defaults_for_every_absent_key() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("partial.toml"),
        "# only what differs from the paper\n[controller]\nbeta2 = 0.2\n\n[sensor]\nnoise_std = 1e-5\n",
    )
    .unwrap();
    let loaded = Scenario::load(&dir.path().join("partial.toml"), &[]).unwrap();
    let mut expected = Scenario::paper_default();
    expected.controller.beta2 = 0.2;
    expected.sensor.noise_std = 1e-5;
    assert_eq!(loaded.into_inner(), expected);
    // the CLI: the partial file runs like the overrides on the default
    let a = run_in(dir.path(), &["run", "--scenario", "partial.toml", "--json"]);
    let b = run_in(
        dir.path(),
        &[
            "run",
            "--set",
            "controller.beta2=0.2",
            "--set",
            "sensor.noise_std=1e-5",
            "--json",
        ],
    );
    assert_eq!(json(&a), json(&b));
    // config shows the merged result with the unit comments, and it loads back identical
    let c = run_in(dir.path(), &["config", "--scenario", "partial.toml"]);
    let text = stdout(&c);
    assert!(c.status.success(), "{}", stderr(&c));
    assert!(text.contains("beta2 = 0.2 "), "{text}");
    assert!(text.contains("# U [V]"), "unit comments kept: {text}");
    assert!(text.contains("noise_std = 0.00001 "), "{text}");
    let back = Scenario::from_toml(&text, "config output", &[]).unwrap();
    assert_eq!(back.into_inner(), expected);
    // an unknown key in a partial file is still an error with its line
    std::fs::write(dir.path().join("bad.toml"), "[sensor]\n\nnoise_sdt = 1.0\n").unwrap();
    let o = run_in(dir.path(), &["run", "--scenario", "bad.toml"]);
    assert_bad_input(&o, &["bad.toml line 3", "noise_sdt"]);
}

#[test]
fn a_run_summary_reruns_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let first = run_in(
        dir.path(),
        &[
            "run",
            "--controller",
            "tsm",
            "--seed",
            "7",
            "--set",
            "controller.beta1=0.9",
            "--out",
            "r1",
            "--json",
        ],
    );
    let first = json(&first);
    let again = run_in(
        dir.path(),
        &["run", "--scenario", "r1/summary.json", "--json"],
    );
    assert_eq!(
        json(&again),
        first,
        "controller, seed and every key come back from the summary"
    );
}

#[test]
fn a_compare_summary_reruns_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let args = ["--seeds", "2", "--no-robustness", "--json"];
    let mut a = vec!["compare", "--seed", "5", "--out", "c1"];
    a.extend(args);
    let first = json(&run_in(dir.path(), &a));
    let mut b = vec!["compare", "--scenario", "c1/summary.json", "--out", "c2"];
    b.extend(args);
    assert_eq!(json(&run_in(dir.path(), &b)), first);
}
