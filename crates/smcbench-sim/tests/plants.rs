//! Plants other than the voice coil: the built-in kinds from a scenario, user plants from the
//! library, their validation, divergence, batches and reruns.

use std::sync::Arc;

use smcbench_sim::disturbance::DisturbanceBound;
use smcbench_sim::plants::{Nominal, PlantKind, PlantModel};
use smcbench_sim::{ControllerKind, Engine, Scenario, ValidScenario};
use smcbench_sim::{MetricDef, Undefined};

fn scenario(toml: &str, sets: &[&str]) -> Result<ValidScenario, String> {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    Scenario::from_toml(toml, "test.toml", &sets).map_err(|e| e.to_string())
}

#[test]
fn a_kind_takes_its_sections_defaults_and_the_valid_scenario_records_them() {
    for (kind, name) in [
        (PlantKind::DcMotor, "dc-motor"),
        (PlantKind::Pendulum, "pendulum"),
    ] {
        let v = scenario("", &[&format!("plant.kind={name}")]).unwrap();
        assert_eq!(v.plant.kind, kind);
        assert_eq!(kind.name(), name);
        let json = serde_json::to_string(&*v).unwrap();
        // the section is written out, so that the artifact reruns what ran
        let section = if kind == PlantKind::DcMotor {
            "\"dc_motor\":{"
        } else {
            "\"pendulum\":{"
        };
        assert!(json.contains(section), "{json}");
        assert!(json.contains(&format!("\"kind\":\"{name}\"")), "{json}");
        // and reads back to the same scenario (TOML and JSON)
        let back = Scenario::from_json(&json, "back.json", &[]).unwrap();
        assert_eq!(*back, *v);
        let back = Scenario::from_toml(&v.to_toml(), "back.toml", &[]).unwrap();
        assert_eq!(*back, *v);
        let back = Scenario::from_toml(&v.to_annotated_toml(), "back.toml", &[]).unwrap();
        assert_eq!(*back, *v);
    }
    // the voice coil's scenario has neither key: its serialized form is as before
    let json = serde_json::to_string(&*ValidScenario::paper_default()).unwrap();
    assert!(
        !json.contains("\"kind\":\"voice-coil\"") && !json.contains("dc_motor"),
        "{json}"
    );
}

#[test]
fn a_section_of_a_kind_is_set_key_by_key_and_checked_with_its_key_and_line() {
    let v = scenario(
        "[plant]\nkind = \"dc-motor\"\n[dc_motor]\nresistance = 2.0\n",
        &[],
    )
    .unwrap();
    let m = v.dc_motor.as_ref().unwrap();
    assert_eq!(m.resistance, 2.0);
    assert_eq!(m.torque_constant, 3.0); // the rest at their defaults
    assert_eq!(v.nominal().gain, 1.5); // K_t/R
    let e = scenario(
        "[plant]\nkind = \"dc-motor\"\n[dc_motor]\nresistance = 0.0\n",
        &[],
    )
    .unwrap_err();
    assert!(
        e.contains("dc_motor.resistance") && e.contains("(0, inf)") && e.contains("line 4"),
        "{e}"
    );
    let e = scenario("", &["plant.kind=pendulum", "pendulum.inertia=-1"]).unwrap_err();
    assert!(
        e.contains("pendulum.inertia") && e.contains("-1") && e.contains("--set"),
        "{e}"
    );
    let e = scenario("", &["plant.kind=pendulum", "pendulum.stiffness=1"]).unwrap_err();
    assert!(e.contains("stiffness"), "{e}");
    let e = scenario("", &["plant.kind=stepper"]).unwrap_err();
    assert!(
        e.contains("voice-coil") && e.contains("dc-motor") && e.contains("pendulum"),
        "{e}"
    );
}

#[test]
fn a_section_no_plant_reads_is_refused_not_ignored() {
    // the key moved off its default is blamed, with the line it is on
    let e = scenario("[dc_motor]\nresistance = 2.0\n", &[]).unwrap_err();
    assert!(
        e.contains("line 2")
            && e.contains("dc_motor.resistance = 2")
            && e.contains("only with plant.kind = \"dc-motor\"")
            && e.contains("[dc_motor]"),
        "{e}"
    );
    let e = scenario("", &["plant.kind=dc-motor", "pendulum.mass=2"]).unwrap_err();
    assert!(
        e.contains("pendulum.mass = 2") && e.contains("[pendulum]"),
        "{e}"
    );
    // a section at its defaults: the kind is what is wrong
    let e = scenario("[pendulum]\ngain = 3.0\n", &[]).unwrap_err();
    assert!(
        e.contains("plant.kind = \"voice-coil\"")
            && e.contains("\"pendulum\" when a [pendulum] section"),
        "{e}"
    );
    // a voice-coil key moved off its default is a parameter the other plant would ignore
    let e = scenario("", &["plant.kind=dc-motor", "plant.mass=2"]).unwrap_err();
    assert!(
        e.contains("plant.mass = 2")
            && e.contains("its default 0.538 when plant.kind = \"dc-motor\"")
            && e.contains("[dc_motor]"),
        "{e}"
    );
    let e = scenario(
        "[plant]\nkind = \"pendulum\"\ngravity_compensation = 0.5\n",
        &[],
    )
    .unwrap_err();
    assert!(
        e.contains("plant.gravity_compensation") && e.contains("line 3"),
        "{e}"
    );
}

#[test]
fn every_kind_runs_the_benchmark_pair_and_batches_equal_single_runs() {
    for name in ["dc-motor", "pendulum"] {
        let v = scenario("", &[&format!("plant.kind={name}")]).unwrap();
        for kind in [ControllerKind::Tsm, ControllerKind::EsSosmc] {
            let e = Engine::new(&v, kind).unwrap();
            assert!(!e.on_voice_coil());
            assert_eq!(e.plant_name(), name);
            let m = e.run(1, &mut ());
            assert!(m.diverged_at.is_none());
            assert!(m.settling_time.is_some(), "{name} {kind:?} did not settle");
            let seeds = [1, 2, 3, 4, 5];
            let many = e.run_many(&seeds);
            for (m, &q) in many.iter().zip(&seeds) {
                assert_eq!(format!("{m:?}"), format!("{:?}", e.run(q, &mut ())));
            }
        }
    }
}

#[test]
fn the_trace_force_is_the_actuators_output() {
    let v = scenario("", &["plant.kind=dc-motor"]).unwrap();
    let e = Engine::new(&v, ControllerKind::Tsm).unwrap();
    let mut t = Vec::new();
    e.run(1, &mut t);
    // K_t·i: zero at rest, then following u/R with the lag L/R (u = ±0.8 V: |K_t i| ≤ 2.4)
    assert_eq!(t[0].force, 0.0);
    assert!(t.iter().all(|s| s.force.abs() <= 3.0 * 0.8 / 1.0 + 1e-9));
    assert!(t[50].force.abs() > 1.0, "{}", t[50].force);
}

/// m ẍ = K u + d, with a blow-up past |x| > 1 to test divergence.
/// It states nothing of its own disturbance (the trait's default).
struct Toy {
    blow_up: bool,
}

impl PlantModel for Toy {
    fn name(&self) -> &str {
        "toy"
    }
    fn dim(&self) -> usize {
        2
    }
    fn derivative(&self, t: f64, y: &[f64], u: f64, d: f64, dy: &mut [f64]) {
        dy[0] = y[1];
        dy[1] = (3.28 * u + d) / 0.538;
        if self.blow_up && t > 0.25 {
            dy[1] = f64::NAN;
        }
    }
    fn nominal(&self) -> Nominal {
        Nominal {
            mass: 0.538,
            gain: 3.28,
            lag: 0.0,
            feedforward: 0.0,
        }
    }
}

/// The toy, stating `.1` of its own disturbance.
struct Stated(Toy, DisturbanceBound);

impl PlantModel for Stated {
    fn name(&self) -> &str {
        "stated"
    }
    fn dim(&self) -> usize {
        self.0.dim()
    }
    fn derivative(&self, t: f64, y: &[f64], u: f64, d: f64, dy: &mut [f64]) {
        self.0.derivative(t, y, u, d, dy)
    }
    fn nominal(&self) -> Nominal {
        self.0.nominal()
    }
    fn disturbance_bound(&self, _: f64, _: f64, _: f64, _: f64) -> Option<DisturbanceBound> {
        Some(self.1)
    }
}

fn toy(blow_up: bool) -> Toy {
    Toy { blow_up }
}

#[test]
fn a_user_plant_runs_in_the_engine_and_its_summary_cannot_be_rerun() {
    let v = ValidScenario::paper_default();
    let e = Engine::new(&v, ControllerKind::EsSosmc)
        .unwrap()
        .with_plant(Arc::new(toy(false)))
        .unwrap();
    assert_eq!(e.plant_name(), "toy");
    let s = e.summarize(1, &mut ());
    assert!(s.settling_time.is_some());
    assert_eq!(s.custom_plant.as_deref(), Some("toy"));
    let json = serde_json::to_string(&s).unwrap();
    let err = Scenario::from_json(&json, "summary.json", &[])
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("user plant 'toy'") && err.contains("cannot be rerun"),
        "{err}"
    );
    // the voice coil's summary has no such key
    let vc = Engine::new(&v, ControllerKind::EsSosmc)
        .unwrap()
        .summarize(1, &mut ());
    assert!(!serde_json::to_string(&vc).unwrap().contains("custom_plant"));
}

/// Undefined is null: a user plant that states nothing of what it adds to its nominal model
/// has no disturbance bound (the scenario's components alone would understate |d|), and no
/// flag compares it with D or K·U; one that states its part has the sum.
#[test]
fn a_user_plants_disturbance_bound_exists_only_when_the_plant_states_its_own() {
    let v = ValidScenario::paper_default();
    let on = |p: Arc<dyn PlantModel>| {
        Engine::new(&v, ControllerKind::EsSosmc)
            .unwrap()
            .with_plant(p)
            .unwrap()
            .summarize(1, &mut ())
    };
    let unknown = on(Arc::new(toy(false)));
    assert_eq!(unknown.disturbance_bound, None);
    assert_eq!(unknown.disturbance_components, None);
    assert_eq!(unknown.disturbance_exceeds_authority, None);
    assert_eq!(unknown.disturbance_exceeds_design_bound, None);
    let metric = MetricDef::find("disturbance_bound").unwrap();
    assert_eq!(metric.value(&unknown), Err(Undefined::NoPlantBound));
    let json: serde_json::Value = serde_json::to_value(&unknown).unwrap();
    for k in [
        "disturbance_bound",
        "disturbance_components",
        "disturbance_exceeds_authority",
        "disturbance_exceeds_design_bound",
    ] {
        assert!(json[k].is_null(), "{k}: {}", json[k]);
    }

    // stated: none of its own (the plant is its nominal model) -> the scenario's part
    let nominal = on(Arc::new(Stated(toy(false), DisturbanceBound::ZERO)));
    let b = nominal.disturbance_components.unwrap();
    assert!(b.coulomb > 0.0 && b.cogging > 0.0, "{b:?}");
    assert_eq!(b.gravity_residual, 0.0);
    assert_eq!(nominal.disturbance_bound, Some(b.total));
    assert_eq!(metric.value(&nominal), Ok(b.total));
    assert_eq!(
        nominal.disturbance_exceeds_design_bound,
        Some(b.total > v.disturbance.bound)
    );
    // stated: a viscous part of its own, added to the scenario's
    let own = on(Arc::new(Stated(
        toy(false),
        DisturbanceBound {
            viscous: 5.0,
            total: 5.0,
            ..DisturbanceBound::ZERO
        },
    )));
    let o = own.disturbance_components.unwrap();
    assert_eq!(o.viscous, b.viscous + 5.0);
    assert_eq!(own.disturbance_bound, Some(b.total + 5.0));
    assert_eq!(own.disturbance_exceeds_authority, Some(true));
    let inf = on(Arc::new(Stated(
        toy(false),
        DisturbanceBound {
            cogging: f64::INFINITY,
            total: f64::INFINITY,
            ..DisturbanceBound::ZERO
        },
    )));
    // a stated bound that is not finite: not finite, not "states none"
    assert_eq!(metric.value(&inf), Err(Undefined::NotFinite));
    assert_eq!(inf.disturbance_exceeds_design_bound, Some(true));
    // the built-in plants state theirs
    for kind in ["dc-motor", "pendulum"] {
        let s = scenario("", &[&format!("plant.kind={kind}")]).unwrap();
        let r = Engine::new(&s, ControllerKind::EsSosmc)
            .unwrap()
            .summarize(1, &mut ());
        assert!(r.disturbance_bound.is_some_and(|b| b > 0.0), "{kind}");
    }
}

#[test]
fn a_user_plant_that_turns_non_finite_stops_the_run_as_diverged_at_that_time() {
    let v = ValidScenario::paper_default();
    let e = Engine::new(&v, ControllerKind::Tsm)
        .unwrap()
        .with_plant(Arc::new(toy(true)))
        .unwrap();
    let mut t = Vec::new();
    let m = e.run(1, &mut t);
    // the period [0.2500, 0.2501] evaluates f past 0.25 s: the state at 0.2501 s is NaN
    assert_eq!(m.diverged_at, Some(2501.0 * 1e-4));
    assert_eq!(t.len(), 2501);
    let s = e.summary(1, &m);
    assert_eq!(s.diverged_at, Some(0.2501));
    assert!(s.settling_time.is_none() && s.ss_rms.is_none());
}

#[test]
fn a_user_plant_with_an_unusable_nominal_model_is_refused() {
    struct Bad;
    impl PlantModel for Bad {
        fn name(&self) -> &str {
            "bad"
        }
        fn dim(&self) -> usize {
            2
        }
        fn derivative(&self, _: f64, _: &[f64], _: f64, _: f64, dy: &mut [f64]) {
            dy.fill(0.0);
        }
        fn nominal(&self) -> Nominal {
            Nominal {
                mass: 1.0,
                gain: -2.0,
                lag: 0.0,
                feedforward: 0.0,
            }
        }
    }
    let v = ValidScenario::paper_default();
    let e = Engine::new(&v, ControllerKind::Tsm)
        .unwrap()
        .with_plant(Arc::new(Bad))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("plant.nominal.gain") && e.contains("-2") && e.contains("(0, inf)"),
        "{e}"
    );
}

/// The ODE plants' RK4 is fourth order: open loop under a bang-bang input, the error against
/// a converged reference drops ~16× per halving of the step.
#[test]
fn the_built_in_plants_integrate_to_fourth_order() {
    for name in ["dc-motor", "pendulum"] {
        let run = |sub: u32| {
            let v = scenario(
                "",
                &[
                    &format!("plant.kind={name}"),
                    &format!("integrator.substeps={sub}"),
                ],
            )
            .unwrap();
            let e = Engine::new(&v, ControllerKind::Tsm).unwrap();
            smcbench_sim::integrator_accuracy(&e, 1, &[1, 2, 4], 64)
        };
        let acc = run(1);
        let (e1, e2, e4) = (acc[0].1, acc[1].1, acc[2].1);
        assert!(e1 / e2 > 12.0 && e2 / e4 > 12.0, "{name}: {acc:?}");
        assert!(e1 < 1e-9, "{name}: error at one substep {e1}");
    }
}
