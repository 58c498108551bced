//! Velocity estimation (docs/model.md §5, eq. (30)): backward difference at f_s followed by the critically
//! damped second-order low-pass ẅ + 2ω_c ẇ + ω_c² w = ω_c² y, discretized exactly (ZOH).
//!
//! With z = (w, ẇ), A = [[0, 1], [−ω², −2ω]], B = (0, ω²). A has the double eigenvalue −ω and
//! N = A + ωI is nilpotent (N² = 0), so
//!
//! ```text
//! e^{AT} = e^{−ωT} (I + T·N) = e^{−ωT} [[1 + ωT, T], [−ω²T, 1 − ωT]]
//! Γ = ∫₀ᵀ e^{Aτ} B dτ = ( 1 − e^{−ωT}(1 + ωT),  ω² T e^{−ωT} )
//! ```
//!
//! The update at sample k is z_k = e^{AT} z_{k−1} + Γ y_k, w_k = z_k\[0\]: the input y_k is held
//! over one period and the controller at k uses the output after y_k was applied. The DC gain
//! is exactly one: (I − e^{AT})⁻¹Γ = (1, 0).

use crate::error::{check, check_relative, Param, ParamError};
use crate::lanes::{Lanes, Pack};
use crate::real::{cast, Real};

/// Parameters of the velocity estimator.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct EstimatorParams<F = f64> {
    /// Sampling rate f_s \[Hz\], > 0. Default 10 000 (paper, Sec. III-A).
    pub rate: F,
    /// Low-pass cut-off f_c \[Hz\], 0 < f_c < f_s/2. Default 1000 (paper, Sec. III-B).
    pub cutoff: F,
}

impl<F: Real> Default for EstimatorParams<F> {
    fn default() -> Self {
        Self {
            rate: F::of(10_000.0),
            cutoff: F::of(1_000.0),
        }
    }
}

impl<F: Real> EstimatorParams<F> {
    /// The same parameters in another float type (each rounded once).
    pub fn cast<G: Real>(self) -> EstimatorParams<G> {
        EstimatorParams {
            rate: cast(self.rate),
            cutoff: cast(self.cutoff),
        }
    }
}

/// The running estimator: difference + exact-ZOH critically damped low-pass.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VelocityEstimator<F: Lanes = f64> {
    rate: F,
    cutoff: F,
    phi: [[F; 2]; 2],
    gamma: [F; 2],
    z: [F; 2],
    prev: F,
    started: F::Mask,
}

impl<F: Real> VelocityEstimator<F> {
    /// Builds the estimator after validating `rate` > 0 and 0 < `cutoff` < rate/2.
    ///
    /// The coefficients are computed in `F` (for `f32` each is within a few ulp of the `f64`
    /// coefficient rounded to `f32`).
    pub fn new(params: EstimatorParams<F>) -> Result<Self, ParamError> {
        let rate = check(Param::Rate, params.rate, "(0, inf)", |v| v > F::ZERO)?;
        let cutoff = check_relative(
            Param::Cutoff,
            params.cutoff,
            "(0, rate/2)",
            Param::Rate,
            rate,
            |v| v > F::ZERO && v < rate / F::of(2.0),
        )?;
        let one = F::ONE;
        let t = one / rate;
        let omega = F::of(2.0) * F::PI * cutoff;
        let ex = (-omega * t).exp();
        let wt = omega * t;
        let phi = [
            [ex * (one + wt), ex * t],
            [-ex * omega * omega * t, ex * (one - wt)],
        ];
        let gamma = [one - ex * (one + wt), omega * omega * t * ex];
        Ok(Self {
            rate,
            cutoff,
            phi,
            gamma,
            z: [F::ZERO; 2],
            prev: F::ZERO,
            started: false,
        })
    }

    /// Feeds the measurement x_k \[m\] and returns w_k \[m/s\], or `None` when the sample is
    /// rejected (non-finite input, or a difference that overflows); a rejected sample leaves
    /// the state untouched.
    #[inline(always)]
    pub fn update(&mut self, x: F) -> Option<F> {
        let (w, ok) = self.step(x);
        ok.then_some(w)
    }

    /// The same estimator for L runs side by side, each in this estimator's state.
    pub fn lanes<const L: usize>(&self) -> VelocityEstimator<Pack<F, L>> {
        let p = |x: F| Pack::splat(x);
        VelocityEstimator {
            rate: p(self.rate),
            cutoff: p(self.cutoff),
            phi: self.phi.map(|r| r.map(p)),
            gamma: self.gamma.map(p),
            z: self.z.map(p),
            prev: p(self.prev),
            started: Pack::<F, L>::mask(self.started),
        }
    }
    /// The parameters the estimator was built from.
    pub fn params(&self) -> EstimatorParams<F> {
        EstimatorParams {
            rate: self.rate,
            cutoff: self.cutoff,
        }
    }

    /// The last output w \[m/s\].
    pub fn output(&self) -> F {
        self.z[0]
    }

    /// The discrete transition matrix e^{AT} (row-major).
    pub fn transition(&self) -> [[F; 2]; 2] {
        self.phi
    }

    /// The discrete input vector Γ.
    pub fn input_vector(&self) -> [F; 2] {
        self.gamma
    }
}

impl<F: Lanes> VelocityEstimator<F> {
    /// Back to the initial state (filter at rest, no previous sample).
    pub fn reset(&mut self) {
        self.z = [F::ZERO; 2];
        self.prev = F::ZERO;
        self.started = F::mask(false);
    }

    /// One sample x_k per lane: (w_k, accepted). A lane whose input is non-finite, or whose
    /// difference overflows, is rejected and keeps its state (its w is then meaningless).
    #[inline(always)]
    pub fn step(&mut self, x: F) -> (F, F::Mask) {
        let y = F::select(self.started, self.rate * (x - self.prev), F::ZERO);
        let w = self.phi[0][0] * self.z[0] + self.phi[0][1] * self.z[1] + self.gamma[0] * y;
        let wd = self.phi[1][0] * self.z[0] + self.phi[1][1] * self.z[1] + self.gamma[1] * y;
        let ok = x.is_finite() & w.is_finite() & wd.is_finite();
        self.z = [F::select(ok, w, self.z[0]), F::select(ok, wd, self.z[1])];
        self.prev = F::select(ok, x, self.prev);
        self.started = self.started | ok;
        (w, ok)
    }
}

#[cfg(test)]
mod tests {
    use crate::{EstimatorParams, VelocityEstimator};

    fn est(rate: f64, cutoff: f64) -> VelocityEstimator {
        VelocityEstimator::new(EstimatorParams { rate, cutoff }).unwrap()
    }

    /// Continuous step response of the critically damped filter to a unit step of y:
    /// w(t) = 1 − e^{−ωt}(1 + ωt).
    fn step_response(omega: f64, t: f64) -> f64 {
        1.0 - (-omega * t).exp() * (1.0 + omega * t)
    }

    #[test]
    fn filter_matches_closed_form_step_response_at_samples() {
        // Drive the filter directly with y = 1 from sample 1 on: x ramps with slope 1/rate·rate.
        // x_k = k / rate gives y_k = 1 for k ≥ 1 (y_0 = 0), so w_k = step_response(k·T).
        let (rate, cutoff) = (10_000.0, 1_000.0);
        let mut f = est(rate, cutoff);
        let omega = 2.0 * core::f64::consts::PI * cutoff;
        let mut worst: f64 = 0.0;
        for k in 0..2000 {
            let x = k as f64 / rate;
            let w = f.update(x).unwrap();
            let exact = if k == 0 {
                0.0
            } else {
                step_response(omega, k as f64 / rate)
            };
            worst = worst.max((w - exact).abs());
        }
        // Exact ZOH: only rounding remains (2000 steps of a 2×2 product, ~1e-15 each).
        assert!(worst < 1e-12, "max deviation {worst}");
    }

    #[test]
    fn dc_gain_is_one() {
        let f = est(10_000.0, 1_000.0);
        let p = f.transition();
        let g = f.input_vector();
        // Solve (I − Φ) z = Γ for the fixed point.
        let a = [[1.0 - p[0][0], -p[0][1]], [-p[1][0], 1.0 - p[1][1]]];
        let det = a[0][0] * a[1][1] - a[0][1] * a[1][0];
        let z0 = (g[0] * a[1][1] - a[0][1] * g[1]) / det;
        let z1 = (a[0][0] * g[1] - a[1][0] * g[0]) / det;
        assert!((z0 - 1.0).abs() < 1e-12, "DC gain {z0}");
        assert!(z1.abs() < 1e-9, "derivative at DC {z1}");
    }

    #[test]
    fn difference_on_a_ramp_converges_to_slope() {
        let mut f = est(10_000.0, 1_000.0);
        let slope = -0.37; // m/s
        let mut w = 0.0;
        for k in 0..500 {
            w = f.update(0.002 + slope * k as f64 / 10_000.0).unwrap();
        }
        // After 50 ms ≫ 4.6/ω_c = 0.73 ms the filter has settled: only rounding of x remains,
        // amplified by f_s: |Δx| ~ 1e-18 · 1e4.
        assert!((w - slope).abs() < 1e-10, "w = {w}");
    }

    #[test]
    fn first_sample_has_zero_difference() {
        let mut f = est(10_000.0, 1_000.0);
        assert_eq!(f.update(0.5), Some(0.0));
    }

    #[test]
    fn non_finite_samples_are_rejected_without_touching_state() {
        let mut f = est(10_000.0, 1_000.0);
        f.update(0.0).unwrap();
        let w1 = f.update(1e-4).unwrap();
        let before = f;
        assert_eq!(f.update(f64::NAN), None);
        assert_eq!(f.update(f64::INFINITY), None);
        assert_eq!(f, before);
        // The overflow case: a huge jump whose difference overflows is rejected.
        let mut g = before;
        assert_eq!(g.update(f64::MAX), None);
        assert_eq!(g, before);
        assert_eq!(before.output(), w1);
    }

    #[test]
    fn validation() {
        let e = VelocityEstimator::new(EstimatorParams {
            rate: 0.0,
            cutoff: 1.0,
        })
        .unwrap_err();
        assert_eq!((e.param.name(), e.value), ("rate", 0.0));
        let e = VelocityEstimator::new(EstimatorParams {
            rate: -1.0,
            cutoff: 1.0,
        })
        .unwrap_err();
        assert_eq!(e.param, "rate");
        let e = VelocityEstimator::new(EstimatorParams {
            rate: 1e4,
            cutoff: 5e3,
        })
        .unwrap_err();
        assert_eq!((e.param.name(), e.allowed()), ("cutoff", "(0, rate/2)"));
        let e = VelocityEstimator::new(EstimatorParams {
            rate: 1e4,
            cutoff: 0.0,
        })
        .unwrap_err();
        assert_eq!(e.param, "cutoff");
        let e = VelocityEstimator::new(EstimatorParams {
            rate: 1e4,
            cutoff: f64::NAN,
        })
        .unwrap_err();
        assert_eq!((e.param.name(), e.allowed()), ("cutoff", "a finite number"));
    }

    #[test]
    fn reset_restores_initial_state() {
        let mut f = est(10_000.0, 1_000.0);
        let fresh = f;
        f.update(1.0);
        f.update(2.0);
        f.reset();
        assert_eq!(f, fresh);
    }
}
