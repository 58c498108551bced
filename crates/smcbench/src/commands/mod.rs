//! The commands, one module each.

mod bench;
mod chatter;
pub mod compare;
mod config;
mod design;
mod run;
mod sweep;

use smcbench_sim::{ControllerKind, Scenario};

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
pub fn load_scenario(args: &ScenarioArgs) -> Result<Scenario> {
    let mut s = match &args.scenario {
        Some(path) => Scenario::load(path, &args.overrides)?,
        None => Scenario::from_toml(
            smcbench_sim::DEFAULT_SCENARIO,
            "default scenario",
            &args.overrides,
        )?,
    };
    if let Some(seed) = args.seed {
        s.seed = seed;
    }
    Ok(s)
}

/// Parses a controller name given with `flag`.
pub fn parse_controller(flag: &str, name: &str) -> Result<ControllerKind> {
    ControllerKind::parse(name.trim()).ok_or_else(|| {
        let all: Vec<&str> = ControllerKind::ALL.iter().map(|k| k.name()).collect();
        CliError::bad(format!(
            "{flag} {name}: unknown controller; allowed: {}",
            all.join(", ")
        ))
    })
}

/// Prints a JSON value as one object on stdout.
pub fn print_json(v: &impl serde::Serialize) -> Result<()> {
    let s = serde_json::to_string_pretty(v).map_err(|e| CliError::fail(e.to_string()))?;
    println!("{s}");
    Ok(())
}
