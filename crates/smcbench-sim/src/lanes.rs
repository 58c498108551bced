//! `V<L>`: L doubles operated on element by element, the number type of the plant's
//! integrator. A single run is `V<1>`, a batch of runs in SIMD lanes `V<8>` (or `V<4>`): the
//! same code, the same IEEE operations in the same order on every lane, so a lane computes
//! bit for bit what a single run computes. The compiler turns the element loops into vector
//! instructions of the widest instruction set enabled where the code is inlined
//! ([`crate::batch`] dispatches at run time).
#![allow(clippy::needless_range_loop)] // indexed lane loops vectorize; zips over arrays by value may not

use std::ops::{Add, Div, Mul, Neg, Sub};

/// L lanes of `f64`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct V<const L: usize>(pub [f64; L]);

impl<const L: usize> V<L> {
    /// Every lane `x`.
    #[inline(always)]
    pub fn splat(x: f64) -> Self {
        Self([x; L])
    }

    /// `f` applied to every lane.
    #[inline(always)]
    pub fn map(self, f: impl Fn(f64) -> f64) -> Self {
        let mut out = self.0;
        for v in out.iter_mut() {
            *v = f(*v);
        }
        Self(out)
    }

    /// `f` applied lane by lane to `self` and `o`.
    #[inline(always)]
    pub fn zip(self, o: Self, f: impl Fn(f64, f64) -> f64) -> Self {
        let mut out = self.0;
        for i in 0..L {
            out[i] = f(out[i], o.0[i]);
        }
        Self(out)
    }
}

macro_rules! binop {
    ($tr:ident, $m:ident, $op:tt) => {
        impl<const L: usize> $tr for V<L> {
            type Output = Self;
            #[inline(always)]
            fn $m(self, o: Self) -> Self {
                self.zip(o, |a, b| a $op b)
            }
        }
        impl<const L: usize> $tr<f64> for V<L> {
            type Output = Self;
            #[inline(always)]
            fn $m(self, o: f64) -> Self {
                self.map(|a| a $op o)
            }
        }
        impl<const L: usize> $tr<V<L>> for f64 {
            type Output = V<L>;
            #[inline(always)]
            fn $m(self, o: V<L>) -> V<L> {
                o.map(|b| self $op b)
            }
        }
    };
}

binop!(Add, add, +);
binop!(Sub, sub, -);
binop!(Mul, mul, *);
binop!(Div, div, /);

impl<const L: usize> Neg for V<L> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        self.map(|a| -a)
    }
}
