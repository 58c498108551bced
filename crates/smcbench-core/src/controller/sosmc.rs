//! Sub-optimal SM control (eq. (5)–(7)).
//!
//! u_sm = −γ·(U/γ*)·sign(σ − β·σ_M), γ = 1 if (σ − βσ_M)·σ_M ≥ 0, else γ*.
//!
//! The amplitude U is the bound |u_sm| ≤ U (docs/model.md §7), so the nominal level is U/γ* and the
//! modulated level is U. With bounded control γ* = 1 (eq. (11), the default) this is exactly
//! u_sm = −U·sign(σ − βσ_M).

use super::{check_amplitude, Branch, Controller, Extremum, Step};
use crate::detector::DetectorKind;
use crate::error::{check, ParamError};
use crate::math::sign;
use crate::surface::Surface;

/// SOSMC parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct SosmcParams {
    /// Maximal amplitude U \[V\], > 0. Default 0.8.
    pub amplitude: f64,
    /// Anticipation factor β ∈ [0, 1) \[-\]. Default 0.85.
    pub beta: f64,
    /// Modulation factor γ* ≥ 1 \[-\]. Default 1 (bounded control, eq. (11)).
    pub gamma: f64,
    /// σ_M detector. Default `Sample`.
    pub detector: DetectorKind,
    /// Run the initializing phase eq. (13) until the first extremum. Default off.
    pub init_phase: bool,
}

impl Default for SosmcParams {
    fn default() -> Self {
        Self {
            amplitude: 0.8,
            beta: 0.85,
            gamma: 1.0,
            detector: DetectorKind::Sample,
            init_phase: false,
        }
    }
}

/// The running SOSMC controller.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sosmc {
    u: f64,
    beta: f64,
    gamma: f64,
    surface: Surface,
    extremum: Extremum,
}

impl Sosmc {
    /// Validates the parameters and builds the controller on `surface`.
    pub fn new(params: SosmcParams, surface: Surface) -> Result<Self, ParamError> {
        Ok(Self {
            u: check_amplitude(params.amplitude)?,
            beta: check("beta", params.beta, "[0, 1)", |v| (0.0..1.0).contains(&v))?,
            gamma: check("gamma", params.gamma, "[1, inf)", |v| v >= 1.0)?,
            surface,
            extremum: Extremum::new(params.detector, params.init_phase)?,
        })
    }
}

impl Controller for Sosmc {
    #[inline(always)]
    fn update(&mut self, e: f64, w: f64) -> Step {
        let (u, beta, gamma) = (self.u, self.beta, self.gamma);
        self.extremum
            .step(&self.surface, u, e, w, |sigma, sigma_m| {
                let s = sign(sigma - beta * sigma_m);
                if s == 0.0 {
                    (0.0, Branch::Off)
                } else if s * sign(sigma_m) >= 0.0 {
                    (-(u / gamma) * s, Branch::On)
                } else {
                    (-u * s, Branch::Modulated)
                }
            })
    }

    fn reset(&mut self) {
        self.extremum.reset();
    }

    fn amplitude(&self) -> f64 {
        self.u
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
        assert_eq!((e.param, e.allowed), ("beta", "[0, 1)"));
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
