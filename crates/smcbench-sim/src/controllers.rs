//! Controller identity in one place: each built-in kind's name, its `[controller]` keys, and
//! how its runtime object is built from the scenario's sections.

use serde::{Deserialize, Serialize};
use smcbench_core::f32::{AnyController as AnyController32, ControlLoop as ControlLoop32};
use smcbench_core::{
    AnyController, ControlLoop, DetectorKind, EsSosmc, EsSosmcParams, EstimatorParams, Param,
    ParamError, Pid, PidParams, Smc1, Smc1Params, Sosmc, SosmcParams, SuperTwisting,
    SuperTwistingParams, Surface, Tsm, TsmParams, Twisting, TwistingParams,
};

use smcbench_core::Reason;

use crate::plants::Nominal;
use crate::sections::{
    DisturbanceSection, EstimatorSection, SensorSection, SurfaceKind, SurfaceSection,
};

/// Which controller a run uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ControllerKind {
    /// Terminal SM control (eq. (23)).
    Tsm,
    /// Sub-optimal SM control (eq. (5)–(7)).
    Sosmc,
    /// Energy-saving sub-optimal SM control (eq. (12)).
    EsSosmc,
    /// Twisting (peer).
    Twisting,
    /// Super-twisting (peer).
    SuperTwisting,
    /// First-order SM on a linear surface (peer).
    Smc1,
    /// Saturated PD/PID (peer).
    Pd,
}

impl ControllerKind {
    /// The name used in files, flags and reports.
    pub fn name(self) -> &'static str {
        match self {
            Self::Tsm => "tsm",
            Self::Sosmc => "sosmc",
            Self::EsSosmc => "es-sosmc",
            Self::Twisting => "twisting",
            Self::SuperTwisting => "super-twisting",
            Self::Smc1 => "smc1",
            Self::Pd => "pd",
        }
    }

    /// Every kind, in report order.
    pub const ALL: [ControllerKind; 7] = [
        Self::Tsm,
        Self::Sosmc,
        Self::EsSosmc,
        Self::Twisting,
        Self::SuperTwisting,
        Self::Smc1,
        Self::Pd,
    ];

    /// Parses a name as written in scenarios and flags.
    pub fn parse(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.name() == s)
    }
}

/// Which σ_M detector.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DetectorName {
    /// Sign change of the sample difference.
    Sample,
    /// Peak confirmed after a retreat of more than `hysteresis`.
    Hysteresis,
    /// `sample` plus the stall rule (`stall_time`, `stall_band`).
    Stall,
    /// Hysteresis scaled to the online σ-noise estimate (`noise_gain`), plus the stall rule.
    Adaptive,
}

/// The float type the controller (estimator, surface, detector, law) computes in; the plant,
/// sensor and metrics are always `f64`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Precision {
    /// Double precision (the default; the benchmark's pinned numbers).
    #[default]
    F64,
    /// Single precision, as on an MCU with a single-precision FPU: the controller's parameters
    /// are rounded to `f32` once, each measured error is rounded to `f32`, and the outputs are
    /// widened back (exactly) for the `f64` plant.
    F32,
}

impl Precision {
    /// The name used in files and flags.
    pub fn name(self) -> &'static str {
        match self {
            Self::F64 => "f64",
            Self::F32 => "f32",
        }
    }

    /// `true` for the default, which summaries leave out (so that a default run's JSON is
    /// the same as before the key existed).
    pub fn is_f64(&self) -> bool {
        *self == Self::F64
    }
}

/// `[controller]` (docs/model.md §7).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerSection {
    /// Controller kind. Default es-sosmc.
    pub kind: ControllerKind,
    /// The float type the controller computes in: `"f64"` (default) or `"f32"`.
    #[serde(default, skip_serializing_if = "Precision::is_f64")]
    pub precision: Precision,
    /// Switching amplitude U \[V\]. Default 0.8.
    pub amplitude: f64,
    /// SOSMC anticipation factor β \[-\]. Default 0.85.
    pub beta: f64,
    /// ES-SOSMC β₁ \[-\]. Default 0.85.
    pub beta1: f64,
    /// ES-SOSMC β₂ \[-\]. Default 0.1.
    pub beta2: f64,
    /// SOSMC modulation factor γ* \[-\]. Default 1.
    pub gamma: f64,
    /// σ_M detector. Default sample.
    pub detector: DetectorName,
    /// Hysteresis ε of the hysteresis detector \[m\]. Default 0.
    pub hysteresis: f64,
    /// Initializing phase eq. (13). Default off.
    pub init_phase: bool,
    /// Stall rule: time without an extremum inside ±stall_band that counts as one \[s\].
    /// Default 1e-2.
    #[serde(default = "default_stall_time")]
    pub stall_time: f64,
    /// Stall rule: band σ must leave to count as moving \[m\]. Default 5e-4.
    #[serde(default = "default_stall_band")]
    pub stall_band: f64,
    /// Adaptive detector: ε = noise_gain × the σ-noise estimate \[-\]. Default 3.
    #[serde(default = "default_noise_gain")]
    pub noise_gain: f64,
    /// Twisting r₁ \[V\]; absent: the rule 2U/3 (see `smcbench_core::controller` peers).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub r1: Option<f64>,
    /// Twisting r₂ \[V\]; absent: the rule U/3.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub r2: Option<f64>,
    /// Super-twisting k₁ \[V/√m\]; absent: 1.5√L/b.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub k1: Option<f64>,
    /// Super-twisting k₂ \[V/s\]; absent: 1.1·L/b.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub k2: Option<f64>,
    /// Slope c \[s\] of the linear surface of smc1 and super-twisting; absent: the reaching
    /// rule c = m·v_max/(K·U − D).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub slope: Option<f64>,
    /// PD/PID k_p \[V/m\]; absent: m·ω_n²/K with ω_n = 1/(10μ).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kp: Option<f64>,
    /// PD/PID k_d \[V·s/m\]; absent: 2m·ω_n/K.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kd: Option<f64>,
    /// PD/PID k_i \[V/(m·s)\]; absent: 0 (PD).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ki: Option<f64>,
}

fn default_stall_time() -> f64 {
    1e-2
}

fn default_stall_band() -> f64 {
    5e-4
}

fn default_noise_gain() -> f64 {
    3.0
}

/// The sections a control loop is built from (see [`crate::Scenario::parts`]).
#[derive(Clone, Copy, Debug)]
pub struct LoopParts<'a> {
    /// `[controller]`.
    pub controller: &'a ControllerSection,
    /// `[surface]`.
    pub surface: &'a SurfaceSection,
    /// The plant's nominal model (m, K and μ enter surfaces and gain rules): the voice
    /// coil's `[plant]`, or another plant's own (see [`crate::Scenario::nominal`]).
    pub plant: Nominal,
    /// `[disturbance]` (the design bound D enters gain rules).
    pub disturbance: &'a DisturbanceSection,
    /// `[sensor]` (the rate).
    pub sensor: &'a SensorSection,
    /// `[estimator]`.
    pub estimator: &'a EstimatorSection,
    /// The step size |x_r − x0| \[m\] (the reaching rule of the linear surfaces).
    pub step: f64,
}

impl LoopParts<'_> {
    /// The sliding surface.
    pub fn surface(&self) -> Result<Surface, ParamError> {
        match self.surface.kind {
            SurfaceKind::Terminal => Surface::terminal(
                self.surface.alpha,
                self.plant.mass,
                self.plant.gain,
                self.controller.amplitude,
            ),
            SurfaceKind::Position => Ok(Surface::Position),
            SurfaceKind::Linear => Surface::linear(self.surface.slope),
        }
    }

    /// The σ_M detector.
    pub fn detector(&self) -> DetectorKind {
        let c = self.controller;
        match c.detector {
            DetectorName::Sample => DetectorKind::Sample,
            DetectorName::Hysteresis => DetectorKind::Hysteresis {
                epsilon: c.hysteresis,
            },
            DetectorName::Stall => DetectorKind::Stall {
                window: self.stall_window(),
                band: c.stall_band,
            },
            DetectorName::Adaptive => DetectorKind::Adaptive {
                gain: c.noise_gain,
                window: self.stall_window(),
                band: c.stall_band,
            },
        }
    }

    /// The stall window in samples: round(stall_time·f_s), at least 1.
    fn stall_window(&self) -> u32 {
        (self.controller.stall_time * self.sensor.rate)
            .round()
            .clamp(1.0, u32::MAX as f64) as u32
    }

    /// The slope c \[s\] of the linear surface of smc1 and super-twisting: `controller.slope`,
    /// or the reaching rule c = m·v_max/(K·U − D) for the step.
    pub fn peer_slope(&self) -> f64 {
        self.controller.slope.unwrap_or_else(|| {
            Smc1Params::rule(
                self.controller.amplitude,
                self.plant.mass,
                self.plant.gain,
                self.disturbance.bound,
                self.step,
            )
            .slope
        })
    }

    /// The velocity estimator's parameters.
    pub fn estimator(&self) -> EstimatorParams {
        EstimatorParams {
            rate: self.sensor.rate,
            cutoff: self.estimator.cutoff,
        }
    }
}

/// Where a parameter that failed to build comes from: its scenario key and, when the key is
/// not set, the rule that derived the value and the keys the rule reads.
#[derive(Clone, Debug, PartialEq)]
pub struct ParamSource {
    /// The scenario key (`controller.k1`), or the derived quantity (`delta` of the terminal
    /// surface) when no key holds it.
    pub key: &'static str,
    /// The rule and the keys it reads, when the value is derived rather than set.
    pub derived: Option<Derivation>,
    /// The keys the allowed range depends on (`controller.beta1` for `beta2`).
    pub peers: Vec<&'static str>,
}

/// The scenario key of a core parameter: a `match` the compiler checks covers every
/// parameter. `kind` tells a peer's own slope (`controller.slope`) from the linear surface's
/// (`surface.slope`); `None` when it is not known.
pub fn key_of(param: Param, kind: Option<ControllerKind>) -> &'static str {
    match param {
        Param::Amplitude => "controller.amplitude",
        Param::Beta => "controller.beta",
        Param::Beta1 => "controller.beta1",
        Param::Beta2 => "controller.beta2",
        Param::Gamma => "controller.gamma",
        // the terminal surface's α, m, K (its δ is derived from them, see `param_source`)
        Param::Alpha | Param::Delta => "surface.alpha",
        Param::Mass => "plant.mass",
        Param::Gain => "plant.gain",
        Param::Slope => match kind {
            Some(ControllerKind::Smc1 | ControllerKind::SuperTwisting) | None => "controller.slope",
            Some(_) => "surface.slope",
        },
        Param::Rate => "sensor.rate",
        Param::Cutoff => "estimator.cutoff",
        Param::StallTime => "controller.stall_time",
        Param::Hysteresis => "controller.hysteresis",
        Param::StallBand => "controller.stall_band",
        Param::NoiseGain => "controller.noise_gain",
        Param::R1 => "controller.r1",
        Param::R2 => "controller.r2",
        Param::K1 => "controller.k1",
        Param::K2 => "controller.k2",
        Param::Kp => "controller.kp",
        Param::Kd => "controller.kd",
        Param::Ki => "controller.ki",
    }
}

/// A derived value: its rule and the scenario keys it is computed from.
#[derive(Clone, Debug, PartialEq)]
pub struct Derivation {
    /// The rule, e.g. `k1 = 1.5*sqrt(L)/b, L = (K*U + D)/m, b = slope*K/m`.
    pub rule: &'static str,
    /// The keys the rule reads, e.g. `plant.mass`.
    pub from: Vec<&'static str>,
}

const SLOPE_RULE_KEYS: [&str; 6] = [
    "controller.amplitude",
    "plant.mass",
    "plant.gain",
    "disturbance.bound",
    "reference",
    "plant.x0",
];

impl LoopParts<'_> {
    /// Where `e`, an error of building `kind` from these parts, comes from: the key the user
    /// can change, or the rule and its inputs when the value was derived (a peer's gain that
    /// is not set, the terminal surface's δ).
    pub fn param_source(&self, kind: ControllerKind, e: &ParamError) -> ParamSource {
        let c = self.controller;
        let peers = match e.reason {
            Reason::Relative { peer, .. } => vec![key_of(peer, Some(kind))],
            Reason::NotFinite | Reason::OutOfRange { .. } => Vec::new(),
        };
        let set = |key, v: Option<f64>, rule, from: Vec<&'static str>| ParamSource {
            key,
            derived: v.is_none().then_some(Derivation { rule, from }),
            peers: peers.clone(),
        };
        let plain = |key| ParamSource {
            key,
            derived: None,
            peers: peers.clone(),
        };
        if self.surface().err().as_ref() == Some(e) {
            return match (self.surface.kind, e.param) {
                (SurfaceKind::Terminal, Param::Delta) => ParamSource {
                    key: "delta",
                    derived: Some(Derivation {
                        rule: "delta = alpha*m/(K*U)",
                        from: vec![
                            "surface.alpha",
                            "plant.mass",
                            "plant.gain",
                            "controller.amplitude",
                        ],
                    }),
                    peers: Vec::new(),
                },
                (SurfaceKind::Linear, Param::Slope) => plain("surface.slope"),
                (_, p) => plain(key_of(p, None)),
            };
        }
        let peer_slope = || {
            set(
                "controller.slope",
                c.slope,
                "slope = m*v_max/(K*U - D), v_max = sqrt(|reference - x0|*(K*U - D)/m)",
                SLOPE_RULE_KEYS.to_vec(),
            )
        };
        let st_keys = || {
            let mut k = vec![
                "controller.amplitude",
                "plant.mass",
                "plant.gain",
                "disturbance.bound",
                "controller.slope",
            ];
            if c.slope.is_none() {
                k.extend(["reference", "plant.x0"]);
            }
            k
        };
        const PD_KEYS: [&str; 4] = ["plant.mass", "plant.gain", "plant.lag", "sensor.rate"];
        use ControllerKind as K;
        match (kind, e.param) {
            (K::SuperTwisting | K::Smc1, Param::Slope) => peer_slope(),
            (K::SuperTwisting, Param::K1) => set(
                "controller.k1",
                c.k1,
                "k1 = 1.5*sqrt(L)/b, L = (K*U + D)/m, b = slope*K/m",
                st_keys(),
            ),
            (K::SuperTwisting, Param::K2) => set(
                "controller.k2",
                c.k2,
                "k2 = 1.1*L/b, L = (K*U + D)/m, b = slope*K/m",
                st_keys(),
            ),
            (K::Twisting, Param::R1) => set(
                "controller.r1",
                c.r1,
                "r1 = 2U/3",
                vec!["controller.amplitude"],
            ),
            (K::Twisting, Param::R2) => set(
                "controller.r2",
                c.r2,
                "r2 = U/3",
                vec!["controller.amplitude"],
            ),
            (K::Pd, Param::Kp) => set(
                "controller.kp",
                c.kp,
                "kp = m*wn^2/K, wn = 1/(10*lag) (rate/100 without lag)",
                PD_KEYS.to_vec(),
            ),
            (K::Pd, Param::Kd) => set(
                "controller.kd",
                c.kd,
                "kd = 2*m*wn/K, wn = 1/(10*lag) (rate/100 without lag)",
                PD_KEYS.to_vec(),
            ),
            (_, p) => plain(key_of(p, Some(kind))),
        }
    }
}

impl ControllerKind {
    /// The `[controller]` keys this kind reads (besides `kind`; the surface is `[surface]`).
    pub fn keys(self) -> &'static [&'static str] {
        const DETECTOR: [&str; 6] = [
            "detector",
            "hysteresis",
            "init_phase",
            "stall_time",
            "stall_band",
            "noise_gain",
        ];
        match self {
            Self::Tsm => &["precision", "amplitude"],
            Self::Sosmc => &[
                "precision",
                "amplitude",
                "beta",
                "gamma",
                DETECTOR[0],
                DETECTOR[1],
                DETECTOR[2],
                DETECTOR[3],
                DETECTOR[4],
                DETECTOR[5],
            ],
            Self::EsSosmc => &[
                "precision",
                "amplitude",
                "beta1",
                "beta2",
                DETECTOR[0],
                DETECTOR[1],
                DETECTOR[2],
                DETECTOR[3],
                DETECTOR[4],
                DETECTOR[5],
            ],
            Self::Twisting => &["precision", "amplitude", "r1", "r2"],
            Self::SuperTwisting => &["precision", "amplitude", "k1", "k2", "slope"],
            Self::Smc1 => &["precision", "amplitude", "slope"],
            Self::Pd => &["precision", "amplitude", "kp", "kd", "ki"],
        }
    }

    /// One line on what the controller is, for help texts.
    pub fn description(self) -> &'static str {
        match self {
            Self::Tsm => "terminal SM control, u in {-U, U}",
            Self::Sosmc => "sub-optimal SM control",
            Self::EsSosmc => "energy-saving sub-optimal SM control, u in {-U, 0, U}",
            Self::Twisting => "twisting algorithm (peer)",
            Self::SuperTwisting => "super-twisting algorithm (peer)",
            Self::Smc1 => "first-order SM on a linear surface (peer)",
            Self::Pd => "saturated PD/PID (peer)",
        }
    }

    /// The controller with the sections' parameters (peers' absent gains from their rules).
    pub fn build(self, p: LoopParts<'_>) -> Result<AnyController, ParamError> {
        let surface = p.surface()?;
        let c = p.controller;
        let (u, pl) = (c.amplitude, p.plant);
        Ok(match self {
            Self::Twisting => {
                let r = TwistingParams::rule(u);
                AnyController::Twisting(Twisting::new(TwistingParams {
                    amplitude: u,
                    r1: c.r1.unwrap_or(r.r1),
                    r2: c.r2.unwrap_or(r.r2),
                })?)
            }
            Self::SuperTwisting => {
                let r = SuperTwistingParams::rule(
                    u,
                    p.peer_slope(),
                    pl.mass,
                    pl.gain,
                    p.disturbance.bound,
                    p.sensor.rate,
                );
                AnyController::SuperTwisting(SuperTwisting::new(SuperTwistingParams {
                    k1: c.k1.unwrap_or(r.k1),
                    k2: c.k2.unwrap_or(r.k2),
                    ..r
                })?)
            }
            Self::Smc1 => AnyController::Smc1(Smc1::new(Smc1Params {
                amplitude: u,
                slope: p.peer_slope(),
            })?),
            Self::Pd => {
                let r = PidParams::rule(u, pl.mass, pl.gain, pl.lag, p.sensor.rate);
                AnyController::Pid(Pid::new(PidParams {
                    kp: c.kp.unwrap_or(r.kp),
                    kd: c.kd.unwrap_or(r.kd),
                    ki: c.ki.unwrap_or(0.0),
                    ..r
                })?)
            }
            Self::Tsm => AnyController::Tsm(Tsm::new(TsmParams { amplitude: u }, surface)?),
            Self::Sosmc => AnyController::Sosmc(Sosmc::new(
                SosmcParams {
                    amplitude: u,
                    beta: c.beta,
                    gamma: c.gamma,
                    detector: p.detector(),
                    init_phase: c.init_phase,
                },
                surface,
            )?),
            Self::EsSosmc => AnyController::EsSosmc(EsSosmc::new(
                EsSosmcParams {
                    amplitude: u,
                    beta1: c.beta1,
                    beta2: c.beta2,
                    detector: p.detector(),
                    init_phase: c.init_phase,
                },
                surface,
            )?),
        })
    }

    /// Estimator + controller.
    pub fn control_loop(self, p: LoopParts<'_>) -> Result<ControlLoop<AnyController>, ParamError> {
        ControlLoop::new(p.estimator(), self.build(p)?)
    }

    /// Estimator + controller in single precision: the `f64` loop's parameters rounded to
    /// `f32` once and validated again (a parameter that does not survive the rounding is an
    /// error naming it).
    pub fn control_loop_f32(
        self,
        p: LoopParts<'_>,
    ) -> Result<ControlLoop32<AnyController32>, ParamError> {
        self.control_loop(p)?.cast()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Engine, Scenario};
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
        let c = s.parts().peer_slope();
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
            let m = Engine::new(&s.validate().unwrap(), kind)
                .unwrap()
                .run(1, &mut ());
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
        assert!(ControllerKind::Twisting.build(s.parts()).is_ok());
        s.controller.r1 = Some(0.05);
        assert_eq!(
            ControllerKind::Twisting.build(s.parts()).unwrap_err().param,
            Param::R1
        );
        s.controller.slope = Some(-1.0);
        assert_eq!(
            ControllerKind::Smc1.build(s.parts()).unwrap_err().param,
            Param::Slope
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
                let m = Engine::new(&s.validate().unwrap(), kind)
                    .unwrap()
                    .run(1, &mut trace);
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
