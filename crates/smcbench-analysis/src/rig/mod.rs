//! From the rig: read measured experiments ([`mod@log`]), replay them with the simulator's
//! metrics beside a simulated run ([`mod@replay`]), and identify the plant's parameters from
//! them.

pub mod log;
pub mod replay;

pub use log::{ControlSignal, Log, LogFormat};
pub use replay::{replay, Replay, ReplaySummary, ReplayedLog};
