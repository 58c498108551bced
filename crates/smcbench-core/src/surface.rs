//! Sliding surfaces σ(e, w) (docs/model.md §6).

use crate::error::{check, Param, ParamError};
use crate::lanes::{Lanes, Pack};
use crate::real::{cast, Real};

/// A sliding surface on the regulation error e \[m\] and the velocity estimate w \[m/s\].
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Surface<F = f64> {
    /// Terminal quadratic surface σ = e + δ·w·|w| (eq. (24) with inertia and gain folded in).
    Terminal {
        /// δ \[s²/m\] = α·m/(K·U).
        delta: F,
    },
    /// Position only, σ = e (relative degree two; the setting of the design formulas).
    Position,
    /// Linear surface σ = e + c·w.
    Linear {
        /// Slope c \[s\].
        slope: F,
    },
}

impl<F: Real> Surface<F> {
    /// The terminal surface from its physical parameters: δ = α·m/(K·U).
    ///
    /// - `alpha` α > 0 \[-\] (0.5 is the time-optimal switching curve; the paper uses 1.2),
    /// - `mass` m > 0 \[kg\], `gain` K > 0 \[N/V\], `amplitude` U > 0 \[V\].
    pub fn terminal(alpha: F, mass: F, gain: F, amplitude: F) -> Result<Self, ParamError> {
        let alpha = check(Param::Alpha, alpha, "(0, inf)", |v| v > F::ZERO)?;
        let mass = check(Param::Mass, mass, "(0, inf)", |v| v > F::ZERO)?;
        let gain = check(Param::Gain, gain, "(0, inf)", |v| v > F::ZERO)?;
        let amplitude = check(Param::Amplitude, amplitude, "(0, inf)", |v| v > F::ZERO)?;
        Self::terminal_delta(alpha * mass / (gain * amplitude))
    }

    /// The terminal surface from δ \[s²/m\] directly, δ > 0.
    pub fn terminal_delta(delta: F) -> Result<Self, ParamError> {
        let delta = check(Param::Delta, delta, "(0, inf)", |v| v > F::ZERO)?;
        Ok(Self::Terminal { delta })
    }

    /// The linear surface σ = e + c·w with slope c \[s\] ≥ 0.
    pub fn linear(slope: F) -> Result<Self, ParamError> {
        let slope = check(Param::Slope, slope, "[0, inf)", |v| v >= F::ZERO)?;
        Ok(Self::Linear { slope })
    }

    /// The same surface in another float type (each parameter rounded once). Not validated
    /// again: a δ or slope that rounds to an invalid value is caught where a controller is built
    /// from it with [`Surface::validate`].
    pub fn cast<G: Real>(self) -> Surface<G> {
        match self {
            Self::Terminal { delta } => Surface::Terminal { delta: cast(delta) },
            Self::Position => Surface::Position,
            Self::Linear { slope } => Surface::Linear { slope: cast(slope) },
        }
    }

    /// Checks the parameters as the constructors do (δ > 0, slope ≥ 0, finite).
    pub fn validate(self) -> Result<Self, ParamError> {
        match self {
            Self::Terminal { delta } => Self::terminal_delta(delta),
            Self::Position => Ok(Self::Position),
            Self::Linear { slope } => Self::linear(slope),
        }
    }

    /// The same surface for L runs side by side (every parameter in every lane).
    pub fn lanes<const L: usize>(self) -> Surface<Pack<F, L>> {
        match self {
            Self::Terminal { delta } => Surface::Terminal {
                delta: Pack::splat(delta),
            },
            Self::Position => Surface::Position,
            Self::Linear { slope } => Surface::Linear {
                slope: Pack::splat(slope),
            },
        }
    }
}

impl<F: Lanes> Surface<F> {
    /// σ(e, w). Non-finite input gives a non-finite σ (the controllers check it).
    #[inline(always)]
    pub fn eval(&self, e: F, w: F) -> F {
        match *self {
            Self::Terminal { delta } => e + delta * w * w.abs(),
            Self::Position => e,
            Self::Linear { slope } => e + slope * w,
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::Surface;

    #[test]
    fn terminal_delta_from_physical_parameters() {
        // δ = 1.2·0.538/(3.28·0.8) = 0.246036585…
        let s = Surface::terminal(1.2, 0.538, 3.28, 0.8).unwrap();
        let Surface::Terminal { delta } = s else {
            panic!("not terminal")
        };
        assert!((delta - 1.2 * 0.538 / (3.28 * 0.8)).abs() < 1e-16);
        // σ = e + δ w|w| is odd in w
        assert_eq!(s.eval(0.0, 0.1), -s.eval(0.0, -0.1));
        assert!((s.eval(-0.01, 0.2) - (-0.01 + delta * 0.04)).abs() < 1e-17);
    }

    #[test]
    fn position_and_linear() {
        assert_eq!(Surface::Position.eval(0.3, 100.0), 0.3);
        let l = Surface::linear(0.01).unwrap();
        assert!((l.eval(0.3, 2.0) - 0.32).abs() < 1e-15);
    }

    #[test]
    fn validation_names_each_parameter() {
        assert_eq!(
            Surface::terminal(0.0, 1.0, 1.0, 1.0).unwrap_err().param,
            "alpha"
        );
        assert_eq!(
            Surface::terminal(1.0, -1.0, 1.0, 1.0).unwrap_err().param,
            "mass"
        );
        assert_eq!(
            Surface::terminal(1.0, 1.0, f64::NAN, 1.0)
                .unwrap_err()
                .param,
            "gain"
        );
        assert_eq!(
            Surface::terminal(1.0, 1.0, 1.0, 0.0).unwrap_err().param,
            "amplitude"
        );
        assert_eq!(
            Surface::terminal_delta(f64::INFINITY).unwrap_err().param,
            "delta"
        );
        assert_eq!(Surface::linear(-1.0).unwrap_err().param, "slope");
    }
}
