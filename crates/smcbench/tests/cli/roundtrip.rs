//! The round-trip property, for every artifact the tool writes (`Artifact::ALL`): produce
//! it, load it back through the one loader (`Invocation`), rerun what it records, and get the
//! same numbers bit for bit — or a one-line refusal naming what cannot be restored (a custom
//! controller). The numbers are compared as their JSON text: serde_json writes the shortest
//! text that reads back to the same f64, so equal text is equal bits.

use std::path::Path;

use crate::common::*;
use smcbench_analysis::compare::{compare, CompareOptions, CompareSummary};
use smcbench_analysis::invocation::{Artifact, Invocation};
use smcbench_analysis::rig::identify::{Held, Parameter::*};
use smcbench_analysis::rig::{identify, IdentifyOptions, Log, LogFormat};
use smcbench_analysis::sweep::{run_sweep, Param, SweepDef, SweepOptions};
use smcbench_analysis::{Contender, CustomController};
use smcbench_core::{AnyController, Controller, Step};
use smcbench_sim::{ControllerKind, Engine, Scenario, ScenarioError, ValidScenario};

/// A short scenario off the defaults (0.4 s, seed 11, a non-default gain pair and noise).
fn short() -> ValidScenario {
    Scenario::from_toml(
        "duration = 0.4\nseed = 11\n[metrics]\nsteady_from = 0.2\n[controller]\nbeta1 = 0.9\nbeta2 = 0.2\n[sensor]\nnoise_std = 3e-5\n",
        "short.toml",
        &[],
    )
    .unwrap()
}

/// `short()` on another plant kind, with one of its section's keys off its default.
fn on_plant(kind: &str) -> ValidScenario {
    let set = match kind {
        "dc-motor" => "dc_motor.inductance=0.002",
        _ => "pendulum.feedforward=0.02",
    };
    let values = [format!("plant.kind={kind}"), set.to_string()]
        .iter()
        .map(|a| smcbench_sim::scenario::parse_override(a).unwrap())
        .collect::<Vec<_>>();
    short().with_values(&values, "--set").unwrap()
}

fn write(dir: &Path, name: &str, bytes: &[u8]) -> std::path::PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

fn text<T: serde::Serialize>(v: &T) -> String {
    serde_json::to_string_pretty(v).unwrap()
}

/// The rerun of a run summary, as `smcbench run --scenario summary.json` does it: the
/// scenario's controller kind and seed.
fn rerun_run(inv: &Invocation) -> smcbench_sim::RunSummary {
    let s = &inv.scenario;
    Engine::new(s, s.controller.kind)
        .unwrap()
        .summarize(s.seed, &mut ())
}

/// The rerun of a compare summary, as `smcbench compare --scenario summary.json` does it
/// with no flags.
fn rerun_compare(inv: &Invocation) -> CompareSummary {
    let kinds = inv
        .controllers
        .clone()
        .expect("a compare summary records its controllers");
    let contenders: Vec<Contender> = kinds.into_iter().map(Contender::from).collect();
    let opts = CompareOptions {
        seeds: inv.seeds.expect("records its seed count"),
        robustness: inv.robustness.expect("records its robustness setting"),
        traces: false,
        ..CompareOptions::default()
    };
    compare(&inv.scenario, &contenders, &opts).unwrap().summary
}

fn sorted_lines(path: &Path) -> Vec<String> {
    let mut l: Vec<String> = std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(String::from)
        .collect();
    l.sort();
    l
}

/// One artifact kind: produce, load, rerun, compare. Every kind of `Artifact::ALL` has its
/// arm (the match is exhaustive: a new kind does not compile without a case here).
fn round_trip(a: Artifact, dir: &Path) {
    let s = short();
    match a {
        Artifact::RunSummary => {
            for kind in ControllerKind::ALL {
                let mut v = s.clone();
                v.set_controller(kind);
                let first = Engine::new(&v, kind).unwrap().summarize(v.seed, &mut ());
                let p = write(dir, "summary.json", text(&first).as_bytes());
                let inv = Invocation::load(&p, &[]).unwrap();
                assert_eq!(inv.recorded, a.recorded());
                assert_eq!(text(&rerun_run(&inv)), text(&first), "{}", kind.name());
            }
            // on the other plant kinds: the summary records the plant's whole section
            for plant in ["dc-motor", "pendulum"] {
                let v = on_plant(plant);
                let first = Engine::new(&v, v.controller.kind)
                    .unwrap()
                    .summarize(v.seed, &mut ());
                let p = write(dir, "summary.json", text(&first).as_bytes());
                let inv = Invocation::load(&p, &[]).unwrap();
                assert_eq!(inv.scenario.plant.kind.name(), plant);
                assert_eq!(text(&rerun_run(&inv)), text(&first), "{plant}");
            }
        }
        Artifact::CompareSummary => {
            // 4 seeds x 3 controllers with the robustness variants: the case
            let contenders = [
                ControllerKind::Tsm.into(),
                ControllerKind::EsSosmc.into(),
                ControllerKind::Sosmc.into(),
            ];
            let opts = CompareOptions {
                seeds: 4,
                robustness: true,
                traces: false,
                ..CompareOptions::default()
            };
            let first = compare(&s, &contenders, &opts).unwrap().summary;
            let p = write(dir, "summary.json", text(&first).as_bytes());
            let inv = Invocation::load(&p, &[]).unwrap();
            assert_eq!(inv.recorded, a.recorded());
            assert_eq!(inv.seeds, Some(4));
            assert_eq!(inv.robustness, Some(true));
            assert_eq!(inv.controllers.as_ref().map(Vec::len), Some(3));
            let again = rerun_compare(&inv);
            assert_eq!(again.seeds.len(), 4);
            assert_eq!(again.robustness.len(), 3);
            assert_eq!(text(&again), text(&first));
            // without the robustness variants it records that too
            let opts = CompareOptions {
                robustness: false,
                seeds: 2,
                ..opts
            };
            let first = compare(&s, &contenders[..2], &opts).unwrap().summary;
            let p = write(dir, "summary2.json", text(&first).as_bytes());
            let inv = Invocation::load(&p, &[]).unwrap();
            assert_eq!(inv.robustness, Some(false));
            assert_eq!(text(&rerun_compare(&inv)), text(&first));
            // on a DC motor, with the variants
            let opts = CompareOptions {
                robustness: true,
                seeds: 2,
                ..opts
            };
            let first = compare(&on_plant("dc-motor"), &contenders[..2], &opts)
                .unwrap()
                .summary;
            let p = write(dir, "summary3.json", text(&first).as_bytes());
            let inv = Invocation::load(&p, &[]).unwrap();
            assert_eq!(inv.scenario.dc_motor.as_ref().unwrap().inductance, 0.002);
            assert_eq!(text(&rerun_compare(&inv)), text(&first));
        }
        Artifact::SweepManifest => {
            let params = vec![
                Param::parse("controller.beta2=0,0.3").unwrap(),
                Param::parse("controller.kind=tsm,es-sosmc").unwrap(),
                Param::parse("plant.kind=voice-coil,pendulum").unwrap(),
            ];
            let def = SweepDef::new(&s, params, 2).unwrap();
            let (d1, d2) = (dir.join("sweep1"), dir.join("sweep2"));
            run_sweep(&def, &d1, &SweepOptions::default()).unwrap();
            let inv = Invocation::load(&d1.join("manifest.json"), &[]).unwrap();
            assert_eq!(inv.recorded, a.recorded());
            let (def2, shard) = inv.sweep.clone().expect("a manifest records its sweep");
            assert_eq!(def2, def);
            assert_eq!(shard, None);
            run_sweep(&def2, &d2, &SweepOptions::default()).unwrap();
            for f in ["manifest.json", "results.csv", "cells.csv"] {
                assert_eq!(sorted_lines(&d1.join(f)), sorted_lines(&d2.join(f)), "{f}");
            }
        }
        Artifact::IdentifiedToml => {
            let rig = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../testdata/rig");
            let format = LogFormat::load(&rig.join("log-format.toml")).unwrap();
            // the first 0.5 s of the example logs, three parameters free: the property is
            // the file's, not the fit's accuracy (tests/rig.rs checks that)
            let logs: Vec<Log> = ["rig-tsm.csv", "rig-es-sosmc.csv"]
                .iter()
                .map(|f| {
                    let mut l = Log::read(&rig.join(f), &format).unwrap();
                    l.x.truncate(5000);
                    l.control.truncate(5000);
                    l
                })
                .collect();
            let opts = IdentifyOptions {
                fixed: [Coulomb, Viscous, Cogging].map(Held::Parameter).to_vec(),
                ..IdentifyOptions::new(0.538)
            };
            let id = identify(&logs, &Scenario::paper_default(), &opts).unwrap();
            // the fitted values are not the defaults: the file carries them
            assert_ne!(id.scenario.plant.gain, Scenario::paper_default().plant.gain);
            let mut fitted = id.scenario.clone();
            fitted.duration = 0.4;
            fitted.metrics.steady_from = 0.2;
            let valid = fitted.validate().unwrap();
            // the file `identify` writes: a comment line, then the scenario's TOML
            let toml = format!("# identified by smcbench\n{}", valid.to_toml());
            let p = write(dir, "identified.toml", toml.as_bytes());
            let inv = Invocation::load(&p, &[]).unwrap();
            assert_eq!(inv.recorded, a.recorded());
            assert_eq!(*inv.scenario, *valid, "every key, bit for bit");
            for kind in [ControllerKind::Tsm, ControllerKind::EsSosmc] {
                let run = |v: &ValidScenario| {
                    let mut v = v.clone();
                    v.set_controller(kind);
                    text(&Engine::new(&v, kind).unwrap().summarize(v.seed, &mut ()))
                };
                assert_eq!(run(&inv.scenario), run(&valid), "{}", kind.name());
            }
        }
        Artifact::TunerToml => {
            // the page's state: its runs, and the TOML of its "download scenario"
            let hash = "seed=5&duration=0.4&metrics.steady_from=0.2&controller.beta2=0.3&controllers=tsm,es-sosmc,super-twisting";
            let page: serde_json::Value =
                serde_json::from_str(&smcbench_wasm::tune(smcbench_sim::DEFAULT_SCENARIO, hash))
                    .unwrap();
            assert_eq!(page["ok"], true, "{page}");
            let toml = page["toml"].as_str().unwrap();
            let p = write(dir, "tuner.toml", toml.as_bytes());
            let inv = Invocation::load(&p, &[]).unwrap();
            assert_eq!(inv.recorded, a.recorded());
            let runs = page["runs"].as_array().unwrap();
            assert_eq!(runs.len(), 3);
            for r in runs {
                let kind = ControllerKind::parse(r["controller"].as_str().unwrap()).unwrap();
                let mut v = inv.scenario.clone();
                v.set_controller(kind);
                let summary = Engine::new(&v, kind).unwrap().summarize(v.seed, &mut ());
                let ours: Vec<serde_json::Value> = smcbench_wasm::metric_texts(&summary)
                    .into_iter()
                    .map(|(k, t)| serde_json::json!([k, t]))
                    .collect();
                assert_eq!(&serde_json::Value::Array(ours), &r["values"], "{kind:?}");
            }
        }
        Artifact::ScenarioDict => {
            // Python's Scenario.to_dict() is the scenario's JSON object; from_dict reads it
            let dict = serde_json::to_value(Scenario::clone(&s)).unwrap();
            let p = write(dir, "scenario.json", dict.to_string().as_bytes());
            let inv = Invocation::load(&p, &[]).unwrap();
            assert_eq!(inv.recorded, a.recorded());
            assert_eq!(*inv.scenario, *s);
            let mut v = s.clone();
            v.set_controller(v.controller.kind);
            assert_eq!(
                text(&rerun_run(&inv)),
                text(&rerun_run(&Invocation::of_scenario(v)))
            );
        }
    }
}

#[test]
fn every_artifact_reruns_bit_for_bit() {
    for a in Artifact::ALL {
        let dir = tempfile::tempdir().unwrap();
        round_trip(a, dir.path());
    }
}

/// A built-in controller wrapped as a user's own.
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

fn mylaw(s: &ValidScenario) -> Result<Wrapped, ScenarioError> {
    ControllerKind::EsSosmc
        .build(s.parts())
        .map(Wrapped)
        .map_err(ScenarioError::from_param)
}

fn assert_refused(text: &str, origin: &str) {
    let e = Invocation::from_json(text, origin, &[])
        .expect_err("a custom controller's artifact must be refused")
        .to_string();
    assert_eq!(e.lines().count(), 1, "one line: {e}");
    assert!(
        e.contains(origin)
            && e.contains("custom controller 'mylaw'")
            && e.contains("cannot be rerun"),
        "{e}"
    );
    // the scenario loader (`--scenario`, Python's Scenario.load/from_dict) refuses too
    let e = Scenario::from_json(text, origin, &[])
        .unwrap_err()
        .to_string();
    assert!(e.contains("custom controller 'mylaw'"), "{e}");
}

#[test]
fn a_custom_controllers_artifacts_are_refused_in_one_line() {
    let s = short();
    // run summary: marked `"custom": true`
    let engine = Engine::custom(&s, "mylaw", mylaw(&s).unwrap()).unwrap();
    let summary = engine.summarize(s.seed, &mut ());
    assert!(summary.custom);
    let json = text(&summary);
    assert!(json.contains("\"custom\": true"), "{json}");
    assert_refused(&json, "run/summary.json");
    // the same without the marker (a file written before it): the name is not built in
    let mut v: serde_json::Value = serde_json::from_str(&json).unwrap();
    v.as_object_mut().unwrap().remove("custom");
    assert_refused(&v.to_string(), "old/summary.json");
    // a built-in run carries no marker
    let builtin = Engine::new(&s, s.controller.kind)
        .unwrap()
        .summarize(1, &mut ());
    assert!(!text(&builtin).contains("\"custom\""));
    // compare summary with a custom contender
    let contenders = [
        ControllerKind::Tsm.into(),
        CustomController::new("mylaw", mylaw).into(),
    ];
    let opts = CompareOptions {
        robustness: false,
        traces: false,
        ..CompareOptions::default()
    };
    let c = compare(&s, &contenders, &opts).unwrap().summary;
    assert_refused(&text(&c), "compare/summary.json");
    // sweep manifest with a custom controller
    let dir = tempfile::tempdir().unwrap();
    let def = SweepDef::new(&s, vec![Param::parse("controller.beta2=0,0.3").unwrap()], 1).unwrap();
    let custom = CustomController::new("mylaw", mylaw);
    let opts = SweepOptions {
        custom: Some(&custom),
        plant: None,
        ..SweepOptions::default()
    };
    run_sweep(&def, dir.path(), &opts).unwrap();
    let m = std::fs::read_to_string(dir.path().join("manifest.json")).unwrap();
    assert_refused(&m, "sweep/manifest.json");
}

#[test]
fn a_compare_summary_that_cannot_be_rerun_is_refused_naming_why() {
    let s = short();
    let contenders = [ControllerKind::Tsm.into(), ControllerKind::EsSosmc.into()];
    let opts = CompareOptions {
        seeds: 2,
        robustness: false,
        traces: false,
        ..CompareOptions::default()
    };
    let c = compare(&s, &contenders, &opts).unwrap().summary;
    let mut v: serde_json::Value = serde_json::to_value(&c).unwrap();
    v["seeds"] = serde_json::json!([11, 13]);
    let e = Invocation::from_json(&v.to_string(), "c.json", &[])
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("c.json") && e.contains("seeds are not seed, seed+1"),
        "{e}"
    );
    let mut v: serde_json::Value = serde_json::to_value(&c).unwrap();
    v["robustness"] =
        serde_json::json!([{"id": "gone", "description": "", "set": [], "findings": []}]);
    let e = Invocation::from_json(&v.to_string(), "c.json", &[])
        .unwrap_err()
        .to_string();
    assert!(e.contains("robustness variants [gone]"), "{e}");
    assert_eq!(e.lines().count(), 1);
}

/// The reproducer, end to end: `compare --scenario c1/summary.json` with no flags
/// reruns 4 seeds x 3 controllers with the robustness variants; flags given override.
#[test]
fn compare_reruns_its_summary_with_no_flags_and_flags_override() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let set = ["--set", "duration=0.3", "--set", "metrics.steady_from=0.2"];
    let mut a = vec!["compare", "--seed", "3", "--seeds", "4", "--controllers"];
    a.extend(["tsm,es-sosmc,sosmc", "--out", "c1", "--json"]);
    a.extend(set);
    let first = run_in(d, &a);
    assert!(first.status.success(), "{}", stderr(&first));
    let again = run_in(
        d,
        &[
            "compare",
            "--scenario",
            "c1/summary.json",
            "--out",
            "c2",
            "--json",
        ],
    );
    assert!(again.status.success(), "{}", stderr(&again));
    let (x, y): (serde_json::Value, serde_json::Value) = (
        serde_json::from_slice(&first.stdout).unwrap(),
        serde_json::from_slice(&again.stdout).unwrap(),
    );
    assert_eq!(y["seeds"].as_array().unwrap().len(), 4);
    assert_eq!(
        y["controllers"],
        serde_json::json!(["tsm", "es-sosmc", "sosmc"])
    );
    assert_eq!(y["robustness"].as_array().unwrap().len(), 3);
    assert_eq!(x, y, "bit for bit");
    // explicit flags win over the record
    let o = run_in(
        d,
        &[
            "compare",
            "--scenario",
            "c1/summary.json",
            "--out",
            "c3",
            "--json",
            "--seeds",
            "2",
            "--controllers",
            "tsm,es-sosmc",
            "--no-robustness",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let z: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(z["seeds"], serde_json::json!([3, 4]));
    assert_eq!(z["controllers"], serde_json::json!(["tsm", "es-sosmc"]));
    assert_eq!(z["robustness"], serde_json::json!([]));
}

/// `sweep --scenario manifest.json` with no --param reruns the recorded grid and seeds.
#[test]
fn sweep_reruns_its_manifest() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let o = run_in(
        d,
        &[
            "sweep",
            "--set",
            "duration=0.4",
            "--set",
            "metrics.steady_from=0.2",
            "--param",
            "controller.beta2=0,0.3",
            "--seeds",
            "2",
            "--out",
            "s1",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let o = run_in(
        d,
        &["sweep", "--scenario", "s1/manifest.json", "--out", "s2"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    for f in ["manifest.json", "results.csv", "cells.csv"] {
        assert_eq!(
            sorted_lines(&d.join("s1").join(f)),
            sorted_lines(&d.join("s2").join(f)),
            "{f}"
        );
    }
    let o = run_in(d, &["sweep", "--out", "s3"]);
    assert_bad_input(&o, &["--param"]);
}

/// `run` reruns one run: given a compare summary or a sweep manifest without `--controller`,
/// it refuses in one line naming the command that reruns what the file records (it used to
/// run the scenario's own controller, one of several, as if that were the artifact); with
/// `--controller` it runs that controller on the recorded scenario.
#[test]
fn run_refuses_a_compare_summary_or_sweep_manifest_without_a_controller() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let short = ["--set", "duration=0.3", "--set", "metrics.steady_from=0.2"];
    let mut args = vec![
        "compare",
        "--controllers",
        "tsm,pd",
        "--no-robustness",
        "--out",
        "c",
    ];
    args.extend(short);
    let o = run_in(d, &args);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_bad_input(
        &run_in(d, &["run", "--scenario", "c/summary.json"]),
        &[
            "c/summary.json: is a compare summary (2 controllers: tsm, pd)",
            "smcbench compare --scenario c/summary.json",
        ],
    );
    let o = run_in(
        d,
        &[
            "run",
            "--scenario",
            "c/summary.json",
            "--controller",
            "pd",
            "--json",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["controller"], "pd");
    let mut args = vec![
        "sweep",
        "--param",
        "controller.beta1=0.6,0.8",
        "--seeds",
        "1",
        "--out",
        "s",
    ];
    args.extend(short);
    let o = run_in(d, &args);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_bad_input(
        &run_in(d, &["run", "--scenario", "s/manifest.json"]),
        &[
            "s/manifest.json: is a sweep's manifest",
            "smcbench sweep --scenario s/manifest.json",
        ],
    );
}
