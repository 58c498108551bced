//! From a validated scenario to the core's runtime objects.

use smcbench_core::{
    AnyController, ControlLoop, DetectorKind, EsSosmc, EsSosmcParams, EstimatorParams, ParamError,
    Pid, PidParams, Smc1, Smc1Params, Sosmc, SosmcParams, SuperTwisting, SuperTwistingParams,
    Surface, Tsm, TsmParams, Twisting, TwistingParams,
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

/// The slope c [s] of the linear surface of smc1 and super-twisting: `controller.slope`, or
/// the reaching rule c = m·v_max/(K·U − D) for the scenario's step.
pub fn peer_slope(s: &Scenario) -> f64 {
    s.controller.slope.unwrap_or_else(|| {
        Smc1Params::rule(
            s.controller.amplitude,
            s.plant.mass,
            s.plant.gain,
            s.disturbance.bound,
            s.step_size(),
        )
        .slope
    })
}

/// The controller `kind` with the scenario's parameters (peers' absent gains from their rules).
pub fn controller(s: &Scenario, kind: ControllerKind) -> Result<AnyController, ParamError> {
    let surface = surface(s)?;
    let c = &s.controller;
    let (u, p) = (c.amplitude, &s.plant);
    Ok(match kind {
        ControllerKind::Twisting => {
            let r = TwistingParams::rule(u);
            AnyController::Twisting(Twisting::new(TwistingParams {
                amplitude: u,
                r1: c.r1.unwrap_or(r.r1),
                r2: c.r2.unwrap_or(r.r2),
            })?)
        }
        ControllerKind::SuperTwisting => {
            let r = SuperTwistingParams::rule(
                u,
                peer_slope(s),
                p.mass,
                p.gain,
                s.disturbance.bound,
                s.sensor.rate,
            );
            AnyController::SuperTwisting(SuperTwisting::new(SuperTwistingParams {
                k1: c.k1.unwrap_or(r.k1),
                k2: c.k2.unwrap_or(r.k2),
                ..r
            })?)
        }
        ControllerKind::Smc1 => AnyController::Smc1(Smc1::new(Smc1Params {
            amplitude: u,
            slope: peer_slope(s),
        })?),
        ControllerKind::Pd => {
            let r = PidParams::rule(u, p.mass, p.gain, p.lag, s.sensor.rate);
            AnyController::Pid(Pid::new(PidParams {
                kp: c.kp.unwrap_or(r.kp),
                kd: c.kd.unwrap_or(r.kd),
                ki: c.ki.unwrap_or(0.0),
                ..r
            })?)
        }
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Engine;
    use smcbench_core::{PidParams, SuperTwistingParams, TwistingParams};

    #[test]
    fn the_default_files_peer_comments_are_the_rules() {
        // scenarios/default.toml documents each rule's value for the default plant
        let s = Scenario::paper_default();
        let text = crate::DEFAULT_SCENARIO;
        let documented = |key: &str| -> f64 {
            let line = text
                .lines()
                .find(|l| l.starts_with(&format!("# {key} = ")))
                .unwrap_or_else(|| panic!("{key} documented"));
            line[key.len() + 5..]
                .split_whitespace()
                .next()
                .unwrap()
                .trim_end_matches('.')
                .parse()
                .unwrap()
        };
        let t = TwistingParams::rule(0.8);
        let c = peer_slope(&s);
        let st = SuperTwistingParams::rule(0.8, c, 0.538, 3.28, 1.0, 1e4);
        let pd = PidParams::rule(0.8, 0.538, 3.28, 0.0012, 1e4);
        for (key, value) in [
            ("r1", t.r1),
            ("r2", t.r2),
            ("slope", c),
            ("k1", st.k1),
            ("k2", st.k2),
            ("kp", pd.kp),
            ("kd", pd.kd),
        ] {
            let d = documented(key);
            // the file gives four significant digits
            assert!(
                (d - value).abs() <= 5e-4 * value.abs(),
                "{key}: documented {d}, rule {value}"
            );
        }
    }

    #[test]
    fn every_peer_runs_the_default_scenario() {
        let s = Scenario::paper_default();
        for kind in [
            ControllerKind::Twisting,
            ControllerKind::SuperTwisting,
            ControllerKind::Smc1,
            ControllerKind::Pd,
        ] {
            let m = Engine::new(&s, kind).unwrap().run(1, &mut ());
            assert!(m.energy <= 0.8 * 1.0 + 1e-12 && m.energy > 0.0, "{kind:?}");
            assert!(m.settling_time.is_some(), "{kind:?} settles");
            assert_eq!(m.invalid_samples, 0);
        }
    }

    #[test]
    fn a_set_gain_overrides_its_rule() {
        let mut s = Scenario::paper_default();
        s.controller.r1 = Some(0.6);
        s.controller.r2 = Some(0.1);
        assert!(controller(&s, ControllerKind::Twisting).is_ok());
        s.controller.r1 = Some(0.05);
        assert_eq!(
            controller(&s, ControllerKind::Twisting).unwrap_err().param,
            "r1"
        );
        s.controller.slope = Some(-1.0);
        assert_eq!(
            controller(&s, ControllerKind::Smc1).unwrap_err().param,
            "slope"
        );
    }
}

#[cfg(test)]
mod scenario_files {
    use crate::{ControllerKind, Engine, Scenario};

    /// Every controller runs every file in `scenarios/`: valid, bounded, no rejected sample.
    #[test]
    fn every_controller_runs_every_scenario_file() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
        let mut files: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|x| x == "toml"))
            .collect();
        files.sort();
        assert!(files.len() >= 2, "{files:?}");
        for f in &files {
            let s = Scenario::load(f, &[]).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
            for kind in ControllerKind::ALL {
                let mut trace = Vec::new();
                let m = Engine::new(&s, kind).unwrap().run(1, &mut trace);
                let u = s.controller.amplitude;
                assert!(
                    trace.iter().all(|q| q.u_sm.abs() <= u),
                    "{} {kind:?}",
                    f.display()
                );
                assert_eq!(m.invalid_samples, 0);
                assert!(m.energy <= u * s.duration + 1e-9 && m.energy.is_finite());
            }
        }
    }
}
