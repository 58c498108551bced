//! Scenario files (SPEC §11): TOML with serde, unknown keys rejected, every value validated
//! with an error that names the key, the value, the allowed range and the line.

use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Serialize};
use smcbench_core::ParamError;

/// The embedded default scenario: the paper's experiment (Sec. IV).
pub const DEFAULT_SCENARIO: &str = include_str!("../../../scenarios/default.toml");

/// The largest number of control samples a run may have (10⁹: 28 h of simulated time at
/// 10 kHz, about 2 min of compute). Beyond that a run is refused rather than left to run for
/// days; traces are streamed, so memory is not the limit.
pub const MAX_SAMPLES: f64 = 1e9;

/// Which controller a run uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ControllerKind {
    /// Terminal SM control (eq:2:2:3).
    Tsm,
    /// Sub-optimal SM control (eq:2:1:1).
    Sosmc,
    /// Energy-saving sub-optimal SM control (eq:2:1:6).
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

/// Which sliding surface.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SurfaceKind {
    /// σ = e + δ·w|w|, δ = α·m/(K·U).
    Terminal,
    /// σ = e.
    Position,
    /// σ = e + c·w.
    Linear,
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

/// `[plant]`: the voice-coil actuator m ẍ = v − G + d, μ v̇ = K(x)u − v (eq:3:11–12).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlantSection {
    /// Mover mass m [kg]. Default 0.538.
    pub mass: f64,
    /// Input gain K [N/V]. Default 3.28.
    pub gain: f64,
    /// Gravity load G [N], acting against +x. Default 5.27.
    pub gravity: f64,
    /// Coil time constant μ [s]; 0 removes the lag. Default 1.2e-3.
    pub lag: f64,
    /// Gravity compensation u_gr [V]. Default 1.61.
    pub gravity_compensation: f64,
    /// Initial position x(0) [m]. Default 0.
    pub x0: f64,
    /// Initial velocity ẋ(0) [m/s]. Default 0.
    pub v0: f64,
}

/// `[disturbance]`: the components of d (SPEC §3), each switchable (0 turns it off).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DisturbanceSection {
    /// Coulomb friction F_c [N] (−F_c·tanh(ẋ/v_s)). Default 0.25.
    pub coulomb: f64,
    /// Coulomb smoothing velocity v_s [m/s]. Default 1e-3.
    pub coulomb_velocity: f64,
    /// Viscous friction b [N·s/m]. Default 1.0.
    pub viscous: f64,
    /// Cogging amplitude F_cog [N] (F_cog·sin(2πx/p_cog)). Default 0.2.
    pub cogging: f64,
    /// Cogging period p_cog [m]. Default 1e-2.
    pub cogging_period: f64,
    /// Input-gain ripple κ [-]: K(x) = K(1 + κ sin(2πx/p_K)). Default 0.
    pub gain_ripple: f64,
    /// Gain-ripple period p_K [m]. Default 1e-2.
    pub gain_ripple_period: f64,
    /// Constant load F_0 [N]. Default 0.
    pub constant: f64,
    /// Bound of the band-limited random force [N]; 0 turns it off. Default 0.
    pub random: f64,
    /// Bandwidth of the random force [Hz]. Default 50.
    #[serde(default = "default_random_bandwidth")]
    pub random_bandwidth: f64,
    /// The design bound D of |d| [N]. Default 1 (paper, Sec. III-A).
    pub bound: f64,
}

fn default_random_bandwidth() -> f64 {
    50.0
}

/// `[sensor]`: sampling, noise, quantization and delay (SPEC §4).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorSection {
    /// Control and sampling rate f_s [Hz]. Default 10 000.
    pub rate: f64,
    /// Standard deviation σ_n of the Gaussian position noise [m]. Default 4.58e-5.
    pub noise_std: f64,
    /// Quantization step [m]; 0 means none. Default 0.
    pub quantization: f64,
    /// Delay of the measurement in whole samples. Default 0.
    pub delay: u32,
}

/// `[estimator]`: the velocity low-pass (SPEC §5).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EstimatorSection {
    /// Cut-off f_c [Hz]. Default 1000.
    pub cutoff: f64,
}

/// `[surface]` (SPEC §6).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SurfaceSection {
    /// Surface kind. Default terminal.
    pub kind: SurfaceKind,
    /// Terminal-surface factor α [-]. Default 1.2.
    pub alpha: f64,
    /// Linear-surface slope c [s]. Default 0.01.
    pub slope: f64,
}

/// `[controller]` (SPEC §7).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerSection {
    /// Controller kind. Default es-sosmc.
    pub kind: ControllerKind,
    /// Switching amplitude U [V]. Default 0.8.
    pub amplitude: f64,
    /// SOSMC anticipation factor β [-]. Default 0.85.
    pub beta: f64,
    /// ES-SOSMC β₁ [-]. Default 0.85.
    pub beta1: f64,
    /// ES-SOSMC β₂ [-]. Default 0.1.
    pub beta2: f64,
    /// SOSMC modulation factor γ* [-]. Default 1.
    pub gamma: f64,
    /// σ_M detector. Default sample.
    pub detector: DetectorName,
    /// Hysteresis ε of the hysteresis detector [m]. Default 0.
    pub hysteresis: f64,
    /// Initializing phase eq:2:1:7. Default off.
    pub init_phase: bool,
    /// Stall rule: time without an extremum inside ±stall_band that counts as one [s].
    /// Default 1e-2.
    #[serde(default = "default_stall_time")]
    pub stall_time: f64,
    /// Stall rule: band σ must leave to count as moving [m]. Default 5e-4.
    #[serde(default = "default_stall_band")]
    pub stall_band: f64,
    /// Adaptive detector: ε = noise_gain × the σ-noise estimate [-]. Default 3.
    #[serde(default = "default_noise_gain")]
    pub noise_gain: f64,
    /// Twisting r₁ [V]; absent: the rule 2U/3 (see `smcbench_core::controller` peers).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub r1: Option<f64>,
    /// Twisting r₂ [V]; absent: the rule U/3.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub r2: Option<f64>,
    /// Super-twisting k₁ [V/√m]; absent: 1.5√L/b.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub k1: Option<f64>,
    /// Super-twisting k₂ [V/s]; absent: 1.1·L/b.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub k2: Option<f64>,
    /// Slope c [s] of the linear surface of smc1 and super-twisting; absent: the reaching
    /// rule c = m·v_max/(K·U − D).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub slope: Option<f64>,
    /// PD/PID k_p [V/m]; absent: m·ω_n²/K with ω_n = 1/(10μ).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kp: Option<f64>,
    /// PD/PID k_d [V·s/m]; absent: 2m·ω_n/K.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kd: Option<f64>,
    /// PD/PID k_i [V/(m·s)]; absent: 0 (PD).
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

/// `[metrics]` (SPEC §8).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MetricsSection {
    /// Settling band as a fraction of the step |x_r − x0| [-]. Default 0.01.
    pub band: f64,
    /// Start t_ss of the steady-state window [s]. Default 0.6.
    pub steady_from: f64,
    /// Lowest frequency searched for chattering [Hz]. Default 10.
    #[serde(default = "default_chatter_min_freq")]
    pub chatter_min_freq: f64,
}

fn default_chatter_min_freq() -> f64 {
    10.0
}

/// `[integrator]`: the plant integrator between samples.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IntegratorSection {
    /// Integration steps per control sample, 1 ..= 1024. Default 1.
    pub substeps: u32,
}

impl Default for IntegratorSection {
    fn default() -> Self {
        Self { substeps: 1 }
    }
}

/// A whole scenario.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// A name for reports.
    pub name: String,
    /// Simulated time T [s].
    pub duration: f64,
    /// Reference position x_r [m].
    pub reference: f64,
    /// Seed of every random stream.
    pub seed: u64,
    /// The plant.
    pub plant: PlantSection,
    /// The disturbance model.
    pub disturbance: DisturbanceSection,
    /// The sensor.
    pub sensor: SensorSection,
    /// The velocity estimator.
    pub estimator: EstimatorSection,
    /// The sliding surface.
    pub surface: SurfaceSection,
    /// The controller.
    pub controller: ControllerSection,
    /// Metric settings.
    pub metrics: MetricsSection,
    /// Integrator settings.
    #[serde(default)]
    pub integrator: IntegratorSection,
}

/// Why a scenario was rejected.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("cannot read scenario {path}: {message}")]
    Io {
        /// The path.
        path: String,
        /// The OS message.
        message: String,
    },
    /// TOML syntax or type error, or an unknown key.
    #[error("{origin}{}: {message}", line.map(|l| format!(" line {l}")).unwrap_or_default())]
    Parse {
        /// File name or `--set`.
        origin: String,
        /// 1-based line, when known.
        line: Option<usize>,
        /// The parser's message.
        message: String,
    },
    /// A value out of range.
    #[error("{origin}{}: {key} = {value} is out of range: allowed {allowed}", line.map(|l| format!(" line {l}")).unwrap_or_default())]
    Invalid {
        /// File name, `--set` or `scenario`.
        origin: String,
        /// 1-based line, when known.
        line: Option<usize>,
        /// The key path, e.g. `controller.beta1`.
        key: String,
        /// The rejected value.
        value: String,
        /// The allowed range.
        allowed: String,
    },
    /// A `--set` argument that is not `section.key=value`.
    #[error("--set {arg}: {message}")]
    Override {
        /// The argument as given.
        arg: String,
        /// What is wrong.
        message: String,
    },
}

impl ScenarioError {
    /// An out-of-range error with no location yet.
    pub fn invalid(key: &str, value: impl ToString, allowed: impl ToString) -> Self {
        Self::Invalid {
            origin: "scenario".into(),
            line: None,
            key: key.into(),
            value: value.to_string(),
            allowed: allowed.to_string(),
        }
    }

    /// The same error with its origin and line set (only `Invalid` carries them).
    pub fn located(self, origin: &str, line: Option<usize>) -> Self {
        match self {
            Self::Invalid {
                key,
                value,
                allowed,
                ..
            } => Self::Invalid {
                origin: origin.into(),
                line,
                key,
                value,
                allowed,
            },
            other => other,
        }
    }

    /// Maps a core parameter error to the scenario key it came from.
    pub fn from_param(e: ParamError) -> Self {
        let key = match e.param {
            "amplitude" | "beta" | "beta1" | "beta2" | "gamma" | "hysteresis" | "stall_time"
            | "stall_band" | "noise_gain" | "r1" | "r2" | "k1" | "k2" | "kp" | "kd" | "ki" => {
                format!("controller.{}", e.param)
            }
            "cutoff" => "estimator.cutoff".into(),
            "rate" => "sensor.rate".into(),
            "alpha" => "surface.alpha".into(),
            "slope" => "controller.slope".into(),
            "delta" => "surface.alpha".into(),
            "mass" | "gain" => format!("plant.{}", e.param),
            other => other.into(),
        };
        Self::invalid(&key, e.value, e.allowed)
    }
}

/// Where each `section.key` (or top-level `key`) stands in a TOML text, by a line scan.
fn key_lines(text: &str) -> BTreeMap<String, usize> {
    let mut out = BTreeMap::new();
    let mut section = String::new();
    for (i, raw) in text.lines().enumerate() {
        let line = raw.trim();
        if let Some(rest) = line.strip_prefix('[') {
            if let Some(end) = rest.find(']') {
                section = rest[..end].trim().to_string();
            }
            continue;
        }
        if let Some(eq) = line.find('=') {
            let key = line[..eq].trim().trim_matches('"');
            if key.is_empty() || key.starts_with('#') {
                continue;
            }
            let path = if section.is_empty() {
                key.to_string()
            } else {
                format!("{section}.{key}")
            };
            out.entry(path).or_insert(i + 1);
        }
    }
    out
}

/// 1-based line of a byte offset.
fn line_of(text: &str, offset: usize) -> usize {
    text[..offset.min(text.len())].matches('\n').count() + 1
}

fn parse_error(origin: &str, text: &str, e: &toml::de::Error) -> ScenarioError {
    ScenarioError::Parse {
        origin: origin.into(),
        line: e.span().map(|s| line_of(text, s.start)),
        message: one_line(e.message()),
    }
}

/// A parser message folded onto one line.
fn one_line(m: &str) -> String {
    m.lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join("; ")
}

/// Parses one `--set section.key=value`. The value is read as a TOML value; a bare word that
/// is not valid TOML (e.g. `hysteresis`) is taken as a string.
pub fn parse_override(arg: &str) -> Result<(Vec<String>, toml::Value), ScenarioError> {
    let err = |m: &str| ScenarioError::Override {
        arg: arg.into(),
        message: m.into(),
    };
    let (key, value) = arg
        .split_once('=')
        .ok_or_else(|| err("expected section.key=value"))?;
    let path: Vec<String> = key
        .trim()
        .split('.')
        .map(|s| s.trim().to_string())
        .collect();
    if path.iter().any(|p| p.is_empty()) || path.len() > 2 {
        return Err(err("the key must be `key` or `section.key`"));
    }
    let value = value.trim();
    let parsed = format!("v = {value}")
        .parse::<toml::Table>()
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| toml::Value::String(value.to_string()));
    Ok((path, parsed))
}

/// Sets `path` (`key` or `section.key`) in a TOML table; a missing section is created (and
/// then rejected as an unknown key by deserialization).
fn set_path(table: &mut toml::Table, path: &[String], value: toml::Value) -> Result<(), String> {
    match path {
        [key] => {
            table.insert(key.clone(), value);
        }
        [section, key] => match table
            .entry(section.clone())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()))
        {
            toml::Value::Table(t) => {
                t.insert(key.clone(), value);
            }
            _ => return Err(format!("`{section}` is not a section")),
        },
        _ => return Err("the key must be `key` or `section.key`".into()),
    }
    Ok(())
}

impl Scenario {
    /// The embedded default scenario (the paper's experiment).
    pub fn paper_default() -> Self {
        Self::from_toml(DEFAULT_SCENARIO, "default scenario", &[])
            .expect("the embedded default scenario is valid (tested)")
    }

    /// Loads a scenario file and applies `--set` overrides.
    pub fn load(path: &Path, overrides: &[String]) -> Result<Self, ScenarioError> {
        let text = std::fs::read_to_string(path).map_err(|e| ScenarioError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        Self::from_toml(&text, &path.display().to_string(), overrides)
    }

    /// Parses TOML text (named `origin` in errors), applies overrides and validates.
    pub fn from_toml(
        text: &str,
        origin: &str,
        overrides: &[String],
    ) -> Result<Self, ScenarioError> {
        // Deserialized from the text itself, unknown keys and wrong types are reported with
        // their line in the file.
        let as_written: Scenario =
            toml::from_str(text).map_err(|e| parse_error(origin, text, &e))?;
        let mut overridden = Vec::new();
        let scenario = if overrides.is_empty() {
            as_written
        } else {
            let mut table: toml::Table =
                toml::from_str(text).map_err(|e| parse_error(origin, text, &e))?;
            for arg in overrides {
                let (path, value) = parse_override(arg)?;
                set_path(&mut table, &path, value).map_err(|message| ScenarioError::Override {
                    arg: arg.clone(),
                    message,
                })?;
                overridden.push(path.join("."));
            }
            Scenario::deserialize(table).map_err(|e| ScenarioError::Parse {
                origin: "--set".into(),
                line: None,
                message: one_line(e.message()),
            })?
        };
        let lines = key_lines(text);
        scenario.validate().map_err(|e| {
            let from_set =
                matches!(&e, ScenarioError::Invalid { key, .. } if overridden.contains(key));
            let line = match &e {
                ScenarioError::Invalid { key, .. } if !from_set => lines.get(key).copied(),
                _ => None,
            };
            e.located(if from_set { "--set" } else { origin }, line)
        })?;
        Ok(scenario)
    }

    /// This scenario with `values` set (`section.key` paths), deserialized and validated;
    /// errors name the key with origin `origin` (e.g. `--param`).
    pub fn with_values(
        &self,
        values: &[(Vec<String>, toml::Value)],
        origin: &str,
    ) -> Result<Self, ScenarioError> {
        let mut table = self.table();
        for (path, value) in values {
            set_path(&mut table, path, value.clone()).map_err(|message| {
                ScenarioError::Override {
                    arg: path.join("."),
                    message,
                }
            })?;
        }
        let s = Scenario::deserialize(table).map_err(|e| ScenarioError::Parse {
            origin: origin.into(),
            line: None,
            message: one_line(e.message()),
        })?;
        s.validate().map_err(|e| e.located(origin, None))?;
        Ok(s)
    }

    /// Whether `path` (`key` or `section.key`) names a key of the scenario.
    pub fn has_key(&self, path: &[String]) -> bool {
        // optional keys (the peers' gains) are absent from the serialized form when unset
        let mut full = self.clone();
        let c = &mut full.controller;
        for k in [
            &mut c.r1,
            &mut c.r2,
            &mut c.k1,
            &mut c.k2,
            &mut c.slope,
            &mut c.kp,
            &mut c.kd,
            &mut c.ki,
        ] {
            k.get_or_insert(0.0);
        }
        let table = full.table();
        match path {
            [k] => table.contains_key(k),
            [s, k] => table
                .get(s)
                .and_then(|t| t.as_table())
                .is_some_and(|t| t.contains_key(k)),
            _ => false,
        }
    }

    fn table(&self) -> toml::Table {
        toml::Table::try_from(self).expect("a scenario always serializes")
    }

    /// The scenario as TOML (every key; loading it gives the same scenario).
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("a scenario always serializes")
    }

    /// Number of control samples N = round(T·f_s).
    pub fn samples(&self) -> u64 {
        (self.duration * self.sensor.rate).round() as u64
    }

    /// The step size |x_r − x0| [m].
    pub fn step_size(&self) -> f64 {
        (self.reference - self.plant.x0).abs()
    }

    /// D/(K·U): the disturbance-to-control ratio in force units.
    pub fn ratio(&self) -> f64 {
        self.disturbance.bound / (self.plant.gain * self.controller.amplitude)
    }

    /// Checks every value: finite first, then range. Core objects are built too, so their
    /// checks run here and the engine can never meet an invalid value.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        fn num(key: &str, v: f64, allowed: &str, ok: bool) -> Result<(), ScenarioError> {
            if !v.is_finite() {
                return Err(ScenarioError::invalid(key, v, "a finite number"));
            }
            if !ok {
                return Err(ScenarioError::invalid(key, v, allowed));
            }
            Ok(())
        }
        let s = self;
        num("duration", s.duration, "(0, inf)", s.duration > 0.0)?;
        num("reference", s.reference, "any finite number", true)?;
        let p = &s.plant;
        num("plant.mass", p.mass, "(0, inf)", p.mass > 0.0)?;
        num("plant.gain", p.gain, "(0, inf)", p.gain > 0.0)?;
        num("plant.gravity", p.gravity, "any finite number", true)?;
        num("plant.lag", p.lag, "[0, inf)", p.lag >= 0.0)?;
        num(
            "plant.gravity_compensation",
            p.gravity_compensation,
            "any finite number",
            true,
        )?;
        num("plant.x0", p.x0, "any finite number", true)?;
        num("plant.v0", p.v0, "any finite number", true)?;
        let rate = s.sensor.rate;
        num("sensor.rate", rate, "(0, inf)", rate > 0.0)?;
        let d = &s.disturbance;
        num(
            "disturbance.coulomb",
            d.coulomb,
            "[0, inf)",
            d.coulomb >= 0.0,
        )?;
        num(
            "disturbance.coulomb_velocity",
            d.coulomb_velocity,
            "(0, inf)",
            d.coulomb_velocity > 0.0,
        )?;
        num(
            "disturbance.viscous",
            d.viscous,
            "[0, inf)",
            d.viscous >= 0.0,
        )?;
        num(
            "disturbance.cogging",
            d.cogging,
            "[0, inf)",
            d.cogging >= 0.0,
        )?;
        num(
            "disturbance.cogging_period",
            d.cogging_period,
            "(0, inf)",
            d.cogging_period > 0.0,
        )?;
        num(
            "disturbance.gain_ripple",
            d.gain_ripple,
            "[0, 1)",
            (0.0..1.0).contains(&d.gain_ripple),
        )?;
        num(
            "disturbance.gain_ripple_period",
            d.gain_ripple_period,
            "(0, inf)",
            d.gain_ripple_period > 0.0,
        )?;
        num(
            "disturbance.constant",
            d.constant,
            "any finite number",
            true,
        )?;
        num("disturbance.random", d.random, "[0, inf)", d.random >= 0.0)?;
        num(
            "disturbance.random_bandwidth",
            d.random_bandwidth,
            "(0, sensor.rate/2)",
            d.random_bandwidth > 0.0 && d.random_bandwidth < rate / 2.0,
        )?;
        num("disturbance.bound", d.bound, "(0, inf)", d.bound > 0.0)?;
        let se = &s.sensor;
        num(
            "sensor.noise_std",
            se.noise_std,
            "[0, inf)",
            se.noise_std >= 0.0,
        )?;
        num(
            "sensor.quantization",
            se.quantization,
            "[0, inf)",
            se.quantization >= 0.0,
        )?;
        if se.delay > 10_000 {
            return Err(ScenarioError::invalid(
                "sensor.delay",
                se.delay,
                "0 ..= 10000 samples",
            ));
        }
        num(
            "estimator.cutoff",
            s.estimator.cutoff,
            "(0, sensor.rate/2)",
            s.estimator.cutoff > 0.0 && s.estimator.cutoff < rate / 2.0,
        )?;
        num(
            "surface.alpha",
            s.surface.alpha,
            "(0, inf)",
            s.surface.alpha > 0.0,
        )?;
        num(
            "surface.slope",
            s.surface.slope,
            "[0, inf)",
            s.surface.slope >= 0.0,
        )?;
        let c = &s.controller;
        num(
            "controller.hysteresis",
            c.hysteresis,
            "[0, inf)",
            c.hysteresis >= 0.0,
        )?;
        num(
            "controller.stall_time",
            c.stall_time,
            "[1/sensor.rate, 1e3] s",
            c.stall_time * rate >= 0.5 && c.stall_time <= 1e3,
        )?;
        num(
            "controller.stall_band",
            c.stall_band,
            "[0, inf)",
            c.stall_band >= 0.0,
        )?;
        num(
            "controller.noise_gain",
            c.noise_gain,
            "[0, inf)",
            c.noise_gain >= 0.0,
        )?;
        let m = &s.metrics;
        num("metrics.band", m.band, "(0, inf)", m.band > 0.0)?;
        num(
            "metrics.steady_from",
            m.steady_from,
            "[0, duration)",
            m.steady_from >= 0.0 && m.steady_from < s.duration,
        )?;
        num(
            "metrics.chatter_min_freq",
            m.chatter_min_freq,
            "[0, sensor.rate/2)",
            m.chatter_min_freq >= 0.0 && m.chatter_min_freq < rate / 2.0,
        )?;
        if s.step_size() == 0.0 {
            return Err(ScenarioError::invalid(
                "reference",
                s.reference,
                "a value different from plant.x0 (the settling band is a fraction of the step)",
            ));
        }
        if !(1..=1024).contains(&s.integrator.substeps) {
            return Err(ScenarioError::invalid(
                "integrator.substeps",
                s.integrator.substeps,
                "1 ..= 1024",
            ));
        }
        let n = s.duration * rate;
        if n.round() < 1.0 {
            return Err(ScenarioError::invalid(
                "duration",
                s.duration,
                format!("at least one sample period 1/rate = {} s", 1.0 / rate),
            ));
        }
        if n > MAX_SAMPLES {
            return Err(ScenarioError::invalid(
                "duration",
                s.duration,
                format!(
                    "at most {MAX_SAMPLES:e} samples, i.e. duration <= {} s at rate {rate} Hz",
                    MAX_SAMPLES / rate
                ),
            ));
        }
        // Build the core objects so that their checks run now.
        for kind in ControllerKind::ALL {
            crate::setup::control_loop(s, kind).map_err(ScenarioError::from_param)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn with(overrides: &[&str]) -> Result<Scenario, ScenarioError> {
        let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
        Scenario::from_toml(DEFAULT_SCENARIO, "default.toml", &o)
    }

    #[test]
    fn default_is_the_paper_experiment() {
        let s = Scenario::paper_default();
        assert_eq!(s.duration, 1.0);
        assert_eq!(s.reference, 0.015);
        assert_eq!(s.plant.mass, 0.538);
        assert_eq!(s.plant.gain, 3.28);
        assert_eq!(s.plant.gravity, 5.27);
        assert_eq!(s.plant.lag, 0.0012);
        assert_eq!(s.plant.gravity_compensation, 1.61);
        assert_eq!(s.sensor.rate, 10_000.0);
        assert_eq!(s.sensor.noise_std, 4.58e-5);
        assert_eq!(s.estimator.cutoff, 1000.0);
        assert_eq!(s.surface.alpha, 1.2);
        assert_eq!(s.controller.amplitude, 0.8);
        assert_eq!((s.controller.beta1, s.controller.beta2), (0.85, 0.1));
        assert_eq!(s.disturbance.bound, 1.0);
        assert_eq!(s.samples(), 10_000);
        assert!((s.ratio() - 1.0 / 2.624).abs() < 1e-15);
    }

    #[test]
    fn serialized_scenario_loads_back_identical() {
        let s = Scenario::paper_default();
        let back = Scenario::from_toml(&s.to_toml(), "roundtrip", &[]).unwrap();
        assert_eq!(s, back);
    }

    #[test]
    fn overrides_apply_to_any_key() {
        let s = with(&[
            "controller.beta1=0.9",
            "seed=7",
            "controller.detector=hysteresis",
            "controller.kind=\"tsm\"",
        ])
        .unwrap();
        assert_eq!(s.controller.beta1, 0.9);
        assert_eq!(s.seed, 7);
        assert_eq!(s.controller.detector, DetectorName::Hysteresis);
        assert_eq!(s.controller.kind, ControllerKind::Tsm);
    }

    #[test]
    fn out_of_range_value_names_key_value_range_and_line() {
        let text = DEFAULT_SCENARIO.replace("beta1 = 0.85 ", "beta1 = 1.5 ");
        let e = Scenario::from_toml(&text, "f.toml", &[]).unwrap_err();
        let line = DEFAULT_SCENARIO
            .lines()
            .position(|l| l.starts_with("beta1"))
            .unwrap()
            + 1;
        assert_eq!(
            e,
            ScenarioError::Invalid {
                origin: "f.toml".into(),
                line: Some(line),
                key: "controller.beta1".into(),
                value: "1.5".into(),
                allowed: "[0, 1)".into()
            }
        );
        assert_eq!(
            e.to_string(),
            format!("f.toml line {line}: controller.beta1 = 1.5 is out of range: allowed [0, 1)")
        );
    }

    #[test]
    fn unknown_key_is_an_error_with_its_line() {
        let text = DEFAULT_SCENARIO.replace("[sensor]\n", "[sensor]\nnoise_sdt = 1.0\n");
        let e = Scenario::from_toml(&text, "f.toml", &[]).unwrap_err();
        let line = text
            .lines()
            .position(|l| l.starts_with("noise_sdt"))
            .unwrap()
            + 1;
        match e {
            ScenarioError::Parse {
                line: l, message, ..
            } => {
                assert_eq!(l, Some(line));
                assert!(message.contains("noise_sdt"), "{message}");
            }
            other => panic!("{other:?}"),
        }
        let e = with(&["sensor.noise_sdt=1"]).unwrap_err();
        assert!(e.to_string().contains("noise_sdt"), "{e}");
    }

    #[test]
    fn malformed_toml_reports_its_line() {
        let e = Scenario::from_toml("name = \"x\"\nduration = = 1\n", "bad.toml", &[]).unwrap_err();
        match e {
            ScenarioError::Parse { line, .. } => assert_eq!(line, Some(2)),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn each_bad_value_is_caught() {
        let cases: &[(&str, &str)] = &[
            ("controller.beta1=1.5", "controller.beta1"),
            ("controller.beta2=0.9", "controller.beta2"),
            ("plant.mass=-0.5", "plant.mass"),
            ("sensor.rate=0", "sensor.rate"),
            ("sensor.rate=-10", "sensor.rate"),
            ("estimator.cutoff=5000", "estimator.cutoff"),
            ("duration=0", "duration"),
            ("duration=-1", "duration"),
            ("duration=1e12", "duration"),
            ("duration=nan", "duration"),
            ("plant.lag=-1", "plant.lag"),
            ("surface.alpha=0", "surface.alpha"),
            ("controller.amplitude=inf", "controller.amplitude"),
            ("controller.gamma=0.5", "controller.gamma"),
            ("controller.hysteresis=-1", "controller.hysteresis"),
            ("metrics.steady_from=2", "metrics.steady_from"),
            ("metrics.band=0", "metrics.band"),
            ("disturbance.gain_ripple=1", "disturbance.gain_ripple"),
            (
                "disturbance.coulomb_velocity=0",
                "disturbance.coulomb_velocity",
            ),
            ("sensor.noise_std=-1", "sensor.noise_std"),
            ("integrator.substeps=0", "integrator.substeps"),
            ("reference=0", "reference"),
            ("surface.slope=-1", "surface.slope"),
            ("metrics.chatter_min_freq=-1", "metrics.chatter_min_freq"),
            ("controller.stall_time=0", "controller.stall_time"),
            ("controller.stall_band=-1", "controller.stall_band"),
            ("controller.noise_gain=nan", "controller.noise_gain"),
            ("controller.r1=-1", "controller.r1"),
            ("controller.r2=0", "controller.r2"),
            ("controller.k1=nan", "controller.k1"),
            ("controller.k2=-2", "controller.k2"),
            ("controller.slope=-0.1", "controller.slope"),
            ("controller.kp=inf", "controller.kp"),
            ("controller.kd=-1", "controller.kd"),
            ("controller.ki=-1", "controller.ki"),
        ];
        for (arg, key) in cases {
            match with(&[arg]) {
                Err(ScenarioError::Invalid { key: k, origin, .. }) => {
                    assert_eq!(&k, key, "{arg}");
                    assert_eq!(origin, "--set");
                }
                other => panic!("{arg}: {other:?}"),
            }
        }
    }

    #[test]
    fn nan_in_a_file_is_rejected() {
        let text = DEFAULT_SCENARIO.replace("mass = 0.538", "mass = nan");
        let e = Scenario::from_toml(&text, "f.toml", &[]).unwrap_err();
        assert!(
            matches!(e, ScenarioError::Invalid { ref key, ref allowed, .. } if key == "plant.mass" && allowed == "a finite number"),
            "{e:?}"
        );
    }

    #[test]
    fn bad_override_syntax() {
        assert!(matches!(
            with(&["nokey"]),
            Err(ScenarioError::Override { .. })
        ));
        assert!(matches!(
            with(&["a.b.c=1"]),
            Err(ScenarioError::Override { .. })
        ));
        assert!(matches!(
            with(&["name.x=1"]),
            Err(ScenarioError::Override { .. })
        ));
        assert!(matches!(
            with(&["sensor.delay=-1"]),
            Err(ScenarioError::Parse { .. })
        ));
    }

    #[test]
    fn with_values_sets_and_validates() {
        let s = Scenario::paper_default();
        let v = |k: &str, x: toml::Value| (k.split('.').map(String::from).collect::<Vec<_>>(), x);
        let t = s
            .with_values(
                &[
                    v("controller.beta1", toml::Value::Float(0.9)),
                    v("seed", toml::Value::Integer(4)),
                ],
                "--param",
            )
            .unwrap();
        assert_eq!((t.controller.beta1, t.seed), (0.9, 4));
        let e = s
            .with_values(&[v("controller.beta1", toml::Value::Float(1.5))], "--param")
            .unwrap_err();
        assert!(
            matches!(e, ScenarioError::Invalid { ref key, ref origin, .. } if key == "controller.beta1" && origin == "--param"),
            "{e:?}"
        );
        assert!(s
            .with_values(&[v("controller.nope", toml::Value::Float(1.0))], "--param")
            .is_err());
        assert!(s
            .with_values(&[v("nosection.x", toml::Value::Float(1.0))], "--param")
            .is_err());
    }

    #[test]
    fn controller_kind_names_roundtrip() {
        for k in ControllerKind::ALL {
            assert_eq!(ControllerKind::parse(k.name()), Some(k));
        }
        assert_eq!(ControllerKind::parse("pid"), None);
    }
}
