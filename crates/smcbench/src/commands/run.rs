//! `smcbench run`: one closed-loop run, summarized; optionally its trace.

use smcbench_analysis::fmt::{compact, num, opt};
use smcbench_analysis::output::{ensure_dir, write_atomic};
use smcbench_analysis::trace::CsvTrace;
use smcbench_sim::{Engine, RunSummary, METRICS};

use crate::cli::RunArgs;
use crate::error::{CliError, Result};
use crate::table::Table;

/// The human-readable summary: the registry's table metrics with unit and meaning.
pub fn render_summary(r: &RunSummary) -> String {
    let mut t = Table::new(
        &["metric", "value", "unit", "meaning"],
        &[false, true, false, false],
    );
    for m in METRICS.iter().filter(|m| m.table) {
        let v = (m.get)(r);
        let text = match v {
            Some(x) if m.count => format!("{x}"),
            _ => opt(v),
        };
        t.row(vec![m.name.into(), text, m.unit.into(), m.meaning.into()]);
    }
    let mut out = format!(
        "smcbench {} run: {} on scenario \"{}\", seed {}, {} samples ({} s)\n\n",
        r.version, r.controller, r.scenario.name, r.seed, r.samples, r.duration
    );
    out.push_str(&t.render());
    out.push_str(&format!(
        "\ndesign bound D = {} N, authority K*U = {} N{}{}\n",
        num(r.disturbance_design_bound),
        num(r.authority),
        if r.disturbance_exceeds_design_bound {
            "; WARNING: the computed bound exceeds D"
        } else {
            ""
        },
        if r.disturbance_exceeds_authority {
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
            "{} samples were rejected as non-finite\n",
            r.invalid_samples
        ));
    }
    out
}

/// Runs the command.
pub fn run(a: RunArgs) -> Result<()> {
    let mut scenario = super::load_scenario(&a.scenario)?;
    if let Some(c) = a.controller {
        scenario.set_controller(c.0);
    }
    let kind = scenario.controller.kind;
    let seed = scenario.seed;
    let engine = Engine::new(&scenario, kind)?;
    let summary = match &a.out {
        Some(dir) => {
            ensure_dir(dir)?;
            let mut trace = CsvTrace::create(&dir.join("trace.csv"), seed)?;
            let summary = engine.summarize(seed, &mut trace);
            trace.finish()?;
            let json =
                serde_json::to_vec_pretty(&summary).map_err(|e| CliError::fail(e.to_string()))?;
            write_atomic(&dir.join("summary.json"), &json)?;
            summary
        }
        None => engine.summarize(seed, &mut ()),
    };
    if a.json {
        super::print_json(&summary)?;
    } else {
        let mut text = render_summary(&summary);
        if let Some(dir) = &a.out {
            text += &format!("wrote {0}/trace.csv and {0}/summary.json\n", dir.display());
        }
        super::print_out(&text)?;
    }
    match summary.diverged_at {
        Some(t) if !a.allow_diverged => Err(CliError::diverged(format!(
            "the simulation diverged: the state went non-finite at t = {} s (pass --allow-diverged to exit 0)",
            compact(t)
        ))),
        _ => Ok(()),
    }
}
