//! `replay` and `identify` from Python: logs from files (the CLI's CSV reader) or from
//! columns in memory (a DataFrame's, a dict of numpy arrays), through the library's
//! [`replay`](smcbench_analysis::rig::replay) and
//! [`identify_with_progress`](smcbench_analysis::rig::identify_with_progress), so the
//! results are the CLI's on the same numbers.

use std::sync::atomic::{AtomicBool, Ordering};

use pyo3::exceptions::{PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyList, PyTuple};

use smcbench_analysis::arg::Arg;
use smcbench_analysis::rig::identify::Held;
use smcbench_analysis::rig::{
    identify_with_progress, replay as lib_replay, Identification, IdentifyOptions, Log, LogFormat,
};
use smcbench_analysis::Progress;
use smcbench_sim::ControllerKind;

use crate::arrays::{f64_array, to_py};
use crate::cancel::{interruptible, Cancelled};
use crate::conv;
use crate::errors::analysis_err;
use crate::scenario::PyScenario;

/// The log format of the keyword arguments: `columns` and `scale` as (signal, column name)
/// and (signal, factor) pairs (the Python wrapper's items of its mappings), or a `[log]` TOML
/// file; the trace.csv columns when none is given.
fn format_of(
    columns: Option<Vec<(String, String)>>,
    scale: Option<Vec<(String, f64)>>,
    log_format: Option<&Bound<'_, PyAny>>,
) -> PyResult<LogFormat> {
    match log_format {
        Some(p) => {
            if columns.is_some() || scale.is_some() {
                return Err(PyTypeError::new_err(
                    "log_format: give a [log] file or columns=/scale=, not both",
                ));
            }
            LogFormat::load(&conv::path_of(p, "log_format")?).map_err(analysis_err)
        }
        None => LogFormat::from_pairs(&columns.unwrap_or_default(), &scale.unwrap_or_default())
            .map_err(analysis_err),
    }
}

/// One column of a log in memory as float64 values.
fn column(
    py: Python<'_>,
    data: &Bound<'_, PyDict>,
    name: &str,
    key: &str,
    origin: &str,
) -> PyResult<Vec<f64>> {
    let Some(v) = data.get_item(name)? else {
        let have: Vec<String> = data
            .keys()
            .iter()
            .map(|k| k.str().map(|s| s.to_string()).unwrap_or_default())
            .collect();
        return Err(PyValueError::new_err(format!(
            "{origin}: no such column for {key}: {name:?} (the log has: {}); map it with columns={{\"{key}\": NAME}}",
            have.join(", ")
        )));
    };
    let np = py.import("numpy")?;
    let a = np
        .call_method1("ascontiguousarray", (&v, "<f8"))
        .map_err(|e| {
            PyValueError::new_err(format!(
                "{origin} column {name}: not numbers ({})",
                e.value(py)
            ))
        })?;
    let ndim: usize = a.getattr("ndim")?.extract()?;
    if ndim != 1 {
        return Err(PyValueError::new_err(format!(
            "{origin} column {name}: a {ndim}-D array: allowed a 1-D column"
        )));
    }
    let raw = a.call_method0("tobytes")?;
    let bytes = raw.downcast::<PyBytes>()?.as_bytes();
    Ok(bytes
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes")))
        .collect())
}

/// The logs: each a path (read as the CLI reads it) or `(origin, {column: array})`.
fn logs_of(py: Python<'_>, logs: &Bound<'_, PyAny>, format: &LogFormat) -> PyResult<Vec<Log>> {
    let items = conv::seq_of(logs, "logs")?;
    if items.is_empty() {
        return Err(PyValueError::new_err(
            "logs: empty: allowed one log or more",
        ));
    }
    let mut out = Vec::with_capacity(items.len());
    for item in &items {
        if let Ok(t) = item.downcast::<PyTuple>() {
            let origin: String = t.get_item(0)?.extract()?;
            let data = t.get_item(1)?;
            let data = data.downcast::<PyDict>()?;
            let (_, ucol) = &format.control;
            let tc = column(py, data, &format.t, "t", &origin)?;
            let xc = column(py, data, &format.x, "x", &origin)?;
            let uc = column(py, data, ucol, format.control.0.key(), &origin)?;
            out.push(Log::from_columns(&origin, format, &tc, &xc, &uc).map_err(analysis_err)?);
        } else {
            let path = conv::path_of(item, "logs")?;
            out.push(Log::read(&path, format).map_err(analysis_err)?);
        }
    }
    Ok(out)
}

/// `smcbench replay`: a dict with `summary` (the object of `replay --json`) and `logs`, per
/// log the arrays `t` [s], `x` (the logged position [m]), `u_sm` [V] and the simulated run's
/// `simulation_x` (its measured position [m]).
#[pyfunction]
#[pyo3(signature = (logs, scenario=None, controllers=None, columns=None, scale=None, log_format=None))]
pub fn replay<'py>(
    py: Python<'py>,
    logs: &Bound<'py, PyAny>,
    scenario: Option<&PyScenario>,
    controllers: Option<&Bound<'py, PyAny>>,
    columns: Option<Vec<(String, String)>>,
    scale: Option<Vec<(String, f64)>>,
    log_format: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let format = format_of(columns, scale, log_format)?;
    let logs = logs_of(py, logs, &format)?;
    let s = match scenario {
        Some(s) => s.valid()?,
        None => smcbench_sim::ValidScenario::paper_default(),
    };
    let kinds: Vec<Option<ControllerKind>> = match controllers {
        None => Vec::new(),
        Some(c) => {
            let names = conv::seq_of(c, "controllers")?;
            if names.len() != logs.len() {
                return Err(PyValueError::new_err(format!(
                    "controllers: {} given for {} logs; name one controller per log, in order",
                    names.len(),
                    logs.len()
                )));
            }
            names
                .iter()
                .map(|n| {
                    let n: String = n.extract()?;
                    ControllerKind::parse(&n).map(Some).ok_or_else(|| {
                        PyValueError::new_err(format!(
                            "controllers: no controller {n:?}: allowed {}",
                            crate::contender::controller_names()
                        ))
                    })
                })
                .collect::<PyResult<_>>()?
        }
    };
    let r = py
        .allow_threads(|| lib_replay(logs, &s, &kinds))
        .map_err(analysis_err)?;
    let out = PyDict::new(py);
    out.set_item("summary", to_py(py, &r.json())?)?;
    let list = PyList::empty(py);
    for l in &r.logs {
        let d = PyDict::new(py);
        let ts = 1.0 / l.log.rate;
        let t: Vec<f64> = (0..l.log.len()).map(|k| k as f64 * ts).collect();
        d.set_item("t", f64_array(py, &t)?)?;
        d.set_item("x", f64_array(py, &l.log.x)?)?;
        d.set_item(
            "u_sm",
            f64_array(py, &l.log.u_sm(l.scenario.plant.gravity_compensation))?,
        )?;
        let sim: Vec<f64> = l.simulation.iter().map(|q| q.x_meas).collect();
        d.set_item("simulation_x", f64_array(py, &sim)?)?;
        list.append(d)?;
    }
    out.set_item("logs", list)?;
    Ok(out)
}

/// The result of `identify`: the object of `identify --json`, the fits as arrays, and the
/// identified scenario by the CLI's rule.
#[pyclass(name = "_Identification", module = "smcbench")]
pub struct PyIdentification {
    id: Identification,
    retune_feedforward: bool,
    allow_undetermined: bool,
}

#[pymethods]
impl PyIdentification {
    /// The object of `identify --json` (parameters, standard errors, intervals, warnings,
    /// `feedforward`, …).
    #[getter]
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.id)
    }

    /// Per log: `log`, `rate` [Hz] and the arrays `measured`, `fitted` and `residual` [m].
    #[getter]
    fn fits<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let list = PyList::empty(py);
        for f in &self.id.fits {
            let d = PyDict::new(py);
            d.set_item("log", &f.log)?;
            d.set_item("rate", f.rate)?;
            d.set_item("measured", f64_array(py, &f.measured)?)?;
            d.set_item("fitted", f64_array(py, &f.fitted)?)?;
            let r: Vec<f64> = f
                .measured
                .iter()
                .zip(&f.fitted)
                .map(|(m, x)| m - x)
                .collect();
            d.set_item("residual", f64_array(py, &r)?)?;
            list.append(d)?;
        }
        Ok(list)
    }

    /// The identified scenario, as `identify` writes identified.toml: ValueError when a
    /// fitted parameter is undetermined (unless `allow_undetermined=True`), or when
    /// `retune_feedforward=True` has no identified residual to cancel.
    #[getter]
    fn scenario(&self) -> PyResult<PyScenario> {
        let w = self
            .id
            .written(self.retune_feedforward, self.allow_undetermined)
            .map_err(|r| {
                PyValueError::new_err(format!(
                    "identify: {r}{}",
                    match r {
                        smcbench_analysis::rig::Refusal::Undetermined(_) =>
                            "; pass allow_undetermined=True for the scenario anyway",
                        _ => "",
                    }
                ))
            })?;
        Ok(PyScenario::of(w.scenario, "identify"))
    }

    /// The comment lines identified.toml carries above the scenario (the feed-forward, the
    /// caveat of undetermined parameters).
    #[getter]
    fn comments(&self) -> Vec<String> {
        self.id
            .written(self.retune_feedforward, self.allow_undetermined)
            .map(|w| w.comments)
            .unwrap_or_default()
    }
}

/// `smcbench identify`; Ctrl-C stops it between optimizer stages.
#[pyfunction]
#[pyo3(signature = (logs, mass, scenario=None, window=0.1, fix=None, columns=None, scale=None, log_format=None, allow_undetermined=false, retune_feedforward=false, delay_search=None, refine_window=1.0, cogging_period_search=None))]
#[allow(clippy::too_many_arguments)]
pub fn identify<'py>(
    py: Python<'py>,
    logs: &Bound<'py, PyAny>,
    mass: f64,
    scenario: Option<&PyScenario>,
    window: f64,
    fix: Option<&Bound<'py, PyAny>>,
    columns: Option<Vec<(String, String)>>,
    scale: Option<Vec<(String, f64)>>,
    log_format: Option<&Bound<'py, PyAny>>,
    allow_undetermined: bool,
    retune_feedforward: bool,
    delay_search: Option<u32>,
    refine_window: f64,
    cogging_period_search: Option<(f64, f64, usize)>,
) -> PyResult<PyIdentification> {
    let format = format_of(columns, scale, log_format)?;
    let logs = logs_of(py, logs, &format)?;
    let s = match scenario {
        Some(s) => s.valid()?,
        None => smcbench_sim::ValidScenario::paper_default(),
    };
    let fixed: Vec<Held> = match fix {
        None => Vec::new(),
        Some(f) => conv::seq_of(f, "fix")?
            .iter()
            .map(|v| {
                let name = v.extract::<String>()?;
                name.parse::<Held>().map_err(|why| {
                    analysis_err(smcbench_analysis::Error::argument(
                        smcbench_analysis::message![(Arg::Fix, &name), format!(": {why}")],
                    ))
                })
            })
            .collect::<PyResult<_>>()?,
    };
    let opts = IdentifyOptions {
        mass,
        window,
        refine_window,
        fixed,
        cogging_periods: match cogging_period_search {
            None => Vec::new(),
            Some((lo, hi, n)) => smcbench_analysis::rig::identify::period_grid(lo, hi, n)
                .ok_or_else(|| {
                    PyValueError::new_err(format!(
                        "cogging_period_search = ({lo}, {hi}, {n}): expected (MIN, MAX, N) with 0 < MIN < MAX [m] and 2 <= N <= 100"
                    ))
                })?,
        },
        delays: delay_search.map_or_else(Vec::new, |max| (0..=max).collect()),
    };
    let cancel = AtomicBool::new(false);
    let flag = &cancel;
    let progress = move |_: Progress| {
        if flag.load(Ordering::Relaxed) {
            std::panic::resume_unwind(Box::new(Cancelled));
        }
    };
    let out = interruptible(py, &cancel, || {
        identify_with_progress(&logs, &s, &opts, Some(&progress))
    })?;
    match out {
        Ok(id) => Ok(PyIdentification {
            id: id.map_err(analysis_err)?,
            retune_feedforward,
            allow_undetermined,
        }),
        Err(()) => Err(PyRuntimeError::new_err("identify: interrupted")),
    }
}
