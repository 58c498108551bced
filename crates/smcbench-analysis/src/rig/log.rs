//! Experiment logs: one CSV row per control sample with the time, the measured position and
//! the applied control (u_sm, or the total input u = u_sm + u_gr).
//!
//! Which column holds which signal and the unit scale of each come from a [`LogFormat`]
//! (the CLI's `--columns t=NAME,x=NAME,u=NAME` and `--scale x=FACTOR`, or a `[log]` TOML
//! table). Without a mapping the columns of `smcbench run --out`'s `trace.csv` are used: `t`,
//! `x_meas` and `u_sm`.
//!
//! Validation (nothing is assumed silently; each failure names the file, the line and the
//! column): an empty file, a header without rows, a mapped column missing from the header, a
//! row with another number of fields than the header, a missing, non-numeric or non-finite
//! value, a time that does not increase, and an irregular rate.
//!
//! The rate is f_s = (N − 1)/(t_last − t_0) rounded to 9 significant digits (printed time
//! stamps carry rounding), and every interval t_k − t_(k−1) must lie within
//! [`RATE_TOLERANCE`] of 1/f_s. Time is shifted so that the first row is t = 0.

use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::arg::Arg;
use crate::error::{Error, Result};

/// The largest relative deviation of one sample interval from 1/f_s (1 %).
pub const RATE_TOLERANCE: f64 = 0.01;

/// Which control signal the log holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ControlSignal {
    /// The sliding-mode control u_sm \[V\].
    USm,
    /// The total input u = u_sm + u_gr \[V\] (u_gr from the scenario).
    U,
}

impl ControlSignal {
    /// The key in `--columns` (`u_sm` or `u`).
    pub fn key(self) -> &'static str {
        match self {
            Self::USm => "u_sm",
            Self::U => "u",
        }
    }
}

/// How to read a log: the column of each signal and its unit scale (value in SI = value in
/// the file × scale).
#[derive(Clone, Debug, PartialEq)]
pub struct LogFormat {
    /// Column of the time.
    pub t: String,
    /// Column of the measured position.
    pub x: String,
    /// Column of the control and which signal it is.
    pub control: (ControlSignal, String),
    /// Scale of the time column (to s).
    pub t_scale: f64,
    /// Scale of the position column (to m).
    pub x_scale: f64,
    /// Scale of the control column (to V).
    pub u_scale: f64,
}

impl Default for LogFormat {
    /// The columns of `trace.csv` (the registry [`smcbench_sim::TRACE_COLUMNS`]'s `t`,
    /// `x_meas`, `u_sm`, a test holds them to it), all in SI units.
    fn default() -> Self {
        Self {
            t: "t".into(),
            x: "x_meas".into(),
            control: (ControlSignal::USm, "u_sm".into()),
            t_scale: 1.0,
            x_scale: 1.0,
            u_scale: 1.0,
        }
    }
}

/// The `[log]` table of a log-format TOML file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct LogTable {
    #[serde(default)]
    columns: BTreeMap<String, String>,
    #[serde(default)]
    scale: BTreeMap<String, f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct LogFile {
    log: LogTable,
}

/// Where a log format's pairs came from: an argument (`--columns`, `columns=`), or a `[log]`
/// table of a file (named with its table).
#[derive(Clone, Copy)]
enum Origin<'a> {
    Arg(Arg),
    File(&'a str),
}

impl Origin<'_> {
    fn bad(self, what: String) -> Error {
        match self {
            Origin::Arg(a) => Error::argument(crate::message![a, format!(": {what}")]),
            Origin::File(f) => Error::input(format!("{f}: {what}")),
        }
    }
}

/// The pairs `t=NAME,x=NAME,u=NAME` (or `u_sm=NAME`) of the columns argument, any subset;
/// the reason when the text is not that.
pub fn parse_columns(text: &str) -> std::result::Result<Vec<(String, String)>, String> {
    split_pairs(text, "t=NAME,x=NAME,u=NAME (or u_sm=NAME)")
}

/// The pairs `t=FACTOR,x=FACTOR,u=FACTOR` of the scale argument, any subset; the reason when
/// the text is not that.
pub fn parse_scales(text: &str) -> std::result::Result<Vec<(String, f64)>, String> {
    split_pairs(text, "t=FACTOR,x=FACTOR,u=FACTOR")?
        .into_iter()
        .map(|(k, v)| match v.trim().parse::<f64>() {
            Ok(x) => Ok((k, x)),
            Err(_) => Err(format!("{k}={v}: not a number (expected e.g. x=1e-3)")),
        })
        .collect()
}

impl LogFormat {
    /// From the columns and scale arguments as pairs (signal, column name) and (signal,
    /// factor), any subset each; absent signals keep the default.
    pub fn from_pairs(columns: &[(String, String)], scales: &[(String, f64)]) -> Result<Self> {
        let mut f = Self::default();
        f.set_columns(columns, Origin::Arg(Arg::Columns))?;
        f.set_scales(scales, Origin::Arg(Arg::Scale))?;
        Ok(f)
    }

    /// From the arguments' text: `columns` as `t=NAME,x=NAME,u=NAME` (or `u_sm=NAME`),
    /// `scale` as `t=F,x=F,u=F` ([`parse_columns`], [`parse_scales`]), then
    /// [`LogFormat::from_pairs`].
    pub fn from_flags(columns: Option<&str>, scale: Option<&str>) -> Result<Self> {
        let bad = |a: Arg, text: &str, why: String| {
            Error::argument(crate::message![(a, text), format!(": {why}")])
        };
        let columns = match columns {
            Some(c) => parse_columns(c).map_err(|why| bad(Arg::Columns, c, why))?,
            None => Vec::new(),
        };
        let scales = match scale {
            Some(s) => parse_scales(s).map_err(|why| bad(Arg::Scale, s, why))?,
            None => Vec::new(),
        };
        Self::from_pairs(&columns, &scales)
    }

    /// From a TOML file's `[log]` table: `columns = { t = "time", x = "pos_mm", u = "u_V" }`
    /// and `scale = { x = 1e-3 }`.
    pub fn from_toml(text: &str, origin: &str) -> Result<Self> {
        let file: LogFile = toml::from_str(text)
            .map_err(|e| Error::input(format!("{origin}: {}", one_line(&e.to_string()))))?;
        let mut f = Self::default();
        let cols: Vec<(String, String)> = file.log.columns.into_iter().collect();
        f.set_columns(&cols, Origin::File(&format!("{origin} [log] columns")))?;
        let scales: Vec<(String, f64)> = file.log.scale.into_iter().collect();
        f.set_scales(&scales, Origin::File(&format!("{origin} [log] scale")))?;
        Ok(f)
    }

    /// Reads a `[log]` TOML file.
    pub fn load(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        Self::from_toml(&text, &path.display().to_string())
    }

    fn set_columns(&mut self, pairs: &[(String, String)], origin: Origin<'_>) -> Result<()> {
        let mut control: Option<(ControlSignal, String)> = None;
        for (k, v) in pairs {
            if v.trim().is_empty() {
                return Err(origin.bad(format!("{k}= has no column name")));
            }
            let name = v.trim().to_string();
            match k.as_str() {
                "t" => self.t = name,
                "x" => self.x = name,
                "u" | "u_sm" => {
                    let sig = if k == "u" {
                        ControlSignal::U
                    } else {
                        ControlSignal::USm
                    };
                    if let Some((prev, _)) = &control {
                        return Err(origin.bad(format!(
                            "both {}= and {k}= given; map one control column (u_sm, or u = u_sm + u_gr)",
                            prev.key()
                        )));
                    }
                    control = Some((sig, name));
                }
                other => {
                    return Err(
                        origin.bad(format!("unknown signal '{other}' (allowed: t, x, u, u_sm)"))
                    )
                }
            }
        }
        if let Some(c) = control {
            self.control = c;
        }
        Ok(())
    }

    fn set_scales(&mut self, pairs: &[(String, f64)], origin: Origin<'_>) -> Result<()> {
        for (k, v) in pairs {
            if !v.is_finite() || *v == 0.0 {
                return Err(origin.bad(format!(
                    "{k} = {v} is out of range: allowed a finite, non-zero factor"
                )));
            }
            match k.as_str() {
                "t" => self.t_scale = *v,
                "x" => self.x_scale = *v,
                "u" | "u_sm" => self.u_scale = *v,
                other => {
                    return Err(origin.bad(format!("unknown signal '{other}' (allowed: t, x, u)")))
                }
            }
        }
        Ok(())
    }
}

fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

fn split_pairs(s: &str, expected: &str) -> std::result::Result<Vec<(String, String)>, String> {
    let mut out = Vec::new();
    for part in s.split(',') {
        let Some((k, v)) = part.split_once('=') else {
            return Err(format!("'{part}' is not KEY=VALUE (expected {expected})"));
        };
        let k = k.trim();
        if out.iter().any(|(q, _): &(String, String)| q == k) {
            return Err(format!("{k} given twice"));
        }
        out.push((k.to_string(), v.to_string()));
    }
    Ok(out)
}

/// The message of a log with fewer than 2 samples.
fn too_short(n: usize) -> String {
    format!(
        "{n} data row{}: a log needs at least 2 samples to define its rate",
        if n == 1 { "" } else { "s" }
    )
}

/// A validated log: equally spaced samples from t = 0.
#[derive(Clone, Debug, PartialEq)]
pub struct Log {
    /// Where it came from (file name, for messages and reports).
    pub origin: String,
    /// The sample rate f_s \[Hz\].
    pub rate: f64,
    /// The time of the first row in the file \[s\] (the samples are shifted to start at 0).
    pub t0: f64,
    /// The measured position per sample \[m\].
    pub x: Vec<f64>,
    /// The control column per sample \[V\].
    pub control: Vec<f64>,
    /// Which control the column holds.
    pub signal: ControlSignal,
    /// The format it was read with.
    pub format: LogFormat,
}

impl Log {
    /// Reads and validates a CSV log.
    pub fn read(path: &Path, format: &LogFormat) -> Result<Self> {
        let bytes = std::fs::read(path).map_err(|e| {
            if e.kind() == std::io::ErrorKind::NotFound {
                Error::input(format!("{}: no such log file", path.display()))
            } else {
                Error::io(path, e)
            }
        })?;
        Self::from_csv(&bytes, &path.display().to_string(), format)
    }

    /// Parses and validates CSV text; `origin` names it in messages.
    pub fn from_csv(bytes: &[u8], origin: &str, format: &LogFormat) -> Result<Self> {
        let bad = |line: u64, col: Option<&str>, what: String| {
            Error::input(match col {
                Some(c) => format!("{origin} line {line} column {c}: {what}"),
                None => format!("{origin} line {line}: {what}"),
            })
        };
        if bytes.iter().all(|b| b.is_ascii_whitespace()) {
            return Err(bad(
                1,
                None,
                "empty file: expected a header row and one row per sample".into(),
            ));
        }
        let mut rd = csv::ReaderBuilder::new()
            .has_headers(true)
            .trim(csv::Trim::All)
            .from_reader(bytes);
        let header = rd
            .headers()
            .map_err(|e| bad(1, None, one_line(&e.to_string())))?
            .clone();
        let names: Vec<&str> = header.iter().collect();
        let find = |name: &str, key: &str| -> Result<usize> {
            names.iter().position(|h| *h == name).ok_or_else(|| {
                Error::argument(crate::message![
                    format!(
                        "{origin} line 1 column {name}: no such column for {key} (the header has: {}); map it with ",
                        names.join(", ")
                    ),
                    (Arg::Columns, format!("{key}=NAME")),
                ])
            })
        };
        let (signal, ucol) = &format.control;
        let it = find(&format.t, "t")?;
        let ix = find(&format.x, "x")?;
        let iu = find(ucol, signal.key())?;
        let mut t = Vec::new();
        let mut x = Vec::new();
        let mut u = Vec::new();
        let mut lines = Vec::new();
        let mut rec = csv::StringRecord::new();
        loop {
            match rd.read_record(&mut rec) {
                Ok(false) => break,
                Ok(true) => {}
                Err(e) => {
                    let line = e.position().map(|p| p.line()).unwrap_or(0);
                    let msg = match e.kind() {
                        csv::ErrorKind::UnequalLengths {
                            len, expected_len, ..
                        } => format!("{len} fields, the header has {expected_len}"),
                        _ => one_line(&e.to_string()),
                    };
                    return Err(bad(line, None, msg));
                }
            }
            let line = rec.position().map(|p| p.line()).unwrap_or(0);
            let get = |i: usize, name: &str, scale: f64| -> Result<f64> {
                let s = rec.get(i).unwrap_or("");
                if s.is_empty() {
                    return Err(bad(line, Some(name), "missing value".into()));
                }
                let v: f64 = s
                    .parse()
                    .map_err(|_| bad(line, Some(name), format!("not a number: '{s}'")))?;
                let v = v * scale;
                if !v.is_finite() {
                    return Err(bad(line, Some(name), format!("not a finite number: '{s}'")));
                }
                Ok(v)
            };
            t.push(get(it, &format.t, format.t_scale)?);
            x.push(get(ix, &format.x, format.x_scale)?);
            u.push(get(iu, ucol, format.u_scale)?);
            lines.push(line);
        }
        if t.len() < 2 {
            return Err(bad(2, None, too_short(t.len())));
        }
        Self::validated(origin, format, t, x, u, &|k| format!("line {}", lines[k]))
    }

    /// A log from columns already in memory (a DataFrame's, numpy arrays), in the file's
    /// units: `t`, `x` and the control column `u` as `format` names them, scaled by its
    /// factors and validated as a CSV log is; a message names the row (counted from 0) and
    /// the column.
    pub fn from_columns(
        origin: &str,
        format: &LogFormat,
        t: &[f64],
        x: &[f64],
        u: &[f64],
    ) -> Result<Self> {
        let (signal, ucol) = &format.control;
        if t.len() != x.len() || t.len() != u.len() {
            return Err(Error::input(format!(
                "{origin}: the columns differ in length: {} = {} rows, {} = {}, {} ({}) = {}",
                format.t,
                t.len(),
                format.x,
                x.len(),
                ucol,
                signal.key(),
                u.len()
            )));
        }
        if t.len() < 2 {
            return Err(Error::input(format!("{origin}: {}", too_short(t.len()))));
        }
        let row = |k: usize| format!("row {k}");
        let scaled = |col: &[f64], name: &str, scale: f64| -> Result<Vec<f64>> {
            col.iter()
                .enumerate()
                .map(|(k, &v)| {
                    let s = v * scale;
                    if s.is_finite() {
                        Ok(s)
                    } else {
                        Err(Error::input(format!(
                            "{origin} {} column {name}: not a finite number: {v}",
                            row(k)
                        )))
                    }
                })
                .collect()
        };
        let t = scaled(t, &format.t, format.t_scale)?;
        let x = scaled(x, &format.x, format.x_scale)?;
        let u = scaled(u, ucol, format.u_scale)?;
        Self::validated(origin, format, t, x, u, &row)
    }

    /// The checks every log passes, on scaled, finite columns of at least 2 samples: time
    /// increasing at one rate (each interval within [`RATE_TOLERANCE`] of the median);
    /// `at(k)` names sample k in messages ("line 7", "row 5").
    fn validated(
        origin: &str,
        format: &LogFormat,
        t: Vec<f64>,
        x: Vec<f64>,
        u: Vec<f64>,
        at: &dyn Fn(usize) -> String,
    ) -> Result<Self> {
        let (signal, _) = &format.control;
        let bad = |k: usize, col: Option<&str>, what: String| {
            let place = at(k);
            Error::input(match col {
                Some(c) => format!("{origin} {place} column {c}: {what}"),
                None => format!("{origin} {place}: {what}"),
            })
        };
        for k in 1..t.len() {
            if !(t[k] - t[k - 1]).is_finite() {
                return Err(bad(
                    k,
                    Some(&format.t),
                    format!("the interval since {} is not a finite number", at(k - 1)),
                ));
            }
            if t[k] <= t[k - 1] {
                return Err(bad(
                    k,
                    Some(&format.t),
                    format!(
                        "time does not increase ({} after {} on {})",
                        t[k],
                        t[k - 1],
                        at(k - 1)
                    ),
                ));
            }
        }
        let n = t.len();
        // the nominal interval: the median one (a single gap or jitter cannot move it)
        let mut dts: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
        dts.sort_by(f64::total_cmp);
        let median = dts[dts.len() / 2];
        for k in 1..n {
            let dt = t[k] - t[k - 1];
            if ((dt - median) / median).abs() > RATE_TOLERANCE {
                let (ts, rate) = (median, 1.0 / median);
                return Err(bad(
                    k,
                    Some(&format.t),
                    format!(
                        "irregular rate: the interval {} s since {} deviates from the median interval {} s (f_s = {} Hz) by more than {} %",
                        crate::fmt::compact(dt),
                        at(k - 1),
                        crate::fmt::compact(ts),
                        crate::fmt::compact(rate),
                        RATE_TOLERANCE * 100.0
                    ),
                ));
            }
        }
        let span = t[n - 1] - t[0];
        let rate = round_sig((n - 1) as f64 / span, 9);
        if !(span.is_finite() && rate.is_finite() && rate > 0.0) {
            return Err(bad(
                n - 1,
                Some(&format.t),
                format!(
                    "the time stamps span {span} s over {} samples: no finite sample rate",
                    n
                ),
            ));
        }
        Ok(Self {
            origin: origin.into(),
            rate,
            t0: t[0],
            x,
            control: u,
            signal: *signal,
            format: format.clone(),
        })
    }

    /// Number of samples N.
    pub fn len(&self) -> usize {
        self.x.len()
    }

    /// `true` without samples (never for a validated log).
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// The duration N/f_s \[s\].
    pub fn duration(&self) -> f64 {
        self.len() as f64 / self.rate
    }

    /// u_sm per sample given the gravity compensation u_gr \[V\].
    pub fn u_sm(&self, u_gr: f64) -> Vec<f64> {
        match self.signal {
            ControlSignal::USm => self.control.clone(),
            ControlSignal::U => self.control.iter().map(|u| u - u_gr).collect(),
        }
    }

    /// The total input u = u_sm + u_gr per sample \[V\].
    pub fn u(&self, u_gr: f64) -> Vec<f64> {
        match self.signal {
            ControlSignal::USm => self.control.iter().map(|u| u + u_gr).collect(),
            ControlSignal::U => self.control.clone(),
        }
    }
}

/// `v` rounded to `digits` significant decimal digits.
fn round_sig(v: f64, digits: i32) -> f64 {
    if v == 0.0 || !v.is_finite() {
        return v;
    }
    let e = v.abs().log10().floor() as i32;
    let p = digits - 1 - e;
    if p >= 0 {
        let m = 10f64.powi(p);
        (v * m).round() / m
    } else {
        let m = 10f64.powi(-p);
        (v / m).round() * m
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read(text: &str, f: &LogFormat) -> Result<Log> {
        Log::from_csv(text.as_bytes(), "log.csv", f)
    }

    #[test]
    fn the_default_format_reads_trace_csv_by_the_registrys_columns() {
        use smcbench_sim::{trace::trace_column, TRACE_COLUMNS};
        let f = LogFormat::default();
        let unit = |name: &str| trace_column(name).map(|i| TRACE_COLUMNS[i].unit);
        // each default is a column of the registry, in the unit the reader takes as SI
        assert_eq!(unit(&f.t), Some("s"));
        assert_eq!(unit(&f.x), Some("m"));
        assert_eq!(unit(&f.control.1), Some("V"));
        assert_eq!(f.control.0, ControlSignal::USm);
    }

    #[test]
    fn reads_mapped_columns_with_scales() {
        let f =
            LogFormat::from_flags(Some("t=time,x=pos_mm,u=u_V"), Some("x=1e-3,t=1e-3")).unwrap();
        let l = read("time,pos_mm,u_V\n5,1.0,2\n5.1,2.0,2.5\n5.2,3.0,0\n", &f).unwrap();
        assert_eq!(l.rate, 10_000.0);
        assert_eq!(l.t0, 5e-3);
        assert_eq!(l.x, vec![1e-3, 2e-3, 3e-3]);
        assert_eq!(l.signal, ControlSignal::U);
        assert_eq!(l.u_sm(0.5), vec![1.5, 2.0, -0.5]);
    }

    #[test]
    fn toml_table_maps_like_the_flags() {
        let a = LogFormat::from_toml(
            "[log]\ncolumns = { t = \"time\", x = \"pos_mm\", u_sm = \"c\" }\nscale = { x = 1e-3 }\n",
            "f.toml",
        )
        .unwrap();
        let b = LogFormat::from_flags(Some("t=time,x=pos_mm,u_sm=c"), Some("x=1e-3")).unwrap();
        assert_eq!(a, b);
        assert!(LogFormat::from_toml("[log]\ncolumns = { q = \"a\" }\n", "f.toml").is_err());
    }

    #[test]
    fn every_malformed_log_names_line_and_column() {
        let f = LogFormat::default();
        let cases = [
            ("", "line 1: empty file"),
            ("t,x_meas,u_sm\n", "line 2: 0 data rows"),
            ("t,x,u_sm\n0,1,2\n", "line 1 column x_meas: no such column"),
            (
                "t,x_meas,u_sm\n0,1,2\n1e-4,abc,2\n",
                "line 3 column x_meas: not a number",
            ),
            (
                "t,x_meas,u_sm\n0,1,2\n1e-4,,2\n",
                "line 3 column x_meas: missing value",
            ),
            (
                "t,x_meas,u_sm\n0,1,2\n1e-4,NaN,2\n",
                "line 3 column x_meas: not a finite",
            ),
            (
                "t,x_meas,u_sm\n0,1,2\n1e-4,1,2,4\n",
                "line 3: 4 fields, the header has 3",
            ),
            (
                "t,x_meas,u_sm\n0,1,2\n2e-4,1,2\n1e-4,1,2\n",
                "line 4 column t: time does not increase",
            ),
            (
                "t,x_meas,u_sm\n0,1,2\n1e-4,1,2\n2e-4,1,2\n4e-4,1,2\n5e-4,1,2\n",
                "line 5 column t: irregular rate",
            ),
        ];
        for (text, want) in cases {
            let e = read(text, &f).unwrap_err().to_string();
            assert!(
                e.starts_with("log.csv ") && e.contains(want),
                "{text:?}: {e}"
            );
            assert!(!e.contains('\n'));
        }
        for (c, s) in [
            (Some("t"), None),
            (Some("t=a,q=b"), None),
            (Some("u=a,u_sm=b"), None),
            (Some("t=a,t=b"), None),
            (None, Some("x=abc")),
            (None, Some("x=0")),
            (None, Some("y=2")),
        ] {
            assert!(LogFormat::from_flags(c, s).is_err(), "{c:?} {s:?}");
        }
    }

    /// Columns in memory pass the checks of a file, by the same code: the same log from
    /// the same numbers, and each malformed case refused naming its row (from 0).
    #[test]
    fn columns_in_memory_are_read_as_a_file_is() {
        let f =
            LogFormat::from_flags(Some("t=time,x=pos_mm,u=u_V"), Some("x=1e-3,t=1e-3")).unwrap();
        let file = read("time,pos_mm,u_V\n5,1.0,2\n5.1,2.0,2.5\n5.2,3.0,0\n", &f).unwrap();
        let mem = Log::from_columns(
            "log.csv",
            &f,
            &[5.0, 5.1, 5.2],
            &[1.0, 2.0, 3.0],
            &[2.0, 2.5, 0.0],
        )
        .unwrap();
        assert_eq!(mem, file);
        let cases: [(&[f64], &[f64], &str); 5] = [
            (&[0.0], &[1.0], "1 data row: a log needs at least 2"),
            (
                &[0.0, 0.1, 0.2],
                &[1.0, f64::NAN, 1.0],
                "row 1 column pos_mm: not a finite",
            ),
            (
                &[0.0, 0.2, 0.1],
                &[1.0; 3],
                "row 2 column time: time does not increase (0.0001 after 0.0002 on row 1)",
            ),
            (
                &[0.0, 0.1, 0.2, 0.4, 0.5],
                &[1.0; 5],
                "row 3 column time: irregular rate",
            ),
            (
                &[0.0, 0.1],
                &[1.0; 3],
                "the columns differ in length: time = 2 rows, pos_mm = 3",
            ),
        ];
        for (t, x, want) in cases {
            let u = vec![0.0; t.len()];
            let e = Log::from_columns("df", &f, t, x, &u)
                .unwrap_err()
                .to_string();
            assert!(e.starts_with("df") && e.contains(want), "{want}: {e}");
        }
    }

    #[test]
    fn rounding_to_significant_digits() {
        assert_eq!(round_sig(9999.0 / 0.9999000000000001, 9), 10_000.0);
        assert_eq!(round_sig(1234.56789, 4), 1235.0);
        assert_eq!(round_sig(0.00123456, 2), 0.0012);
    }
}
