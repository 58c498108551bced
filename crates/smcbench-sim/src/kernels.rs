//! Deterministic kernels for the plant's transcendental functions: `exp` (inside the Coulomb
//! `tanh`) and `sin`/`cos` (cogging, gain ripple), written as plain IEEE arithmetic and integer
//! bit operations, without branches on the argument (limits are selects), so that
//!
//! - a lane of the batched engine ([`crate::batch`]) computes exactly what a single run
//!   computes: the compiler vectorizes these functions over the lanes without changing a single
//!   operation (Rust never contracts `a*b + c` into a fused multiply-add on its own, and the
//!   kernels use no FMA), and
//! - the result is the same on every x86-64 and aarch64 machine and at every instruction-set
//!   level (SSE2, AVX2, AVX-512, NEON, the portable fallback).
//!
//! Accuracy (checked against `libm` in the tests below): [`exp`] within 2 ulp on
//! [−708, 709]; [`tanh`] within 4e-16 absolute; [`sin`]/[`cos`] within 4e-16 absolute for
//! |θ| ≤ 10⁵ (the Cody–Waite reduction is exact to |θ| ≈ 1.6·10⁶; beyond it the value is
//! still finite and deterministic but loses accuracy: only a diverging run gets there).

/// 1.5·2⁵²: adding it rounds a double of magnitude below 2⁵¹ to an integer (ties to even),
/// which then sits in the low mantissa bits.
const SHIFT: f64 = 6_755_399_441_055_744.0;

/// 1/k! for k = 0..=17, evaluated by the compiler.
const INV_FACT: [f64; 18] = {
    let mut out = [1.0; 18];
    let mut k = 1;
    while k < 18 {
        out[k] = out[k - 1] / k as f64;
        k += 1;
    }
    out
};

/// Round-to-nearest integer of `x` (|x| < 2⁵¹) as (the integer as f64, the integer as i64).
#[inline(always)]
fn round_int(x: f64) -> (f64, i64) {
    let t = x + SHIFT;
    let n = t - SHIFT;
    let i = (t.to_bits() as i64).wrapping_sub(SHIFT.to_bits() as i64);
    (n, i)
}

/// eˣ: x = n·ln 2 + r with |r| ≤ ln2/2 (Cody–Waite, two-part ln 2), e^r by its Taylor
/// polynomial of degree 13 (truncation < 5e-18 relative) in Estrin form, scaled by 2ⁿ
/// built from the exponent bits. The argument is clamped to [−708, 709] (so the result is
/// normal and finite: e⁻⁷⁰⁸ ≈ 3e-308, e⁷⁰⁹ ≈ 8e307); NaN gives NaN.
#[inline(always)]
pub fn exp(x: f64) -> f64 {
    const LOG2E: f64 = std::f64::consts::LOG2_E;
    // ln 2 split so that n·LN2_HI is exact for |n| ≤ 2048 (fdlibm's constants)
    const LN2_HI: f64 = f64::from_bits(0x3fe6_2e42_fee0_0000); // 6.93147180369123816490e-1
    const LN2_LO: f64 = f64::from_bits(0x3dea_39ef_3579_3c76); // 1.90821492927058770002e-10
    let x = if x > 709.0 { 709.0 } else { x };
    let x = if x < -708.0 { -708.0 } else { x };
    let (n, i) = round_int(x * LOG2E);
    let r = (x - n * LN2_HI) - n * LN2_LO;
    let c = &INV_FACT;
    let r2 = r * r;
    let r4 = r2 * r2;
    let r8 = r4 * r4;
    // Estrin: pairs, then quads, then the octets
    let p01 = c[0] + r * c[1];
    let p23 = c[2] + r * c[3];
    let p45 = c[4] + r * c[5];
    let p67 = c[6] + r * c[7];
    let p89 = c[8] + r * c[9];
    let p1011 = c[10] + r * c[11];
    let p1213 = c[12] + r * c[13];
    let q0 = p01 + r2 * p23;
    let q1 = p45 + r2 * p67;
    let q2 = p89 + r2 * p1011;
    let q3 = p1213;
    let o0 = q0 + r4 * q1;
    let o1 = q2 + r4 * q3;
    let p = o0 + r8 * o1;
    let scale = f64::from_bits((i.wrapping_add(1023) as u64) << 52);
    p * scale
}

/// tanh(z) = 1 − 2/(e^{2|z|} + 1), sign restored; |z| is clamped to 19.1, beyond which tanh
/// rounds to ±1 in double precision (and this formula gives exactly ±1 there). Absolute error
/// below 4e-16.
#[inline(always)]
pub fn tanh(z: f64) -> f64 {
    let a = z.abs();
    let a = if a > 19.1 { 19.1 } else { a };
    let r = 1.0 - 2.0 / (exp(2.0 * a) + 1.0);
    if z < 0.0 {
        -r
    } else {
        r
    }
}

/// (sin θ, cos θ): θ = k·π/2 + r with |r| ≤ π/4 (Cody–Waite, three-part π/2, exact products
/// for |k| < 2²⁰), the Taylor polynomials of sin (degree 17) and cos (degree 16) of r in
/// Estrin form (truncation < 1e-19), and the quadrant k mod 4 by selects.
#[inline(always)]
pub fn sincos(theta: f64) -> (f64, f64) {
    const TWO_OVER_PI: f64 = std::f64::consts::FRAC_2_PI;
    // fdlibm's π/2 split: 33 + 33 bits + the tail
    const P1: f64 = f64::from_bits(0x3ff9_21fb_5440_0000); // 1.57079632673412561417
    const P2: f64 = f64::from_bits(0x3dd0_b461_1a60_0000); // 6.07710050630396597660e-11
    const P3: f64 = f64::from_bits(0x3ba3_198a_2e03_7073); // 2.02226624879595063154e-21
    let (k, i) = round_int(theta * TWO_OVER_PI);
    let r = ((theta - k * P1) - k * P2) - k * P3;
    let c = &INV_FACT;
    let z = r * r;
    let z2 = z * z;
    let z4 = z2 * z2;
    // sin r = r·S(z), S = Σ (−1)^j z^j/(2j+1)!, j = 0..=8
    let s01 = c[1] - z * c[3];
    let s23 = c[5] - z * c[7];
    let s45 = c[9] - z * c[11];
    let s67 = c[13] - z * c[15];
    let s8 = c[17];
    let s03 = s01 + z2 * s23;
    let s47 = s45 + z2 * s67;
    let s07 = s03 + z4 * s47;
    let s = r * (s07 + (z4 * z4) * s8);
    // cos r = C(z), C = Σ (−1)^j z^j/(2j)!, j = 0..=8
    let c01 = c[0] - z * c[2];
    let c23 = c[4] - z * c[6];
    let c45 = c[8] - z * c[10];
    let c67 = c[12] - z * c[14];
    let c8 = c[16];
    let c03 = c01 + z2 * c23;
    let c47 = c45 + z2 * c67;
    let c07 = c03 + z4 * c47;
    let co = c07 + (z4 * z4) * c8;
    // quadrant: sin(r + kπ/2) = s, c, −s, −c; cos = c, −s, −c, s
    let odd = i & 1 != 0;
    let (sv, cv) = (if odd { co } else { s }, if odd { s } else { co });
    let sv = if i & 2 != 0 { -sv } else { sv };
    let cv = if (i + 1) & 2 != 0 { -cv } else { cv };
    (sv, cv)
}

/// sin θ (see [`sincos`]).
#[inline(always)]
pub fn sin(theta: f64) -> f64 {
    sincos(theta).0
}

/// cos θ (see [`sincos`]).
#[inline(always)]
pub fn cos(theta: f64) -> f64 {
    sincos(theta).1
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ulps(a: f64, b: f64) -> u64 {
        (a.to_bits() as i64 - b.to_bits() as i64).unsigned_abs()
    }

    #[test]
    fn exp_within_two_ulp_of_libm() {
        let mut worst = 0;
        let mut x = -708.0;
        while x <= 709.0 {
            worst = worst.max(ulps(exp(x), libm::exp(x)));
            x += 0.000_731;
        }
        // the tanh argument range, densely
        for i in 0..400_000 {
            let x = i as f64 * 1e-4;
            worst = worst.max(ulps(exp(x), libm::exp(x)));
        }
        assert!(worst <= 2, "max {worst} ulp");
        assert_eq!(exp(0.0), 1.0);
        assert!(exp(f64::NAN).is_nan());
        assert!(exp(1e6).is_finite() && exp(-1e6) > 0.0);
    }

    #[test]
    fn tanh_within_4e_16_of_libm() {
        let mut worst: f64 = 0.0;
        for i in -400_000..=400_000 {
            let z = i as f64 * 5e-5 + 1e-9;
            worst = worst.max((tanh(z) - libm::tanh(z)).abs());
        }
        assert!(worst < 4e-16, "max absolute deviation {worst:e}");
        assert_eq!(tanh(0.0), 0.0);
        assert_eq!((tanh(19.2), tanh(-19.2), tanh(1e300)), (1.0, -1.0, 1.0));
        assert_eq!(tanh(f64::INFINITY), 1.0);
        assert!(tanh(f64::NAN).is_nan());
    }

    #[test]
    fn sincos_within_4e_16_of_libm() {
        // where the error comes from, each sampled where it is largest: the polynomials over the
        // whole reduced interval |r| ≤ π/4 (densely), the reduction over the whole range
        // |θ| ≤ 10⁵ (a stride incommensurate with π), and the quadrant edges k·π/2 and the
        // octant edges k·π/2 ± π/4 of every k in the range, where the reduction cancels most
        // and the quadrant select switches (2.6·10⁶ points; a sweep at a fixed 9.2e-4 stride
        // took 2.2·10⁸ points to cover the same, and 20 s)
        let mut worst: f64 = 0.0;
        let mut check = |t: f64| {
            let (s, c) = sincos(t);
            worst = worst
                .max((s - libm::sin(t)).abs())
                .max((c - libm::cos(t)).abs());
        };
        let quarter = std::f64::consts::FRAC_PI_4;
        for j in -500_000..=500_000 {
            check(f64::from(j) * (1.01 * quarter / 500_000.0));
        }
        let mut t = -1e5;
        while t <= 1e5 {
            check(t);
            t += 0.173_205_080_756_887_72; // √3/10
        }
        let half = std::f64::consts::FRAC_PI_2;
        let k_max = (1e5 / half) as i32;
        for k in -k_max..=k_max {
            let edge = f64::from(k) * half;
            for d in [0.0, 1e-12, -1e-12, 1e-6, -1e-6, quarter, -quarter] {
                check(edge + d);
                check(f64::from_bits((edge + d).to_bits() + 1));
            }
        }
        check(-1e5);
        check(1e5);
        assert!(worst < 4e-16, "max absolute deviation {worst:e}");
        assert_eq!(sincos(0.0), (0.0, 1.0));
        assert!(sin(f64::NAN).is_nan() && sin(f64::INFINITY).is_nan());
        assert!(sin(1e18).is_finite());
    }
}
