//! The error of the orchestration calls (compare, sweep, design): bad input, or a failure to
//! read or write a file. Skins map [`Error::is_bad_input`] to their convention (the CLI's exit
//! code 2, Python's `ValueError`).

use std::path::Path;

use smcbench_sim::scenario::Esc;
use smcbench_sim::ScenarioError;

use crate::AnalysisError;

/// Why an orchestration call failed.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A scenario value, file or override was rejected.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// A design input out of range.
    #[error("{0}")]
    Analysis(#[from] AnalysisError),
    /// A bad argument that is not a number out of range (an empty or repeated list), named
    /// as the library's argument; the CLI names its flag instead.
    #[error("{name}: {}", Esc(message))]
    Argument {
        /// The argument's name (`controllers`).
        name: &'static str,
        /// What is wrong with it.
        message: String,
    },
    /// Any other bad input (an option, a grid, a file's content), with its message.
    #[error("{}", Esc(.0))]
    Input(String),
    /// Reading or writing a file failed.
    #[error("{}: {}", Esc(path), Esc(message))]
    Io {
        /// The file or directory.
        path: String,
        /// What went wrong.
        message: String,
    },
    /// Anything else.
    #[error("{}", Esc(.0))]
    Failed(String),
}

impl Error {
    /// Bad input (exit code 2 on the command line).
    pub fn input(message: impl Into<String>) -> Self {
        Self::Input(message.into())
    }

    /// An I/O failure on `path`.
    pub fn io(path: &Path, e: impl std::fmt::Display) -> Self {
        Self::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        }
    }

    /// Whether the input was at fault (rather than the machine).
    pub fn is_bad_input(&self) -> bool {
        matches!(
            self,
            Self::Scenario(_) | Self::Analysis(_) | Self::Argument { .. } | Self::Input(_)
        )
    }
}

/// The result of an orchestration call.
pub type Result<T> = std::result::Result<T, Error>;
