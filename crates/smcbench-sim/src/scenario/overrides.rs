//! `--set` and the other ways of setting keys: parsing an override ([`parse_override`]),
//! setting it in a scenario's table ([`Scenario::set`], [`Scenario::with_values`]), reading a
//! key back ([`Scenario::value_text`], [`Scenario::has_key`]), the deep merges of a file over
//! the defaults (TOML tables, JSON objects), the scenario object of a JSON artifact, and the
//! deserialization that names the key of a type error or an unknown key.

use std::collections::BTreeMap;

use super::{
    compact, one_line, ControllerKind, Esc, Precision, Provenance, Scenario, ScenarioError,
    ValidScenario,
};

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
        .and_then(|mut t| t.remove("v"));
    match parsed {
        // a number too small for f64 (`1e-400`) reads as 0: refuse it rather than run with 0
        Some(toml::Value::Float(x)) if x == 0.0 && underflows(value) => {
            Err(ScenarioError::Invalid {
                origin: "--set".into(),
                line: None,
                key: path.join("."),
                value: value.into(),
                allowed: "0 or a magnitude of at least 5e-324 (this one underflows f64 to 0)"
                    .into(),
                related: None,
            })
        }
        Some(v) => Ok((path, v)),
        // a number too large for f64 (`1e400`) is not a word: say what is wrong with it
        None if value.parse::<f64>().is_ok_and(f64::is_infinite) => Err(err(&format!(
            "{} = {value} is out of range: allowed a finite number (this one overflows f64, |x| <= 1.8e308)",
            path.join(".")
        ))),
        None => Ok((path, toml::Value::String(value.to_string()))),
    }
}

/// Whether the number text `t` has a non-zero digit in its mantissa (so that reading it as
/// 0 means it underflowed).
fn underflows(t: &str) -> bool {
    let mantissa = t.split(['e', 'E']).next().unwrap_or("");
    mantissa.chars().any(|c| matches!(c, '1'..='9'))
}

/// Sets `path` (`key` or `section.key`) in a TOML table; a missing section is created (and
/// then rejected as an unknown key by deserialization).
pub(super) fn set_path(
    table: &mut toml::Table,
    path: &[String],
    value: toml::Value,
) -> Result<(), String> {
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

/// Deep-merges `over` into `base`: tables merge key by key, any other value replaces.
pub(super) fn merge_toml(base: &mut toml::Table, over: toml::Table) {
    for (k, v) in over {
        match (base.get_mut(&k), v) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => merge_toml(b, o),
            (_, v) => {
                base.insert(k, v);
            }
        }
    }
}

/// Deep-merges `over` into `base` (JSON objects).
pub(super) fn merge_json(base: &mut serde_json::Value, over: serde_json::Value) {
    match (base, over) {
        (serde_json::Value::Object(b), serde_json::Value::Object(o)) => {
            for (k, v) in o {
                match b.get_mut(&k) {
                    Some(slot) if slot.is_object() && v.is_object() => merge_json(slot, v),
                    _ => {
                        b.insert(k, v);
                    }
                }
            }
        }
        (b, o) => *b = o,
    }
}

/// The scenario object of a JSON artifact `v` (see [`Scenario::from_json`]): a run summary
/// (`controller` a string), a compare summary (`controllers`), a sweep manifest
/// (`sweep.scenario`), or `v` itself (a scenario object). An artifact whose controller is
/// custom (`"custom": true`, a manifest's `controller`, or a name that is not a built-in kind)
/// is refused: its scenario does not say which controller ran. So is one made on a user plant
/// (`custom_plant`): its scenario does not say which plant ran.
pub(super) fn artifact_scenario(
    mut v: serde_json::Value,
    origin: &str,
) -> Result<serde_json::Value, ScenarioError> {
    use serde_json::Value;
    let refuse = |name: &str, kind: Option<&Value>| {
        let kind = kind
            .and_then(Value::as_str)
            .map(|k| {
                format!(" (its scenario's controller.kind = {k} is not the controller that ran)")
            })
            .unwrap_or_default();
        ScenarioError::Parse {
            origin: origin.into(),
            line: None,
            message: format!(
                "made by the custom controller '{}' (from Python or the library); it cannot be rerun from the CLI{kind}",
                Esc(name)
            ),
            key: None,
        }
    };
    // a run or compare summary names the plant; a sweep manifest records it with its model
    let plant = v.get("custom_plant").and_then(|p| match p {
        Value::String(n) => Some(n.clone()),
        Value::Object(o) => Some(o.get("name").and_then(Value::as_str).unwrap_or("").into()),
        _ => None,
    });
    if let Some(plant) = plant {
        return Err(ScenarioError::Parse {
            origin: origin.into(),
            line: None,
            message: format!(
                "made on the user plant '{}' (from Python or the library); it cannot be rerun from the CLI (its scenario's plant is not the plant that ran)",
                Esc(&plant)
            ),
            key: None,
        });
    }
    let builtin = |n: &str| ControllerKind::parse(n).is_some();
    let is_manifest =
        v.get("sweep").and_then(|s| s.get("scenario")).is_some() && v.get("scenario").is_none();
    if is_manifest {
        let inner = v["sweep"]["scenario"].take();
        if let Some(name) = v.get("controller").and_then(Value::as_str) {
            return Err(refuse(name, inner.pointer("/controller/kind")));
        }
        return Ok(inner);
    }
    let Some(inner) = v.get_mut("scenario").map(Value::take) else {
        return Ok(v);
    };
    let kind = inner.pointer("/controller/kind");
    if let Some(name) = v.get("controller").and_then(Value::as_str) {
        if v.get("custom").and_then(Value::as_bool) == Some(true) || !builtin(name) {
            return Err(refuse(name, kind));
        }
    }
    if let Some(list) = v.get("controllers").and_then(Value::as_array) {
        let custom = list.iter().filter_map(Value::as_str).find(|n| !builtin(n));
        if let Some(name) = custom {
            return Err(refuse(name, None));
        }
    }
    Ok(inner)
}

/// Deserializes a scenario from any serde value, naming the key of a type error or an
/// unknown key (`controller.beta1: invalid type …`).
pub(super) fn deserialize_named<'de, D: serde::Deserializer<'de>>(
    d: D,
    origin: &str,
    lines: &BTreeMap<String, usize>,
) -> Result<Scenario, ScenarioError>
where
    D::Error: std::fmt::Display,
{
    serde_path_to_error::deserialize(d).map_err(|e| {
        let path = e.path().to_string();
        let message = one_line(&e.inner().to_string());
        // an unknown field is reported at its parent's path; name the field itself
        let key = match unknown_field(&message) {
            Some(f) if path == "." || path.is_empty() => f.to_string(),
            Some(f) if path == f || path.ends_with(&format!(".{f}")) => path,
            Some(f) => format!("{path}.{f}"),
            None => path,
        };
        let named = !(key.is_empty() || key == ".");
        ScenarioError::Parse {
            origin: origin.into(),
            line: lines.get(&key).copied(),
            message: if named {
                format!("{key}: {message}")
            } else {
                message
            },
            key: named.then_some(key),
        }
    })
}

/// The field name of serde's "unknown field `x`, expected …" message.
fn unknown_field(message: &str) -> Option<&str> {
    let rest = message.strip_prefix("unknown field `")?;
    rest.split('`').next()
}

impl Scenario {
    /// Sets one key from a `--set` argument (`section.key=value`) in place and returns the key
    /// path: an unknown key or a wrong type is refused now, with the message `--set` gives;
    /// ranges (which may depend on other keys) are checked by [`Scenario::validate`]. The
    /// Python binding's `Scenario.set` is this.
    pub fn set(&mut self, arg: &str) -> Result<String, ScenarioError> {
        let (path, value) = parse_override(arg)?;
        let mut table = self.table()?;
        set_path(&mut table, &path, value).map_err(|message| ScenarioError::Override {
            arg: arg.into(),
            message,
        })?;
        *self = deserialize_named(table, "--set", &BTreeMap::new())?;
        Ok(path.join("."))
    }

    /// This scenario with `values` set (`section.key` paths), deserialized and validated;
    /// errors name the key with origin `origin` (e.g. `--param`).
    pub fn with_values(
        &self,
        values: &[(Vec<String>, toml::Value)],
        origin: &str,
    ) -> Result<ValidScenario, ScenarioError> {
        let mut table = self.table()?;
        for (path, value) in values {
            set_path(&mut table, path, value.clone()).map_err(|message| {
                ScenarioError::Override {
                    arg: path.join("."),
                    message,
                }
            })?;
        }
        let s = deserialize_named(table, origin, &BTreeMap::new())?;
        let set: Vec<String> = values.iter().map(|(p, _)| p.join(".")).collect();
        s.validate_and_locate(&Provenance::new(origin).with_set(origin, set))
    }

    /// The value of `key` (`key` or `section.key`) as TOML text, numbers compact; empty when
    /// there is no such key.
    pub fn value_text(&self, key: &str) -> String {
        let Ok(table) = self.table() else {
            return String::new();
        };
        let v = match key.split_once('.') {
            Some((s, k)) => table.get(s).and_then(|t| t.get(k)),
            None => table.get(key),
        };
        match v {
            Some(toml::Value::Float(x)) => compact(*x),
            Some(v) => v.to_string(),
            None => String::new(),
        }
    }

    /// This scenario with every key present in its serialized form: the optional keys (the
    /// peers' gains) set where unset, the precision and the plant's kind, which are left out
    /// at their defaults, at f32 and dc-motor, and every plant's section. Not a scenario to
    /// run (it is not valid: a section its kind does not read).
    pub(super) fn with_every_key(&self) -> Scenario {
        let mut full = self.clone();
        let c = &mut full.controller;
        c.precision = Precision::F32;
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
        // the plant's kind, left out at the voice coil, and every plant's section
        full.plant.kind = crate::plants::PlantKind::DcMotor;
        full.dc_motor.get_or_insert_with(Default::default);
        full.pendulum.get_or_insert_with(Default::default);
        full
    }

    /// Whether `path` (`key` or `section.key`) names a key of the scenario.
    pub fn has_key(&self, path: &[String]) -> bool {
        let Ok(table) = self.with_every_key().table() else {
            return false;
        };
        match path {
            [k] => table.contains_key(k),
            [s, k] => table
                .get(s)
                .and_then(|t| t.as_table())
                .is_some_and(|t| t.contains_key(k)),
            _ => false,
        }
    }

    /// The scenario as a TOML table.
    pub(super) fn table(&self) -> Result<toml::Table, ScenarioError> {
        toml::Table::try_from(self).map_err(|e| ScenarioError::Parse {
            origin: "scenario".into(),
            line: None,
            message: one_line(&e.to_string()),
            key: None,
        })
    }
}
