//! Float primitives used everywhere in the controllers.

use crate::lanes::Lanes;

/// The signum with `sign(0) = 0`, as sliding-mode theory needs it.
///
/// `f64::signum` returns `1.0` for `+0.0`, which is wrong for a relay law. Here
/// - `sign(x) = 1` for `x > 0` (including `+∞`),
/// - `sign(x) = −1` for `x < 0` (including `−∞`),
/// - `sign(±0) = 0`,
/// - `sign(NaN) = 0`: an undefined argument switches the relay off rather than on.
///
/// ```
/// use smcbench_core::sign;
/// assert_eq!(sign(-0.0), 0.0);
/// assert_eq!(sign(f64::NAN), 0.0);
/// assert_eq!(sign(f64::INFINITY), 1.0);
/// ```
///
/// Generic over the float type (`sign(x: f32) -> f32` as well) and lane by lane over a
/// [`Pack`](crate::Pack) of runs.
#[inline(always)]
pub fn sign<F: Lanes>(x: F) -> F {
    F::select(
        x.is_gt(F::ZERO),
        F::ONE,
        F::select(x.is_lt(F::ZERO), -F::ONE, F::ZERO),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sign_of_zeros_nan_and_infinities() {
        assert_eq!(sign(0.0), 0.0);
        assert_eq!(sign(-0.0), 0.0);
        assert_eq!(sign(f64::NAN), 0.0);
        assert_eq!(sign(-f64::NAN), 0.0);
        assert_eq!(sign(f64::INFINITY), 1.0);
        assert_eq!(sign(f64::NEG_INFINITY), -1.0);
        assert_eq!(sign(f64::MIN_POSITIVE), 1.0);
        assert_eq!(sign(-5e-324), -1.0);
        assert_eq!(sign(3.0), 1.0);
        assert_eq!(sign(-3.0), -1.0);
        assert_eq!(sign(-0.0f32), 0.0f32);
        assert_eq!(sign(f32::NAN), 0.0f32);
        assert_eq!(sign(-1e-45f32), -1.0f32);
    }
}
