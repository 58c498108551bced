//! The CLI's error: a message and an exit code (2 bad input, 3 a diverged simulation, 1 other
//! failure).

use std::fmt;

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
        "--{} = {} is out of range: allowed {}",
        e.name.replace('_', "-"),
        smcbench_analysis::fmt::compact(e.value),
        e.allowed
    )
}

impl From<smcbench_analysis::Error> for CliError {
    fn from(e: smcbench_analysis::Error) -> Self {
        match &e {
            smcbench_analysis::Error::Analysis(a) => return Self::bad(flag_error(a)),
            smcbench_analysis::Error::Argument { name, message } => {
                return Self::bad(format!(
                    "--{}: {}",
                    name.replace('_', "-"),
                    smcbench_analysis::fmt::Esc(message)
                ));
            }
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
}
