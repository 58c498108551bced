//! `design` and `chatter`: the design numbers.

use pyo3::prelude::*;

use crate::arrays::to_py;
use crate::errors::analysis_err;
use crate::scenario::PyScenario;
use smcbench_analysis::evaluate::{chatter as lib_chatter, design as lib_design, DesignRequest};

/// The design numbers of ES-SOSMC (`design --json`): derived bounds.
#[pyfunction]
#[pyo3(signature = (d_over_u=None, beta1=None, beta2=None, jhat_max=None, scenario=None))]
pub(crate) fn design<'py>(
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
pub(crate) fn chatter<'py>(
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
