//! The number type the controllers' per-sample code is written against: [`Lanes`], one value
//! or several runs side by side.
//!
//! A plain float (`f64`, `f32`) is one lane: its mask is a `bool`, a select is an `if`. A
//! [`Pack`] is L floats of L independent runs: each comparison gives a [`Mask`] of L lanes and a
//! select picks lane by lane, so the code has no branch that depends on the data and the
//! compiler turns it into vector instructions. The controllers, detectors, estimator and
//! surfaces implement their updates once, for every `F: Lanes`; a single run is the one-lane
//! instance of that code, and lane i of a pack computes exactly the IEEE operations the single
//! run computes on lane i's inputs (a select evaluates both sides, but an unused side changes
//! nothing: float operations have no side effects). So a batched run is bit for bit the single
//! run, by construction.
//!
//! State that a scalar update changes only on some path is written as "new value where the
//! condition holds, the old one elsewhere" (`x = F::select(m, new, x)`), and each update takes
//! the mask of lanes it applies to, so a rejected sample leaves its lane's state untouched as the
//! early return of the scalar code did.
//!
//! The lane loops index their arrays (`out[i] = f(a[i], b[i])`): a zip over arrays taken by
//! value compiles to a byte-by-byte loop for masks and branch codes, not to vector blends.
#![allow(clippy::needless_range_loop)]

use core::fmt::Debug;
use core::ops::{Add, BitAnd, BitOr, Div, Mul, Neg, Not, Sub};

use crate::controller::Branch;
use crate::real::Real;

/// One value (a float) or L runs' values side by side (a [`Pack`]), with comparisons that give
/// masks and selects that pick by them.
///
/// Implemented for `f64` and `f32` (one lane, `Mask = bool`, `Count = u32`, `Branch =
/// Branch`) and for `Pack<F, L>` of either (`Mask<L>`, `[u32; L]`, the branches' codes
/// `[i8; L]`: small integers blend as vectors, an enum does not).
pub trait Lanes:
    Copy
    + Debug
    + PartialEq
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + 'static
{
    /// The float of one lane.
    type Elem: Real;
    /// One truth value per lane.
    type Mask: Copy
        + Debug
        + PartialEq
        + BitAnd<Output = Self::Mask>
        + BitOr<Output = Self::Mask>
        + Not<Output = Self::Mask>;
    /// One sample counter (`u32`) per lane.
    type Count: Copy + Debug + PartialEq;
    /// One [`Branch`] per lane (for a [`Pack`], its [`Branch::code`]s).
    type Branch: Copy + Debug + PartialEq;

    /// 0 in every lane.
    const ZERO: Self;
    /// 1 in every lane.
    const ONE: Self;
    /// NaN in every lane.
    const NAN: Self;
    /// +∞ in every lane.
    const INFINITY: Self;

    /// `x` in every lane.
    fn splat(x: Self::Elem) -> Self;
    /// Neither NaN nor ±∞, per lane.
    fn is_finite(self) -> Self::Mask;
    /// `self > o`, per lane (false where either is NaN).
    fn is_gt(self, o: Self) -> Self::Mask;
    /// `self < o`, per lane.
    fn is_lt(self, o: Self) -> Self::Mask;
    /// `self >= o`, per lane.
    fn is_ge(self, o: Self) -> Self::Mask;
    /// `self == o`, per lane.
    fn is_eq(self, o: Self) -> Self::Mask;
    /// `self != o`, per lane (true where either is NaN).
    fn is_ne(self, o: Self) -> Self::Mask;
    /// `a` where `m` holds, `b` elsewhere.
    fn select(m: Self::Mask, a: Self, b: Self) -> Self;
    /// |x| (libm `fabs`/`fabsf`).
    fn abs(self) -> Self;
    /// √x (libm `sqrt`/`sqrtf`).
    fn sqrt(self) -> Self;
    /// The larger of two values; a NaN argument yields the other (IEEE maxNum, `f64::max`;
    /// which zero max(−0, +0) is, is left open, as there).
    fn max(self, other: Self) -> Self;
    /// `self` limited to `[lo, hi]`: for `lo ≤ hi` (the caller's invariant) exactly
    /// `f64::clamp`, but without its panic path (a NaN `self` is returned as is).
    fn clamp(self, lo: Self, hi: Self) -> Self;

    /// `b` in every lane.
    fn mask(b: bool) -> Self::Mask;
    /// `n` in every lane.
    fn count(n: u32) -> Self::Count;
    /// `a` where `m` holds, `b` elsewhere.
    fn select_count(m: Self::Mask, a: Self::Count, b: Self::Count) -> Self::Count;
    /// `c + 1`, saturating at `u32::MAX`.
    fn count_inc(c: Self::Count) -> Self::Count;
    /// `c < n`, per lane.
    fn count_lt(c: Self::Count, n: u32) -> Self::Mask;
    /// The count as a float ([`Real::of_u32`]).
    fn of_count(c: Self::Count) -> Self;
    /// `b` in every lane.
    fn branch(b: Branch) -> Self::Branch;
    /// `a` where `m` holds, `b` elsewhere.
    fn select_branch(m: Self::Mask, a: Self::Branch, b: Self::Branch) -> Self::Branch;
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

macro_rules! one_lane {
    ($f:ty, $fabs:path, $sqrt:path) => {
        impl Lanes for $f {
            type Elem = $f;
            type Mask = bool;
            type Count = u32;
            type Branch = Branch;
            const ZERO: Self = 0.0;
            const ONE: Self = 1.0;
            const NAN: Self = <$f>::NAN;
            const INFINITY: Self = <$f>::INFINITY;
            #[inline(always)]
            fn splat(x: $f) -> Self {
                x
            }
            #[inline(always)]
            fn is_finite(self) -> bool {
                <$f>::is_finite(self)
            }
            #[inline(always)]
            fn is_gt(self, o: Self) -> bool {
                self > o
            }
            #[inline(always)]
            fn is_lt(self, o: Self) -> bool {
                self < o
            }
            #[inline(always)]
            fn is_ge(self, o: Self) -> bool {
                self >= o
            }
            #[inline(always)]
            fn is_eq(self, o: Self) -> bool {
                self == o
            }
            #[inline(always)]
            fn is_ne(self, o: Self) -> bool {
                self != o
            }
            #[inline(always)]
            fn select(m: bool, a: Self, b: Self) -> Self {
                if m {
                    a
                } else {
                    b
                }
            }
            #[inline(always)]
            fn abs(self) -> Self {
                $fabs(self)
            }
            #[inline(always)]
            fn sqrt(self) -> Self {
                $sqrt(self)
            }
            #[inline(always)]
            fn max(self, other: Self) -> Self {
                <$f>::max(self, other)
            }
            #[inline(always)]
            fn clamp(self, lo: Self, hi: Self) -> Self {
                clamp_no_panic(self, lo, hi)
            }
            #[inline(always)]
            fn mask(b: bool) -> bool {
                b
            }
            #[inline(always)]
            fn count(n: u32) -> u32 {
                n
            }
            #[inline(always)]
            fn select_count(m: bool, a: u32, b: u32) -> u32 {
                if m {
                    a
                } else {
                    b
                }
            }
            #[inline(always)]
            fn count_inc(c: u32) -> u32 {
                c.saturating_add(1)
            }
            #[inline(always)]
            fn count_lt(c: u32, n: u32) -> bool {
                c < n
            }
            #[inline(always)]
            fn of_count(c: u32) -> Self {
                <$f as Real>::of_u32(c)
            }
            #[inline(always)]
            fn branch(b: Branch) -> Branch {
                b
            }
            #[inline(always)]
            fn select_branch(m: bool, a: Branch, b: Branch) -> Branch {
                if m {
                    a
                } else {
                    b
                }
            }
        }
    };
}

one_lane!(f64, libm::fabs, libm::sqrt);
one_lane!(f32, libm::fabsf, libm::sqrtf);

/// L runs' values of the float `F`, operated on lane by lane.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pack<F, const L: usize>(pub [F; L]);

/// L truth values, one per lane of a [`Pack`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Mask<const L: usize>(pub [bool; L]);

impl<F: Real, const L: usize> Pack<F, L> {
    /// `f` applied to every lane.
    #[inline(always)]
    pub fn map(self, f: impl Fn(F) -> F) -> Self {
        let mut out = self.0;
        for v in out.iter_mut() {
            *v = f(*v);
        }
        Self(out)
    }

    /// `f` applied lane by lane to `self` and `o`.
    #[inline(always)]
    pub fn zip(self, o: Self, f: impl Fn(F, F) -> F) -> Self {
        let mut out = self.0;
        for i in 0..L {
            out[i] = f(out[i], o.0[i]);
        }
        Self(out)
    }

    #[inline(always)]
    fn test(self, o: Self, f: impl Fn(F, F) -> bool) -> Mask<L> {
        let mut out = [false; L];
        for i in 0..L {
            out[i] = f(self.0[i], o.0[i]);
        }
        Mask(out)
    }
}

macro_rules! pack_op {
    ($tr:ident, $m:ident, $op:tt) => {
        impl<F: Real, const L: usize> $tr for Pack<F, L> {
            type Output = Self;
            #[inline(always)]
            fn $m(self, o: Self) -> Self {
                self.zip(o, |a, b| a $op b)
            }
        }
    };
}

pack_op!(Add, add, +);
pack_op!(Sub, sub, -);
pack_op!(Mul, mul, *);
pack_op!(Div, div, /);

impl<F: Real, const L: usize> Neg for Pack<F, L> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        self.map(|a| -a)
    }
}

impl<const L: usize> Mask<L> {
    #[inline(always)]
    fn zip(self, o: Self, f: impl Fn(bool, bool) -> bool) -> Self {
        let mut out = self.0;
        for i in 0..L {
            out[i] = f(out[i], o.0[i]);
        }
        Self(out)
    }
}

impl<const L: usize> BitAnd for Mask<L> {
    type Output = Self;
    #[inline(always)]
    fn bitand(self, o: Self) -> Self {
        self.zip(o, |a, b| a & b)
    }
}

impl<const L: usize> BitOr for Mask<L> {
    type Output = Self;
    #[inline(always)]
    fn bitor(self, o: Self) -> Self {
        self.zip(o, |a, b| a | b)
    }
}

impl<const L: usize> Not for Mask<L> {
    type Output = Self;
    #[inline(always)]
    fn not(self) -> Self {
        let mut out = self.0;
        for v in out.iter_mut() {
            *v = !*v;
        }
        Self(out)
    }
}

/// Lane by lane `if m { a } else { b }`.
#[inline(always)]
fn pick<T: Copy, const L: usize>(m: Mask<L>, a: [T; L], b: [T; L]) -> [T; L] {
    let mut out = b;
    for i in 0..L {
        // a select, not a conditional store: the compiler blends whole vectors
        out[i] = if m.0[i] { a[i] } else { b[i] };
    }
    out
}

impl<F: Real, const L: usize> Lanes for Pack<F, L> {
    type Elem = F;
    type Mask = Mask<L>;
    type Count = [u32; L];
    type Branch = [i8; L];
    const ZERO: Self = Pack([<F as Lanes>::ZERO; L]);
    const ONE: Self = Pack([<F as Lanes>::ONE; L]);
    const NAN: Self = Pack([<F as Lanes>::NAN; L]);
    const INFINITY: Self = Pack([<F as Lanes>::INFINITY; L]);

    #[inline(always)]
    fn splat(x: F) -> Self {
        Pack([x; L])
    }
    #[inline(always)]
    fn is_finite(self) -> Mask<L> {
        let mut out = [false; L];
        for i in 0..L {
            out[i] = Lanes::is_finite(self.0[i]);
        }
        Mask(out)
    }
    #[inline(always)]
    fn is_gt(self, o: Self) -> Mask<L> {
        self.test(o, |a, b| a > b)
    }
    #[inline(always)]
    fn is_lt(self, o: Self) -> Mask<L> {
        self.test(o, |a, b| a < b)
    }
    #[inline(always)]
    fn is_ge(self, o: Self) -> Mask<L> {
        self.test(o, |a, b| a >= b)
    }
    #[inline(always)]
    fn is_eq(self, o: Self) -> Mask<L> {
        self.test(o, |a, b| a == b)
    }
    #[inline(always)]
    fn is_ne(self, o: Self) -> Mask<L> {
        self.test(o, |a, b| a != b)
    }
    #[inline(always)]
    fn select(m: Mask<L>, a: Self, b: Self) -> Self {
        Pack(pick(m, a.0, b.0))
    }
    #[inline(always)]
    fn abs(self) -> Self {
        self.map(Lanes::abs)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        self.map(Lanes::sqrt)
    }
    #[inline(always)]
    fn max(self, other: Self) -> Self {
        self.zip(other, Lanes::max)
    }
    #[inline(always)]
    fn clamp(self, lo: Self, hi: Self) -> Self {
        let mut out = self.0;
        for i in 0..L {
            out[i] = Lanes::clamp(out[i], lo.0[i], hi.0[i]);
        }
        Pack(out)
    }
    #[inline(always)]
    fn mask(b: bool) -> Mask<L> {
        Mask([b; L])
    }
    #[inline(always)]
    fn count(n: u32) -> [u32; L] {
        [n; L]
    }
    #[inline(always)]
    fn select_count(m: Mask<L>, a: [u32; L], b: [u32; L]) -> [u32; L] {
        pick(m, a, b)
    }
    #[inline(always)]
    fn count_inc(c: [u32; L]) -> [u32; L] {
        c.map(|n| n.saturating_add(1))
    }
    #[inline(always)]
    fn count_lt(c: [u32; L], n: u32) -> Mask<L> {
        Mask(c.map(|k| k < n))
    }
    #[inline(always)]
    fn of_count(c: [u32; L]) -> Self {
        Pack(c.map(F::of_u32))
    }
    #[inline(always)]
    fn branch(b: Branch) -> [i8; L] {
        [b.code() as i8; L]
    }
    #[inline(always)]
    fn select_branch(m: Mask<L>, a: [i8; L], b: [i8; L]) -> [i8; L] {
        pick(m, a, b)
    }
}

impl<F: Real, const L: usize> Pack<F, L> {
    /// Lane `i` (`i < L`).
    #[inline(always)]
    pub fn lane(self, i: usize) -> F {
        self.0[i]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_pack_computes_what_each_lane_computes_alone() {
        let xs = [0.5, -0.0, 0.0, f64::NAN, f64::INFINITY, -3.25, 1e-310, 7.0];
        let ys = [
            0.25,
            0.0,
            -1.0,
            2.0,
            f64::NEG_INFINITY,
            -3.25,
            f64::NAN,
            9.0,
        ];
        let (p, q) = (Pack(xs), Pack(ys));
        let m = p.is_gt(q) | p.is_eq(q);
        for i in 0..8 {
            let (x, y) = (xs[i], ys[i]);
            // (a NaN's sign and payload are not specified by IEEE 754, and constant folding
            // picks other ones than the processor)
            let same = |a: f64, b: f64| {
                assert!(
                    a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()),
                    "lane {i}: {a} vs {b}"
                )
            };
            same((p + q).lane(i), x + y);
            same((p * q - q / p).lane(i), x * y - y / x);
            same((-p).lane(i), -x);
            same(p.abs().lane(i), Lanes::abs(x));
            same(p.sqrt().lane(i), Lanes::sqrt(x));
            if !(x == 0.0 && y == 0.0) {
                // (maxNum leaves the sign of max(−0, +0) open; the core never asks)
                same(p.max(q).lane(i), Lanes::max(x, y));
            }
            same(
                p.clamp(Pack::splat(-1.0), Pack::splat(1.0)).lane(i),
                Lanes::clamp(x, -1.0, 1.0),
            );
            assert_eq!(m.0[i], x >= y);
            assert_eq!(p.is_ne(q).0[i], x != y);
            assert_eq!(p.is_finite().0[i], x.is_finite());
            same(Pack::select(m, p, q).lane(i), if x >= y { x } else { y });
        }
        let c = <Pack<f64, 8>>::count_inc([0, 1, u32::MAX, 5, 6, 7, 8, 9]);
        assert_eq!(c[..3], [1, 2, u32::MAX]);
        assert_eq!(<Pack<f64, 8>>::count_lt(c, 2).0[..3], [true, false, false]);
    }
}
