//! From the rig: read measured experiments ([`mod@log`]), check that they fit their scenario
//! ([`mod@check`]), replay them with the simulator's metrics beside a simulated run
//! ([`mod@replay`]), and identify the plant's parameters from them ([`mod@identify`]).

pub mod check;
pub mod identify;
pub mod log;
pub mod replay;

pub use check::{check_log, Levels, Warning, WarningKind};
pub use identify::{
    identify, identify_with_progress, Estimate, Feedforward, Fit, Identification, IdentifyOptions,
    Refusal, Written,
};
pub use log::{parse_columns, parse_scales, ControlSignal, Log, LogFormat};
pub use replay::{replay, Replay, ReplaySummary, ReplayedLog};
