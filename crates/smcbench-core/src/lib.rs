//! # smcbench-core
//!
//! The code that would run on the rig: sliding surfaces, the velocity estimator, the σ_M
//! extremum detectors and the second-order sliding-mode controllers of the benchmark
//! (TSM, SOSMC, ES-SOSMC), all `no_std`, allocation-free and panic-free.
//!
//! Design rules:
//! - **Config → validated → runtime.** Every parameter struct is checked where a runtime object
//!   is built (`new`/`try_build`): finite first, then range. The hot path (`update`) never sees
//!   an unchecked value and never returns a `Result`.
//! - **One step that cannot fail.** `update` takes one sample and returns a small `Copy`
//!   record ([`controller::Step`]) with the control, σ, σ_M, the branch that fired and whether
//!   σ_M was updated.
//! - **Non-finite input is a missing sample.** A NaN or ±∞ measurement (or one whose velocity
//!   or σ overflows) produces `u_sm = 0`, leaves every internal state untouched (σ_M is kept,
//!   the estimator does not advance) and is flagged with `valid = false` and
//!   [`controller::Branch::Invalid`]. All internal states therefore stay finite forever.
//! - SI units throughout: e \[m\], w \[m/s\], u \[V\], f \[Hz\], t \[s\].
//!
//! ## On a target at 10 kHz
//!
//! Build once (validation happens here), then call `update` in the sampling interrupt:
//!
//! ```
//! use smcbench_core::{AnyController, ControlLoop, EsSosmc, EsSosmcParams, EstimatorParams, Surface};
//!
//! // the paper's terminal surface: δ = α·m/(K·U)
//! let surface = Surface::terminal(1.2, 0.538, 3.28, 0.8).expect("valid surface");
//! let law = EsSosmc::new(EsSosmcParams::default(), surface).expect("valid thresholds");
//! let mut ctl = ControlLoop::new(EstimatorParams { rate: 10_000.0, cutoff: 1_000.0 }, AnyController::EsSosmc(law))
//!     .expect("valid estimator");
//!
//! // in the 10 kHz interrupt: measured position minus reference in, voltage out
//! let x_meas = 0.0;
//! let x_ref = 0.015;
//! let step = ctl.update(x_meas - x_ref);
//! let u = step.u_sm + 1.61; // plus the gravity compensation u_gr
//! assert!(step.u_sm == 0.8 && step.valid); // far below the target: full positive push
//! assert!((u - 2.41).abs() < 1e-12);
//! // a broken sensor reading never produces a wild output
//! assert_eq!(ctl.update(f64::NAN).u_sm, 0.0);
//! ```
//!
//! Equation labels (eq. (12), …) refer to M. Ruderman, "Experimental Benchmarking of
//! Energy-saving Sub-Optimal Sliding Mode Control", IEEE VSS 2024.
#![cfg_attr(not(any(feature = "std", test)), no_std)]

pub mod admissible;
pub mod controller;
pub mod detector;
pub mod error;
pub mod estimator;
pub mod lanes;
pub mod math;
pub mod paper;
pub mod real;
pub mod surface;

pub use admissible::{admissible, Inadmissible};
pub use controller::{Branch, Controller};
pub use error::{Compact, Param, ParamError, Reason};
pub use lanes::{Lanes, Mask, Pack};
pub use math::sign;
pub use real::Real;

/// Declares the crate's concrete names for one float type: `$f = f64` at the crate root,
/// `$f = f32` in [`f32`](crate::f32). Each is a plain alias of the generic type in its module,
/// so `EsSosmc::new(..)`, `Surface::Position` or `Step { .. }` need no type annotation.
macro_rules! instantiate {
    ($f:ty) => {
        /// [`controller::AnyController`](crate::controller::AnyController) in this precision.
        pub type AnyController = $crate::controller::AnyController<$f>;
        /// [`controller::ControlLoop`](crate::controller::ControlLoop) in this precision.
        pub type ControlLoop<C> = $crate::controller::ControlLoop<C, $f>;
        /// [`controller::EsSosmc`](crate::controller::EsSosmc) in this precision.
        pub type EsSosmc = $crate::controller::EsSosmc<$f>;
        /// [`controller::EsSosmcParams`](crate::controller::EsSosmcParams) in this precision.
        pub type EsSosmcParams = $crate::controller::EsSosmcParams<$f>;
        /// [`controller::Pid`](crate::controller::Pid) in this precision.
        pub type Pid = $crate::controller::Pid<$f>;
        /// [`controller::PidParams`](crate::controller::PidParams) in this precision.
        pub type PidParams = $crate::controller::PidParams<$f>;
        /// [`controller::Smc1`](crate::controller::Smc1) in this precision.
        pub type Smc1 = $crate::controller::Smc1<$f>;
        /// [`controller::Smc1Params`](crate::controller::Smc1Params) in this precision.
        pub type Smc1Params = $crate::controller::Smc1Params<$f>;
        /// [`controller::Sosmc`](crate::controller::Sosmc) in this precision.
        pub type Sosmc = $crate::controller::Sosmc<$f>;
        /// [`controller::SosmcParams`](crate::controller::SosmcParams) in this precision.
        pub type SosmcParams = $crate::controller::SosmcParams<$f>;
        /// [`controller::Step`](crate::controller::Step) in this precision.
        pub type Step = $crate::controller::Step<$f>;
        /// [`controller::SuperTwisting`](crate::controller::SuperTwisting) in this precision.
        pub type SuperTwisting = $crate::controller::SuperTwisting<$f>;
        /// [`controller::SuperTwistingParams`](crate::controller::SuperTwistingParams) in this
        /// precision.
        pub type SuperTwistingParams = $crate::controller::SuperTwistingParams<$f>;
        /// [`controller::Tsm`](crate::controller::Tsm) in this precision.
        pub type Tsm = $crate::controller::Tsm<$f>;
        /// [`controller::TsmParams`](crate::controller::TsmParams) in this precision.
        pub type TsmParams = $crate::controller::TsmParams<$f>;
        /// [`controller::Twisting`](crate::controller::Twisting) in this precision.
        pub type Twisting = $crate::controller::Twisting<$f>;
        /// [`controller::TwistingParams`](crate::controller::TwistingParams) in this precision.
        pub type TwistingParams = $crate::controller::TwistingParams<$f>;
        /// [`detector::Detection`](crate::detector::Detection) in this precision.
        pub type Detection = $crate::detector::Detection<$f>;
        /// [`detector::Detector`](crate::detector::Detector) in this precision.
        pub type Detector = $crate::detector::Detector<$f>;
        /// [`detector::DetectorKind`](crate::detector::DetectorKind) in this precision.
        pub type DetectorKind = $crate::detector::DetectorKind<$f>;
        /// [`estimator::EstimatorParams`](crate::estimator::EstimatorParams) in this precision.
        pub type EstimatorParams = $crate::estimator::EstimatorParams<$f>;
        /// [`estimator::VelocityEstimator`](crate::estimator::VelocityEstimator) in this
        /// precision.
        pub type VelocityEstimator = $crate::estimator::VelocityEstimator<$f>;
        /// [`surface::Surface`](crate::surface::Surface) in this precision.
        pub type Surface = $crate::surface::Surface<$f>;
    };
}

instantiate!(f64);

/// The single-precision core: the same controllers, estimator, detectors and surfaces computing
/// in `f32`, under the same names as the `f64` ones at the crate root.
///
/// For MCUs with a single-precision FPU (Cortex-M4F/M7): every operation of
/// [`ControlLoop::update`] is then a hardware `f32` instruction, no software double routine.
///
/// ```
/// use smcbench_core::f32::{AnyController, ControlLoop, EsSosmc, EsSosmcParams, EstimatorParams, Surface};
///
/// let surface = Surface::terminal(1.2, 0.538, 3.28, 0.8).expect("valid surface");
/// let law = EsSosmc::new(EsSosmcParams::default(), surface).expect("valid thresholds");
/// let mut ctl = ControlLoop::new(EstimatorParams::default(), AnyController::EsSosmc(law))
///     .expect("valid estimator");
/// let step = ctl.update(-0.015f32);
/// assert!(step.u_sm == 0.8f32 && step.valid);
/// ```
pub mod f32 {
    pub use crate::controller::{Branch, Controller};
    pub use crate::error::{Param, ParamError, Reason};
    instantiate!(f32);
}
