//! The CLI's integration tests, as one test binary: each module is one command or one class
//! of guarantee, tested as a user runs it (the binary under `CARGO_BIN_EXE_smcbench`) or, for
//! the heavy lifting, through the library in process. One binary links the tree once.
//!
//! Run one module with `cargo test -p smcbench --test cli <module>::`, for example
//! `cargo test -p smcbench --test cli rig::`.

mod common;

mod compare;
mod design;
mod docs;
mod escaping;
mod existence;
mod hardening_cli;
mod hardening_numerics;
mod hardening_sweep;
#[cfg(unix)]
mod in_the_loop;
mod library;
mod messages;
#[cfg(unix)]
mod outputs;
mod rig;
mod roundtrip;
mod run;
mod sweep;
mod sweep_rows;
mod terminal;
mod tuner;
