//! `smcbench-rt`: the scenario's control loop in real time against a rig (docs/rig.md).
//! The built-in rig is the digital twin (`smcbench twin --socket PATH` in another process);
//! your own rig is a [`smcbench_rt::Rig`] in a program of yours that calls
//! [`smcbench_rt::run`] as this one does.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

use clap::Parser;
use serde::Serialize;
use smcbench_rt::twin::TwinRig;
use smcbench_rt::{Config, Lateness, Limits, Realtime, ScenarioLoop, Stop, StopReason};
use smcbench_sim::{ControllerKind, Scenario, ValidScenario};

/// Run the scenario's controller in real time against a rig: absolute deadlines, limits, a
/// watchdog, a clean stop on Ctrl-C, and a log `smcbench replay` reads.
#[derive(Debug, Parser)]
#[command(name = "smcbench-rt", version)]
struct Args {
    /// The rig: the digital twin listening on this Unix socket (`smcbench twin --socket
    /// PATH`, started first).
    #[arg(long, value_name = "SOCKET")]
    twin: PathBuf,
    /// Scenario: a TOML file (partial files take the paper's defaults); the embedded default
    /// when absent. Its rate, duration, reference, u_gr and controller are the run's.
    #[arg(long, value_name = "FILE")]
    scenario: Option<PathBuf>,
    /// Override any scenario key: `--set section.key=value` (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    overrides: Vec<String>,
    /// Seed (recorded in the log; the twin's noise comes from the twin's own seed).
    #[arg(long)]
    seed: Option<u64>,
    /// Controller (overrides the scenario's controller.kind).
    #[arg(long, value_name = "KIND", value_parser = parse_kind)]
    controller: Option<ControllerKind>,
    /// Write log.csv (the replayable log) and rt.json (timing, limits, how it ended) to DIR.
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Print exactly rt.json on stdout.
    #[arg(long)]
    json: bool,
    /// Allowed positions in m; default: the step's span widened by half the step each side.
    #[arg(long, value_name = "MIN:MAX", value_parser = parse_span)]
    position_limit: Option<(f64, f64)>,
    /// Largest |u| commanded in V; default 1.25 × (U + |u_gr|).
    #[arg(long, value_name = "V")]
    voltage_limit: Option<f64>,
    /// Longest a rig call may take in ms; default ten periods.
    #[arg(long, value_name = "MS")]
    watchdog_ms: Option<f64>,
    /// Run the loop under SCHED_FIFO at this priority (1–99), when permitted.
    #[arg(long, value_name = "PRIORITY", value_parser = clap::value_parser!(i32).range(1..=99))]
    fifo: Option<i32>,
    /// Lock the process's memory (mlockall), when permitted.
    #[arg(long)]
    lock_memory: bool,
    /// Pin the loop to this CPU.
    #[arg(long, value_name = "N")]
    cpu: Option<usize>,
}

fn parse_kind(s: &str) -> Result<ControllerKind, String> {
    ControllerKind::parse(s).ok_or_else(|| {
        let names: Vec<&str> = ControllerKind::ALL.iter().map(|k| k.name()).collect();
        format!("{s:?} is no controller: one of {}", names.join(", "))
    })
}

fn parse_span(s: &str) -> Result<(f64, f64), String> {
    let (a, b) = s
        .split_once(':')
        .ok_or_else(|| format!("{s:?}: expected MIN:MAX in m"))?;
    let num = |v: &str| {
        v.trim()
            .parse::<f64>()
            .map_err(|_| format!("{v:?} is not a number"))
    };
    Ok((num(a)?, num(b)?))
}

/// What rt.json holds and `--json` prints.
#[derive(Serialize)]
struct Report<'a> {
    scenario: &'a str,
    controller: &'a str,
    seed: u64,
    rate: f64,
    samples: u64,
    limits: Limits,
    realtime: Vec<String>,
    /// Periods logged (each complete: read, control, write).
    logged: usize,
    /// Null for a run of every period.
    stopped: Option<Stop>,
    /// Whether the output was put to zero at the end.
    zeroed: bool,
    /// Why not (null when it was).
    zero_error: Option<String>,
    lateness: Lateness,
}

/// Writes `text` to stdout with its control characters escaped (a scenario's name is user
/// text), as every smcbench command does; a closed stdout is not an error of the run.
fn print(text: &str) {
    use std::io::Write;
    let _ = std::io::stdout()
        .lock()
        .write_all(smcbench_analysis::fmt::terminal(text).as_bytes());
}

fn fail(code: u8, msg: impl std::fmt::Display) -> ExitCode {
    use std::io::Write;
    let msg = format!("smcbench-rt: error: {msg}\n");
    let text = smcbench_analysis::fmt::terminal(&msg);
    let _ = std::io::stderr().lock().write_all(text.as_bytes());
    ExitCode::from(code)
}

fn scenario(a: &Args) -> Result<ValidScenario, String> {
    let mut s = match &a.scenario {
        Some(p) => Scenario::load(p, &a.overrides),
        None => Scenario::from_toml(
            smcbench_sim::DEFAULT_SCENARIO,
            "default scenario",
            &a.overrides,
        ),
    }
    .map_err(|e| e.to_string())?;
    if let Some(seed) = a.seed {
        s.set_seed(seed);
    }
    if let Some(k) = a.controller {
        s.set_controller(k);
    }
    Ok(s)
}

fn main() -> ExitCode {
    let a = Args::parse();
    let s = match scenario(&a) {
        Ok(s) => s,
        Err(e) => return fail(2, e),
    };
    let kind = s.controller.kind;
    let mut control = match ScenarioLoop::new(&s, kind) {
        Ok(c) => c,
        Err(e) => return fail(2, e),
    };
    let (x0, xr) = (s.plant.x0, s.reference);
    let half = 0.5 * (xr - x0).abs().max(0.02);
    let limits = Limits {
        position: a
            .position_limit
            .unwrap_or((x0.min(xr) - half, x0.max(xr) + half)),
        voltage: a
            .voltage_limit
            .unwrap_or(1.25 * (s.controller.amplitude + s.nominal().feedforward.abs())),
        watchdog: match a.watchdog_ms {
            Some(ms) if ms.is_finite() && ms > 0.0 => Duration::from_secs_f64(ms * 1e-3),
            Some(ms) => return fail(2, format!("--watchdog-ms {ms}: allowed (0, inf)")),
            None => Duration::from_secs_f64(10.0 / s.sensor.rate),
        },
    };
    let cfg = Config::of(&s, limits);
    if let Err(e) = cfg.validate() {
        return fail(2, e);
    }
    let out = match &a.out {
        Some(dir) => match smcbench_analysis::output::OutputDir::new(dir)
            .owns(&["log.csv", "rt.json"])
            .inputs(a.scenario.iter())
            .open()
        {
            Ok(o) => Some(o),
            Err(e) => return fail(2, e),
        },
        None => None,
    };
    let mut rig = match TwinRig::connect(&a.twin, 4 * limits.watchdog.max(Duration::from_millis(1)))
    {
        Ok(r) => r,
        Err(e) => {
            return fail(
                2,
                format!(
                "--twin {}: cannot connect ({e}); start the twin first: smcbench twin --socket {}",
                a.twin.display(),
                a.twin.display()
            ),
            )
        }
    };
    let realtime = Realtime {
        fifo: a.fifo,
        lock_memory: a.lock_memory,
        cpu: a.cpu,
    }
    .apply();
    let record = smcbench_rt::run(&cfg, &mut control, &mut rig);
    let report = Report {
        scenario: &s.name,
        controller: kind.name(),
        seed: s.seed,
        rate: cfg.rate,
        samples: cfg.samples,
        limits,
        realtime,
        logged: record.rows.len(),
        stopped: record.stop.clone(),
        zeroed: record.zeroed.is_ok(),
        zero_error: record.zeroed.clone().err(),
        lateness: record.lateness.clone(),
    };
    if let Some(o) = out {
        let written = smcbench_rt::write_log(&o.join("log.csv"), &record.rows, s.seed)
            .and_then(|()| {
                let json = serde_json::to_vec_pretty(&report).unwrap_or_default();
                smcbench_analysis::output::write_atomic(&o.join("rt.json"), &json)
            })
            .and_then(|()| o.finish().map(|_| ()));
        if let Err(e) = written {
            return fail(1, e);
        }
    }
    if a.json {
        print(&format!(
            "{}\n",
            serde_json::to_string(&report).unwrap_or_default()
        ));
    } else {
        let mut text = String::new();
        for n in &report.realtime {
            text += &format!("{n}\n");
        }
        text += &format!(
            "{} on \"{}\" at {} Hz, {} periods against the twin at {}\n",
            kind.name(),
            s.name,
            cfg.rate,
            cfg.samples,
            a.twin.display()
        );
        text += &record.lateness.render();
        text += &match &record.zeroed {
            Ok(()) => "output put to zero at the end\n".to_string(),
            Err(e) => format!("WARNING: the output could not be put to zero: {e}\n"),
        };
        if let Some(dir) = &a.out {
            text += &format!("wrote {0}/log.csv and {0}/rt.json\n", dir.display());
        }
        print(&text);
    }
    match &record.stop {
        None if record.zeroed.is_ok() => ExitCode::SUCCESS,
        None => ExitCode::from(1),
        Some(Stop { sample, reason }) => {
            let t = *sample as f64 / cfg.rate;
            let code = if *reason == StopReason::Interrupted {
                130
            } else {
                1
            };
            fail(
                code,
                format!(
                    "stopped at period {sample} (t = {} s): {reason}; the output was {}, the log keeps the {sample} periods before",
                    smcbench_analysis::fmt::compact(t),
                    if record.zeroed.is_ok() { "put to zero" } else { "NOT put to zero" },
                ),
            )
        }
    }
}
