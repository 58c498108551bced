//! Statistics of a metric over seeds: mean, sample standard deviation, min, max and the
//! 95 % confidence interval of the mean (Student t with N − 1 degrees of freedom).

use serde::Serialize;
use statrs::distribution::{ContinuousCDF, StudentsT};

/// Summary statistics of a sample.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Stats {
    /// Number of values (non-finite values and missing ones are not counted).
    pub n: usize,
    /// Mean.
    pub mean: f64,
    /// Sample standard deviation (N − 1); 0 for one value.
    pub std: f64,
    /// Minimum.
    pub min: f64,
    /// Maximum.
    pub max: f64,
    /// Lower end of the 95 % CI of the mean (= mean for one value).
    pub ci95_lo: f64,
    /// Upper end.
    pub ci95_hi: f64,
}

impl Stats {
    /// Statistics of the finite values of `xs`; `None` when there is none.
    pub fn of(xs: impl IntoIterator<Item = f64>) -> Option<Self> {
        let v: Vec<f64> = xs.into_iter().filter(|x| x.is_finite()).collect();
        if v.is_empty() {
            return None;
        }
        let n = v.len();
        let mean = v.iter().sum::<f64>() / n as f64;
        let std = if n > 1 {
            (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()
        } else {
            0.0
        };
        let half = if n > 1 {
            t975(n - 1) * std / (n as f64).sqrt()
        } else {
            0.0
        };
        Some(
            Self {
                n,
                mean,
                std,
                min: v.iter().copied().fold(f64::INFINITY, f64::min),
                max: v.iter().copied().fold(f64::NEG_INFINITY, f64::max),
                ci95_lo: mean - half,
                ci95_hi: mean + half,
            }
            .exact_if_constant(),
        )
    }

    /// A constant sample (min = max) has that value as its mean, std 0 and a CI of zero
    /// width: the rounding of the sum would otherwise leave a std of about 1e-16 of the
    /// value (printed as `5.6e-16`, not 0).
    fn exact_if_constant(self) -> Self {
        if self.min != self.max {
            return self;
        }
        Self {
            mean: self.min,
            std: 0.0,
            ci95_lo: self.min,
            ci95_hi: self.min,
            ..self
        }
    }
}

/// Streaming moments (Welford) of one metric, for aggregates that never hold the values.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Moments {
    n: usize,
    mean: f64,
    m2: f64,
    min: f64,
    max: f64,
}

impl Moments {
    /// Adds a value (non-finite values are skipped).
    pub fn push(&mut self, x: f64) {
        if !x.is_finite() {
            return;
        }
        if self.n == 0 {
            (self.min, self.max) = (x, x);
        }
        self.n += 1;
        let d = x - self.mean;
        self.mean += d / self.n as f64;
        self.m2 += d * (x - self.mean);
        self.min = self.min.min(x);
        self.max = self.max.max(x);
    }

    /// The statistics so far; `None` before the first value.
    pub fn stats(&self) -> Option<Stats> {
        if self.n == 0 {
            return None;
        }
        let std = if self.n > 1 {
            (self.m2 / (self.n - 1) as f64).sqrt()
        } else {
            0.0
        };
        let half = if self.n > 1 {
            t975(self.n - 1) * std / (self.n as f64).sqrt()
        } else {
            0.0
        };
        Some(
            Stats {
                n: self.n,
                mean: self.mean,
                std,
                min: self.min,
                max: self.max,
                ci95_lo: self.mean - half,
                ci95_hi: self.mean + half,
            }
            .exact_if_constant(),
        )
    }
}

/// The 0.975 quantile of Student's t with `dof` degrees of freedom.
pub fn t975(dof: usize) -> f64 {
    StudentsT::new(0.0, 1.0, dof as f64)
        .map(|d| d.inverse_cdf(0.975))
        .unwrap_or(f64::NAN)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_sample() {
        let s = Stats::of([1.0, 2.0, 3.0, 4.0, f64::NAN]).unwrap();
        assert_eq!((s.n, s.mean, s.min, s.max), (4, 2.5, 1.0, 4.0));
        assert!((s.std - (5.0f64 / 3.0).sqrt()).abs() < 1e-15);
        // t_{0.975, 3} = 3.182446305 (standard tables)
        let half = 3.182446305 * s.std / 2.0;
        assert!((s.ci95_hi - 2.5 - half).abs() < 1e-8);
        assert!((2.5 - s.ci95_lo - half).abs() < 1e-8);
        assert!(Stats::of([]).is_none());
        // the streaming moments agree with the two-pass statistics
        let mut m = Moments::default();
        assert_eq!(m.stats(), None);
        for x in [1.0, 2.0, 3.0, 4.0, f64::NAN] {
            m.push(x);
        }
        let w = m.stats().unwrap();
        assert_eq!((w.n, w.mean, w.min, w.max), (s.n, s.mean, s.min, s.max));
        assert!((w.std - s.std).abs() < 1e-15 && (w.ci95_hi - s.ci95_hi).abs() < 1e-14);
        let one = Stats::of([7.0]).unwrap();
        assert_eq!((one.std, one.ci95_lo, one.ci95_hi), (0.0, 7.0, 7.0));
    }

    #[test]
    fn a_constant_sample_has_std_zero_and_its_value_as_mean() {
        // 0.1 + 0.2 + 0.3 ≠ 0.6 in binary: 0.1 thrice sums to 0.30000000000000004
        let v = [0.1; 3];
        assert_ne!(v.iter().sum::<f64>() / 3.0, 0.1);
        let s = Stats::of(v).unwrap();
        assert_eq!((s.mean, s.std, s.ci95_lo, s.ci95_hi), (0.1, 0.0, 0.1, 0.1));
        let s = Stats::of([0.8; 32]).unwrap();
        assert_eq!((s.mean, s.std, s.ci95_lo, s.ci95_hi), (0.8, 0.0, 0.8, 0.8));
    }
}
