//! The paper's benchmark on your own plant: TSM against ES-SOSMC on a flexure-guided
//! positioning stage (a mover on leaf springs with a stiffening flexure, driven by a lagged
//! voice coil), a plant smcbench does not ship. The plant is a `PlantModel` (its ODE, its
//! nominal model for the surface and the design); the library's `compare_on` runs the
//! benchmark on it with the scenario's sensor, noise, disturbance and estimator, over 8 seeds,
//! with the five findings evaluated on the plant's nominal model.
//!
//! It then times one run on the user plant against one run on the built-in voice coil at the
//! same step count (a benchmark, printed, not asserted).
//!
//! `cargo run --release -p smcbench-analysis --example user_plant`

use std::sync::Arc;
use std::time::Instant;

use smcbench_analysis::compare::{compare_on, CompareOptions};
use smcbench_analysis::CustomPlant;
use smcbench_sim::disturbance::DisturbanceBound;
use smcbench_sim::plants::{Nominal, PlantModel};
use smcbench_sim::{ControllerKind, Engine, ValidScenario};

/// m ẍ = v − k x − k₃ x³ + d,  μ v̇ = K u − v: the flexure pulls the mover back with a force
/// that stiffens with the stroke, which the nominal model (a free mass) does not know. As the
/// paper compensates gravity, a constant feedforward holds the flexure's force at the target
/// (ES-SOSMC's zero-control phases leave the mover to the springs otherwise).
struct FlexureStage {
    mass: f64,
    gain: f64,
    lag: f64,
    stiffness: f64,
    cubic: f64,
    target: f64,
}

impl FlexureStage {
    fn spring(&self, x: f64) -> f64 {
        self.stiffness * x + self.cubic * x * x * x
    }
}

impl PlantModel for FlexureStage {
    fn name(&self) -> &str {
        "flexure-stage"
    }

    fn dim(&self) -> usize {
        3
    }

    fn derivative(&self, _t: f64, y: &[f64], u: f64, d: f64, dy: &mut [f64]) {
        let (x, xdot, v) = (y[0], y[1], y[2]);
        dy[0] = xdot;
        dy[1] = (v - self.spring(x) + d) / self.mass;
        dy[2] = (self.gain * u - v) / self.lag;
    }

    fn nominal(&self) -> Nominal {
        Nominal {
            mass: self.mass,
            gain: self.gain,
            lag: self.lag,
            feedforward: self.spring(self.target) / self.gain,
        }
    }

    /// The coil force v.
    fn force(&self, y: &[f64], _u: f64) -> f64 {
        y[2]
    }

    /// What the stage adds to its nominal model (a free mass): the springs' force less the
    /// feedforward's, at worst at an end of the stroke (the springs are monotonic). Without
    /// this the summary's `disturbance_bound` is null: the scenario's friction alone would
    /// understate |d|.
    fn disturbance_bound(
        &self,
        x_min: f64,
        x_max: f64,
        _v_max: f64,
        _u_max: f64,
    ) -> Option<DisturbanceBound> {
        let held = self.spring(self.target);
        let springs = (self.spring(x_min) - held)
            .abs()
            .max((self.spring(x_max) - held).abs());
        Some(DisturbanceBound {
            gravity_residual: springs,
            total: springs,
            ..DisturbanceBound::ZERO
        })
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let stage = Arc::new(FlexureStage {
        mass: 0.538,
        gain: 3.28,
        lag: 1.2e-3,
        stiffness: 20.0, // N/m: 0.3 N at the 15 mm target
        cubic: 5.0e4,    // N/m³: another 0.17 N there
        target: 0.015,
    });
    // the paper's experiment, its sensor, noise and friction, on the stage
    let scenario = ValidScenario::paper_default();
    assert_eq!(scenario.reference, stage.target);
    let plant = CustomPlant::fixed(stage.clone());
    let controllers = [ControllerKind::Tsm.into(), ControllerKind::EsSosmc.into()];
    let opts = CompareOptions {
        seeds: 8,
        traces: false,
        ..CompareOptions::default()
    };
    let report = compare_on(&scenario, Some(&plant), &controllers, &opts)?;
    let s = &report.summary;
    assert_eq!(s.custom_plant.as_deref(), Some("flexure-stage"));
    println!(
        "TSM vs ES-SOSMC on a user plant ({}), 8 seeds",
        stage.name()
    );
    println!(
        "{:<10} {:>12} {:>12} {:>12}",
        "", "settling s", "energy V·s", "ss_rms m"
    );
    for name in &s.controllers {
        let r = &s.runs[name];
        let settling = r
            .settling_time
            .map_or("not settled".to_string(), |t| format!("{t:.4}"));
        let rms = r.ss_rms.map_or("—".to_string(), |e| format!("{e:.3e}"));
        println!("{name:<10} {settling:>12} {:>12.4} {rms:>12}", r.energy);
    }
    let es = &s.runs["es-sosmc"];
    let bound = es
        .disturbance_bound
        .expect("the stage states its own bound");
    println!(
        "worst-case |d| over ES-SOSMC's run (friction, cogging and the springs): {bound:.3} N \
         against D = {} N and K·U = {:.3} N",
        es.disturbance_design_bound, es.authority
    );
    println!("findings (first seed; share of the 8 seeds that hold):");
    for f in &s.findings {
        println!(
            "  {}. {} — {} ({:.0} %)",
            f.id,
            f.title,
            f.status.text(),
            100.0 * f.share
        );
    }
    // one seed per controller settled on this plant: the benchmark is meaningful on it
    for name in &s.controllers {
        assert!(s.settled[name] > 0, "{name} never settled on the stage");
    }

    // cost of a run on the user plant against the built-in voice coil, same step count
    let tsm = Engine::new(&scenario, ControllerKind::EsSosmc)?;
    let user = tsm.clone().with_plant(stage)?;
    let time = |e: &Engine, n: u32| {
        let t0 = Instant::now();
        for seed in 0..n as u64 {
            std::hint::black_box(e.run(seed, &mut ()));
        }
        t0.elapsed().as_secs_f64() * 1e3 / n as f64
    };
    time(&tsm, 3);
    time(&user, 3);
    let (builtin_ms, user_ms) = (time(&tsm, 20), time(&user, 20));
    println!(
        "one run (10,000 samples): voice coil {builtin_ms:.2} ms, user plant {user_ms:.2} ms, ratio {:.2}",
        user_ms / builtin_ms
    );
    Ok(())
}
