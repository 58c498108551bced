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
pub mod math;
pub mod surface;

pub use admissible::{admissible, Inadmissible};
pub use controller::{
    AnyController, Branch, ControlLoop, Controller, EsSosmc, EsSosmcParams, Pid, PidParams, Smc1,
    Smc1Params, Sosmc, SosmcParams, Step, SuperTwisting, SuperTwistingParams, Tsm, TsmParams,
    Twisting, TwistingParams,
};
pub use detector::{Detection, Detector, DetectorKind};
pub use error::ParamError;
pub use estimator::{EstimatorParams, VelocityEstimator};
pub use math::sign;
pub use surface::Surface;
