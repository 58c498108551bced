//! The analysis crate's integration tests, as one test binary (one link): abort through the
//! progress callback, batched = single runs, identify on synthetic and example logs, and the
//! typed reader of sweep rows, user plants through compare and sweep.
//!
//! Run one module with `cargo test -p smcbench-analysis --test analysis <module>::`.

mod synthetic;

mod abort;
mod batched;
mod identify;
mod no_flags;
mod plants;
mod sweep_rows;
