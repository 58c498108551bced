//! Scenario files (docs/model.md §11): TOML with serde, unknown keys rejected, every value validated
//! with an error that names the key, the value, the allowed range and the line.

use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Serialize};
use smcbench_core::{ParamError, Reason};

pub use crate::controllers::{
    ControllerKind, ControllerSection, Derivation, DetectorName, LoopParts, ParamSource, Precision,
};
pub use crate::sections::{
    DisturbanceSection, EstimatorSection, IntegratorSection, MetricsSection, PlantSection,
    SensorSection, SurfaceKind, SurfaceSection,
};

/// The embedded default scenario: the paper's experiment (Sec. IV).
pub const DEFAULT_SCENARIO: &str = include_str!("../../../scenarios/default.toml");

/// The largest number of control samples a run may have (10⁹: 28 h of simulated time at
/// 10 kHz, about 2 min of compute). Beyond that a run is refused rather than left to run for
/// days; traces are streamed, so memory is not the limit.
pub const MAX_SAMPLES: f64 = 1e9;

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

/// A number for a message: the shortest text that reads back to the same `f64` when it is
/// short (`0.85`, `1e300`, `5e-324`), else rounded to four significant digits, as a decimal
/// when that is short (`0.0124` for 0.012400000000000001) and in exponent form otherwise
/// (`3.142e15`), never 300 digits. The core's [`smcbench_core::Compact`], the one formatter
/// of every message.
pub fn compact(v: f64) -> String {
    smcbench_core::Compact(v).to_string()
}

/// Whether `c` is never shown raw in text for a terminal: the controls (C0, DEL, C1: what
/// `char::is_control` says), which a terminal acts on, and the Unicode bidirectional
/// formatting characters (the marks U+061C, U+200E, U+200F, the embeddings and overrides
/// U+202A–U+202E, the isolates U+2066–U+2069), which reorder the text around them so that a
/// name can read as another. [`Esc`] and the CLI's terminal escaping use this one rule.
pub fn is_hidden(c: char) -> bool {
    c.is_control()
        || matches!(
            c,
            '\u{61c}' | '\u{200e}' | '\u{200f}' | '\u{202a}'..='\u{202e}' | '\u{2066}'..='\u{2069}'
        )
}

/// User text in a one-line message: control and bidirectional formatting characters
/// ([`is_hidden`]: a newline in a key, a file name or a `--set` argument) are written as
/// escapes (`\n`, `\t`, `\u{1b}`, `\u{202e}`), everything else as is.
pub struct Esc<'a>(pub &'a str);

impl std::fmt::Display for Esc<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        for c in self.0.chars() {
            if is_hidden(c) {
                write!(f, "{}", c.escape_default())?;
            } else {
                write!(f, "{c}")?;
            }
        }
        Ok(())
    }
}

/// Why a scenario was rejected.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("cannot read scenario {}: {}", Esc(path), Esc(message))]
    Io {
        /// The path.
        path: String,
        /// The OS message.
        message: String,
    },
    /// TOML syntax or type error, or an unknown key.
    #[error("{}{}: {}", Esc(origin), line.map(|l| format!(" line {l}")).unwrap_or_default(), Esc(message))]
    Parse {
        /// File name or `--set`.
        origin: String,
        /// 1-based line, when known.
        line: Option<usize>,
        /// The parser's message (beginning with the key, when it is known).
        message: String,
        /// The key (`section.key`) the error is about, when it is known.
        key: Option<String>,
    },
    /// A value out of range. When its range depends on other keys (`related`) and one of
    /// those was set by the user rather than the key itself, that key is blamed and both are
    /// named with their values.
    #[error("{}", invalid_text(origin, *line, key, value, allowed, related.as_ref().and_then(|r| r.blame.as_ref())))]
    Invalid {
        /// File name, `--set` or `scenario`.
        origin: String,
        /// 1-based line (of the blamed key), when known.
        line: Option<usize>,
        /// The key path, e.g. `controller.beta1`.
        key: String,
        /// The rejected value.
        value: String,
        /// The allowed range.
        allowed: String,
        /// The keys the allowed range depends on and the one blamed, when it depends on
        /// others (`controller.beta1` for `beta2`'s `(-1, beta1]`, `duration` for
        /// `metrics.steady_from`).
        related: Option<Box<Related>>,
    },
    /// A derived value out of range: a peer's gain that is not set, computed by its rule from
    /// other keys, or the terminal surface's δ.
    #[error("{0}")]
    Derived(Box<DerivedError>),
    /// A `--set` argument that is not `section.key=value`.
    #[error("--set {}: {}", Esc(arg), Esc(message))]
    Override {
        /// The argument as given.
        arg: String,
        /// What is wrong.
        message: String,
    },
}

/// The keys the range of an out-of-range value depends on ([`ScenarioError::Invalid`]), and
/// the one of them blamed.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Related {
    /// The keys the allowed range depends on.
    pub peers: Vec<String>,
    /// The key among `peers` the user set (by `--set`, `--param` or in the file) and its
    /// value, when it is blamed rather than the key itself.
    pub blame: Option<(String, String)>,
}

/// A derived value out of range, with the rule and the keys it was computed from.
#[derive(Debug, PartialEq)]
pub struct DerivedError {
    /// File name, `--set`, `--param` or `scenario`.
    pub origin: String,
    /// 1-based line of the key blamed, when known.
    pub line: Option<usize>,
    /// The derived quantity, e.g. `controller.k1`.
    pub key: String,
    /// Its value.
    pub value: String,
    /// Its allowed range.
    pub allowed: String,
    /// The rule that derived it.
    pub rule: String,
    /// The keys the rule reads.
    pub from: Vec<String>,
    /// The keys the allowed range depends on (`controller.r2` for r1's `(r2, inf)`).
    pub peers: Vec<String>,
    /// The key among `peers` and `from` the user set (by `--set`, `--param` or in the file) and its value.
    pub blame: Option<(String, String)>,
}

/// The text of [`ScenarioError::Invalid`].
fn invalid_text(
    origin: &str,
    line: Option<usize>,
    key: &str,
    value: &str,
    allowed: &str,
    blame: Option<&(String, String)>,
) -> String {
    let at = line.map(|l| format!(" line {l}")).unwrap_or_default();
    match blame {
        None => format!(
            "{}{at}: {} = {} is out of range: allowed {}",
            Esc(origin),
            Esc(key),
            Esc(value),
            Esc(allowed)
        ),
        Some((b, v)) => format!(
            "{}{at}: {} = {} makes {} = {} out of range: allowed {}; change {} or {}",
            Esc(origin),
            Esc(b),
            Esc(v),
            Esc(key),
            Esc(value),
            Esc(allowed),
            Esc(b),
            Esc(key)
        ),
    }
}

impl std::fmt::Display for DerivedError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", Esc(&self.origin))?;
        if let Some(l) = self.line {
            write!(f, " line {l}")?;
        }
        let (key, from) = (&self.key, self.from.join(", "));
        match &self.blame {
            Some((b, v)) => write!(f, ": {} = {} makes the derived {key}", Esc(b), Esc(v))?,
            None => write!(f, ": the derived {key}")?,
        }
        write!(
            f,
            " = {} out of range: allowed {}; derived by the rule {} from {from}",
            self.value, self.allowed, self.rule
        )?;
        let settable = key.contains('.');
        match (&self.blame, settable) {
            (Some((b, _)), true) => write!(f, "; change {b} or set {key}"),
            (Some((b, _)), false) => write!(f, "; change {b}"),
            (None, true) => write!(f, "; set {key} or change those"),
            (None, false) => Ok(()),
        }
    }
}

/// Where a scenario's values came from, for an error to blame the key the user set: the file
/// (`origin`, and the line of each key in it) and the keys set on top of it, in order (by
/// `--set`, `--param`, the Python `Scenario.set` or the tuner's page), located as
/// `set_origin`. See [`Scenario::validate_and_locate`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Provenance {
    /// File name, `default scenario`, `scenario` …
    pub origin: String,
    /// The 1-based line of each key (`section.key`) in the file, when it is a TOML text.
    pub lines: BTreeMap<String, usize>,
    /// The keys set on top of the file, in the order they were set.
    pub set: Vec<String>,
    /// Where `set` came from: `--set`, `--param` …
    pub set_origin: String,
}

impl Provenance {
    /// A scenario from `origin` with no known lines and nothing set on top.
    pub fn new(origin: &str) -> Self {
        Self {
            origin: origin.into(),
            lines: BTreeMap::new(),
            set: Vec::new(),
            set_origin: "--set".into(),
        }
    }

    /// A scenario read from the TOML `text` named `origin`: the lines of its keys are known.
    pub fn toml(origin: &str, text: &str) -> Self {
        Self {
            lines: key_lines(text),
            ..Self::new(origin)
        }
    }

    /// The same, with `keys` set on top by `set_origin`.
    pub fn with_set(mut self, set_origin: &str, keys: Vec<String>) -> Self {
        self.set_origin = set_origin.into();
        self.set = keys;
        self
    }
}

impl ScenarioError {
    /// An out-of-range error with no location yet.
    pub fn invalid(key: &str, value: impl ToString, allowed: impl ToString) -> Self {
        Self::invalid_relative(key, value, allowed, &[])
    }

    /// An out-of-range error whose range depends on the keys `peers`, with no location yet.
    pub fn invalid_relative(
        key: &str,
        value: impl ToString,
        allowed: impl ToString,
        peers: &[&str],
    ) -> Self {
        Self::Invalid {
            origin: "scenario".into(),
            line: None,
            key: key.into(),
            value: value.to_string(),
            allowed: allowed.to_string(),
            related: (!peers.is_empty()).then(|| {
                Box::new(Related {
                    peers: peers.iter().map(|p| p.to_string()).collect(),
                    blame: None,
                })
            }),
        }
    }

    /// The key the error blames: the one the user set among the key and those its range or
    /// rule depends on, else the key itself; `None` for an error that names no key (a file
    /// that cannot be read, a malformed `--set`).
    pub fn key(&self) -> Option<&str> {
        match self {
            Self::Invalid { key, related, .. } => Some(
                related
                    .as_ref()
                    .and_then(|r| r.blame.as_ref())
                    .map_or(key, |b| &b.0),
            ),
            Self::Derived(d) => Some(d.blame.as_ref().map_or(&d.key, |b| &b.0)),
            Self::Parse { key, .. } => key.as_deref(),
            // `section.key=value` as given: the key is what precedes `=`
            Self::Override { arg, .. } => arg
                .split_once('=')
                .map(|(k, _)| k.trim())
                .filter(|k| !k.is_empty()),
            Self::Io { .. } => None,
        }
    }

    /// The same error with its origin and line set (only `Invalid` carries them).
    pub fn located(self, origin: &str, line: Option<usize>) -> Self {
        match self {
            Self::Invalid {
                key,
                value,
                allowed,
                related,
                ..
            } => Self::Invalid {
                origin: origin.into(),
                line,
                key,
                value,
                allowed,
                related,
            },
            Self::Derived(mut d) => {
                d.origin = origin.into();
                d.line = line;
                Self::Derived(d)
            }
            other => other,
        }
    }

    /// The error of building a loop from a scenario: `e` named by its key, or, for a value
    /// derived by a rule, by the rule and the keys it reads.
    pub fn from_source(source: crate::controllers::ParamSource, e: ParamError) -> Self {
        let peers: Vec<String> = source.peers.iter().map(|p| p.to_string()).collect();
        match source.derived {
            None => {
                Self::invalid_relative(source.key, compact(e.value), e.allowed(), &source.peers)
            }
            Some(d) => Self::Derived(Box::new(DerivedError {
                origin: "scenario".into(),
                line: None,
                key: source.key.into(),
                value: compact(e.value),
                allowed: e.allowed().into(),
                rule: d.rule.into(),
                from: d.from.into_iter().map(String::from).collect(),
                peers,
                blame: None,
            })),
        }
    }

    /// This error located by `p`: among its key, the keys its range depends on and (for a
    /// derived value) the rule's inputs, the one set last on top of the file is blamed (at
    /// `p.set_origin`), else the first that stands in the file (at its line); a blamed key
    /// other than the error's own is named with its value in `scenario`.
    pub fn locate(self, p: &Provenance, scenario: &Scenario) -> Self {
        let (own, candidates): (&str, Vec<&String>) = match &self {
            Self::Invalid { key, related, .. } => {
                (key, related.iter().flat_map(|r| r.peers.iter()).collect())
            }
            Self::Derived(d) => (&d.key, d.peers.iter().chain(&d.from).collect()),
            _ => return self.located(&p.origin, None),
        };
        let own = own.to_string();
        let all: Vec<&str> = std::iter::once(own.as_str())
            .chain(candidates.iter().map(|k| k.as_str()))
            .collect();
        let by_set = all
            .iter()
            .filter_map(|k| p.set.iter().rposition(|s| s == k).map(|i| (i, *k)))
            .max_by_key(|(i, _)| *i)
            .map(|(_, k)| k.to_string());
        let (blamed, origin, line) = match by_set {
            Some(k) => (Some(k), p.set_origin.as_str(), None),
            None => match all.iter().find(|k| p.lines.contains_key(**k)) {
                Some(k) => (
                    Some(k.to_string()),
                    p.origin.as_str(),
                    p.lines.get(*k).copied(),
                ),
                None => (None, p.origin.as_str(), None),
            },
        };
        let blame = blamed.filter(|k| *k != own).map(|k| {
            let v = scenario.value_text(&k);
            (k, v)
        });
        match self.located(origin, line) {
            Self::Invalid {
                origin,
                line,
                key,
                value,
                allowed,
                mut related,
            } => {
                if let Some(r) = &mut related {
                    r.blame = blame;
                }
                Self::Invalid {
                    origin,
                    line,
                    key,
                    value,
                    allowed,
                    related,
                }
            }
            Self::Derived(mut d) => {
                d.blame = blame;
                Self::Derived(d)
            }
            other => other,
        }
    }

    /// Maps a core parameter error to the scenario key it came from, out of context (the
    /// error of a loop built from a scenario is located by [`LoopParts::param_source`]).
    pub fn from_param(e: ParamError) -> Self {
        let key = crate::controllers::key_of(e.param, None);
        let peers: Vec<&str> = match e.reason {
            Reason::Relative { peer, .. } => vec![crate::controllers::key_of(peer, None)],
            Reason::NotFinite | Reason::OutOfRange { .. } => Vec::new(),
        };
        Self::invalid_relative(key, compact(e.value), e.allowed(), &peers)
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
                out.entry(section.clone()).or_insert(i + 1);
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
    let line = e.span().map(|s| line_of(text, s.start));
    // the key written on that line, if any (`seed = 18446744073709551615`)
    let key = line.and_then(|l| {
        key_lines(text)
            .into_iter()
            .find(|(k, at)| *at == l && !is_section_line(text, l, k))
            .map(|(k, _)| k)
    });
    let message = one_line(e.message());
    ScenarioError::Parse {
        origin: origin.into(),
        line,
        message: match &key {
            Some(k) => format!("{k}: {message}"),
            None => message,
        },
        key,
    }
}

/// Whether line `l` (1-based) of `text` is the header of section `k` rather than a key.
fn is_section_line(text: &str, l: usize, k: &str) -> bool {
    text.lines()
        .nth(l - 1)
        .is_some_and(|t| t.trim_start().starts_with('[') && !k.contains('.'))
}

/// The key path (`plant.mass`) of the value at byte `offset` of a JSON text, by a scan of
/// its strings, colons and brackets (for a parser error that names only a line and a
/// column); a summary's `scenario.` prefix is dropped.
fn json_path_at(text: &str, offset: usize) -> Option<String> {
    let b = text.as_bytes();
    let end = offset.min(b.len());
    // per open container: the key being read (objects), `None` in arrays
    let mut stack: Vec<Option<String>> = Vec::new();
    let mut last: Option<String> = None;
    let mut i = 0;
    while i < end {
        match b[i] {
            b'"' => {
                let start = i + 1;
                i += 1;
                while i < b.len() && b[i] != b'"' {
                    i += if b[i] == b'\\' { 2 } else { 1 };
                }
                last = text.get(start..i.min(b.len())).map(str::to_string);
            }
            b':' => {
                if let Some(top) = stack.last_mut() {
                    *top = last.take();
                }
            }
            b'{' | b'[' => stack.push(None),
            b'}' | b']' => {
                stack.pop();
            }
            b',' => {
                if let Some(top) = stack.last_mut() {
                    *top = None;
                }
            }
            _ => {}
        }
        i += 1;
    }
    let path: Vec<String> = stack.into_iter().flatten().collect();
    let path = path.join(".");
    let path = path
        .strip_prefix("scenario.")
        .map(str::to_string)
        .unwrap_or(path);
    (!path.is_empty()).then_some(path)
}

/// The byte offset of 1-based `line` and `column` in `text`.
fn offset_of(text: &str, line: usize, column: usize) -> usize {
    let start: usize = text
        .split_inclusive('\n')
        .take(line.saturating_sub(1))
        .map(str::len)
        .sum();
    (start + column.saturating_sub(1)).min(text.len())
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

/// Deep-merges `over` into `base`: tables merge key by key, any other value replaces.
fn merge_toml(base: &mut toml::Table, over: toml::Table) {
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
fn merge_json(base: &mut serde_json::Value, over: serde_json::Value) {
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
/// is refused: its scenario does not say which controller ran.
fn artifact_scenario(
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

/// The largest scenario file read (1 MiB); the default is 4 KiB.
pub const MAX_FILE_BYTES: u64 = 1 << 20;

/// Deserializes a scenario from any serde value, naming the key of a type error or an
/// unknown key (`controller.beta1: invalid type …`).
fn deserialize_named<'de, D: serde::Deserializer<'de>>(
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

    /// Validates (as [`Scenario::validate`]) and locates an error by where the values came
    /// from: the key the user set is blamed, by its `--set` (or `--param`, …) or its line in
    /// the file. The CLI, the Python binding and the tuner all validate through here. The
    /// result keeps `p`, so that a loop built later for another controller
    /// ([`crate::Engine::new`]) is blamed the same way.
    pub fn validate_and_locate(&self, p: &Provenance) -> Result<ValidScenario, ScenarioError> {
        match self.validate() {
            Ok(mut v) => {
                v.1 = std::sync::Arc::new(p.clone());
                Ok(v)
            }
            Err(e) => Err(e.locate(p, self)),
        }
    }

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
    /// peers' gains) set where unset, and the precision, which is left out at its default, at
    /// f32.
    fn with_every_key(&self) -> Scenario {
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
    fn table(&self) -> Result<toml::Table, ScenarioError> {
        toml::Table::try_from(self).map_err(|e| ScenarioError::Parse {
            origin: "scenario".into(),
            line: None,
            message: one_line(&e.to_string()),
            key: None,
        })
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

    /// The sections the control loop is built from.
    pub fn parts(&self) -> LoopParts<'_> {
        LoopParts {
            controller: &self.controller,
            surface: &self.surface,
            plant: &self.plant,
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

    /// D/(K·U): the disturbance-to-control ratio in force units.
    pub fn ratio(&self) -> f64 {
        self.disturbance.bound / (self.plant.gain * self.controller.amplitude)
    }

    /// Checks every value: finite first, then range. Core objects are built too, so their
    /// checks run here and the engine can never meet an invalid value.
    pub fn validate(&self) -> Result<ValidScenario, ScenarioError> {
        fn num(key: &str, v: f64, allowed: &str, ok: bool) -> Result<(), ScenarioError> {
            num_in(key, v, allowed.to_string(), ok)
        }
        fn num_in(key: &str, v: f64, allowed: String, ok: bool) -> Result<(), ScenarioError> {
            num_rel(key, v, allowed, &[], ok)
        }
        // a range that depends on the keys `peers`
        fn num_rel(
            key: &str,
            v: f64,
            allowed: String,
            peers: &[&str],
            ok: bool,
        ) -> Result<(), ScenarioError> {
            if !v.is_finite() {
                return Err(ScenarioError::invalid(key, compact(v), "a finite number"));
            }
            if !ok {
                return Err(ScenarioError::invalid_relative(
                    key,
                    compact(v),
                    allowed,
                    peers,
                ));
            }
            Ok(())
        }
        // an optional key (a peer's gain): its own range whatever controller runs; the rules
        // that relate it to other keys are checked when its controller is built
        fn opt(
            key: &str,
            v: Option<f64>,
            allowed: &str,
            ok: fn(f64) -> bool,
        ) -> Result<(), ScenarioError> {
            match v {
                Some(x) => num(key, x, allowed, ok(x)),
                None => Ok(()),
            }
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
        let half_rate = format!("(0, sensor.rate/2) = (0, {})", compact(rate / 2.0));
        num_rel(
            "disturbance.random_bandwidth",
            d.random_bandwidth,
            half_rate.clone(),
            &["sensor.rate"],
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
        num_rel(
            "estimator.cutoff",
            s.estimator.cutoff,
            half_rate,
            &["sensor.rate"],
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
        num_rel(
            "controller.stall_time",
            c.stall_time,
            format!("[1/sensor.rate, 1e3] s = [{}, 1000] s", compact(1.0 / rate)),
            &["sensor.rate"],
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
        num_rel(
            "metrics.steady_from",
            m.steady_from,
            format!("[0, duration) = [0, {})", compact(s.duration)),
            &["duration"],
            m.steady_from >= 0.0 && m.steady_from < s.duration,
        )?;
        num_rel(
            "metrics.chatter_min_freq",
            m.chatter_min_freq,
            format!("[0, sensor.rate/2) = [0, {})", compact(rate / 2.0)),
            &["sensor.rate"],
            m.chatter_min_freq >= 0.0 && m.chatter_min_freq < rate / 2.0,
        )?;
        if s.step_size() == 0.0 {
            return Err(ScenarioError::invalid_relative(
                "reference",
                compact(s.reference),
                "a value different from plant.x0 (the settling band is a fraction of the step)",
                &["plant.x0"],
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
            return Err(ScenarioError::invalid_relative(
                "duration",
                compact(s.duration),
                format!(
                    "at least one sample period 1/rate = {} s",
                    compact(1.0 / rate)
                ),
                &["sensor.rate"],
            ));
        }
        if n > MAX_SAMPLES {
            return Err(ScenarioError::invalid_relative(
                "duration",
                compact(s.duration),
                format!(
                    "at most {MAX_SAMPLES:e} samples, i.e. duration <= {} s at rate {} Hz",
                    compact(MAX_SAMPLES / rate),
                    compact(rate)
                ),
                &["sensor.rate"],
            ));
        }
        // each controller's own keys in their own ranges whatever controller runs (the
        // rules that relate them to other keys are checked when their controller is built)
        num(
            "controller.beta",
            c.beta,
            "[0, 1)",
            (0.0..1.0).contains(&c.beta),
        )?;
        num("controller.gamma", c.gamma, "[1, inf)", c.gamma >= 1.0)?;
        num(
            "controller.beta1",
            c.beta1,
            "[0, 1)",
            (0.0..1.0).contains(&c.beta1),
        )?;
        num(
            "controller.beta2",
            c.beta2,
            "(-1, beta1]",
            c.beta2 > -1.0 && c.beta2 < 1.0,
        )?;
        let pos = |v: f64| v > 0.0;
        let nonneg = |v: f64| v >= 0.0;
        opt("controller.r1", c.r1, "(0, inf)", pos)?;
        opt("controller.r2", c.r2, "(0, inf)", pos)?;
        opt("controller.k1", c.k1, "(0, inf)", pos)?;
        opt("controller.k2", c.k2, "(0, inf)", pos)?;
        opt("controller.slope", c.slope, "[0, inf)", nonneg)?;
        opt("controller.kp", c.kp, "[0, inf)", nonneg)?;
        opt("controller.kd", c.kd, "[0, inf)", nonneg)?;
        opt("controller.ki", c.ki, "[0, inf)", nonneg)?;
        // Build the controller that runs, so that its checks run now (a loop for another
        // controller is checked, and its error located the same way, by `Engine::new`).
        s.check_loop(s.controller.kind)?;
        Ok(ValidScenario(
            s.clone(),
            std::sync::Arc::new(Provenance::new("scenario")),
        ))
    }
}

impl Scenario {
    /// Builds the loop of `kind` (in the scenario's precision) so that the core's checks run;
    /// an error is named by its key (not yet located).
    pub fn check_loop(&self, kind: ControllerKind) -> Result<(), ScenarioError> {
        let parts = self.parts();
        if let Err(e) = kind.control_loop(parts) {
            return Err(ScenarioError::from_source(parts.param_source(kind, &e), e));
        }
        // in single precision every parameter must also survive the rounding to f32
        if self.controller.precision == Precision::F32 {
            if let Err(e) = kind.control_loop_f32(parts) {
                return Err(ScenarioError::from_source(parts.param_source(kind, &e), e));
            }
        }
        Ok(())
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
mod tests {
    use super::*;

    fn with(overrides: &[&str]) -> Result<Scenario, ScenarioError> {
        let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
        Scenario::from_toml(DEFAULT_SCENARIO, "default.toml", &o).map(ValidScenario::into_inner)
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

    /// The core's `paper` constants (the C ABI's paper parameters, the chatter gain) are the
    /// embedded default scenario's values, and the laws' defaults are its controller's.
    #[test]
    fn the_paper_constants_are_the_default_scenario() {
        use smcbench_core::paper;
        let s = Scenario::paper_default();
        assert_eq!(s.plant.mass, paper::MASS);
        assert_eq!(s.plant.gain, paper::GAIN);
        assert_eq!(s.plant.lag, paper::LAG);
        assert_eq!(s.plant.gravity, paper::GRAVITY);
        assert_eq!(s.plant.gravity_compensation, paper::GRAVITY_COMPENSATION);
        assert_eq!(s.disturbance.bound, paper::DISTURBANCE_BOUND);
        assert_eq!(s.reference - s.plant.x0, paper::STEP);
        assert_eq!(s.surface.alpha, paper::ALPHA);
        assert_eq!(s.surface.slope, paper::LINEAR_SLOPE);
        assert_eq!(s.sensor.rate, paper::RATE);
        assert_eq!(s.sensor.noise_std, paper::NOISE_STD);
        assert_eq!(paper::CHATTER_GAIN, s.plant.gain / s.plant.mass);
        let es = smcbench_core::EsSosmcParams::default();
        assert_eq!(
            (
                s.controller.amplitude,
                s.controller.beta1,
                s.controller.beta2
            ),
            (es.amplitude, es.beta1, es.beta2)
        );
    }

    #[test]
    fn serialized_scenario_loads_back_identical() {
        let s = Scenario::paper_default();
        let back = Scenario::from_toml(&s.to_toml(), "roundtrip", &[]).unwrap();
        assert_eq!(s, back.into_inner());
    }

    #[test]
    fn precision_is_serialized_only_when_it_is_not_f64() {
        // default runs keep their summary.json byte for byte: no precision key
        let s = Scenario::paper_default();
        assert_eq!(s.controller.precision, Precision::F64);
        let json = serde_json::to_string(&s).unwrap();
        assert!(!json.contains("precision"), "{json}");
        assert!(!s.to_toml().contains("precision"));
        // f32 is written and loads back from TOML and from a summary's JSON
        let f = Scenario::from_toml("", "t", &["controller.precision=\"f32\"".into()]).unwrap();
        assert_eq!(f.controller.precision, Precision::F32);
        let json = serde_json::to_string(&*f).unwrap();
        assert!(json.contains(r#""precision":"f32""#), "{json}");
        let back = Scenario::from_json(&json, "j", &[]).unwrap();
        assert_eq!(back, f);
        let back = Scenario::from_toml(&f.to_toml(), "t", &[]).unwrap();
        assert_eq!(back, f);
        assert!(s.has_key(&["controller".into(), "precision".into()]));
    }

    #[test]
    fn precision_accepts_only_f64_and_f32() {
        for bad in ["f16", "double", "F32", "32"] {
            let e = Scenario::from_toml("", "t", &[format!("controller.precision=\"{bad}\"")])
                .unwrap_err();
            assert!(e.to_string().contains("controller.precision"), "{e}");
        }
        for kind in ControllerKind::ALL {
            assert!(kind.keys().contains(&"precision"), "{kind:?}");
        }
    }

    #[test]
    fn precision_f32_rejects_a_parameter_that_rounds_out_of_range() {
        // beta1 = 1 - 1e-9 is valid in f64 but rounds to 1.0 in f32
        let ok = Scenario::from_toml("", "t", &["controller.beta1=0.999999999".into()]);
        assert!(ok.is_ok());
        let e = Scenario::from_toml(
            "",
            "t",
            &[
                "controller.beta1=0.999999999".into(),
                "controller.precision=\"f32\"".into(),
            ],
        )
        .unwrap_err();
        assert!(e.to_string().contains("controller.beta1"), "{e}");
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
                allowed: "[0, 1)".into(),
                related: None,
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
    fn set_checks_keys_and_types_now_and_ranges_at_validation() {
        let mut s = Scenario::paper_default();
        assert_eq!(s.set("controller.beta1=0.9").unwrap(), "controller.beta1");
        assert_eq!(s.controller.beta1, 0.9);
        // out of range is accepted by set (it may depend on keys set next) and refused later
        s.set("duration=0.5").unwrap();
        assert!(s.validate().is_err());
        s.set("metrics.steady_from=0.25").unwrap();
        s.validate().unwrap();
        let before = s.clone();
        for bad in ["controller.nope=1", "duration=abc", "controller=1", "x"] {
            let e = s.set(bad).unwrap_err().to_string();
            assert!(e.starts_with("--set"), "{bad}: {e}");
            assert_eq!(s, before, "{bad} left the scenario unchanged");
        }
    }

    #[test]
    fn seed_above_i64_max_round_trips_through_toml_and_json() {
        for seed in [0, 1, i64::MAX as u64, i64::MAX as u64 + 1, u64::MAX] {
            let mut s = Scenario::paper_default();
            s.seed = seed;
            let toml = s.to_toml();
            assert_eq!(
                Scenario::from_toml(&toml, "t", &[]).unwrap().into_inner(),
                s
            );
            let annotated = s.to_annotated_toml();
            assert_eq!(
                Scenario::from_toml(&annotated, "a", &[])
                    .unwrap()
                    .into_inner(),
                s
            );
            let json = serde_json::to_string(&s).unwrap();
            assert_eq!(
                Scenario::from_json(&json, "j", &[]).unwrap().into_inner(),
                s
            );
            // an integer while TOML can hold one (the golden files keep `"seed": 1`)
            assert_eq!(
                json.contains(&format!("\"seed\":{seed},")),
                seed <= i64::MAX as u64,
                "{json}"
            );
        }
        let s = with(&["seed=\"18446744073709551615\""]).unwrap();
        assert_eq!(s.seed, u64::MAX);
        for bad in [
            "seed=-1",
            "seed=1.0",
            "seed=\"-1\"",
            "seed=\"18446744073709551616\"",
        ] {
            let e = with(&[bad]).unwrap_err().to_string();
            assert!(e.contains("seed"), "{bad}: {e}");
        }
    }

    #[test]
    fn derived_gain_error_names_the_rule_and_blames_the_key_set() {
        let e = with(&["controller.kind=super-twisting", "controller.slope=0"]).unwrap_err();
        let ScenarioError::Derived(d) = &e else {
            panic!("{e:?}");
        };
        assert_eq!(d.key, "controller.k1");
        assert_eq!(d.origin, "--set");
        assert_eq!(d.blame, Some(("controller.slope".into(), "0".into())));
        assert!(d.from.iter().any(|k| k == "plant.mass"), "{d:?}");
        // unlocated, it still lists every input of the rule
        let mut s = Scenario::paper_default();
        s.plant.mass = 5e-324;
        let e = s.validate().unwrap_err().to_string();
        assert!(e.contains("delta") && e.contains("plant.mass"), "{e}");
        // a gain that is set is itself to blame
        let e = with(&[
            "controller.kind=super-twisting",
            "controller.slope=0",
            "controller.k1=1",
        ])
        .unwrap_err();
        assert!(
            matches!(&e, ScenarioError::Derived(d) if d.key == "controller.k2"),
            "{e:?}"
        );
        let e = with(&["controller.r2=0"]).unwrap_err();
        assert!(
            matches!(&e, ScenarioError::Invalid { key, origin, .. } if key == "controller.r2" && origin == "--set"),
            "{e:?}"
        );
    }

    #[test]
    fn numbers_in_errors_are_compact() {
        let e = with(&["plant.mass=-1e300"]).unwrap_err().to_string();
        assert!(e.contains("plant.mass = -1e300 is out"), "{e}");
        let e = with(&["duration=1e300"]).unwrap_err().to_string();
        assert!(e.contains("duration = 1e300 ") && e.len() < 160, "{e}");
        assert_eq!(compact(1.0 / 3.0), "0.3333");
        assert_eq!(compact(0.85), "0.85");
        assert_eq!(compact(124.0 * 1e-4), "0.0124");
        assert_eq!(compact(std::f64::consts::PI * 1e15), "3.142e15");
        assert_eq!(compact(-1.0 / 3.0 * 1e-200), "-3.333e-201");
    }

    #[test]
    fn a_range_relative_to_a_set_key_blames_the_set() {
        let e = with(&["duration=0.1"]).unwrap_err();
        assert!(
            matches!(&e, ScenarioError::Invalid { key, origin, line: None, .. } if key == "metrics.steady_from" && origin == "--set"),
            "{e:?}"
        );
        assert!(e.to_string().contains("[0, duration) = [0, 0.1)"), "{e}");
    }

    /// The default scenario (origin `default scenario`, as the CLI loads it) with `--set`s.
    fn cli(overrides: &[&str]) -> Result<ValidScenario, ScenarioError> {
        let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
        Scenario::from_toml(DEFAULT_SCENARIO, "default scenario", &o)
    }

    #[test]
    fn a_twisting_key_set_is_blamed_and_does_not_block_another_controller() {
        // `--controller twisting --set controller.r2=1`: r2 is blamed, not the file's amplitude
        let mut v = cli(&["controller.r2=1"]).expect("es-sosmc does not read r2");
        assert!(crate::Engine::new(&v, ControllerKind::EsSosmc).is_ok());
        v.set_controller(ControllerKind::Twisting);
        let Err(e) = crate::Engine::new(&v, ControllerKind::Twisting) else {
            panic!("r2 = 1 > r1 = 2U/3 is refused");
        };
        assert_eq!(e.key(), Some("controller.r2"), "{e}");
        let m = e.to_string();
        assert!(
            m.starts_with("--set: controller.r2 = 1 makes the derived controller.r1 = 0.5333"),
            "{m}"
        );
        assert!(!m.contains("line"), "{m}");
        // the scenario's own kind is built at validation, with the same blame
        let e = cli(&["controller.kind=twisting", "controller.r2=1"]).unwrap_err();
        assert_eq!(e.key(), Some("controller.r2"), "{e}");
        // and a loop for every kind (what `config` prints) is refused the same way
        let e = cli(&["controller.r2=1"])
            .unwrap()
            .check_every_loop()
            .unwrap_err();
        assert_eq!(e.key(), Some("controller.r2"), "{e}");
    }

    #[test]
    fn a_rate_set_is_blamed_for_the_sample_count_it_makes() {
        let e = cli(&["sensor.rate=1e300"]).unwrap_err();
        assert_eq!(e.key(), Some("sensor.rate"), "{e}");
        let m = e.to_string();
        assert!(
            m.starts_with("--set: sensor.rate = 1e300 makes duration = 1 out of range"),
            "{m}"
        );
        assert!(!m.contains("line 6"), "{m}");
    }

    #[test]
    fn beta1_set_is_blamed_with_its_value_for_beta2() {
        let e = cli(&["controller.beta1=0"]).unwrap_err();
        assert_eq!(e.key(), Some("controller.beta1"), "{e}");
        assert_eq!(
            e.to_string(),
            "--set: controller.beta1 = 0 makes controller.beta2 = 0.1 out of range: allowed (-1, beta1]; change controller.beta1 or controller.beta2"
        );
        // both set: the one set last is blamed
        let e = cli(&["controller.beta2=0.5", "controller.beta1=0.3"]).unwrap_err();
        assert_eq!(e.key(), Some("controller.beta1"), "{e}");
        let e = cli(&["controller.beta1=0.3", "controller.beta2=0.5"]).unwrap_err();
        assert_eq!(e.key(), Some("controller.beta2"), "{e}");
        assert_eq!(
            e.to_string(),
            "--set: controller.beta2 = 0.5 is out of range: allowed (-1, beta1]"
        );
    }

    #[test]
    fn a_duration_set_is_blamed_for_steady_from() {
        let e = cli(&["duration=0.0001"]).unwrap_err();
        assert_eq!(e.key(), Some("duration"), "{e}");
        assert!(
            e.to_string().starts_with(
                "--set: duration = 0.0001 makes metrics.steady_from = 0.6 out of range: allowed [0, duration) = [0, 0.0001)"
            ),
            "{e}"
        );
    }

    #[test]
    fn a_value_that_underflows_is_refused_not_read_as_zero() {
        let e = cli(&["plant.mass=1e-400"]).unwrap_err();
        assert_eq!(e.key(), Some("plant.mass"));
        let m = e.to_string();
        assert!(
            m.contains("plant.mass = 1e-400") && m.contains("underflows"),
            "{m}"
        );
        // zero written as zero, and the smallest subnormal, are numbers
        assert!(cli(&["plant.v0=0e-400"]).is_ok());
        assert!(cli(&["plant.v0=5e-324"]).is_ok());
    }

    #[test]
    fn parser_errors_name_the_key() {
        // a seed above i64::MAX written as a bare TOML integer
        let e = Scenario::from_toml("name = \"x\"\nseed = 18446744073709551615\n", "s.toml", &[])
            .unwrap_err();
        assert_eq!(e.key(), Some("seed"), "{e}");
        assert!(e.to_string().starts_with("s.toml line 2: seed: "), "{e}");
        // a JSON number that overflows f64, in a scenario and in a summary
        let e = Scenario::from_json("{\"plant\": {\"mass\": 1e999}}", "s.json", &[]).unwrap_err();
        assert_eq!(e.key(), Some("plant.mass"), "{e}");
        assert!(
            e.to_string().contains("plant.mass: number out of range"),
            "{e}"
        );
        let e = Scenario::from_json(
            "{\"version\": 1,\n \"scenario\": {\"name\": \"a,b\", \"duration\": -1e999}}",
            "s.json",
            &[],
        )
        .unwrap_err();
        assert_eq!(e.key(), Some("duration"), "{e}");
    }

    /// Every key of a scenario, the peers' optional gains included, as `section.key`.
    fn every_key() -> Vec<String> {
        let s = Scenario::paper_default().with_every_key();
        let mut keys = Vec::new();
        for (k, v) in s.table().unwrap() {
            match v {
                toml::Value::Table(t) => keys.extend(t.keys().map(|k2| format!("{k}.{k2}"))),
                _ => keys.push(k),
            }
        }
        keys
    }

    #[test]
    fn every_key_set_to_an_invalid_value_is_the_key_the_error_names() {
        let keys = every_key();
        assert!(keys.len() > 50, "{keys:?}");
        for key in &keys {
            // a value no key accepts: NaN for a number, an array for any other type
            let is_float = matches!(
                Scenario::paper_default().table().unwrap().get(key.split('.').next().unwrap()),
                Some(toml::Value::Table(t)) if matches!(t.get(key.split('.').nth(1).unwrap_or("")), Some(toml::Value::Float(_)))
            ) || ["duration", "reference"].contains(&key.as_str())
                || key.starts_with("controller.")
                    && ["r1", "r2", "k1", "k2", "slope", "kp", "kd", "ki"]
                        .contains(&key.split('.').nth(1).unwrap());
            for bad in [if is_float { "nan" } else { "[1]" }, "-1e300", "1e300"] {
                let arg = format!("{key}={bad}");
                let Err(e) = cli(&[&arg]) else {
                    assert_ne!(bad, "nan", "{arg} accepted");
                    assert_ne!(bad, "[1]", "{arg} accepted");
                    continue;
                };
                assert_eq!(e.key(), Some(key.as_str()), "{arg}: {e}");
                assert!(e.to_string().contains(key.as_str()), "{arg}: {e}");
            }
        }
    }

    #[test]
    fn controller_kind_names_roundtrip() {
        for k in ControllerKind::ALL {
            assert_eq!(ControllerKind::parse(k.name()), Some(k));
        }
        assert_eq!(ControllerKind::parse("pid"), None);
    }
}
