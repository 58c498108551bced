//! The commands, one module each: parse flags, call the library, draw and print.

mod bench;
mod chatter;
mod compare;
mod config;
mod design;
mod run;
mod sweep;

use std::io::IsTerminal;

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

/// Prints a JSON value as one object on stdout.
pub fn print_json(v: &impl serde::Serialize) -> Result<()> {
    let s = serde_json::to_string_pretty(v).map_err(|e| CliError::fail(e.to_string()))?;
    println!("{s}");
    Ok(())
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
