//! Command-line definitions (SPEC §12).

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand};

/// Design, simulate and benchmark second-order sliding-mode controllers.
#[derive(Debug, Parser)]
#[command(name = "smcbench", version, about, propagate_version = true)]
pub struct Cli {
    /// The command.
    #[command(subcommand)]
    pub command: Command,
}

/// The commands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Print the default scenario (the paper's experiment) as TOML.
    Config(ConfigArgs),
    /// Simulate one closed-loop run and summarize it.
    Run(RunArgs),
    /// The paper's benchmark: TSM vs ES-SOSMC on the same noise, with figures and a report.
    Compare(CompareArgs),
}

/// Where a scenario comes from and how it is changed.
#[derive(Debug, Args, Clone)]
pub struct ScenarioArgs {
    /// Scenario file (TOML); the embedded default when absent.
    #[arg(long, value_name = "FILE")]
    pub scenario: Option<PathBuf>,
    /// Override any scenario key: `--set section.key=value` (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub overrides: Vec<String>,
    /// Seed of every random stream (overrides the scenario's `seed`).
    #[arg(long)]
    pub seed: Option<u64>,
}

/// `smcbench config`.
#[derive(Debug, Args)]
pub struct ConfigArgs {
    /// Print the scenario after loading FILE and applying the overrides instead.
    #[command(flatten)]
    pub scenario: ScenarioArgs,
}

/// `smcbench run`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// The scenario.
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Controller: tsm, sosmc or es-sosmc (overrides the scenario's controller.kind).
    #[arg(long)]
    pub controller: Option<String>,
    /// Write trace.csv and summary.json to DIR.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Print exactly the summary as one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

/// `smcbench compare`.
#[derive(Debug, Args)]
pub struct CompareArgs {
    /// The scenario.
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Repeat over N seeds (seed, seed+1, …) in parallel and report statistics.
    #[arg(long, default_value_t = 1)]
    pub seeds: u64,
    /// Output directory for summary.json, traces, figures and report.html.
    #[arg(long, value_name = "DIR", default_value = "smcbench-out")]
    pub out: PathBuf,
    /// Print exactly the summary as one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
    /// Skip the robustness variants of the report (noise off, load, 100 Hz filter).
    #[arg(long)]
    pub no_robustness: bool,
}
