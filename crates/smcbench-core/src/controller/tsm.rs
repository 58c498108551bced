//! Terminal second-order SM control (eq. (23)): u_sm = −U·sign(σ).

use super::{check_amplitude, sigma_of, Branch, Controller, Step};
use crate::error::ParamError;
use crate::math::sign;
use crate::surface::Surface;

/// TSM parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct TsmParams {
    /// Switching amplitude U \[V\], > 0. Default 0.8 (paper, Sec. IV).
    pub amplitude: f64,
}

impl Default for TsmParams {
    fn default() -> Self {
        Self { amplitude: 0.8 }
    }
}

/// The running TSM controller.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tsm {
    u: f64,
    surface: Surface,
}

impl Tsm {
    /// Validates U and builds the controller on `surface`.
    pub fn new(params: TsmParams, surface: Surface) -> Result<Self, ParamError> {
        Ok(Self {
            u: check_amplitude(params.amplitude)?,
            surface,
        })
    }
}

impl Controller for Tsm {
    #[inline(always)]
    fn update(&mut self, e: f64, w: f64) -> Step {
        let Some(sigma) = sigma_of(&self.surface, e, w) else {
            return Step::invalid(e, w, 0.0);
        };
        let s = sign(sigma);
        Step {
            u_sm: -self.u * s,
            e,
            w,
            sigma,
            sigma_m: 0.0,
            branch: if s == 0.0 { Branch::Off } else { Branch::On },
            sigma_m_updated: false,
            valid: true,
        }
    }

    fn reset(&mut self) {}

    fn amplitude(&self) -> f64 {
        self.u
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn relay_on_sigma() {
        let mut c = Tsm::new(TsmParams::default(), Surface::Position).unwrap();
        assert_eq!(c.update(-0.01, 0.0).u_sm, 0.8);
        assert_eq!(c.update(0.01, 0.0).u_sm, -0.8);
        let z = c.update(0.0, 0.0);
        assert_eq!((z.u_sm, z.branch), (0.0, Branch::Off));
        assert_eq!(
            Tsm::new(TsmParams { amplitude: -1.0 }, Surface::Position)
                .unwrap_err()
                .param,
            "amplitude"
        );
    }
}
