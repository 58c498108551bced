//! `smcbench._smcbench`: the extension module behind `import smcbench`.
//!
//! Every call goes through the same library functions as the command line (smcbench-sim,
//! smcbench-analysis), so numbers are bit-identical to the CLI's. Long calls release the GIL
//! and can be interrupted with Ctrl-C; bad input raises `ValueError` with the CLI's message.

use std::panic::{catch_unwind, resume_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use pyo3::exceptions::{PyOSError, PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyByteArray, PyBytes, PyDict, PyList};

use smcbench_analysis::arg::{Arg, Message};
use smcbench_analysis::compare::{compare as lib_compare, CompareOptions};
use smcbench_analysis::contender::check_contenders;
use smcbench_analysis::evaluate::{chatter as lib_chatter, design as lib_design, DesignRequest};
use smcbench_analysis::sweep::{run_sweep, SweepDef, SweepOptions};
use smcbench_analysis::{Contender, CustomController, Progress};
use smcbench_core::Surface;
use smcbench_core::{AnyController, Branch, ControlLoop, Controller as CoreController, Step};
use smcbench_sim::{
    trace_values, ControllerKind, Engine, Observer, Provenance, Sample, Scenario, ScenarioError,
    ValidScenario, TRACE_COLUMNS, TRACE_TAIL,
};

mod conv;
mod rig;

/// The payload of an unwind that aborts a long call (Ctrl-C, or a failed Python controller).
struct Cancelled;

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
fn scenario_err(e: ScenarioError) -> PyErr {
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
fn keyword(a: Arg) -> &'static str {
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
fn keyword_text(m: &Message) -> String {
    m.render(|a, v| match v {
        Some(v) => format!("{} = {v}", keyword(a)),
        None => keyword(a).to_string(),
    })
}

fn analysis_err(e: smcbench_analysis::Error) -> PyErr {
    match e {
        smcbench_analysis::Error::Scenario(s) => scenario_err(s),
        smcbench_analysis::Error::Argument(m) => PyValueError::new_err(keyword_text(&m)),
        e if e.is_bad_input() => PyValueError::new_err(e.to_string()),
        smcbench_analysis::Error::Io { .. } => PyOSError::new_err(e.to_string()),
        e => PyRuntimeError::new_err(e.to_string()),
    }
}

fn json_err(e: serde_json::Error) -> PyErr {
    PyRuntimeError::new_err(e.to_string())
}

/// A JSON text as Python objects (`json.loads`: floats round-trip exactly).
fn loads<'py>(py: Python<'py>, text: &str) -> PyResult<Bound<'py, PyAny>> {
    py.import("json")?.call_method1("loads", (text,))
}

fn to_py<'py>(py: Python<'py>, v: &impl serde::Serialize) -> PyResult<Bound<'py, PyAny>> {
    loads(py, &serde_json::to_string(v).map_err(json_err)?)
}

fn numpy_from<'py>(py: Python<'py>, bytes: Vec<u8>, dtype: &str) -> PyResult<Bound<'py, PyAny>> {
    py.import("numpy")?
        .call_method1("frombuffer", (PyByteArray::new(py, &bytes), dtype))
}

/// A writable 1-D numpy float64 array.
fn f64_array<'py>(py: Python<'py>, v: &[f64]) -> PyResult<Bound<'py, PyAny>> {
    numpy_from(py, v.iter().flat_map(|x| x.to_le_bytes()).collect(), "<f8")
}

fn u64_array<'py>(py: Python<'py>, v: &[u64]) -> PyResult<Bound<'py, PyAny>> {
    numpy_from(py, v.iter().flat_map(|x| x.to_le_bytes()).collect(), "<u8")
}

fn bool_array<'py>(py: Python<'py>, v: &[bool]) -> PyResult<Bound<'py, PyAny>> {
    numpy_from(py, v.iter().map(|&b| b as u8).collect(), "bool")
}

fn str_array<'py, S: AsRef<str>>(py: Python<'py>, v: &[S]) -> PyResult<Bound<'py, PyAny>> {
    let list = PyList::new(py, v.iter().map(|s| s.as_ref()))?;
    py.import("numpy")?
        .call_method1("array", (list, py.import("builtins")?.getattr("str")?))
}

/// Checks for Ctrl-C (and other signals) now: an error is the handler's exception.
fn check_signals() -> PyResult<()> {
    Python::with_gil(|py| py.check_signals())
}

/// Runs `work` on a helper thread with the GIL released, while this (the calling, usually
/// the main) thread watches for signals every 50 ms; on Ctrl-C `cancel` is raised, which
/// `work`'s progress callbacks turn into an unwind ([`Cancelled`]), and the signal's
/// exception (KeyboardInterrupt) is raised here.
fn interruptible<T: Send>(
    py: Python<'_>,
    cancel: &AtomicBool,
    work: impl FnOnce() -> T + Send,
) -> PyResult<std::result::Result<T, ()>> {
    let (joined, signal) = py.allow_threads(|| {
        let main = std::thread::current();
        std::thread::scope(|scope| {
            let handle = scope.spawn(move || {
                let r = catch_unwind(AssertUnwindSafe(work));
                main.unpark();
                r
            });
            let mut signal = None;
            while !handle.is_finished() {
                std::thread::park_timeout(Duration::from_millis(50));
                if signal.is_none() && !handle.is_finished() {
                    if let Err(e) = check_signals() {
                        signal = Some(e);
                        cancel.store(true, Ordering::SeqCst);
                    }
                }
            }
            (handle.join(), signal)
        })
    });
    if let Some(e) = signal {
        return Err(e);
    }
    match joined {
        Ok(Ok(v)) => Ok(Ok(v)),
        Ok(Err(payload)) | Err(payload) => {
            if payload.is::<Cancelled>() {
                Ok(Err(()))
            } else {
                resume_unwind(payload)
            }
        }
    }
}

// ---------------------------------------------------------------------------------------
// Scenario

/// The arguments of `Scenario._restore`: JSON text, origin, overridden keys.
type Restore = (String, String, Vec<String>);

/// A scenario (docs/model.md §11): the plant, disturbance, sensor, estimator, surface,
/// controller, metric and integrator settings, in SI units (m, s, V, N, Hz).
///
/// Make one with `Scenario.default()` (the paper's experiment), `Scenario.from_toml(path)`
/// (a TOML file, partial files take the defaults; or a `summary.json`) or
/// `Scenario.from_dict(d)`; change keys with `.set("controller.beta1", 0.9)` (the keys of
/// `--set`). Values are range-checked by `.validate()` and by every call that runs it.
#[pyclass(name = "Scenario", module = "smcbench")]
#[derive(Clone)]
struct PyScenario {
    inner: Scenario,
    /// Where the scenario came from (named in error messages, as by the CLI).
    origin: String,
    /// The keys changed by `set`, located as `--set` in error messages.
    overridden: Vec<String>,
}

impl PyScenario {
    fn of(v: ValidScenario, origin: &str) -> Self {
        Self {
            inner: v.into_inner(),
            origin: origin.into(),
            overridden: Vec::new(),
        }
    }

    /// The scenario as JSON for Python: the seed always an integer (the serialized form
    /// writes a seed above 2⁶³−1 as a string, for TOML).
    fn json(&self) -> PyResult<serde_json::Value> {
        let mut v = serde_json::to_value(&self.inner).map_err(json_err)?;
        if let Some(seed) = v.get_mut("seed") {
            *seed = serde_json::Value::from(self.inner.seed);
        }
        Ok(v)
    }

    /// One `--set`-style key on this scenario; a refused key leaves it unchanged.
    fn apply(&mut self, key: &str, value: &Bound<'_, PyAny>) -> PyResult<()> {
        let arg = conv::set_arg(key, value)?;
        let k = self.inner.set(&arg).map_err(scenario_err)?;
        if !self.overridden.contains(&k) {
            self.overridden.push(k);
        }
        Ok(())
    }

    /// Validated and located by sim's one locator, as the CLI's: the keys changed by `set`
    /// are `--set`s on top of the origin.
    fn valid(&self) -> PyResult<ValidScenario> {
        let p = Provenance::new(&self.origin).with_set("--set", self.overridden.clone());
        self.inner.validate_and_locate(&p).map_err(scenario_err)
    }
}

/// The name of the custom controller that made the summary `json`, when one did: a run
/// summary marked `"custom": true`, or whose `controller` is no built-in kind (files made
/// before the mark), or a compare summary with such a name among its `controllers`. A custom
/// law (from Python) is not in the file, so the file cannot restore the run.
fn custom_controller(json: &serde_json::Value) -> Option<String> {
    json.get("scenario")?;
    let builtin = |n: &str| ControllerKind::parse(n).is_some();
    if let Some(name) = json.get("controller").and_then(serde_json::Value::as_str) {
        let marked = json.get("custom").and_then(serde_json::Value::as_bool) == Some(true);
        if marked || !builtin(name) {
            return Some(name.to_string());
        }
    }
    json.get("controllers")?
        .as_array()?
        .iter()
        .filter_map(serde_json::Value::as_str)
        .find(|n| !builtin(n))
        .map(String::from)
}

/// Refuses (ValueError, one line) a summary made by a custom controller.
fn refuse_custom(json: &serde_json::Value, origin: &str) -> PyResult<()> {
    match custom_controller(json) {
        Some(name) => Err(PyValueError::new_err(format!(
            "{origin} was made by the custom controller '{name}' from Python; it cannot be rerun without it \
             (run it again with smcbench.run(scenario, controller=('{name}', f)))"
        ))),
        None => Ok(()),
    }
}

#[pymethods]
impl PyScenario {
    /// The paper's experiment (the embedded default scenario), like `Scenario.default()`.
    #[new]
    fn py_new() -> Self {
        Self::of(ValidScenario::paper_default(), "default scenario")
    }

    /// The paper's experiment (Sec. IV): the embedded default scenario.
    #[staticmethod]
    fn default() -> Self {
        Self::py_new()
    }

    /// Loads a scenario file: TOML (absent keys take the defaults) or a `summary.json` of
    /// `run`/`compare`. Raises ValueError (with the file and line) for bad values.
    #[staticmethod]
    fn from_toml(path: &Bound<'_, PyAny>) -> PyResult<Self> {
        let path = conv::path_of(path, "path")?;
        let v = Scenario::load(&path, &[]).map_err(scenario_err)?;
        let origin = path.display().to_string();
        // a summary of a custom controller loads only with its controller
        if let Ok(text) = std::fs::read_to_string(&path) {
            if let Ok(json) = serde_json::from_str::<serde_json::Value>(&text) {
                refuse_custom(&json, &origin)?;
            }
        }
        Ok(Self::of(v, &origin))
    }

    /// A scenario from a (possibly partial) dict in the layout of `to_dict()`; absent keys
    /// take the defaults.
    #[staticmethod]
    fn from_dict(d: &Bound<'_, PyDict>) -> PyResult<Self> {
        let origin = "scenario dict";
        let json = conv::json_of(d.as_any(), origin)?;
        refuse_custom(&json, origin)?;
        let text = serde_json::to_string(&json).map_err(json_err)?;
        let v = Scenario::from_json(&text, origin, &[]).map_err(scenario_err)?;
        Ok(Self::of(v, origin))
    }

    /// Internal: the pickled form back (see `__reduce__`).
    #[staticmethod]
    fn _restore(json: &str, origin: String, overridden: Vec<String>) -> PyResult<Self> {
        let inner: Scenario =
            serde_json::from_str(json).map_err(|e| PyValueError::new_err(e.to_string()))?;
        Ok(Self {
            inner,
            origin,
            overridden,
        })
    }

    fn __reduce__(slf: &Bound<'_, Self>) -> PyResult<(Py<PyAny>, Restore)> {
        let me = slf.borrow();
        let json = serde_json::to_string(&me.inner).map_err(json_err)?;
        let ctor = slf.get_type().getattr("_restore")?.unbind();
        Ok((ctor, (json, me.origin.clone(), me.overridden.clone())))
    }

    /// Every key as a nested dict (sections are dicts); units as in the TOML file.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.json()?)
    }

    /// The scenario as TOML in the layout of the default file, with its unit comments;
    /// `Scenario.from_toml` of it gives this scenario back.
    fn to_toml(&self) -> String {
        self.inner.to_annotated_toml()
    }

    /// Sets one key, `"section.key"` or `"key"` as in `--set` (e.g. `"controller.beta1"`,
    /// `"duration"` in s), in place, and returns `None` (as `list.sort`): a chain or an
    /// assignment of the result fails loudly instead of sharing one scenario. `replace` gives
    /// a changed copy. Unknown keys and wrong types raise ValueError now, leaving the
    /// scenario as it was; ranges are checked by `validate()` and the runs.
    fn set(&mut self, key: &str, value: &Bound<'_, PyAny>) -> PyResult<()> {
        self.apply(key, value)
    }

    /// A copy with the given keys changed, this scenario left as it is: `changes` maps
    /// `"section.key"` to a value (e.g. `{"controller.beta1": 0.7}`), and keyword arguments
    /// set top-level keys (`duration=0.5`, `seed=3`, `name="mine"`). If any key is refused,
    /// ValueError is raised and nothing is returned.
    #[pyo3(signature = (changes = None, /, **keys))]
    fn replace(
        &self,
        changes: Option<&Bound<'_, PyDict>>,
        keys: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let mut copy = self.clone();
        for dict in [changes, keys].into_iter().flatten() {
            for (k, v) in dict.iter() {
                let key: String = k.extract().map_err(|_| {
                    PyTypeError::new_err(format!(
                        "replace: a key must be a str like \"controller.beta1\", not {}",
                        k.get_type()
                            .name()
                            .map_or_else(|_| "?".into(), |n| n.to_string())
                    ))
                })?;
                copy.apply(&key, &v)?;
            }
        }
        Ok(copy)
    }

    /// The value of one key (`"section.key"` or `"key"`).
    fn get<'py>(&self, py: Python<'py>, key: &str) -> PyResult<Bound<'py, PyAny>> {
        let mut v = self.json()?;
        for part in key.split('.') {
            v = v
                .get_mut(part)
                .map(serde_json::Value::take)
                .ok_or_else(|| PyValueError::new_err(format!("{key}: no such key")))?;
        }
        to_py(py, &v)
    }

    /// Checks every value (finite, then range) and returns the scenario; raises ValueError
    /// with the message of the CLI (`--set: controller.beta1 = 2 is out of range: …`).
    fn validate(slf: PyRef<'_, Self>) -> PyResult<PyRef<'_, Self>> {
        slf.valid()?;
        Ok(slf)
    }

    /// An independent copy.
    fn copy(&self) -> Self {
        self.clone()
    }

    fn __copy__(&self) -> Self {
        self.clone()
    }

    fn __deepcopy__(&self, _memo: &Bound<'_, PyAny>) -> Self {
        self.clone()
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other
            .extract::<PyRef<'_, Self>>()
            .is_ok_and(|o| o.inner == self.inner)
    }

    fn __repr__(&self) -> String {
        format!(
            "Scenario(name={:?}, controller={:?}, duration={} s, seed={})",
            self.inner.name,
            self.inner.controller.kind.name(),
            self.inner.duration,
            self.inner.seed
        )
    }
}

// ---------------------------------------------------------------------------------------
// Python controllers

/// A Python callable `f(e, w) -> u` as a core controller: called with the GIL held for every
/// sample (slow: about a microsecond per call instead of nanoseconds). Its output is clipped
/// to ±U; an exception or a non-finite output stops the call and is raised.
#[derive(Clone)]
struct PyController {
    name: String,
    f: Arc<Py<PyAny>>,
    amplitude: f64,
    surface: Surface,
    failed: Arc<AtomicBool>,
    error: Arc<Mutex<Option<PyErr>>>,
}

impl PyController {
    fn fail(&self, e: PyErr) {
        let mut slot = self.error.lock().unwrap_or_else(|p| p.into_inner());
        if slot.is_none() {
            *slot = Some(e);
        }
        self.failed.store(true, Ordering::SeqCst);
    }
}

impl CoreController for PyController {
    fn update(&mut self, e: f64, w: f64) -> Step {
        // a failed sample of another run, or Ctrl-C: stop the whole call now (the unwind is
        // caught by the call, which raises the error or KeyboardInterrupt)
        if self.failed.load(Ordering::Relaxed) {
            resume_unwind(Box::new(Cancelled));
        }
        let sigma = self.surface.eval(e, w);
        if !(e.is_finite() && w.is_finite() && sigma.is_finite()) {
            return Step::invalid(e, w, 0.0);
        }
        let out = Python::with_gil(|py| {
            self.f
                .bind(py)
                .call1((e, w))
                .and_then(|r| r.extract::<f64>())
        });
        match out {
            Ok(u) if u.is_finite() => {
                let c = u.clamp(-self.amplitude, self.amplitude);
                Step {
                    u_sm: c,
                    e,
                    w,
                    sigma,
                    sigma_m: 0.0,
                    branch: if c == u {
                        Branch::Continuous
                    } else {
                        Branch::Saturated
                    },
                    sigma_m_updated: false,
                    valid: true,
                }
            }
            Ok(u) => {
                self.fail(PyValueError::new_err(format!(
                    "controller {}: returned u = {} at e = {e}, w = {w}: allowed a finite number",
                    self.name,
                    smcbench_analysis::fmt::compact(u)
                )));
                Step::invalid(e, w, 0.0)
            }
            Err(err) => {
                self.fail(err);
                Step::invalid(e, w, 0.0)
            }
        }
    }

    fn reset(&mut self) {
        // a stateful callable object may offer reset(); it is called before each run
        let r = Python::with_gil(|py| {
            let f = self.f.bind(py);
            match f.getattr("reset") {
                Ok(m) if m.is_callable() => m.call0().map(|_| ()),
                _ => Ok(()),
            }
        });
        if let Err(e) = r {
            self.fail(e);
        }
    }

    fn amplitude(&self) -> f64 {
        self.amplitude
    }
}

/// A contender from a Python value: a built-in name, a callable, or `(name, callable)`.
enum PyContender {
    Builtin(ControllerKind),
    Python { name: String, f: Arc<Py<PyAny>> },
}

fn controller_names() -> String {
    ControllerKind::ALL.map(|k| k.name()).join(", ")
}

fn contender_of(v: &Bound<'_, PyAny>) -> PyResult<PyContender> {
    if let Ok(s) = v.extract::<String>() {
        return ControllerKind::parse(&s)
            .map(PyContender::Builtin)
            .ok_or_else(|| {
                PyValueError::new_err(format!(
                    "controller {s}: allowed {} or a Python callable f(e, w) -> u",
                    controller_names()
                ))
            });
    }
    if let Ok((name, f)) = v.extract::<(String, Bound<'_, PyAny>)>() {
        if f.is_callable() {
            return Ok(PyContender::Python {
                name,
                f: Arc::new(f.unbind()),
            });
        }
    }
    if v.is_callable() {
        let name = v
            .getattr("__name__")
            .and_then(|n| n.extract::<String>())
            .unwrap_or_else(|_| "python".into());
        return Ok(PyContender::Python {
            name,
            f: Arc::new(v.clone().unbind()),
        });
    }
    Err(PyValueError::new_err(format!(
        "controller {}: allowed {}, a Python callable f(e, w) -> u or (name, callable)",
        v.repr()?,
        controller_names()
    )))
}

/// The error slot shared by the Python controllers of one call.
#[derive(Clone, Default)]
struct Failure {
    failed: Arc<AtomicBool>,
    error: Arc<Mutex<Option<PyErr>>>,
}

impl Failure {
    fn controller(
        &self,
        name: &str,
        f: &Arc<Py<PyAny>>,
        s: &ValidScenario,
    ) -> Result<PyController, ScenarioError> {
        Ok(PyController {
            name: name.into(),
            f: f.clone(),
            amplitude: s.controller.amplitude,
            surface: s.parts().surface().map_err(ScenarioError::from_param)?,
            failed: self.failed.clone(),
            error: self.error.clone(),
        })
    }

    /// The contender of the Python law `f` named `name`, its failures reported here.
    fn contender(&self, name: &str, f: &Arc<Py<PyAny>>) -> Contender {
        let (fl, n, f) = (self.clone(), name.to_string(), f.clone());
        Contender::Custom(CustomController::new(name, move |s: &ValidScenario| {
            fl.controller(&n, &f, s)
        }))
    }

    fn take(&self) -> Option<PyErr> {
        self.error.lock().unwrap_or_else(|p| p.into_inner()).take()
    }
}

// ---------------------------------------------------------------------------------------
// run

/// The trace columns (those of trace.csv) plus a signal watch.
#[derive(Default)]
struct Columns {
    keep: bool,
    cols: [Vec<f64>; TRACE_COLUMNS.len()],
    branch: Vec<&'static str>,
    updated: Vec<bool>,
    failed: Option<Arc<AtomicBool>>,
    /// The exception of a signal caught during the run (KeyboardInterrupt on Ctrl-C): the
    /// check runs the handler once, so its exception is kept here to be raised by `run`.
    signal: Option<PyErr>,
}

/// Samples between two checks for Ctrl-C (about 6 ms of compute for the built-in laws).
const WATCH_EVERY: u64 = 1 << 16;

impl Observer for Columns {
    #[inline(always)]
    fn sample(&mut self, s: &Sample) {
        if self.keep {
            for (c, x) in self.cols.iter_mut().zip(trace_values(s)) {
                c.push(x);
            }
            self.branch.push(s.branch.name());
            self.updated.push(s.sigma_m_updated);
        }
        if s.k % WATCH_EVERY == WATCH_EVERY - 1 {
            let failed = self
                .failed
                .as_ref()
                .is_some_and(|f| f.load(Ordering::Relaxed));
            if failed {
                resume_unwind(Box::new(Cancelled));
            }
            if let Err(e) = check_signals() {
                self.signal = Some(e);
                resume_unwind(Box::new(Cancelled));
            }
        }
    }
}

/// One closed-loop run: returns the summary as JSON text (the object of `run --json`) and,
/// with `trace`, the columns of trace.csv as numpy arrays.
#[pyfunction]
#[pyo3(signature = (scenario, controller=None, seed=None, trace=true))]
fn run<'py>(
    py: Python<'py>,
    scenario: &PyScenario,
    controller: Option<&Bound<'py, PyAny>>,
    seed: Option<&Bound<'py, PyAny>>,
    trace: bool,
) -> PyResult<(Bound<'py, PyAny>, Option<Bound<'py, PyDict>>, f64)> {
    let seed = conv::opt_seed(seed, "seed")?;
    let mut vs = scenario.valid()?;
    // the scenario's controller.kind and seed, unless given here
    if let Some(seed) = seed {
        vs.set_seed(seed);
    }
    let seed = vs.seed;
    let contender = match controller {
        Some(c) if !c.is_none() => contender_of(c)?,
        _ => PyContender::Builtin(vs.controller.kind),
    };
    let failure = Failure::default();
    // a custom law's name: the one check of compare's contenders
    if let PyContender::Python { name, f } = &contender {
        check_contenders(&[failure.contender(name, f)]).map_err(analysis_err)?;
    }
    let n = vs.samples() as usize;
    let mut obs = Columns {
        keep: trace,
        failed: Some(failure.failed.clone()),
        ..Columns::default()
    };
    if trace {
        for c in &mut obs.cols {
            c.reserve_exact(n);
        }
        obs.branch.reserve_exact(n);
        obs.updated.reserve_exact(n);
    }
    let start = Instant::now();
    let summary = match &contender {
        PyContender::Builtin(kind) => {
            vs.set_controller(*kind);
            let engine = Engine::new(&vs, *kind).map_err(scenario_err)?;
            py.allow_threads(|| catch_unwind(AssertUnwindSafe(|| engine.summarize(seed, &mut obs))))
        }
        PyContender::Python { name, f } => {
            let c = failure.controller(name, f, &vs).map_err(scenario_err)?;
            let engine = Engine::custom(&vs, name, c).map_err(scenario_err)?;
            py.allow_threads(|| catch_unwind(AssertUnwindSafe(|| engine.summarize(seed, &mut obs))))
        }
    };
    let seconds = start.elapsed().as_secs_f64();
    if let Some(e) = failure.take() {
        return Err(e);
    }
    let summary = match summary {
        Ok(s) => s,
        Err(p) if p.is::<Cancelled>() => {
            if let Some(e) = obs.signal.take() {
                return Err(e);
            }
            py.check_signals()?;
            return Err(PyRuntimeError::new_err("run: interrupted"));
        }
        Err(p) => resume_unwind(p),
    };
    let json = to_py(py, &summary)?;
    let trace = if trace {
        let d = PyDict::new(py);
        for (c, col) in TRACE_COLUMNS.iter().zip(&obs.cols) {
            d.set_item(c.name, f64_array(py, col)?)?;
        }
        let [branch, updated, seeds] = TRACE_TAIL;
        d.set_item(branch, str_array(py, &obs.branch)?)?;
        d.set_item(updated, bool_array(py, &obs.updated)?)?;
        d.set_item(seeds, u64_array(py, &vec![seed; obs.updated.len()])?)?;
        Some(d)
    } else {
        None
    };
    Ok((json, trace, seconds))
}

// ---------------------------------------------------------------------------------------
// compare

/// The paper's benchmark (`compare`): the object of `compare --json`.
#[pyfunction]
#[pyo3(signature = (scenario, controllers, seeds=None, robustness=true, threads=None))]
fn compare<'py>(
    py: Python<'py>,
    scenario: &PyScenario,
    controllers: &Bound<'_, PyAny>,
    seeds: Option<&Bound<'_, PyAny>>,
    robustness: bool,
    threads: Option<&Bound<'_, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let controllers = conv::seq_of(controllers, "controllers")?;
    let seeds = match seeds {
        Some(s) => conv::count_of(s, "seeds", 0, u64::MAX)?,
        None => 1,
    };
    let threads = conv::threads_of(threads)?;
    let vs = scenario.valid()?;
    let failure = Failure::default();
    let mut contenders = Vec::new();
    for c in &controllers {
        contenders.push(match contender_of(c)? {
            PyContender::Builtin(k) => Contender::Builtin(k),
            PyContender::Python { name, f } => failure.contender(&name, &f),
        });
    }
    // Ctrl-C raises the Python controllers' flag too: their next sample stops the call
    let cancel = &*failure.failed;
    let progress = |_: Progress| {
        if cancel.load(Ordering::Relaxed) {
            resume_unwind(Box::new(Cancelled));
        }
    };
    let opts = CompareOptions {
        seeds,
        robustness,
        traces: false,
        threads,
        progress: Some(&progress),
    };
    let out = interruptible(py, cancel, || lib_compare(&vs, &contenders, &opts))?;
    if let Some(e) = failure.take() {
        return Err(e);
    }
    match out {
        Ok(r) => to_py(py, &r.map_err(analysis_err)?.summary),
        Err(()) => Err(PyRuntimeError::new_err("compare: interrupted")),
    }
}

// ---------------------------------------------------------------------------------------
// sweep

/// The rows of results.csv read back by the library's one checked reader
/// (`smcbench_analysis::sweep::read_results`: every value checked against the manifest and
/// the cell's scenario, a bad row refused naming its line and column), sorted by (cell, seed),
/// as a dict of numpy arrays: cell and seed as integers, the parameters as numbers when
/// every value of their definition is one (else text), controller and error as text,
/// admissible as booleans, the metrics as floats (NaN where undefined).
fn columns_of<'py>(
    py: Python<'py>,
    path: &Path,
    manifest: &smcbench_analysis::sweep::Manifest,
    numeric: &[bool],
) -> PyResult<Bound<'py, PyDict>> {
    let rows = py
        .allow_threads(|| smcbench_analysis::sweep::read_results(path, manifest))
        .map_err(analysis_err)?;
    let rows: Vec<&smcbench_analysis::sweep::Row> = rows.iter().map(|r| &r.row).collect();
    let d = PyDict::new(py);
    let cells: Vec<u64> = rows.iter().map(|r| r.cell).collect();
    let seeds: Vec<u64> = rows.iter().map(|r| r.seed).collect();
    d.set_item("cell", u64_array(py, &cells)?)?;
    d.set_item("seed", u64_array(py, &seeds)?)?;
    for (i, p) in manifest.sweep.params.iter().enumerate() {
        let texts: Vec<&str> = rows.iter().map(|r| r.values[i].as_str()).collect();
        let col = if numeric[i] {
            let v = texts
                .iter()
                .map(|t| {
                    t.parse::<f64>().map_err(|_| {
                        PyRuntimeError::new_err(format!("results.csv: {} = {t:?}", p.key))
                    })
                })
                .collect::<PyResult<Vec<f64>>>()?;
            f64_array(py, &v)?
        } else {
            str_array(py, &texts)?
        };
        d.set_item(&p.key, col)?;
    }
    let controllers: Vec<&str> = rows.iter().map(|r| r.controller.as_str()).collect();
    d.set_item("controller", str_array(py, &controllers)?)?;
    let admissible: Vec<bool> = rows.iter().map(|r| r.admissible).collect();
    d.set_item("admissible", bool_array(py, &admissible)?)?;
    let errors: Vec<&str> = rows.iter().map(|r| r.error.as_str()).collect();
    d.set_item("error", str_array(py, &errors)?)?;
    for (k, m) in smcbench_sim::METRICS.iter().enumerate() {
        let v: Vec<f64> = rows
            .iter()
            .map(|r| r.metrics[k].unwrap_or(f64::NAN))
            .collect();
        d.set_item(m.name, f64_array(py, &v)?)?;
    }
    Ok(d)
}

/// The grid of `sweep(scenario, params, seeds)`, checked.
fn sweep_def(
    scenario: &PyScenario,
    params: &Bound<'_, PyAny>,
    seeds: &Bound<'_, PyAny>,
) -> PyResult<SweepDef> {
    let vs = scenario.valid()?;
    let params = conv::params_of(params)?;
    let seeds = conv::count_of(seeds, "seeds", 0, u64::MAX)?;
    SweepDef::new(&vs, params, seeds).map_err(analysis_err)
}

/// The number of runs (cells × seeds) of `sweep(scenario, params, seeds)`, its grid checked
/// as `sweep` checks it (`smcbench.dask` caps its shards at it).
#[pyfunction]
#[pyo3(signature = (scenario, params, seeds=None))]
fn sweep_runs(
    py: Python<'_>,
    scenario: &PyScenario,
    params: &Bound<'_, PyAny>,
    seeds: Option<&Bound<'_, PyAny>>,
) -> PyResult<u64> {
    let one = 1u64.into_pyobject(py)?.into_any();
    Ok(sweep_def(scenario, params, seeds.unwrap_or(&one))?.items())
}

/// The CLI's `--param` specs of a `params` argument (a mapping or a list of specs), as the
/// sweep's manifest records them.
#[pyfunction]
fn param_specs(params: &Bound<'_, PyAny>) -> PyResult<Vec<String>> {
    Ok(conv::params_of(params)?
        .into_iter()
        .map(|p| p.spec)
        .collect())
}

/// A grid over scenario keys × seeds (`sweep`): writes results.csv, cells.csv and
/// manifest.json into `out` (a temporary directory when None; an existing sweep there is
/// resumed) and returns (rows as a dict of numpy arrays sorted by (cell, seed), a report
/// dict).
#[pyfunction]
#[pyo3(signature = (scenario, params, seeds=None, out=None, shard=None, threads=None))]
fn sweep<'py>(
    py: Python<'py>,
    scenario: &PyScenario,
    params: &Bound<'py, PyAny>,
    seeds: Option<&Bound<'py, PyAny>>,
    out: Option<&Bound<'py, PyAny>>,
    shard: Option<&Bound<'py, PyAny>>,
    threads: Option<&Bound<'py, PyAny>>,
) -> PyResult<(Bound<'py, PyDict>, Bound<'py, PyDict>)> {
    let one = 1u64.into_pyobject(py)?.into_any();
    let def = sweep_def(scenario, params, seeds.unwrap_or(&one))?;
    let out = conv::opt_path(out, "out")?;
    let shard = match shard {
        Some(s) if !s.is_none() => Some(conv::shard_of(s)?),
        _ => None,
    };
    let threads = conv::threads_of(threads)?;
    let numeric: Vec<bool> = def
        .params
        .iter()
        .map(|p| (0..p.values.len()).all(|i| p.number(i).is_some()))
        .collect();
    let boolean: Vec<&str> = def
        .params
        .iter()
        .filter(|p| p.values.iter().all(|v| v.is_bool()))
        .map(|p| p.key.as_str())
        .collect();
    let tmp;
    let dir: PathBuf = match &out {
        Some(d) => d.clone(),
        None => {
            tmp = tempfile::tempdir().map_err(|e| PyOSError::new_err(e.to_string()))?;
            tmp.path().to_path_buf()
        }
    };
    let cancel = AtomicBool::new(false);
    let progress = |_: Progress| {
        if cancel.load(Ordering::Relaxed) {
            resume_unwind(Box::new(Cancelled));
        }
    };
    let opts = SweepOptions {
        shard,
        resume: out.is_some(),
        threads,
        custom: None,
        progress: Some(&progress),
    };
    let start = Instant::now();
    let report = match interruptible(py, &cancel, || run_sweep(&def, &dir, &opts))? {
        Ok(r) => r.map_err(analysis_err)?,
        Err(()) => return Err(PyRuntimeError::new_err("sweep: interrupted")),
    };
    if out.is_some() && report.manifest.shard.is_none() {
        smcbench_report::write_sweep_maps(&dir, &def, &report.cells).map_err(analysis_err)?;
    }
    let cols = columns_of(py, &dir.join("results.csv"), &report.manifest, &numeric)?;
    // a swept bool key comes back as bools, as it was given
    for key in boolean {
        if let Some(col) = cols.get_item(key)? {
            cols.set_item(key, col.call_method1("__eq__", ("true",))?)?;
        }
    }
    let info = PyDict::new(py);
    info.set_item("ran", report.ran)?;
    info.set_item("already", report.already)?;
    info.set_item("seconds", report.seconds)?;
    info.set_item("wall_seconds", start.elapsed().as_secs_f64())?;
    info.set_item("threads", report.threads)?;
    info.set_item("cells", report.manifest.cells)?;
    info.set_item("items_total", report.manifest.items_total)?;
    info.set_item("items", report.manifest.items)?;
    info.set_item("out", out.map(|p| p.display().to_string()))?;
    Ok((cols, info))
}

// ---------------------------------------------------------------------------------------
// design, chatter

/// The design numbers of ES-SOSMC (`design --json`): derived bounds.
#[pyfunction]
#[pyo3(signature = (d_over_u=None, beta1=None, beta2=None, jhat_max=None, scenario=None))]
fn design<'py>(
    py: Python<'py>,
    d_over_u: Option<f64>,
    beta1: Option<f64>,
    beta2: Option<f64>,
    jhat_max: Option<f64>,
    scenario: Option<&PyScenario>,
) -> PyResult<Bound<'py, PyAny>> {
    let scenario = scenario.map(PyScenario::valid).transpose()?;
    let out = lib_design(&DesignRequest {
        ratio: d_over_u,
        scenario,
        beta1,
        beta2,
        jhat_max,
    })
    .map_err(|e| match e {
        // the library's `ratio` is this function's `d_over_u`
        smcbench_analysis::Error::Analysis(mut a) if a.name == "ratio" => {
            a.name = "d_over_u";
            analysis_err(smcbench_analysis::Error::Analysis(a))
        }
        e => analysis_err(e),
    })?;
    to_py(py, &out)
}

/// The harmonic balance of ES-SOSMC with an actuator lag (`chatter --json`).
#[pyfunction]
#[pyo3(signature = (beta1, beta2, lag, gain=None, amplitude=0.8, simulate=false))]
fn chatter<'py>(
    py: Python<'py>,
    beta1: f64,
    beta2: f64,
    lag: f64,
    gain: Option<f64>,
    amplitude: f64,
    simulate: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let gain = gain.unwrap_or(smcbench_core::paper::CHATTER_GAIN);
    let out = py
        .allow_threads(|| lib_chatter(beta1, beta2, lag, gain, amplitude, simulate))
        .map_err(analysis_err)?;
    to_py(py, &out)
}

// ---------------------------------------------------------------------------------------
// Controller

/// A built-in controller with the scenario's velocity estimator, for your own loops: feed
/// the measured error e = x_meas − x_r [m] at the sensor rate, get the control u_sm [V].
#[pyclass(name = "Controller", module = "smcbench")]
struct PyCtl {
    kind: ControllerKind,
    control: ControlLoop<AnyController>,
}

fn step_dict<'py>(py: Python<'py>, s: &Step) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("u_sm", s.u_sm)?;
    d.set_item("sigma", s.sigma)?;
    d.set_item("w", s.w)?;
    d.set_item("sigma_m", s.sigma_m)?;
    d.set_item("branch", s.branch.name())?;
    d.set_item("valid", s.valid)?;
    Ok(d)
}

#[pymethods]
impl PyCtl {
    /// `Controller("es-sosmc", scenario)`: the kind's law with the scenario's `[controller]`,
    /// `[surface]` and `[estimator]` sections (the default scenario when None).
    #[new]
    #[pyo3(signature = (kind="es-sosmc", scenario=None))]
    fn new(kind: &str, scenario: Option<&PyScenario>) -> PyResult<Self> {
        let kind = ControllerKind::parse(kind).ok_or_else(|| {
            PyValueError::new_err(format!("controller {kind}: allowed {}", controller_names()))
        })?;
        let vs = match scenario {
            Some(s) => s.valid()?,
            None => ValidScenario::paper_default(),
        };
        let control = kind
            .control_loop(vs.parts())
            .map_err(|e| scenario_err(ScenarioError::from_param(e)))?;
        Ok(Self { kind, control })
    }

    /// The kind's name.
    #[getter]
    fn kind(&self) -> &'static str {
        self.kind.name()
    }

    /// The output bound U [V].
    #[getter]
    fn amplitude(&self) -> f64 {
        self.control.controller().amplitude()
    }

    /// One sample of the measured error e [m]: a dict with u_sm [V], sigma [m], w [m/s],
    /// sigma_m [m], branch (str) and valid (bool).
    fn update<'py>(&mut self, py: Python<'py>, e: f64) -> PyResult<Bound<'py, PyDict>> {
        let s = self.control.update(e);
        step_dict(py, &s)
    }

    /// Every sample of a 1-D array of errors [m], from the current state: a dict of arrays
    /// keyed like `update` (float64; branch str; valid bool), equal to calling `update`
    /// per sample.
    fn run<'py>(
        &mut self,
        py: Python<'py>,
        errors: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let np = py.import("numpy")?;
        let a = np.call_method1("ascontiguousarray", (errors, "<f8"))?;
        let ndim: usize = a.getattr("ndim")?.extract()?;
        if ndim != 1 {
            return Err(PyValueError::new_err(format!(
                "errors: a {ndim}-D array: allowed a 1-D array"
            )));
        }
        let raw = a.call_method0("tobytes")?;
        let bytes = raw.downcast::<PyBytes>()?.as_bytes();
        let e: Vec<f64> = bytes
            .chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes")))
            .collect();
        let control = &mut self.control;
        let steps: Vec<Step> = py.allow_threads(|| e.iter().map(|&x| control.update(x)).collect());
        let d = PyDict::new(py);
        let col = |f: fn(&Step) -> f64| steps.iter().map(f).collect::<Vec<f64>>();
        d.set_item("u_sm", f64_array(py, &col(|s| s.u_sm))?)?;
        d.set_item("sigma", f64_array(py, &col(|s| s.sigma))?)?;
        d.set_item("w", f64_array(py, &col(|s| s.w))?)?;
        d.set_item("sigma_m", f64_array(py, &col(|s| s.sigma_m))?)?;
        let branch: Vec<&str> = steps.iter().map(|s| s.branch.name()).collect();
        d.set_item("branch", str_array(py, &branch)?)?;
        let valid: Vec<bool> = steps.iter().map(|s| s.valid).collect();
        d.set_item("valid", bool_array(py, &valid)?)?;
        Ok(d)
    }

    /// Back to the state before the first sample.
    fn reset(&mut self) {
        self.control.reset();
    }

    fn __repr__(&self) -> String {
        format!("Controller({:?})", self.kind.name())
    }
}

/// The names of the built-in controllers, in report order.
#[pyfunction]
fn controllers() -> Vec<&'static str> {
    ControllerKind::ALL.map(|k| k.name()).to_vec()
}

/// The metric registry: (name, unit, meaning) in the order of the summaries.
#[pyfunction]
fn metric_info() -> Vec<(&'static str, &'static str, &'static str)> {
    smcbench_sim::METRICS
        .iter()
        .map(|m| (m.name, m.unit, m.meaning))
        .collect()
}

#[pymodule]
fn _smcbench(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    let trace_columns: Vec<&str> = TRACE_COLUMNS.iter().map(|c| c.name).collect();
    m.add("TRACE_COLUMNS", trace_columns)?;
    m.add_class::<PyScenario>()?;
    m.add("ScenarioError", m.py().get_type::<PyScenarioError>())?;
    m.add_class::<PyCtl>()?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(compare, m)?)?;
    m.add_function(wrap_pyfunction!(sweep, m)?)?;
    m.add_function(wrap_pyfunction!(sweep_runs, m)?)?;
    m.add_function(wrap_pyfunction!(param_specs, m)?)?;
    m.add_function(wrap_pyfunction!(design, m)?)?;
    m.add_function(wrap_pyfunction!(chatter, m)?)?;
    m.add_function(wrap_pyfunction!(rig::replay, m)?)?;
    m.add_function(wrap_pyfunction!(rig::identify, m)?)?;
    m.add_class::<rig::PyIdentification>()?;
    m.add_function(wrap_pyfunction!(controllers, m)?)?;
    m.add_function(wrap_pyfunction!(metric_info, m)?)?;
    Ok(())
}
