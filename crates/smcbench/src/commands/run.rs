//! `smcbench run`: one closed-loop run, summarized; optionally its trace.

use smcbench_sim::{Engine, RunSummary};

use crate::cli::RunArgs;
use crate::error::{CliError, Result};
use crate::output::{ensure_dir, write_atomic};
use crate::table::{num, opt, Table};
use crate::trace::CsvTrace;

/// The human-readable summary.
pub fn render_summary(r: &RunSummary) -> String {
    let mut t = Table::new(
        &["metric", "value", "unit", "meaning"],
        &[false, true, false, false],
    );
    let mut add =
        |k: &str, v: String, u: &str, m: &str| t.row(vec![k.into(), v, u.into(), m.into()]);
    add(
        "energy",
        num(r.energy),
        "V s",
        "E = integral of |u_sm| dt (eq:4:2)",
    );
    add(
        "energy_total",
        num(r.energy_total),
        "V s",
        "integral of |u_sm + u_gr| dt",
    );
    add(
        "on_fraction",
        num(r.on_fraction),
        "-",
        "share of samples with u_sm != 0",
    );
    add(
        "commutations",
        r.commutations.to_string(),
        "-",
        "changes of u_sm",
    );
    add(
        "settling_time",
        opt(r.settling_time),
        "s",
        "enters the band for good",
    );
    add(
        "ss_rms",
        num(r.ss_rms),
        "m",
        "steady-state RMS of x - x_r (true)",
    );
    add("ss_max", num(r.ss_max), "m", "steady-state max |x - x_r|");
    add(
        "ss_rms_measured",
        num(r.ss_rms_measured),
        "m",
        "steady-state RMS of the measured error",
    );
    add("final_error", num(r.final_error), "m", "x - x_r at the end");
    add(
        "chatter_freq",
        opt(r.chatter_freq),
        "rad/s",
        "dominant steady-state frequency of x",
    );
    add("chatter_amp", opt(r.chatter_amp), "m", "its amplitude");
    add(
        "disturbance_bound",
        num(r.disturbance_bound),
        "N",
        "worst-case |d| over the run's states",
    );
    add(
        "sigma_m_updates",
        r.sigma_m_updates.to_string(),
        "-",
        "detected extrema of sigma",
    );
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
    if let Some(c) = &a.controller {
        scenario.controller.kind = super::parse_controller("--controller", c)?;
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
        print!("{}", render_summary(&summary));
        if let Some(dir) = &a.out {
            println!("wrote {0}/trace.csv and {0}/summary.json", dir.display());
        }
    }
    Ok(())
}
