//! Scenario files (docs/model.md §11): TOML with serde, unknown keys rejected, every value validated
//! with an error that names the key, the value, the allowed range and the line.
//!
//! The module is split by concern; every public item is re-exported here, so it is named
//! `smcbench_sim::scenario::X` whichever file holds it:
//!
//! - this file: the [`Scenario`] schema, its constants ([`DEFAULT_SCENARIO`], [`MAX_SAMPLES`],
//!   [`MAX_FILE_BYTES`]), loading ([`Scenario::load`], [`Scenario::from_toml`],
//!   [`Scenario::from_json`]), serialization ([`Scenario::to_toml`]), the loop's parts
//!   ([`Scenario::parts`], [`Scenario::nominal`]) and [`ValidScenario`];
//! - `error.rs`: [`ScenarioError`] and everything about locating an error and blaming the key
//!   the user set ([`Related`], [`DerivedError`], [`Provenance`]), the message helpers
//!   ([`compact`], [`Esc`], [`is_hidden`]) and the line, offset and JSON-path lookups of
//!   parser errors;
//! - `overrides.rs`: `--set` parsing and merging ([`parse_override`], [`Scenario::set`],
//!   [`Scenario::with_values`], [`Scenario::value_text`], [`Scenario::has_key`]), the deep
//!   merges of TOML tables and JSON objects, the scenario object of a JSON artifact, and the
//!   deserialization that names the key of an error;
//! - `validate.rs`: [`Scenario::validate`], [`Scenario::check_loop`] and
//!   [`Scenario::validate_and_locate`];
//! - `tests.rs`: the unit tests.

mod error;
mod overrides;
mod validate;

use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Serialize};

pub use crate::controllers::{
    ControllerKind, ControllerSection, Derivation, DetectorName, LoopParts, ParamSource, Precision,
};
pub use crate::plants::{DcMotorSection, Nominal, PendulumSection, PlantKind};
pub use crate::sections::{
    DisturbanceSection, EstimatorSection, IntegratorSection, MetricsSection, PlantSection,
    SensorSection, SurfaceKind, SurfaceSection,
};
pub use error::{compact, is_hidden, DerivedError, Esc, Provenance, Related, ScenarioError};
pub use overrides::parse_override;

use error::{json_path_at, key_lines, offset_of, one_line, parse_error};
use overrides::{artifact_scenario, deserialize_named, merge_json, merge_toml, set_path};

/// The embedded default scenario: the paper's experiment (Sec. IV).
pub const DEFAULT_SCENARIO: &str = include_str!("../../../../scenarios/default.toml");

/// The largest number of control samples a run may have (10⁹: 28 h of simulated time at
/// 10 kHz, about 2 min of compute). Beyond that a run is refused rather than left to run for
/// days; traces are streamed, so memory is not the limit.
pub const MAX_SAMPLES: f64 = 1e9;

/// The largest scenario file read (1 MiB); the default is 4 KiB.
pub const MAX_FILE_BYTES: u64 = 1 << 20;

/// A whole scenario.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// A name for reports.
    pub name: String,
    /// Simulated time T \[s\].
    pub duration: f64,
    /// Reference position x_r \[m\].
    pub reference: f64,
    /// Seed of every random stream: any `u64`. TOML integers are `i64`, so a seed above
    /// `i64::MAX` is written as a decimal string (`seed = "18446744073709551615"`); both forms
    /// load.
    #[serde(with = "seed_serde")]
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
    /// `[dc_motor]`: the DC motor's parameters when `plant.kind = "dc-motor"` (absent: its
    /// defaults; validation fills them in, so a validated scenario records them).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dc_motor: Option<DcMotorSection>,
    /// `[pendulum]`: the arm's parameters when `plant.kind = "pendulum"` (as `dc_motor`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pendulum: Option<PendulumSection>,
}

/// A seed as an integer when TOML can hold it (≤ `i64::MAX`), else as a decimal string; reads
/// either form back.
mod seed_serde {
    use serde::{de, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(seed: &u64, s: S) -> Result<S::Ok, S::Error> {
        if *seed <= i64::MAX as u64 {
            s.serialize_u64(*seed)
        } else {
            s.serialize_str(&seed.to_string())
        }
    }

    struct Seed;

    impl de::Visitor<'_> for Seed {
        type Value = u64;

        fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
            f.write_str("a seed: an integer in 0 ..= 18446744073709551615 (a decimal string too)")
        }

        fn visit_u64<E: de::Error>(self, v: u64) -> Result<u64, E> {
            Ok(v)
        }

        fn visit_i64<E: de::Error>(self, v: i64) -> Result<u64, E> {
            u64::try_from(v).map_err(|_| E::invalid_value(de::Unexpected::Signed(v), &self))
        }

        fn visit_str<E: de::Error>(self, v: &str) -> Result<u64, E> {
            v.trim()
                .parse()
                .map_err(|_| E::invalid_value(de::Unexpected::Str(v), &self))
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<u64, D::Error> {
        d.deserialize_any(Seed)
    }
}

impl Scenario {
    /// The embedded default scenario (the paper's experiment), editable; validate it with
    /// [`Scenario::validate`] before running it.
    pub fn paper_default() -> Self {
        ValidScenario::paper_default().into_inner()
    }

    /// Loads a scenario file and applies `--set` overrides: TOML (a partial file takes the
    /// paper's defaults for every absent key), or JSON (`*.json`: a run's or compare's
    /// `summary.json`, whose `scenario` object is taken, or a scenario object itself).
    pub fn load(path: &Path, overrides: &[String]) -> Result<ValidScenario, ScenarioError> {
        let text = Self::read_text(path)?;
        Self::parse(&text, path, overrides)
    }

    /// Reads a scenario file's text, once (a FIFO or `/dev/stdin` works): at most
    /// `MAX_FILE_BYTES`, UTF-8.
    pub fn read_text(path: &Path) -> Result<String, ScenarioError> {
        use std::io::Read;
        let io = |e: std::io::Error| ScenarioError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        };
        let file = std::fs::File::open(path).map_err(io)?;
        let mut bytes = Vec::new();
        file.take(MAX_FILE_BYTES + 1)
            .read_to_end(&mut bytes)
            .map_err(io)?;
        if bytes.len() as u64 > MAX_FILE_BYTES {
            return Err(ScenarioError::Io {
                path: path.display().to_string(),
                message: format!("larger than {MAX_FILE_BYTES} bytes; not a scenario"),
            });
        }
        String::from_utf8(bytes).map_err(|e| ScenarioError::Io {
            path: path.display().to_string(),
            message: format!("not UTF-8 text (byte {})", e.utf8_error().valid_up_to()),
        })
    }

    /// Parses the text of scenario file `path` (read by [`Scenario::read_text`]) as
    /// [`Scenario::load`] does: JSON when the name ends in `.json` or the text is an object,
    /// TOML otherwise.
    pub fn parse(
        text: &str,
        path: &Path,
        overrides: &[String],
    ) -> Result<ValidScenario, ScenarioError> {
        let origin = path.display().to_string();
        let is_json = path
            .extension()
            .is_some_and(|x| x.eq_ignore_ascii_case("json"))
            || text.trim_start().starts_with('{');
        if is_json {
            Self::from_json(text, &origin, overrides)
        } else {
            Self::from_toml(text, &origin, overrides)
        }
    }

    /// Parses TOML text (named `origin` in errors) over the paper's defaults, applies
    /// overrides and validates. Absent keys take the embedded default's values.
    pub fn from_toml(
        text: &str,
        origin: &str,
        overrides: &[String],
    ) -> Result<ValidScenario, ScenarioError> {
        let user: toml::Table = toml::from_str(text).map_err(|e| parse_error(origin, text, &e))?;
        let mut table: toml::Table =
            toml::from_str(DEFAULT_SCENARIO).expect("the embedded default is valid TOML");
        merge_toml(&mut table, user);
        Self::finish_table(table, origin, &key_lines(text), overrides)
    }

    /// Parses JSON text: a scenario object, a summary (`run --json`, `compare --json`)
    /// whose `scenario` object is taken, or a sweep's `manifest.json` whose `sweep.scenario`
    /// is taken; absent keys take the paper's defaults. A summary or manifest made by a custom
    /// controller is refused in one line (its `controller.kind` is not what ran).
    pub fn from_json(
        text: &str,
        origin: &str,
        overrides: &[String],
    ) -> Result<ValidScenario, ScenarioError> {
        let mut v: serde_json::Value = serde_json::from_str(text).map_err(|e| {
            // name the key whose value failed (`1e999`), when the error is in a value
            let key = json_path_at(text, offset_of(text, e.line(), e.column()));
            let message = one_line(&e.to_string());
            ScenarioError::Parse {
                origin: origin.into(),
                line: Some(e.line()),
                message: match &key {
                    Some(k) => format!("{k}: {message}"),
                    None => message,
                },
                key,
            }
        })?;
        if !v.is_object() {
            return Err(ScenarioError::Parse {
                origin: origin.into(),
                line: Some(1),
                message: "expected a JSON object (a scenario or a summary)".into(),
                key: None,
            });
        }
        v = artifact_scenario(v, origin)?;
        let mut base =
            serde_json::to_value(Self::paper_default()).map_err(|e| ScenarioError::Parse {
                origin: origin.into(),
                line: None,
                message: e.to_string(),
                key: None,
            })?;
        merge_json(&mut base, v);
        let s = deserialize_named(base, origin, &BTreeMap::new())?;
        s.finish(origin, &BTreeMap::new(), overrides)
    }

    /// Deserializes a merged table, applies overrides and validates.
    fn finish_table(
        table: toml::Table,
        origin: &str,
        lines: &BTreeMap<String, usize>,
        overrides: &[String],
    ) -> Result<ValidScenario, ScenarioError> {
        let s = deserialize_named(table, origin, lines)?;
        s.finish(origin, lines, overrides)
    }

    /// Applies `--set` overrides to a deserialized scenario and validates it; an error is
    /// located at the override that set the key, else at the key's line in the file.
    fn finish(
        self,
        origin: &str,
        lines: &BTreeMap<String, usize>,
        overrides: &[String],
    ) -> Result<ValidScenario, ScenarioError> {
        let mut overridden = Vec::new();
        let scenario = if overrides.is_empty() {
            self
        } else {
            let mut table = self.table()?;
            for arg in overrides {
                let (path, value) = parse_override(arg)?;
                set_path(&mut table, &path, value).map_err(|message| ScenarioError::Override {
                    arg: arg.clone(),
                    message,
                })?;
                overridden.push(path.join("."));
            }
            deserialize_named(table, "--set", &BTreeMap::new())?
        };
        let p = Provenance {
            lines: lines.clone(),
            ..Provenance::new(origin)
        }
        .with_set("--set", overridden);
        scenario.validate_and_locate(&p)
    }

    /// The scenario as TOML (every key; loading it gives the same scenario).
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("a scenario always serializes")
    }

    /// The scenario as TOML in the layout of the embedded default, with its unit comments:
    /// every value is this scenario's (keys the default lacks are added). Loading it gives
    /// the same scenario.
    pub fn to_annotated_toml(&self) -> String {
        let mut doc: toml_edit::DocumentMut = DEFAULT_SCENARIO
            .parse()
            .expect("the embedded default is valid TOML");
        let Ok(table) = self.table() else {
            return self.to_toml();
        };
        fn set(slot: &mut toml_edit::Item, v: &toml::Value) {
            let Ok(new) = v.to_string().parse::<toml_edit::Value>() else {
                return;
            };
            match slot.as_value_mut() {
                Some(old) => {
                    let decor = old.decor().clone();
                    *old = new;
                    *old.decor_mut() = decor;
                }
                None => *slot = toml_edit::Item::Value(new),
            }
        }
        for (k, v) in &table {
            match v {
                toml::Value::Table(t) => {
                    if !doc.contains_key(k) {
                        doc[k] = toml_edit::table();
                    }
                    for (k2, v2) in t {
                        set(&mut doc[k][k2], v2);
                    }
                }
                other => set(&mut doc[k], other),
            }
        }
        doc.to_string()
    }

    /// The sections the control loop is built from, with the plant's nominal model.
    pub fn parts(&self) -> LoopParts<'_> {
        self.parts_with(self.nominal())
    }

    /// [`Scenario::parts`] with another plant's nominal model (a user plant's).
    pub fn parts_with(&self, plant: Nominal) -> LoopParts<'_> {
        LoopParts {
            controller: &self.controller,
            surface: &self.surface,
            plant,
            disturbance: &self.disturbance,
            sensor: &self.sensor,
            estimator: &self.estimator,
            step: self.step_size(),
        }
    }

    /// Number of control samples N = round(T·f_s).
    pub fn samples(&self) -> u64 {
        (self.duration * self.sensor.rate).round() as u64
    }

    /// The step size |x_r − x0| \[m\].
    pub fn step_size(&self) -> f64 {
        (self.reference - self.plant.x0).abs()
    }

    /// D/(K·U): the disturbance-to-control ratio in force units (K the plant's nominal gain).
    pub fn ratio(&self) -> f64 {
        self.disturbance.bound / (self.nominal().gain * self.controller.amplitude)
    }

    /// The nominal model of the scenario's plant (`plant.kind`): the voice coil's
    /// `plant.mass`, `plant.gain`, `plant.lag` and `plant.gravity_compensation`, or the values
    /// another kind derives from its section (a DC motor's J, K_t/R, L/R).
    pub fn nominal(&self) -> Nominal {
        crate::plants::nominal_of(self)
    }
}

/// A scenario that passed [`Scenario::validate`]: only validation makes one, so the engine and
/// the orchestration never meet an unchecked value. It reads as a [`Scenario`] (`Deref`).
///
/// It keeps where its values came from ([`Provenance`]), so that an error of a loop built
/// from it later (another controller than its `controller.kind`) blames the key the user set.
#[derive(Clone, Debug, Serialize)]
#[serde(transparent)]
pub struct ValidScenario(Scenario, #[serde(skip)] std::sync::Arc<Provenance>);

impl PartialEq for ValidScenario {
    fn eq(&self, other: &Self) -> bool {
        self.0 == other.0
    }
}

impl ValidScenario {
    /// The embedded default scenario (the paper's experiment).
    pub fn paper_default() -> Self {
        Scenario::from_toml(DEFAULT_SCENARIO, "default scenario", &[])
            .expect("the embedded default scenario is valid (tested)")
    }

    /// The scenario itself, to edit (validate it again before running it).
    pub fn into_inner(self) -> Scenario {
        self.0
    }

    /// Sets the seed (every seed is valid).
    pub fn set_seed(&mut self, seed: u64) {
        self.0.seed = seed;
    }

    /// Sets the controller kind. Validation builds the scenario's own kind; the loop of
    /// another is checked when it is built ([`crate::Engine::new`], [`Self::check_loop_located`]).
    pub fn set_controller(&mut self, kind: ControllerKind) {
        self.0.controller.kind = kind;
    }

    /// Where the values came from.
    pub fn provenance(&self) -> &Provenance {
        &self.1
    }

    /// [`Scenario::check_loop`] with the error located by where the values came from.
    pub fn check_loop_located(&self, kind: ControllerKind) -> Result<(), ScenarioError> {
        self.0.check_loop(kind).map_err(|e| self.locate(e))
    }

    /// [`Self::check_loop_located`] for every built-in controller: a scenario that any of
    /// them can run (what `smcbench config` prints).
    pub fn check_every_loop(&self) -> Result<(), ScenarioError> {
        ControllerKind::ALL
            .into_iter()
            .try_for_each(|k| self.check_loop_located(k))
    }

    /// `e`, an error of this scenario, located by where its values came from.
    pub fn locate(&self, e: ScenarioError) -> ScenarioError {
        e.locate(&self.1, &self.0)
    }
}

impl std::ops::Deref for ValidScenario {
    type Target = Scenario;
    fn deref(&self) -> &Scenario {
        &self.0
    }
}

impl AsRef<Scenario> for ValidScenario {
    fn as_ref(&self) -> &Scenario {
        &self.0
    }
}

#[cfg(test)]
mod tests;
