//! Terminal second-order SM control (eq. (23)): u_sm = −U·sign(σ).

use super::{check_amplitude, sigma_of, Branch, Controller, Step};
use crate::error::ParamError;
use crate::lanes::{Lanes, Pack};
use crate::math::sign;
use crate::real::{cast, Real};
use crate::surface::Surface;

/// TSM parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct TsmParams<F = f64> {
    /// Switching amplitude U \[V\], > 0. Default 0.8 (paper, Sec. IV).
    pub amplitude: F,
}

impl<F: Real> Default for TsmParams<F> {
    fn default() -> Self {
        Self {
            amplitude: F::of(0.8),
        }
    }
}

/// The running TSM controller.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tsm<F = f64> {
    u: F,
    surface: Surface<F>,
}

impl<F: Real> Tsm<F> {
    /// Validates U and builds the controller on `surface`.
    pub fn new(params: TsmParams<F>, surface: Surface<F>) -> Result<Self, ParamError> {
        Ok(Self {
            u: check_amplitude(params.amplitude)?,
            surface,
        })
    }

    /// The parameters the controller was built from.
    pub fn params(&self) -> TsmParams<F> {
        TsmParams { amplitude: self.u }
    }

    /// The surface.
    pub fn surface(&self) -> Surface<F> {
        self.surface
    }

    /// The same controller in another float type (parameters rounded and validated).
    pub fn cast<G: Real>(&self) -> Result<Tsm<G>, ParamError> {
        Tsm::new(
            TsmParams {
                amplitude: cast(self.u),
            },
            self.surface.cast().validate()?,
        )
    }

    /// The same controller for L runs side by side.
    pub fn lanes<const L: usize>(&self) -> Tsm<Pack<F, L>> {
        Tsm {
            u: Pack::splat(self.u),
            surface: self.surface.lanes(),
        }
    }
}

impl<F: Lanes> Controller<F> for Tsm<F> {
    #[inline(always)]
    fn update(&mut self, e: F, w: F) -> Step<F> {
        let (sigma, valid) = sigma_of(&self.surface, e, w);
        let s = sign(sigma);
        let step = Step {
            u_sm: -self.u * s,
            e,
            w,
            sigma,
            sigma_m: F::ZERO,
            branch: F::select_branch(
                s.is_eq(F::ZERO),
                F::branch(Branch::Off),
                F::branch(Branch::On),
            ),
            sigma_m_updated: F::mask(false),
            valid: F::mask(true),
        };
        Step::select(valid, step, Step::invalid(e, w, F::ZERO))
    }

    fn reset(&mut self) {}

    fn amplitude(&self) -> F {
        self.u
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Surface, Tsm, TsmParams};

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
