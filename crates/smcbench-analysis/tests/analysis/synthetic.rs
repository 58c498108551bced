//! Synthetic experiments with known truth, for `identify`: a plant away from the paper's
//! defaults, logged from a simulated run as a rig would log it. Shared by the identify tests
//! (`tests/analysis/identify.rs`) and the identification study
//! (`examples/identify_study.rs`, which includes this file by path).

// each of the two uses part of it
#![allow(dead_code)]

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

/// The truth ranges of the spread study (issue 28): μ ∈ [0.5, 4] ms, K ∈ [2, 5] N/V,
/// F_c ∈ [0, 0.6] N, b ∈ [0, 3] N s/m, and a gravity residual r = K·u_gr − G ∈ [−0.3, 0.3] N
/// (a rig's feed-forward tuned near its plant; a residual beyond K·U would pull the mover
/// off its setpoint). `n` truths by a Latin hypercube: each range cut into n equal strata,
/// one truth per stratum at its middle, the strata of the parameters paired by fixed
/// permutations (a multiplicative walk modulo n, one multiplier per parameter, coprime to n).
pub fn spread(n: usize) -> Vec<Scenario> {
    let ranges = [
        (2.0, 5.0),
        (0.5e-3, 4.0e-3),
        (0.0, 0.6),
        (0.0, 3.0),
        (-0.3, 0.3),
    ];
    let steps = [1usize, 3, 7, 9, 13];
    (0..n)
        .map(|i| {
            let v: Vec<f64> = ranges
                .iter()
                .zip(steps)
                .map(|(&(lo, hi), m)| {
                    let stratum = (i * m + m / 2) % n;
                    lo + (hi - lo) * (stratum as f64 + 0.5) / n as f64
                })
                .collect();
            let mut s = Scenario::paper_default();
            s.plant.gain = v[0];
            s.plant.lag = v[1];
            s.disturbance.coulomb = v[2];
            s.disturbance.viscous = v[3];
            s.plant.gravity = v[0] * s.plant.gravity_compensation - v[4];
            s
        })
        .collect()
}
