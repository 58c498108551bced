//! `run`: one closed-loop run, its summary and the trace's columns as numpy arrays; the
//! metric registry.

use std::panic::{catch_unwind, resume_unwind, AssertUnwindSafe};
use std::time::Instant;

use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use smcbench_analysis::contender::check_contenders;
use smcbench_sim::{trace_values, Engine, Observer, Sample, TRACE_COLUMNS, TRACE_TAIL};

use crate::arrays::{bool_array, f64_array, str_array, to_py, u64_array};
use crate::cancel::{Cancelled, Watch};
use crate::contender::{contender_of, Failure, PyContender};
use crate::conv;
use crate::errors::{analysis_err, scenario_err};
use crate::plant::plant_of;
use crate::scenario::PyScenario;

/// The trace columns (those of trace.csv) plus a signal watch.
#[derive(Default)]
pub(crate) struct Columns {
    keep: bool,
    cols: [Vec<f64>; TRACE_COLUMNS.len()],
    branch: Vec<&'static str>,
    updated: Vec<bool>,
    watch: Watch,
}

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
        self.watch.at(s.k);
    }
}

/// One closed-loop run: returns the summary as JSON text (the object of `run --json`) and,
/// with `trace`, the columns of trace.csv as numpy arrays.
#[pyfunction]
#[pyo3(signature = (scenario, controller=None, seed=None, trace=true, plant=None))]
pub(crate) fn run<'py>(
    py: Python<'py>,
    scenario: &PyScenario,
    controller: Option<&Bound<'py, PyAny>>,
    seed: Option<&Bound<'py, PyAny>>,
    trace: bool,
    plant: Option<&Bound<'py, PyAny>>,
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
    let plant = match plant {
        Some(p) if !p.is_none() => Some(
            plant_of(p, &failure)?
                .custom()
                .build(&vs)
                .map_err(scenario_err)?,
        ),
        _ => None,
    };
    // a custom law's name: the one check of compare's contenders
    if let PyContender::Python { name, f } = &contender {
        check_contenders(&[failure.contender(name, f)]).map_err(analysis_err)?;
    }
    let n = vs.samples() as usize;
    let mut obs = Columns {
        keep: trace,
        watch: Watch {
            failed: Some(failure.failed.clone()),
            signal: None,
        },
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
            let mut engine = Engine::new(&vs, *kind).map_err(scenario_err)?;
            if let Some(p) = plant {
                engine = engine.with_plant(p).map_err(scenario_err)?;
            }
            py.allow_threads(|| catch_unwind(AssertUnwindSafe(|| engine.summarize(seed, &mut obs))))
        }
        PyContender::Python { name, f } => {
            let c = failure.controller(name, f, &vs).map_err(scenario_err)?;
            let mut engine = Engine::custom(&vs, name, c).map_err(scenario_err)?;
            if let Some(p) = plant {
                engine = engine.custom_on_plant(p).map_err(scenario_err)?;
            }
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
            if let Some(e) = obs.watch.signal.take() {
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

/// The metric registry: (name, unit, meaning) in the order of the summaries.
#[pyfunction]
pub(crate) fn metric_info() -> Vec<(&'static str, &'static str, &'static str)> {
    smcbench_sim::METRICS
        .iter()
        .map(|m| (m.name, m.unit, m.meaning))
        .collect()
}
