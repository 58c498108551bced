//! From the rig: read measured experiments ([`mod@log`]), replay them with the simulator's
//! metrics beside a simulated run ([`mod@replay`]), and identify the plant's parameters from
//! them ([`mod@identify`]).

pub mod identify;
pub mod log;
pub mod replay;

pub use identify::{identify, Estimate, Fit, Identification, IdentifyOptions};
pub use log::{ControlSignal, Log, LogFormat};
pub use replay::{replay, Replay, ReplaySummary, ReplayedLog};
