//! `smcbench identify`: measured logs through the library's [`identify_with_progress()`]; this module parses
//! the flags, prints the parameter table and writes the files.

use smcbench_analysis::fmt::{num, opt};
use smcbench_analysis::output::write_atomic;
use smcbench_analysis::rig::{identify_with_progress, Identification, IdentifyOptions, Refusal};

use crate::cli::IdentifyArgs;
use crate::error::{CliError, Result};
use crate::table::{fill, words, Table};

/// The terminal report, `width` columns wide.
pub fn render(id: &Identification, width: usize) -> String {
    let mut out = format!(
        "smcbench {} identify: {} log{}, {} samples in {} windows of {} s, mass {} kg (given)\n\n",
        env!("CARGO_PKG_VERSION"),
        id.fits.len(),
        if id.fits.len() == 1 { "" } else { "s" },
        id.samples,
        id.windows,
        num(id.window),
        num(id.mass)
    );
    let mut t = Table::new(
        &[
            "parameter",
            "unit",
            "initial",
            "estimate",
            "std error",
            "99 % interval",
            "determined",
        ],
        &[false, false, true, true, true, true, false],
    )
    .labels(2);
    for p in &id.parameters {
        t.row(vec![
            p.name.into(),
            p.unit.into(),
            num(p.initial),
            num(p.value),
            opt(p.std_error),
            p.ci99
                .map(|[a, b]| format!("[{}, {}]", num(a), num(b)))
                .unwrap_or_else(|| "-".into()),
            if p.fixed {
                "held".into()
            } else if p.determined {
                "yes".into()
            } else {
                "NO".into()
            },
        ]);
    }
    out.push_str(&t.render(width));
    out.push_str(&format!(
        "residual RMS {} m, noise floor of the logs {} m ({} optimizer evaluations)\n",
        num(id.residual_rms),
        num(id.noise_floor),
        id.evaluations
    ));
    if !id.cogging_period_search.is_empty() {
        let scan: Vec<String> = id
            .cogging_period_search
            .iter()
            .map(|(p, r)| format!("{} m: {} m,", num(*p), num(*r)))
            .collect();
        let line = format!(
            "cogging period searched: {} m has the smallest residual RMS (period: RMS) {}",
            num(id.cogging_period),
            scan.join(" ").trim_end_matches(',')
        );
        let ws = words(&line);
        out.push_str(&fill(ws.iter().map(String::as_str), "", "  ", width));
    }
    if !id.delay_search.is_empty() {
        let scan: Vec<String> = id
            .delay_search
            .iter()
            .map(|(d, r)| format!("{d}: {} m,", num(*r)))
            .collect();
        let line = format!(
            "measurement delay searched: {} samples has the smallest residual RMS (delay: RMS) {}",
            id.delay,
            scan.join(" ").trim_end_matches(',')
        );
        let ws = words(&line);
        out.push_str(&fill(ws.iter().map(String::as_str), "", "  ", width));
    } else if id.delay > 0 {
        out.push_str(&format!(
            "measurement delay: {} samples (the scenario's sensor.delay, held)\n",
            id.delay
        ));
    }
    if let Some(line) = feedforward_line(id) {
        let ws = words(&line);
        out.push_str(&fill(ws.iter().map(String::as_str), "", "  ", width));
    }
    for w in &id.warnings {
        let line = format!("WARNING: {w}");
        let ws = words(&line);
        out.push_str(&fill(ws.iter().map(String::as_str), "", "  ", width));
    }
    out
}

/// What the identified gravity residual means for the feed-forward, in one sentence.
fn feedforward_line(id: &Identification) -> Option<String> {
    let f = id.feedforward?;
    Some(format!(
        "feed-forward: u_gr = {} V leaves a gravity residual r = K·u_gr − G = {} N on the identified plant; u_gr = G/K = {} V cancels it (--retune-feedforward writes it into identified.toml)",
        num(f.current),
        num(f.residual),
        num(f.cancelling)
    ))
}

/// The files `identify` writes (a figure per log).
pub const FILES: &[&str] = &[
    "identified.json",
    "identified.toml",
    "report.html",
    "fit*-position.svg",
    "fit*-position.png",
    "fit-residual-spectrum.svg",
    "fit-residual-spectrum.png",
    "fit-residual-histogram.svg",
    "fit-residual-histogram.png",
];

/// Runs the command.
pub fn run(a: IdentifyArgs) -> Result<()> {
    // the scenario first: a plant identification does not model is refused before any
    // output or log is touched
    let scenario = super::load_scenario(&a.scenario)?;
    smcbench_sim::plants::require_voice_coil(&scenario, "identification")?;
    let out = super::output_dir(
        &a.out,
        FILES,
        a.logs
            .iter()
            .chain(&a.format.log_format)
            .chain(&a.scenario.scenario),
    )?;
    let format = super::log_format(&a.format)?;
    let logs = super::read_logs(&a.logs, &format)?;
    let opts = IdentifyOptions {
        mass: a.mass,
        window: a.window,
        refine_window: a.refine_window,
        fixed: a.fix.clone(),
        cogging_periods: a
            .cogging_period_search
            .as_ref()
            .map_or_else(Vec::new, |p| p.0.clone()),
        delays: a
            .delay_search
            .map_or_else(Vec::new, |max| (0..=max).collect()),
    };
    let bar = super::progress_bar("{msg} [{bar:40}] {pos}/{len} fit stages, eta {eta}");
    let drive = super::drive(&bar);
    let id = identify_with_progress(&logs, &scenario, &opts, Some(&drive));
    bar.finish_and_clear();
    let id = id?;
    for w in &id.log_warnings {
        super::print_err(&format!("smcbench: warning: {w}"));
    }
    let json = serde_json::to_vec_pretty(&id).map_err(|e| CliError::fail(e.to_string()))?;
    write_atomic(&a.out.join("identified.json"), &json)?;
    smcbench_report::rig::write_identify(&a.out, &id)?;
    let toml_path = a.out.join("identified.toml");
    // identified.toml by the library's one rule (determined, or allowed; a retune only of an
    // identified residual; a scenario the simulator accepts); otherwise the report and
    // identified.json stay for diagnosis and the set is complete without identified.toml (a
    // scenario left by an earlier run would read as this run's answer, so it goes too)
    let written = match id.written(a.retune_feedforward, a.allow_undetermined) {
        Ok(w) => w,
        Err(refusal) => {
            super::finish_output(out)?;
            if matches!(refusal, Refusal::Undetermined(_)) {
                if a.json {
                    super::print_json(&id)?;
                } else {
                    let mut text = render(&id, crate::table::width());
                    text += &format!(
                        "wrote {0}/identified.json, the figures and {0}/report.html (no identified.toml)\n",
                        a.out.display()
                    );
                    super::print_out(&text)?;
                }
            }
            let hint = match refusal {
                Refusal::Undetermined(_) => {
                    "; identified.toml not written (pass --allow-undetermined to write it anyway)"
                }
                Refusal::NothingToCancel { .. } => {
                    "; identified.toml not written (--retune-feedforward)"
                }
                Refusal::Invalid(_) => "; identified.toml not written",
            };
            let msg = format!(
                "identify: {refusal} (see the warnings and {}/report.html){hint}",
                a.out.display()
            );
            return Err(match refusal {
                Refusal::Invalid(_) => CliError::fail(msg),
                _ => CliError::diverged(msg),
            });
        }
    };
    let comments: String = written
        .comments
        .iter()
        .map(|c| format!("# {c}\n"))
        .collect();
    let toml = format!(
        "# identified by smcbench {} from {} (mass {} kg given)\n{comments}{}",
        env!("CARGO_PKG_VERSION"),
        a.logs
            .iter()
            .map(|p| p.display().to_string())
            .collect::<Vec<_>>()
            .join(", "),
        num(a.mass),
        written.scenario.to_toml()
    );
    write_atomic(&toml_path, toml.as_bytes())?;
    super::finish_output(out)?;
    if a.json {
        super::print_json(&id)
    } else {
        let mut text = render(&id, crate::table::width());
        text += &format!(
            "wrote {0}/identified.toml, {0}/identified.json, the figures and {0}/report.html\n",
            a.out.display()
        );
        super::print_out(&text)
    }
}
