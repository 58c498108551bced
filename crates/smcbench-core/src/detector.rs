//! Extremum detectors for σ_M, the last extreme value of σ (SPEC §7, theory.md §1).
//!
//! σ_M = σ[0] at the first sample (from rest σ(0) is already an extremum); afterwards σ_M is
//! overwritten at every detected extremum and held in between.
//!
//! - [`DetectorKind::Sample`]: keep the last non-zero difference `ds_prev`; when
//!   (σ[k] − σ[k−1])·ds_prev < 0, σ_M ← σ[k−1].
//! - [`DetectorKind::Hysteresis`]: the running peak (maximum while rising, minimum while falling)
//!   since the last extremum is confirmed as σ_M once σ has retreated from it by more than ε.
//!   With ε = 0 it detects exactly what `Sample` detects.
//!
//! The detector is fed finite σ only (the controllers reject non-finite samples before), so its
//! state is always finite.

use crate::error::{check, ParamError};

/// Which extremum detector, with its parameters.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum DetectorKind {
    /// Sign change of the sample difference (default).
    #[default]
    Sample,
    /// Peak confirmed after a retreat of more than `epsilon` (same unit as σ, [m]).
    Hysteresis {
        /// Retreat threshold ε ≥ 0.
        epsilon: f64,
    },
}

impl DetectorKind {
    /// Validates the parameters (ε finite and ≥ 0).
    pub fn validate(self) -> Result<Self, ParamError> {
        if let Self::Hysteresis { epsilon } = self {
            check("hysteresis", epsilon, "[0, inf)", |v| v >= 0.0)?;
        }
        Ok(self)
    }
}

/// What the detector reports after one sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Detection {
    /// σ_M after this sample.
    pub sigma_m: f64,
    /// `true` when an extremum was detected at this sample (not at initialization).
    pub updated: bool,
}

/// The running detector.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Detector {
    kind: DetectorKind,
    started: bool,
    sigma_m: f64,
    prev: f64,
    /// Sample: last non-zero difference. Hysteresis: direction +1 rising, −1 falling, 0 unknown.
    trend: f64,
    /// Hysteresis: running peak since the last extremum.
    peak: f64,
}

impl Detector {
    /// A detector of `kind`, validated.
    pub fn new(kind: DetectorKind) -> Result<Self, ParamError> {
        Ok(Self {
            kind: kind.validate()?,
            started: false,
            sigma_m: 0.0,
            prev: 0.0,
            trend: 0.0,
            peak: 0.0,
        })
    }

    /// The detector's kind.
    pub fn kind(&self) -> DetectorKind {
        self.kind
    }

    /// The current σ_M (0 before the first sample).
    pub fn sigma_m(&self) -> f64 {
        self.sigma_m
    }

    /// Feeds σ[k] (finite) and returns σ_M and whether it was updated at this sample.
    #[inline(always)]
    pub fn update(&mut self, sigma: f64) -> Detection {
        if !self.started {
            self.started = true;
            self.sigma_m = sigma;
            self.prev = sigma;
            self.peak = sigma;
            self.trend = 0.0;
            return Detection {
                sigma_m: sigma,
                updated: false,
            };
        }
        let updated = match self.kind {
            DetectorKind::Sample => {
                let ds = sigma - self.prev;
                let hit = ds * self.trend < 0.0;
                if hit {
                    self.sigma_m = self.prev;
                }
                if ds != 0.0 {
                    self.trend = ds;
                }
                hit
            }
            DetectorKind::Hysteresis { epsilon } => self.hysteresis(sigma, epsilon),
        };
        self.prev = sigma;
        Detection {
            sigma_m: self.sigma_m,
            updated,
        }
    }

    #[inline(always)]
    fn hysteresis(&mut self, sigma: f64, epsilon: f64) -> bool {
        if self.trend == 0.0 {
            // Direction not known yet: the start point is the last extremum; the first move
            // (by any amount) sets the direction, as the first non-zero difference does for
            // `Sample`.
            if sigma != self.peak {
                self.trend = if sigma > self.peak { 1.0 } else { -1.0 };
                self.peak = sigma;
            }
            return false;
        }
        // Retreat measured against the running peak in the current direction.
        let advance = (sigma - self.peak) * self.trend;
        if advance > 0.0 {
            self.peak = sigma;
            false
        } else if -advance > epsilon {
            self.sigma_m = self.peak;
            self.trend = -self.trend;
            self.peak = sigma;
            true
        } else {
            false
        }
    }

    /// Back to the state before the first sample.
    pub fn reset(&mut self) {
        *self = Self {
            kind: self.kind,
            started: false,
            sigma_m: 0.0,
            prev: 0.0,
            trend: 0.0,
            peak: 0.0,
        };
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn run(kind: DetectorKind, xs: impl IntoIterator<Item = f64>) -> ([f64; 64], usize, f64) {
        let mut d = Detector::new(kind).unwrap();
        let mut found = [0.0; 64];
        let mut n = 0;
        for x in xs {
            let r = d.update(x);
            if r.updated && n < 64 {
                found[n] = r.sigma_m;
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

    proptest! {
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
