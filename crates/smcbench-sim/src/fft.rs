//! A radix-2 FFT whose result is the same bit for bit on every target: every step is one
//! IEEE-754 operation (no fused multiply-add, no SIMD path chosen at run time) and the
//! twiddle factors come from `libm`, the same Rust code everywhere, not from the platform's
//! `sin`/`cos`. The chattering metrics are computed with it, so that `smcbench run --json`
//! and the tuner compiled to WebAssembly print the same numbers. (rustfft, used before,
//! picks AVX/SSE kernels at run time and computes its twiddles with the platform's
//! `sin`/`cos`, which differ in the last bit between glibc and wasm32.)

use std::cell::RefCell;

thread_local! {
    /// The twiddle table of the last length (runs of one scenario share it).
    static TWIDDLES: RefCell<(usize, Vec<(f64, f64)>)> = const { RefCell::new((0, Vec::new())) };
}

/// exp(−2πik/len) for k < len/2.
fn twiddles(len: usize) -> Vec<(f64, f64)> {
    (0..len / 2)
        .map(|k| {
            let a = 2.0 * std::f64::consts::PI * k as f64 / len as f64;
            (libm::cos(a), -libm::sin(a))
        })
        .collect()
}

/// The forward DFT X_j = Σ_k x_k e^{−2πijk/len} of `(re, im)` pairs, in place. `buf.len()`
/// must be a power of two (other lengths are left unchanged).
pub fn fft_forward(buf: &mut [(f64, f64)]) {
    let n = buf.len();
    if n < 2 || !n.is_power_of_two() {
        return;
    }
    // bit-reversal permutation
    let bits = n.trailing_zeros();
    for i in 0..n {
        let j = i.reverse_bits() >> (usize::BITS - bits);
        if j > i {
            buf.swap(i, j);
        }
    }
    TWIDDLES.with(|t| {
        let mut t = t.borrow_mut();
        if t.0 != n {
            *t = (n, twiddles(n));
        }
        let tw = &t.1;
        let mut size = 2;
        while size <= n {
            let half = size / 2;
            let step = n / size;
            for start in (0..n).step_by(size) {
                for j in 0..half {
                    let (wr, wi) = tw[j * step];
                    let (br, bi) = buf[start + j + half];
                    let (tr, ti) = (wr * br - wi * bi, wr * bi + wi * br);
                    let (ar, ai) = buf[start + j];
                    buf[start + j] = (ar + tr, ai + ti);
                    buf[start + j + half] = (ar - tr, ai - ti);
                }
            }
            size *= 2;
        }
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fft_equals_the_direct_dft() {
        for n in [2usize, 4, 8, 64, 1024] {
            let x: Vec<(f64, f64)> = (0..n)
                .map(|k| {
                    (
                        (0.37 * k as f64).sin() + 0.1 * k as f64,
                        (1.3 * k as f64).cos(),
                    )
                })
                .collect();
            let mut y = x.clone();
            fft_forward(&mut y);
            let scale: f64 = x.iter().map(|c| c.0.abs() + c.1.abs()).sum();
            for (j, &(yr, yi)) in y.iter().enumerate() {
                let (mut sr, mut si) = (0.0, 0.0);
                for (k, &(xr, xi)) in x.iter().enumerate() {
                    let a = -2.0 * std::f64::consts::PI * ((j * k) % n) as f64 / n as f64;
                    sr += xr * a.cos() - xi * a.sin();
                    si += xr * a.sin() + xi * a.cos();
                }
                assert!(
                    (yr - sr).abs() <= 1e-12 * scale && (yi - si).abs() <= 1e-12 * scale,
                    "n {n} bin {j}"
                );
            }
        }
    }

    #[test]
    fn a_sinusoid_on_a_bin_gives_one_line() {
        let n = 256;
        let mut y: Vec<(f64, f64)> = (0..n)
            .map(|k| {
                (
                    (2.0 * std::f64::consts::PI * 5.0 * k as f64 / n as f64).cos(),
                    0.0,
                )
            })
            .collect();
        fft_forward(&mut y);
        assert!((y[5].0 - 128.0).abs() < 1e-9 && (y[251].0 - 128.0).abs() < 1e-9);
        assert!(y[6].0.abs() < 1e-9 && y[0].0.abs() < 1e-9);
    }
}
