//! `smcbench compare`: the paper's benchmark through the library's [`compare`]; this module
//! parses the flags, drives the progress bar, writes the files and prints the tables.

use smcbench_analysis::compare::{compare, CompareOptions, CompareSummary};
use smcbench_analysis::fmt::{finding_share, metric, num};
use smcbench_analysis::Contender;
use smcbench_sim::{ControllerKind, METRICS};

use crate::cli::CompareArgs;
use crate::error::Result;
use crate::table::{count, fill, finding, words, Table};

/// The terminal report, `width` columns wide: metrics side by side, statistics over seeds,
/// findings.
pub fn render(summary: &CompareSummary, width: usize) -> String {
    let names = &summary.controllers;
    let mut out = format!(
        "smcbench {} compare: scenario \"{}\", {} from {}\n\n",
        summary.version,
        summary.scenario.name,
        count(summary.seeds.len() as u64, "seed", "seeds"),
        summary.seed
    );
    let mut header = vec![
        "metric (seed ".to_string() + &summary.seed.to_string() + ")",
        "unit".into(),
    ];
    header.extend(names.iter().cloned());
    let hdr: Vec<&str> = header.iter().map(String::as_str).collect();
    let mut right = vec![false, false];
    right.extend(names.iter().map(|_| true));
    let mut t = Table::new(&hdr, &right).labels(2);
    for m in METRICS.iter().filter(|m| m.stat) {
        let mut row = vec![m.name.to_string(), m.unit.to_string()];
        for n in names {
            row.push(metric(m, &summary.runs[n]));
        }
        t.row(row);
    }
    out.push_str(&t.render(width));
    if summary.seeds.len() > 1 {
        out.push_str(&format!(
            "\nover {} seeds: mean ± std [95 % CI of the mean]\n",
            summary.seeds.len()
        ));
        out.push_str(&statistics(summary, width));
        let settled: Vec<String> = names
            .iter()
            .enumerate()
            .map(|(i, n)| {
                let sep = if i + 1 < names.len() { "," } else { "" };
                format!("{n} {}/{}{sep}", summary.settled[n], summary.seeds.len())
            })
            .collect();
        let items = std::iter::once("settled:").chain(settled.iter().map(String::as_str));
        out.push_str(&fill(items, "", "  ", width));
    }
    if let Some(p) = &summary.prediction {
        let text = format!(
            "harmonic balance (derived bound): omega = {} rad/s, paper's eq. (27) value = {}, amplitude = {} m, on-fraction = {}",
            num(p.omega),
            num(p.amplitude_paper),
            num(p.amplitude),
            num(p.on_fraction)
        );
        out.push('\n');
        let w = words(&text);
        out.push_str(&fill(w.iter().map(String::as_str), "", "  ", width));
    }
    if summary.findings.is_empty() {
        out.push_str("\nfindings: not evaluated (they compare tsm with es-sosmc; list both in --controllers)\n");
    } else {
        out.push_str("\nfindings (docs/model.md §13)\n");
    }
    for f in &summary.findings {
        out.push_str(&finding(f, summary.seeds.len() > 1, width));
    }
    if !summary.robustness.is_empty() && !summary.findings.is_empty() {
        out.push_str("\nrobustness: share of seeds for which each finding holds\n");
        let mut t = Table::new(
            &["variant", "1", "2", "3", "4", "5"],
            &[false, true, true, true, true, true],
        );
        let mut row = vec!["default".to_string()];
        row.extend(summary.findings.iter().map(finding_share));
        t.row(row);
        for v in &summary.robustness {
            let mut row = vec![v.id.clone()];
            row.extend(v.findings.iter().map(finding_share));
            t.row(row);
        }
        out.push_str(&t.render(width));
    }
    out
}

/// The statistics over seeds: one column per controller (mean ± std [95 % CI]) when that
/// fits `width`, else one row per metric and controller with the mean, std and CI in columns.
fn statistics(summary: &CompareSummary, width: usize) -> String {
    let names = &summary.controllers;
    let stat = |n: &String, m: &str| summary.statistics[n].get(m).cloned().flatten();
    let mut hdr = vec!["metric".to_string()];
    hdr.extend(names.iter().cloned());
    let h: Vec<&str> = hdr.iter().map(String::as_str).collect();
    let mut right = vec![false];
    right.extend(names.iter().map(|_| true));
    let mut wide = Table::new(&h, &right);
    for m in METRICS.iter().filter(|m| m.stat) {
        let mut row = vec![m.name.to_string()];
        for n in names {
            row.push(match stat(n, m.name) {
                Some(st) => format!(
                    "{} ± {} [{}, {}]",
                    num(st.mean),
                    num(st.std),
                    num(st.ci95_lo),
                    num(st.ci95_hi)
                ),
                None => "-".into(),
            });
        }
        wide.row(row);
    }
    let text = wide.render(usize::MAX);
    if text.lines().all(|l| l.chars().count() <= width) {
        return text;
    }
    let mut long = Table::new(
        &[
            "metric",
            "unit",
            "controller",
            "mean",
            "std",
            "95 % CI of the mean",
        ],
        &[false, false, false, true, true, false],
    )
    .labels(3);
    for m in METRICS.iter().filter(|m| m.stat) {
        for (i, n) in names.iter().enumerate() {
            let (metric, unit) = if i == 0 { (m.name, m.unit) } else { ("", "") };
            let mut row = vec![metric.to_string(), unit.to_string(), n.clone()];
            match stat(n, m.name) {
                Some(st) => row.extend([
                    num(st.mean),
                    num(st.std),
                    format!("[{}, {}]", num(st.ci95_lo), num(st.ci95_hi)),
                ]),
                None => row.extend(["-", "-", "-"].map(String::from)),
            }
            long.row(row);
        }
    }
    long.render(width)
}

/// The files `compare` writes: one trace per controller, so a compare of fewer controllers
/// into the directory of an earlier one removes the others' traces.
pub const FILES: &[&str] = &[
    "summary.json",
    "report.html",
    "trace-*.csv",
    "position.svg",
    "position.png",
    "energy.svg",
    "energy.png",
    "control.svg",
    "control.png",
    "phase.svg",
    "phase.png",
    "noise.svg",
    "noise.png",
];

/// Runs the command.
pub fn run(a: CompareArgs) -> Result<()> {
    let out = super::output_dir(&a.out, FILES, &a.scenario.scenario)?;
    // a compare summary as --scenario reruns what it records (controllers, seed count,
    // robustness); a flag given explicitly overrides it, anything unrecorded takes the default
    let inv = super::load_invocation(&a.scenario)?;
    let scenario = inv.scenario;
    let kinds: Vec<ControllerKind> = match (&a.controllers, inv.controllers) {
        (Some(list), _) => list.iter().map(|c| c.0).collect(),
        (None, Some(recorded)) => recorded,
        (None, None) => vec![ControllerKind::Tsm, ControllerKind::EsSosmc],
    };
    let contenders: Vec<Contender> = kinds.into_iter().map(Contender::from).collect();
    let seeds = a.seeds.or(inv.seeds).unwrap_or(1);
    let robustness = if a.no_robustness {
        false
    } else if a.robustness {
        true
    } else {
        inv.robustness.unwrap_or(true)
    };
    let bar = super::progress_bar("{msg} [{bar:40}] {pos}/{len} seeds, {rate}, eta {eta}");
    let drive = super::drive(&bar);
    let opts = CompareOptions {
        seeds,
        robustness,
        traces: true,
        threads: a.threads,
        progress: Some(&drive),
    };
    let c = compare(&scenario, &contenders, &opts)?;
    bar.finish_and_clear();
    smcbench_report::write_compare_with(
        &a.out,
        &c,
        &smcbench_report::FigureOptions {
            measured: a.measured,
        },
    )?;
    super::finish_output(out)?;
    // a diverged controller is a result (its findings fail), not a failure of the command
    for (name, r) in &c.summary.runs {
        if let Some(t) = r.diverged_at {
            super::print_err(&format!(
                "smcbench: warning: {name} diverged: its state went non-finite at t = {} s (seed {}); its findings fail",
                smcbench_analysis::fmt::compact(t),
                r.seed
            ));
        }
    }
    if a.json {
        super::print_json(&c.summary)?;
    } else {
        let width = crate::table::width();
        let mut text = render(&c.summary, width);
        let wrote = format!("wrote {}/ (summary.json, trace-*.csv, position/energy/control/phase/noise .svg and .png, report.html)", a.out.display());
        text.push('\n');
        text += &fill(words(&wrote).iter().map(String::as_str), "", "  ", width);
        super::print_out(&text)?;
    }
    Ok(())
}
