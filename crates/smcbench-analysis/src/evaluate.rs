//! The design and chattering evaluations behind `smcbench design` and `smcbench chatter`, as
//! library calls on typed inputs: every number is a **derived bound** (docs/theory.md), never
//! a number published in the paper.
//!
//! ```
//! use smcbench_analysis::evaluate::{design, DesignRequest};
//!
//! let d = design(&DesignRequest { ratio: Some(0.381), beta1: Some(0.85), ..Default::default() })?;
//! assert!(d.admissible && d.beta2_opt.is_some());
//! # Ok::<(), smcbench_analysis::Error>(())
//! ```

use serde::Serialize;
use smcbench_core::admissible;
use smcbench_sim::ValidScenario;

use crate::design::{
    alpha_window, beta1_for_j_hat_max, beta1_min_j_hat, es_cycle, j, j_hat, optimal_beta2,
    ratio_in_range, sosmc_cycle, RATIO_ALLOWED,
};
use crate::error::{Error, Result};
use crate::harmonic::{harmonic_balance, HarmonicBalance};
use crate::validate::{simulate_chatter, SimulatedChatter};
use crate::AnalysisError;

/// β₁ when neither a flag, Ĵ_max nor a scenario gives one: the paper's 0.85 (Sec. IV).
pub const PAPER_BETA1: f64 = 0.85;

/// Everything `design --json` prints.
#[derive(Debug, Serialize)]
pub struct DesignOutput {
    /// R = D/U (for a scenario D/(K·U)).
    pub ratio: f64,
    /// Where R came from: "ratio" or the scenario's name.
    pub source: String,
    /// The control bound U in σ̈ units used for J and Ĵ (1 for --ratio; K·U/m for a scenario).
    pub u: f64,
    /// The disturbance bound D in the same units.
    pub d: f64,
    /// The evaluated β₁ and where it came from.
    pub beta1: f64,
    /// "flag", "jhat-max", "scenario" or "paper" (0.85).
    pub beta1_source: String,
    /// The evaluated β₂.
    pub beta2: f64,
    /// "flag", "scenario" or "optimum".
    pub beta2_source: String,
    /// Whether (β₁, β₂) satisfies eq. (14)–(16).
    pub admissible: bool,
    /// Why not, when not.
    pub reason: Option<String>,
    /// Cycle-ratio bounds of ES-SOSMC (null when the pair is outside β₂ ≤ β₁ < 1).
    pub r_min: Option<f64>,
    /// See `r_min`.
    pub r_max: Option<f64>,
    /// Contraction ρ.
    pub rho: Option<f64>,
    /// The worst case stalls the coasting phase.
    pub stall: Option<bool>,
    /// SOSMC contraction ρ̂(β₁).
    pub rho_hat: Option<f64>,
    /// On-time bounds per √|σ_M| [s/√m]: braking t₁, reversing t₃, SOSMC cycle t̂.
    pub t1: Option<f64>,
    /// See `t1`.
    pub t3: Option<f64>,
    /// See `t1`.
    pub t_hat: Option<f64>,
    /// J(β₁, β₂) \[s/√m\] (null when ρ ≥ 1).
    pub j: Option<f64>,
    /// Ĵ(β₁) \[s/√m\].
    pub j_hat: Option<f64>,
    /// J − Ĵ.
    pub j_minus_j_hat: Option<f64>,
    /// The admissible β₂ minimizing J − Ĵ for this β₁, subject to J − Ĵ < 0.
    pub beta2_opt: Option<f64>,
    /// J at the optimum.
    pub j_opt: Option<f64>,
    /// J − Ĵ at the optimum.
    pub j_minus_j_hat_opt: Option<f64>,
    /// The bound Ĵ_max, when given.
    pub jhat_max: Option<f64>,
    /// The β₁ minimizing Ĵ, and Ĵ there.
    pub beta1_min_j_hat: f64,
    /// See `beta1_min_j_hat`.
    pub j_hat_min: f64,
    /// The terminal-surface window α ∈ (lo, hi) (docs/theory.md §5).
    pub alpha_window: (f64, f64),
    /// The scenario's α and whether it lies in the window (scenario only).
    pub alpha: Option<f64>,
    /// See `alpha`.
    pub alpha_in_window: Option<bool>,
    /// What the numbers are.
    pub note: String,
}

fn bad(e: AnalysisError) -> Error {
    Error::Analysis(e)
}

fn check_beta(name: &'static str, v: f64) -> Result<f64> {
    if !v.is_finite() || v <= -1.0 || v >= 1.0 {
        return Err(bad(AnalysisError::new(name, v, "(-1, 1)")));
    }
    Ok(v)
}

/// What to design for: a ratio D/U (normalized U = 1) or a scenario, and optionally the pair
/// or the bound Ĵ_max that picks β₁.
#[derive(Clone, Debug, Default)]
pub struct DesignRequest {
    /// D/U in (0, 1) with U = 1; when `None`, the scenario gives D/(K·U).
    pub ratio: Option<f64>,
    /// The scenario (used when `ratio` is `None`; the embedded default when both are absent).
    pub scenario: Option<ValidScenario>,
    /// β₁ to evaluate (default: from `jhat_max`, else the scenario's, else the paper's 0.85).
    pub beta1: Option<f64>,
    /// β₂ to evaluate (default: the scenario's, else the optimum).
    pub beta2: Option<f64>,
    /// Ĵ_max of eq. (18): β₁ is the largest with Ĵ(β₁) ≤ Ĵ_max (normalized U = 1).
    pub jhat_max: Option<f64>,
}

/// The design numbers for a request (docs/theory.md §2–§5): every number is a derived bound.
pub fn design(a: &DesignRequest) -> Result<DesignOutput> {
    let scenario = match a.ratio {
        Some(_) => None,
        None => Some(
            a.scenario
                .clone()
                .unwrap_or_else(ValidScenario::paper_default),
        ),
    };
    let (ratio, source, u, d) = match (&scenario, a.ratio) {
        (Some(s), _) => (
            s.ratio(),
            s.name.clone(),
            s.nominal().input_gain() * s.controller.amplitude,
            s.disturbance.bound / s.nominal().mass,
        ),
        (None, Some(r)) => {
            if !ratio_in_range(r) {
                return Err(bad(AnalysisError::new("ratio", r, RATIO_ALLOWED)));
            }
            (r, "ratio".into(), 1.0, r)
        }
        (None, None) => return Err(Error::input("design: give a ratio or a scenario")),
    };
    if !(ratio > 0.0 && ratio < 1.0) {
        return Err(Error::input(format!(
            "the scenario's D/(K*U) = {} is out of range: allowed (0, 1) (U > D)",
            crate::fmt::compact(ratio)
        )));
    }
    if !ratio_in_range(ratio) {
        return Err(Error::input(format!(
            "the scenario's D/(K*U) = {} is out of range: allowed {RATIO_ALLOWED}",
            crate::fmt::compact(ratio)
        )));
    }
    let scale = u.sqrt(); // J(·, U, D) = J(·, 1, D/U)/√U
    let (b_min, j_min) = beta1_min_j_hat(ratio).map_err(bad)?;
    let (beta1, beta1_source) = if let Some(b) = a.beta1 {
        (check_beta("beta1", b)?, "flag")
    } else if let Some(jm) = a.jhat_max {
        match beta1_for_j_hat_max(jm * scale, ratio).map_err(bad)? {
            Some(b) => (b, "jhat-max"),
            None => {
                return Err(bad(AnalysisError::new(
                    "jhat_max",
                    jm,
                    format!(
                        "at least the smallest Ĵ = {} (at beta1 = {})",
                        crate::fmt::compact(j_min / scale),
                        crate::fmt::compact(b_min)
                    ),
                )))
            }
        }
    } else if let Some(s) = &scenario {
        (s.controller.beta1, "scenario")
    } else {
        (PAPER_BETA1, "paper")
    };
    let opt_b2 = if (0.0..1.0).contains(&beta1) {
        optimal_beta2(beta1, ratio).map_err(bad)?
    } else {
        None
    };
    let (beta2, beta2_source) = if let Some(b) = a.beta2 {
        (check_beta("beta2", b)?, "flag".to_string())
    } else if let Some(s) = &scenario {
        (s.controller.beta2, "scenario".to_string())
    } else if let Some(o) = opt_b2 {
        (o.beta2, "optimum".to_string())
    } else {
        (
            beta1,
            "none (no admissible optimum; beta2 = beta1)".to_string(),
        )
    };
    let adm = admissible(beta1, beta2, ratio);
    let cycle = es_cycle(beta1, beta2, u, d).ok();
    let sosmc = sosmc_cycle(beta1, u, d).ok();
    let jv = j(beta1, beta2, u, d).ok().filter(|v| v.is_finite());
    let jh = j_hat(beta1, u, d).ok().filter(|v| v.is_finite());
    let (alpha, alpha_in_window) = match &scenario {
        Some(s) => {
            let (lo, hi) = alpha_window(ratio).map_err(bad)?;
            (
                Some(s.surface.alpha),
                Some(s.surface.alpha > lo && s.surface.alpha < hi),
            )
        }
        None => (None, None),
    };
    let out = DesignOutput {
        ratio,
        source,
        u,
        d,
        beta1,
        beta1_source: beta1_source.into(),
        beta2,
        beta2_source,
        admissible: adm.is_ok(),
        reason: adm.err().map(|e| e.to_string()),
        r_min: cycle.map(|c| c.r_min),
        r_max: cycle.map(|c| c.r_max),
        rho: cycle.map(|c| c.rho),
        stall: cycle.map(|c| c.stall),
        rho_hat: sosmc.map(|s| s.rho_hat),
        t1: cycle.map(|c| c.t1),
        t3: cycle.map(|c| c.t3),
        t_hat: sosmc.map(|s| s.t_hat),
        j: jv,
        j_hat: jh,
        j_minus_j_hat: jv.zip(jh).map(|(a, b)| a - b),
        beta2_opt: opt_b2.map(|o| o.beta2),
        j_opt: opt_b2.map(|o| o.j / scale),
        j_minus_j_hat_opt: opt_b2.map(|o| o.j_minus_j_hat / scale),
        jhat_max: a.jhat_max,
        beta1_min_j_hat: b_min,
        j_hat_min: j_min / scale,
        alpha_window: alpha_window(ratio).map_err(bad)?,
        alpha,
        alpha_in_window,
        note: "derived bounds (docs/theory.md §2-§5), not the paper's published numbers; J and J_hat in s/sqrt(unit of sigma) for the u and d given".into(),
    };
    Ok(out)
}

/// The simulated limit cycle beside the prediction.
#[derive(Clone, Debug, Serialize)]
pub struct SimulatedCheck {
    /// The simulation's measurements.
    #[serde(flatten)]
    pub sim: SimulatedChatter,
    /// |ω_hb − ω_sim|/ω_sim.
    pub omega_rel_error: f64,
    /// |A_hb − A_sim|/A_sim.
    pub amplitude_rel_error: f64,
    /// |on_hb − on_sim|/on_sim.
    pub on_fraction_rel_error: f64,
}

/// Everything `chatter --json` prints.
#[derive(Clone, Debug, Serialize)]
pub struct ChatterOutput {
    /// β₁.
    pub beta1: f64,
    /// β₂.
    pub beta2: f64,
    /// Actuator lag μ \[s\].
    pub lag: f64,
    /// Plant gain g \[(m/s²)/V\].
    pub gain: f64,
    /// Relay amplitude U \[V\].
    #[serde(rename = "u")]
    pub amplitude_u: f64,
    /// The harmonic balance.
    #[serde(flatten)]
    pub hb: HarmonicBalance,
    /// What the numbers are.
    pub note: &'static str,
    /// The simulation check, when asked for.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub simulated: Option<SimulatedCheck>,
}

/// The harmonic balance of ES-SOSMC (β₁, β₂) with lag μ, gain g and amplitude U
/// (docs/theory.md §4), and with `simulate` the limit cycle measured at 1 MHz beside it.
pub fn chatter(
    beta1: f64,
    beta2: f64,
    lag: f64,
    gain: f64,
    amplitude: f64,
    simulate: bool,
) -> Result<ChatterOutput> {
    let hb = harmonic_balance(beta1, beta2, lag, gain, amplitude)?;
    let simulated = if simulate {
        let sim = simulate_chatter(beta1, beta2, lag, gain, amplitude, 1e6)?;
        let rel = |p: f64, s: f64| (p - s).abs() / s;
        Some(SimulatedCheck {
            omega_rel_error: rel(hb.omega, sim.omega),
            amplitude_rel_error: rel(hb.amplitude, sim.amplitude),
            on_fraction_rel_error: rel(hb.on_fraction, sim.on_fraction),
            sim,
        })
    } else {
        None
    };
    Ok(ChatterOutput {
        beta1,
        beta2,
        lag,
        gain,
        amplitude_u: amplitude,
        hb,
        note: "harmonic balance: omega is eq. (26); amplitude_paper is the paper's eq. (27) value; amplitude and on_fraction are derived bounds (docs/theory.md §4)",
        simulated,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every number of a design output, `None` where the field is undefined.
    fn numbers(d: &DesignOutput) -> Vec<(&'static str, Option<f64>)> {
        vec![
            ("ratio", Some(d.ratio)),
            ("u", Some(d.u)),
            ("d", Some(d.d)),
            ("beta1", Some(d.beta1)),
            ("beta2", Some(d.beta2)),
            ("r_min", d.r_min),
            ("r_max", d.r_max),
            ("rho", d.rho),
            ("rho_hat", d.rho_hat),
            ("t1", d.t1),
            ("t3", d.t3),
            ("t_hat", d.t_hat),
            ("j", d.j),
            ("j_hat", d.j_hat),
            ("j_minus_j_hat", d.j_minus_j_hat),
            ("beta2_opt", d.beta2_opt),
            ("j_opt", d.j_opt),
            ("j_minus_j_hat_opt", d.j_minus_j_hat_opt),
            ("jhat_max", d.jhat_max),
            ("beta1_min_j_hat", Some(d.beta1_min_j_hat)),
            ("j_hat_min", Some(d.j_hat_min)),
            ("alpha_window.0", Some(d.alpha_window.0)),
            ("alpha_window.1", Some(d.alpha_window.1)),
            ("alpha", d.alpha),
        ]
    }

    const EXTREMES: [f64; 14] = [
        5e-324,
        1e-310,
        1e-300,
        9.99e-301,
        1e-200,
        1e-17,
        1e-9,
        0.3,
        0.999999999,
        0.9999999991,
        0.9999999999999999,
        1e300,
        -5e-324,
        -0.9999999999999999,
    ];

    #[test]
    fn design_numbers_are_finite_or_refused_at_extreme_inputs() {
        let mut answered = 0;
        for &ratio in &EXTREMES {
            let mut requests = vec![DesignRequest {
                ratio: Some(ratio),
                ..Default::default()
            }];
            for &b in &EXTREMES {
                requests.push(DesignRequest {
                    ratio: Some(ratio),
                    beta1: Some(b),
                    ..Default::default()
                });
                requests.push(DesignRequest {
                    ratio: Some(ratio),
                    beta1: Some(0.85),
                    beta2: Some(b),
                    ..Default::default()
                });
                requests.push(DesignRequest {
                    ratio: Some(ratio),
                    jhat_max: Some(b),
                    ..Default::default()
                });
            }
            for r in requests {
                match design(&r) {
                    Ok(d) => {
                        answered += 1;
                        for (name, v) in numbers(&d) {
                            assert!(v.is_none_or(f64::is_finite), "{r:?}: {name} = {v:?}");
                        }
                    }
                    Err(e) => assert!(e.is_bad_input(), "{r:?}: {e}"),
                }
            }
        }
        assert!(answered > 50, "{answered}");
        // the bug: ratio = 5e-324 answered an infinite α window (null in JSON)
        let e = design(&DesignRequest {
            ratio: Some(5e-324),
            ..Default::default()
        })
        .unwrap_err();
        let text = e.to_string();
        assert!(
            text.contains("ratio") && text.contains("5e-324") && text.contains("1e-300"),
            "{text}"
        );
    }

    #[test]
    fn chatter_numbers_are_finite_or_refused_at_extreme_inputs() {
        for &lag in &[5e-324, 1e-300, 1e-13, 1e-12, 0.0012, 1e3, 1.01e3, 1e300] {
            for &(b1, b2) in &[(0.85, 0.1), (0.5, -0.5 + 1e-12), (0.9999999999999999, 0.0)] {
                match chatter(b1, b2, lag, smcbench_core::paper::CHATTER_GAIN, 0.8, false) {
                    Ok(c) => {
                        let h = c.hb;
                        for v in [h.omega, h.freq_hz, h.amplitude_paper, h.amplitude] {
                            assert!(v.is_finite() && v > 0.0, "{b1} {b2} {lag}: {h:?}");
                        }
                    }
                    Err(e) => assert!(e.is_bad_input(), "{e}"),
                }
            }
        }
        let e = chatter(0.85, 0.1, 1e300, 1.0, 1.0, false).unwrap_err();
        assert!(
            e.is_bad_input() && e.to_string().contains("lag = 1e300"),
            "{e}"
        );
    }
}
