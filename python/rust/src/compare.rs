//! `compare`: the benchmark of several controllers over seeds, with the findings.

use std::panic::resume_unwind;
use std::sync::atomic::Ordering;

use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;

use smcbench_analysis::compare::{compare_on, CompareOptions};
use smcbench_analysis::{Contender, Progress};

use crate::arrays::to_py;
use crate::cancel::{interruptible, Cancelled};
use crate::contender::{contender_of, Failure, PyContender};
use crate::conv;
use crate::errors::analysis_err;
use crate::plant::plant_of;
use crate::scenario::PyScenario;

/// The paper's benchmark (`compare`): the object of `compare --json`.
#[pyfunction]
#[pyo3(signature = (scenario, controllers, seeds=None, robustness=true, threads=None, plant=None))]
pub(crate) fn compare<'py>(
    py: Python<'py>,
    scenario: &PyScenario,
    controllers: &Bound<'_, PyAny>,
    seeds: Option<&Bound<'_, PyAny>>,
    robustness: bool,
    threads: Option<&Bound<'_, PyAny>>,
    plant: Option<&Bound<'_, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let controllers = conv::seq_of(controllers, "controllers")?;
    let seeds = match seeds {
        Some(s) => conv::count_of(s, "seeds", 0, u64::MAX)?,
        None => 1,
    };
    let threads = conv::threads_of(threads)?;
    let vs = scenario.valid()?;
    let failure = Failure::default();
    let plant = match plant {
        Some(p) if !p.is_none() => Some(plant_of(p, &failure)?.custom()),
        _ => None,
    };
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
    let out = interruptible(py, cancel, || {
        compare_on(&vs, plant.as_ref(), &contenders, &opts)
    })?;
    if let Some(e) = failure.take() {
        return Err(e);
    }
    match out {
        Ok(r) => to_py(py, &r.map_err(analysis_err)?.summary),
        Err(()) => Err(PyRuntimeError::new_err("compare: interrupted")),
    }
}
