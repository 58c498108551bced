//! Design formulas of ES-SOSMC and SOSMC (docs/theory.md §2, §3, §5). **Derived bounds**: this
//! project's derivation from the worst-case argument of the paper's reference
//! \[ruderman2023energy\], checked against every condition the paper prints (it reproduces
//! eq. (9) and eq. (14) exactly); never the paper's published numbers.
//!
//! Setting: σ̈ = u + d, |d| ≤ D < U, σ_M the last extremum. One ES-SOSMC cycle from σ_Mi > 0:
//! u = −U down to β₁σ_Mi, u = 0 down to β₂σ_Mi, u = +U until σ̇ = 0. With
//! q = (U + D)/(U − D) the ratio r = σ_M,i+1/σ_M,i lies in [r_min, r_max]:
//!
//! ```text
//! r_min = β₂ − [(U + D)(1 − β₁) + D(β₁ − β₂)]/(U − D)
//! r_max = β₂ − [(U − D)(1 − β₁) − D(β₁ − β₂)]/(U + D)   if (U − D)(1 − β₁) ≥ D(β₁ − β₂)
//! r_max = β₁ − (U − D)(1 − β₁)/D                         otherwise (the coasting stalls)
//! ```
//!
//! ρ = max(|r_min|, |r_max|); SOSMC (β₁ = β₂ = β): r ∈ [β − (1 − β)q, β − (1 − β)/q].
//! On-times per cycle in units of √|σ_Mi|: t₁ = √(2(1 − β₁)/(U − D)),
//! t₃ = √(2[(U + D)(1 − β₁) + D(β₁ − β₂)])/(U − D); SOSMC t̂ = √(2(1 − β)/(U − D)) +
//! √(2(U + D)(1 − β))/(U − D). Cost functions (geometric series in √ρ):
//! Ĵ = t̂(β₁)/(1 − √ρ̂(β₁)), J = (t₁ + t₃)/(1 − √ρ(β₁, β₂)); J(·, U, D) = J(·, 1, D/U)/√U.

use serde::Serialize;

use crate::{check, AnalysisError};

/// Worst-case bounds of one ES-SOSMC reaching cycle (derived bound).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct CycleBounds {
    /// Smallest ratio σ_M,i+1/σ_M,i \[-\].
    pub r_min: f64,
    /// Largest ratio \[-\].
    pub r_max: f64,
    /// Contraction ρ = max(|r_min|, |r_max|) \[-\].
    pub rho: f64,
    /// `true` when the worst-case disturbance stalls the coasting phase (second r_max branch).
    pub stall: bool,
    /// Braking on-time bound t₁ per √|σ_Mi| \[s/√unit\].
    pub t1: f64,
    /// Reversing on-time bound t₃ per √|σ_Mi| \[s/√unit\].
    pub t3: f64,
}

/// Worst-case bounds of one SOSMC cycle (derived bound).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct SosmcBounds {
    /// Smallest ratio β − (1 − β)q.
    pub r_min: f64,
    /// Largest ratio β − (1 − β)/q.
    pub r_max: f64,
    /// Contraction ρ̂.
    pub rho_hat: f64,
    /// Cycle time bound t̂ per √|σ_Mi|.
    pub t_hat: f64,
}

/// The range of the ratio R = D/U for which the design numbers are computed: within (0, 1),
/// R ≥ 1e-300 keeps the α window's 1/(2R) finite, and R ≤ 1 − 1e-9 keeps 1 − R (and with it
/// q, ρ̂ and the window's 1/(2(1 − R))) accurate to better than 1e-7.
pub const RATIO_RANGE: (f64, f64) = (1e-300, 0.999999999);

/// [`RATIO_RANGE`] as text.
pub const RATIO_ALLOWED: &str = "[1e-300, 0.999999999] (within (0, 1); outside it the design formulas overflow or lose their precision)";

/// `true` for a ratio in [`RATIO_RANGE`].
pub fn ratio_in_range(r: f64) -> bool {
    r >= RATIO_RANGE.0 && r <= RATIO_RANGE.1
}

/// Validates U > 0 and 0 ≤ D < U.
fn check_ud(u: f64, d: f64) -> Result<(), AnalysisError> {
    check("amplitude", u, "(0, inf)", u > 0.0)?;
    check("disturbance", d, "[0, amplitude)", d >= 0.0 && d < u)?;
    Ok(())
}

/// The ES-SOSMC cycle bounds for β₁ ∈ [0, 1), β₂ ∈ (−1, β₁], control U and disturbance D.
pub fn es_cycle(beta1: f64, beta2: f64, u: f64, d: f64) -> Result<CycleBounds, AnalysisError> {
    check_ud(u, d)?;
    let b1 = check("beta1", beta1, "[0, 1)", (0.0..1.0).contains(&beta1))?;
    let b2 = check(
        "beta2",
        beta2,
        "(-1, beta1]",
        beta2 > -1.0 && beta2 <= beta1,
    )?;
    let r_min = b2 - ((u + d) * (1.0 - b1) + d * (b1 - b2)) / (u - d);
    let stall = (u - d) * (1.0 - b1) < d * (b1 - b2);
    let r_max = if stall {
        b1 - (u - d) * (1.0 - b1) / d
    } else {
        b2 - ((u - d) * (1.0 - b1) - d * (b1 - b2)) / (u + d)
    };
    let t1 = (2.0 * (1.0 - b1) / (u - d)).sqrt();
    let t3 = (2.0 * ((u + d) * (1.0 - b1) + d * (b1 - b2))).sqrt() / (u - d);
    Ok(CycleBounds {
        r_min,
        r_max,
        rho: r_min.abs().max(r_max.abs()),
        stall,
        t1,
        t3,
    })
}

/// The SOSMC cycle bounds for β ∈ [0, 1).
pub fn sosmc_cycle(beta: f64, u: f64, d: f64) -> Result<SosmcBounds, AnalysisError> {
    check_ud(u, d)?;
    let b = check("beta1", beta, "[0, 1)", (0.0..1.0).contains(&beta))?;
    let q = (u + d) / (u - d);
    let r_min = b - (1.0 - b) * q;
    let r_max = b - (1.0 - b) / q;
    let t_hat = (2.0 * (1.0 - b) / (u - d)).sqrt() + (2.0 * (u + d) * (1.0 - b)).sqrt() / (u - d);
    Ok(SosmcBounds {
        r_min,
        r_max,
        rho_hat: r_min.abs().max(r_max.abs()),
        t_hat,
    })
}

/// Ĵ(β₁, U, D): the SOSMC convergence-time factor; +∞ where ρ̂ ≥ 1 (no convergence bound).
pub fn j_hat(beta1: f64, u: f64, d: f64) -> Result<f64, AnalysisError> {
    let s = sosmc_cycle(beta1, u, d)?;
    Ok(if s.rho_hat < 1.0 {
        s.t_hat / (1.0 - s.rho_hat.sqrt())
    } else {
        f64::INFINITY
    })
}

/// J(β₁, β₂, U, D): the ES-SOSMC on-time factor; +∞ where ρ ≥ 1.
pub fn j(beta1: f64, beta2: f64, u: f64, d: f64) -> Result<f64, AnalysisError> {
    let c = es_cycle(beta1, beta2, u, d)?;
    Ok(if c.rho < 1.0 {
        (c.t1 + c.t3) / (1.0 - c.rho.sqrt())
    } else {
        f64::INFINITY
    })
}

/// Golden-section minimization of `f` on [a, b] to |b − a| ≤ tol (the function is unimodal
/// on the bracket the caller found by a grid).
pub fn golden_section(f: impl Fn(f64) -> f64, mut a: f64, mut b: f64, tol: f64) -> (f64, f64) {
    let g = (5f64.sqrt() - 1.0) / 2.0;
    let mut c = b - g * (b - a);
    let mut d = a + g * (b - a);
    let (mut fc, mut fd) = (f(c), f(d));
    for _ in 0..200 {
        if (b - a).abs() <= tol {
            break;
        }
        if fc < fd {
            b = d;
            d = c;
            fd = fc;
            c = b - g * (b - a);
            fc = f(c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + g * (b - a);
            fd = f(d);
        }
    }
    let x = 0.5 * (a + b);
    (x, f(x))
}

/// Minimizes `f` over (lo, hi): a grid of `n` interior points brackets the minimum, then
/// golden-section search refines it to 1e-10. `None` when `f` is nowhere finite.
pub fn minimize(f: impl Fn(f64) -> f64, lo: f64, hi: f64, n: usize) -> Option<(f64, f64)> {
    let step = (hi - lo) / (n + 1) as f64;
    let xs: Vec<f64> = (1..=n).map(|i| lo + i as f64 * step).collect();
    let (mut best, mut bi) = (f64::INFINITY, usize::MAX);
    for (i, &x) in xs.iter().enumerate() {
        let v = f(x);
        if v < best {
            best = v;
            bi = i;
        }
    }
    if bi == usize::MAX {
        return None;
    }
    let a = if bi == 0 { lo } else { xs[bi - 1] };
    let b = if bi + 1 == xs.len() { hi } else { xs[bi + 1] };
    let (x, v) = golden_section(&f, a, b, 1e-10);
    Some(if v <= best { (x, v) } else { (xs[bi], best) })
}

/// The optimum of eq. (17)–(19) for a fixed β₁ and ratio D/U (U = 1).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Optimum {
    /// The admissible β₂ minimizing J − Ĵ.
    pub beta2: f64,
    /// J at the optimum.
    pub j: f64,
    /// J − Ĵ at the optimum (< 0: the hard constraint eq. (19) holds).
    pub j_minus_j_hat: f64,
}

/// The admissible β₂ ∈ (max(−1, 2R − β₁), β₁) minimizing J − Ĵ for β₁ and R = D/U, subject
/// to J − Ĵ < 0 (eq. (19)). `None` when no admissible β₂ satisfies the constraint.
pub fn optimal_beta2(beta1: f64, ratio: f64) -> Result<Option<Optimum>, AnalysisError> {
    let r = check("ratio", ratio, RATIO_ALLOWED, ratio_in_range(ratio))?;
    let b1 = check("beta1", beta1, "[0, 1)", (0.0..1.0).contains(&beta1))?;
    let jh = j_hat(b1, 1.0, r)?;
    let lo = (2.0 * r - b1).max(-1.0);
    if lo >= b1 || !jh.is_finite() {
        return Ok(None);
    }
    let f = |b2: f64| j(b1, b2, 1.0, r).map(|v| v - jh).unwrap_or(f64::INFINITY);
    Ok(minimize(f, lo, b1, 400)
        .filter(|(_, v)| *v < 0.0)
        .map(|(b2, v)| Optimum {
            beta2: b2,
            j: v + jh,
            j_minus_j_hat: v,
        }))
}

/// The β₁ that minimizes Ĵ (fastest SOSMC) for R = D/U, with Ĵ there (U = 1).
pub fn beta1_min_j_hat(ratio: f64) -> Result<(f64, f64), AnalysisError> {
    let r = check("ratio", ratio, RATIO_ALLOWED, ratio_in_range(ratio))?;
    let f = |b: f64| j_hat(b, 1.0, r).unwrap_or(f64::INFINITY);
    minimize(f, r, 1.0, 400).ok_or(AnalysisError {
        name: "ratio",
        value: ratio,
        allowed: "a ratio with a convergent SOSMC".into(),
    })
}

/// β₁ chosen from a bound Ĵ_max (eq. (18)): the largest β₁ with Ĵ(β₁) ≤ Ĵ_max (U = 1).
/// Largest, because J − Ĵ decreases towards β₁ → 1: this leaves the most room to save
/// energy within the allowed SOSMC convergence time. `None` when even the fastest SOSMC
/// exceeds Ĵ_max.
pub fn beta1_for_j_hat_max(j_hat_max: f64, ratio: f64) -> Result<Option<f64>, AnalysisError> {
    let jm = check("jhat_max", j_hat_max, "(0, inf)", j_hat_max > 0.0)?;
    let (b_best, j_best) = beta1_min_j_hat(ratio)?;
    if j_best > jm {
        return Ok(None);
    }
    // Ĵ increases on (b_best, 1): bisection for Ĵ(β₁) = Ĵ_max.
    let (mut a, mut b) = (b_best, 1.0 - 1e-12);
    if j_hat(b, 1.0, ratio)? <= jm {
        return Ok(Some(b));
    }
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if j_hat(m, 1.0, ratio)? <= jm {
            a = m;
        } else {
            b = m;
        }
    }
    Ok(Some(a))
}

/// The window of the terminal-surface factor α for r = D/(K·U) (docs/theory.md §5): terminal
/// mode without twisting needs α > 1/(2(1 − r)); the coasting cannot reverse σ̇ while
/// x₂ ≠ 0 if α < 1/(2r). Returns (lower, upper); empty when lower ≥ upper.
pub fn alpha_window(ratio: f64) -> Result<(f64, f64), AnalysisError> {
    let r = check("ratio", ratio, RATIO_ALLOWED, ratio_in_range(ratio))?;
    Ok((1.0 / (2.0 * (1.0 - r)), 1.0 / (2.0 * r)))
}

#[cfg(test)]
mod tests {
    use super::*;

    const R: f64 = 1.0 / 2.624;

    #[test]
    fn sosmc_is_the_equal_beta_edge() {
        // β₁ = β₂ = β: the ES bounds reduce to the SOSMC ones
        for &b in &[0.5, 0.7, 0.9] {
            let e = es_cycle(b, b, 1.0, 0.3).unwrap();
            let s = sosmc_cycle(b, 1.0, 0.3).unwrap();
            assert!((e.r_min - s.r_min).abs() < 1e-15);
            assert!((e.r_max - s.r_max).abs() < 1e-15);
        }
    }

    #[test]
    fn eq_2_1_8_is_the_r_min_boundary() {
        // |r_min| < 1 ⇔ β₁ + β₂ > 2D/U: on the boundary r_min = −1 exactly
        let (b1, d) = (0.8, 0.3);
        let b2 = 2.0 * d - b1;
        let c = es_cycle(b1, b2, 1.0, d).unwrap();
        assert!((c.r_min + 1.0).abs() < 1e-14, "{}", c.r_min);
        assert!(es_cycle(b1, b2 + 0.01, 1.0, d).unwrap().r_min > -1.0);
        // SOSMC: ρ̂ < 1 ⇔ β > D/U
        assert!((sosmc_cycle(d, 1.0, d).unwrap().r_min + 1.0).abs() < 1e-14);
    }

    #[test]
    fn eq_2_1_3_from_the_sosmc_lower_end() {
        // With gain bounds K_m, K_M and modulation γ*, the lower end of the SOSMC ratio is
        // β − (1 − β)(K_M U + D)/(γ* K_m U − D); requiring > −1 gives eq. (9):
        // γ* > (2D + (1 − β) K_M U)/((1 + β) K_m U).
        let (b, km, kmax, u, d): (f64, f64, f64, f64, f64) = (0.6, 0.8, 1.3, 1.0, 0.2);
        let gamma = (2.0 * d + (1.0 - b) * kmax * u) / ((1.0 + b) * km * u);
        let lower = b - (1.0 - b) * (kmax * u + d) / (gamma * km * u - d);
        assert!((lower + 1.0).abs() < 1e-14, "{lower}");
    }

    #[test]
    fn scaling_with_u() {
        let (b1, b2, u, d) = (0.85, 0.1, 4.0, 1.2);
        let a = j(b1, b2, u, d).unwrap();
        let b = j(b1, b2, 1.0, d / u).unwrap() / u.sqrt();
        assert!((a - b).abs() < 1e-12 * a);
        let a = j_hat(b1, u, d).unwrap();
        let b = j_hat(b1, 1.0, d / u).unwrap() / u.sqrt();
        assert!((a - b).abs() < 1e-12 * a);
    }

    #[test]
    fn golden_section_finds_an_analytic_minimum() {
        let (x, v) = golden_section(|x| (x - 0.3).powi(2) + 2.0, 0.0, 1.0, 1e-10);
        // a smooth minimum is located to √ε ≈ 1.5e-8 by function values alone
        assert!((x - 0.3).abs() < 1e-7 && (v - 2.0).abs() < 1e-14, "{x} {v}");
        // a grid bracket around a non-smooth minimum
        let (x, _) = minimize(|x| (x - 0.77).abs(), -1.0, 1.0, 50).unwrap();
        assert!((x - 0.77).abs() < 1e-9);
    }

    #[test]
    fn optimum_is_admissible_and_beats_its_neighbours() {
        let o = optimal_beta2(0.85, R)
            .unwrap()
            .expect("an optimum exists for the paper's beta1");
        assert!(smcbench_core::admissible(0.85, o.beta2, R).is_ok(), "{o:?}");
        assert!(o.j_minus_j_hat < 0.0);
        let f = |b2: f64| j(0.85, b2, 1.0, R).unwrap() - j_hat(0.85, 1.0, R).unwrap();
        for db in [-1e-3, 1e-3] {
            let b = o.beta2 + db;
            if smcbench_core::admissible(0.85, b, R).is_ok() {
                assert!(f(b) >= o.j_minus_j_hat - 1e-12);
            }
        }
        // a dense scan does not find anything better
        let lo = (2.0 * R - 0.85f64).max(-1.0);
        for i in 1..2000 {
            let b = lo + (0.85 - lo) * i as f64 / 2000.0;
            assert!(f(b) >= o.j_minus_j_hat - 1e-9);
        }
    }

    #[test]
    fn beta1_from_j_hat_max() {
        let (b0, j0) = beta1_min_j_hat(R).unwrap();
        assert!(b0 > R && b0 < 1.0);
        assert_eq!(beta1_for_j_hat_max(0.5 * j0, R).unwrap(), None);
        let b = beta1_for_j_hat_max(2.0 * j0, R).unwrap().unwrap();
        assert!(b > b0);
        assert!((j_hat(b, 1.0, R).unwrap() - 2.0 * j0).abs() < 1e-9 * j0);
    }

    #[test]
    fn alpha_window_of_the_actuator() {
        // docs/theory.md §5: for r = 0.381 the window is 0.81 < α < 1.31, and α = 1.2 lies in it
        let (lo, hi) = alpha_window(1.0 / (3.28 * 0.8)).unwrap();
        assert!(
            (lo - 0.81).abs() < 0.005 && (hi - 1.31).abs() < 0.005,
            "{lo} {hi}"
        );
        assert!(lo < 1.2 && 1.2 < hi);
    }

    #[test]
    fn bad_inputs() {
        assert_eq!(es_cycle(1.0, 0.1, 1.0, 0.3).unwrap_err().name, "beta1");
        assert_eq!(es_cycle(0.8, 0.9, 1.0, 0.3).unwrap_err().name, "beta2");
        assert_eq!(
            es_cycle(0.8, 0.1, 1.0, 1.0).unwrap_err().name,
            "disturbance"
        );
        assert_eq!(optimal_beta2(0.8, 1.5).unwrap_err().name, "ratio");
        assert_eq!(
            optimal_beta2(0.8, f64::NAN).unwrap_err().allowed,
            "a finite number"
        );
        assert_eq!(beta1_for_j_hat_max(-1.0, 0.3).unwrap_err().name, "jhat_max");
    }
}
