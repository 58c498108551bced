//! Command-line definitions (docs/model.md §12).

use std::path::PathBuf;

use clap::builder::PossibleValue;
use clap::{Args, Parser, Subcommand, ValueEnum};
use smcbench_analysis::rig::identify::Held;
use smcbench_analysis::sweep::{Param, Shard};
use smcbench_sim::ControllerKind;

/// A built-in controller as a flag value (`--controller`, `--controllers`): the names and
/// their help come from [`ControllerKind`], the one place that defines them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ControllerArg(pub ControllerKind);

/// Every kind of [`ControllerKind::ALL`], in its order: generated, so a new kind is a flag
/// value without an edit here.
const CONTROLLER_ARGS: [ControllerArg; ControllerKind::ALL.len()] = {
    let mut out = [ControllerArg(ControllerKind::ALL[0]); ControllerKind::ALL.len()];
    let mut i = 1;
    while i < out.len() {
        out[i] = ControllerArg(ControllerKind::ALL[i]);
        i += 1;
    }
    out
};

impl ValueEnum for ControllerArg {
    fn value_variants<'a>() -> &'a [Self] {
        &CONTROLLER_ARGS
    }

    fn to_possible_value(&self) -> Option<PossibleValue> {
        Some(PossibleValue::new(self.0.name()).help(self.0.description()))
    }
}

/// The candidates of `--cogging-period-search MIN:MAX:N`, parsed where the flag is read.
#[derive(Clone, Debug, PartialEq)]
pub struct PeriodSearch(pub Vec<f64>);

fn parse_period_search(spec: &str) -> Result<PeriodSearch, String> {
    // clap names the flag and the value: the message is the reason alone
    let bad = || "expected MIN:MAX:N with 0 < MIN < MAX [m] and 2 <= N <= 100".to_string();
    let [lo, hi, n] = spec.split(':').collect::<Vec<_>>()[..] else {
        return Err(bad());
    };
    let lo: f64 = lo.parse().map_err(|_| bad())?;
    let hi: f64 = hi.parse().map_err(|_| bad())?;
    let n: usize = n.parse().map_err(|_| bad())?;
    smcbench_analysis::rig::identify::period_grid(lo, hi, n)
        .map(PeriodSearch)
        .ok_or_else(bad)
}

fn parse_shard(s: &str) -> Result<Shard, String> {
    // clap names the flag and the value: the message is the reason alone
    s.parse::<Shard>()
        .map_err(|_| smcbench_analysis::sweep::SHARD_SPEC.to_string())
}

/// A `--param` spec as the library's grid axis (clap names the flag and the value: the
/// message is the reason alone).
fn parse_param(s: &str) -> Result<Param, String> {
    Param::parse(s).map_err(|e| match e {
        smcbench_sim::ScenarioError::Parse { message, .. } => message,
        smcbench_sim::ScenarioError::Invalid {
            key,
            value,
            allowed,
            ..
        } => format!("{key} = {value} is out of range: allowed {allowed}"),
        other => other.to_string(),
    })
}

/// `--columns`, parsed: (signal, column name) pairs.
#[derive(Debug, Clone, PartialEq)]
pub struct Columns(pub Vec<(String, String)>);

/// `--scale`, parsed: (signal, factor) pairs.
#[derive(Debug, Clone, PartialEq)]
pub struct Scales(pub Vec<(String, f64)>);

fn parse_columns(s: &str) -> Result<Columns, String> {
    smcbench_analysis::rig::parse_columns(s).map(Columns)
}

fn parse_scales(s: &str) -> Result<Scales, String> {
    smcbench_analysis::rig::parse_scales(s).map(Scales)
}

/// Design, simulate and benchmark second-order sliding-mode controllers.
#[derive(Debug, Parser)]
#[command(
    name = "smcbench",
    version,
    about,
    propagate_version = true,
    arg_required_else_help = true
)]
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
    /// Design numbers: admissibility, cycle bounds, costs J and Ĵ, the optimal β₂ (derived bounds).
    Design(DesignArgs),
    /// Chattering by harmonic balance (eq. (26)–(27)), optionally checked by simulation.
    Chatter(ChatterArgs),
    /// A grid over scenario keys × seeds, in parallel, resumable and shardable.
    Sweep(SweepArgs),
    /// Combine the outputs of sharded sweeps, checking that nothing is missing or doubled.
    Merge(MergeArgs),
    /// Measure run time, Monte Carlo throughput, controller step time and integrator accuracy.
    Bench(BenchArgs),
    /// Replay measured experiment logs: their metrics, the findings, experiment vs simulation.
    Replay(ReplayArgs),
    /// Identify the voice-coil parameters from measured logs (output-error least squares).
    Identify(IdentifyArgs),
    /// The interactive tuner: one self-contained HTML page (the simulator compiled to
    /// WebAssembly, inlined) that reruns the benchmark live as sliders move.
    Tuner(TunerArgs),
    /// Processor in the loop: the simulated plant closes the loop with a firmware running
    /// the f32 controller on an emulated Cortex-M4F (QEMU), sample by sample over its UART.
    Pil(PilArgs),
    /// The digital twin: the scenario's simulated plant, sensor and noise on a Unix socket,
    /// stepped by a real-time runner's reads and writes (smcbench-rt --twin), for one run.
    Twin(TwinArgs),
}

/// `smcbench twin`.
#[derive(Debug, Args)]
pub struct TwinArgs {
    /// The scenario (plant, sensor, noise, seed).
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// The Unix socket to listen on (created; a stale socket there is replaced, any other
    /// file is refused).
    #[arg(long, value_name = "PATH")]
    pub socket: PathBuf,
    /// Write the twin's record of what it received (twin.json) to FILE.
    #[arg(long, value_name = "FILE")]
    pub record: Option<PathBuf>,
    /// Print exactly the record as one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
    /// Inject a fault to test a runner's stop paths: `stall@K` (from read K on, never
    /// answer), `nan@K` (read K measures NaN) or `slow@K:MS` (read K answers MS ms late).
    #[arg(long, value_name = "FAULT")]
    pub fault: Option<smcbench_rt::twin::Fault>,
}

/// `smcbench pil`.
#[derive(Debug, Args)]
pub struct PilArgs {
    /// The scenario (its loop runs in f32, the firmware's precision, whatever its
    /// controller.precision says).
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// The firmware: an ELF for QEMU's mps2-an386 that speaks the PIL protocol on UART0
    /// (examples/firmware: the Rust `pil` bin, or the C firmware of examples/firmware-c).
    #[arg(long, value_name = "ELF")]
    pub firmware: PathBuf,
    /// Controller (overrides the scenario's controller.kind).
    #[arg(long, value_enum)]
    pub controller: Option<ControllerArg>,
    /// Write summary.json and trace.csv (as `run --out`) and pil.json (the target's costs) to
    /// DIR; a run the firmware stopped keeps its trace so far and pil.json says where.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Print exactly one JSON object on stdout: {"run": the run summary, "pil": the target's}.
    #[arg(long)]
    pub json: bool,
    /// Wall-clock seconds the firmware may take to answer any one frame (under emulation).
    #[arg(long, value_name = "SECONDS", default_value_t = 5.0, value_parser = parse_deadline)]
    pub deadline: f64,
    /// The target's CPU clock for the share of the control period an update takes, at one
    /// cycle per instruction, in MHz.
    #[arg(long, value_name = "MHZ", default_value_t = 168.0, value_parser = parse_clock)]
    pub clock_mhz: f64,
    /// The emulator to run the firmware in.
    #[arg(long, value_name = "PROGRAM", default_value = "qemu-system-arm")]
    pub qemu: PathBuf,
    /// Exit 0 even when the simulation diverges (as `run --allow-diverged`).
    #[arg(long)]
    pub allow_diverged: bool,
}

/// A finite number in [lo, hi] (a flag's value parser).
fn in_range(s: &str, lo: f64, hi: f64) -> Result<f64, String> {
    let v: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("{s:?} is not a number"))?;
    if !(v.is_finite() && (lo..=hi).contains(&v)) {
        return Err(format!("{s} is out of range: allowed [{lo}, {hi}]"));
    }
    Ok(v)
}

fn parse_deadline(s: &str) -> Result<f64, String> {
    in_range(s, 0.01, 3600.0)
}

fn parse_clock(s: &str) -> Result<f64, String> {
    in_range(s, 1.0, 10_000.0)
}

/// `smcbench tuner`.
#[derive(Debug, Args)]
pub struct TunerArgs {
    /// The scenario the page starts from (its hash holds the changes to it).
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// The HTML file to write.
    #[arg(long, value_name = "FILE", default_value = "tuner.html")]
    pub out: PathBuf,
}

/// Where a scenario comes from and how it is changed.
#[derive(Debug, Args, Clone)]
pub struct ScenarioArgs {
    /// Scenario: a TOML file (partial files take the paper's defaults for absent keys) or a
    /// run's or compare's summary.json; the embedded default when absent.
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
    /// Controller (overrides the scenario's controller.kind).
    #[arg(long, value_enum)]
    pub controller: Option<ControllerArg>,
    /// Write trace.csv and summary.json to DIR.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Print exactly the summary as one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
    /// Exit 0 even when the simulation diverges (its state goes non-finite); without it a
    /// diverged run still prints its summary, then exits 3.
    #[arg(long)]
    pub allow_diverged: bool,
}

/// `smcbench compare`.
#[derive(Debug, Args)]
pub struct CompareArgs {
    /// The scenario.
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Repeat over N seeds (seed, seed+1, …) in parallel and report statistics [default: 1,
    /// or the seed count a compare summary given as --scenario records].
    #[arg(long)]
    pub seeds: Option<u64>,
    /// Output directory for summary.json, traces, figures and report.html.
    #[arg(long, value_name = "DIR", default_value = "smcbench-out")]
    pub out: PathBuf,
    /// Print exactly the summary as one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
    /// Skip the robustness variants of the report (noise off, load, 100 Hz filter).
    #[arg(long, conflicts_with = "robustness")]
    pub no_robustness: bool,
    /// Run the robustness variants even when the compare summary given as --scenario was made
    /// without them (they run by default otherwise).
    #[arg(long)]
    pub robustness: bool,
    /// Controllers to compare, comma-separated (the findings need tsm and es-sosmc)
    /// [default: tsm,es-sosmc, or the controllers a compare summary given as --scenario
    /// records].
    #[arg(long, value_enum, value_delimiter = ',')]
    pub controllers: Option<Vec<ControllerArg>>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Also draw the measured position x_meas (true position plus sensor noise) beside the
    /// true one in the position figure.
    #[arg(long)]
    pub measured: bool,
}

/// `smcbench design`.
#[derive(Debug, Args)]
pub struct DesignArgs {
    /// The disturbance-to-control ratio D/U in (0, 1) (normalized U = 1).
    #[arg(long, conflicts_with = "scenario", allow_hyphen_values = true)]
    pub ratio: Option<f64>,
    /// Take R = D/(K·U), U, D and the thresholds from a scenario file (default: the embedded one).
    #[arg(long, value_name = "FILE")]
    pub scenario: Option<PathBuf>,
    /// Override scenario keys: `--set section.key=value` (repeatable; not with --ratio).
    #[arg(long = "set", value_name = "KEY=VALUE", conflicts_with = "ratio")]
    pub overrides: Vec<String>,
    /// β₁ to evaluate (default: from --jhat-max, else the scenario's, else the paper's 0.85).
    #[arg(long, allow_hyphen_values = true)]
    pub beta1: Option<f64>,
    /// β₂ to evaluate (default: the scenario's, else the optimum).
    #[arg(long, allow_hyphen_values = true)]
    pub beta2: Option<f64>,
    /// Bound Ĵ_max of eq. (18): β₁ is the largest with Ĵ(β₁) ≤ Ĵ_max (normalized U = 1).
    #[arg(long = "jhat-max", allow_hyphen_values = true)]
    pub jhat_max: Option<f64>,
    /// Write the figures (admissible region, Ĵ over β₁, map of J − Ĵ) to DIR as SVG and PNG.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Print exactly one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

/// `smcbench chatter`.
#[derive(Debug, Args)]
pub struct ChatterArgs {
    /// Upper threshold β₁ ∈ (−1, 1).
    #[arg(long, allow_hyphen_values = true)]
    pub beta1: f64,
    /// Lower threshold β₂ ∈ (−1, 1), β₁ + β₂ > 0.
    #[arg(long, allow_hyphen_values = true)]
    pub beta2: f64,
    /// Actuator lag μ \[s\] > 0.
    #[arg(long, allow_hyphen_values = true)]
    pub lag: f64,
    /// Plant gain g \[(m/s²)/V\] of σ̈ = g·v (default K/m of the voice coil, 3.28/0.538).
    #[arg(long, allow_hyphen_values = true, default_value_t = smcbench_core::paper::CHATTER_GAIN)]
    pub gain: f64,
    /// Relay amplitude U \[V\] (default 0.8).
    #[arg(long, allow_hyphen_values = true, default_value_t = 0.8)]
    pub amplitude: f64,
    /// Also simulate the loop σ̈ = g·v, μ·v̇ = u − v at 1 MHz and report the relative errors.
    #[arg(long)]
    pub simulate: bool,
    /// Print exactly one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

/// `smcbench sweep`.
#[derive(Debug, Args)]
pub struct SweepArgs {
    /// The base scenario.
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// A swept key: `key=start:stop:n` or `key=v1,v2,…` (repeatable; the first varies
    /// slowest). Required unless --scenario is a sweep's manifest.json, whose grid is then
    /// rerun (given --param replace the recorded grid).
    #[arg(long = "param", value_name = "KEY=SPEC", value_parser = parse_param)]
    pub params: Vec<Param>,
    /// Seeds per cell: seed, seed+1, … [default: 1, or the count a manifest.json given as
    /// --scenario records]
    #[arg(long)]
    pub seeds: Option<u64>,
    /// Output directory: manifest.json, results.csv, cells.csv and heat maps.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Finish an interrupted sweep in DIR (same definition), without duplicates or gaps.
    #[arg(long)]
    pub resume: bool,
    /// Run only the I-th of N disjoint parts (1 ≤ I ≤ N), e.g. `--shard 2/8`.
    #[arg(long, value_name = "I/N", value_parser = parse_shard)]
    pub shard: Option<Shard>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
}

/// `smcbench merge`.
#[derive(Debug, Args)]
pub struct MergeArgs {
    /// The shard output directories.
    #[arg(required = true, value_name = "DIR")]
    pub dirs: Vec<PathBuf>,
    /// Where the merged sweep goes.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
}

/// `smcbench bench`.
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Fewer repetitions (for a quick look; the figures are noisier).
    #[arg(long)]
    pub quick: bool,
    /// Print exactly one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
    /// The time of one 1 s default run of a reference implementation measured in the same
    /// sitting (a plain C loop of the same model), in ms: adds the ratios to it.
    #[arg(long, value_name = "MS", value_parser = parse_reference_ms)]
    pub reference_ms: Option<f64>,
}

fn parse_reference_ms(s: &str) -> Result<f64, String> {
    in_range(s, 1e-3, 1e6)
}

/// How to read experiment logs (`replay`, `identify`).
#[derive(Debug, Args, Clone)]
pub struct LogArgs {
    /// Which column holds which signal: `t=NAME,x=NAME,u=NAME` (u = u_sm + u_gr) or
    /// `u_sm=NAME`, any subset (default: trace.csv's t, x_meas, u_sm).
    #[arg(long, value_name = "MAP", value_parser = parse_columns)]
    pub columns: Option<Columns>,
    /// Unit scales to SI (value × factor): `x=1e-3` for millimetres, `t=`, `u=` likewise.
    #[arg(long, value_name = "MAP", value_parser = parse_scales)]
    pub scale: Option<Scales>,
    /// A TOML file with a `[log]` table (`columns = {...}`, `scale = {...}`) instead of the
    /// two flags.
    #[arg(long, value_name = "FILE", conflicts_with_all = ["columns", "scale"])]
    pub log_format: Option<PathBuf>,
}

/// `smcbench replay`.
#[derive(Debug, Args)]
pub struct ReplayArgs {
    /// The logs (CSV, one row per control sample).
    #[arg(required = true, value_name = "LOG")]
    pub logs: Vec<PathBuf>,
    /// How to read them.
    #[command(flatten)]
    pub format: LogArgs,
    /// The scenario (reference, x0, band, u_gr, and the simulation beside each log).
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// The controller of each log, in order, comma-separated (default: inferred from the
    /// control levels: a zero level means es-sosmc, none tsm).
    #[arg(long, value_enum, value_delimiter = ',')]
    pub controllers: Vec<ControllerArg>,
    /// Write replay.json, the figures and report.html to DIR.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Print exactly the replay as one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

/// `smcbench identify`.
#[derive(Debug, Args)]
pub struct IdentifyArgs {
    /// The logs (CSV, one row per control sample).
    #[arg(required = true, value_name = "LOG")]
    pub logs: Vec<PathBuf>,
    /// How to read them.
    #[command(flatten)]
    pub format: LogArgs,
    /// The scenario the fit starts from; identified.toml is it with the fitted values.
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// The mover mass m \[kg\] (input-to-position data fix K/m, not m).
    #[arg(long)]
    pub mass: f64,
    /// Length of the multiple-shooting windows of the first pass \[s\].
    #[arg(long, default_value_t = 0.1)]
    pub window: f64,
    /// Length of the second pass's windows \[s\], fitted from the first pass's values: fewer
    /// window states, so the lag is pinned (0: no second pass; otherwise at least
    /// --window). A second pass that fits worse than the first is dropped, with a warning.
    #[arg(long, default_value_t = 1.0, value_name = "S")]
    pub refine_window: f64,
    /// Parameters held at the scenario's value, comma-separated (gain, lag,
    /// gravity_residual, coulomb, viscous, cogging; delay, held unless --delay-search).
    #[arg(long, value_delimiter = ',', value_name = "NAME")]
    pub fix: Vec<Held>,
    /// Search the cogging period \[m\] instead of taking the scenario's: `MIN:MAX:N` (N equally
    /// spaced candidates, one fit each; the smallest residual wins).
    #[arg(long, value_name = "MIN:MAX:N", value_parser = parse_period_search)]
    pub cogging_period_search: Option<PeriodSearch>,
    /// Search the measurement delay over 0 ..= MAX samples instead of taking the scenario's
    /// sensor.delay (one fit each, the smallest residual wins; `--fix delay` holds it).
    #[arg(long, value_name = "MAX", value_parser = clap::value_parser!(u32).range(0..=50))]
    pub delay_search: Option<u32>,
    /// Write identified.toml even when some fitted parameter is not determined by the data
    /// (it names them in a comment); without it such a fit exits 3 without identified.toml.
    #[arg(long)]
    pub allow_undetermined: bool,
    /// Write into identified.toml the gravity feed-forward u_gr = G/K that cancels the
    /// identified gravity residual (without it, identified.toml keeps the scenario's u_gr and
    /// names the cancelling value in a comment). Refused (exit 3) when the residual or the
    /// gain is not determined.
    #[arg(long)]
    pub retune_feedforward: bool,
    /// Write identified.toml, identified.json, the fit figures and report.html to DIR.
    #[arg(long, value_name = "DIR", default_value = "smcbench-identify")]
    pub out: PathBuf,
    /// Print exactly the identification as one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    /// clap's own consistency checks over every command, flag and default (duplicate names,
    /// conflicts naming absent flags, defaults outside their possible values, …).
    #[test]
    fn the_command_line_definition_is_consistent() {
        Cli::command().debug_assert();
    }

    /// `--controller` takes exactly the kinds the simulator defines, by their names.
    #[test]
    fn every_controller_kind_is_a_flag_value() {
        let names: Vec<String> = ControllerArg::value_variants()
            .iter()
            .map(|v| v.to_possible_value().unwrap().get_name().to_string())
            .collect();
        let kinds: Vec<&str> = ControllerKind::ALL.iter().map(|k| k.name()).collect();
        assert_eq!(names, kinds);
    }

    /// `--cogging-period-search` is parsed where clap reads it: into the library's grid,
    /// or a clap error quoting the flag and the accepted form (in-process, no binary).
    #[test]
    fn params_columns_and_scales_are_parsed_at_the_flag_into_library_types() {
        let cli = Cli::try_parse_from([
            "smcbench",
            "sweep",
            "--out",
            "x",
            "--param",
            "controller.beta1=0.5:0.9:3",
            "--param",
            "controller.kind=tsm,es-sosmc",
        ])
        .unwrap();
        let Command::Sweep(a) = cli.command else {
            panic!("not sweep");
        };
        assert_eq!(a.params.len(), 2);
        assert_eq!(
            (a.params[0].key.as_str(), a.params[0].values.len()),
            ("controller.beta1", 3)
        );
        assert_eq!(a.params[1].text(1), "es-sosmc");
        let cli = Cli::try_parse_from([
            "smcbench",
            "replay",
            "log.csv",
            "--columns",
            "t=time_ms,x=pos_mm",
            "--scale",
            "t=1e-3,x=0.001",
        ])
        .unwrap();
        let Command::Replay(a) = cli.command else {
            panic!("not replay");
        };
        let pairs = |v: &[(&str, &str)]| -> Vec<(String, String)> {
            v.iter()
                .map(|(k, v)| (k.to_string(), v.to_string()))
                .collect()
        };
        assert_eq!(
            a.format.columns,
            Some(Columns(pairs(&[("t", "time_ms"), ("x", "pos_mm")])))
        );
        assert_eq!(
            a.format.scale,
            Some(Scales(vec![("t".into(), 1e-3), ("x".into(), 1e-3)]))
        );
        // refused at the flag, with clap naming flag and value and the library the reason
        for (args, why) in [
            (
                &["sweep", "--out", "x", "--param", "="][..],
                "the key is empty",
            ),
            (
                &["sweep", "--out", "x", "--param", "controller.beta1=0:1:0"],
                "n = 0",
            ),
            (
                &[
                    "sweep",
                    "--out",
                    "x",
                    "--param",
                    "controller.beta1=1e-400,0.5",
                ],
                "controller.beta1 = 1e-400 is out of range: allowed 0 or a magnitude",
            ),
            (
                &["replay", "l.csv", "--columns", "t"],
                "'t' is not KEY=VALUE",
            ),
            (
                &["replay", "l.csv", "--columns", "t=a,t=b"],
                "t given twice",
            ),
            (
                &["replay", "l.csv", "--scale", "x=mm"],
                "x=mm: not a number",
            ),
        ] {
            let e = Cli::try_parse_from(std::iter::once("smcbench").chain(args.iter().copied()))
                .unwrap_err();
            assert_eq!(
                e.kind(),
                clap::error::ErrorKind::ValueValidation,
                "{args:?}"
            );
            let text = e.to_string();
            assert!(text.contains(why), "{args:?}: {text}");
            assert!(!text.contains("--set"), "{args:?}: {text}");
        }
    }

    #[test]
    fn the_cogging_period_search_is_parsed_at_the_flag() {
        let parse = |spec: &str| {
            Cli::try_parse_from([
                "smcbench",
                "identify",
                "log.csv",
                "--mass",
                "0.5",
                "--cogging-period-search",
                spec,
            ])
        };
        let Command::Identify(a) = parse("0.008:0.012:3").unwrap().command else {
            panic!("not identify");
        };
        let grid = a.cogging_period_search.unwrap().0;
        assert_eq!(grid.len(), 3);
        assert_eq!((grid[0], grid[2]), (0.008, 0.012));
        for bad in [
            "0.01:0.005:3",
            "0.01:0.02:1",
            "0.01:0.02",
            "a:b:c",
            "0:0.01:3",
        ] {
            let e = parse(bad).unwrap_err();
            assert_eq!(e.kind(), clap::error::ErrorKind::ValueValidation, "{bad}");
            // clap names the flag and the value once, the parser gives the reason
            assert!(
                e.to_string().contains(&format!(
                    "invalid value '{bad}' for '--cogging-period-search <MIN:MAX:N>': expected MIN:MAX:N with 0 < MIN < MAX [m] and 2 <= N <= 100"
                )),
                "{e}"
            );
        }
    }
}
