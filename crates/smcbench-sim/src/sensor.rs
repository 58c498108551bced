//! The position sensor (docs/model.md §4) and the band-limited random force (docs/model.md §3).
//!
//! x_meas\[k\] = Q(x((k − n)·T_s) + n_k), n_k ~ N(0, σ_n²), Q rounding to the quantization step,
//! n the delay in whole samples (before t = 0 the sensor reads the initial position).

use std::collections::VecDeque;

use rand::Rng as _;
use rand_distr::StandardNormal;

use crate::rng::{stream, Rng, Stream};
use crate::scenario::Scenario;

/// The sensor with its noise stream and delay line.
#[derive(Clone, Debug)]
pub struct Sensor {
    noise_std: f64,
    quantization: f64,
    delay: VecDeque<f64>,
    rng: Rng,
    /// The next draws of the noise stream, drawn a block at a time (a tight loop the
    /// Gaussian sampler's branches predict well) and taken in order: the same sequence as
    /// one draw per sample.
    noise: [f64; NOISE_BLOCK],
    /// Draws of `noise` already taken (`NOISE_BLOCK`: none left).
    taken: usize,
}

/// Noise draws per block.
const NOISE_BLOCK: usize = 32;

impl Sensor {
    /// The sensor of a validated scenario for a run with `seed`.
    pub fn new(s: &Scenario, seed: u64) -> Self {
        let n = s.sensor.delay as usize;
        Self {
            noise_std: s.sensor.noise_std,
            quantization: s.sensor.quantization,
            delay: std::iter::repeat_n(s.plant.x0, n).collect(),
            rng: stream(seed, Stream::SensorNoise),
            noise: [0.0; NOISE_BLOCK],
            taken: NOISE_BLOCK,
        }
    }

    /// The measurement of the true position `x` \[m\] at this sample.
    #[inline]
    pub fn measure(&mut self, x: f64) -> f64 {
        let x = if self.delay.is_empty() {
            x
        } else {
            self.delay.push_back(x);
            self.delay.pop_front().unwrap_or(x)
        };
        let mut m = x;
        if self.noise_std > 0.0 {
            if self.taken == NOISE_BLOCK {
                for z in self.noise.iter_mut() {
                    *z = self.rng.sample(StandardNormal);
                }
                self.taken = 0;
            }
            let n = self.noise[self.taken];
            self.taken += 1;
            m += self.noise_std * n;
        }
        if self.quantization > 0.0 {
            m = (m / self.quantization).round() * self.quantization;
        }
        m
    }
}

/// The bounded, band-limited random force: a unit-variance first-order Gauss–Markov process
/// z (bandwidth f_b), mapped to f_r = F_r·clamp(z/3, −1, 1), so |f_r| ≤ F_r always and the
/// clamp acts on 0.3 % of the samples. Held constant over each control period.
#[derive(Clone, Debug)]
pub struct RandomForce {
    bound: f64,
    a: f64,
    b: f64,
    z: f64,
    rng: Rng,
}

impl RandomForce {
    /// The random force of a validated scenario for a run with `seed`.
    pub fn new(s: &Scenario, seed: u64) -> Self {
        let a =
            libm::exp(-2.0 * std::f64::consts::PI * s.disturbance.random_bandwidth / s.sensor.rate);
        let mut rng = stream(seed, Stream::RandomForce);
        let z = if s.disturbance.random > 0.0 {
            rng.sample(StandardNormal)
        } else {
            0.0
        };
        Self {
            bound: s.disturbance.random,
            a,
            b: (1.0 - a * a).sqrt(),
            z,
            rng,
        }
    }

    /// The force \[N\] for the next control period.
    #[inline]
    pub fn next_force(&mut self) -> f64 {
        if self.bound == 0.0 {
            return 0.0;
        }
        let f = self.bound * (self.z / 3.0).clamp(-1.0, 1.0);
        let xi: f64 = self.rng.sample(StandardNormal);
        self.z = self.a * self.z + self.b * xi;
        f
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn noise_statistics_match_sigma_n() {
        let s = Scenario::paper_default();
        let mut sensor = Sensor::new(&s, 7);
        let n = 200_000;
        let xs: Vec<f64> = (0..n).map(|_| sensor.measure(0.01) - 0.01).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let std = (xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64).sqrt();
        // standard errors: mean σ/√n = 1e-7; std σ/√(2n) ≈ 7e-8; 5 standard errors
        assert!(
            mean.abs() < 5.0 * 4.58e-5 / (n as f64).sqrt(),
            "mean {mean}"
        );
        assert!(
            (std - 4.58e-5).abs() < 5.0 * 4.58e-5 / (2.0 * n as f64).sqrt(),
            "std {std}"
        );
    }

    /// The block-drawn noise is the stream's draws in order, one per sample, across blocks.
    #[test]
    fn the_noise_is_the_streams_draws_one_per_sample() {
        let s = Scenario::paper_default();
        let mut sensor = Sensor::new(&s, 11);
        let mut rng = stream(11, Stream::SensorNoise);
        for k in 0..5 * NOISE_BLOCK + 3 {
            let z: f64 = rng.sample(StandardNormal);
            assert_eq!(
                sensor.measure(0.01),
                0.01 + s.sensor.noise_std * z,
                "sample {k}"
            );
        }
    }

    #[test]
    fn delay_quantization_and_determinism() {
        let mut s = Scenario::paper_default();
        s.sensor.noise_std = 0.0;
        s.sensor.delay = 2;
        s.sensor.quantization = 1e-3;
        let mut sensor = Sensor::new(&s, 1);
        let out: Vec<f64> = [0.0101, 0.0206, 0.0304, 0.04]
            .iter()
            .map(|&x| sensor.measure(x))
            .collect();
        assert_eq!(out, vec![0.0, 0.0, 0.01, 0.021]);
        let a: Vec<f64> = {
            let mut t = Sensor::new(&Scenario::paper_default(), 3);
            (0..10).map(|_| t.measure(0.0)).collect()
        };
        let b: Vec<f64> = {
            let mut t = Sensor::new(&Scenario::paper_default(), 3);
            (0..10).map(|_| t.measure(0.0)).collect()
        };
        assert_eq!(a, b);
    }

    #[test]
    fn random_force_is_bounded_and_band_limited() {
        let mut s = Scenario::paper_default();
        s.disturbance.random = 0.3;
        let mut f = RandomForce::new(&s, 5);
        let xs: Vec<f64> = (0..100_000).map(|_| f.next_force()).collect();
        assert!(xs.iter().all(|v| v.abs() <= 0.3));
        // lag-1 autocorrelation of an AR(1) with a = exp(−2π·50/10⁴) = 0.969
        let mean = xs.iter().sum::<f64>() / xs.len() as f64;
        let var: f64 = xs.iter().map(|x| (x - mean).powi(2)).sum();
        let cov: f64 = xs.windows(2).map(|w| (w[0] - mean) * (w[1] - mean)).sum();
        let rho = cov / var;
        assert!(
            (rho - (-2.0 * std::f64::consts::PI * 50.0 / 1e4).exp()).abs() < 0.01,
            "rho {rho}"
        );
        s.disturbance.random = 0.0;
        assert_eq!(RandomForce::new(&s, 5).next_force(), 0.0);
    }
}
