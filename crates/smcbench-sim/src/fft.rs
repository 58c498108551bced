//! A radix-2 FFT whose result is the same bit for bit on every target: every step is one
//! IEEE-754 operation (no fused multiply-add, no SIMD path chosen at run time) and the
//! twiddle factors come from `libm`, the same Rust code everywhere, not from the platform's
//! `sin`/`cos`. The chattering metrics are computed with it, so that `smcbench run --json`
//! and the tuner compiled to WebAssembly print the same numbers. (rustfft, used before,
//! picks AVX/SSE kernels at run time and computes its twiddles with the platform's
//! `sin`/`cos`, which differ in the last bit between glibc and wasm32.)

use std::cell::RefCell;
use std::rc::Rc;
use std::thread::LocalKey;

/// A twiddle table and the transform length it is for.
type Table = RefCell<Option<(usize, Rc<[(f64, f64)]>)>>;

thread_local! {
    /// The twiddle table of the last length (runs of one scenario share it).
    static TWIDDLES: Table = const { RefCell::new(None) };
    /// The same for [`real_fft`]'s split step (the full length).
    static SPLIT: Table = const { RefCell::new(None) };
}

/// The twiddles of `len` from `cache`, computed when its length differs. The table is handed
/// out (a reference count), not used inside `with`: the transform's loops then inline into the
/// caller, and so compile for the instruction set the caller was dispatched to.
fn table(cache: &'static LocalKey<Table>, len: usize) -> Rc<[(f64, f64)]> {
    cache.with(|t| {
        let mut t = t.borrow_mut();
        match &*t {
            Some((n, tw)) if *n == len => tw.clone(),
            _ => {
                let tw: Rc<[(f64, f64)]> = twiddles(len).into();
                *t = Some((len, tw.clone()));
                tw
            }
        }
    })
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
/// must be a power of two (other lengths are left unchanged). The one-lane instance of
/// [`fft_lanes`].
pub fn fft_forward(buf: &mut [(f64, f64)]) {
    let mut re: Vec<[f64; 1]> = buf.iter().map(|c| [c.0]).collect();
    let mut im: Vec<[f64; 1]> = buf.iter().map(|c| [c.1]).collect();
    fft_lanes(&mut re, &mut im);
    for ((c, r), i) in buf.iter_mut().zip(re).zip(im) {
        *c = (r[0], i[0]);
    }
}

/// The forward DFT of L complex sequences side by side, in place: `re[k][i] + i·im[k][i]` is
/// sample k of sequence i. Lane i computes exactly the operations of the transform of sequence
/// i alone (radix 2, decimation in time, one IEEE operation per step, no FMA), so the
/// compiler may run the lanes as vector instructions without changing a bit. The length must
/// be a power of two, the same for both (other lengths are left unchanged).
#[inline(always)]
pub fn fft_lanes<const L: usize>(re: &mut [[f64; L]], im: &mut [[f64; L]]) {
    let n = re.len();
    if n < 2 || !n.is_power_of_two() || im.len() != n {
        return;
    }
    // bit-reversal permutation
    let bits = n.trailing_zeros();
    for i in 0..n {
        let j = i.reverse_bits() >> (usize::BITS - bits);
        if j > i {
            re.swap(i, j);
            im.swap(i, j);
        }
    }
    let tw = table(&TWIDDLES, n);
    let mut size = 2;
    while size <= n {
        let half = size / 2;
        let step = n / size;
        for start in (0..n).step_by(size) {
            let (re_a, re_b) = re[start..start + size].split_at_mut(half);
            let (im_a, im_b) = im[start..start + size].split_at_mut(half);
            for (j, (((ar, ai), br), bi)) in re_a
                .iter_mut()
                .zip(im_a.iter_mut())
                .zip(re_b.iter_mut())
                .zip(im_b.iter_mut())
                .enumerate()
            {
                let (wr, wi) = tw[j * step];
                for l in 0..L {
                    let (tr, ti) = (wr * br[l] - wi * bi[l], wr * bi[l] + wi * br[l]);
                    let (xr, xi) = (ar[l], ai[l]);
                    (ar[l], ai[l]) = (xr + tr, xi + ti);
                    (br[l], bi[l]) = (xr - tr, xi - ti);
                }
            }
        }
        size *= 2;
    }
}

/// The DFT bins X_j, j < len/2, of the real sequence `x` zero-padded to `len` (a power of
/// two ≥ 4, at least `x.len()`; otherwise `None`), at half the cost of the complex transform:
/// the even and odd samples as one complex sequence z_k = x_2k + i·x_2k+1 of length len/2,
/// its FFT Z, and the split X_j = E_j + e^{−2πij/len}·O_j with E_j = (Z_j + Z̄_{len/2−j})/2,
/// O_j = (Z_j − Z̄_{len/2−j})/(2i). Every step is one IEEE operation, as in [`fft_forward`];
/// the one-lane instance of [`real_fft_lanes`].
pub fn real_fft(x: &[f64], len: usize) -> Option<Vec<(f64, f64)>> {
    if len < 4 || !len.is_power_of_two() || x.len() > len {
        return None;
    }
    let m = len / 2;
    let (mut zr, mut zi) = (vec![[0.0]; m], vec![[0.0]; m]);
    for ((r, i), pair) in zr.iter_mut().zip(zi.iter_mut()).zip(x.chunks(2)) {
        (r[0], i[0]) = (pair[0], pair.get(1).copied().unwrap_or(0.0));
    }
    let (mut xr, mut xi) = (vec![[0.0]; m], vec![[0.0]; m]);
    real_fft_lanes(&mut zr, &mut zi, &mut xr, &mut xi);
    Some(xr.into_iter().zip(xi).map(|(r, i)| (r[0], i[0])).collect())
}

/// [`real_fft`] of L real sequences side by side, each given as its pairs z_k = x_2k +
/// i·x_2k+1 (`zr`, `zi`: len/2 rows, transformed in place): the bins X_j, j < len/2, into
/// `xr`, `xi` (as many rows). Lane i computes exactly what [`real_fft`] computes on sequence i.
#[inline(always)]
pub fn real_fft_lanes<const L: usize>(
    zr: &mut [[f64; L]],
    zi: &mut [[f64; L]],
    xr: &mut [[f64; L]],
    xi: &mut [[f64; L]],
) {
    let m = zr.len();
    if m < 2 || !m.is_power_of_two() || zi.len() != m || xr.len() != m || xi.len() != m {
        return;
    }
    fft_lanes(zr, zi);
    let w = table(&SPLIT, 2 * m);
    for j in 0..m {
        let (wr, wi) = w[j];
        // Z̄_{m−j} (Z_m = Z_0)
        let c = (m - j) % m;
        for l in 0..L {
            let (ar, ai) = (zr[j][l], zi[j][l]);
            let (br, bi) = (zr[c][l], -zi[c][l]);
            let (er, ei) = (0.5 * (ar + br), 0.5 * (ai + bi));
            // (Z_j − Z̄_{m−j})/(2i) = (d_i − i·d_r)/2
            let (dr, di) = (ar - br, ai - bi);
            let (or, oi) = (0.5 * di, -0.5 * dr);
            xr[j][l] = er + (wr * or - wi * oi);
            xi[j][l] = ei + (wr * oi + wi * or);
        }
    }
}

/// Welch amplitude spectral density of `x` at `rate`: (Hz, unit/√Hz), Hann segments of
/// `seg` samples (a power of two; shorter for short signals) with half overlap, each
/// segment's mean removed. Empty for signals shorter than 8 samples. (The spectrum of
/// `identify`'s residuals: flat at the noise level when only noise is left.)
pub fn welch(x: &[f64], rate: f64, seg: usize) -> Vec<(f64, f64)> {
    // a power of two (the FFT's length), at most the signal's
    let mut seg = seg.min(x.len()).max(1);
    if !seg.is_power_of_two() {
        seg = seg.next_power_of_two() / 2;
    }
    if seg < 8 {
        return Vec::new();
    }
    let w: Vec<f64> = (0..seg)
        .map(|k| 0.5 - 0.5 * libm::cos(2.0 * std::f64::consts::PI * k as f64 / seg as f64))
        .collect();
    let wss: f64 = w.iter().map(|v| v * v).sum();
    let bins = seg / 2 + 1;
    let mut psd = vec![0.0; bins];
    let mut buf = vec![(0.0, 0.0); seg];
    let mut count = 0;
    let mut start = 0;
    while start + seg <= x.len() {
        let s = &x[start..start + seg];
        let mean = s.iter().sum::<f64>() / seg as f64;
        for ((b, v), wk) in buf.iter_mut().zip(s).zip(&w) {
            *b = ((v - mean) * wk, 0.0);
        }
        fft_forward(&mut buf);
        for (p, (re, im)) in psd.iter_mut().zip(&buf) {
            *p += (re * re + im * im) / (rate * wss);
        }
        count += 1;
        start += seg / 2;
    }
    psd.iter()
        .enumerate()
        .map(|(b, p)| {
            let one_sided = if b == 0 || b == bins - 1 { 1.0 } else { 2.0 };
            (
                b as f64 * rate / seg as f64,
                (one_sided * p / count as f64).sqrt(),
            )
        })
        .collect()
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
    fn the_real_fft_equals_the_complex_one_on_the_same_padded_sequence() {
        for (n, len) in [(3usize, 4usize), (4, 4), (5, 8), (100, 256), (4000, 8192)] {
            let x: Vec<f64> = (0..n)
                .map(|k| (0.37 * k as f64).sin() + 1e-3 * k as f64 - 0.2)
                .collect();
            let mut full = vec![(0.0, 0.0); len];
            for (b, &v) in full.iter_mut().zip(&x) {
                b.0 = v;
            }
            fft_forward(&mut full);
            let half = real_fft(&x, len).unwrap();
            assert_eq!(half.len(), len / 2);
            let scale: f64 = x.iter().map(|v| v.abs()).sum();
            for (j, (a, b)) in half.iter().zip(&full).enumerate() {
                assert!(
                    (a.0 - b.0).abs() <= 1e-13 * scale && (a.1 - b.1).abs() <= 1e-13 * scale,
                    "n {n} len {len} bin {j}: {a:?} vs {b:?}"
                );
            }
        }
        // lengths it cannot take
        assert!(real_fft(&[1.0; 5], 4).is_none());
        assert!(real_fft(&[1.0; 3], 6).is_none());
        assert!(real_fft(&[1.0], 2).is_none());
    }

    /// Lane i of the lane transforms is the transform of sequence i alone, bit for bit.
    #[test]
    fn every_lane_is_the_transform_of_its_sequence_alone() {
        const L: usize = 5;
        let n = 512;
        let seq = |i: usize, k: usize| {
            let t = k as f64;
            ((0.37 + 0.1 * i as f64) * t).sin() * (1.0 + i as f64) + 1e-3 * t - 0.2
        };
        let (mut re, mut im): (Vec<[f64; L]>, Vec<[f64; L]>) = (0..n)
            .map(|k| {
                (
                    std::array::from_fn(|i| seq(i, k)),
                    std::array::from_fn(|i| seq(i + 7, k)),
                )
            })
            .unzip();
        let (mut zr, mut zi) = (re.clone(), im.clone());
        fft_lanes(&mut re, &mut im);
        let (mut xr, mut xi) = (vec![[0.0; L]; n], vec![[0.0; L]; n]);
        real_fft_lanes(&mut zr, &mut zi, &mut xr, &mut xi);
        for i in 0..L {
            let mut alone: Vec<(f64, f64)> = (0..n).map(|k| (seq(i, k), seq(i + 7, k))).collect();
            fft_forward(&mut alone);
            let real: Vec<f64> = (0..2 * n)
                .map(|k| {
                    if k % 2 == 0 {
                        seq(i, k / 2)
                    } else {
                        seq(i + 7, k / 2)
                    }
                })
                .collect();
            let half = real_fft(&real, 2 * n).unwrap();
            for k in 0..n {
                assert_eq!(re[k][i].to_bits(), alone[k].0.to_bits(), "lane {i} bin {k}");
                assert_eq!(im[k][i].to_bits(), alone[k].1.to_bits(), "lane {i} bin {k}");
                assert_eq!(xr[k][i].to_bits(), half[k].0.to_bits(), "lane {i} bin {k}");
                assert_eq!(xi[k][i].to_bits(), half[k].1.to_bits(), "lane {i} bin {k}");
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

    /// Welch's spectrum: white noise of standard deviation σ at rate f_s is flat at
    /// σ·√(2/f_s) (one-sided amplitude density), and a sine stands out at its frequency.
    #[test]
    fn welch_is_flat_on_white_noise_and_peaks_at_a_sine() {
        use rand::SeedableRng;
        use rand_distr::{Distribution, StandardNormal};
        let (rate, sigma) = (10_000.0, 2.0);
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(1);
        let x: Vec<f64> = (0..1 << 16)
            .map(|_| {
                let z: f64 = StandardNormal.sample(&mut rng);
                sigma * z
            })
            .collect();
        let s = welch(&x, rate, 1024);
        assert_eq!(s.len(), 513);
        assert_eq!((s[0].0, s[512].0), (0.0, rate / 2.0));
        let inner: Vec<f64> = s[4..509].iter().map(|p| p.1).collect();
        let mean = inner.iter().sum::<f64>() / inner.len() as f64;
        let flat = sigma * (2.0 / rate).sqrt();
        assert!((mean / flat - 1.0).abs() < 0.03, "{mean} vs {flat}");
        let f0 = 1250.0; // bin 128 of 1024 at 10 kHz
        let y: Vec<f64> = (0..8192)
            .map(|k| (2.0 * std::f64::consts::PI * f0 * k as f64 / rate).sin())
            .collect();
        let s = welch(&y, rate, 1024);
        let peak = s
            .iter()
            .copied()
            .fold((0.0, 0.0), |a, b| if b.1 > a.1 { b } else { a });
        assert_eq!(peak.0, f0);
        assert!(welch(&y[..7], rate, 1024).is_empty());
    }
}
