//! The CLI's error: a message and an exit code (2 bad input, 3 a diverged simulation, 1 other
//! failure).

use std::fmt;

use smcbench_analysis::arg::{Arg, Message};
use smcbench_sim::ScenarioError;

/// An error that ends a command.
#[derive(Debug)]
pub struct CliError {
    code: u8,
    message: String,
}

impl CliError {
    /// Bad input: exit code 2.
    pub fn bad(message: impl Into<String>) -> Self {
        Self {
            code: 2,
            message: message.into(),
        }
    }

    /// Any other failure: exit code 1.
    pub fn fail(message: impl Into<String>) -> Self {
        Self {
            code: 1,
            message: message.into(),
        }
    }

    /// A simulation that diverged (its state went non-finite): exit code 3.
    pub fn diverged(message: impl Into<String>) -> Self {
        Self {
            code: 3,
            message: message.into(),
        }
    }

    /// Stdout was closed by its reader (`smcbench … | head`): the command ends quietly with
    /// exit code 0, as a filter does.
    pub fn closed_stdout() -> Self {
        Self {
            code: 0,
            message: String::new(),
        }
    }

    /// The exit code.
    pub fn code(&self) -> u8 {
        self.code
    }
}

impl fmt::Display for CliError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl From<ScenarioError> for CliError {
    fn from(e: ScenarioError) -> Self {
        Self::bad(e.to_string())
    }
}

/// An analysis input out of range, named by its flag as clap spells it (`--jhat-max`): the
/// library names the input (`jhat_max`), the CLI composes the flag.
pub fn flag_error(e: &smcbench_analysis::AnalysisError) -> String {
    format!(
        "{} = {} is out of range: allowed {}",
        flag(e.name),
        smcbench_analysis::fmt::compact(e.value),
        e.allowed
    )
}

/// The flag of the library argument `name` (`refine_window` → `--refine-window`): clap's
/// spelling of a field name, which a test holds for every [`Arg`].
pub fn flag(name: &str) -> String {
    format!("--{}", name.replace('_', "-"))
}

/// A library message with each argument spelled as its flag: `--window 0.01 s …`,
/// `… use --window >= 0.05 s`.
pub fn flag_text(m: &Message) -> String {
    m.render(|a: Arg, v| match v {
        Some(v) => format!("{} {v}", flag(a.name())),
        None => flag(a.name()),
    })
}

impl From<smcbench_analysis::Error> for CliError {
    fn from(e: smcbench_analysis::Error) -> Self {
        match &e {
            smcbench_analysis::Error::Analysis(a) => return Self::bad(flag_error(a)),
            smcbench_analysis::Error::Argument(m) => return Self::bad(flag_text(m)),
            _ => {}
        }
        if e.is_bad_input() {
            Self::bad(e.to_string())
        } else {
            Self::fail(e.to_string())
        }
    }
}

impl From<std::io::Error> for CliError {
    fn from(e: std::io::Error) -> Self {
        Self::fail(e.to_string())
    }
}

/// The result of a command.
pub type Result<T> = std::result::Result<T, CliError>;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_analysis_input_is_named_by_its_clap_flag() {
        let e = smcbench_analysis::AnalysisError::new("jhat_max", -1.0, "(0, inf)");
        // the library names the input, never a flag
        let lib = smcbench_analysis::Error::Analysis(e.clone()).to_string();
        assert_eq!(lib, "jhat_max = -1 is out of range: allowed (0, inf)");
        let cli = CliError::from(smcbench_analysis::Error::Analysis(e)).to_string();
        assert_eq!(cli, "--jhat-max = -1 is out of range: allowed (0, inf)");
        // and clap spells the flag so
        use clap::CommandFactory;
        let cmd = crate::cli::Cli::command();
        let design = cmd.find_subcommand("design").expect("design");
        assert!(design
            .get_arguments()
            .any(|a| a.get_long() == Some("jhat-max")));
    }

    /// Every long flag of every subcommand.
    fn longs() -> Vec<String> {
        use clap::CommandFactory;
        let cmd = crate::cli::Cli::command();
        let mut out = Vec::new();
        for sub in cmd.get_subcommands() {
            out.extend(
                sub.get_arguments()
                    .filter_map(|a| a.get_long())
                    .map(|l| format!("--{l}")),
            );
        }
        out
    }

    #[test]
    fn every_library_argument_is_a_flag_the_cli_has() {
        let longs = longs();
        for a in Arg::ALL {
            assert!(
                longs.contains(&flag(a.name())),
                "{a:?}: no {} flag",
                flag(a.name())
            );
        }
    }

    #[test]
    fn a_library_argument_error_is_spelled_with_flags() {
        let m = smcbench_analysis::message![
            (Arg::RefineWindow, "0.01 s"),
            " is too short; use ",
            Arg::RefineWindow,
            " >= 0.1 s"
        ];
        // the library names its argument, never a flag
        let lib = smcbench_analysis::Error::argument(m.clone()).to_string();
        assert_eq!(
            lib,
            "refine_window = 0.01 s is too short; use refine_window >= 0.1 s"
        );
        let cli = CliError::from(smcbench_analysis::Error::argument(m)).to_string();
        assert_eq!(
            cli,
            "--refine-window 0.01 s is too short; use --refine-window >= 0.1 s"
        );
    }
}
