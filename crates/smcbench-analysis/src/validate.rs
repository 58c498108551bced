//! Numerical validation of the derived formulas by simulation with the real controller.
//!
//! - [`simulate_cycle`]: one ES-SOSMC reaching cycle on σ̈ = u + d with a constant
//!   worst-case disturbance d = −D (realizes r_min) or d = +D (realizes r_max), sampled at
//!   1/h with exact integration of the piecewise-constant acceleration.
//! - [`simulate_chatter`]: the closed loop σ̈ = g·v, μ·v̇ = u − v with ES-SOSMC on σ sampled
//!   at a high rate (ideal extremum detection up to one fine sample), run to its steady limit
//!   cycle, whose frequency, amplitude and on-fraction are measured.

use serde::Serialize;
use smcbench_core::{Controller, DetectorKind, EsSosmc, EsSosmcParams, Surface};

use smcbench_sim::{ControllerKind, Engine, Sample, Scenario};

use crate::{check, AnalysisError};

/// Which worst case to realize.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Worst {
    /// d = −D: the fastest motion towards and past zero, weakest braking (r_min).
    Min,
    /// d = +D: the slowest motion, strongest braking, possibly a stall (r_max).
    Max,
}

/// One ES-SOSMC cycle from σ = σ_M = 1, σ̇ = 0 on σ̈ = u + d, d = ∓D: returns
/// σ_M,2/σ_M,1, the value of σ at the next σ̇ = 0.
pub fn simulate_cycle(
    beta1: f64,
    beta2: f64,
    u: f64,
    d: f64,
    worst: Worst,
    h: f64,
) -> Result<f64, AnalysisError> {
    check("step", h, "(0, 1e-3]", h > 0.0 && h <= 1e-3)?;
    crate::design::es_cycle(beta1, beta2, u, d)?;
    let mut c = EsSosmc::new(
        EsSosmcParams {
            amplitude: u,
            beta1,
            beta2,
            detector: DetectorKind::Sample,
            init_phase: false,
        },
        Surface::Position,
    )
    .map_err(|e| AnalysisError {
        name: e.param.name(),
        value: e.value,
        allowed: e.allowed().into(),
    })?;
    let dist = match worst {
        Worst::Min => -d,
        Worst::Max => d,
    };
    let (mut s, mut v) = (1.0f64, 0.0f64);
    for _ in 0..(100.0 / h) as u64 {
        let a = c.update(s, 0.0).u_sm + dist;
        let v1 = v + a * h;
        if v < 0.0 && v1 >= 0.0 && a != 0.0 {
            // σ̇ = 0 inside this step: the extremum, exactly for constant acceleration
            let t = -v / a;
            return Ok(s + v * t + 0.5 * a * t * t);
        }
        s += v * h + 0.5 * a * h * h;
        v = v1;
    }
    Err(AnalysisError {
        name: "beta1",
        value: beta1,
        allowed: "a pair whose cycle ends within 100 s".into(),
    })
}

/// One kept sample of the limit cycle.
struct Pt {
    t: f64,
    x: f64,
    u_sm: f64,
}

/// The simulated steady chattering.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct SimulatedChatter {
    /// Frequency of the limit cycle \[rad/s\].
    pub omega: f64,
    /// Amplitude of σ: half the mean peak-to-peak \[m\].
    pub amplitude: f64,
    /// Share of samples with u ≠ 0 \[-\].
    pub on_fraction: f64,
    /// Limit-cycle periods measured.
    pub periods: usize,
}

/// The most samples of one [`simulate_chatter`] run (60 periods at ≥ 10 kHz: a 33 s period).
pub const MAX_CHATTER_SAMPLES: f64 = 2e7;

/// Simulates σ̈ = g·v, μ v̇ = u − v under ES-SOSMC (β₁, β₂, U) at `rate` \[Hz\] (e.g. 10⁶) for
/// 60 predicted periods, and measures the last 20. The rate is lowered so that a period
/// has at most 20 000 samples (a slow cycle stays a short run), and a period must have at
/// least 100 samples (else the sampling, not the lag, would shape the cycle).
pub fn simulate_chatter(
    beta1: f64,
    beta2: f64,
    lag: f64,
    gain: f64,
    amplitude: f64,
    rate: f64,
) -> Result<SimulatedChatter, AnalysisError> {
    let hb = crate::harmonic::harmonic_balance(beta1, beta2, lag, gain, amplitude)?;
    check("rate", rate, "[1e4, 1e7]", (1e4..=1e7).contains(&rate))?;
    let period = 2.0 * std::f64::consts::PI / hb.omega;
    let rate = rate.min(20_000.0 / period).max(1e4);
    if rate * period < 100.0 {
        return Err(AnalysisError { name: "lag", value: lag, allowed: "a lag whose predicted period spans at least 100 samples at the simulation rate (1 MHz)".into() });
    }
    if 60.0 * period * rate > MAX_CHATTER_SAMPLES {
        return Err(AnalysisError { name: "lag", value: lag, allowed: "a lag whose predicted period is at most 2e7/(60*1e4) = 33 s for the simulation (60 periods at >= 10 kHz)".into() });
    }
    let mut s = Scenario::paper_default();
    smcbench_sim::plant::Plant::double_integrator(&mut s, gain, lag);
    let d = &mut s.disturbance;
    (d.coulomb, d.viscous, d.cogging) = (0.0, 0.0, 0.0);
    s.sensor.noise_std = 0.0;
    s.sensor.rate = rate;
    s.surface.kind = smcbench_sim::scenario::SurfaceKind::Position;
    s.controller.beta1 = beta1;
    s.controller.beta2 = beta2;
    s.controller.amplitude = amplitude;
    // start a few amplitudes away so the reaching phase is short
    s.plant.x0 = 5.0 * hb.amplitude;
    s.reference = 0.0;
    s.duration = 60.0 * period;
    s.metrics.steady_from = 0.5 * s.duration;
    s.disturbance.bound = 0.5 * gain * amplitude;
    let engine = s
        .validate()
        .and_then(|s| Engine::new(&s, ControllerKind::EsSosmc))
        .map_err(|_| AnalysisError {
            name: "beta1",
            value: beta1,
            allowed: "a simulable configuration".into(),
        })?;
    // keep (t, x, u_sm) of the last third only
    struct Tail {
        from: u64,
        keep: Vec<(f64, f64, f64)>,
    }
    impl smcbench_sim::Observer for Tail {
        fn sample(&mut self, q: &Sample) {
            if q.k >= self.from {
                self.keep.push((q.t, q.x, q.u_sm));
            }
        }
    }
    let n = s.samples();
    let mut obs = Tail {
        from: n * 2 / 3,
        keep: Vec::with_capacity((n / 3 + 1) as usize),
    };
    engine.run(1, &mut obs);
    let tail: Vec<Pt> = obs
        .keep
        .into_iter()
        .map(|(t, x, u_sm)| Pt { t, x, u_sm })
        .collect();
    let (mut maxima, mut minima) = (Vec::new(), Vec::new());
    for w in tail.windows(3) {
        if w[1].x > w[0].x && w[1].x >= w[2].x {
            maxima.push((w[1].t, w[1].x));
        }
        if w[1].x < w[0].x && w[1].x <= w[2].x {
            minima.push((w[1].t, w[1].x));
        }
    }
    if maxima.len() < 3 || minima.len() < 3 {
        return Err(AnalysisError {
            name: "beta1",
            value: beta1,
            allowed: "a pair that settles into a limit cycle".into(),
        });
    }
    let n = maxima.len() - 1;
    let omega = 2.0 * std::f64::consts::PI * n as f64 / (maxima[n].0 - maxima[0].0);
    let mean = |v: &[(f64, f64)]| v.iter().map(|p| p.1).sum::<f64>() / v.len() as f64;
    let amplitude = 0.5 * (mean(&maxima) - mean(&minima));
    let on_fraction =
        tail.iter().filter(|q| q.u_sm != 0.0).count() as f64 / tail.len().max(1) as f64;
    if !(omega.is_finite() && omega > 0.0 && amplitude.is_finite() && amplitude > 0.0) {
        return Err(AnalysisError {
            name: "beta1",
            value: beta1,
            allowed: "a pair that settles into a limit cycle of finite, nonzero amplitude".into(),
        });
    }
    Ok(SimulatedChatter {
        omega,
        amplitude,
        on_fraction,
        periods: n,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::design::es_cycle;

    #[test]
    fn worst_case_disturbances_realize_r_min_and_r_max() {
        // h = 1e-6: thresholds are crossed at most one sample late, a position error of
        // ~|σ̇|·h ≈ 1e-6 per switch, far inside the 1e-3 tolerance
        for &(b1, b2, u, d) in &[
            (0.85, 0.1, 1.0, 0.381),
            (0.7, 0.3, 1.0, 0.2),
            (0.9, 0.6, 2.0, 0.5),
            (0.6, -0.1, 1.0, 0.3),
            (0.95, 0.05, 1.0, 0.45),
        ] {
            let c = es_cycle(b1, b2, u, d).unwrap();
            let lo = simulate_cycle(b1, b2, u, d, Worst::Min, 1e-6).unwrap();
            let hi = simulate_cycle(b1, b2, u, d, Worst::Max, 1e-6).unwrap();
            assert!(
                (lo - c.r_min).abs() < 1e-3,
                "r_min {b1} {b2}: sim {lo} formula {}",
                c.r_min
            );
            assert!(
                (hi - c.r_max).abs() < 1e-3,
                "r_max {b1} {b2}: sim {hi} formula {} (stall {})",
                c.r_max,
                c.stall
            );
        }
    }

    #[test]
    fn slow_cycles_stay_short_runs_and_tiny_lags_are_refused() {
        // μ = 1 s: a 10 s period; the rate drops to keep 20 000 samples a period, and the
        // describing function's relative errors are those of μ = 1.2 ms (the loop is
        // self-similar in μ: ω ∝ 1/μ, A ∝ μ²)
        let sim = simulate_chatter(0.85, 0.1, 1.0, 1.0, 1.0, 1e6).unwrap();
        let hb = crate::harmonic::harmonic_balance(0.85, 0.1, 1.0, 1.0, 1.0).unwrap();
        assert!(
            ((sim.omega - hb.omega) / sim.omega).abs() < 0.04,
            "{} vs {}",
            sim.omega,
            hb.omega
        );
        assert_eq!(
            simulate_chatter(0.85, 0.1, 1e-9, 1.0, 1.0, 1e6)
                .unwrap_err()
                .name,
            "lag"
        );
    }

    #[test]
    fn long_chatter_periods_are_refused_not_simulated_for_hours() {
        // μ = 1e3 s: a 1e4 s period, 6e9 samples at 10 kHz; refused at once
        let t = std::time::Instant::now();
        let e = simulate_chatter(0.85, 0.1, 1e3, 1.0, 1.0, 1e6).unwrap_err();
        assert_eq!(e.name, "lag");
        assert!(t.elapsed().as_secs() < 5);
    }

    #[test]
    fn the_stall_branch_is_realized_too() {
        // (U − D)(1 − β₁) < D(β₁ − β₂): the coasting stops before β₂σ_M
        let (b1, b2, u, d) = (0.95, 0.05, 1.0, 0.45);
        let c = es_cycle(b1, b2, u, d).unwrap();
        assert!(c.stall);
        assert!(c.r_max > b2, "the cycle ends above β₂σ_M: {}", c.r_max);
    }

    #[test]
    fn harmonic_balance_against_the_simulated_limit_cycle() {
        // The paper's thresholds and lag with the voice coil's gain and amplitude, and two
        // other pairs. The describing function keeps only the first harmonic of the relay
        // output; the 1/(s²(μs + 1)) plant attenuates the third by ≥ 27×, but not to zero.
        // Observed over these five pairs: the describing function overestimates ω by 2.2–9.7 %
        // and underestimates A by 4.8–16 % (paper's pair: 2.2 % and 4.8 %). Tested: the sign
        // of both errors, the paper's pair at 4 % / 8 %, every pair at 12 % / 20 %.
        for &(b1, b2, mu, g, u) in &[
            (0.85, 0.1, 0.0012, smcbench_core::paper::CHATTER_GAIN, 0.8),
            (0.7, 0.3, 0.002, 1.0, 1.0),
            (0.6, 0.5, 0.0012, 6.0, 0.5),
            (0.9, 0.5, 0.001, 1.0, 1.0),
            (0.5, 0.2, 0.001, 1.0, 1.0),
        ] {
            let hb = crate::harmonic::harmonic_balance(b1, b2, mu, g, u).unwrap();
            let sim = simulate_chatter(b1, b2, mu, g, u, 1e6).unwrap();
            let ef = (sim.omega - hb.omega).abs() / sim.omega;
            let ea = (sim.amplitude - hb.amplitude).abs() / sim.amplitude;
            assert!(sim.periods >= 10);
            let (tf, ta) = if (b1, b2) == (0.85, 0.1) {
                (0.04, 0.08)
            } else {
                (0.12, 0.20)
            };
            assert!(
                ef < tf && sim.omega < hb.omega,
                "({b1}, {b2}) frequency: hb {} sim {}",
                hb.omega,
                sim.omega
            );
            assert!(
                ea < ta && sim.amplitude > hb.amplitude,
                "({b1}, {b2}) amplitude: hb {} sim {}",
                hb.amplitude,
                sim.amplitude
            );
        }
    }
}
