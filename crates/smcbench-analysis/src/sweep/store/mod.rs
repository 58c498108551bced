//! The sweep's files in its output directory:
//! - `manifest.json`: the sweep definition, base scenario, seeds, shard and tool version,
//!   written before the first run; a resume checks that it matches.
//! - `results.csv`: one row per (cell, seed), appended as runs finish, each row with one write
//!   system call, so a sweep killed at any moment leaves only complete rows (a torn last line
//!   after a machine crash is cut off on resume).
//! - `cells.csv`: per-cell counts (runs, errors, settled and, as its last column, diverged)
//!   and the mean, std and 95 % CI of every metric over the cell's completed runs (a
//!   diverged run is left out; only `diverged_at` is averaged over the diverged ones),
//!   written atomically at the end. A cell without a completed run has empty means.
//!
//! Every row read back (resume, finalize, merge, Python) goes through one checked reader
//! ([`read_results`]; the rules are in `sweep/rows.rs`).
//!
//! One file each: [`shard`](self) (`shard.rs`), `manifest.rs`, `results.rs` (the rows and
//! their reader), `run.rs` (claiming the directory, resume, the runs), `cells.rs` (the
//! aggregation) and `merge.rs`.

mod cells;
mod manifest;
mod merge;
mod results;
mod run;
mod shard;

pub use cells::{finalize, finalize_in_chunks, CellAgg};
pub use manifest::{Manifest, PlantRecord};
pub use merge::{merge, merge_into, MergeReport};
pub use results::{read_results, ResultRow};
pub use run::{
    claim_sweep_dir, run_sweep, run_sweep_in, sweep_output, SweepOptions, SweepReport, SWEEP_FILES,
};
pub use shard::{Shard, SHARD_SPEC};
