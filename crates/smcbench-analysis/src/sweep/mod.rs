//! Sweeps as library calls: a checked grid over scenario keys × seeds ([`SweepDef`]), the
//! executor that appends one row per run to a resumable store ([`run_sweep`]), the per-cell
//! aggregation into `cells.csv` ([`finalize`]) and the merge of sharded outputs ([`merge`]).
//!
//! ```
//! use smcbench_analysis::sweep::{run_sweep, Param, SweepDef, SweepOptions};
//! use smcbench_sim::ValidScenario;
//!
//! let mut s = ValidScenario::paper_default().into_inner();
//! s.duration = 0.2;
//! s.metrics.steady_from = 0.1;
//! let params = vec![Param::parse("controller.beta2=0.0,0.1")?];
//! let def = SweepDef::new(&s.validate()?, params, 2)?;
//! let dir = tempfile::tempdir().unwrap();
//! let report = run_sweep(&def, dir.path(), &SweepOptions::default())?;
//! assert_eq!((report.ran, report.cells.len()), (4, 2));
//! # Ok::<(), smcbench_analysis::Error>(())
//! ```

mod grid;
mod rows;
mod store;

pub use grid::{
    metric_columns, shard_items, Param, Row, SweepDef, MAX_ITEMS, MAX_SEEDS, MAX_VALUES,
};
pub use store::{
    claim_sweep_dir, finalize, finalize_in_chunks, merge, merge_into, read_results, run_sweep,
    run_sweep_in, sweep_output, CellAgg, Manifest, MergeReport, PlantRecord, ResultRow, Shard,
    SweepOptions, SweepReport, SHARD_SPEC, SWEEP_FILES,
};
