//! Sub-optimal SM control (eq. (5)–(7)).
//!
//! u_sm = −γ·(U/γ*)·sign(σ − β·σ_M), γ = 1 if (σ − βσ_M)·σ_M ≥ 0, else γ*.
//!
//! The amplitude U is the bound |u_sm| ≤ U (docs/model.md §7), so the nominal level is U/γ* and the
//! modulated level is U. With bounded control γ* = 1 (eq. (11), the default) this is exactly
//! u_sm = −U·sign(σ − βσ_M).

use super::{check_amplitude, Branch, Controller, Extremum, Step};
use crate::detector::DetectorKind;
use crate::error::{check, Param, ParamError};
use crate::lanes::{Lanes, Pack};
use crate::math::sign;
use crate::real::{cast, Real};
use crate::surface::Surface;

/// SOSMC parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct SosmcParams<F = f64> {
    /// Maximal amplitude U \[V\], > 0. Default 0.8.
    pub amplitude: F,
    /// Anticipation factor β ∈ [0, 1) \[-\]. Default 0.85.
    pub beta: F,
    /// Modulation factor γ* ≥ 1 \[-\]. Default 1 (bounded control, eq. (11)).
    pub gamma: F,
    /// σ_M detector. Default `Sample`.
    pub detector: DetectorKind<F>,
    /// Run the initializing phase eq. (13) until the first extremum. Default off.
    pub init_phase: bool,
}

impl<F: Real> Default for SosmcParams<F> {
    fn default() -> Self {
        Self {
            amplitude: F::of(0.8),
            beta: F::of(0.85),
            gamma: F::ONE,
            detector: DetectorKind::Sample,
            init_phase: false,
        }
    }
}

impl<F: Real> SosmcParams<F> {
    /// The same parameters in another float type (each rounded once).
    pub fn cast<G: Real>(self) -> SosmcParams<G> {
        SosmcParams {
            amplitude: cast(self.amplitude),
            beta: cast(self.beta),
            gamma: cast(self.gamma),
            detector: self.detector.cast(),
            init_phase: self.init_phase,
        }
    }
}

/// The running SOSMC controller.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sosmc<F: Lanes = f64> {
    u: F,
    beta: F,
    gamma: F,
    surface: Surface<F>,
    extremum: Extremum<F>,
}

impl<F: Real> Sosmc<F> {
    /// Validates the parameters and builds the controller on `surface`.
    pub fn new(params: SosmcParams<F>, surface: Surface<F>) -> Result<Self, ParamError> {
        Ok(Self {
            u: check_amplitude(params.amplitude)?,
            beta: check(Param::Beta, params.beta, "[0, 1)", |v| {
                (F::ZERO..F::ONE).contains(&v)
            })?,
            gamma: check(Param::Gamma, params.gamma, "[1, inf)", |v| v >= F::ONE)?,
            surface,
            extremum: Extremum::new(params.detector, params.init_phase)?,
        })
    }

    /// The parameters the controller was built from.
    pub fn params(&self) -> SosmcParams<F> {
        SosmcParams {
            amplitude: self.u,
            beta: self.beta,
            gamma: self.gamma,
            detector: self.extremum.detector.kind(),
            init_phase: self.extremum.init_phase,
        }
    }

    /// The surface.
    pub fn surface(&self) -> Surface<F> {
        self.surface
    }

    /// The same controller, fresh, in another float type (parameters rounded and validated).
    pub fn cast<G: Real>(&self) -> Result<Sosmc<G>, ParamError> {
        Sosmc::new(self.params().cast(), self.surface.cast().validate()?)
    }

    /// The same controller for L runs side by side, each in this controller's state.
    pub fn lanes<const L: usize>(&self) -> Sosmc<Pack<F, L>> {
        Sosmc {
            u: Pack::splat(self.u),
            beta: Pack::splat(self.beta),
            gamma: Pack::splat(self.gamma),
            surface: self.surface.lanes(),
            extremum: self.extremum.lanes(),
        }
    }
}

impl<F: Lanes> Controller<F> for Sosmc<F> {
    #[inline(always)]
    fn update(&mut self, e: F, w: F) -> Step<F> {
        let (u, beta, gamma) = (self.u, self.beta, self.gamma);
        let t = self.extremum.track(&self.surface, e, w);
        let s = sign(t.sigma - beta * t.sigma_m);
        let off = s.is_eq(F::ZERO);
        let on = (s * sign(t.sigma_m)).is_ge(F::ZERO);
        let v = F::select(on, -(u / gamma) * s, -u * s);
        let b = F::select_branch(on, F::branch(Branch::On), F::branch(Branch::Modulated));
        let v = F::select(off, F::ZERO, v);
        let b = F::select_branch(off, F::branch(Branch::Off), b);
        t.step(u, e, w, v, b)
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
    use crate::{Sosmc, SosmcParams, Surface};

    #[test]
    fn modulation_levels() {
        let p = SosmcParams {
            beta: 0.5,
            gamma: 2.0,
            ..SosmcParams::default()
        };
        let mut c = Sosmc::new(p, Surface::Position).unwrap();
        // σ_M = σ(0) = 1.0; σ = 1.0 > βσ_M: (σ − βσ_M)σ_M > 0 → γ = 1, level U/γ*
        let s = c.update(1.0, 0.0);
        assert_eq!((s.u_sm, s.branch), (-0.4, Branch::On));
        // σ = 0.2 < βσ_M = 0.5: product < 0 → γ*, level U
        let s = c.update(0.2, 0.0);
        assert_eq!((s.u_sm, s.branch), (0.8, Branch::Modulated));
    }

    #[test]
    fn init_phase_brakes_until_first_extremum() {
        let p = SosmcParams {
            beta: 0.5,
            init_phase: true,
            ..SosmcParams::default()
        };
        let mut c = Sosmc::new(p, Surface::Position).unwrap();
        assert_eq!(c.update(0.0, 0.0).branch, Branch::Init);
        let s = c.update(0.1, 0.0); // moving up: brake with −U
        assert_eq!((s.u_sm, s.branch), (-0.8, Branch::Init));
        let s = c.update(0.2, 0.0);
        assert_eq!(s.branch, Branch::Init);
        let s = c.update(0.15, 0.0); // extremum 0.2 detected: main law from here
        assert!(s.sigma_m_updated);
        assert_eq!((s.sigma_m, s.branch), (0.2, Branch::On));
        c.reset();
        assert_eq!(c.update(0.0, 0.0).branch, Branch::Init);
    }

    #[test]
    fn validation() {
        let e = Sosmc::new(
            SosmcParams {
                beta: 1.0,
                ..Default::default()
            },
            Surface::Position,
        )
        .unwrap_err();
        assert_eq!((e.param.name(), e.allowed()), ("beta", "[0, 1)"));
        let e = Sosmc::new(
            SosmcParams {
                gamma: 0.5,
                ..Default::default()
            },
            Surface::Position,
        )
        .unwrap_err();
        assert_eq!(e.param, "gamma");
        let e = Sosmc::new(
            SosmcParams {
                amplitude: f64::NAN,
                ..Default::default()
            },
            Surface::Position,
        )
        .unwrap_err();
        assert_eq!(e.param, "amplitude");
        let e = Sosmc::new(
            SosmcParams {
                detector: DetectorKind::Hysteresis { epsilon: -1.0 },
                ..Default::default()
            },
            Surface::Position,
        )
        .unwrap_err();
        assert_eq!(e.param, "hysteresis");
    }
}
