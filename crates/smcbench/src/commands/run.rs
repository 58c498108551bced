//! `smcbench run`: one closed-loop run, summarized; optionally its trace.

use smcbench_analysis::fmt::{compact, metric, num};
use smcbench_analysis::output::write_atomic;
use smcbench_analysis::trace::CsvTrace;
use smcbench_sim::{Engine, RunSummary, METRICS};

use crate::cli::RunArgs;
use crate::error::{CliError, Result};
use crate::table::{count, wrap, Table};

/// The mark of the chattering metrics when their spectral peak sits at the band's edge.
pub const AT_EDGE_MARK: &str = " (edge*)";

/// The human-readable summary, `width` columns wide: the registry's table metrics with unit
/// and meaning. A chattering peak at the lower edge of the search band (`chatter_at_edge`) is
/// flagged on its two rows and explained under the table.
pub fn render_summary(r: &RunSummary, width: usize) -> String {
    let mut t = Table::new(
        &["metric", "value", "unit", "meaning"],
        &[false, true, false, false],
    );
    for m in METRICS.iter().filter(|m| m.table) {
        // the number, or why it is undefined (the metric's existence rule)
        let mut text = metric(m, r);
        if r.chatter_at_edge && m.value(r).is_ok() && m.name.starts_with("chatter_") {
            text.push_str(AT_EDGE_MARK);
        }
        t.row(vec![m.name.into(), text, m.unit.into(), m.meaning.into()]);
    }
    let mut out = format!(
        "smcbench {} run: {} on scenario \"{}\", seed {}, {} ({} s)\n\n",
        r.version,
        r.controller,
        r.scenario.name,
        r.seed,
        count(r.samples, "sample", "samples"),
        r.duration
    );
    out.push_str(&t.render(width));
    if r.chatter_at_edge {
        out.push_str(&wrap(
            &format!(
                "* chatter_at_edge: the spectral peak sits at the lower edge of the search band \
             (metrics.chatter_min_freq = {} Hz): the spectrum rises towards it and no chattering \
             line stands out, so chatter_freq and chatter_amp describe noise-driven wander",
                compact(r.scenario.metrics.chatter_min_freq)
            ),
            width,
        ));
    }
    out.push_str(&format!(
        "\ndesign bound D = {} N, authority K*U = {} N{}{}\n",
        num(r.disturbance_design_bound),
        num(r.authority),
        match r.disturbance_exceeds_design_bound {
            Some(true) => "; WARNING: the computed bound exceeds D",
            Some(false) => "",
            None => {
                "; the plant states no bound of its own disturbance, so whether |d| stays \
                 below D and K*U is not evaluated"
            }
        },
        if r.disturbance_exceeds_authority == Some(true) {
            "; WARNING: the computed bound exceeds K*U (U > D violated)"
        } else {
            ""
        },
    ));
    if let Some(t) = r.diverged_at {
        out.push_str(&format!(
            "DIVERGED: the state went non-finite at t = {} s; the run stopped there, its settling, steady-state and chattering metrics are undefined\n",
            compact(t)
        ));
    }
    if r.invalid_samples > 0 {
        out.push_str(&format!(
            "{} rejected as non-finite\n",
            if r.invalid_samples == 1 {
                "1 sample was".to_string()
            } else {
                format!("{} samples were", r.invalid_samples)
            }
        ));
    }
    out
}

/// The files `run --out` writes.
pub const FILES: &[&str] = &["summary.json", "trace.csv"];

/// A compare summary or a sweep manifest records more than one run: `run` would rerun one
/// of them under another name, so without `--controller` it refuses, naming the command that
/// reruns what the file records.
fn refuse_a_multi_run_artifact(
    inv: &smcbench_analysis::invocation::Invocation,
    path: Option<&std::path::Path>,
) -> Result<()> {
    use smcbench_analysis::invocation::Recorded;
    let path = path.map(|p| p.display().to_string()).unwrap_or_default();
    let what = match inv.recorded {
        Recorded::CompareSummary => {
            let names: Vec<&str> = inv
                .controllers
                .iter()
                .flatten()
                .map(|k| k.name())
                .collect();
            format!(
                "is a compare summary ({} controllers: {}); rerun it with `smcbench compare --scenario {path}`, or run one of them with --controller",
                names.len(),
                names.join(", ")
            )
        }
        Recorded::SweepManifest => format!(
            "is a sweep's manifest (a grid of runs); rerun it with `smcbench sweep --scenario {path}`, or run its base scenario with --controller"
        ),
        Recorded::Scenario | Recorded::RunSummary => return Ok(()),
    };
    Err(CliError::bad(format!("{path}: {what}")))
}

/// The scenario of one run (`run`, `pil`): loaded from `args`, a multi-run artifact refused
/// unless `controller` picks one of its runs, the controller overridden by `controller`.
pub(crate) fn run_scenario(
    args: &crate::cli::ScenarioArgs,
    controller: Option<crate::cli::ControllerArg>,
) -> Result<smcbench_sim::ValidScenario> {
    let inv = super::load_invocation(args)?;
    if controller.is_none() {
        refuse_a_multi_run_artifact(&inv, args.scenario.as_deref())?;
    }
    let mut scenario = inv.scenario;
    if let Some(c) = controller {
        scenario.set_controller(c.0);
    }
    Ok(scenario)
}

/// Runs the command.
pub fn run(a: RunArgs) -> Result<()> {
    let out = match &a.out {
        Some(dir) => Some(super::output_dir(dir, FILES, &a.scenario.scenario)?),
        None => None,
    };
    let scenario = run_scenario(&a.scenario, a.controller)?;
    let kind = scenario.controller.kind;
    let seed = scenario.seed;
    let engine = Engine::new(&scenario, kind)?;
    let summary = match out {
        Some(out) => {
            let dir = out.path();
            let mut trace = CsvTrace::create(&dir.join("trace.csv"), seed)?;
            let summary = engine.summarize(seed, &mut trace);
            trace.finish()?;
            let json =
                serde_json::to_vec_pretty(&summary).map_err(|e| CliError::fail(e.to_string()))?;
            write_atomic(&dir.join("summary.json"), &json)?;
            super::finish_output(out)?;
            summary
        }
        None => engine.summarize(seed, &mut ()),
    };
    if a.json {
        super::print_json(&summary)?;
    } else {
        let mut text = render_summary(&summary, crate::table::width());
        if let Some(dir) = &a.out {
            text += &format!("wrote {0}/trace.csv and {0}/summary.json\n", dir.display());
        }
        super::print_out(&text)?;
    }
    diverged_exit(&summary, a.allow_diverged)
}

/// A run's exit: exit 3 when it diverged, unless `--allow-diverged` (run and pil).
pub(crate) fn diverged_exit(summary: &RunSummary, allow_diverged: bool) -> Result<()> {
    match summary.diverged_at {
        Some(t) if !allow_diverged => Err(CliError::diverged(format!(
            "the simulation diverged: the state went non-finite at t = {} s (pass --allow-diverged to exit 0)",
            compact(t)
        ))),
        _ => Ok(()),
    }
}
