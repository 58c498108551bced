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
            m = noisy(m, self.noise_std, n);
        }
        if self.quantization > 0.0 {
            m = quantized(m, self.quantization);
        }
        m
    }
}

/// The reading with noise: x + σ_n·n.
#[inline(always)]
fn noisy(x: f64, noise_std: f64, n: f64) -> f64 {
    x + noise_std * n
}

/// The reading rounded to the quantization step q > 0.
#[inline(always)]
fn quantized(x: f64, q: f64) -> f64 {
    (x / q).round() * q
}

/// The sensors of L runs side by side: each lane's noise stream drawn a block at a time into
/// a structure of arrays, the delay line a ring of lane vectors, so that a sample of all lanes
/// is a few vector operations ([`SensorLanes::measure`]). Lane i reads bit for bit what
/// [`Sensor::measure`] reads with lane i's seed.
#[derive(Clone, Debug)]
pub struct SensorLanes<const L: usize> {
    noise_std: f64,
    quantization: f64,
    /// The delay line: `delay[head]` is the oldest position.
    delay: Vec<[f64; L]>,
    head: usize,
    rngs: Vec<Rng>,
    /// `noise[j][i]`: lane i's next draws, in order.
    noise: Box<[[f64; L]; NOISE_BLOCK]>,
    taken: usize,
}

impl<const L: usize> SensorLanes<L> {
    /// The sensors of a validated scenario for the runs with `seeds` (at most L; the lanes
    /// beyond them read with the last seed's stream, and their readings are not used).
    pub fn new(s: &Scenario, seeds: &[u64]) -> Self {
        let last = seeds.last().copied().unwrap_or(0);
        Self {
            noise_std: s.sensor.noise_std,
            quantization: s.sensor.quantization,
            delay: vec![[s.plant.x0; L]; s.sensor.delay as usize],
            head: 0,
            rngs: (0..L)
                .map(|i| stream(seeds.get(i).copied().unwrap_or(last), Stream::SensorNoise))
                .collect(),
            noise: Box::new([[0.0; L]; NOISE_BLOCK]),
            taken: NOISE_BLOCK,
        }
    }

    /// Draws the next block of every lane's noise (the draws are scalar, the readings not).
    #[inline(never)]
    fn refill(&mut self) {
        for (i, rng) in self.rngs.iter_mut().enumerate() {
            for z in self.noise.iter_mut() {
                z[i] = rng.sample(StandardNormal);
            }
        }
        self.taken = 0;
    }

    /// The measurements of the true positions `x` \[m\] of every lane at this sample.
    #[inline(always)]
    #[allow(clippy::needless_range_loop)] // lane loops index their arrays (see crate::lanes)
    pub fn measure(&mut self, x: [f64; L]) -> [f64; L] {
        let mut m = x;
        if let Some(oldest) = self.delay.get_mut(self.head) {
            m = std::mem::replace(oldest, x);
            self.head = if self.head + 1 == self.delay.len() {
                0
            } else {
                self.head + 1
            };
        }
        if self.noise_std > 0.0 {
            if self.taken == NOISE_BLOCK {
                self.refill();
            }
            let n = self.noise[self.taken % NOISE_BLOCK];
            self.taken += 1;
            for i in 0..L {
                m[i] = noisy(m[i], self.noise_std, n[i]);
            }
        }
        if self.quantization > 0.0 {
            for m in m.iter_mut() {
                *m = quantized(*m, self.quantization);
            }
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

    /// Lane i of the lane sensors reads what the single sensor with lane i's seed reads,
    /// across noise blocks, with a delay line and quantization.
    #[test]
    fn the_lane_sensors_read_what_each_sensor_reads() {
        for (delay, quantization, noise_std) in
            [(0, 0.0, 4.58e-5), (3, 1e-6, 4.58e-5), (2, 1e-6, 0.0)]
        {
            let mut s = Scenario::paper_default();
            s.sensor.delay = delay;
            s.sensor.quantization = quantization;
            s.sensor.noise_std = noise_std;
            let seeds = [5, 9, 1 << 40];
            let mut lanes = SensorLanes::<4>::new(&s, &seeds);
            let mut alone: Vec<Sensor> = seeds.iter().map(|&q| Sensor::new(&s, q)).collect();
            for k in 0..3 * NOISE_BLOCK + 5 {
                let x = [1e-3 * k as f64, -2e-4 * k as f64, 0.01, 0.0];
                let m = lanes.measure(x);
                for (i, one) in alone.iter_mut().enumerate() {
                    assert_eq!(
                        m[i].to_bits(),
                        one.measure(x[i]).to_bits(),
                        "lane {i}, sample {k}"
                    );
                }
            }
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
