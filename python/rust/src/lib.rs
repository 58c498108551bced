//! `smcbench._smcbench`: the extension module behind `import smcbench`.
//!
//! Every call goes through the same library functions as the command line (smcbench-sim,
//! smcbench-analysis), so numbers are bit-identical to the CLI's. Long calls release the GIL
//! and can be interrupted with Ctrl-C; bad input raises `ValueError` with the CLI's message.

//!
//! One module per concept: [`scenario`] (`Scenario`), [`run`], [`compare`], [`sweep`],
//! [`design`], [`rig`] (replay, identify), [`controller`] (`Controller`, stepped from
//! Python), [`contender`] (Python controllers), [`conv`] (every argument in), [`arrays`]
//! (every result out), [`errors`] (how each error is raised) and [`cancel`] (Ctrl-C).

mod arrays;
mod cancel;
mod compare;
mod contender;
mod controller;
mod conv;
mod design;
mod errors;
mod plant;
mod rig;
mod run;
mod scenario;
mod sweep;

/// The extension module: its functions, classes and constants, declared in one place.
#[pyo3::pymodule]
mod _smcbench {
    use pyo3::prelude::*;

    #[pymodule_export]
    use crate::compare::compare;
    #[pymodule_export]
    use crate::controller::{controllers, PyCtl};
    #[pymodule_export]
    use crate::design::{chatter, design};
    #[pymodule_export]
    use crate::plant::check_plant;
    #[pymodule_export]
    use crate::rig::{identify, replay, PyIdentification};
    #[pymodule_export]
    use crate::run::{metric_info, run};
    #[pymodule_export]
    use crate::scenario::PyScenario;
    #[pymodule_export]
    use crate::sweep::{param_specs, sweep, sweep_runs};

    #[pymodule_init]
    fn init(m: &Bound<'_, PyModule>) -> PyResult<()> {
        m.add("__version__", env!("CARGO_PKG_VERSION"))?;
        let names: Vec<&str> = smcbench_sim::TRACE_COLUMNS.iter().map(|c| c.name).collect();
        m.add("TRACE_COLUMNS", names)?;
        m.add(
            "ScenarioError",
            m.py().get_type::<crate::errors::PyScenarioError>(),
        )?;
        Ok(())
    }
}
