//! User plants through the library's orchestration: `compare_on` and a sweep on a
//! `CustomPlant`, equal to the engine's single runs, recorded, and refused on a resume with
//! another plant.

use std::sync::Arc;

use smcbench_analysis::compare::{compare_on, CompareOptions};
use smcbench_analysis::sweep::{run_sweep, Param, SweepDef, SweepOptions};
use smcbench_analysis::CustomPlant;
use smcbench_sim::plants::{Nominal, PlantModel};
use smcbench_sim::{ControllerKind, Engine, Scenario, ValidScenario};

/// m ẍ = v + d, μ v̇ = K u − v with a spring k x: the voice coil's linear part on a spring.
struct Sprung {
    k: f64,
}

impl PlantModel for Sprung {
    fn name(&self) -> &str {
        "sprung"
    }
    fn dim(&self) -> usize {
        3
    }
    fn derivative(&self, _t: f64, y: &[f64], u: f64, d: f64, dy: &mut [f64]) {
        dy[0] = y[1];
        dy[1] = (y[2] - self.k * y[0] + d) / 0.538;
        dy[2] = (3.28 * u - y[2]) / 1.2e-3;
    }
    fn nominal(&self) -> Nominal {
        Nominal {
            mass: 0.538,
            gain: 3.28,
            lag: 1.2e-3,
            feedforward: self.k * 0.015 / 3.28,
        }
    }
    fn force(&self, y: &[f64], _u: f64) -> f64 {
        y[2]
    }
}

fn short() -> ValidScenario {
    let mut s = ValidScenario::paper_default().into_inner();
    s.duration = 0.4;
    s.metrics.steady_from = 0.3;
    s.validate().unwrap()
}

#[test]
fn compare_on_a_user_plant_is_the_engines_runs_on_it() {
    let s = short();
    let plant = CustomPlant::fixed(Arc::new(Sprung { k: 10.0 }));
    let opts = CompareOptions {
        seeds: 3,
        robustness: false,
        traces: false,
        ..CompareOptions::default()
    };
    let kinds = [ControllerKind::Tsm, ControllerKind::EsSosmc];
    let c = compare_on(&s, Some(&plant), &kinds.map(Into::into), &opts).unwrap();
    assert_eq!(c.summary.custom_plant.as_deref(), Some("sprung"));
    for kind in kinds {
        let e = Engine::new(&s, kind)
            .unwrap()
            .with_plant(Arc::new(Sprung { k: 10.0 }))
            .unwrap();
        let alone = e.summarize(s.seed, &mut ());
        assert_eq!(
            serde_json::to_string(&c.summary.runs[kind.name()]).unwrap(),
            serde_json::to_string(&alone).unwrap(),
            "{kind:?}"
        );
    }
    // the prediction is the nominal model's (here the voice coil's linear part)
    let vc = smcbench_analysis::harmonic_balance_of(&s).unwrap();
    assert_eq!(c.summary.prediction.as_ref().unwrap().omega, vc.omega);
}

#[test]
fn a_sweep_on_a_user_plant_records_it_and_a_resume_needs_the_same_plant() {
    let s = short();
    let def = SweepDef::new(
        &s,
        vec![Param::parse("controller.beta1=0.8,0.9").unwrap()],
        2,
    )
    .unwrap();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sw");
    let sprung = CustomPlant::fixed(Arc::new(Sprung { k: 10.0 }));
    let opts = SweepOptions {
        plant: Some(&sprung),
        ..SweepOptions::default()
    };
    let r = run_sweep(&def, &out, &opts).unwrap();
    assert_eq!(r.ran, 4);
    let p = r.manifest.custom_plant.as_ref().unwrap();
    assert_eq!((p.name.as_str(), p.nominal.gain), ("sprung", 3.28));
    // the plant states no bound of its own disturbance: the column is empty (undefined) on
    // every row, the rows read back, and the cells' mean is undefined, not the scenario's part
    let csv = std::fs::read_to_string(out.join("results.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = header
        .iter()
        .position(|h| *h == "disturbance_bound")
        .unwrap();
    let e_col = header.iter().position(|h| *h == "energy").unwrap();
    for line in lines {
        let f: Vec<&str> = line.split(',').collect();
        assert_eq!(f[col], "", "{line}");
        assert!(!f[e_col].is_empty(), "{line}");
    }
    let m = smcbench_sim::METRICS
        .iter()
        .position(|k| k.name == "disturbance_bound")
        .unwrap();
    for c in &r.cells {
        assert!(c.moments[m].stats().is_none(), "cell {}", c.cell);
    }
    // a resume with the same plant finds every run done
    let again = run_sweep(
        &def,
        &out,
        &SweepOptions {
            resume: true,
            ..opts
        },
    )
    .unwrap();
    assert_eq!((again.ran, again.already), (0, 4));
    // another plant (another nominal model) is not the sweep in the directory
    let stiffer = CustomPlant::fixed(Arc::new(Sprung { k: 20.0 }));
    let e = run_sweep(
        &def,
        &out,
        &SweepOptions {
            resume: true,
            plant: Some(&stiffer),
            ..SweepOptions::default()
        },
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("custom_plant"), "{e}");
    // nor is the scenario's own plant
    let e = run_sweep(
        &def,
        &out,
        &SweepOptions {
            resume: true,
            ..SweepOptions::default()
        },
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("custom_plant"), "{e}");
    // and the manifest cannot be rerun as a scenario
    let m = Scenario::load(&out.join("manifest.json"), &[])
        .unwrap_err()
        .to_string();
    assert!(m.contains("user plant 'sprung'"), "{m}");
}
