//! `sweep`, `sweep_runs`, `param_specs`: grids over scenario keys × seeds.

use std::panic::resume_unwind;
use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;
use std::time::Instant;

use pyo3::exceptions::{PyOSError, PyRuntimeError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use smcbench_analysis::sweep::{run_sweep, SweepDef, SweepOptions};
use smcbench_analysis::Progress;

use crate::arrays::{bool_array, f64_array, str_array, u64_array};
use crate::cancel::{interruptible, Cancelled};
use crate::contender::Failure;
use crate::conv;
use crate::errors::analysis_err;
use crate::plant::plant_of;
use crate::scenario::PyScenario;

/// The rows of results.csv read back by the library's one checked reader
/// (`smcbench_analysis::sweep::read_results`: every value checked against the manifest and
/// the cell's scenario, a bad row refused naming its line and column), sorted by (cell, seed),
/// as a dict of numpy arrays: cell and seed as integers, the parameters as numbers when
/// every value of their definition is one (else text), controller and error as text,
/// admissible as booleans, the metrics as floats (NaN where undefined).
pub(crate) fn columns_of<'py>(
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
pub(crate) fn sweep_def(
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
pub(crate) fn sweep_runs(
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
pub(crate) fn param_specs(params: &Bound<'_, PyAny>) -> PyResult<Vec<String>> {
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
#[pyo3(signature = (scenario, params, seeds=None, out=None, shard=None, threads=None, plant=None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn sweep<'py>(
    py: Python<'py>,
    scenario: &PyScenario,
    params: &Bound<'py, PyAny>,
    seeds: Option<&Bound<'py, PyAny>>,
    out: Option<&Bound<'py, PyAny>>,
    shard: Option<&Bound<'py, PyAny>>,
    threads: Option<&Bound<'py, PyAny>>,
    plant: Option<&Bound<'py, PyAny>>,
) -> PyResult<(Bound<'py, PyDict>, Bound<'py, PyDict>)> {
    let failure = Failure::default();
    let plant = match plant {
        Some(p) if !p.is_none() => Some(plant_of(p, &failure)?.custom()),
        _ => None,
    };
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
    // Ctrl-C raises the Python plant's flag too: its runs stop at their next step
    let cancel = &*failure.failed;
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
        plant: plant.as_ref(),
        progress: Some(&progress),
    };
    let start = Instant::now();
    let report = interruptible(py, cancel, || run_sweep(&def, &dir, &opts))?;
    if let Some(e) = failure.take() {
        return Err(e);
    }
    let report = match report {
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
