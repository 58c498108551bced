//! The plant and its integrator.
//!
//! Voice-coil actuator (eq. (28)–(29), docs/model.md §2), state y = (x, ẋ, v):
//!
//! ```text
//! m ẍ = v − G + d(x, ẋ) + f_r        μ v̇ = K(x)·u − v
//! ```
//!
//! The perturbed double integrator σ̈ = k·u + d is the same model with m = 1, G = 0, K = k
//! (and μ = 0 for no lag): see [`Plant::double_integrator`].
//!
//! ## Integrator: exact linear flow + Lawson RK4 for the disturbance
//! The plant splits into an affine part y' = A·y + b (the lag and the double integrator with
//! the held input, b = (0, −G/m, K·u/μ)) and the disturbance n(y) = (0, (d + f_r)/m,
//! K·κ·sin(2πx/p_K)·u/μ). The affine part has the closed-form flow (a = 1/μ, z = −a·t,
//! φ_k the exponential-integrator functions φ₁ = (eᶻ−1)/z, φ₂ = (eᶻ−1−z)/z², φ₃ = …):
//!
//! ```text
//! e^{At} = [[1, t, t²φ₂/m], [0, 1, tφ₁/m], [0, 0, eᶻ]]
//! ψ(t)·b = (b₂t²/2 + b₃t³φ₃/m,  b₂t + b₃t²φ₂/m,  b₃tφ₁)
//! ```
//!
//! and the disturbance is integrated by the integrating-factor (Lawson) fourth-order
//! Runge–Kutta scheme on top of it. Hence: exact (to rounding) for the linear plant, fourth
//! order in the step for the full plant, and the lag's stiffness (1/μ = 833 s⁻¹) costs nothing.
//! The input u is held over each control period (ZOH), so one period is a smooth problem.

use crate::disturbance::{Disturbance, SineAt};
use crate::lanes::V;
use crate::scenario::Scenario;

/// The plant state.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct State {
    /// Position x \[m\].
    pub x: f64,
    /// Velocity ẋ \[m/s\].
    pub xdot: f64,
    /// Coil force v \[N\].
    pub v: f64,
}

/// φ₁, φ₂, φ₃ at z (series near 0, closed form elsewhere; both accurate to a few ulps).
fn phi(z: f64) -> [f64; 3] {
    if z.abs() < 1.0 {
        // φ_k(z) = Σ_j z^j/(j+k)!; 24 terms: |z|^24/24! < 1.6e-24
        let mut out = [0.0; 3];
        for (k, o) in out.iter_mut().enumerate() {
            let mut term = 1.0;
            for j in 1..=(k + 1) {
                term /= j as f64;
            }
            let mut sum = 0.0;
            for j in 0..24 {
                sum += term;
                term *= z / (j + k + 2) as f64;
            }
            *o = sum;
        }
        out
    } else {
        let e = libm::expm1(z);
        let p1 = e / z;
        let p2 = (e - z) / (z * z);
        let p3 = (e - z - 0.5 * z * z) / (z * z * z);
        [p1, p2, p3]
    }
}

/// Precomputed flow coefficients for one step length t.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Flow {
    t: f64,
    e02: f64,
    e12: f64,
    e22: f64,
    cx2: f64,
    cx3: f64,
    cv2: f64,
    cv3: f64,
    cf3: f64,
}

impl Flow {
    fn new(t: f64, mass: f64, lag: f64) -> Self {
        if lag == 0.0 {
            return Self {
                t,
                e02: 0.0,
                e12: 0.0,
                e22: 0.0,
                cx2: 0.5 * t * t,
                cx3: 0.0,
                cv2: t,
                cv3: 0.0,
                cf3: 0.0,
            };
        }
        let z = -t / lag;
        let [p1, p2, p3] = phi(z);
        Self {
            t,
            e02: t * t * p2 / mass,
            e12: t * p1 / mass,
            e22: libm::exp(z),
            cx2: 0.5 * t * t,
            cx3: t * t * t * p3 / mass,
            cv2: t,
            cv3: t * t * p2 / mass,
            cf3: t * p1,
        }
    }

    /// Φ_t(y) = e^{At}y + ψ(t)b.
    #[inline(always)]
    fn flow<const L: usize>(&self, y: [V<L>; 3], b2: V<L>, b3: V<L>) -> [V<L>; 3] {
        [
            y[0] + self.t * y[1] + self.e02 * y[2] + self.cx2 * b2 + self.cx3 * b3,
            y[1] + self.e12 * y[2] + self.cv2 * b2 + self.cv3 * b3,
            self.e22 * y[2] + self.cf3 * b3,
        ]
    }

    /// e^{At}·(0, n₂, n₃).
    #[inline(always)]
    fn apply<const L: usize>(&self, n2: V<L>, n3: V<L>) -> [V<L>; 3] {
        [
            self.t * n2 + self.e02 * n3,
            n2 + self.e12 * n3,
            self.e22 * n3,
        ]
    }
}

/// The plant with its integrator, for one control period T_s split into `substeps` steps.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plant {
    inv_mass: f64,
    inv_lag: f64,
    gain: f64,
    gravity: f64,
    lag: f64,
    disturbance: Disturbance,
    substeps: u32,
    h: f64,
    half: Flow,
    full: Flow,
}

impl Plant {
    /// The plant of a validated scenario.
    pub fn new(s: &Scenario) -> Self {
        Self::with_substeps(s, s.integrator.substeps)
    }

    /// The same plant with another number of substeps per sample (convergence studies).
    pub fn with_substeps(s: &Scenario, substeps: u32) -> Self {
        let p = &s.plant;
        let h = 1.0 / s.sensor.rate / substeps.max(1) as f64;
        Self {
            inv_mass: 1.0 / p.mass,
            inv_lag: if p.lag > 0.0 { 1.0 / p.lag } else { 0.0 },
            gain: p.gain,
            gravity: p.gravity,
            lag: p.lag,
            disturbance: Disturbance::new(s),
            substeps: substeps.max(1),
            h,
            half: Flow::new(0.5 * h, p.mass, p.lag),
            full: Flow::new(h, p.mass, p.lag),
        }
    }

    /// The generic perturbed double integrator σ̈ = k·u + d with an optional lag μ, as a
    /// scenario's plant section: m = 1, G = 0, K = k, u_gr = 0.
    pub fn double_integrator(s: &mut Scenario, k: f64, lag: f64) {
        s.plant.mass = 1.0;
        s.plant.gain = k;
        s.plant.gravity = 0.0;
        s.plant.gravity_compensation = 0.0;
        s.plant.lag = lag;
    }

    /// The initial state of a scenario: x0, v0 and a coil force balancing gravity (v = G).
    pub fn initial_state(s: &Scenario) -> State {
        State {
            x: s.plant.x0,
            xdot: s.plant.v0,
            v: if s.plant.lag == 0.0 {
                s.plant.gain * s.plant.gravity_compensation
            } else {
                s.plant.gravity
            },
        }
    }

    /// The disturbance model.
    pub fn disturbance(&self) -> &Disturbance {
        &self.disturbance
    }

    /// n(y): the disturbance part of the right-hand side, (n₂, n₃); `cog` anchors the
    /// cogging sine at the step's start.
    #[inline(always)]
    fn n<const L: usize>(&self, y: [V<L>; 3], u: V<L>, fr: V<L>, cog: &SineAt<L>) -> (V<L>, V<L>) {
        let sine = if self.disturbance.cogging != 0.0 {
            cog.sin_lanes(self.disturbance.cogging_wavenumber * y[0])
        } else {
            V::splat(0.0)
        };
        let d = self.disturbance.force_lanes(sine, y[1]) + fr;
        let ripple = if self.disturbance.gain_ripple == 0.0 {
            V::splat(0.0)
        } else {
            self.gain * (self.disturbance.gain_factor_lanes(y[0]) - 1.0) * u
        };
        if self.lag == 0.0 {
            ((d + ripple) * self.inv_mass, V::splat(0.0))
        } else {
            (d * self.inv_mass, ripple * self.inv_lag)
        }
    }

    /// Integrates one control period with the input u \[V\] and random force f_r \[N\] held.
    #[inline]
    pub fn step(&self, state: &mut State, u: f64, fr: f64) {
        let (mut x, mut xdot, mut v) = ([state.x], [state.xdot], [state.v]);
        self.step_lanes(&mut x, &mut xdot, &mut v, &[u], &[fr]);
        (state.x, state.xdot, state.v) = (x[0], xdot[0], v[0]);
    }

    /// [`Plant::step`] on L runs at once, the state as structure of arrays: lane i computes
    /// bit for bit what `step` computes on (x\[i\], ẋ\[i\], v\[i\]), u\[i\], f_r\[i\] (the
    /// same operations in the same order; see [`crate::lanes`]).
    #[inline(always)]
    pub fn step_lanes<const L: usize>(
        &self,
        x: &mut [f64; L],
        xdot: &mut [f64; L],
        v: &mut [f64; L],
        u: &[f64; L],
        fr: &[f64; L],
    ) {
        let (u, fr) = (V(*u), V(*fr));
        let (b2, b3) = if self.lag == 0.0 {
            (
                (self.gain * u - self.gravity) * self.inv_mass,
                V::splat(0.0),
            )
        } else {
            (
                V::splat(-self.gravity * self.inv_mass),
                self.gain * u * self.inv_lag,
            )
        };
        let mut y = [V(*x), V(*xdot), V(*v)];
        let h = self.h;
        let h6 = h * (1.0 / 6.0);
        let zero = V::splat(0.0);
        for _ in 0..self.substeps {
            let cog = SineAt::lanes(self.disturbance.cogging_wavenumber * y[0]);
            let k1 = self.n(y, u, fr, &cog);
            let yh = self.half.flow(y, b2, b3);
            let a1 = self.half.apply(k1.0, k1.1);
            let y2 = add(yh, a1, 0.5 * h);
            let k2 = self.n(y2, u, fr, &cog);
            let y3 = add(yh, [zero, k2.0, k2.1], 0.5 * h);
            let k3 = self.n(y3, u, fr, &cog);
            let yf = self.full.flow(y, b2, b3);
            let a3 = self.half.apply(k3.0, k3.1);
            let y4 = add(yf, a3, h);
            let k4 = self.n(y4, u, fr, &cog);
            let f1 = self.full.apply(k1.0, k1.1);
            let m23 = self.half.apply(k2.0 + k3.0, k2.1 + k3.1);
            let k4v = [zero, k4.0, k4.1];
            for i in 0..3 {
                y[i] = yf[i] + h6 * (f1[i] + 2.0 * m23[i] + k4v[i]);
            }
        }
        *x = y[0].0;
        *xdot = y[1].0;
        *v = if self.lag == 0.0 {
            (self.gain * self.disturbance.gain_factor_lanes(y[0]) * u).0
        } else {
            y[2].0
        };
    }
}

#[inline(always)]
fn add<const L: usize>(a: [V<L>; 3], b: [V<L>; 3], s: f64) -> [V<L>; 3] {
    [a[0] + s * b[0], a[1] + s * b[1], a[2] + s * b[2]]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn linear_scenario() -> Scenario {
        let mut s = Scenario::paper_default();
        let d = &mut s.disturbance;
        d.coulomb = 0.0;
        d.viscous = 0.0;
        d.cogging = 0.0;
        s
    }

    /// Closed-form solution of m ẍ = v − G, μ v̇ = K u − v with constant u.
    fn exact(s: &Scenario, y0: State, u: f64, t: f64) -> State {
        let p = &s.plant;
        let (m, mu, k, g) = (p.mass, p.lag, p.gain, p.gravity);
        let ku = k * u;
        let e = (-t / mu).exp();
        let v = ku + (y0.v - ku) * e;
        let xdot = y0.xdot + ((ku - g) * t + (y0.v - ku) * mu * (1.0 - e)) / m;
        let x = y0.x
            + y0.xdot * t
            + ((ku - g) * t * t / 2.0 + (y0.v - ku) * mu * (t - mu * (1.0 - e))) / m;
        State { x, xdot, v }
    }

    #[test]
    fn phi_series_and_closed_form_agree_at_the_switch() {
        let a = phi(-0.999_999);
        let b = phi(-1.000_001);
        for i in 0..3 {
            assert!((a[i] - b[i]).abs() < 1e-6, "phi{} {a:?} {b:?}", i + 1);
        }
        // φ_k(0) = 1/k!
        assert_eq!(phi(0.0), [1.0, 0.5, 1.0 / 6.0]);
    }

    #[test]
    fn linear_plant_matches_closed_form() {
        let s = linear_scenario();
        let plant = Plant::new(&s);
        let y0 = State {
            x: 0.001,
            xdot: -0.02,
            v: 5.27,
        };
        let u = 2.41; // u_gr + U
        let mut y = y0;
        let mut worst: f64 = 0.0;
        for k in 1..=10_000 {
            plant.step(&mut y, u, 0.0);
            let e = exact(&s, y0, u, k as f64 * 1e-4);
            for (a, b) in [(y.x, e.x), (y.xdot, e.xdot), (y.v, e.v)] {
                worst = worst.max(((a - b) / b.abs().max(1e-3)).abs());
            }
        }
        // Exact flow: only rounding accumulated over 10⁴ steps remains.
        assert!(worst <= 1e-12, "relative error {worst}");
    }

    #[test]
    fn linear_plant_without_lag_matches_closed_form() {
        let mut s = linear_scenario();
        Plant::double_integrator(&mut s, 2.0, 0.0);
        let plant = Plant::new(&s);
        let mut y = State {
            x: 0.0,
            xdot: 0.1,
            v: 0.0,
        };
        for _ in 0..1000 {
            plant.step(&mut y, -0.5, 0.0);
        }
        // x = 0.1 t − 0.5 t² at t = 0.1 s (k·u = −1)
        assert!((y.x - (0.01 - 0.005)).abs() < 1e-14, "{}", y.x);
        assert!((y.xdot - 0.0).abs() < 1e-14);
        assert_eq!(y.v, -1.0);
    }

    #[test]
    fn fourth_order_on_the_nonlinear_plant() {
        // Open loop, the default disturbance, a bang-bang input sequence: error vs a
        // converged reference (64 substeps) drops by ~2⁴ per halving.
        let s = Scenario::paper_default();
        let run = |sub: u32| {
            let p = Plant::with_substeps(&s, sub);
            let mut y = Plant::initial_state(&s);
            let mut xs = Vec::with_capacity(3000);
            for k in 0..3000 {
                let u = if (k / 200) % 2 == 0 { 2.41 } else { 0.81 };
                p.step(&mut y, u, 0.0);
                xs.push(y.x);
            }
            xs
        };
        let reference = run(64);
        let err = |sub| {
            run(sub)
                .iter()
                .zip(&reference)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max)
        };
        let (e1, e2, e4) = (err(1), err(2), err(4));
        let (r1, r2) = (e1 / e2, e2 / e4);
        assert!(
            r1 > 12.0 && r2 > 12.0,
            "ratios {r1} {r2} (errors {e1} {e2} {e4})"
        );
        assert!(e1 < 1e-9, "error at one substep {e1}");
    }
}
