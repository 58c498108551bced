//! Energy-saving sub-optimal SM control (eq. (12)).
//!
//! ũ = −½U·sign(σ − β₁σ_M) − ½U·sign(σ − β₂σ_M), with the initializing phase eq. (13) as an
//! option. The output is in {−U, 0, U}: a σ exactly on a threshold (one sign zero) belongs to
//! the zero band, where the printed formula would give ±U/2 on a set of measure zero.

use super::{check_amplitude, Branch, Controller, Extremum, Step};
use crate::detector::DetectorKind;
use crate::error::{check, check_relative, Param, ParamError};
use crate::lanes::{Lanes, Pack};
use crate::real::{cast, Real};
use crate::surface::Surface;

/// ES-SOSMC parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct EsSosmcParams<F = f64> {
    /// Switching amplitude U \[V\], > 0. Default 0.8 (paper, Sec. IV).
    pub amplitude: F,
    /// Upper threshold β₁ ∈ [0, 1) \[-\]. Default 0.85 (paper, Sec. IV).
    pub beta1: F,
    /// Lower threshold β₂ ∈ (−1, β₁] \[-\]. Default 0.1 (paper, Sec. IV). β₂ = β₁ is SOSMC.
    pub beta2: F,
    /// σ_M detector. Default `Sample`.
    pub detector: DetectorKind<F>,
    /// Run the initializing phase eq. (13) until the first extremum. Default off.
    pub init_phase: bool,
}

impl<F: Real> Default for EsSosmcParams<F> {
    fn default() -> Self {
        Self {
            amplitude: F::of(0.8),
            beta1: F::of(0.85),
            beta2: F::of(0.1),
            detector: DetectorKind::Sample,
            init_phase: false,
        }
    }
}

impl<F: Real> EsSosmcParams<F> {
    /// The same parameters in another float type (each rounded once; validated where a
    /// controller is built from them).
    pub fn cast<G: Real>(self) -> EsSosmcParams<G> {
        EsSosmcParams {
            amplitude: cast(self.amplitude),
            beta1: cast(self.beta1),
            beta2: cast(self.beta2),
            detector: self.detector.cast(),
            init_phase: self.init_phase,
        }
    }
}

/// The running ES-SOSMC controller.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EsSosmc<F: Lanes = f64> {
    u: F,
    beta1: F,
    beta2: F,
    surface: Surface<F>,
    extremum: Extremum<F>,
}

impl<F: Real> EsSosmc<F> {
    /// Validates the parameters (β₁ ∈ [0, 1), β₂ ∈ (−1, β₁]) and builds the controller.
    ///
    /// Admissibility for a disturbance bound (eq. (14)) is a separate question:
    /// see [`crate::admissible()`].
    pub fn new(params: EsSosmcParams<F>, surface: Surface<F>) -> Result<Self, ParamError> {
        let beta1 = check(Param::Beta1, params.beta1, "[0, 1)", |v| {
            (F::ZERO..F::ONE).contains(&v)
        })?;
        let beta2 = check_relative(
            Param::Beta2,
            params.beta2,
            "(-1, beta1]",
            Param::Beta1,
            beta1,
            |v| v > -F::ONE && v <= beta1,
        )?;
        Ok(Self {
            u: check_amplitude(params.amplitude)?,
            beta1,
            beta2,
            surface,
            extremum: Extremum::new(params.detector, params.init_phase)?,
        })
    }

    /// The parameters the controller was built from.
    pub fn params(&self) -> EsSosmcParams<F> {
        EsSosmcParams {
            amplitude: self.u,
            beta1: self.beta1,
            beta2: self.beta2,
            detector: self.extremum.detector.kind(),
            init_phase: self.extremum.init_phase,
        }
    }

    /// The surface.
    pub fn surface(&self) -> Surface<F> {
        self.surface
    }

    /// The same controller, fresh, in another float type: parameters rounded once and
    /// validated again (a β₁ just below 1 may round to 1 in `f32` and is then rejected).
    pub fn cast<G: Real>(&self) -> Result<EsSosmc<G>, ParamError> {
        EsSosmc::new(self.params().cast(), self.surface.cast().validate()?)
    }

    /// The same controller for L runs side by side, each in this controller's state.
    pub fn lanes<const L: usize>(&self) -> EsSosmc<Pack<F, L>> {
        EsSosmc {
            u: Pack::splat(self.u),
            beta1: Pack::splat(self.beta1),
            beta2: Pack::splat(self.beta2),
            surface: self.surface.lanes(),
            extremum: self.extremum.lanes(),
        }
    }
}

impl<F: Lanes> Controller<F> for EsSosmc<F> {
    #[inline(always)]
    fn update(&mut self, e: F, w: F) -> Step<F> {
        let (u, b1, b2) = (self.u, self.beta1, self.beta2);
        let t = self.extremum.track(&self.surface, e, w);
        // sign(σ − β₁σ_M) = sign(σ − β₂σ_M) ≠ 0, as selects (no data-dependent branch: the
        // relay's decision flips with the noise, which a branch predictor cannot follow); a
        // NaN difference is neither > 0 nor < 0: off
        let (a, b) = (t.sigma - b1 * t.sigma_m, t.sigma - b2 * t.sigma_m);
        let above = a.is_gt(F::ZERO) & b.is_gt(F::ZERO);
        let below = a.is_lt(F::ZERO) & b.is_lt(F::ZERO);
        let v = F::select(above, -u, F::ZERO);
        let v = F::select(below, u, v);
        let branch = F::select_branch(above | below, F::branch(Branch::On), F::branch(Branch::Off));
        t.step(u, e, w, v, branch)
    }

    fn reset(&mut self) {
        self.extremum.reset();
    }

    fn amplitude(&self) -> F {
        self.u
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{EsSosmc, EsSosmcParams, Surface};

    fn c() -> EsSosmc {
        EsSosmc::new(EsSosmcParams::default(), Surface::Position).unwrap()
    }

    #[test]
    fn three_regions_of_one_cycle() {
        let mut c = c();
        // σ_M = σ(0) = 1: above β₁σ_M → −U
        assert_eq!(c.update(1.0, 0.0).u_sm, -0.8);
        assert_eq!(c.update(0.9, 0.0).u_sm, -0.8);
        // inside (β₂σ_M, β₁σ_M) = (0.1, 0.85) → 0
        let s = c.update(0.5, 0.0);
        assert_eq!((s.u_sm, s.branch), (0.0, Branch::Off));
        // below β₂σ_M → +U
        assert_eq!(c.update(0.05, 0.0).u_sm, 0.8);
        // exactly on a threshold: zero band
        let mut d = EsSosmc::new(EsSosmcParams::default(), Surface::Position).unwrap();
        d.update(1.0, 0.0);
        assert_eq!(d.update(0.85, 0.0).u_sm, 0.0);
        assert_eq!(d.update(0.1, 0.0).u_sm, 0.0);
    }

    #[test]
    fn validation_of_every_parameter() {
        let mk = |p: EsSosmcParams| EsSosmc::new(p, Surface::Position).unwrap_err();
        let d = EsSosmcParams::default();
        assert_eq!(mk(EsSosmcParams { beta1: 1.5, ..d }).param, "beta1");
        assert_eq!(mk(EsSosmcParams { beta1: -0.1, ..d }).param, "beta1");
        assert_eq!(
            mk(EsSosmcParams {
                beta1: f64::NAN,
                ..d
            })
            .allowed(),
            "a finite number"
        );
        assert_eq!(mk(EsSosmcParams { beta2: 0.9, ..d }).param, "beta2");
        assert_eq!(mk(EsSosmcParams { beta2: -1.0, ..d }).param, "beta2");
        assert_eq!(
            mk(EsSosmcParams {
                beta2: f64::INFINITY,
                ..d
            })
            .param,
            "beta2"
        );
        assert_eq!(
            mk(EsSosmcParams {
                amplitude: 0.0,
                ..d
            })
            .param,
            "amplitude"
        );
        assert_eq!(
            mk(EsSosmcParams {
                detector: DetectorKind::Hysteresis { epsilon: f64::NAN },
                ..d
            })
            .param,
            "hysteresis"
        );
    }
}
