//! Controllers behind one interface (docs/model.md §7).
//!
//! A [`Controller`] takes one sample of the regulation error e \[m\] and the velocity estimate
//! w \[m/s\] and returns a [`Step`]. [`ControlLoop`] puts the [`VelocityEstimator`] in front, so
//! a rig (or the simulation) feeds only the measured error. [`AnyController`] is the closed set
//! of controllers as an enum: static dispatch, no allocation, `Copy`.

mod es_sosmc;
mod peers;
mod sosmc;
mod tsm;

pub use es_sosmc::{EsSosmc, EsSosmcParams};
pub use peers::{
    Pid, PidParams, Smc1, Smc1Params, SuperTwisting, SuperTwistingParams, Twisting, TwistingParams,
};
pub use sosmc::{Sosmc, SosmcParams};
pub use tsm::{Tsm, TsmParams};

use crate::detector::{Detector, DetectorKind};
use crate::error::{check, Param, ParamError};
use crate::estimator::{EstimatorParams, VelocityEstimator};
use crate::lanes::{Lanes, Pack};
use crate::math::sign;
use crate::real::Real;
use crate::surface::Surface;

/// Which part of a control law produced the output.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Branch {
    /// Full amplitude, |u_sm| = U (γ = 1 for SOSMC).
    On,
    /// SOSMC's modulated branch, γ = γ*.
    Modulated,
    /// Control off, u_sm = 0 (ES-SOSMC's zero band, or σ exactly on the switching line).
    Off,
    /// The initializing phase (eq. (13)) before the first extremum.
    Init,
    /// The sample was rejected (non-finite input or overflow): u_sm = 0, states kept.
    Invalid,
    /// A continuous law (super-twisting, PD/PID) inside its limits.
    Continuous,
    /// A law whose output was clipped to ±U.
    Saturated,
}

impl Branch {
    /// The branch as a small integer: on 0, modulated 1, off 2, init 3, invalid 4,
    /// continuous 5, saturated 6 (the `SMC_BRANCH_*` codes of the C header, for logs and
    /// firmware that carry the branch as a number).
    pub const fn code(self) -> i32 {
        match self {
            Self::On => 0,
            Self::Modulated => 1,
            Self::Off => 2,
            Self::Init => 3,
            Self::Invalid => 4,
            Self::Continuous => 5,
            Self::Saturated => 6,
        }
    }

    /// Every branch, in code order.
    pub const ALL: [Branch; 7] = [
        Self::On,
        Self::Modulated,
        Self::Off,
        Self::Init,
        Self::Invalid,
        Self::Continuous,
        Self::Saturated,
    ];

    /// The branch of a [`Branch::code`] (from a firmware's answer or a log); `None` for a
    /// number that is no branch's code.
    pub fn from_code(code: i32) -> Option<Self> {
        Self::ALL.into_iter().find(|b| b.code() == code)
    }

    /// A short lower-case name, for traces and reports.
    pub fn name(self) -> &'static str {
        match self {
            Self::On => "on",
            Self::Modulated => "modulated",
            Self::Off => "off",
            Self::Init => "init",
            Self::Invalid => "invalid",
            Self::Continuous => "continuous",
            Self::Saturated => "saturated",
        }
    }
}

/// What one controller step did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Step<F: Lanes = f64> {
    /// The sliding-mode control u_sm \[V\]; always finite with |u_sm| ≤ U.
    pub u_sm: F,
    /// The error used, e \[m\].
    pub e: F,
    /// The velocity estimate used, w \[m/s\] (NaN on an invalid sample).
    pub w: F,
    /// The sliding variable σ \[m\] (NaN on an invalid sample).
    pub sigma: F,
    /// The last extreme value σ_M \[m\] (0 for controllers that do not use it).
    pub sigma_m: F,
    /// Which branch fired.
    pub branch: F::Branch,
    /// `true` when an extremum of σ was detected at this sample.
    pub sigma_m_updated: F::Mask,
    /// `false` when the sample was rejected.
    pub valid: F::Mask,
}

impl<F: Lanes> Step<F> {
    /// The record of a rejected sample: u_sm = 0, σ_M kept.
    #[inline(always)]
    pub fn invalid(e: F, w: F, sigma_m: F) -> Self {
        Self {
            u_sm: F::ZERO,
            e,
            w,
            sigma: F::NAN,
            sigma_m,
            branch: F::branch(Branch::Invalid),
            sigma_m_updated: F::mask(false),
            valid: F::mask(false),
        }
    }

    /// `self` in the lanes where `m` holds, `other` elsewhere.
    #[inline(always)]
    pub fn select(m: F::Mask, a: Self, b: Self) -> Self {
        Self {
            u_sm: F::select(m, a.u_sm, b.u_sm),
            e: F::select(m, a.e, b.e),
            w: F::select(m, a.w, b.w),
            sigma: F::select(m, a.sigma, b.sigma),
            sigma_m: F::select(m, a.sigma_m, b.sigma_m),
            branch: F::select_branch(m, a.branch, b.branch),
            sigma_m_updated: (m & a.sigma_m_updated) | (!m & b.sigma_m_updated),
            valid: (m & a.valid) | (!m & b.valid),
        }
    }
}

impl<F: Real> Step<F> {
    /// The same record in another float type (each number converted through `f64`: exact
    /// widening `f32` → `f64`, correctly rounded narrowing).
    #[inline(always)]
    pub fn cast<G: Real>(self) -> Step<G> {
        Step {
            u_sm: crate::real::cast(self.u_sm),
            e: crate::real::cast(self.e),
            w: crate::real::cast(self.w),
            sigma: crate::real::cast(self.sigma),
            sigma_m: crate::real::cast(self.sigma_m),
            branch: self.branch,
            sigma_m_updated: self.sigma_m_updated,
            valid: self.valid,
        }
    }
}

/// The interface every controller implements; the simulation and bindings drive it.
///
/// `F` is the float the controller computes in (`f64` by default, so `impl Controller for X`
/// is the f64 interface).
pub trait Controller<F: Lanes = f64> {
    /// One control step from the error e \[m\] and the velocity estimate w \[m/s\].
    /// Never panics, never allocates; any input, finite or not, gives a finite |u_sm| ≤ U.
    fn update(&mut self, e: F, w: F) -> Step<F>;
    /// Back to the state before the first sample.
    fn reset(&mut self);
    /// The maximal output amplitude U \[V\].
    fn amplitude(&self) -> F;
}

/// Validates an amplitude U > 0 \[V\].
pub(crate) fn check_amplitude<F: Real>(u: F) -> Result<F, ParamError> {
    check(Param::Amplitude, u, "(0, inf)", |v| v > F::ZERO)
}

/// σ from (e, w), or `None` when the inputs or σ are non-finite.
#[inline(always)]
pub(crate) fn sigma_of<F: Lanes>(surface: &Surface<F>, e: F, w: F) -> (F, F::Mask) {
    let s = surface.eval(e, w);
    (s, e.is_finite() & w.is_finite() & s.is_finite())
}

/// σ_M tracking and the initializing phase shared by SOSMC and ES-SOSMC.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Extremum<F: Lanes = f64> {
    detector: Detector<F>,
    init_phase: bool,
    in_init: F::Mask,
    sigma0: F,
    started: F::Mask,
}

impl<F: Real> Extremum<F> {
    pub(crate) fn new(kind: DetectorKind<F>, init_phase: bool) -> Result<Self, ParamError> {
        Ok(Self {
            detector: Detector::new(kind)?,
            init_phase,
            in_init: init_phase,
            sigma0: F::ZERO,
            started: false,
        })
    }

    pub(crate) fn lanes<const L: usize>(&self) -> Extremum<Pack<F, L>> {
        Extremum {
            detector: self.detector.lanes(),
            init_phase: self.init_phase,
            in_init: Pack::<F, L>::mask(self.in_init),
            sigma0: Pack::splat(self.sigma0),
            started: Pack::<F, L>::mask(self.started),
        }
    }
}

/// What [`Extremum::track`] found at one sample.
pub(crate) struct Tracked<F: Lanes> {
    /// σ.
    pub sigma: F,
    valid: F::Mask,
    /// σ_M after this sample.
    pub sigma_m: F,
    updated: F::Mask,
    /// The initializing phase is active, with its output's sign sign(σ − σ(0)).
    init: F::Mask,
    init_sign: F,
}

impl<F: Lanes> Tracked<F> {
    /// The step record of the law's output `(v, branch)` at amplitude `u`: the initializing
    /// phase's `−u·sign(σ − σ(0))` while it is active, the invalid record for a rejected
    /// sample.
    #[inline(always)]
    pub(crate) fn step(self, u: F, e: F, w: F, v: F, branch: F::Branch) -> Step<F> {
        let step = Step {
            u_sm: F::select(self.init, -u * self.init_sign, v),
            e,
            w,
            sigma: self.sigma,
            sigma_m: self.sigma_m,
            branch: F::select_branch(self.init, F::branch(Branch::Init), branch),
            sigma_m_updated: self.updated,
            valid: F::mask(true),
        };
        Step::select(self.valid, step, Step::invalid(e, w, self.sigma_m))
    }
}

impl<F: Lanes> Extremum<F> {
    pub(crate) fn reset(&mut self) {
        self.detector.reset();
        self.in_init = F::mask(self.init_phase);
        self.sigma0 = F::ZERO;
        self.started = F::mask(false);
    }

    /// The first half of a σ_M-based law's step: σ from (e, w), σ_M, the initializing phase.
    /// A non-finite σ leaves the state as it was. The law then gives its output from
    /// [`Tracked::sigma`] and [`Tracked::sigma_m`] to [`Tracked::step`].
    #[inline(always)]
    pub(crate) fn track(&mut self, surface: &Surface<F>, e: F, w: F) -> Tracked<F> {
        let (sigma, valid) = sigma_of(surface, e, w);
        let first = valid & !self.started;
        self.started = self.started | valid;
        self.sigma0 = F::select(first, sigma, self.sigma0);
        let d = self.detector.step(sigma, valid);
        self.in_init = self.in_init & !d.updated;
        Tracked {
            sigma,
            valid,
            sigma_m: d.sigma_m,
            updated: d.updated,
            init: self.in_init,
            init_sign: sign(sigma - self.sigma0),
        }
    }
}

/// The closed set of controllers, statically dispatched.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum AnyController<F: Lanes = f64> {
    /// Terminal SM control.
    Tsm(Tsm<F>),
    /// Sub-optimal SM control.
    Sosmc(Sosmc<F>),
    /// Energy-saving sub-optimal SM control.
    EsSosmc(EsSosmc<F>),
    /// Twisting.
    Twisting(Twisting<F>),
    /// Super-twisting.
    SuperTwisting(SuperTwisting<F>),
    /// First-order SM on a linear surface.
    Smc1(Smc1<F>),
    /// Saturated PD/PID.
    Pid(Pid<F>),
}

macro_rules! each {
    ($self:ident, $c:ident => $e:expr) => {
        match $self {
            AnyController::Tsm($c) => $e,
            AnyController::Sosmc($c) => $e,
            AnyController::EsSosmc($c) => $e,
            AnyController::Twisting($c) => $e,
            AnyController::SuperTwisting($c) => $e,
            AnyController::Smc1($c) => $e,
            AnyController::Pid($c) => $e,
        }
    };
}

impl<F: Real> AnyController<F> {
    /// The same controller, fresh, in another float type: every parameter rounded once and
    /// validated again (an error names the parameter that does not survive the rounding).
    pub fn cast<G: Real>(&self) -> Result<AnyController<G>, ParamError> {
        Ok(match self {
            Self::Tsm(c) => AnyController::Tsm(c.cast()?),
            Self::Sosmc(c) => AnyController::Sosmc(c.cast()?),
            Self::EsSosmc(c) => AnyController::EsSosmc(c.cast()?),
            Self::Twisting(c) => AnyController::Twisting(c.cast()?),
            Self::SuperTwisting(c) => AnyController::SuperTwisting(c.cast()?),
            Self::Smc1(c) => AnyController::Smc1(c.cast()?),
            Self::Pid(c) => AnyController::Pid(c.cast()?),
        })
    }
}

impl<F: Real> AnyController<F> {
    /// The same controller for L runs side by side, each in this controller's state.
    pub fn lanes<const L: usize>(&self) -> AnyController<Pack<F, L>> {
        match self {
            Self::Tsm(c) => AnyController::Tsm(c.lanes()),
            Self::Sosmc(c) => AnyController::Sosmc(c.lanes()),
            Self::EsSosmc(c) => AnyController::EsSosmc(c.lanes()),
            Self::Twisting(c) => AnyController::Twisting(c.lanes()),
            Self::SuperTwisting(c) => AnyController::SuperTwisting(c.lanes()),
            Self::Smc1(c) => AnyController::Smc1(c.lanes()),
            Self::Pid(c) => AnyController::Pid(c.lanes()),
        }
    }
}

impl<F: Lanes> Controller<F> for AnyController<F> {
    #[inline(always)]
    fn update(&mut self, e: F, w: F) -> Step<F> {
        each!(self, c => c.update(e, w))
    }

    fn reset(&mut self) {
        each!(self, c => c.reset())
    }

    fn amplitude(&self) -> F {
        each!(self, c => c.amplitude())
    }
}

/// Estimator + controller: feed the measured error, get the step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControlLoop<C, F: Lanes = f64> {
    estimator: VelocityEstimator<F>,
    controller: C,
}

impl<F: Lanes, C: Controller<F>> ControlLoop<C, F> {
    /// One sample of the measured error e_meas = x_meas − x_r \[m\].
    ///
    /// A non-finite measurement is rejected by the estimator; the controller then sees a NaN
    /// velocity and returns its invalid record (u_sm = 0, σ_M kept).
    #[inline(always)]
    pub fn update(&mut self, e_meas: F) -> Step<F> {
        let (w, ok) = self.estimator.step(e_meas);
        self.controller.update(e_meas, F::select(ok, w, F::NAN))
    }

    /// Resets the estimator and the controller.
    pub fn reset(&mut self) {
        self.estimator.reset();
        self.controller.reset();
    }
}

impl<F: Real, C: Controller<F>> ControlLoop<C, F> {
    /// Builds the loop; the estimator parameters are validated.
    pub fn new(estimator: EstimatorParams<F>, controller: C) -> Result<Self, ParamError> {
        Ok(Self {
            estimator: VelocityEstimator::new(estimator)?,
            controller,
        })
    }

    /// The controller.
    pub fn controller(&self) -> &C {
        &self.controller
    }

    /// The estimator's parameters.
    pub fn estimator(&self) -> EstimatorParams<F> {
        self.estimator.params()
    }
}

impl<F: Real> ControlLoop<AnyController<F>, F> {
    /// The same loop for L runs side by side, each in this loop's state: lane i of
    /// `update` computes bit for bit what this loop computes on lane i's error.
    pub fn lanes<const L: usize>(&self) -> ControlLoop<AnyController<Pack<F, L>>, Pack<F, L>> {
        ControlLoop {
            estimator: self.estimator.lanes(),
            controller: self.controller.lanes(),
        }
    }

    /// The same loop, fresh, in another float type (`f64` → `f32` for a single-precision
    /// target): estimator and controller parameters rounded once and validated again.
    pub fn cast<G: Real>(&self) -> Result<ControlLoop<AnyController<G>, G>, ParamError> {
        ControlLoop::new(self.estimator.params().cast(), self.controller.cast()?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{
        AnyController, ControlLoop, EsSosmc, EsSosmcParams, EstimatorParams, Pid, PidParams, Smc1,
        Smc1Params, Sosmc, SosmcParams, SuperTwisting, SuperTwistingParams, Surface, Tsm,
        TsmParams, Twisting, TwistingParams,
    };
    use proptest::prelude::*;

    const U: f64 = 0.8;

    fn surface() -> Surface {
        Surface::terminal(1.2, 0.538, 3.28, U).unwrap()
    }

    fn es(b1: f64, b2: f64, s: Surface) -> EsSosmc {
        EsSosmc::new(
            EsSosmcParams {
                amplitude: U,
                beta1: b1,
                beta2: b2,
                detector: DetectorKind::Sample,
                init_phase: false,
            },
            s,
        )
        .unwrap()
    }

    fn any_f64() -> impl Strategy<Value = f64> {
        prop_oneof![
            4 => -1.0f64..1.0,
            1 => any::<f64>(),
            1 => Just(f64::NAN),
            1 => Just(f64::INFINITY),
            1 => Just(f64::NEG_INFINITY),
            1 => Just(0.0),
        ]
    }

    proptest! {
        #[test]
        fn es_sosmc_output_is_ternary_for_any_input(
            xs in proptest::collection::vec((any_f64(), any_f64()), 1..300),
            init in any::<bool>(), which in 0usize..4)
        {
            let detector = [DetectorKind::Sample, DetectorKind::Hysteresis { epsilon: 1e-3 },
                DetectorKind::Stall { window: 3, band: 1e-3 },
                DetectorKind::Adaptive { gain: 3.0, window: 3, band: 1e-3 }][which];
            let mut c = EsSosmc::new(EsSosmcParams { init_phase: init, detector, ..EsSosmcParams::default() },
                                     surface()).unwrap();
            for (e, w) in xs {
                let s = c.update(e, w);
                prop_assert!(s.u_sm == -U || s.u_sm == 0.0 || s.u_sm == U, "u_sm = {}", s.u_sm);
                prop_assert!(s.sigma_m.is_finite());
            }
        }

        #[test]
        fn every_controller_is_bounded_for_any_measurement(
            xs in proptest::collection::vec(any_f64(), 1..300), gamma in 1.0f64..10.0)
        {
            let params = EstimatorParams::default();
            let mut loops = [
                ControlLoop::new(params, AnyController::Twisting(Twisting::new(TwistingParams::rule(U)).unwrap())).unwrap(),
                ControlLoop::new(params, AnyController::SuperTwisting(SuperTwisting::new(SuperTwistingParams::rule(U, 0.07, 0.538, 3.28, 1.0, 1e4)).unwrap())).unwrap(),
                ControlLoop::new(params, AnyController::Smc1(Smc1::new(Smc1Params { amplitude: U, slope: 0.07 }).unwrap())).unwrap(),
                ControlLoop::new(params, AnyController::Pid(Pid::new(PidParams { ki: 50.0, ..PidParams::rule(U, 0.538, 3.28, 0.0012, 1e4) }).unwrap())).unwrap(),
                ControlLoop::new(params, AnyController::Tsm(Tsm::new(TsmParams { amplitude: U }, surface()).unwrap())).unwrap(),
                ControlLoop::new(params, AnyController::Sosmc(Sosmc::new(SosmcParams { amplitude: U, beta: 0.6, gamma, ..SosmcParams::default() }, surface()).unwrap())).unwrap(),
                ControlLoop::new(params, AnyController::EsSosmc(es(0.85, 0.1, surface()))).unwrap(),
            ];
            for x in xs {
                for l in loops.iter_mut() {
                    let s = l.update(x);
                    prop_assert!(s.u_sm.is_finite() && s.u_sm.abs() <= U, "u_sm = {}", s.u_sm);
                    prop_assert_eq!(s.valid, s.branch != Branch::Invalid);
                }
            }
        }

        #[test]
        fn es_sosmc_with_equal_betas_is_sosmc(
            sigmas in proptest::collection::vec(-1.0f64..1.0, 1..400),
            beta in 0.0f64..0.99,
            hold in proptest::collection::vec(any::<bool>(), 400),
            init in any::<bool>())
        {
            let mut a = EsSosmc::new(EsSosmcParams { amplitude: U, beta1: beta, beta2: beta,
                detector: DetectorKind::Sample, init_phase: init }, Surface::Position).unwrap();
            let mut b = Sosmc::new(SosmcParams { amplitude: U, beta, gamma: 1.0,
                detector: DetectorKind::Sample, init_phase: init }, Surface::Position).unwrap();
            for (i, &s) in sigmas.iter().enumerate() {
                // repeated samples exercise sign(0) and plateaus
                let s = if hold[i] && i > 0 { sigmas[i - 1] } else { s };
                let (x, y) = (a.update(s, 0.0), b.update(s, 0.0));
                prop_assert_eq!(x.u_sm, y.u_sm);
                prop_assert_eq!(x.sigma_m, y.sigma_m);
                prop_assert_eq!(x.sigma_m_updated, y.sigma_m_updated);
            }
        }
    }

    #[test]
    fn every_branch_code_is_distinct_and_decodes_back() {
        for (i, b) in Branch::ALL.into_iter().enumerate() {
            assert_eq!(b.code(), i as i32);
            assert_eq!(Branch::from_code(b.code()), Some(b));
        }
        for bad in [-1, 7, i32::MIN, i32::MAX] {
            assert_eq!(Branch::from_code(bad), None);
        }
    }

    #[test]
    fn invalid_sample_keeps_sigma_m_and_outputs_zero() {
        let mut c = es(0.85, 0.1, Surface::Position);
        c.update(1.0, 0.0);
        c.update(2.0, 0.0);
        c.update(1.5, 0.0); // extremum 2.0 detected
        assert_eq!(c.update(1.4, 0.0).sigma_m, 2.0);
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let s = c.update(bad, 0.0);
            assert_eq!(
                (s.u_sm, s.sigma_m, s.valid, s.branch),
                (0.0, 2.0, false, Branch::Invalid)
            );
            let s = c.update(1.0, bad);
            assert_eq!((s.u_sm, s.sigma_m, s.valid), (0.0, 2.0, false));
        }
        // σ overflow from finite inputs on the terminal surface is rejected too
        let mut t = es(0.85, 0.1, surface());
        let s = t.update(0.0, 1e200);
        assert!(!s.valid);
        assert_eq!(s.u_sm, 0.0);
        assert_eq!(c.update(1.3, 0.0).sigma_m, 2.0);
    }

    #[test]
    fn control_loop_uses_estimated_velocity() {
        let mut l = ControlLoop::new(
            EstimatorParams::default(),
            AnyController::Tsm(Tsm::new(TsmParams { amplitude: U }, surface()).unwrap()),
        )
        .unwrap();
        let s0 = l.update(-0.015);
        assert_eq!((s0.w, s0.sigma, s0.u_sm), (0.0, -0.015, U));
        let s1 = l.update(-0.014);
        assert!(s1.w > 0.0);
        let s = l.update(f64::NAN);
        assert_eq!((s.u_sm, s.valid), (0.0, false));
        l.reset();
        assert_eq!(l.update(-0.015), s0);
        assert_eq!(l.controller().amplitude(), U);
    }

    #[test]
    fn amplitude_validation() {
        assert_eq!(check_amplitude(0.0).unwrap_err().param, "amplitude");
        assert_eq!(
            check_amplitude(f64::NAN).unwrap_err().allowed(),
            "a finite number"
        );
        assert_eq!(Branch::Modulated.name(), "modulated");
    }
}
