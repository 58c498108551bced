//! Synthetic experiments with known truth, for `identify`: a plant away from the paper's
//! defaults, logged from a simulated run as a rig would log it. Shared by the identify tests
//! (`tests/analysis/identify.rs`) and the identification study
//! (`examples/identify_study.rs`, which includes this file by path).

use smcbench_analysis::rig::{ControlSignal, Log, LogFormat};
use smcbench_sim::{ControllerKind, Engine, Sample, Scenario};

/// The plant the logs come from: K = 3.0, μ = 2 ms, F_c = 0.35, b = 1.5.
pub fn truth() -> Scenario {
    let mut s = Scenario::paper_default();
    s.plant.gain = 3.0;
    s.plant.lag = 2.0e-3;
    s.disturbance.coulomb = 0.35;
    s.disturbance.viscous = 1.5;
    s
}

/// A run of `kind` on `s` with `seed`, logged as (measured position, u_sm), and its metrics.
pub fn log_of(s: &Scenario, kind: ControllerKind, seed: u64) -> (Log, smcbench_sim::Metrics) {
    let v = s.validate().unwrap();
    let mut trace: Vec<Sample> = Vec::new();
    let m = Engine::new(&v, kind).unwrap().run(seed, &mut trace);
    (
        Log {
            origin: format!("{}-{seed}", kind.name()),
            rate: s.sensor.rate,
            t0: 0.0,
            x: trace.iter().map(|q| q.x_meas).collect(),
            control: trace.iter().map(|q| q.u_sm).collect(),
            signal: ControlSignal::USm,
            format: LogFormat::default(),
        },
        m,
    )
}

/// (name, true value, tolerance, relative?) of the tolerances.
pub fn tolerances(s: &Scenario) -> [(&'static str, f64, f64, bool); 5] {
    let r = s.plant.gain * s.plant.gravity_compensation - s.plant.gravity;
    [
        ("gain", s.plant.gain, 0.03, true),
        ("lag", s.plant.lag, 0.20, true),
        ("gravity_residual", r, 0.05, false),
        ("coulomb", s.disturbance.coulomb, 0.20, true),
        ("viscous", s.disturbance.viscous, 0.30, true),
    ]
}
