//! The admissible set of ES-SOSMC thresholds (eq. (14)–(16)).

use core::fmt;

use crate::error::Compact;

/// Why a (β₁, β₂) pair is not admissible for a disturbance ratio D/U.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Inadmissible {
    /// An argument is NaN or infinite.
    NonFinite,
    /// The ratio D/U is not in (0, 1): the control cannot dominate the disturbance (U > D).
    Ratio {
        /// The rejected D/U.
        ratio: f64,
    },
    /// eq. (15) violated: β₁ ∉ [0, 1).
    Beta1Range {
        /// The rejected β₁.
        beta1: f64,
    },
    /// eq. (16) violated: β₂ ∉ (−1, β₁).
    Beta2Range {
        /// The rejected β₂.
        beta2: f64,
        /// The β₁ it was compared with.
        beta1: f64,
    },
    /// eq. (14) violated: β₁ + β₂ ≤ 2D/U.
    Sum {
        /// β₁ + β₂.
        sum: f64,
        /// The bound 2D/U it must exceed.
        bound: f64,
    },
}

impl fmt::Display for Inadmissible {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::NonFinite => write!(f, "beta1, beta2 and D/U must be finite"),
            Self::Ratio { ratio } => {
                write!(
                    f,
                    "D/U = {} must lie in (0, 1) (U > D, eq. (4))",
                    Compact(ratio)
                )
            }
            Self::Beta1Range { beta1 } => {
                write!(
                    f,
                    "beta1 = {} violates 0 <= beta1 < 1 (eq. (15))",
                    Compact(beta1)
                )
            }
            Self::Beta2Range { beta2, beta1 } => write!(
                f,
                "beta2 = {} violates -1 < beta2 < beta1 = {} (eq. (16))",
                Compact(beta2),
                Compact(beta1)
            ),
            Self::Sum { sum, bound } => write!(
                f,
                "beta1 + beta2 = {} violates beta1 + beta2 > 2D/U = {} (eq. (14))",
                Compact(sum),
                Compact(bound)
            ),
        }
    }
}

impl core::error::Error for Inadmissible {}

/// Checks (β₁, β₂) against eq. (14)–(16) for the ratio `ratio` = D/U (same units).
///
/// Returns the first violated condition, in the order ratio, eq. (15), eq. (16), eq. (14).
/// The β₁ = β₂ edge (SOSMC) is outside the strict set of eq. (16) and reported as such.
///
/// ```
/// use smcbench_core::admissible;
/// // The paper's pair on the voice coil: D/(K·U) = 1/(3.28·0.8).
/// assert!(admissible(0.85, 0.1, 1.0 / 2.624).is_ok());
/// assert!(admissible(0.5, 0.1, 1.0 / 2.624).is_err());
/// ```
pub fn admissible(beta1: f64, beta2: f64, ratio: f64) -> Result<(), Inadmissible> {
    if !(beta1.is_finite() && beta2.is_finite() && ratio.is_finite()) {
        return Err(Inadmissible::NonFinite);
    }
    if !(ratio > 0.0 && ratio < 1.0) {
        return Err(Inadmissible::Ratio { ratio });
    }
    if !(0.0..1.0).contains(&beta1) {
        return Err(Inadmissible::Beta1Range { beta1 });
    }
    if !(beta2 > -1.0 && beta2 < beta1) {
        return Err(Inadmissible::Beta2Range { beta2, beta1 });
    }
    let bound = 2.0 * ratio;
    if beta1 + beta2 <= bound {
        return Err(Inadmissible::Sum {
            sum: beta1 + beta2,
            bound,
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const R: f64 = 1.0 / 2.624;

    #[test]
    fn messages_write_numbers_compactly() {
        // `design --ratio 1e-300 --beta1 0 --beta2 -1e-300` printed a 683-character sum
        let e = admissible(0.0, -1e-300, 1e-300).unwrap_err();
        let m = std::format!("{e}");
        assert!(m.len() < 100, "{m}");
        assert!(m.contains("beta1 + beta2 = -1e-300"), "{m}");
        // the tuner's D/U = 30487804878.04878
        let m = std::format!("{}", admissible(0.85, 0.1, 1.0 / 3.28e-11).unwrap_err());
        assert!(m.contains("D/U = 3.049e10"), "{m}");
    }

    #[test]
    fn paper_pair_is_admissible() {
        assert_eq!(admissible(0.85, 0.1, R), Ok(()));
    }

    #[test]
    fn each_condition_is_reported() {
        assert_eq!(admissible(f64::NAN, 0.1, R), Err(Inadmissible::NonFinite));
        assert_eq!(
            admissible(0.85, 0.1, f64::INFINITY),
            Err(Inadmissible::NonFinite)
        );
        assert_eq!(
            admissible(0.85, 0.1, 1.0),
            Err(Inadmissible::Ratio { ratio: 1.0 })
        );
        assert_eq!(
            admissible(0.85, 0.1, 0.0),
            Err(Inadmissible::Ratio { ratio: 0.0 })
        );
        assert_eq!(
            admissible(1.0, 0.1, R),
            Err(Inadmissible::Beta1Range { beta1: 1.0 })
        );
        assert_eq!(
            admissible(-0.1, -0.5, R),
            Err(Inadmissible::Beta1Range { beta1: -0.1 })
        );
        assert_eq!(
            admissible(0.85, 0.85, R),
            Err(Inadmissible::Beta2Range {
                beta2: 0.85,
                beta1: 0.85
            })
        );
        assert_eq!(
            admissible(0.85, -1.0, R),
            Err(Inadmissible::Beta2Range {
                beta2: -1.0,
                beta1: 0.85
            })
        );
        match admissible(0.5, 0.2, R) {
            Err(Inadmissible::Sum { sum, bound }) => {
                assert!((sum - 0.7).abs() < 1e-15);
                assert!((bound - 2.0 * R).abs() < 1e-15);
            }
            other => panic!("expected Sum, got {other:?}"),
        }
    }

    #[test]
    fn boundary_of_eq_2_1_8_is_excluded() {
        // β₁ + β₂ = 2D/U exactly is not admissible (strict inequality); use exact binary values.
        assert!(matches!(
            admissible(0.5, 0.25, 0.375),
            Err(Inadmissible::Sum { .. })
        ));
        assert!(admissible(0.5, 0.2500001, 0.375).is_ok());
    }
}
