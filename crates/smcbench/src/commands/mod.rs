//! The commands, one module each: parse flags, call the library, draw and print.

mod bench;
mod chatter;
mod compare;
mod config;
mod design;
mod identify;
mod pil;
mod replay;
pub(crate) mod run;
mod sweep;
mod tuner;
mod twin;

use std::io::{IsTerminal, Write};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressState, ProgressStyle};
use smcbench_analysis::invocation::Invocation;
use smcbench_analysis::output::OutputDir;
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
        Command::Replay(a) => replay::run(a),
        Command::Identify(a) => identify::run(a),
        Command::Tuner(a) => tuner::run(a),
        Command::Pil(a) => pil::run(a),
        Command::Twin(a) => twin::run(a),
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

/// Opens the output directory `dir` of a command that writes the files `owns` (patterns,
/// see [`OutputDir::owns`]) and reads `inputs`: before anything is read or computed, so an
/// output that is one of the inputs, or is not a directory, is refused at once.
pub fn output_dir<P: AsRef<std::path::Path>>(
    dir: &std::path::Path,
    owns: &'static [&'static str],
    inputs: impl IntoIterator<Item = P>,
) -> Result<OutputDir> {
    Ok(OutputDir::new(dir).owns(owns).inputs(inputs).open()?)
}

/// Completes the output set `out`: the files an earlier set left that this one did not
/// write are removed, and listed on stderr.
pub fn finish_output(out: OutputDir) -> Result<()> {
    let dir = out.path().to_path_buf();
    let removed = out.finish()?;
    if !removed.is_empty() {
        print_err(&format!(
            "smcbench: removed {} of an earlier output in {}: {}",
            if removed.len() == 1 {
                "1 stale file".to_string()
            } else {
                format!("{} stale files", removed.len())
            },
            dir.display(),
            removed.join(", ")
        ));
    }
    Ok(())
}

/// The invocation of `--scenario` (any artifact the tool writes, or a scenario file; the
/// embedded default when absent) with `--set` and `--seed` applied: the one loader of every
/// rerun. A file written by another version gets a warning on stderr.
pub fn load_invocation(args: &ScenarioArgs) -> Result<Invocation> {
    let mut inv = match &args.scenario {
        Some(path) => {
            let inv = Invocation::load(path, &args.overrides)?;
            if let Some(w) = inv.version_warning(&path.display().to_string()) {
                print_err(&format!("smcbench: warning: {w}"));
            }
            inv
        }
        None => Invocation::of_scenario(load_scenario(args)?),
    };
    if let Some(seed) = args.seed {
        inv.scenario.set_seed(seed);
    }
    Ok(inv)
}

/// Writes `text` to stdout, its control characters but newline and tab escaped
/// ([`smcbench_analysis::fmt::terminal`]): every command's output goes through here (never
/// `println!`, which panics when stdout fails). A reader that closed the pipe
/// (`smcbench config | head -1`) ends the command quietly with exit 0; any other failure
/// (a full disk, `> /dev/full`) is exit 1 with one line naming stdout.
pub fn print_out(text: &str) -> Result<()> {
    let text = smcbench_analysis::fmt::terminal(text);
    let mut out = std::io::stdout().lock();
    out.write_all(text.as_bytes())
        .and_then(|()| out.flush())
        .map_err(stdout_error)
}

/// Writes the line `text` to stderr, escaped as [`print_out`] escapes: every message, warning
/// and progress line goes through here. A failing stderr is ignored (`eprintln!` would
/// panic, and there is nowhere left to report to).
pub fn print_err(text: &str) {
    let text = smcbench_analysis::fmt::terminal(text);
    let _ = writeln!(std::io::stderr().lock(), "{text}");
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
    let s = serde_json::to_string_pretty(v).map_err(|e| CliError::fail(e.to_string()))?;
    // DEL and C1 controls as \u00XX escapes: the same JSON value, safe on a terminal
    let mut s = smcbench_analysis::fmt::json_ascii_controls(&s).into_owned();
    s.push('\n');
    print_out(&s)
}

/// A progress bar on stderr when it is a terminal, hidden otherwise (then [`drive`] prints a
/// few lines instead). `template` may use `{rate}`: the items per second as a whole number
/// (`233/s`).
pub fn progress_bar(template: &str) -> ProgressBar {
    let bar = if std::io::stderr().is_terminal() {
        ProgressBar::with_draw_target(Some(0), ProgressDrawTarget::stderr())
    } else {
        ProgressBar::hidden()
    };
    if let Ok(style) = ProgressStyle::with_template(template) {
        let style = style
            .with_key("rate", |s: &ProgressState, w: &mut dyn std::fmt::Write| {
                let _ = std::fmt::Write::write_str(w, &rate(s.per_sec()));
            })
            .progress_chars("=> ");
        bar.set_style(style);
    }
    bar
}

/// A rate as a whole number per second: `233/s` (`0.5/s` below 1/s).
pub fn rate(per_sec: f64) -> String {
    if !per_sec.is_finite() || per_sec <= 0.0 {
        "0/s".into()
    } else if per_sec < 1.0 {
        format!("{per_sec:.1}/s")
    } else {
        format!("{per_sec:.0}/s")
    }
}

/// How long a phase runs before a piped run reports on it.
const PIPED_AFTER: Duration = Duration::from_secs(2);

/// The progress lines of a run whose stderr is not a terminal: one at each quarter of a
/// phase (25, 50, 75 and 100 %), once the phase has run for [`PIPED_AFTER`], so that a short
/// run stays quiet and a long one shows a few signs of life.
#[derive(Debug)]
pub struct PipedLines {
    phase: String,
    total: u64,
    start: Instant,
    next: u64,
}

impl PipedLines {
    /// Nothing reported yet; the first update starts the first phase.
    pub fn new(now: Instant) -> Self {
        Self {
            phase: String::new(),
            total: 0,
            start: now,
            next: 1,
        }
    }

    /// The line to print for `done` of `total` items of `phase` at `now`, if any.
    pub fn update(&mut self, phase: &str, done: u64, total: u64, now: Instant) -> Option<String> {
        if phase != self.phase || total != self.total {
            *self = Self {
                phase: phase.to_string(),
                total,
                start: now,
                next: 1,
            };
        }
        let mut reached = false;
        while self.next <= 4 && total > 0 && done.saturating_mul(4) >= self.next * total {
            self.next += 1;
            reached = true;
        }
        let elapsed = now.saturating_duration_since(self.start);
        if !reached || elapsed < PIPED_AFTER {
            return None;
        }
        let per_sec = done as f64 / elapsed.as_secs_f64();
        let eta = if per_sec > 0.0 && done < total {
            format!(
                ", eta {} s",
                smcbench_analysis::fmt::compact(
                    ((total - done.min(total)) as f64 / per_sec).round()
                )
            )
        } else {
            String::new()
        };
        Some(format!(
            "smcbench: {phase}: {done}/{total} ({:.0} %), {}{eta}",
            100.0 * done as f64 / total as f64,
            rate(per_sec)
        ))
    }
}

/// The library's progress callback driving `bar` (its message is the phase); when the bar is
/// hidden (stderr is not a terminal), a few [`PipedLines`] on stderr instead.
pub fn drive(bar: &ProgressBar) -> impl Fn(smcbench_analysis::Progress) + Sync + '_ {
    let piped = bar
        .is_hidden()
        .then(|| Mutex::new(PipedLines::new(Instant::now())));
    move |p| {
        if let Some(lines) = &piped {
            let line = lines
                .lock()
                .ok()
                .and_then(|mut l| l.update(p.phase, p.done, p.total, Instant::now()));
            if let Some(line) = line {
                // a failing stderr is ignored: the run goes on
                print_err(&line);
            }
            return;
        }
        if bar.length() != Some(p.total) || bar.message() != p.phase {
            bar.set_length(p.total);
            bar.set_message(smcbench_analysis::fmt::terminal(p.phase).into_owned());
            bar.reset();
        }
        bar.set_position(p.done);
    }
}

/// The log format of `args`: the `[log]` file, or the flags.
pub fn log_format(args: &crate::cli::LogArgs) -> Result<smcbench_analysis::rig::LogFormat> {
    Ok(match &args.log_format {
        Some(p) => smcbench_analysis::rig::LogFormat::load(p)?,
        None => smcbench_analysis::rig::LogFormat::from_pairs(
            args.columns.as_ref().map_or(&[][..], |c| &c.0),
            args.scale.as_ref().map_or(&[][..], |s| &s.0),
        )?,
    })
}

/// Reads every log of `paths` with `format`.
pub fn read_logs(
    paths: &[std::path::PathBuf],
    format: &smcbench_analysis::rig::LogFormat,
) -> Result<Vec<smcbench_analysis::rig::Log>> {
    paths
        .iter()
        .map(|p| Ok(smcbench_analysis::rig::Log::read(p, format)?))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rates_are_whole_numbers_per_second() {
        assert_eq!(rate(233.4567), "233/s");
        assert_eq!(rate(0.25), "0.2/s");
        assert_eq!(rate(f64::NAN), "0/s");
    }

    #[test]
    fn a_piped_long_phase_reports_its_quarters_and_a_short_one_nothing() {
        let t0 = Instant::now();
        let at = |ms: u64| t0 + Duration::from_millis(ms);
        let mut p = PipedLines::new(t0);
        // a short phase: done within 2 s, no line at all
        for k in 0..=100 {
            assert_eq!(p.update("short", k, 100, at(10 * k)), None);
        }
        // a long one from t = 2 s: the quarter reached before 2 s into it is skipped
        assert_eq!(p.update("sweep", 0, 400, at(2000)), None);
        assert_eq!(p.update("sweep", 100, 400, at(3000)), None);
        let half = p.update("sweep", 200, 400, at(4500)).unwrap();
        assert_eq!(half, "smcbench: sweep: 200/400 (50 %), 80/s, eta 3 s");
        assert_eq!(p.update("sweep", 250, 400, at(5000)), None);
        assert!(p
            .update("sweep", 300, 400, at(6000))
            .unwrap()
            .contains("(75 %)"));
        assert!(p
            .update("sweep", 400, 400, at(7000))
            .unwrap()
            .contains("400/400 (100 %)"));
        assert_eq!(p.update("sweep", 400, 400, at(7100)), None);
    }
}
