//! Metrics of a run (docs/model.md §8), accumulated while the run streams (no trace is kept).
//!
//! - E = T_s·Σ|u_sm\[k\]| \[V·s\] (eq. (32)), and ∫|u| of the total input.
//! - on-fraction: share of samples with u_sm ≠ 0; commutations: k with u_sm\[k\] ≠ u_sm[k−1].
//! - settling time: the first sample time after which |x − x_r| ≤ band·|x_r − x0| for the
//!   rest of the run; `None` when the last sample is outside the band.
//! - steady state over [t_ss, T]: RMS and max of |x − x_r| (true) and of the measured error.
//! - chattering: the dominant frequency \[rad/s\] and amplitude \[m\] of x in the steady-state
//!   window, measured as the Hann-windowed spectral peak of the linearly detrended x, with
//!   zero padding to at least twice the window and parabolic interpolation of the peak; the amplitude is the peak
//!   magnitude over half the window sum (exact for a sinusoid on a bin, < 1 % scalloping off
//!   bin). Frequencies below `metrics.chatter_min_freq` (default 10 Hz) or below two cycles
//!   per window are not searched: slower motion is drift or noise-driven wander, not
//!   chattering (with the paper's noise the position spectrum rises towards 0 Hz).
//!   At most the last [`CHATTER_WINDOW_MAX`] samples are analysed.
//! - divergence: the first sample whose true state (x, ẋ) is not finite. A diverged run has
//!   no settling time, no steady-state, final-error or chattering metrics (`None`): numbers
//!   computed over a truncated, blown-up trajectory would be wrong, not just imprecise. The
//!   energies, on-fraction, counts and ranges cover the samples before the divergence
//!   (the on-fraction is a share of the samples simulated, not of those scheduled).
//! - existence: each metric's rule ([`crate::Exists`], in the registry [`crate::METRICS`])
//!   says when it has a value; [`Accumulator::finish`] applies the same rules, so an empty
//!   steady-state window gives null steady-state metrics, never 0.

use pulp::{Arch, Simd, WithSimd};

use crate::fft::real_fft_lanes;

/// The work buffers of [`spectral_peaks`], kept per thread: the runs of a Monte Carlo study
/// would otherwise allocate (and, at these sizes, map and unmap) them per group of runs.
#[derive(Default)]
struct Scratch {
    /// The Hann window of the last length (the runs of one scenario share it).
    hann: (usize, Vec<f64>),
    /// The lanes' pairs, bins and squared magnitudes, rows of L.
    rows: Vec<f64>,
}

thread_local! {
    static SCRATCH: std::cell::RefCell<Scratch> = std::cell::RefCell::new(Scratch::default());
}

/// The largest steady-state window analysed for chattering, in samples (2¹⁸: 26 s at 10 kHz).
pub const CHATTER_WINDOW_MAX: usize = 1 << 18;

/// The largest number of points of the stored energy series E(t).
pub const ENERGY_SERIES_MAX: usize = 100_000;

/// The dominant oscillation of a signal.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpectralPeak {
    /// Frequency \[rad/s\].
    pub omega: f64,
    /// Amplitude \[signal unit\].
    pub amplitude: f64,
    /// The peak sits in the lowest searched bin: the spectrum rises towards the search
    /// band's lower edge, so no oscillation line was found there.
    pub at_edge: bool,
}

/// The Hann-windowed spectral peak above `min_freq` \[Hz\] of the linearly detrended `xs`
/// sampled at `rate` \[Hz\]. `None` for fewer than 16 samples or no bin in the search band.
/// The one-lane instance of [`spectral_peaks`].
pub fn spectral_peak(xs: &[f64], rate: f64, min_freq: f64) -> Option<SpectralPeak> {
    spectral_peaks::<1>([xs], rate, min_freq)[0]
}

/// [`spectral_peak`] of L signals of one length side by side: the transforms run as lane
/// vectors (dispatched to the widest instruction set), and lane i's peak is bit for bit
/// `spectral_peak(xs[i], ..)`. Signals of another length than the first are analysed alone.
pub fn spectral_peaks<const L: usize>(
    xs: [&[f64]; L],
    rate: f64,
    min_freq: f64,
) -> [Option<SpectralPeak>; L] {
    let n = xs[0].len();
    if L > 1 && xs.iter().any(|x| x.len() != n) {
        return xs.map(|x| spectral_peak(x, rate, min_freq));
    }
    if n < 16 {
        return [None; L];
    }
    let nf = n as f64;
    let len = (2 * n).next_power_of_two();
    // two cycles per window (bin 2·len/n), and at least min_freq
    let first = (2 * len)
        .div_ceil(n)
        .max((min_freq * len as f64 / rate).ceil() as usize)
        .max(1);
    if first.saturating_add(1) >= len / 2 - 1 {
        return [None; L];
    }
    let m = len / 2;
    if L > 1 && m * L > SCRATCH_ROWS_MAX {
        // long windows one lane at a time: the lanes' buffers would not fit in the cache,
        // and would hold hundreds of MB per thread at the largest window
        return xs.map(|x| spectral_peak(x, rate, min_freq));
    }
    SCRATCH.with(|scratch| {
        let scratch = &mut *scratch.borrow_mut();
        let h = &mut scratch.hann;
        if h.0 != n {
            // libm, not the platform's cos: the same bits on every target (see crate::fft)
            let w: Vec<f64> = (0..n)
                .map(|k| 0.5 - 0.5 * libm::cos(2.0 * std::f64::consts::PI * k as f64 / (nf - 1.0)))
                .collect();
            *h = (n, w);
        }
        let rows = &mut scratch.rows;
        rows.clear();
        rows.resize(5 * m * L, 0.0);
        let (rows, _) = rows.as_chunks_mut::<L>();
        let (zr, rest) = rows.split_at_mut(m);
        let (zi, rest) = rest.split_at_mut(m);
        let (xr, rest) = rest.split_at_mut(m);
        let (xi, pow) = rest.split_at_mut(m);
        let op = Transform {
            xs,
            hann: &h.1,
            first,
            zr,
            zi,
            xr,
            xi,
            pow,
        };
        let (best, wsum) = Arch::new().dispatch(op);
        let pow = &rows[4 * m..];
        let peaks = std::array::from_fn(|i| {
            let j = best[i];
            let (a, b, c) = (pow[j - 1][i].sqrt(), pow[j][i].sqrt(), pow[j + 1][i].sqrt());
            Some(interpolate((a, b, c), j, first, len, rate, wsum))
        });
        if scratch.rows.len() > 5 * SCRATCH_ROWS_MAX {
            // a long window's buffers are not kept
            scratch.rows = Vec::new();
        }
        peaks
    })
}

/// The most rows × lanes the spectra of a batch take together (2¹⁷: 16 lanes of the default
/// 0.5 s window, 5 MB of buffers in all).
const SCRATCH_ROWS_MAX: usize = 1 << 17;

/// The peak's frequency and amplitude from the magnitudes (a, b, c) at bins best − 1, best,
/// best + 1 (a parabola through them), for a `len`-point transform with window sum `wsum`.
fn interpolate(
    (a, b, c): (f64, f64, f64),
    best: usize,
    first: usize,
    len: usize,
    rate: f64,
    wsum: f64,
) -> SpectralPeak {
    let denom = a - 2.0 * b + c;
    let (delta, peak) = if denom < 0.0 && b >= a && b >= c {
        let d = (0.5 * (a - c) / denom).clamp(-0.5, 0.5);
        (d, b - 0.25 * (a - c) * d)
    } else {
        (0.0, b)
    };
    let freq = (best as f64 + delta) * rate / len as f64;
    SpectralPeak {
        omega: 2.0 * std::f64::consts::PI * freq,
        amplitude: 2.0 * peak / wsum,
        at_edge: best == first,
    }
}

/// The spectra of L lanes inside the dispatch: each signal detrended (its least-squares line
/// through (k, x_k)) and Hann-windowed into the even/odd pairs of the real transform
/// (zero-padded to len), the transforms, the squared magnitudes (no square root per bin), and
/// each lane's largest one from bin `first` on. Every lane's operations are those of one
/// signal alone, in the same order.
struct Transform<'a, const L: usize> {
    xs: [&'a [f64]; L],
    hann: &'a [f64],
    first: usize,
    zr: &'a mut [[f64; L]],
    zi: &'a mut [[f64; L]],
    xr: &'a mut [[f64; L]],
    xi: &'a mut [[f64; L]],
    pow: &'a mut [[f64; L]],
}

impl<const L: usize> WithSimd for Transform<'_, L> {
    /// Each lane's peak bin, and the window's sum.
    type Output = ([usize; L], f64);
    #[inline(always)]
    #[allow(clippy::needless_range_loop)] // sample k of every lane l: the lanes are the vector
    fn with_simd<S: Simd>(self, _simd: S) -> ([usize; L], f64) {
        let xs = self.xs;
        let n = xs[0].len();
        let nf = n as f64;
        let kbar = (nf - 1.0) / 2.0;
        let xbar: [f64; L] = std::array::from_fn(|i| xs[i].iter().sum::<f64>() / nf);
        let (mut sxy, mut sxx) = ([0.0; L], 0.0);
        for k in 0..n {
            let dk = k as f64 - kbar;
            for l in 0..L {
                sxy[l] += dk * (xs[l][k] - xbar[l]);
            }
            sxx += dk * dk;
        }
        let slope: [f64; L] = std::array::from_fn(|l| sxy[l] / sxx);
        let mut wsum = 0.0;
        for &w in self.hann {
            wsum += w;
        }
        let windowed =
            |k: usize, l: usize| self.hann[k] * (xs[l][k] - xbar[l] - slope[l] * (k as f64 - kbar));
        for p in 0..n / 2 {
            for l in 0..L {
                self.zr[p][l] = windowed(2 * p, l);
                self.zi[p][l] = windowed(2 * p + 1, l);
            }
        }
        if n % 2 == 1 {
            for l in 0..L {
                self.zr[n / 2][l] = windowed(n - 1, l);
            }
        }
        real_fft_lanes(self.zr, self.zi, self.xr, self.xi);
        // as flat rows: contiguous vectors (nested row and lane loops compile to gathers)
        let (xr, xi) = (self.xr.as_flattened(), self.xi.as_flattened());
        for ((p, r), i) in self.pow.as_flattened_mut().iter_mut().zip(xr).zip(xi) {
            *p = r * r + i * i;
        }
        // the first largest bin of each lane, in [first, len/2 − 1)
        let (mut best, mut bi) = ([-1.0; L], [self.first; L]);
        let end = self.pow.len() - 1;
        for (j, p) in self.pow.iter().enumerate().take(end).skip(self.first) {
            for l in 0..L {
                if p[l] > best[l] {
                    best[l] = p[l];
                    bi[l] = j;
                }
            }
        }
        (bi, wsum)
    }
}

/// The metrics of one run.
#[derive(Clone, Debug, PartialEq)]
pub struct Metrics {
    /// Samples N (scheduled).
    pub samples: u64,
    /// Samples actually simulated (N, or fewer for a run that diverged).
    pub samples_simulated: u64,
    /// Samples in the steady-state window that were simulated (0: no steady window).
    pub steady_samples: u64,
    /// E = T_s·Σ|u_sm| \[V·s\].
    pub energy: f64,
    /// T_s·Σ|u| of the total input u = u_sm + u_gr \[V·s\].
    pub energy_total: f64,
    /// Share of the simulated samples with u_sm ≠ 0 \[-\] (NaN without any sample).
    pub on_fraction: f64,
    /// Number of k with u_sm\[k\] ≠ u_sm[k−1].
    pub commutations: u64,
    /// Settling time \[s\], `None` if the last sample is outside the band or the run
    /// diverged.
    pub settling_time: Option<f64>,
    /// Steady-state RMS of x − x_r \[m\] (`None`: diverged, or no finite value).
    pub ss_rms: Option<f64>,
    /// Steady-state max of |x − x_r| \[m\] (`None`: diverged, or no finite value).
    pub ss_max: Option<f64>,
    /// Steady-state RMS of the measured error x_meas − x_r \[m\] (`None` as `ss_rms`).
    pub ss_rms_measured: Option<f64>,
    /// Steady-state max of |x_meas − x_r| \[m\] (`None` as `ss_max`).
    pub ss_max_measured: Option<f64>,
    /// x − x_r at the last sample \[m\] (`None`: diverged).
    pub final_error: Option<f64>,
    /// Time t = k·T_s \[s\] of the first sample whose true state is not finite; `None` for a
    /// run that stayed finite. The run stops there.
    pub diverged_at: Option<f64>,
    /// Dominant steady-state frequency of x \[rad/s\] (`None`: window too short).
    pub chatter_freq: Option<f64>,
    /// Its amplitude \[m\].
    pub chatter_amp: Option<f64>,
    /// The peak sits at the lower edge of the search band (no chattering line).
    pub chatter_at_edge: bool,
    /// Number of σ_M updates (detected extrema).
    pub sigma_m_updates: u64,
    /// Number of rejected (non-finite) samples.
    pub invalid_samples: u64,
    /// Position range \[m\] and max speed \[m/s\] over the run (for the disturbance bound).
    pub x_min: f64,
    /// See `x_min`.
    pub x_max: f64,
    /// See `x_min`.
    pub speed_max: f64,
    /// Largest |u| applied \[V\].
    pub u_max: f64,
    /// E(t) after each stored sample, at most [`ENERGY_SERIES_MAX`] points, starting with
    /// (0, 0).
    pub energy_series: EnergySeries,
}

/// E(t) at the samples a run stored: E after every `stride`-th sample and after the last,
/// starting with E(0) = 0. Only the energies are kept (half the memory of (t, E) pairs, which
/// the batched engine writes for every lane and sample); [`EnergySeries::point`] gives the
/// time of each, computed as the run computed it.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct EnergySeries {
    ts: f64,
    stride: u64,
    n: u64,
    values: Vec<f64>,
}

impl EnergySeries {
    fn new(ts: f64, stride: u64, n: u64) -> Self {
        let mut values = Vec::with_capacity((n / stride + 2) as usize);
        values.push(0.0);
        Self {
            ts,
            stride,
            n,
            values,
        }
    }

    /// Points stored.
    pub fn len(&self) -> usize {
        self.values.len()
    }

    /// No point stored (a series dropped to save memory).
    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }

    /// The time of point j \[s\]: after sample min(j·stride, N).
    #[inline]
    fn time(&self, j: usize) -> f64 {
        if j == 0 {
            0.0
        } else {
            (j as u64 * self.stride).min(self.n) as f64 * self.ts
        }
    }

    /// Point j: (t \[s\], E \[V·s\]).
    pub fn point(&self, j: usize) -> (f64, f64) {
        (self.time(j), self.values[j])
    }

    /// Every point, in order.
    pub fn points(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        (0..self.len()).map(|j| self.point(j))
    }

    #[inline(always)]
    fn push(&mut self, energy: f64) {
        self.values.push(energy);
    }
}

impl Metrics {
    /// `true` when the state went non-finite during the run (see `diverged_at`).
    pub fn diverged(&self) -> bool {
        self.diverged_at.is_some()
    }

    /// What decides which metrics exist ([`crate::Exists`]).
    pub fn facts(&self) -> crate::Facts {
        crate::Facts {
            diverged: self.diverged(),
            steady_samples: self.steady_samples,
        }
    }

    /// E(t) by linear interpolation of the stored series (exact between stored samples, as
    /// E is piecewise linear in t).
    pub fn energy_at(&self, t: f64) -> f64 {
        let s = &self.energy_series;
        // the first point after t (the times increase with j)
        let (mut lo, mut hi) = (0, s.len());
        while lo < hi {
            let mid = lo + (hi - lo) / 2;
            if s.time(mid) <= t {
                lo = mid + 1;
            } else {
                hi = mid;
            }
        }
        let i = lo;
        if i == 0 {
            return 0.0;
        }
        if i >= s.len() {
            return s.values[s.len() - 1];
        }
        let ((t0, e0), (t1, e1)) = (s.point(i - 1), s.point(i));
        e0 + (e1 - e0) * (t - t0) / (t1 - t0)
    }
}

/// 2⁻¹⁰⁰⁰: the scale of the overflow-safe steady-state sums of squares.
const SS_SCALE: f64 = 9.332636185032189e-302;

/// max(a, b) that propagates NaN (`f64::max` ignores it).
#[inline(always)]
fn nan_max(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() {
        f64::NAN
    } else {
        a.max(b)
    }
}

/// Streaming accumulator of [`Metrics`]: one run, the one-lane instance of
/// [`LaneAccumulator`] (so a run computes alone exactly what it computes in a batch).
#[derive(Clone, Debug)]
pub struct Accumulator(LaneAccumulator<1>);

impl Accumulator {
    /// For a run of `n` samples at `rate`, reference x_r, absolute settling band \[m\] and
    /// steady-state start t_ss \[s\] and lowest chattering frequency searched \[Hz\].
    pub fn new(
        n: u64,
        rate: f64,
        reference: f64,
        band: f64,
        steady_from: f64,
        chatter_min_freq: f64,
    ) -> Self {
        Self(LaneAccumulator::new(
            n,
            rate,
            reference,
            band,
            steady_from,
            chatter_min_freq,
        ))
    }

    /// E after sample k \[V·s\] = T_s·Σ_{j≤k}|u_sm\[j\]|.
    #[inline(always)]
    pub fn energy(&self) -> f64 {
        self.0.energy(0)
    }

    /// Marks the run as diverged at sample k (its true state is not finite) unless an
    /// earlier sample already did. The engine calls this and stops; [`Accumulator::push`]
    /// does it itself for a non-finite x or ẋ.
    pub fn diverge(&mut self, k: u64) {
        self.0.diverge(0, k);
    }

    /// The first sample marked as diverged, if any.
    pub fn diverged(&self) -> Option<u64> {
        self.0.diverged[0]
    }

    /// Adds sample k: true x and ẋ, measured x, the controller output and the total input.
    /// A non-finite x or ẋ marks the run as diverged; a NaN error counts as outside the band.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub fn push(
        &mut self,
        k: u64,
        x: f64,
        xdot: f64,
        x_meas: f64,
        u_sm: f64,
        u: f64,
        updated: bool,
        valid: bool,
    ) {
        self.0.push(
            k,
            &Inputs {
                x: [x],
                xdot: [xdot],
                x_meas: [x_meas],
                u_sm: [u_sm],
                u: [u],
                updated: [updated],
                valid: [valid],
                live: [true],
            },
        );
    }

    /// The finished metrics.
    pub fn finish(self, rate: f64) -> Metrics {
        let [m] = self.0.finish(rate);
        m
    }
}

/// One sample of L runs for [`LaneAccumulator::push`]: lane i's true x and ẋ, measured x,
/// controller output, total input, σ_M update and validity flags, and whether lane i is
/// running (a lane that stopped is left unchanged).
#[derive(Clone, Copy, Debug)]
pub struct Inputs<const L: usize> {
    /// True position x \[m\].
    pub x: [f64; L],
    /// True velocity ẋ \[m/s\].
    pub xdot: [f64; L],
    /// Measured position \[m\].
    pub x_meas: [f64; L],
    /// SM control u_sm \[V\].
    pub u_sm: [f64; L],
    /// Total input u \[V\].
    pub u: [f64; L],
    /// σ_M updated.
    pub updated: [bool; L],
    /// The sample was valid.
    pub valid: [bool; L],
    /// The lane is running.
    pub live: [bool; L],
}

/// Lane i's `new` where lane i is live, `old` elsewhere.
#[allow(clippy::needless_range_loop)]
#[inline(always)]
fn keep<const L: usize>(live: &[bool; L], old: &mut [f64; L], new: [f64; L]) {
    for i in 0..L {
        old[i] = if live[i] { new[i] } else { old[i] };
    }
}

/// `field[i] = f(i, field[i])` on the live lanes: every lane computed, the stopped ones
/// left as they were (no branch per lane).
#[inline(always)]
fn update<const L: usize>(live: &[bool; L], field: &mut [f64; L], f: impl Fn(usize, f64) -> f64) {
    let new = std::array::from_fn(|i| f(i, field[i]));
    keep(live, field, new);
}

/// Streaming accumulator of [`Metrics`] for L runs of one scenario side by side (structure
/// of arrays): each lane computes, operation for operation, what a single run's
/// [`Accumulator`] computes, with no branch on the data (the batched engine's hot loop).
#[derive(Clone, Debug)]
pub struct LaneAccumulator<const L: usize> {
    ts: f64,
    n: u64,
    reference: f64,
    band: f64,
    k_ss: u64,
    k_chatter: u64,
    chatter_min_freq: f64,
    stride: u64,
    until_store: u64,
    simulated: [u64; L],
    sum_abs_u_sm: [f64; L],
    sum_abs_u: [f64; L],
    on: [u64; L],
    commutations: [u64; L],
    last_u_sm: [f64; L],
    /// The last sample outside the band, `u64::MAX` for none.
    last_out: [u64; L],
    ss_n: [u64; L],
    ss_sq: [f64; L],
    ss_sq_small: [f64; L],
    ss_max: [f64; L],
    ss_sq_m: [f64; L],
    ss_sq_m_small: [f64; L],
    ss_max_m: [f64; L],
    diverged: [Option<u64>; L],
    final_error: [f64; L],
    chatter: [Vec<f64>; L],
    updates: [u64; L],
    invalid: [u64; L],
    x_min: [f64; L],
    x_max: [f64; L],
    speed_max: [f64; L],
    u_max: [f64; L],
    series: [EnergySeries; L],
}

impl<const L: usize> LaneAccumulator<L> {
    /// L runs as [`Accumulator::new`] sets up one.
    pub fn new(
        n: u64,
        rate: f64,
        reference: f64,
        band: f64,
        steady_from: f64,
        chatter_min_freq: f64,
    ) -> Self {
        let ts = 1.0 / rate;
        let k_ss = crate::summary::steady_start(steady_from, rate);
        let k_chatter = k_ss.max(n.saturating_sub(CHATTER_WINDOW_MAX as u64));
        let stride = n.div_ceil(ENERGY_SERIES_MAX as u64).max(1);
        Self {
            ts,
            n,
            reference,
            band,
            k_ss,
            k_chatter,
            chatter_min_freq,
            stride,
            until_store: stride,
            simulated: [0; L],
            sum_abs_u_sm: [0.0; L],
            sum_abs_u: [0.0; L],
            on: [0; L],
            commutations: [0; L],
            last_u_sm: [0.0; L],
            last_out: [u64::MAX; L],
            ss_n: [0; L],
            ss_sq: [0.0; L],
            ss_sq_small: [0.0; L],
            ss_max: [0.0; L],
            ss_sq_m: [0.0; L],
            ss_sq_m_small: [0.0; L],
            ss_max_m: [0.0; L],
            diverged: [None; L],
            final_error: [0.0; L],
            chatter: std::array::from_fn(|_| {
                Vec::with_capacity(n.saturating_sub(k_chatter) as usize)
            }),
            updates: [0; L],
            invalid: [0; L],
            x_min: [f64::INFINITY; L],
            x_max: [f64::NEG_INFINITY; L],
            speed_max: [0.0; L],
            u_max: [0.0; L],
            series: std::array::from_fn(|_| EnergySeries::new(ts, stride, n)),
        }
    }

    /// Lane i's E after its last sample \[V·s\].
    #[inline(always)]
    pub fn energy(&self, i: usize) -> f64 {
        self.ts * self.sum_abs_u_sm[i]
    }

    /// Marks lane i as diverged at sample k unless an earlier sample already did.
    pub fn diverge(&mut self, i: usize, k: u64) {
        if self.diverged[i].is_none_or(|d| k < d) {
            self.diverged[i] = Some(k);
        }
    }

    /// Adds sample k of every live lane (see [`Accumulator::push`]).
    // lane loops: one index into several arrays, which the compiler turns into vector code
    #[allow(clippy::needless_range_loop)]
    #[inline(always)]
    pub fn push(&mut self, k: u64, s: &Inputs<L>) {
        let live = &s.live;
        let lv = |i: usize| live[i] as u64;
        for i in 0..L {
            self.simulated[i] += lv(i);
            self.on[i] += lv(i) & (s.u_sm[i] != 0.0) as u64;
            // counted without a branch: a switching relay flips this test with the noise
            self.commutations[i] += lv(i) & ((k > 0) & (s.u_sm[i] != self.last_u_sm[i])) as u64;
            self.updates[i] += lv(i) & s.updated[i] as u64;
            self.invalid[i] += lv(i) & (!s.valid[i]) as u64;
        }
        update(live, &mut self.sum_abs_u_sm, |i, a| a + s.u_sm[i].abs());
        update(live, &mut self.sum_abs_u, |i, a| a + s.u[i].abs());
        keep(live, &mut self.last_u_sm, s.u_sm);
        for i in 0..L {
            if live[i] && !(s.x[i].is_finite() && s.xdot[i].is_finite()) {
                self.diverge(i, k);
            }
        }
        let mut e = [0.0; L];
        for i in 0..L {
            e[i] = s.x[i] - self.reference;
            // a NaN error is outside the band (`e.abs() > band` would call it inside)
            let out = live[i] & (e[i].is_nan() | (e[i].abs() > self.band));
            self.last_out[i] = if out { k } else { self.last_out[i] };
        }
        if k >= self.k_ss {
            let mut em = [0.0; L];
            for i in 0..L {
                em[i] = s.x_meas[i] - self.reference;
                self.ss_n[i] += lv(i);
            }
            update(live, &mut self.ss_sq, |i, a| a + e[i] * e[i]);
            // the same sum scaled by 2⁻¹⁰⁰⁰ (exact: a power of two), used when the plain one
            // overflows (errors above ~1e154 m)
            update(live, &mut self.ss_sq_small, |i, a| {
                a + (e[i] * SS_SCALE) * (e[i] * SS_SCALE)
            });
            update(live, &mut self.ss_max, |i, a| nan_max(a, e[i].abs()));
            update(live, &mut self.ss_sq_m, |i, a| a + em[i] * em[i]);
            update(live, &mut self.ss_sq_m_small, |i, a| {
                a + (em[i] * SS_SCALE) * (em[i] * SS_SCALE)
            });
            update(live, &mut self.ss_max_m, |i, a| nan_max(a, em[i].abs()));
        }
        if k >= self.k_chatter {
            for i in 0..L {
                if live[i] {
                    self.chatter[i].push(s.x[i]);
                }
            }
        }
        keep(live, &mut self.final_error, e);
        update(live, &mut self.x_min, |i, a| a.min(s.x[i]));
        update(live, &mut self.x_max, |i, a| a.max(s.x[i]));
        update(live, &mut self.speed_max, |i, a| a.max(s.xdot[i].abs()));
        update(live, &mut self.u_max, |i, a| a.max(s.u[i].abs()));
        // every live lane has pushed every sample so far: one countdown serves them all
        self.until_store -= 1;
        if self.until_store == 0 || k + 1 == self.n {
            self.until_store = self.stride;
            for i in 0..L {
                if live[i] {
                    let energy = self.energy(i);
                    self.series[i].push(energy);
                }
            }
        }
    }

    /// The finished metrics of every lane.
    pub fn finish(self, rate: f64) -> [Metrics; L] {
        let mut chatter = self.chatter;
        let mut series = self.series;
        // the chattering spectra of all lanes at once; a lane that diverged has none, and one
        // whose window has another length (a lane that never ran) is analysed alone
        let full = (0..L)
            .filter(|&i| self.diverged[i].is_none())
            .max_by_key(|&i| chatter[i].len());
        let peaks = full.map(|r| {
            let xs: [&[f64]; L] = std::array::from_fn(|i| {
                let same = self.diverged[i].is_none() && chatter[i].len() == chatter[r].len();
                if same {
                    &chatter[i][..]
                } else {
                    &chatter[r][..]
                }
            });
            let mut peaks = spectral_peaks(xs, rate, self.chatter_min_freq);
            for (i, p) in peaks.iter_mut().enumerate() {
                if self.diverged[i].is_none() && chatter[i].len() != chatter[r].len() {
                    *p = spectral_peak(&chatter[i], rate, self.chatter_min_freq);
                }
            }
            peaks
        });
        std::array::from_fn(|i| {
            let diverged = self.diverged[i].is_some();
            let facts = crate::Facts {
                diverged,
                steady_samples: self.ss_n[i],
            };
            // each value through its metric's existence rule in the registry
            let gate =
                |name: &str, v: Option<f64>| crate::MetricDef::rule(name).check(facts, v).ok();
            let settling_time = match self.last_out[i] {
                u64::MAX => Some(0.0),
                k if k + 1 < self.n => Some((k + 1) as f64 * self.ts),
                _ => None,
            };
            let ss = self.ss_n[i] as f64;
            let rms = |sq: f64, small: f64| {
                if sq.is_finite() {
                    Some((sq / ss).sqrt())
                } else {
                    Some((small / ss).sqrt() / SS_SCALE)
                }
            };
            chatter[i] = Vec::new();
            let peak = if diverged {
                None
            } else {
                peaks
                    .and_then(|p| p[i])
                    .filter(|p| p.omega.is_finite() && p.amplitude.is_finite())
            };
            let chatter_freq = gate("chatter_freq", peak.map(|p| p.omega));
            let chatter_amp = gate("chatter_amp", peak.map(|p| p.amplitude));
            Metrics {
                samples: self.n,
                samples_simulated: self.simulated[i],
                steady_samples: self.ss_n[i],
                energy: self.ts * self.sum_abs_u_sm[i],
                energy_total: self.ts * self.sum_abs_u[i],
                on_fraction: self.on[i] as f64 / self.simulated[i] as f64,
                commutations: self.commutations[i],
                settling_time: gate("settling_time", settling_time),
                ss_rms: gate("ss_rms", rms(self.ss_sq[i], self.ss_sq_small[i])),
                ss_max: gate("ss_max", Some(self.ss_max[i])),
                ss_rms_measured: gate(
                    "ss_rms_measured",
                    rms(self.ss_sq_m[i], self.ss_sq_m_small[i]),
                ),
                ss_max_measured: gate("ss_max_measured", Some(self.ss_max_m[i])),
                final_error: gate("final_error", Some(self.final_error[i])),
                diverged_at: self.diverged[i].map(|k| k as f64 * self.ts),
                chatter_freq,
                chatter_amp,
                chatter_at_edge: chatter_amp.is_some() && peak.is_some_and(|p| p.at_edge),
                sigma_m_updates: self.updates[i],
                invalid_samples: self.invalid[i],
                x_min: self.x_min[i],
                x_max: self.x_max[i],
                speed_max: self.speed_max[i],
                u_max: self.u_max[i],
                energy_series: std::mem::take(&mut series[i]),
            }
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_peaks_of_many_signals_are_each_signals_peak() {
        let signal = |i: usize, n: usize| -> Vec<f64> {
            (0..n)
                .map(|k| {
                    let t = k as f64 / 1e4;
                    1e-5 * (2.0 * std::f64::consts::PI * (300.0 + 40.0 * i as f64) * t).sin()
                        + 1e-6 * ((k * (i + 3)) % 17) as f64
                        + 2e-4 * t
                })
                .collect()
        };
        // (40 000: lanes too long to batch, analysed one at a time)
        for n in [5001, 4000, 16, 15, 40_000] {
            let xs: Vec<Vec<f64>> = (0..6).map(|i| signal(i, n)).collect();
            let many = spectral_peaks::<6>(std::array::from_fn(|i| &xs[i][..]), 1e4, 50.0);
            for (i, x) in xs.iter().enumerate() {
                assert_eq!(
                    format!("{:?}", many[i]),
                    format!("{:?}", spectral_peak(x, 1e4, 50.0)),
                    "n {n} lane {i}"
                );
            }
        }
        // signals of different lengths: each analysed alone
        let (a, b) = (signal(1, 3000), signal(2, 2500));
        let two = spectral_peaks::<2>([&a, &b], 1e4, 50.0);
        assert_eq!(
            two,
            [spectral_peak(&a, 1e4, 50.0), spectral_peak(&b, 1e4, 50.0)]
        );
        assert!(two[0].is_some() && two[1].is_some());
        // a search band beyond every bin: none, not an overflow
        assert_eq!(spectral_peak(&a, 1e4, 1e300), None);
    }

    #[test]
    fn spectral_peak_of_a_sinusoid_on_a_ramp() {
        // 520.2 rad/s, 3.1 µm on a drifting line, 0.4 s at 10 kHz: off-bin on purpose
        let rate = 10_000.0;
        let xs: Vec<f64> = (0..4000)
            .map(|k| {
                let t = k as f64 / rate;
                0.015 + 1e-4 * t + 3.1e-6 * (520.2 * t + 0.3).sin()
            })
            .collect();
        let p = spectral_peak(&xs, rate, 10.0).unwrap();
        // resolution: one zero-padded bin is 2π·10⁴/8192 = 7.7 rad/s; interpolation gets
        // well inside it. Amplitude: Hann scalloping after ×2 padding + interpolation < 1 %.
        assert!((p.omega - 520.2).abs() < 1.0, "omega {}", p.omega);
        assert!(
            (p.amplitude / 3.1e-6 - 1.0).abs() < 0.01,
            "amp {}",
            p.amplitude
        );
        assert!(spectral_peak(&xs[..10], rate, 10.0).is_none());
        // a search band above the line finds something else, never a negative frequency
        let q = spectral_peak(&xs, rate, 200.0).unwrap();
        assert!(q.omega >= 2.0 * std::f64::consts::PI * 200.0 - 4.0);
        assert!(spectral_peak(&xs, rate, 6000.0).is_none());
    }

    #[test]
    fn accumulator_counts() {
        // 10 samples at 10 Hz, reference 1, band 0.1, steady from 0.5 s
        let mut a = Accumulator::new(10, 10.0, 1.0, 0.1, 0.5, 1.0);
        let xs = [0.0, 0.5, 0.95, 1.2, 1.05, 1.0, 0.98, 1.01, 1.0, 1.0];
        let us = [1.0, 1.0, 0.0, -1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0];
        for k in 0..10 {
            a.push(
                k as u64,
                xs[k],
                0.0,
                xs[k] + 0.01,
                us[k],
                us[k] + 2.0,
                k == 3,
                k != 9,
            );
        }
        let m = a.finish(10.0);
        assert!((m.energy - 0.1 * 4.0).abs() < 1e-15);
        assert!(
            (m.energy_total - 0.1 * (3.0 + 3.0 + 2.0 + 1.0 + 2.0 + 2.0 + 3.0 + 2.0 + 2.0 + 2.0))
                .abs()
                < 1e-12
        );
        assert_eq!(m.on_fraction, 0.4);
        assert_eq!(m.commutations, 5);
        assert_eq!(m.settling_time, Some(0.4)); // last outside: k = 3
        let ss: [f64; 5] = [0.0, 0.02, 0.01, 0.0, 0.0];
        let rms = (ss.iter().map(|e| e * e).sum::<f64>() / 5.0).sqrt();
        assert!((m.ss_rms.unwrap() - rms).abs() < 1e-15);
        assert!((m.ss_max.unwrap() - 0.02).abs() < 1e-15);
        assert_eq!((m.sigma_m_updates, m.invalid_samples), (1, 1));
        assert_eq!(m.final_error, Some(0.0));
        assert_eq!(m.energy_series.len(), 11);
        assert!((m.energy_at(0.15) - 0.15).abs() < 1e-12); // halfway between 0.1 and 0.2
        assert!((m.energy_at(0.25) - 0.2).abs() < 1e-12); // u_sm = 0 over the third period
        assert!((m.energy_at(5.0) - m.energy).abs() < 1e-15);
    }

    #[test]
    fn a_nan_position_is_outside_the_band_and_marks_the_run_diverged() {
        // before the fix a NaN error counted as inside the band (settled) and f64::max
        // dropped it from ss_max (0 m)
        let mut a = Accumulator::new(4, 10.0, 1.0, 0.1, 0.0, 1.0);
        a.push(0, 1.0, 0.0, 1.0, 0.0, 0.0, false, true);
        a.push(1, 1.0, 0.0, 1.0, 0.0, 0.0, false, true);
        a.push(2, f64::NAN, 0.0, f64::NAN, 0.0, 0.0, false, false);
        a.push(3, 1.0, f64::INFINITY, 1.0, 0.0, 0.0, false, true);
        assert_eq!(a.diverged(), Some(2));
        let m = a.finish(10.0);
        assert_eq!(m.diverged_at, Some(0.2));
        assert!(m.diverged());
        assert_eq!(m.settling_time, None);
        assert_eq!((m.ss_rms, m.ss_max, m.final_error), (None, None, None));
        assert_eq!((m.ss_rms_measured, m.ss_max_measured), (None, None));
        assert_eq!((m.chatter_freq, m.chatter_amp), (None, None));
        // without the divergence mark, a NaN sample still leaves the band
        let mut a = Accumulator::new(3, 10.0, 1.0, 0.1, 0.0, 1.0);
        a.push(0, 1.0, 0.0, 1.0, 0.0, 0.0, false, true);
        a.push(1, 1.0, 0.0, f64::NAN, 0.0, 0.0, false, true);
        a.push(2, 1.0, 0.0, 1.0, 0.0, 0.0, false, true);
        let m = a.finish(10.0);
        assert_eq!(m.diverged_at, None);
        assert_eq!(m.settling_time, Some(0.0));
        // the measured error was NaN once: its max is undefined, not the max of the rest
        assert_eq!(m.ss_max_measured, None);
        assert_eq!(m.ss_max, Some(0.0));
    }

    #[test]
    fn an_empty_steady_window_gives_null_not_zero() {
        // 10 samples at 10 Hz, steady from 0.95 s: ⌈9.5⌉ = 10 = N, no sample in the window.
        // Before the fix ss_rms = ss_max = 0 (a perfect, plausible number).
        let mut a = Accumulator::new(10, 10.0, 1.0, 0.1, 0.95, 1.0);
        for k in 0..10 {
            a.push(k, 0.5, 0.0, 0.5, 1.0, 1.0, false, true);
        }
        let m = a.finish(10.0);
        assert_eq!(m.steady_samples, 0);
        assert_eq!((m.ss_rms, m.ss_max), (None, None));
        assert_eq!((m.ss_rms_measured, m.ss_max_measured), (None, None));
        assert_eq!((m.chatter_freq, m.chatter_amp), (None, None));
        // the run did not diverge: its last error exists
        assert_eq!(m.final_error, Some(-0.5));
    }

    #[test]
    fn a_diverged_run_shares_over_the_samples_it_simulated() {
        // 10 000 scheduled, 47 simulated, u_sm on at 43 of them: 43/47, not 43/10 000
        let mut a = Accumulator::new(10_000, 10_000.0, 1.0, 0.1, 0.5, 10.0);
        for k in 0..47 {
            let u = if k < 43 { 1.0 } else { 0.0 };
            a.push(k, 0.0, 0.0, 0.0, u, u, false, true);
        }
        a.diverge(47);
        let m = a.finish(10_000.0);
        assert_eq!((m.samples, m.samples_simulated), (10_000, 47));
        assert_eq!(m.on_fraction, 43.0 / 47.0);
        assert_eq!(m.diverged_at, Some(47.0 / 10_000.0));
    }

    #[test]
    fn nan_max_does_not_ignore_nan() {
        assert!(nan_max(1.0, f64::NAN).is_nan() && nan_max(f64::NAN, 1.0).is_nan());
        assert_eq!(nan_max(1.0, 2.0), 2.0);
        assert_eq!(SS_SCALE, 2f64.powi(-1000));
    }

    #[test]
    fn huge_steady_state_errors_give_a_finite_rms() {
        // |e| = 1e300: e² overflows; the scaled sum does not
        let mut a = Accumulator::new(4, 10.0, 1e300, 0.1, 0.0, 1.0);
        for k in 0..4 {
            let x = if k % 2 == 0 { 0.0 } else { 2e300 };
            a.push(k, x, 0.0, x, 0.0, 0.0, false, true);
        }
        let m = a.finish(10.0);
        let rms = m.ss_rms.unwrap();
        assert!((rms / 1e300 - 1.0).abs() < 1e-12, "{rms}");
        assert_eq!(m.ss_max, Some(1e300));
        assert_eq!(m.diverged_at, None);
        assert_eq!(m.settling_time, None);
        // ordinary errors: the plain sum, bit for bit
        let mut a = Accumulator::new(3, 10.0, 0.0, 0.1, 0.0, 1.0);
        for (k, x) in [0.1f64, -0.2, 0.3].into_iter().enumerate() {
            a.push(k as u64, x, 0.0, x, 0.0, 0.0, false, true);
        }
        let plain = ((0.1f64 * 0.1 + 0.2 * 0.2 + 0.3 * 0.3) / 3.0).sqrt();
        assert_eq!(a.finish(10.0).ss_rms, Some(plain));
    }

    #[test]
    fn never_settling_and_always_settled() {
        let mut a = Accumulator::new(3, 10.0, 1.0, 0.1, 0.0, 1.0);
        for k in 0..3 {
            a.push(k, 0.0, 0.0, 0.0, 0.0, 0.0, false, true);
        }
        assert_eq!(a.finish(10.0).settling_time, None);
        let mut a = Accumulator::new(3, 10.0, 1.0, 0.1, 0.0, 1.0);
        for k in 0..3 {
            a.push(k, 1.0, 0.0, 1.0, 0.0, 0.0, false, true);
        }
        assert_eq!(a.finish(10.0).settling_time, Some(0.0));
    }
}
