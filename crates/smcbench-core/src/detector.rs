//! Extremum detectors for σ_M, the last extreme value of σ (docs/model.md §7, docs/theory.md §1).
//!
//! σ_M = σ\[0\] at the first sample (from rest σ(0) is already an extremum); afterwards σ_M is
//! overwritten at every detected extremum and held in between.
//!
//! - [`DetectorKind::Sample`]: keep the last non-zero difference `ds_prev`; when
//!   (σ\[k\] − σ[k−1])·ds_prev < 0, σ_M ← σ[k−1].
//! - [`DetectorKind::Hysteresis`]: the running peak (maximum while rising, minimum while falling)
//!   since the last extremum is confirmed as σ_M once σ has retreated from it by more than ε.
//!   With ε = 0 it detects exactly what `Sample` detects.
//! - [`DetectorKind::Stall`]: `Sample`, plus a stall rule (docs/theory.md §1: a stall is an
//!   extremum, σ̇ = 0). When no extremum was detected and σ stayed within ±`band` of an anchor
//!   for `window` samples, the current σ is taken as the extremum. This ends the creep that
//!   friction causes when it stops the coasting motion inside the zero band.
//! - [`DetectorKind::Adaptive`]: `Hysteresis` with ε = `gain`·ŝ, ŝ an online estimate of the
//!   σ noise (ŝ² = EWMA of (σ\[k\] − σ[k−1])²/2 over about 64 samples, a running mean over the
//!   first ones, no confirmation before 16 differences), plus the stall rule.
//!   Extrema are confirmed only once σ retreats beyond the noise, so noise alone does not
//!   overwrite σ_M.
//!
//! The detector is fed finite σ only (the controllers reject non-finite samples before), so its
//! state is always finite.

use crate::error::{check, Param, ParamError};
use crate::lanes::{Lanes, Pack};
use crate::real::{cast, Real};

/// Which extremum detector, with its parameters.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum DetectorKind<F = f64> {
    /// Sign change of the sample difference (default).
    #[default]
    Sample,
    /// Peak confirmed after a retreat of more than `epsilon` (same unit as σ, \[m\]).
    Hysteresis {
        /// Retreat threshold ε ≥ 0.
        epsilon: F,
    },
    /// `Sample` plus the stall rule.
    Stall {
        /// Samples without an extremum and without leaving ±band, ≥ 1.
        window: u32,
        /// Band \[m\] ≥ 0 that σ must leave to count as moving.
        band: F,
    },
    /// Noise-scaled hysteresis plus the stall rule.
    Adaptive {
        /// ε = gain·ŝ, gain ≥ 0 \[-\].
        gain: F,
        /// Stall window \[samples\] ≥ 1.
        window: u32,
        /// Stall band \[m\] ≥ 0.
        band: F,
    },
}

impl<F: Real> DetectorKind<F> {
    /// The same detector in another float type (each parameter rounded once; validate the
    /// result, as [`Detector::new`] does).
    pub fn cast<G: Real>(self) -> DetectorKind<G> {
        match self {
            Self::Sample => DetectorKind::Sample,
            Self::Hysteresis { epsilon } => DetectorKind::Hysteresis {
                epsilon: cast(epsilon),
            },
            Self::Stall { window, band } => DetectorKind::Stall {
                window,
                band: cast(band),
            },
            Self::Adaptive { gain, window, band } => DetectorKind::Adaptive {
                gain: cast(gain),
                window,
                band: cast(band),
            },
        }
    }

    /// The same detector for L runs side by side (every parameter in every lane).
    pub fn lanes<const L: usize>(self) -> DetectorKind<Pack<F, L>> {
        let p = |x: F| Pack::splat(x);
        match self {
            Self::Sample => DetectorKind::Sample,
            Self::Hysteresis { epsilon } => DetectorKind::Hysteresis {
                epsilon: p(epsilon),
            },
            Self::Stall { window, band } => DetectorKind::Stall {
                window,
                band: p(band),
            },
            Self::Adaptive { gain, window, band } => DetectorKind::Adaptive {
                gain: p(gain),
                window,
                band: p(band),
            },
        }
    }

    /// Validates the parameters (ε finite and ≥ 0).
    pub fn validate(self) -> Result<Self, ParamError> {
        let window = |w: u32| {
            if w == 0 {
                Err(ParamError::new(
                    Param::StallTime,
                    0.0,
                    "at least one sample period",
                ))
            } else {
                Ok(())
            }
        };
        match self {
            Self::Sample => {}
            Self::Hysteresis { epsilon } => {
                check(Param::Hysteresis, epsilon, "[0, inf)", |v| v >= F::ZERO)?;
            }
            Self::Stall { window: w, band } => {
                window(w)?;
                check(Param::StallBand, band, "[0, inf)", |v| v >= F::ZERO)?;
            }
            Self::Adaptive {
                gain,
                window: w,
                band,
            } => {
                check(Param::NoiseGain, gain, "[0, inf)", |v| v >= F::ZERO)?;
                window(w)?;
                check(Param::StallBand, band, "[0, inf)", |v| v >= F::ZERO)?;
            }
        }
        Ok(self)
    }
}

/// What the detector reports after one sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Detection<F: Lanes = f64> {
    /// σ_M after this sample.
    pub sigma_m: F,
    /// `true` when an extremum was detected at this sample (not at initialization).
    pub updated: F::Mask,
}

/// The running detector.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Detector<F: Lanes = f64> {
    kind: DetectorKind<F>,
    started: F::Mask,
    sigma_m: F,
    prev: F,
    /// Sample: last non-zero difference. Hysteresis: direction +1 rising, −1 falling, 0 unknown.
    trend: F,
    /// Hysteresis: running peak since the last extremum.
    peak: F,
    /// Stall rule: anchor value and samples spent within ±band of it.
    anchor: F,
    still: F::Count,
    /// Adaptive: EWMA of Δσ²/2 and the number of differences seen.
    noise_var: F,
    diffs: F::Count,
}

/// Differences the adaptive detector sees before it confirms an extremum.
const NOISE_WARMUP: u32 = 16;

/// EWMA weight of the noise estimate (time constant ≈ 64 samples).
const NOISE_ALPHA: f64 = 1.0 / 64.0;

impl<F: Real> Detector<F> {
    /// A detector of `kind`, validated.
    pub fn new(kind: DetectorKind<F>) -> Result<Self, ParamError> {
        Ok(Self::fresh(kind.validate()?))
    }

    /// The detector's kind.
    pub fn kind(&self) -> DetectorKind<F> {
        self.kind
    }

    /// The current σ_M (0 before the first sample).
    pub fn sigma_m(&self) -> F {
        self.sigma_m
    }

    /// Feeds σ\[k\] (finite) and returns σ_M and whether it was updated at this sample.
    #[inline(always)]
    pub fn update(&mut self, sigma: F) -> Detection<F> {
        self.step(sigma, true)
    }

    /// The same detector for L runs side by side, each in this detector's state.
    pub fn lanes<const L: usize>(&self) -> Detector<Pack<F, L>> {
        let p = |x: F| Pack::splat(x);
        Detector {
            kind: self.kind.lanes(),
            started: Pack::<F, L>::mask(self.started),
            sigma_m: p(self.sigma_m),
            prev: p(self.prev),
            trend: p(self.trend),
            peak: p(self.peak),
            anchor: p(self.anchor),
            still: Pack::<F, L>::count(self.still),
            noise_var: p(self.noise_var),
            diffs: Pack::<F, L>::count(self.diffs),
        }
    }
}

impl<F: Lanes> Detector<F> {
    /// The state before the first sample.
    fn fresh(kind: DetectorKind<F>) -> Self {
        Self {
            kind,
            started: F::mask(false),
            sigma_m: F::ZERO,
            prev: F::ZERO,
            trend: F::ZERO,
            peak: F::ZERO,
            anchor: F::ZERO,
            still: F::count(0),
            noise_var: F::ZERO,
            diffs: F::count(0),
        }
    }

    /// Back to the state before the first sample.
    pub fn reset(&mut self) {
        *self = Self::fresh(self.kind);
    }
    /// Feeds σ\[k\] (finite where `active`) in the lanes where `active` holds; the other
    /// lanes keep their state. Returns σ_M and where it was updated at this sample.
    #[inline(always)]
    pub fn step(&mut self, sigma: F, active: F::Mask) -> Detection<F> {
        let first = active & !self.started;
        let on = active & self.started;
        let updated = match self.kind {
            DetectorKind::Sample => self.sample(sigma, on),
            DetectorKind::Hysteresis { epsilon } => self.hysteresis(sigma, epsilon, on),
            DetectorKind::Stall { window, band } => {
                let hit = self.sample(sigma, on);
                self.stall(sigma, hit, window, band, on)
            }
            DetectorKind::Adaptive { gain, window, band } => {
                let d = sigma - self.prev;
                // running mean while warming up, then the EWMA
                self.diffs = F::select_count(on, F::count_inc(self.diffs), self.diffs);
                let alpha = (F::ONE / F::of_count(self.diffs)).max(F::splat(Real::of(NOISE_ALPHA)));
                let v = self.noise_var + alpha * (F::splat(Real::of(0.5)) * d * d - self.noise_var);
                // keep the estimate finite even if a difference overflows
                self.noise_var = F::select(on & v.is_finite(), v, self.noise_var);
                // no confirmation before the estimate has seen NOISE_WARMUP differences
                let eps = F::select(
                    F::count_lt(self.diffs, NOISE_WARMUP),
                    F::INFINITY,
                    gain * self.noise_var.sqrt(),
                );
                let hit = self.hysteresis(sigma, eps, on);
                self.stall(sigma, hit, window, band, on)
            }
        };
        // the first sample: σ(0) is the first extremum, the start of every rule
        self.started = self.started | active;
        self.sigma_m = F::select(first, sigma, self.sigma_m);
        self.peak = F::select(first, sigma, self.peak);
        self.anchor = F::select(first, sigma, self.anchor);
        self.trend = F::select(first, F::ZERO, self.trend);
        self.prev = F::select(active, sigma, self.prev);
        Detection {
            sigma_m: self.sigma_m,
            updated,
        }
    }

    #[inline(always)]
    fn sample(&mut self, sigma: F, on: F::Mask) -> F::Mask {
        let ds = sigma - self.prev;
        let hit = on & (ds * self.trend).is_lt(F::ZERO);
        self.sigma_m = F::select(hit, self.prev, self.sigma_m);
        self.trend = F::select(on & ds.is_ne(F::ZERO), ds, self.trend);
        hit
    }

    /// The stall rule after the base detector (`hit`): σ within ±band of the anchor for
    /// `window` samples without an extremum is an extremum at the current σ.
    #[inline(always)]
    fn stall(&mut self, sigma: F, hit: F::Mask, window: u32, band: F, on: F::Mask) -> F::Mask {
        let moved = on & (hit | (sigma - self.anchor).abs().is_gt(band));
        let stays = on & !moved;
        let still = F::count_inc(self.still);
        let fire = stays & !F::count_lt(still, window);
        let restart = moved | fire;
        self.anchor = F::select(restart, sigma, self.anchor);
        self.still = F::select_count(
            restart,
            F::count(0),
            F::select_count(stays, still, self.still),
        );
        self.sigma_m = F::select(fire, sigma, self.sigma_m);
        // the base detector starts afresh from the stall point
        self.trend = F::select(fire, F::ZERO, self.trend);
        self.peak = F::select(fire, sigma, self.peak);
        hit | fire
    }

    #[inline(always)]
    fn hysteresis(&mut self, sigma: F, epsilon: F, on: F::Mask) -> F::Mask {
        // Direction not known yet: the start point is the last extremum; the first move
        // (by any amount) sets the direction, as the first non-zero difference does for
        // `Sample`.
        let unknown = on & self.trend.is_eq(F::ZERO);
        let known = on & !self.trend.is_eq(F::ZERO);
        let starts = unknown & sigma.is_ne(self.peak);
        let direction = F::select(sigma.is_gt(self.peak), F::ONE, -F::ONE);
        // Retreat measured against the running peak in the current direction.
        let advance = (sigma - self.peak) * self.trend;
        let advances = known & advance.is_gt(F::ZERO);
        let confirmed = known & !advance.is_gt(F::ZERO) & (-advance).is_gt(epsilon);
        self.sigma_m = F::select(confirmed, self.peak, self.sigma_m);
        self.trend = F::select(
            starts,
            direction,
            F::select(confirmed, -self.trend, self.trend),
        );
        self.peak = F::select(starts | advances | confirmed, sigma, self.peak);
        confirmed
    }
}

#[cfg(test)]
mod tests {
    use crate::{Detection, Detector, DetectorKind};
    use proptest::prelude::*;

    fn run(kind: DetectorKind, xs: impl IntoIterator<Item = f64>) -> ([f64; 64], usize, f64) {
        let mut d = Detector::new(kind).unwrap();
        let mut found = [0.0; 64];
        let mut n = 0;
        for x in xs {
            let r = d.update(x);
            if r.updated {
                if n < 64 {
                    found[n] = r.sigma_m;
                }
                n += 1;
            }
        }
        (found, n, d.sigma_m())
    }

    /// A sampled sine whose extrema fall exactly on samples: 40 samples per period, phase
    /// chosen so that k = 10, 30, 50, … are the peaks. Extremum values are ±A·sin(π/2) = ±A
    /// up to rounding of the sine (1 ulp).
    fn sine(k: usize) -> f64 {
        0.3 * (2.0 * core::f64::consts::PI * k as f64 / 40.0).sin()
    }

    #[test]
    fn sample_detector_finds_sine_extrema() {
        let (found, n, _) = run(DetectorKind::Sample, (0..=200).map(sine));
        // peaks at k = 10, 30, …, 190: ten extrema, each confirmed one sample later
        assert_eq!(n, 10);
        for (i, v) in found[..n].iter().enumerate() {
            let expected = if i % 2 == 0 { 0.3 } else { -0.3 };
            assert!((v - expected).abs() < 1e-15, "extremum {i}: {v}");
        }
    }

    #[test]
    fn hysteresis_finds_sine_extrema_and_ignores_small_wiggles() {
        // The sine plus a ±0.01 alternating ripple: `Sample` fires on every ripple, hysteresis
        // with ε = 0.05 (> ripple peak-to-peak 0.02 plus the sine change per sample 0.047)
        // finds only the true extrema (within the ripple).
        let noisy = |k: usize| sine(k) + if k % 2 == 0 { 0.01 } else { -0.01 };
        let (_, n_sample, _) = run(DetectorKind::Sample, (0..=200).map(noisy));
        assert!(n_sample > 50, "sample detector fired {n_sample} times");
        let (found, n, _) = run(
            DetectorKind::Hysteresis { epsilon: 0.05 },
            (0..=200).map(noisy),
        );
        // ten true extrema (k = 10, 30, …, 190), each confirmed within three samples
        assert_eq!(n, 10, "{:?}", &found[..n]);
        for (i, v) in found[..n].iter().enumerate() {
            let expected = if i % 2 == 0 { 0.3 } else { -0.3 };
            assert!((v - expected).abs() <= 0.01 + 1e-12, "extremum {i}: {v}");
        }
    }

    #[test]
    fn first_sample_initializes_without_update() {
        let mut d = Detector::new(DetectorKind::Sample).unwrap();
        assert_eq!(
            d.update(-0.015),
            Detection {
                sigma_m: -0.015,
                updated: false
            }
        );
        assert_eq!(d.sigma_m(), -0.015);
        d.reset();
        assert_eq!(d.sigma_m(), 0.0);
    }

    #[test]
    fn plateaus_do_not_reset_the_trend() {
        // rise, flat, fall: one extremum, at the plateau value
        let (found, n, _) = run(DetectorKind::Sample, [0.0, 1.0, 2.0, 2.0, 2.0, 1.0]);
        assert_eq!((n, found[0]), (1, 2.0));
    }

    #[test]
    fn negative_hysteresis_is_rejected() {
        let e = Detector::new(DetectorKind::Hysteresis { epsilon: -1.0 }).unwrap_err();
        assert_eq!(e.param, "hysteresis");
        let e = Detector::new(DetectorKind::Hysteresis { epsilon: f64::NAN }).unwrap_err();
        assert_eq!(e.param, "hysteresis");
    }

    #[test]
    fn stall_rule_takes_a_plateau_as_an_extremum() {
        // rise, then a plateau at 1.0 with a creep of 1e-7 per sample (inside band 1e-5)
        let mut d = Detector::new(DetectorKind::Stall {
            window: 20,
            band: 1e-5,
        })
        .unwrap();
        let mut events = std::vec::Vec::new();
        for k in 0..200 {
            let x = if k < 50 {
                k as f64 / 50.0
            } else {
                1.0 + (k - 50) as f64 * 1e-7
            };
            let r = d.update(x);
            if r.updated {
                events.push((k, r.sigma_m));
            }
        }
        // the plateau starts at k = 50 (σ = 1.0); the anchor is set at k = 50, so the first
        // stall extremum is confirmed at k = 70, then every 20 samples while it lasts; the
        // creep stays inside the band: anchors move, but each value is the plateau's
        assert_eq!(events[0].0, 70, "{events:?}");
        assert!(
            events.iter().all(|&(_, v)| (v - 1.0).abs() < 2e-5),
            "{events:?}"
        );
        assert_eq!(events.len(), 7);
        // `Sample` sees no extremum at all in the same signal (monotone)
        let (_, n, _) = run(
            DetectorKind::Sample,
            (0..200).map(|k| {
                if k < 50 {
                    k as f64 / 50.0
                } else {
                    1.0 + (k - 50) as f64 * 1e-7
                }
            }),
        );
        assert_eq!(n, 0);
    }

    #[test]
    fn adaptive_detector_finds_the_extrema_of_a_noisy_sine() {
        // a sine (amplitude 1, 400 samples per period) plus uniform noise of ±0.05 from a
        // fixed LCG: `Sample` fires on the noise, `Adaptive` finds the 2 extrema per period
        let mut state = 12345u64;
        let mut noise = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((state >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 0.1
        };
        let xs: std::vec::Vec<f64> = (0..4000)
            .map(|k| (2.0 * core::f64::consts::PI * k as f64 / 400.0).sin() + noise())
            .collect();
        let (_, n_sample, _) = run(DetectorKind::Sample, xs.iter().copied());
        assert!(n_sample > 500, "sample fired {n_sample} times");
        let (found, n, _) = run(
            DetectorKind::Adaptive {
                gain: 4.0,
                window: 1000,
                band: 0.0,
            },
            xs.iter().copied(),
        );
        // 10 periods: extrema at k = 100, 300, …, 3900 → 20, the last confirmed before the end
        assert_eq!(n, 20, "{:?}", &found[..n.min(64)]);
        for (i, v) in found[..n].iter().enumerate() {
            let expected = if i % 2 == 0 { 1.0 } else { -1.0 };
            assert!((v - expected).abs() < 0.06, "extremum {i}: {v}");
        }
    }

    #[test]
    fn stall_and_adaptive_validation() {
        assert_eq!(
            Detector::new(DetectorKind::Stall {
                window: 0,
                band: 1.0
            })
            .unwrap_err()
            .param,
            "stall_time"
        );
        assert_eq!(
            Detector::new(DetectorKind::Stall {
                window: 5,
                band: -1.0
            })
            .unwrap_err()
            .param,
            "stall_band"
        );
        assert_eq!(
            Detector::new(DetectorKind::Adaptive {
                gain: f64::NAN,
                window: 5,
                band: 1.0
            })
            .unwrap_err()
            .param,
            "noise_gain"
        );
        assert_eq!(
            Detector::new(DetectorKind::Adaptive {
                gain: 1.0,
                window: 5,
                band: f64::INFINITY
            })
            .unwrap_err()
            .param,
            "stall_band"
        );
    }

    proptest! {
        #[test]
        fn stall_with_an_unreachable_window_equals_sample(xs in proptest::collection::vec(-1.0f64..1.0, 1..200)) {
            let mut a = Detector::new(DetectorKind::Sample).unwrap();
            let mut b = Detector::new(DetectorKind::Stall { window: u32::MAX, band: 0.5 }).unwrap();
            for &x in &xs {
                prop_assert_eq!(a.update(x), b.update(x));
            }
        }

        #[test]
        fn hysteresis_zero_equals_sample(xs in proptest::collection::vec(-1.0f64..1.0, 1..200),
                                         flat in proptest::collection::vec(any::<bool>(), 200)) {
            // Repeat some samples to exercise plateaus.
            let seq: std::vec::Vec<f64> = xs.iter().enumerate()
                .map(|(i, &x)| if flat[i] && i > 0 { xs[i - 1] } else { x }).collect();
            let mut a = Detector::new(DetectorKind::Sample).unwrap();
            let mut b = Detector::new(DetectorKind::Hysteresis { epsilon: 0.0 }).unwrap();
            for &x in &seq {
                prop_assert_eq!(a.update(x), b.update(x));
            }
        }
    }
}
