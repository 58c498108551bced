//! Chattering of ES-SOSMC with a first-order actuator lag, by harmonic balance (docs/theory.md §4).
//!
//! Each half-relay −½U·sign(σ − β_iσ_M) on σ ≈ A·sin ωt switches at ±β_iA and leads by
//! arcsin β_i, so the describing function is N(A) = (2U/(πA))·(e^{j·asin β₁} + e^{j·asin β₂}).
//! With the linear part W(s) = g/(s²(μs + 1)), 1 + N·W = 0 gives
//! - ω̃ = μ⁻¹(β₁ + β₂)/(√(1 − β₁²) + √(1 − β₂²)) (eq. (26));
//! - A = (2gU/π)·√((c₁ + c₂)² + (β₁ + β₂)²)·|W(jω̃)|/g, c_i = √(1 − β_i²) (derived bound);
//! - the paper's eq. (27) value is the last factor |W(jω̃)|/g = 1/(ω̃²√(1 + μ²ω̃²));
//! - on-fraction in steady chattering 1 − (asin β₁ − asin β₂)/π (derived).

use serde::Serialize;

use crate::{check, AnalysisError};

/// The predicted steady chattering.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct HarmonicBalance {
    /// ω̃ \[rad/s\] (eq. (26)).
    pub omega: f64,
    /// ω̃/(2π) \[Hz\].
    pub freq_hz: f64,
    /// The paper's eq. (27) value: |W(jω̃)|/g = 1/(ω̃²√(1 + μ²ω̃²)), per unit of the relay's
    /// describing-function gain \[s²\] (3.1e-6 for the paper's values).
    pub amplitude_paper: f64,
    /// The amplitude of σ (≈ x − x_r near the origin) \[m\] with gain g and amplitude U
    /// (derived bound).
    pub amplitude: f64,
    /// The share of time with u ≠ 0 in steady chattering \[-\] (derived).
    pub on_fraction: f64,
}

/// The smallest β₁ + β₂: below it ω̃ → 0 and the amplitude overflows.
pub const BETA_SUM_MIN: f64 = 1e-12;

/// The range of the lag μ \[s\] (ω̃ and |W(jω̃)| stay finite and nonzero inside it).
pub const LAG_RANGE: (f64, f64) = (1e-12, 1e3);

/// The range of the gain g and of the amplitude U.
pub const SCALE_RANGE: (f64, f64) = (1e-100, 1e100);

/// Harmonic balance for thresholds β₁ ∈ (−1, 1), β₂ ∈ (−1, β₁] (as the controller requires)
/// with β₁ + β₂ ≥ [`BETA_SUM_MIN`],
/// lag μ ∈ [`LAG_RANGE`] \[s\], plant gain g \[(m/s²)/V\] (g = K/m for the voice coil, 1 for
/// σ̈ = u + d) and relay amplitude U \[V\], both in [`SCALE_RANGE`]. Within these ranges
/// every output is finite and positive (ω̃ ≤ 1e20 rad/s, |W|/g ≤ 1e31 s², A ≤ 1e232 m); outside
/// them the inputs are refused rather than answered with 0, ∞ or NaN.
pub fn harmonic_balance(
    beta1: f64,
    beta2: f64,
    lag: f64,
    gain: f64,
    amplitude: f64,
) -> Result<HarmonicBalance, AnalysisError> {
    let b1 = check("beta1", beta1, "(-1, 1)", beta1.abs() < 1.0)?;
    let b2 = check(
        "beta2",
        beta2,
        "(-1, beta1] with beta1 + beta2 >= 1e-12",
        beta2 > -1.0 && beta2 <= beta1 && beta1 + beta2 >= BETA_SUM_MIN,
    )?;
    let in_range = |v: f64, (lo, hi): (f64, f64)| v >= lo && v <= hi;
    let mu = check(
        "lag",
        lag,
        "[1e-12, 1e3] (0 < lag; outside the range the prediction overflows)",
        in_range(lag, LAG_RANGE),
    )?;
    let g = check(
        "gain",
        gain,
        "[1e-100, 1e100] (0 < gain)",
        in_range(gain, SCALE_RANGE),
    )?;
    let u = check(
        "amplitude",
        amplitude,
        "[1e-100, 1e100] (0 < amplitude)",
        in_range(amplitude, SCALE_RANGE),
    )?;
    let (c1, c2) = ((1.0 - b1 * b1).sqrt(), (1.0 - b2 * b2).sqrt());
    // μω̃ = (β₁ + β₂)/(c₁ + c₂) ∈ [3.5e-13, 1.1e8], so within the ranges ω̃ ∈ [3.5e-16, 1.1e20]
    // and ω̃² neither overflows nor underflows
    let omega = (b1 + b2) / (c1 + c2) / mu;
    let mw = mu * omega;
    let w_over_g = 1.0 / (omega * omega * (1.0 + mw * mw).sqrt());
    let amplitude = 2.0 * g * u / std::f64::consts::PI
        * ((c1 + c2).powi(2) + (b1 + b2).powi(2)).sqrt()
        * w_over_g;
    Ok(HarmonicBalance {
        omega,
        freq_hz: omega / (2.0 * std::f64::consts::PI),
        amplitude_paper: w_over_g,
        amplitude,
        on_fraction: 1.0 - (b1.asin() - b2.asin()) / std::f64::consts::PI,
    })
}

/// [`harmonic_balance`] for a scenario's loop: its controller's β₁, β₂ and U, its plant's
/// lag μ and gain K/m, of its nominal model (the one place that maps a scenario onto the
/// balance).
pub fn harmonic_balance_of(s: &smcbench_sim::Scenario) -> Result<HarmonicBalance, AnalysisError> {
    harmonic_balance_on(s, &s.nominal())
}

/// [`harmonic_balance_of`] on the nominal model `plant` (a user plant's).
pub fn harmonic_balance_on(
    s: &smcbench_sim::Scenario,
    plant: &smcbench_sim::plants::Nominal,
) -> Result<HarmonicBalance, AnalysisError> {
    let c = &s.controller;
    harmonic_balance(c.beta1, c.beta2, plant.lag, plant.input_gain(), c.amplitude)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn harmonic_balance_is_finite_or_refused_at_extreme_inputs() {
        let extremes = [
            5e-324,
            -5e-324,
            1e-310,
            1e-300,
            1e-100,
            1e-13,
            1e-12,
            1e-9,
            0.5,
            0.9999999999999999,
            -0.9999999999999999,
            1.0,
            1e3,
            1.0000000001e3,
            1e100,
            1e300,
            f64::MAX,
        ];
        let mut answered = 0;
        for &b1 in &extremes {
            for &b2 in &[0.1, -0.1, 5e-324, 0.9999999999999999, -b1 + 1e-12, -b1] {
                for &mu in &extremes {
                    for &(g, u) in &[(1.0, 1.0), (1e100, 1e100), (1e-100, 1e-100), (1e300, 1.0)] {
                        if let Ok(h) = harmonic_balance(b1, b2, mu, g, u) {
                            answered += 1;
                            for v in [h.omega, h.freq_hz, h.amplitude_paper, h.amplitude] {
                                assert!(v.is_finite() && v > 0.0, "{b1} {b2} {mu} {g} {u}: {h:?}");
                            }
                            assert!((0.0..=1.0).contains(&h.on_fraction));
                        }
                    }
                }
            }
        }
        assert!(answered > 100, "{answered}");
        // the bug: lag = 1e300 gave an infinite amplitude (null in JSON)
        let e = harmonic_balance(0.85, 0.1, 1e300, 1.0, 1.0).unwrap_err();
        assert_eq!(e.name, "lag");
        assert!(e.allowed.contains("1e3"));
    }

    #[test]
    fn reproduces_the_papers_numbers() {
        // Sec. IV: ω̃ = 520.2 rad/s, A_x ≈ 3.1e-6 for β₁ = 0.85, β₂ = 0.1, μ = 1.2 ms.
        let h = harmonic_balance(0.85, 0.1, 0.0012, 1.0, 1.0).unwrap();
        assert!((h.omega - 520.2).abs() < 0.05, "{}", h.omega);
        assert!(
            (h.amplitude_paper - 3.1e-6).abs() < 0.05e-6,
            "{}",
            h.amplitude_paper
        );
    }

    #[test]
    fn the_balance_equation_holds() {
        // 1 + N(A)·W(jω̃) = 0 with the computed A and ω̃, as complex arithmetic.
        let (b1, b2, mu, g, u) = (0.7, 0.2, 0.002, 6.1, 0.8);
        let h = harmonic_balance(b1, b2, mu, g, u).unwrap();
        let (w, a) = (h.omega, h.amplitude);
        // N = (2U/(πA))·(c1 + c2 + j(b1 + b2))
        let k = 2.0 * u / (std::f64::consts::PI * a);
        let (nr, ni) = (
            k * ((1.0 - b1 * b1).sqrt() + (1.0 - b2 * b2).sqrt()),
            k * (b1 + b2),
        );
        // W(jω) = g / ((jω)²(jμω + 1)) = −g / (ω²(1 + jμω))
        let den = w * w * (1.0 + (mu * w).powi(2));
        let (wr, wi) = (-g / den, g * mu * w / den);
        let (re, im) = (1.0 + nr * wr - ni * wi, nr * wi + ni * wr);
        assert!(re.abs() < 1e-12 && im.abs() < 1e-12, "{re} {im}");
    }

    #[test]
    fn on_fraction_limits() {
        // β₁ = β₂: no zero band, always on
        assert!(
            (harmonic_balance(0.5, 0.5, 1e-3, 1.0, 1.0)
                .unwrap()
                .on_fraction
                - 1.0)
                .abs()
                < 1e-15
        );
        let h = harmonic_balance(0.85, 0.1, 1e-3, 1.0, 1.0).unwrap();
        assert!(
            (h.on_fraction - (1.0 - (0.85f64.asin() - 0.1f64.asin()) / std::f64::consts::PI)).abs()
                < 1e-15
        );
    }

    #[test]
    fn bad_inputs() {
        assert_eq!(
            harmonic_balance(1.0, 0.1, 1e-3, 1.0, 1.0).unwrap_err().name,
            "beta1"
        );
        assert_eq!(
            harmonic_balance(0.5, -0.6, 1e-3, 1.0, 1.0)
                .unwrap_err()
                .name,
            "beta2"
        );
        assert_eq!(
            harmonic_balance(0.5, 0.1, 0.0, 1.0, 1.0).unwrap_err().name,
            "lag"
        );
        assert_eq!(
            harmonic_balance(0.5, 0.1, 1e-3, f64::NAN, 1.0)
                .unwrap_err()
                .allowed,
            "a finite number"
        );
        assert_eq!(
            harmonic_balance(0.5, 0.1, 1e-3, 1.0, -1.0)
                .unwrap_err()
                .name,
            "amplitude"
        );
    }
}
