//! Errors as Python raises them: `smcbench.ScenarioError` with the typed fields of a scenario
//! error, `ValueError` for other bad input (a library message spelled with Python's keywords),
//! `OSError` for files.

use pyo3::exceptions::{PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;

use smcbench_analysis::arg::{Arg, Message};
use smcbench_sim::ScenarioError;

pyo3::create_exception!(
    smcbench,
    PyScenarioError,
    PyValueError,
    "A scenario value rejected (a ValueError): `str()` is the CLI's message; `.key` the key \
     blamed (the one set, `None` when the error names none), `.value` and `.allowed` the \
     value and its allowed range (`None` for a parse error), `.origin` the file, `--set` or \
     `scenario`, `.line` the 1-based line in the file (`None` when unknown)."
);

/// A scenario error as Python raises it: `OSError` for a file that cannot be read, else
/// `smcbench.ScenarioError` with the typed fields of the error (the same the CLI prints).
pub(crate) fn scenario_err(e: ScenarioError) -> PyErr {
    if let ScenarioError::Io { .. } = e {
        return PyOSError::new_err(e.to_string());
    }
    let err = PyScenarioError::new_err(e.to_string());
    let (origin, line, value, allowed): (Option<&str>, Option<usize>, Option<&str>, Option<&str>) =
        match &e {
            ScenarioError::Invalid {
                origin,
                line,
                value,
                allowed,
                related,
                ..
            } => match related.as_ref().and_then(|r| r.blame.as_ref()) {
                // the key set is blamed: its value, the range is the other key's
                Some((_, v)) => (Some(origin), *line, Some(v), Some(allowed)),
                None => (Some(origin), *line, Some(value), Some(allowed)),
            },
            ScenarioError::Derived(d) => (
                Some(&d.origin),
                d.line,
                d.blame.as_ref().map(|b| b.1.as_str()).or(Some(&d.value)),
                Some(&d.allowed),
            ),
            ScenarioError::Parse { origin, line, .. } => (Some(origin), *line, None, None),
            ScenarioError::Override { .. } => (Some("--set"), None, None, None),
            ScenarioError::Io { .. } => (None, None, None, None),
        };
    Python::with_gil(|py| {
        let v = err.value(py);
        let set = |k: &str, x: Option<String>| v.setattr(k, x);
        let _ = set("key", e.key().map(str::to_string))
            .and_then(|()| set("value", value.map(str::to_string)))
            .and_then(|()| set("allowed", allowed.map(str::to_string)))
            .and_then(|()| set("origin", origin.map(str::to_string)))
            .and_then(|()| v.setattr("line", line));
    });
    err
}

/// The Python keyword of a library argument: the keyword of the function that takes it,
/// or, where Python has none, what does its job (a sweep into an existing `out` resumes it).
pub(crate) fn keyword(a: Arg) -> &'static str {
    match a {
        Arg::Param => "params",
        Arg::Resume => "resuming out",
        Arg::Seed => "the scenario's seed",
        Arg::Controllers
        | Arg::Out
        | Arg::Shard
        | Arg::Seeds
        | Arg::Columns
        | Arg::Scale
        | Arg::Fix
        | Arg::Window
        | Arg::RefineWindow
        | Arg::DelaySearch
        | Arg::CoggingPeriodSearch
        | Arg::AllowUndetermined
        | Arg::RetuneFeedforward => a.name(),
    }
}

/// A library message with each argument spelled as Python's keyword (`window = 0.01 s …`).
pub(crate) fn keyword_text(m: &Message) -> String {
    m.render(|a, v| match v {
        Some(v) => format!("{} = {v}", keyword(a)),
        None => keyword(a).to_string(),
    })
}

pub(crate) fn analysis_err(e: smcbench_analysis::Error) -> PyErr {
    match e {
        smcbench_analysis::Error::Scenario(s) => scenario_err(s),
        smcbench_analysis::Error::Argument(m) => PyValueError::new_err(keyword_text(&m)),
        e if e.is_bad_input() => PyValueError::new_err(e.to_string()),
        smcbench_analysis::Error::Io { .. } => PyOSError::new_err(e.to_string()),
        e => PyRuntimeError::new_err(e.to_string()),
    }
}

pub(crate) fn json_err(e: serde_json::Error) -> PyErr {
    PyRuntimeError::new_err(e.to_string())
}
