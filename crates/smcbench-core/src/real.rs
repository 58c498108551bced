//! The float trait the whole core is generic over: [`Real`], implemented for `f64` and `f32`.
//!
//! Every type of the core (surfaces, estimator, detectors, controllers) takes a float parameter
//! `F: Real` with `f64` as the default. The crate root re-exports the `f64` instantiations under
//! the plain names ([`crate::EsSosmc`] is `controller::EsSosmc<f64>`), [`crate::f32`] has the
//! `f32` ones under the same names, and the module paths (`smcbench_core::controller::EsSosmc<F>`)
//! are the generic types for code that is generic itself.
//!
//! The `f64` instantiation executes exactly the operations the f64-only core did, in the same
//! order (each method below is the f64 operation the code used before: `libm::fabs`,
//! `libm::sqrt`, `libm::exp`, `f64::max`, `f64::clamp`), so every pinned f64 number is kept bit
//! for bit. The `f32` instantiation runs the same operations in single precision (libm's `f32`
//! routines), which a Cortex-M4F executes on its FPU.

use core::fmt::Debug;
use core::ops::{Add, Div, Mul, Neg, Sub};

mod sealed {
    pub trait Sealed {}
    impl Sealed for f64 {}
    impl Sealed for f32 {}
}

/// A floating-point type the core runs in: `f64` (default) or `f32`.
///
/// Sealed: only the two IEEE binary formats implement it.
pub trait Real:
    sealed::Sealed
    + Copy
    + Debug
    + PartialEq
    + PartialOrd
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + 'static
{
    /// 0.
    const ZERO: Self;
    /// 1.
    const ONE: Self;
    /// Not a number.
    const NAN: Self;
    /// +∞.
    const INFINITY: Self;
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
    /// Neither NaN nor ±∞.
    fn is_finite(self) -> bool;
    /// |x| (libm `fabs`/`fabsf`).
    fn abs(self) -> Self;
    /// √x (libm `sqrt`/`sqrtf`).
    fn sqrt(self) -> Self;
    /// eˣ (libm `exp`/`expf`).
    fn exp(self) -> Self;
    /// The larger of two values; a NaN argument yields the other (IEEE maxNum, `f64::max`).
    fn max(self, other: Self) -> Self;
    /// `self` limited to `[lo, hi]`: for `lo ≤ hi` (the caller's invariant) exactly
    /// `f64::clamp`, but without its panic path (a NaN `self` is returned as is).
    fn clamp(self, lo: Self, hi: Self) -> Self;
}

/// `f64::clamp`/`f32::clamp`'s two comparisons without their `assert!(lo <= hi)`, so that no
/// panic path is linked into a controller update (the C ABI promises one).
#[inline(always)]
fn clamp_no_panic<F: PartialOrd>(x: F, lo: F, hi: F) -> F {
    if x < lo {
        lo
    } else if x > hi {
        hi
    } else {
        x
    }
}

/// Converts between the two float types through `f64` (exact widening, correctly rounded
/// narrowing).
#[inline(always)]
pub fn cast<F: Real, G: Real>(x: F) -> G {
    G::of(x.to_f64())
}

impl Real for f64 {
    const ZERO: Self = 0.0;
    const ONE: Self = 1.0;
    const NAN: Self = f64::NAN;
    const INFINITY: Self = f64::INFINITY;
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
    fn is_finite(self) -> bool {
        f64::is_finite(self)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        libm::fabs(self)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        libm::sqrt(self)
    }
    #[inline(always)]
    fn exp(self) -> Self {
        libm::exp(self)
    }
    #[inline(always)]
    fn max(self, other: Self) -> Self {
        f64::max(self, other)
    }
    #[inline(always)]
    fn clamp(self, lo: Self, hi: Self) -> Self {
        clamp_no_panic(self, lo, hi)
    }
}

impl Real for f32 {
    const ZERO: Self = 0.0;
    const ONE: Self = 1.0;
    const NAN: Self = f32::NAN;
    const INFINITY: Self = f32::INFINITY;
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
    fn is_finite(self) -> bool {
        f32::is_finite(self)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        libm::fabsf(self)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        libm::sqrtf(self)
    }
    #[inline(always)]
    fn exp(self) -> Self {
        libm::expf(self)
    }
    #[inline(always)]
    fn max(self, other: Self) -> Self {
        f32::max(self, other)
    }
    #[inline(always)]
    fn clamp(self, lo: Self, hi: Self) -> Self {
        clamp_no_panic(self, lo, hi)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
            assert_eq!(Real::abs(x).to_bits(), libm::fabs(x).to_bits());
            assert_eq!(Real::sqrt(x).to_bits(), libm::sqrt(x).to_bits());
            assert_eq!(Real::exp(-x).to_bits(), libm::exp(-x).to_bits());
            assert_eq!(Real::max(x, 0.5).to_bits(), f64::max(x, 0.5).to_bits());
        }
        assert_eq!(<f64 as Real>::of(0.85), 0.85);
        assert_eq!(<f32 as Real>::of(0.85), 0.85f32);
        assert_eq!(<f32 as Real>::of_u32(16), 16.0);
        assert!(!Real::is_finite(f32::NAN) && Real::is_finite(1.0f32));
        assert_eq!(Real::clamp(3.0f32, -1.0, 1.0), 1.0);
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
                assert_eq!(Real::clamp(x, lo, hi).to_bits(), x.clamp(lo, hi).to_bits());
                let (x, lo, hi) = (x as f32, lo as f32, hi as f32);
                assert_eq!(Real::clamp(x, lo, hi).to_bits(), x.clamp(lo, hi).to_bits());
            }
        }
    }
}
