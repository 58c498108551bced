//! The disturbance d(x, ẋ, t) of docs/model.md §3 and its worst-case bound over a state range.
//!
//! d = −F_c·tanh(ẋ/v_s) − b·ẋ + F_cog·sin(2πx/p_cog) + F_0 + f_r(t), plus the input-gain
//! ripple K(x) = K(1 + κ·sin(2πx/p_K)), which acts on the force as the matched term
//! K·κ·sin(2πx/p_K)·u. Every component is off when its amplitude is 0.

use std::f64::consts::PI;

use serde::{Deserialize, Serialize};

use crate::lanes::V;
use crate::scenario::Scenario;

/// The deterministic part of the disturbance, with precomputed constants.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Disturbance {
    /// F_c \[N\].
    pub coulomb: f64,
    /// 1/v_s \[s/m\].
    pub inv_coulomb_velocity: f64,
    /// b \[N·s/m\].
    pub viscous: f64,
    /// F_cog \[N\].
    pub cogging: f64,
    /// 2π/p_cog \[1/m\].
    pub cogging_wavenumber: f64,
    /// κ \[-\].
    pub gain_ripple: f64,
    /// 2π/p_K \[1/m\].
    pub ripple_wavenumber: f64,
    /// F_0 \[N\].
    pub constant: f64,
}

impl Disturbance {
    /// From a validated scenario.
    pub fn new(s: &Scenario) -> Self {
        let d = &s.disturbance;
        Self {
            coulomb: d.coulomb,
            inv_coulomb_velocity: 1.0 / d.coulomb_velocity,
            viscous: d.viscous,
            cogging: d.cogging,
            cogging_wavenumber: 2.0 * PI / d.cogging_period,
            gain_ripple: d.gain_ripple,
            ripple_wavenumber: 2.0 * PI / d.gain_ripple_period,
            constant: d.constant,
        }
    }

    /// The force d(x, ẋ) \[N\] without the random part and the gain ripple.
    #[inline(always)]
    pub fn force(&self, x: f64, xdot: f64) -> f64 {
        let cog = if self.cogging != 0.0 {
            crate::kernels::sin(self.cogging_wavenumber * x)
        } else {
            0.0
        };
        self.force_with_cogging_sine(cog, xdot)
    }

    /// d(x, ẋ) given s = sin(2πx/p_cog) (the integrator computes it incrementally).
    #[inline(always)]
    pub fn force_with_cogging_sine(&self, sine: f64, xdot: f64) -> f64 {
        self.force_lanes(V([sine]), V([xdot])).0[0]
    }

    /// [`Disturbance::force_with_cogging_sine`] on every lane.
    #[inline(always)]
    pub fn force_lanes<const L: usize>(&self, sine: V<L>, xdot: V<L>) -> V<L> {
        let mut f = self.constant - self.viscous * xdot + self.cogging * sine;
        if self.coulomb != 0.0 {
            f = f - self.coulomb * (xdot * self.inv_coulomb_velocity).map(tanh);
        }
        f
    }

    /// The relative gain K(x)/K \[-\].
    #[inline(always)]
    pub fn gain_factor(&self, x: f64) -> f64 {
        self.gain_factor_lanes(V([x])).0[0]
    }

    /// [`Disturbance::gain_factor`] on every lane.
    #[inline(always)]
    pub fn gain_factor_lanes<const L: usize>(&self, x: V<L>) -> V<L> {
        if self.gain_ripple == 0.0 {
            V::splat(1.0)
        } else {
            1.0 + self.gain_ripple * (self.ripple_wavenumber * x).map(crate::kernels::sin)
        }
    }
}

/// tanh(z): the deterministic kernel [`crate::kernels::tanh`] (pure arithmetic, the same
/// bits in a single run and in every lane of a batch; absolute error below 4e-16, so the
/// friction force F_c·tanh is exact to 1e-16 N).
#[inline(always)]
pub fn tanh(z: f64) -> f64 {
    crate::kernels::tanh(z)
}

/// Incremental sine, per lane: sin(θ₀ + δ) = sin θ₀·cos δ + cos θ₀·sin δ with Taylor series
/// for a small δ (|δ| ≤ 0.05: truncation below 1e-17), the full kernel
/// [`crate::kernels::sin`] otherwise. The RK stages of one step sit within |δ| ≈ 0.02 rad of
/// the step's start on the cogging wave. `SineAt` (one lane) is a single run's; a batch
/// uses `SineAt<L>`, which computes the same value on each lane.
#[derive(Clone, Copy, Debug)]
pub struct SineAt<const L: usize = 1> {
    theta: V<L>,
    s: V<L>,
    c: V<L>,
}

impl SineAt<1> {
    /// Anchors at θ₀.
    #[inline(always)]
    pub fn new(theta: f64) -> Self {
        Self::lanes(V([theta]))
    }

    /// sin θ.
    #[inline(always)]
    pub fn sin(&self, theta: f64) -> f64 {
        self.sin_lanes(V([theta])).0[0]
    }
}

impl<const L: usize> SineAt<L> {
    /// Anchors lane i at θ₀\[i\].
    #[inline(always)]
    pub fn lanes(theta: V<L>) -> Self {
        let mut s = theta;
        let mut c = theta;
        for i in 0..L {
            (s.0[i], c.0[i]) = crate::kernels::sincos(theta.0[i]);
        }
        Self { theta, s, c }
    }

    /// sin θ\[i\] on every lane.
    #[inline(always)]
    pub fn sin_lanes(&self, theta: V<L>) -> V<L> {
        let d = theta - self.theta;
        // Horner forms of the Taylor series with reciprocal constants (no division in the
        // hot path): sin δ = δ(1 − δ²/6(1 − δ²/20(1 − δ²/42(1 − δ²/72)))), cos δ likewise
        const S: [f64; 4] = [1.0 / 6.0, 1.0 / 20.0, 1.0 / 42.0, 1.0 / 72.0];
        const C: [f64; 4] = [1.0 / 2.0, 1.0 / 12.0, 1.0 / 30.0, 1.0 / 56.0];
        let d2 = d * d;
        let sd = d * (1.0 - d2 * S[0] * (1.0 - d2 * S[1] * (1.0 - d2 * S[2] * (1.0 - d2 * S[3]))));
        let cd = 1.0 - d2 * C[0] * (1.0 - d2 * C[1] * (1.0 - d2 * C[2] * (1.0 - d2 * C[3])));
        let mut out = self.s * cd + self.c * sd;
        // far from the anchor (fast motion): the full kernel on those lanes; the branch is
        // taken for the whole batch, the value chosen per lane, so a lane never depends on
        // another
        if d.0.iter().any(|d| d.abs() > 0.05) {
            for i in 0..L {
                if d.0[i].abs() > 0.05 {
                    out.0[i] = crate::kernels::sin(theta.0[i]);
                }
            }
        }
        out
    }
}

/// max |sin(k·x)| over x ∈ [lo, hi].
fn max_abs_sin(k: f64, lo: f64, hi: f64) -> f64 {
    let (a, b) = (k * lo, k * hi);
    // |sin| = 1 at π/2 + nπ: is one inside [a, b]?
    let n = ((a - PI / 2.0) / PI).ceil();
    if PI / 2.0 + n * PI <= b {
        1.0
    } else {
        // libm: the same bits on every target (the tuner in wasm prints this bound too)
        libm::sin(a).abs().max(libm::sin(b).abs())
    }
}

/// The worst case of each disturbance component over a run's state range, and their sum.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct DisturbanceBound {
    /// Coulomb friction F_c·tanh(max|ẋ|/v_s) \[N\].
    pub coulomb: f64,
    /// Viscous friction b·max|ẋ| \[N\].
    pub viscous: f64,
    /// Cogging F_cog·max|sin(2πx/p_cog)| over [x_min, x_max] \[N\].
    pub cogging: f64,
    /// |F_0| \[N\].
    pub constant: f64,
    /// The random-force bound \[N\].
    pub random: f64,
    /// Gain ripple K·κ·max|sin|·max|u| \[N\].
    pub gain_ripple: f64,
    /// The static load the feedforward leaves \[N\]: the voice coil's gravity residual
    /// |K·u_gr − G|; another plant's over the run's states (an arm's gravity, a user plant's
    /// springs).
    pub gravity_residual: f64,
    /// The sum \[N\]: a bound of |d| (as a force) over the run.
    pub total: f64,
}

impl DisturbanceBound {
    /// Every component 0.
    pub const ZERO: Self = Self {
        coulomb: 0.0,
        viscous: 0.0,
        cogging: 0.0,
        constant: 0.0,
        random: 0.0,
        gain_ripple: 0.0,
        gravity_residual: 0.0,
        total: 0.0,
    };

    /// The bound over x ∈ [x_min, x_max], |ẋ| ≤ v_max, |u| ≤ u_max, for the scenario's
    /// plant: the voice coil's components, or a built-in plant's own with the scenario's
    /// `[disturbance]` added ([`DisturbanceBound::of_model`]; every built-in plant states its
    /// own, so this is `Some` for every valid scenario). A scenario whose plant cannot be
    /// built gets the voice coil's components.
    pub fn over(s: &Scenario, x_min: f64, x_max: f64, v_max: f64, u_max: f64) -> Option<Self> {
        match crate::plants::Model::of(s) {
            Ok(model) => Self::of_model(s, &model, x_min, x_max, v_max, u_max),
            Err(_) => Some(Self::voice_coil(s, x_min, x_max, v_max, u_max)),
        }
    }

    /// [`DisturbanceBound::over`] for the plant `model` run on scenario `s`: an ODE plant's
    /// own components (see [`crate::plants::PlantModel::disturbance_bound`]) added to the
    /// scenario's `[disturbance]` acting on it; `None` when the plant states none (a user
    /// plant that does not: what it adds to its nominal model is unknown). A total that
    /// overflows (a bound over a diverging run's speeds) stays infinite: the summary's
    /// `disturbance_bound` is then undefined as not finite, and it exceeds D and K·U.
    pub fn of_model(
        s: &Scenario,
        model: &crate::plants::Model,
        x_min: f64,
        x_max: f64,
        v_max: f64,
        u_max: f64,
    ) -> Option<Self> {
        let ode = match model {
            crate::plants::Model::VoiceCoil(_) => {
                return Some(Self::voice_coil(s, x_min, x_max, v_max, u_max))
            }
            crate::plants::Model::Ode(o) => o,
        };
        let own = ode.model().disturbance_bound(x_min, x_max, v_max, u_max)?;
        let gain = ode.model().nominal().gain;
        let mut b = Self::components(s, gain, x_min, x_max, v_max, u_max);
        b.coulomb += own.coulomb;
        b.viscous += own.viscous;
        b.cogging += own.cogging;
        b.constant += own.constant;
        b.random += own.random;
        b.gain_ripple += own.gain_ripple;
        b.gravity_residual = own.gravity_residual;
        b.total = b.coulomb
            + b.viscous
            + b.cogging
            + b.constant
            + b.random
            + b.gain_ripple
            + b.gravity_residual;
        Some(b)
    }

    fn voice_coil(s: &Scenario, x_min: f64, x_max: f64, v_max: f64, u_max: f64) -> Self {
        let mut b = Self::components(s, s.plant.gain, x_min, x_max, v_max, u_max);
        b.gravity_residual = (s.plant.gain * s.plant.gravity_compensation - s.plant.gravity).abs();
        b.total += b.gravity_residual;
        b
    }

    /// The `[disturbance]` components on a plant of input gain `gain`, no gravity residual.
    fn components(s: &Scenario, gain: f64, x_min: f64, x_max: f64, v_max: f64, u_max: f64) -> Self {
        let d = Disturbance::new(s);
        let coulomb = d.coulomb * tanh(v_max * d.inv_coulomb_velocity);
        let viscous = d.viscous * v_max;
        let cogging = d.cogging * max_abs_sin(d.cogging_wavenumber, x_min, x_max);
        let constant = d.constant.abs();
        let random = s.disturbance.random;
        let gain_ripple =
            gain * d.gain_ripple * max_abs_sin(d.ripple_wavenumber, x_min, x_max) * u_max;
        Self {
            coulomb,
            viscous,
            cogging,
            constant,
            random,
            gain_ripple,
            gravity_residual: 0.0,
            total: coulomb + viscous + cogging + constant + random + gain_ripple,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn max_abs_sin_cases() {
        assert_eq!(max_abs_sin(1.0, 0.0, 2.0), 1.0); // contains π/2
        assert!((max_abs_sin(1.0, 0.0, 1.0) - 1f64.sin()).abs() < 1e-15);
        assert!((max_abs_sin(1.0, -0.5, 0.2) - 0.5f64.sin()).abs() < 1e-15);
        assert_eq!(max_abs_sin(1.0, 4.0, 5.0), 1.0); // contains 3π/2
                                                     // the default scenario: x ∈ [0, 0.015] with p_cog = 0.01 spans a crest at 2.5 mm
        assert_eq!(max_abs_sin(2.0 * PI / 0.01, 0.0, 0.015), 1.0);
    }

    #[test]
    fn fast_tanh_matches_libm() {
        let mut worst: f64 = 0.0;
        for i in -40_000..=40_000 {
            let z = i as f64 * 5e-4 + 1e-7;
            let (a, b) = (tanh(z), libm::tanh(z));
            worst = worst.max((a - b).abs());
        }
        // absolute: a couple of ulps of 1 (ulp(1) = 2.2e-16)
        assert!(worst < 4e-16, "max absolute deviation {worst:e}");
        assert_eq!(tanh(0.0), 0.0);
        assert_eq!(tanh(25.0), 1.0);
        assert_eq!(tanh(-25.0), -1.0);
    }

    #[test]
    fn incremental_sine_matches_libm() {
        let mut worst: f64 = 0.0;
        for i in 0..2000 {
            let t0 = i as f64 * 0.0137 - 10.0;
            let s = SineAt::new(t0);
            for j in -30..=30 {
                let t = t0 + j as f64 * 0.0021; // up to ±0.063: both branches
                worst = worst.max((s.sin(t) - libm::sin(t)).abs());
            }
        }
        // absolute error of a unit sine: a few ulps of 1
        assert!(worst < 1e-15, "max deviation {worst:e}");
    }

    #[test]
    fn bound_of_the_default_components() {
        let s = Scenario::paper_default();
        let b = DisturbanceBound::over(&s, 0.0, 0.015, 0.3, 2.41).unwrap();
        assert!((b.coulomb - 0.25 * (300.0f64).tanh()).abs() < 1e-15);
        assert!((b.viscous - 0.3).abs() < 1e-15);
        assert_eq!(b.cogging, 0.2);
        assert_eq!(b.gain_ripple, 0.0);
        assert!((b.gravity_residual - (3.28 * 1.61 - 5.27f64).abs()).abs() < 1e-12);
        assert!((b.total - (0.25 + 0.3 + 0.2 + b.gravity_residual)).abs() < 1e-12);
        // a point force: d at rest at the target is the cogging there (sin(3π) ≈ 0)
        let d = Disturbance::new(&s);
        assert!(d.force(0.015, 0.0).abs() < 1e-15);
        assert!((d.force(0.0025, 0.0) - 0.2).abs() < 1e-15);
        assert!((d.force(0.0, 1.0) + 0.25 * 1000f64.tanh() + 1.0).abs() < 1e-15);
        assert_eq!(d.gain_factor(0.3), 1.0);
    }
}
