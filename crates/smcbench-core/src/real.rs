//! The float trait the whole core is generic over: [`Real`], implemented for `f64` and `f32`.
//!
//! Every type of the core (surfaces, estimator, detectors, controllers) takes a float parameter
//! `F: Real` with `f64` as the default. The crate root re-exports the `f64` instantiations under
//! the plain names ([`crate::EsSosmc`] is `controller::EsSosmc<f64>`), [`crate::f32`] has the
//! `f32` ones under the same names, and the module paths (`smcbench_core::controller::EsSosmc<F>`)
//! are the generic types for code that is generic itself.
//!
//! The per-sample code is written against [`Lanes`], of which a float is the
//! one-lane instance and a [`Pack`](crate::Pack) of runs the L-lane one. The `f64`
//! instantiation executes exactly the operations the f64-only core did, in the same order
//! (`libm::fabs`, `libm::sqrt`, `libm::exp`, `f64::max`, `f64::clamp`; a branch became a select
//! of the same values), so every pinned f64 number is kept bit for bit. The `f32` instantiation runs the same operations in single precision (libm's `f32`
//! routines), which a Cortex-M4F executes on its FPU.

use crate::controller::Branch;
use crate::lanes::Lanes;

mod sealed {
    pub trait Sealed {}
    impl Sealed for f64 {}
    impl Sealed for f32 {}
}

/// A floating-point type the core runs in: `f64` (default) or `f32`.
///
/// Sealed: only the two IEEE binary formats implement it. The arithmetic, comparisons and the
/// functions the per-sample code uses (`abs`, `sqrt`, `max`, `clamp`, `is_finite`, the
/// constants) come from [`Lanes`], of which a float is the one-lane instance; this trait adds
/// what only a plain float has (conversions, ordering, `exp` for the coefficients).
pub trait Real:
    sealed::Sealed + Lanes<Elem = Self, Mask = bool, Count = u32, Branch = Branch> + PartialOrd
{
    /// π, correctly rounded.
    const PI: Self;
    /// The smallest positive normal number.
    const MIN_POSITIVE: Self;
    /// Rounds an `f64` to this type (the identity for `f64`).
    fn of(x: f64) -> Self;
    /// Widens to `f64` (exact for both types).
    fn to_f64(self) -> f64;
    /// Converts a count (exact for `f64`, rounded to nearest above 2²⁴ for `f32`).
    fn of_u32(n: u32) -> Self;
    /// eˣ (libm `exp`/`expf`).
    fn exp(self) -> Self;
}

/// Converts between the two float types through `f64` (exact widening, correctly rounded
/// narrowing).
#[inline(always)]
pub fn cast<F: Real, G: Real>(x: F) -> G {
    G::of(x.to_f64())
}

impl Real for f64 {
    const PI: Self = core::f64::consts::PI;
    const MIN_POSITIVE: Self = f64::MIN_POSITIVE;
    #[inline(always)]
    fn of(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn to_f64(self) -> f64 {
        self
    }
    #[inline(always)]
    fn of_u32(n: u32) -> Self {
        n as f64
    }
    #[inline(always)]
    fn exp(self) -> Self {
        libm::exp(self)
    }
}

impl Real for f32 {
    const PI: Self = core::f32::consts::PI;
    const MIN_POSITIVE: Self = f32::MIN_POSITIVE;
    #[inline(always)]
    fn of(x: f64) -> Self {
        x as f32
    }
    #[inline(always)]
    fn to_f64(self) -> f64 {
        self as f64
    }
    #[inline(always)]
    fn of_u32(n: u32) -> Self {
        n as f32
    }
    #[inline(always)]
    fn exp(self) -> Self {
        libm::expf(self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lanes::Lanes;

    #[test]
    fn f64_methods_are_the_operations_the_f64_core_used() {
        for x in [
            0.0,
            -0.0,
            1.5,
            -2.25,
            1e-300,
            f64::MAX,
            f64::NAN,
            f64::INFINITY,
        ] {
            assert_eq!(Lanes::abs(x).to_bits(), libm::fabs(x).to_bits());
            assert_eq!(Lanes::sqrt(x).to_bits(), libm::sqrt(x).to_bits());
            assert_eq!(Real::exp(-x).to_bits(), libm::exp(-x).to_bits());
            assert_eq!(Lanes::max(x, 0.5).to_bits(), f64::max(x, 0.5).to_bits());
        }
        assert_eq!(<f64 as Real>::of(0.85), 0.85);
        assert_eq!(<f32 as Real>::of(0.85), 0.85f32);
        assert_eq!(<f32 as Real>::of_u32(16), 16.0);
        assert!(!Lanes::is_finite(f32::NAN) && Lanes::is_finite(1.0f32));
        assert_eq!(Lanes::clamp(3.0f32, -1.0, 1.0), 1.0);
    }

    #[test]
    fn clamp_is_bit_identical_to_std_clamp_on_valid_ranges() {
        let xs = [
            -2.0,
            -1.0,
            -0.0,
            0.0,
            0.3,
            1.0,
            7.5,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ];
        for &x in &xs {
            for (lo, hi) in [
                (-1.0, 1.0),
                (0.0, 0.0),
                (-0.0, 0.0),
                (0.0, -0.0),
                (0.5, 0.8),
            ] {
                assert_eq!(Lanes::clamp(x, lo, hi).to_bits(), x.clamp(lo, hi).to_bits());
                let (x, lo, hi) = (x as f32, lo as f32, hi as f32);
                assert_eq!(Lanes::clamp(x, lo, hi).to_bits(), x.clamp(lo, hi).to_bits());
            }
        }
    }
}
