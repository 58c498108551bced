//! Peer controllers beyond the paper, behind the same [`Controller`] interface (docs/model.md §7), so
//! that ES-SOSMC and TSM can be compared with what an engineer would otherwise use. All
//! outputs are saturated to |u_sm| ≤ U.
//!
//! Gain rules for the defaults (the voice coil: m, K, U, D; σ̈-units bound L = (K·U + D)/m):
//! - **Twisting** u = sat(−r₁·sign(e) − r₂·sign(w)), r₁ > r₂ > 0 (Levant 1993; Shtessel,
//!   Edwards, Fridman, Levant, *Sliding Mode Control and Observation*, 2014, §4.2). For ẍ = u + d
//!   with |d| ≤ D the sufficient conditions are r₂ > D and r₁ − r₂ > D. Our rule spends the
//!   authority so as to maximize min(r₂, r₁ − r₂) under r₁ + r₂ = U: r₁ = 2U/3, r₂ = U/3. The
//!   conditions then hold iff D/(K·U) < 1/3.
//! - **Super-twisting** on s = e + c·w: u = sat(−k₁|s|^½·sign(s) + v), v̇ = −k₂·sign(s)
//!   (Levant 1998, "Robust exact differentiation via sliding mode technique"; the gains
//!   k₁ = 1.5√L, k₂ = 1.1·L recommended there for ṡ = ũ + φ, |φ̇| ≤ L). Here ṡ = b·u + φ with
//!   b = c·K/m and |φ̇| ≲ |ẍ| ≤ L, so k₁ = 1.5√L/b \[V/√m\] and k₂ = 1.1·L/b \[V/s\]. Anti-windup:
//!   v is clamped to ±U and frozen while the output saturates in the direction it integrates.
//! - **First-order SM** u = −U·sign(e + c·w) on the linear surface: the sliding mode exists
//!   along the whole surface when c·(K·U − D)/m > |w|; with the velocity reachable over a step
//!   Δ at full authority, v_max = √(Δ·(K·U − D)/m), the rule is c = m·v_max/(K·U − D)
//!   (derived, the reaching condition σ·σ̇ < 0 of Utkin 1992); 0.0705 s for the voice coil.
//! - **PD/PID** u = sat(−k_p·e − k_d·w − k_i·∫e): critically damped closed-loop poles at
//!   −ω_n of m·ẍ = K·u, k_p = m·ω_n²/K, k_d = 2m·ω_n/K, with ω_n = 1/(10·μ), a decade below
//!   the actuator pole (the usual separation rule, e.g. Åström & Murray, *Feedback Systems*,
//!   2008, §12). k_i = 0 by default (PD); with k_i > 0 the integral has the same anti-windup
//!   as super-twisting.

use super::{check_amplitude, sigma_of, Branch, Controller, Step};
use crate::error::{check, check_relative, Param, ParamError};
use crate::lanes::{Lanes, Pack};
use crate::math::sign;
use crate::real::{cast, Real};
use crate::surface::Surface;

#[inline(always)]
fn saturate<F: Lanes>(u: F, limit: F) -> (F, F::Mask) {
    let (high, low) = (u.is_gt(limit), u.is_lt(-limit));
    (
        F::select(high, limit, F::select(low, -limit, u)),
        high | low,
    )
}

/// The step record of a continuous law: `state` (the integral) is reported as σ_M.
#[inline(always)]
fn continuous<F: Lanes>(u: F, sat: F::Mask, e: F, w: F, sigma: F, state: F) -> Step<F> {
    Step {
        u_sm: u,
        e,
        w,
        sigma,
        sigma_m: state,
        branch: F::select_branch(
            sat,
            F::branch(Branch::Saturated),
            F::branch(Branch::Continuous),
        ),
        sigma_m_updated: F::mask(false),
        valid: F::mask(true),
    }
}

#[inline(always)]
fn finite_inputs<F: Lanes>(e: F, w: F) -> F::Mask {
    e.is_finite() & w.is_finite()
}

/// Every field of a parameter struct in every lane.
macro_rules! splat {
    ($t:ident { $($f:ident),* }, $src:expr) => {
        $t { $($f: Pack::splat($src.$f)),* }
    };
}

/// Twisting parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct TwistingParams<F = f64> {
    /// Saturation U \[V\] > 0.
    pub amplitude: F,
    /// r₁ \[V\] > r₂.
    pub r1: F,
    /// r₂ \[V\] > 0.
    pub r2: F,
}

impl<F: Real> TwistingParams<F> {
    /// The default rule: r₁ = 2U/3, r₂ = U/3.
    pub fn rule(amplitude: F) -> Self {
        Self {
            amplitude,
            r1: F::of(2.0) * amplitude / F::of(3.0),
            r2: amplitude / F::of(3.0),
        }
    }
}

/// Twisting controller.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Twisting<F: Lanes = f64> {
    p: TwistingParams<F>,
}

impl<F: Real> Twisting<F> {
    /// Validates r₁ > r₂ > 0 and U > 0.
    pub fn new(p: TwistingParams<F>) -> Result<Self, ParamError> {
        check_amplitude(p.amplitude)?;
        check(Param::R2, p.r2, "(0, r1)", |v| v > F::ZERO)?;
        check_relative(Param::R1, p.r1, "(r2, inf)", Param::R2, p.r2, |v| v > p.r2)?;
        Ok(Self { p })
    }

    /// The parameters the controller was built from.
    pub fn params(&self) -> TwistingParams<F> {
        self.p
    }

    /// The same controller in another float type (parameters rounded and validated).
    pub fn cast<G: Real>(&self) -> Result<Twisting<G>, ParamError> {
        Twisting::new(TwistingParams {
            amplitude: cast(self.p.amplitude),
            r1: cast(self.p.r1),
            r2: cast(self.p.r2),
        })
    }

    /// The same controller for L runs side by side.
    pub fn lanes<const L: usize>(&self) -> Twisting<Pack<F, L>> {
        Twisting {
            p: splat!(TwistingParams { amplitude, r1, r2 }, self.p),
        }
    }
}

impl<F: Lanes> Controller<F> for Twisting<F> {
    #[inline(always)]
    fn update(&mut self, e: F, w: F) -> Step<F> {
        let (u, sat) = saturate(-self.p.r1 * sign(e) - self.p.r2 * sign(w), self.p.amplitude);
        let relay = F::select_branch(
            u.is_eq(F::ZERO),
            F::branch(Branch::Off),
            F::branch(Branch::On),
        );
        let step = Step {
            u_sm: u,
            e,
            w,
            sigma: e,
            sigma_m: F::ZERO,
            branch: F::select_branch(sat, F::branch(Branch::Saturated), relay),
            sigma_m_updated: F::mask(false),
            valid: F::mask(true),
        };
        Step::select(finite_inputs(e, w), step, Step::invalid(e, w, F::ZERO))
    }
    fn reset(&mut self) {}
    fn amplitude(&self) -> F {
        self.p.amplitude
    }
}

/// Super-twisting parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct SuperTwistingParams<F = f64> {
    /// Saturation U \[V\] > 0.
    pub amplitude: F,
    /// k₁ \[V/√m\] > 0.
    pub k1: F,
    /// k₂ \[V/s\] > 0.
    pub k2: F,
    /// Surface slope c \[s\] ≥ 0 of s = e + c·w.
    pub slope: F,
    /// Sampling rate f_s \[Hz\] > 0 (the integral is advanced by 1/f_s per step).
    pub rate: F,
}

impl<F: Real> SuperTwistingParams<F> {
    /// The default rule (module docs) for mass m \[kg\], gain K \[N/V\], bound D \[N\].
    pub fn rule(amplitude: F, slope: F, mass: F, gain: F, bound: F, rate: F) -> Self {
        let l = (gain * amplitude + bound) / mass;
        let b = slope * gain / mass;
        Self {
            amplitude,
            k1: F::of(1.5) * l.sqrt() / b,
            k2: F::of(1.1) * l / b,
            slope,
            rate,
        }
    }
}

/// Super-twisting controller with its integral state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SuperTwisting<F: Lanes = f64> {
    p: SuperTwistingParams<F>,
    surface: Surface<F>,
    ts: F,
    v: F,
}

impl<F: Real> SuperTwisting<F> {
    /// Validates the gains, slope and rate.
    pub fn new(p: SuperTwistingParams<F>) -> Result<Self, ParamError> {
        check_amplitude(p.amplitude)?;
        // the slope first: the gain rules divide by it
        let surface = Surface::linear(p.slope)?;
        check(Param::K1, p.k1, "(0, inf)", |v| v > F::ZERO)?;
        check(Param::K2, p.k2, "(0, inf)", |v| v > F::ZERO)?;
        let rate = check(Param::Rate, p.rate, "(0, inf)", |v| v > F::ZERO)?;
        Ok(Self {
            surface,
            p,
            ts: F::ONE / rate,
            v: F::ZERO,
        })
    }

    /// The parameters the controller was built from.
    pub fn params(&self) -> SuperTwistingParams<F> {
        self.p
    }

    /// The same controller, fresh, in another float type (parameters rounded and validated).
    pub fn cast<G: Real>(&self) -> Result<SuperTwisting<G>, ParamError> {
        SuperTwisting::new(SuperTwistingParams {
            amplitude: cast(self.p.amplitude),
            k1: cast(self.p.k1),
            k2: cast(self.p.k2),
            slope: cast(self.p.slope),
            rate: cast(self.p.rate),
        })
    }

    /// The same controller for L runs side by side, each in this controller's state.
    pub fn lanes<const L: usize>(&self) -> SuperTwisting<Pack<F, L>> {
        SuperTwisting {
            p: splat!(
                SuperTwistingParams {
                    amplitude,
                    k1,
                    k2,
                    slope,
                    rate
                },
                self.p
            ),
            surface: self.surface.lanes(),
            ts: Pack::splat(self.ts),
            v: Pack::splat(self.v),
        }
    }
}

impl<F: Lanes> Controller<F> for SuperTwisting<F> {
    #[inline(always)]
    fn update(&mut self, e: F, w: F) -> Step<F> {
        let (s, valid) = sigma_of(&self.surface, e, w);
        let raw = -self.p.k1 * s.abs().sqrt() * sign(s) + self.v;
        let (u, sat) = saturate(raw, self.p.amplitude);
        // conditional integration: not while saturated in the direction of integration
        let dv = -self.p.k2 * sign(s) * self.ts;
        let integrate = valid & !(sat & (dv * raw).is_gt(F::ZERO));
        let next = (self.v + dv).clamp(-self.p.amplitude, self.p.amplitude);
        self.v = F::select(integrate, next, self.v);
        Step::select(
            valid,
            continuous(u, sat, e, w, s, self.v),
            Step::invalid(e, w, F::ZERO),
        )
    }
    fn reset(&mut self) {
        self.v = F::ZERO;
    }
    fn amplitude(&self) -> F {
        self.p.amplitude
    }
}

/// First-order SM parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Smc1Params<F = f64> {
    /// Amplitude U \[V\] > 0.
    pub amplitude: F,
    /// Surface slope c \[s\] ≥ 0.
    pub slope: F,
}

impl<F: Real> Smc1Params<F> {
    /// The default rule c = m·v_max/(K·U − D), v_max = √(Δ·(K·U − D)/m) for a step Δ \[m\].
    pub fn rule(amplitude: F, mass: F, gain: F, bound: F, step: F) -> Self {
        let a = (gain * amplitude - bound).max(F::MIN_POSITIVE);
        let vmax = (step.abs() * a / mass).sqrt();
        Self {
            amplitude,
            slope: mass * vmax / a,
        }
    }
}

/// First-order SM on the linear surface σ = e + c·w.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Smc1<F: Lanes = f64> {
    u: F,
    surface: Surface<F>,
}

impl<F: Real> Smc1<F> {
    /// Validates U and c.
    pub fn new(p: Smc1Params<F>) -> Result<Self, ParamError> {
        Ok(Self {
            u: check_amplitude(p.amplitude)?,
            surface: Surface::linear(p.slope)?,
        })
    }

    /// The parameters the controller was built from.
    pub fn params(&self) -> Smc1Params<F> {
        Smc1Params {
            amplitude: self.u,
            slope: match self.surface {
                Surface::Linear { slope } => slope,
                // `new` builds the linear surface only
                Surface::Terminal { .. } | Surface::Position => F::ZERO,
            },
        }
    }

    /// The same controller in another float type (parameters rounded and validated).
    pub fn cast<G: Real>(&self) -> Result<Smc1<G>, ParamError> {
        Ok(Smc1 {
            u: check_amplitude(cast(self.u))?,
            surface: self.surface.cast().validate()?,
        })
    }

    /// The same controller for L runs side by side.
    pub fn lanes<const L: usize>(&self) -> Smc1<Pack<F, L>> {
        Smc1 {
            u: Pack::splat(self.u),
            surface: self.surface.lanes(),
        }
    }
}

impl<F: Lanes> Controller<F> for Smc1<F> {
    #[inline(always)]
    fn update(&mut self, e: F, w: F) -> Step<F> {
        let (s, valid) = sigma_of(&self.surface, e, w);
        let g = sign(s);
        let step = Step {
            u_sm: -self.u * g,
            e,
            w,
            sigma: s,
            sigma_m: F::ZERO,
            branch: F::select_branch(
                g.is_eq(F::ZERO),
                F::branch(Branch::Off),
                F::branch(Branch::On),
            ),
            sigma_m_updated: F::mask(false),
            valid: F::mask(true),
        };
        Step::select(valid, step, Step::invalid(e, w, F::ZERO))
    }
    fn reset(&mut self) {}
    fn amplitude(&self) -> F {
        self.u
    }
}

/// PD/PID parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct PidParams<F = f64> {
    /// Saturation U \[V\] > 0.
    pub amplitude: F,
    /// k_p \[V/m\] ≥ 0.
    pub kp: F,
    /// k_d \[V·s/m\] ≥ 0.
    pub kd: F,
    /// k_i \[V/(m·s)\] ≥ 0 (0: PD).
    pub ki: F,
    /// Sampling rate f_s \[Hz\] > 0.
    pub rate: F,
}

impl<F: Real> PidParams<F> {
    /// The default rule: critically damped poles at −ω_n, ω_n = 1/(10·μ), k_i = 0.
    pub fn rule(amplitude: F, mass: F, gain: F, lag: F, rate: F) -> Self {
        let wn = if lag > F::ZERO {
            F::ONE / (F::of(10.0) * lag)
        } else {
            rate / F::of(100.0)
        };
        Self {
            amplitude,
            kp: mass * wn * wn / gain,
            kd: F::of(2.0) * mass * wn / gain,
            ki: F::ZERO,
            rate,
        }
    }
}

/// Saturated PD/PID with a conditionally integrated, clamped integral.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pid<F: Lanes = f64> {
    p: PidParams<F>,
    ts: F,
    integral: F,
}

impl<F: Real> Pid<F> {
    /// Validates the gains and rate.
    pub fn new(p: PidParams<F>) -> Result<Self, ParamError> {
        check_amplitude(p.amplitude)?;
        check(Param::Kp, p.kp, "[0, inf)", |v| v >= F::ZERO)?;
        check(Param::Kd, p.kd, "[0, inf)", |v| v >= F::ZERO)?;
        check(Param::Ki, p.ki, "[0, inf)", |v| v >= F::ZERO)?;
        let rate = check(Param::Rate, p.rate, "(0, inf)", |v| v > F::ZERO)?;
        Ok(Self {
            p,
            ts: F::ONE / rate,
            integral: F::ZERO,
        })
    }

    /// The parameters the controller was built from.
    pub fn params(&self) -> PidParams<F> {
        self.p
    }

    /// The same controller, fresh, in another float type (parameters rounded and validated).
    pub fn cast<G: Real>(&self) -> Result<Pid<G>, ParamError> {
        Pid::new(PidParams {
            amplitude: cast(self.p.amplitude),
            kp: cast(self.p.kp),
            kd: cast(self.p.kd),
            ki: cast(self.p.ki),
            rate: cast(self.p.rate),
        })
    }

    /// The same controller for L runs side by side, each in this controller's state.
    pub fn lanes<const L: usize>(&self) -> Pid<Pack<F, L>> {
        Pid {
            p: splat!(
                PidParams {
                    amplitude,
                    kp,
                    kd,
                    ki,
                    rate
                },
                self.p
            ),
            ts: Pack::splat(self.ts),
            integral: Pack::splat(self.integral),
        }
    }
}

impl<F: Lanes> Controller<F> for Pid<F> {
    #[inline(always)]
    fn update(&mut self, e: F, w: F) -> Step<F> {
        let raw = -self.p.kp * e - self.p.kd * w - self.p.ki * self.integral;
        let valid = finite_inputs(e, w) & raw.is_finite();
        let invalid = Step::invalid(e, w, self.integral);
        let (u, sat) = saturate(raw, self.p.amplitude);
        let next = self.integral + e * self.ts;
        // anti-windup: integrate only when it does not push further into saturation,
        // and keep the integral's contribution within ±U
        let pushes = sat & (-self.p.ki * e * raw).is_gt(F::ZERO);
        let integrate = valid & self.p.ki.is_gt(F::ZERO) & !pushes & next.is_finite();
        let lim = self.p.amplitude / self.p.ki;
        self.integral = F::select(integrate, next.clamp(-lim, lim), self.integral);
        Step::select(valid, continuous(u, sat, e, w, e, self.integral), invalid)
    }
    fn reset(&mut self) {
        self.integral = F::ZERO;
    }
    fn amplitude(&self) -> F {
        self.p.amplitude
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{
        Pid, PidParams, Smc1, Smc1Params, SuperTwisting, SuperTwistingParams, Twisting,
        TwistingParams,
    };

    /// The ideal double integrator ẍ = g·u + d at rate 1/h with exact w = ẋ; returns the time
    /// after which |x| ≤ tol and |ẋ| ≤ tol_v for the rest of `t_end` (None if never).
    #[allow(clippy::too_many_arguments)]
    fn converge(
        c: &mut impl Controller,
        x0: f64,
        v0: f64,
        d: f64,
        h: f64,
        t_end: f64,
        tol: f64,
        tol_v: f64,
    ) -> (Option<f64>, f64) {
        let (mut x, mut v) = (x0, v0);
        let mut last_out = Some(0.0);
        let n = (t_end / h) as usize;
        let mut umax: f64 = 0.0;
        for k in 0..n {
            let u = c.update(x, v).u_sm;
            umax = umax.max(u.abs());
            let a = u + d;
            x += v * h + 0.5 * a * h * h;
            v += a * h;
            if x.abs() > tol || v.abs() > tol_v {
                last_out = Some((k + 1) as f64 * h);
            }
        }
        let settled = if last_out.unwrap_or(0.0) < t_end - 10.0 * h {
            last_out
        } else {
            None
        };
        (settled, umax)
    }

    #[test]
    fn twisting_converges_in_finite_time_with_homogeneous_scaling() {
        // r₂ = 0.4 > D = 0.1, r₁ − r₂ = 0.5 > D: the conditions hold
        let p = TwistingParams {
            amplitude: 1.0,
            r1: 0.9,
            r2: 0.4,
        };
        let mut times = std::vec::Vec::new();
        for &(x0, v0) in &[(1.0, 0.0), (-1.0, 0.5), (0.5, -1.0), (4.0, 0.0)] {
            let mut c = Twisting::new(p).unwrap();
            let (t, umax) = converge(&mut c, x0, v0, 0.1, 1e-5, 40.0, 1e-4, 1e-2);
            assert!(umax <= 1.0);
            times.push(t.unwrap_or_else(|| panic!("twisting from ({x0}, {v0}) converges")));
        }
        // finite-time homogeneity (degree −1): T(λ²x₀, λv₀) ≈ λ·T(x₀, v₀) for the part of the
        // motion above the tolerance; from 1 to 4 (λ = 2) the time about doubles, whereas an
        // exponential law would add a constant ln 4 / rate
        let ratio = times[3] / times[0];
        assert!(
            ratio > 1.6 && ratio < 2.2,
            "T(4)/T(1) = {ratio} ({times:?})"
        );
    }

    #[test]
    fn super_twisting_converges_in_finite_time() {
        // relative degree one: ṡ = u + d with d = 0.2·sin t (|ḋ| ≤ L = 0.2); gains 1.5√L…
        // chosen with margin: k₁ = 1.5, k₂ = 1.1
        let p = SuperTwistingParams {
            amplitude: 10.0,
            k1: 1.5,
            k2: 1.1,
            slope: 0.0,
            rate: 1e5,
        };
        let mut times = std::vec::Vec::new();
        for &s0 in &[1.0, -1.0, 4.0] {
            let mut c = SuperTwisting::new(p).unwrap();
            let (mut s, h) = (s0, 1e-5);
            let mut last_out = 0.0;
            for k in 0..(30.0 / h) as usize {
                let t = k as f64 * h;
                let u = c.update(s, 0.0).u_sm;
                assert!(u.abs() <= 10.0);
                s += (u + 0.2 * libm::sin(t)) * h;
                if s.abs() > 1e-4 {
                    last_out = t;
                }
            }
            assert!(last_out < 29.0, "super-twisting from {s0} converges");
            times.push(last_out);
        }
        let ratio = times[2] / times[0];
        assert!(
            ratio > 1.4 && ratio < 2.6,
            "T(4)/T(1) = {ratio} ({times:?})"
        );
    }

    #[test]
    fn smc1_slides_with_exponential_decay() {
        // ẍ = u, |u| = 1, c = 0.5 s: after reaching σ = 0, e(t) = e_r·exp(−(t − t_r)/c)
        let mut c = Smc1::new(Smc1Params {
            amplitude: 1.0,
            slope: 0.5,
        })
        .unwrap();
        let (mut x, mut v, h) = (0.2f64, 0.0f64, 1e-5);
        let mut samples = std::vec::Vec::new();
        for k in 0..(4.0 / h) as usize {
            let u = c.update(x, v).u_sm;
            x += v * h + 0.5 * u * h * h;
            v += u * h;
            if k % 10_000 == 0 {
                samples.push((k as f64 * h, x));
            }
        }
        // from t = 1.5 s on it slides: the log-slope is −1/c = −2 per second
        let pts: std::vec::Vec<(f64, f64)> = samples
            .into_iter()
            .filter(|&(t, x)| t >= 1.5 && x.abs() > 1e-9)
            .collect();
        let slopes: std::vec::Vec<f64> = pts
            .windows(2)
            .map(|w| (w[1].1.abs().ln() - w[0].1.abs().ln()) / (w[1].0 - w[0].0))
            .collect();
        for s in &slopes {
            // chattering of the relay at 1e5 Hz perturbs σ by ~h·|u| = 1e-5: below 1 % here
            assert!((s + 2.0).abs() < 0.02, "log-slope {s} ({slopes:?})");
        }
    }

    #[test]
    fn smc1_rule() {
        // the voice coil: D = 1 N, U = 0.8 V, a 15 mm step
        let p = Smc1Params::rule(0.8, 0.538, 3.28, 1.0, 0.015);
        let a: f64 = 3.28 * 0.8 - 1.0;
        let vmax = (0.015 * a / 0.538).sqrt();
        assert!((p.slope - 0.538 * vmax / a).abs() < 1e-15);
        assert!((p.slope - 0.0705).abs() < 1e-4, "{}", p.slope);
    }

    #[test]
    fn pd_has_its_designed_critically_damped_poles() {
        // m·ẍ = K·u with u unsaturated: x(t) = x₀(1 + ω_n t)e^{−ω_n t}
        let (m, k, lag) = (0.538, 3.28, 0.0012);
        let p = PidParams {
            amplitude: 1e9,
            ..PidParams::rule(1e9, m, k, lag, 1e6)
        };
        let wn = 1.0 / (10.0 * lag);
        assert!((p.kp - m * wn * wn / k).abs() < 1e-9 && (p.kd - 2.0 * m * wn / k).abs() < 1e-12);
        let mut c = Pid::new(p).unwrap();
        let (mut x, mut v, h) = (1e-3f64, 0.0f64, 1e-6f64);
        let mut worst: f64 = 0.0;
        for n in 1..=100_000usize {
            let u = c.update(x, v).u_sm;
            let a = k * u / m;
            x += v * h + 0.5 * a * h * h;
            v += a * h;
            let t = n as f64 * h;
            let exact = 1e-3 * (1.0 + wn * t) * (-wn * t).exp();
            worst = worst.max((x - exact).abs());
        }
        // the sampled loop lags the continuous one by ~h/2: error O(ω_n·h) ≈ 1e-4 relative
        assert!(worst < 1e-3 * 1e-3, "max deviation {worst}");
    }

    #[test]
    fn pid_integral_removes_a_constant_disturbance_without_windup() {
        let mut c = Pid::new(PidParams {
            amplitude: 1.0,
            kp: 20.0,
            kd: 8.0,
            ki: 20.0,
            rate: 1e4,
        })
        .unwrap();
        let (mut x, mut v, h) = (0.5f64, 0.0f64, 1e-4f64);
        for _ in 0..200_000 {
            let u = c.update(x, v).u_sm;
            assert!(u.abs() <= 1.0);
            let a = u + 0.3;
            x += v * h + 0.5 * a * h * h;
            v += a * h;
        }
        assert!(x.abs() < 1e-6, "integral action: x = {x}");
    }

    #[test]
    fn validation() {
        assert_eq!(
            Twisting::new(TwistingParams {
                amplitude: 1.0,
                r1: 0.3,
                r2: 0.4
            })
            .unwrap_err()
            .param,
            "r1"
        );
        assert_eq!(
            Twisting::new(TwistingParams {
                amplitude: 1.0,
                r1: 0.3,
                r2: 0.0
            })
            .unwrap_err()
            .param,
            "r2"
        );
        assert_eq!(
            SuperTwisting::new(SuperTwistingParams {
                k1: -1.0,
                ..SuperTwistingParams::rule(0.8, 0.07, 0.538, 3.28, 1.0, 1e4)
            })
            .unwrap_err()
            .param,
            "k1"
        );
        assert_eq!(
            SuperTwisting::new(SuperTwistingParams {
                k2: f64::NAN,
                ..SuperTwistingParams::rule(0.8, 0.07, 0.538, 3.28, 1.0, 1e4)
            })
            .unwrap_err()
            .param,
            "k2"
        );
        assert_eq!(
            SuperTwisting::new(SuperTwistingParams {
                slope: -1.0,
                ..SuperTwistingParams::rule(0.8, 0.07, 0.538, 3.28, 1.0, 1e4)
            })
            .unwrap_err()
            .param,
            "slope"
        );
        assert_eq!(
            Smc1::new(Smc1Params {
                amplitude: 0.0,
                slope: 0.1
            })
            .unwrap_err()
            .param,
            "amplitude"
        );
        assert_eq!(
            Pid::new(PidParams {
                kd: -1.0,
                ..PidParams::rule(0.8, 0.538, 3.28, 0.0012, 1e4)
            })
            .unwrap_err()
            .param,
            "kd"
        );
        assert_eq!(
            Pid::new(PidParams {
                rate: 0.0,
                ..PidParams::rule(0.8, 0.538, 3.28, 0.0012, 1e4)
            })
            .unwrap_err()
            .param,
            "rate"
        );
        let pd = PidParams::rule(0.8, 0.538, 3.28, 0.0012, 1e4);
        assert_eq!(
            Pid::new(PidParams { kp: f64::NAN, ..pd })
                .unwrap_err()
                .param,
            "kp"
        );
        assert_eq!(
            Pid::new(PidParams { ki: -1.0, ..pd }).unwrap_err().param,
            "ki"
        );
        assert_eq!(
            Pid::new(PidParams {
                amplitude: -1.0,
                ..pd
            })
            .unwrap_err()
            .param,
            "amplitude"
        );
        let st = SuperTwistingParams::rule(0.8, 0.07, 0.538, 3.28, 1.0, 1e4);
        assert_eq!(
            SuperTwisting::new(SuperTwistingParams {
                rate: f64::INFINITY,
                ..st
            })
            .unwrap_err()
            .param,
            "rate"
        );
        assert_eq!(
            Twisting::new(TwistingParams {
                amplitude: f64::NAN,
                r1: 0.5,
                r2: 0.2
            })
            .unwrap_err()
            .param,
            "amplitude"
        );
    }
}
