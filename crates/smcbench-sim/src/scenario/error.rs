//! [`ScenarioError`] and everything about errors: the message helpers ([`compact`], [`Esc`],
//! [`is_hidden`]), locating an error and blaming the key the user set ([`Related`],
//! [`DerivedError`], [`Provenance`]), and the line, offset and JSON-path lookups that name the
//! key of a parser error.

use std::collections::BTreeMap;

use smcbench_core::{ParamError, Reason};

use super::Scenario;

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
    /// error of a loop built from a scenario is located by
    /// [`LoopParts::param_source`](super::LoopParts::param_source)).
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
pub(super) fn key_lines(text: &str) -> BTreeMap<String, usize> {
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

pub(super) fn parse_error(origin: &str, text: &str, e: &toml::de::Error) -> ScenarioError {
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
pub(super) fn json_path_at(text: &str, offset: usize) -> Option<String> {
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
pub(super) fn offset_of(text: &str, line: usize, column: usize) -> usize {
    let start: usize = text
        .split_inclusive('\n')
        .take(line.saturating_sub(1))
        .map(str::len)
        .sum();
    (start + column.saturating_sub(1)).min(text.len())
}

/// A parser message folded onto one line.
pub(super) fn one_line(m: &str) -> String {
    m.lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join("; ")
}
