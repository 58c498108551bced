//! The one argument-conversion layer of the extension: every Python value that becomes a
//! number, a seed, a count, a path, a list, a shard, a scenario value or a sweep value goes
//! through these functions, so that Python types behave as Python users expect everywhere:
//!
//! - integers are taken through `__index__` (numpy integers too), never through `float`;
//! - seeds are `u64` and counts are bounded: out of range is a ValueError naming the
//!   argument, the value and the allowed range (never an OverflowError);
//! - a `str` (or `bytes`) where a sequence is expected is a TypeError, never iterated;
//! - paths are `str`, `bytes` or `os.PathLike`, decoded by `os.fsdecode`;
//! - scalars keep their type: `True` is a bool (not 1), `"1"` is a string (not 1), a
//!   string with a comma is one string;
//! - a non-finite float in a dict is a ValueError naming the key (not a JSON parse error).

use std::path::PathBuf;

use pyo3::exceptions::{PyOverflowError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyByteArray, PyBytes, PyDict, PyFloat, PyList, PyString, PyTuple};

use smcbench_analysis::sweep::{Param, Shard};
use smcbench_sim::ScenarioError;

/// A Python scalar with its type kept.
#[derive(Clone, Debug, PartialEq)]
pub enum Scalar {
    Bool(bool),
    /// Any Python integer (`int`, numpy integers, anything with `__index__`) that fits 128 bits.
    Int(i128),
    Float(f64),
    Str(String),
}

fn repr(v: &Bound<'_, PyAny>) -> String {
    v.repr()
        .map(|r| r.to_string())
        .unwrap_or_else(|_| "<unprintable>".into())
}

/// A numpy scalar's dtype kind (`'b'`, `'i'`, `'u'`, `'f'`, …), when `v` is one.
fn numpy_kind(v: &Bound<'_, PyAny>) -> Option<char> {
    let ty = v.get_type();
    let module: String = ty.getattr("__module__").ok()?.extract().ok()?;
    if module != "numpy" {
        return None;
    }
    // a scalar (numpy.generic), not an array
    let generic = v.py().import("numpy").ok()?.getattr("generic").ok()?;
    if !v.is_instance(&generic).ok()? {
        return None;
    }
    let kind: String = v
        .getattr("dtype")
        .ok()?
        .getattr("kind")
        .ok()?
        .extract()
        .ok()?;
    kind.chars().next()
}

/// `operator.index(v)` as an `i128`, or None when `v` is no integer (has no `__index__`).
fn index_of(v: &Bound<'_, PyAny>) -> PyResult<Option<i128>> {
    let py = v.py();
    let i = match py.import("operator")?.call_method1("index", (v,)) {
        Ok(i) => i,
        Err(e) if e.is_instance_of::<PyTypeError>(py) => return Ok(None),
        Err(e) => return Err(e),
    };
    match i.extract::<i128>() {
        Ok(x) => Ok(Some(x)),
        Err(e) if e.is_instance_of::<PyOverflowError>(py) => Err(PyValueError::new_err(format!(
            "{}: an integer of more than 128 bits",
            repr(v)
        ))),
        Err(e) => Err(e),
    }
}

/// The scalar of a Python value, or None when it is none of bool, int, float, str.
pub fn scalar_of(v: &Bound<'_, PyAny>) -> PyResult<Option<Scalar>> {
    if v.is_instance_of::<PyBool>() {
        return Ok(Some(Scalar::Bool(v.extract()?)));
    }
    if v.is_instance_of::<PyString>() {
        return Ok(Some(Scalar::Str(v.extract()?)));
    }
    match numpy_kind(v) {
        Some('b') => return Ok(Some(Scalar::Bool(v.call_method0("__bool__")?.extract()?))),
        Some('U') => return Ok(Some(Scalar::Str(v.str()?.to_string()))),
        _ => {}
    }
    if v.is_instance_of::<PyFloat>() || numpy_kind(v) == Some('f') {
        return Ok(Some(Scalar::Float(v.extract()?)));
    }
    if let Some(i) = index_of(v)? {
        return Ok(Some(Scalar::Int(i)));
    }
    Ok(None)
}

/// An integer argument `what` in `lo ..= hi`: through `__index__` (numpy integers are
/// integers; bools, floats and strings are not), out of range a ValueError naming it.
pub fn int_in(v: &Bound<'_, PyAny>, what: &str, lo: i128, hi: i128) -> PyResult<i128> {
    let range = || format!("allowed an integer in {lo} ..= {hi}");
    let i = if v.is_instance_of::<PyBool>() {
        None
    } else {
        index_of(v)?
    };
    match i {
        Some(i) if (lo..=hi).contains(&i) => Ok(i),
        Some(i) => Err(PyValueError::new_err(format!(
            "{what} = {i} is out of range: {}",
            range()
        ))),
        None => Err(PyTypeError::new_err(format!(
            "{what} = {}: {}",
            repr(v),
            range()
        ))),
    }
}

/// A seed: any integer in 0 ..= 2⁶⁴−1 (numpy integers too).
pub fn seed_of(v: &Bound<'_, PyAny>, what: &str) -> PyResult<u64> {
    Ok(int_in(v, what, 0, u64::MAX as i128)? as u64)
}

/// An optional seed.
pub fn opt_seed(v: Option<&Bound<'_, PyAny>>, what: &str) -> PyResult<Option<u64>> {
    match v {
        Some(v) if !v.is_none() => seed_of(v, what).map(Some),
        _ => Ok(None),
    }
}

/// A count `what` in `lo ..= hi`.
pub fn count_of(v: &Bound<'_, PyAny>, what: &str, lo: u64, hi: u64) -> PyResult<u64> {
    Ok(int_in(v, what, lo as i128, hi as i128)? as u64)
}

/// An optional thread count (None: all cores).
pub fn threads_of(v: Option<&Bound<'_, PyAny>>) -> PyResult<Option<usize>> {
    match v {
        Some(v) if !v.is_none() => Ok(Some(count_of(v, "threads", 1, 4096)? as usize)),
        _ => Ok(None),
    }
}

/// The items of a sequence argument `what`; a `str` or `bytes` is refused (it would be
/// iterated letter by letter), as is anything not iterable.
pub fn seq_of<'py>(v: &Bound<'py, PyAny>, what: &str) -> PyResult<Vec<Bound<'py, PyAny>>> {
    if v.is_instance_of::<PyString>()
        || v.is_instance_of::<PyBytes>()
        || v.is_instance_of::<PyByteArray>()
    {
        return Err(PyTypeError::new_err(format!(
            "{what} = {}: a string, allowed a sequence (a list or tuple, e.g. [{}])",
            repr(v),
            repr(v)
        )));
    }
    let it = v.try_iter().map_err(|_| {
        PyTypeError::new_err(format!(
            "{what} = {}: allowed a sequence (a list or tuple)",
            repr(v)
        ))
    })?;
    it.collect()
}

/// A path from `str`, `bytes` or `os.PathLike` (`os.fsdecode`, as `open` takes them).
pub fn path_of(v: &Bound<'_, PyAny>, what: &str) -> PyResult<PathBuf> {
    let os = v.py().import("os")?;
    let s = os.call_method1("fsdecode", (v,)).map_err(|e| {
        if e.is_instance_of::<PyTypeError>(v.py()) {
            PyTypeError::new_err(format!(
                "{what} = {}: allowed a path (str, bytes or os.PathLike)",
                repr(v)
            ))
        } else {
            e
        }
    })?;
    Ok(PathBuf::from(s.extract::<String>()?))
}

/// An optional path.
pub fn opt_path(v: Option<&Bound<'_, PyAny>>, what: &str) -> PyResult<Option<PathBuf>> {
    match v {
        Some(v) if !v.is_none() => path_of(v, what).map(Some),
        _ => Ok(None),
    }
}

/// A shard: the CLI's `"I/N"` or a pair `(I, N)` of integers, 1 ≤ I ≤ N.
pub fn shard_of(v: &Bound<'_, PyAny>) -> PyResult<Shard> {
    if let Ok(s) = v.extract::<String>() {
        let bad = || {
            PyValueError::new_err(format!(
                "shard = {s:?}: expected \"I/N\" or (I, N) with 1 <= I <= N"
            ))
        };
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let i: u64 = i.trim().parse().map_err(|_| bad())?;
        let n: u64 = n.trim().parse().map_err(|_| bad())?;
        return Shard::new(i, n).map_err(crate::errors::analysis_err);
    }
    let items = seq_of(v, "shard")?;
    if items.len() != 2 {
        return Err(PyValueError::new_err(format!(
            "shard = {}: expected \"I/N\" or (I, N) with 1 <= I <= N",
            repr(v)
        )));
    }
    let i = count_of(&items[0], "shard index I", 1, u64::MAX)?;
    let n = count_of(&items[1], "shard count N", 1, u64::MAX)?;
    Shard::new(i, n).map_err(crate::errors::analysis_err)
}

// ---------------------------------------------------------------------------------------
// scenario values

/// A scalar as a TOML value for `key` (the seed above 2⁶³−1 as its decimal string, the form
/// the scenario reads); None for an integer TOML cannot hold.
fn toml_of(key: &str, s: &Scalar) -> PyResult<toml::Value> {
    Ok(match s {
        Scalar::Bool(b) => toml::Value::Boolean(*b),
        Scalar::Float(x) => toml::Value::Float(*x),
        Scalar::Str(t) => toml::Value::String(t.clone()),
        Scalar::Int(i) if key == "seed" => {
            if !(0..=u64::MAX as i128).contains(i) {
                return Err(PyValueError::new_err(format!(
                    "seed = {i} is out of range: allowed an integer in 0 ..= {}",
                    u64::MAX
                )));
            }
            match i64::try_from(*i) {
                Ok(x) => toml::Value::Integer(x),
                Err(_) => toml::Value::String(i.to_string()),
            }
        }
        Scalar::Int(i) => toml::Value::Integer(i64::try_from(*i).map_err(|_| {
            PyValueError::new_err(format!(
                "{key} = {i} is out of range: allowed an integer in {} ..= {}",
                i64::MIN,
                i64::MAX
            ))
        })?),
    })
}

/// A TOML value as the text of a `--set`/`--param` value: bare words stay bare (as the CLI
/// spells them), other strings are quoted, floats keep every digit.
fn literal(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => {
            let bare = !s.is_empty()
                && s.chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
                && s.starts_with(|c: char| c.is_ascii_alphabetic())
                && !["true", "false", "inf", "nan"].contains(&s.as_str());
            if bare {
                s.clone()
            } else {
                toml::Value::String(s.clone()).to_string()
            }
        }
        toml::Value::Float(x) if x.is_nan() => "nan".into(),
        toml::Value::Float(x) if x.is_infinite() => if *x > 0.0 { "inf" } else { "-inf" }.into(),
        toml::Value::Float(x) => format!("{x:?}"),
        other => other.to_string(),
    }
}

/// The `--set` argument `key=value` of `Scenario.set(key, value)`.
pub fn set_arg(key: &str, v: &Bound<'_, PyAny>) -> PyResult<String> {
    let s = scalar_of(v)?.ok_or_else(|| {
        PyValueError::new_err(format!(
            "{key} = {}: allowed a bool, int, float or str",
            repr(v)
        ))
    })?;
    Ok(format!("{key}={}", literal(&toml_of(key.trim(), &s)?)))
}

/// A dict (the layout of `Scenario.to_dict()`, or a summary) as JSON, every value typed: a
/// non-finite float is refused naming its key, as the scenario's check words it.
pub fn json_of(v: &Bound<'_, PyAny>, origin: &str) -> PyResult<serde_json::Value> {
    fn go(v: &Bound<'_, PyAny>, key: &str, origin: &str) -> PyResult<serde_json::Value> {
        use serde_json::Value as J;
        let name = if key.is_empty() { "the dict" } else { key };
        if v.is_none() {
            return Ok(J::Null);
        }
        if let Ok(d) = v.downcast::<PyDict>() {
            let mut m = serde_json::Map::new();
            for (k, x) in d.iter() {
                let k: String = k.extract().map_err(|_| {
                    PyValueError::new_err(format!(
                        "{origin}: {name}: key {}: allowed a str",
                        repr(&k)
                    ))
                })?;
                let path = if key.is_empty() {
                    k.clone()
                } else {
                    format!("{key}.{k}")
                };
                m.insert(k, go(&x, &path, origin)?);
            }
            return Ok(J::Object(m));
        }
        if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
            let items: Vec<J> = seq_of(v, name)?
                .iter()
                .map(|x| go(x, key, origin))
                .collect::<PyResult<_>>()?;
            return Ok(J::Array(items));
        }
        match scalar_of(v)? {
            Some(Scalar::Bool(b)) => Ok(J::Bool(b)),
            Some(Scalar::Str(s)) => Ok(J::String(s)),
            Some(Scalar::Float(x)) if x.is_finite() => {
                Ok(J::Number(serde_json::Number::from_f64(x).ok_or_else(
                    || PyValueError::new_err(format!("{origin}: {name} = {x}: not a JSON number")),
                )?))
            }
            Some(Scalar::Float(x)) => Err(crate::errors::scenario_err(
                ScenarioError::invalid(name, smcbench_analysis::fmt::compact(x), "a finite number")
                    .located(origin, None),
            )),
            Some(Scalar::Int(i)) => {
                if let Ok(x) = i64::try_from(i) {
                    Ok(J::from(x))
                } else if let Ok(x) = u64::try_from(i) {
                    Ok(J::from(x))
                } else {
                    Err(PyValueError::new_err(format!(
                        "{origin}: {name} = {i} is out of range: allowed an integer in {} ..= {}",
                        i64::MIN,
                        u64::MAX
                    )))
                }
            }
            None => Err(PyValueError::new_err(format!(
                "{origin}: {name} = {}: allowed a dict, list, bool, int, float, str or None",
                repr(v)
            ))),
        }
    }
    go(v, "", origin)
}

// ---------------------------------------------------------------------------------------
// sweep parameters

fn param_err(e: ScenarioError) -> PyErr {
    crate::errors::scenario_err(e)
}

/// One swept key from its Python values: a tuple `(start, stop, n)` is the range
/// `key=start:stop:n`; a str is the spec's right-hand side (as `--param key=…`); any other
/// sequence (list, numpy array, range) is the list of its values, each kept with its type
/// (a string is one value, commas and all; `True` a bool; `"1"` a string); a lone scalar is
/// a list of one.
fn param_of(key: &str, v: &Bound<'_, PyAny>) -> PyResult<Param> {
    if let Ok(t) = v.downcast::<PyTuple>() {
        if t.len() != 3 {
            return Err(PyValueError::new_err(format!(
                "--param {key}: a tuple is (start, stop, n), got {} items",
                t.len()
            )));
        }
        let end = |x: Bound<'_, PyAny>, what: &str| -> PyResult<String> {
            match scalar_of(&x)? {
                Some(s @ (Scalar::Int(_) | Scalar::Float(_))) => Ok(literal(&toml_of(key, &s)?)),
                _ => Err(PyValueError::new_err(format!(
                    "--param {key}: {what} = {}: allowed a number",
                    repr(&x)
                ))),
            }
        };
        let a = end(t.get_item(0)?, "start")?;
        let b = end(t.get_item(1)?, "stop")?;
        let n = count_of(
            &t.get_item(2)?,
            &format!("--param {key}: n"),
            1,
            smcbench_analysis::sweep::MAX_VALUES as u64,
        )?;
        return Param::parse(&format!("{key}={a}:{b}:{n}")).map_err(param_err);
    }
    if v.is_instance_of::<PyString>() {
        let rhs: String = v.extract()?;
        return Param::parse(&format!("{key}={rhs}")).map_err(param_err);
    }
    let items = if scalar_of(v)?.is_some() {
        vec![v.clone()]
    } else {
        seq_of(v, &format!("--param {key}"))?
    };
    let mut values = Vec::with_capacity(items.len());
    for x in &items {
        let s = scalar_of(x)?.ok_or_else(|| {
            PyValueError::new_err(format!(
                "--param {key}: value {}: allowed a bool, int, float or str",
                repr(x)
            ))
        })?;
        values.push(toml_of(key, &s)?);
    }
    if values.is_empty() {
        return Err(PyValueError::new_err(format!("--param {key}: no values")));
    }
    let spec = format!(
        "{key}={}",
        values.iter().map(literal).collect::<Vec<_>>().join(",")
    );
    // the CLI's own parse of the spec when it gives these very values (then the manifest
    // is the CLI's, and resumes either way); else the typed values as they are
    match Param::parse(&spec) {
        Ok(p) if p.values == values => Ok(p),
        Ok(_) | Err(_) => {
            // the key's syntax is checked by a one-value parse
            Param::parse(&format!("{key}=0")).map_err(param_err)?;
            Ok(Param {
                key: key.trim().to_string(),
                spec,
                values,
            })
        }
    }
}

/// The swept keys of `sweep(params=…)`: a mapping `{key: values}` (see [`param_of`]) or a
/// sequence of the CLI's `--param` specs (`"key=start:stop:n"`, `"key=v1,v2"`).
pub fn params_of(v: &Bound<'_, PyAny>) -> PyResult<Vec<Param>> {
    let py = v.py();
    let mapping = py.import("collections.abc")?.getattr("Mapping")?;
    if v.is_instance(&mapping)? {
        let mut out = Vec::new();
        for kv in v.call_method0("items")?.try_iter()? {
            let (k, x): (Bound<'_, PyAny>, Bound<'_, PyAny>) = kv?.extract()?;
            let key: String = k.extract().map_err(|_| {
                PyTypeError::new_err(format!("params: key {}: allowed a str", repr(&k)))
            })?;
            out.push(param_of(&key, &x)?);
        }
        return Ok(out);
    }
    seq_of(v, "params")?
        .iter()
        .map(|p| {
            let spec: String = p.extract().map_err(|_| {
                PyTypeError::new_err(format!(
                    "params: {}: allowed a --param spec str (\"key=v1,v2\") or a mapping",
                    repr(p)
                ))
            })?;
            Param::parse(&spec).map_err(param_err)
        })
        .collect()
}
