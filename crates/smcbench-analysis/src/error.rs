//! The error of the orchestration calls (compare, sweep, design): bad input, or a failure to
//! read or write a file. Skins map [`Error::is_bad_input`] to their convention (the CLI's exit
//! code 2, Python's `ValueError`).

use std::path::Path;

use smcbench_sim::scenario::Esc;
use smcbench_sim::ScenarioError;

use crate::arg::Message;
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
    /// A bad argument (an empty or repeated list, a value a call cannot use), in a message
    /// that names the library's arguments; each skin renders it with its own spelling of them
    /// (the CLI's flags, Python's keywords: [`Message::render`]).
    #[error("{0}")]
    Argument(Message),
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

    /// A bad argument, in a message that names it ([`crate::message!`]).
    pub fn argument(message: Message) -> Self {
        Self::Argument(message)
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
            Self::Scenario(_) | Self::Analysis(_) | Self::Argument(_) | Self::Input(_)
        )
    }
}

/// The result of an orchestration call.
pub type Result<T> = std::result::Result<T, Error>;
