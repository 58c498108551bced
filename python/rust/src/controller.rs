//! `smcbench.Controller`: one built-in law stepped from Python, sample by sample; the names
//! of the built-in controllers.

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};

use crate::arrays::{bool_array, f64_array, str_array};
use crate::contender::controller_names;
use crate::errors::scenario_err;
use crate::scenario::PyScenario;
use smcbench_core::{AnyController, ControlLoop, Controller as CoreController, Step};
use smcbench_sim::{ControllerKind, ScenarioError, ValidScenario};

/// A built-in controller with the scenario's velocity estimator, for your own loops: feed
/// the measured error e = x_meas − x_r [m] at the sensor rate, get the control u_sm [V].
#[pyclass(name = "Controller", module = "smcbench")]
pub(crate) struct PyCtl {
    kind: ControllerKind,
    control: ControlLoop<AnyController>,
}

pub(crate) fn step_dict<'py>(py: Python<'py>, s: &Step) -> PyResult<Bound<'py, PyDict>> {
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
pub(crate) fn controllers() -> Vec<&'static str> {
    ControllerKind::ALL.map(|k| k.name()).to_vec()
}
