//! `smcbench.Scenario`: a scenario with its origin and the keys set on it, validated and
//! located by the library's one rule.

use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use smcbench_sim::{ControllerKind, Provenance, Scenario, ValidScenario};

use crate::arrays::to_py;
use crate::conv;
use crate::errors::{json_err, scenario_err};

/// The arguments of `Scenario._restore`: JSON text, origin, overridden keys.
pub(crate) type Restore = (String, String, Vec<String>);

/// A scenario (docs/model.md §11): the plant, disturbance, sensor, estimator, surface,
/// controller, metric and integrator settings, in SI units (m, s, V, N, Hz).
///
/// Make one with `Scenario.default()` (the paper's experiment), `Scenario.from_toml(path)`
/// (a TOML file, partial files take the defaults; or a `summary.json`) or
/// `Scenario.from_dict(d)`; change keys with `.set("controller.beta1", 0.9)` (the keys of
/// `--set`). Values are range-checked by `.validate()` and by every call that runs it.
#[pyclass(name = "Scenario", module = "smcbench")]
#[derive(Clone)]
pub(crate) struct PyScenario {
    inner: Scenario,
    /// Where the scenario came from (named in error messages, as by the CLI).
    origin: String,
    /// The keys changed by `set`, located as `--set` in error messages.
    overridden: Vec<String>,
}

impl PyScenario {
    pub(crate) fn of(v: ValidScenario, origin: &str) -> Self {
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
    pub(crate) fn valid(&self) -> PyResult<ValidScenario> {
        let p = Provenance::new(&self.origin).with_set("--set", self.overridden.clone());
        self.inner.validate_and_locate(&p).map_err(scenario_err)
    }
}

/// The name of the custom controller that made the summary `json`, when one did: a run
/// summary marked `"custom": true`, or whose `controller` is no built-in kind (files made
/// before the mark), or a compare summary with such a name among its `controllers`. A custom
/// law (from Python) is not in the file, so the file cannot restore the run.
pub(crate) fn custom_controller(json: &serde_json::Value) -> Option<String> {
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
pub(crate) fn refuse_custom(json: &serde_json::Value, origin: &str) -> PyResult<()> {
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
