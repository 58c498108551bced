//! The artifact round trip: an arbitrary scenario TOML (plus up to three NUL-separated
//! `--set` overrides) that `Scenario::from_toml` accepts is written out as every artifact
//! kind the tool writes (`Artifact::ALL`: run summary, compare summary, sweep manifest,
//! identified.toml, the tuner's download, Python's `Scenario.to_dict`) and loaded back
//! through `Invocation`, the one loader of every rerun. Invariants: no panic; each loads back
//! the identical scenario and everything else the artifact records (controllers, seed count,
//! robustness, sweep grid); the same artifacts marked as made by a custom controller are
//! refused in one line naming it; a rejected input is one non-empty line.
//!
//! The summaries' result fields come from one short real run of the default scenario (made
//! once), with the fuzzed scenario put in: the loader reads what says what ran, the results
//! are not rerun here (tests/roundtrip.rs reruns them bit for bit).
#![no_main]

use std::sync::OnceLock;

use libfuzzer_sys::fuzz_target;
use serde_json::{json, Value};
use smcbench_analysis::compare::{compare, CompareOptions};
use smcbench_analysis::invocation::{Artifact, Invocation, Recorded};
use smcbench_analysis::sweep::{Manifest, Param, SweepDef};
use smcbench_sim::{ControllerKind, Engine, Scenario, ValidScenario};

/// (run summary, compare summary) of a short default run, as JSON values.
fn templates() -> &'static (Value, Value) {
    static T: OnceLock<(Value, Value)> = OnceLock::new();
    T.get_or_init(|| {
        let s = Scenario::from_toml("duration = 0.05\n[metrics]\nsteady_from = 0.02\n", "t", &[])
            .expect("the template scenario is valid");
        let run = Engine::new(&s, s.controller.kind)
            .expect("builds")
            .summarize(s.seed, &mut ());
        let opts = CompareOptions {
            seeds: 2,
            robustness: true,
            traces: false,
            threads: Some(1),
            progress: None,
        };
        let kinds = [ControllerKind::Tsm.into(), ControllerKind::EsSosmc.into()];
        let c = compare(&s, &kinds, &opts).expect("the template compare runs");
        (
            serde_json::to_value(run).expect("serializes"),
            serde_json::to_value(c.summary).expect("serializes"),
        )
    })
}

fn one_line(e: &impl std::fmt::Display) -> String {
    let m = e.to_string();
    assert!(!m.is_empty() && !m.contains('\n'), "one line: {m:?}");
    m
}

fn load_json(v: &Value, what: &str) -> Invocation {
    let text = serde_json::to_string_pretty(v).expect("serializes");
    Invocation::from_json(&text, what, &[])
        .unwrap_or_else(|e| panic!("{what} loads back: {e}\n{text}"))
}

fn refused(v: &Value, what: &str) {
    let text = serde_json::to_string(v).expect("serializes");
    match Invocation::from_json(&text, what, &[]) {
        Ok(_) => panic!("{what} of a custom controller must be refused\n{text}"),
        Err(e) => {
            let m = one_line(&e);
            assert!(m.contains("custom controller 'mylaw'"), "{m}");
        }
    }
}

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let mut parts = text.split('\0');
    let toml = parts.next().unwrap_or_default();
    let overrides: Vec<String> = parts.take(3).map(String::from).collect();
    let v: ValidScenario = match Scenario::from_toml(toml, "fuzz.toml", &overrides) {
        Ok(v) => v,
        Err(e) => {
            one_line(&e);
            return;
        }
    };
    let s = Scenario::clone(&v);
    let scenario = serde_json::to_value(&s).expect("a scenario serializes");
    let (run, cmp) = templates();
    for a in Artifact::ALL {
        let inv = match a {
            Artifact::RunSummary => {
                let mut r = run.clone();
                r["scenario"] = scenario.clone();
                r["controller"] = json!(s.controller.kind.name());
                r["seed"] = json!(s.seed);
                let inv = load_json(&r, "summary.json");
                r["custom"] = json!(true);
                r["controller"] = json!("mylaw");
                refused(&r, "summary.json");
                inv
            }
            Artifact::CompareSummary => {
                let mut c = cmp.clone();
                c["scenario"] = scenario.clone();
                c["seed"] = json!(s.seed);
                c["seeds"] = json!([s.seed, s.seed.wrapping_add(1)]);
                let inv = load_json(&c, "compare summary.json");
                assert_eq!(inv.seeds, Some(2));
                assert_eq!(inv.robustness, Some(true));
                assert_eq!(
                    inv.controllers,
                    Some(vec![ControllerKind::Tsm, ControllerKind::EsSosmc])
                );
                c["controllers"] = json!(["tsm", "mylaw"]);
                refused(&c, "compare summary.json");
                inv
            }
            Artifact::SweepManifest => {
                let kind = s.controller.kind.name();
                let param = Param::parse(&format!("controller.kind={kind}")).expect("parses");
                let def = SweepDef {
                    params: vec![param],
                    seeds: 2,
                    base_seed: s.seed,
                    scenario: s.clone(),
                };
                let mut m = serde_json::to_value(Manifest::new(&def, None)).expect("serializes");
                let inv = load_json(&m, "manifest.json");
                let (back, shard) = inv.sweep.clone().expect("a manifest records its sweep");
                assert_eq!(back, def, "the sweep definition round-trips");
                assert_eq!(shard, None);
                m["controller"] = json!("mylaw");
                refused(&m, "manifest.json");
                inv
            }
            Artifact::IdentifiedToml | Artifact::TunerToml => {
                let text = format!("# written by smcbench\n{}", v.to_toml());
                Invocation::from_toml(&text, "identified.toml", &[])
                    .unwrap_or_else(|e| panic!("{a:?} loads back: {e}\n{text}"))
            }
            Artifact::ScenarioDict => load_json(&scenario, "scenario dict"),
        };
        assert_eq!(inv.recorded, a.recorded(), "{a:?}");
        assert_eq!(inv.scenario, v, "{a:?}: the scenario round-trips");
        if inv.recorded == Recorded::Scenario {
            assert!(inv.controllers.is_none() && inv.seeds.is_none());
        }
    }
});
