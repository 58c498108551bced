//! From a validated scenario to the core's runtime objects.

use smcbench_core::{
    AnyController, ControlLoop, DetectorKind, EsSosmc, EsSosmcParams, EstimatorParams, ParamError,
    Sosmc, SosmcParams, Surface, Tsm, TsmParams,
};

use crate::scenario::{ControllerKind, DetectorName, Scenario, SurfaceKind};

/// The sliding surface of a scenario.
pub fn surface(s: &Scenario) -> Result<Surface, ParamError> {
    match s.surface.kind {
        SurfaceKind::Terminal => Surface::terminal(
            s.surface.alpha,
            s.plant.mass,
            s.plant.gain,
            s.controller.amplitude,
        ),
        SurfaceKind::Position => Ok(Surface::Position),
        SurfaceKind::Linear => Surface::linear(s.surface.slope),
    }
}

/// The σ_M detector of a scenario.
pub fn detector(s: &Scenario) -> DetectorKind {
    match s.controller.detector {
        DetectorName::Sample => DetectorKind::Sample,
        DetectorName::Hysteresis => DetectorKind::Hysteresis {
            epsilon: s.controller.hysteresis,
        },
        DetectorName::Stall => DetectorKind::Stall {
            window: stall_window(s),
            band: s.controller.stall_band,
        },
        DetectorName::Adaptive => DetectorKind::Adaptive {
            gain: s.controller.noise_gain,
            window: stall_window(s),
            band: s.controller.stall_band,
        },
    }
}

/// The stall window in samples: round(stall_time·f_s), at least 1.
fn stall_window(s: &Scenario) -> u32 {
    (s.controller.stall_time * s.sensor.rate)
        .round()
        .clamp(1.0, u32::MAX as f64) as u32
}

/// The controller `kind` with the scenario's parameters.
pub fn controller(s: &Scenario, kind: ControllerKind) -> Result<AnyController, ParamError> {
    let surface = surface(s)?;
    let c = &s.controller;
    Ok(match kind {
        ControllerKind::Tsm => AnyController::Tsm(Tsm::new(
            TsmParams {
                amplitude: c.amplitude,
            },
            surface,
        )?),
        ControllerKind::Sosmc => AnyController::Sosmc(Sosmc::new(
            SosmcParams {
                amplitude: c.amplitude,
                beta: c.beta,
                gamma: c.gamma,
                detector: detector(s),
                init_phase: c.init_phase,
            },
            surface,
        )?),
        ControllerKind::EsSosmc => AnyController::EsSosmc(EsSosmc::new(
            EsSosmcParams {
                amplitude: c.amplitude,
                beta1: c.beta1,
                beta2: c.beta2,
                detector: detector(s),
                init_phase: c.init_phase,
            },
            surface,
        )?),
    })
}

/// Estimator + controller for `kind`.
pub fn control_loop(
    s: &Scenario,
    kind: ControllerKind,
) -> Result<ControlLoop<AnyController>, ParamError> {
    ControlLoop::new(
        EstimatorParams {
            rate: s.sensor.rate,
            cutoff: s.estimator.cutoff,
        },
        controller(s, kind)?,
    )
}
