//! The commands, one module each: parse flags, call the library, draw and print.

mod bench;
mod chatter;
mod compare;
mod config;
mod design;
mod run;
mod sweep;

use std::io::{IsTerminal, Write};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use smcbench_sim::{Scenario, ValidScenario};

use crate::cli::{Cli, Command, ScenarioArgs};
use crate::error::{CliError, Result};

/// Runs the command of `cli`.
pub fn dispatch(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Config(a) => config::run(a),
        Command::Run(a) => run::run(a),
        Command::Compare(a) => compare::run(a),
        Command::Design(a) => design::run(a),
        Command::Chatter(a) => chatter::run(a),
        Command::Sweep(a) => sweep::run(a),
        Command::Merge(a) => sweep::merge(a),
        Command::Bench(a) => bench::run(a),
    }
}

/// Loads the scenario of `args` (file or embedded default), applies overrides and the seed.
pub fn load_scenario(args: &ScenarioArgs) -> Result<ValidScenario> {
    let mut s = match &args.scenario {
        Some(path) => Scenario::load(path, &args.overrides)?,
        None => Scenario::from_toml(
            smcbench_sim::DEFAULT_SCENARIO,
            "default scenario",
            &args.overrides,
        )?,
    };
    if let Some(seed) = args.seed {
        s.set_seed(seed);
    }
    Ok(s)
}

/// Writes `text` to stdout as is: every command's output goes through here (never
/// `println!`, which panics when stdout fails). A reader that closed the pipe
/// (`smcbench config | head -1`) ends the command quietly with exit 0; any other failure
/// (a full disk, `> /dev/full`) is exit 1 with one line naming stdout.
pub fn print_out(text: &str) -> Result<()> {
    let mut out = std::io::stdout().lock();
    out.write_all(text.as_bytes())
        .and_then(|()| out.flush())
        .map_err(stdout_error)
}

/// The error of a failed write to stdout (see [`print_out`]).
pub fn stdout_error(e: std::io::Error) -> CliError {
    if e.kind() == std::io::ErrorKind::BrokenPipe {
        CliError::closed_stdout()
    } else {
        CliError::fail(format!("cannot write to stdout: {e}"))
    }
}

/// Prints a JSON value as one object on stdout.
pub fn print_json(v: &impl serde::Serialize) -> Result<()> {
    let mut s = serde_json::to_string_pretty(v).map_err(|e| CliError::fail(e.to_string()))?;
    s.push('\n');
    print_out(&s)
}

/// A progress bar on stderr when it is a terminal, hidden otherwise.
pub fn progress_bar(template: &str) -> ProgressBar {
    let bar = if std::io::stderr().is_terminal() {
        ProgressBar::with_draw_target(Some(0), ProgressDrawTarget::stderr())
    } else {
        ProgressBar::hidden()
    };
    if let Ok(style) = ProgressStyle::with_template(template) {
        bar.set_style(style.progress_chars("=> "));
    }
    bar
}

/// The library's progress callback driving `bar` (its message is the phase).
pub fn drive(bar: &ProgressBar) -> impl Fn(smcbench_analysis::Progress) + Sync + '_ {
    move |p| {
        if bar.length() != Some(p.total) || bar.message() != p.phase {
            bar.set_length(p.total);
            bar.set_message(p.phase.to_string());
            bar.reset();
        }
        bar.set_position(p.done);
    }
}
