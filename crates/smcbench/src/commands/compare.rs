//! `smcbench compare`: the paper's benchmark. Every controller runs on the same scenario and
//! the same noise realization (same seed); `--seeds N` repeats over seeds s, s+1, …, s+N−1 in
//! parallel and reports statistics and the share of seeds for which each finding holds.

use std::collections::BTreeMap;
use std::io::IsTerminal;
use std::path::Path;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rayon::prelude::*;
use serde::Serialize;
use smcbench_analysis::findings::combine;
use smcbench_analysis::{evaluate_findings, harmonic_balance, Finding, HarmonicBalance, Stats};
use smcbench_sim::{ControllerKind, Engine, Metrics, RunSummary, Sample, Scenario};

use crate::cli::CompareArgs;
use crate::error::{CliError, Result};
use crate::figures::{self, RunView};
use crate::output::{ensure_dir, write_atomic};
use crate::plot::{self, Figure};
use crate::report;
use crate::table::{num, opt, Table};
use crate::trace::write_trace;

/// The largest run whose traces `compare` keeps in memory for its figures (2·10⁶ samples:
/// 200 s at 10 kHz, about 200 MB per controller).
pub const MAX_TRACE_SAMPLES: u64 = 2_000_000;

/// The largest `--seeds`.
pub const MAX_SEEDS: u64 = 100_000;

/// The metrics summarized over seeds, with their units.
pub const STAT_METRICS: [(&str, &str); 12] = [
    ("energy", "V s"),
    ("energy_total", "V s"),
    ("on_fraction", "-"),
    ("commutations", "-"),
    ("settling_time", "s"),
    ("ss_rms", "m"),
    ("ss_max", "m"),
    ("ss_rms_measured", "m"),
    ("final_error", "m"),
    ("chatter_freq", "rad/s"),
    ("chatter_amp", "m"),
    ("sigma_m_updates", "-"),
];

/// A [`STAT_METRICS`] key's value in a [`Metrics`] or a [`RunSummary`] (same field names).
macro_rules! stat_metric {
    ($m:expr, $key:expr) => {
        Some(match $key {
            "energy" => $m.energy,
            "energy_total" => $m.energy_total,
            "on_fraction" => $m.on_fraction,
            "commutations" => $m.commutations as f64,
            "settling_time" => return $m.settling_time,
            "ss_rms" => $m.ss_rms,
            "ss_max" => $m.ss_max,
            "ss_rms_measured" => $m.ss_rms_measured,
            "final_error" => $m.final_error,
            "chatter_freq" => return $m.chatter_freq,
            "chatter_amp" => return $m.chatter_amp,
            "sigma_m_updates" => $m.sigma_m_updates as f64,
            _ => return None,
        })
    };
}

fn metric(m: &Metrics, key: &str) -> Option<f64> {
    stat_metric!(m, key)
}

/// The value of a [`STAT_METRICS`] key in a run summary (`None` where undefined).
pub fn summary_metric(r: &RunSummary, key: &str) -> Option<f64> {
    stat_metric!(r, key)
}

/// A scenario variant of the robustness table.
#[derive(Clone, Debug, Serialize)]
pub struct Variant {
    /// Short id.
    pub id: String,
    /// What changes.
    pub description: String,
    /// The overrides that make it.
    pub set: Vec<String>,
    /// The findings (first seed's verdicts, shares over the seeds).
    pub findings: Vec<Finding>,
}

/// Everything `compare` writes to `summary.json` and prints with `--json`.
#[derive(Clone, Debug, Serialize)]
pub struct CompareSummary {
    /// Tool version.
    pub version: String,
    /// The first seed.
    pub seed: u64,
    /// Every seed used.
    pub seeds: Vec<u64>,
    /// Controllers, in table order.
    pub controllers: Vec<String>,
    /// Each controller's run summary for the first seed.
    pub runs: BTreeMap<String, RunSummary>,
    /// Per controller and metric: statistics over the seeds (settled runs only for
    /// settling_time; `settled` counts them).
    pub statistics: BTreeMap<String, BTreeMap<String, Option<Stats>>>,
    /// Per controller: number of seeds whose run settled.
    pub settled: BTreeMap<String, usize>,
    /// The five findings of SPEC §13.
    pub findings: Vec<Finding>,
    /// The harmonic-balance prediction for the scenario's ES-SOSMC (derived bound).
    pub prediction: Option<HarmonicBalance>,
    /// The findings under scenario variants.
    pub robustness: Vec<Variant>,
    /// The scenario (with the first seed).
    pub scenario: Scenario,
}

/// Per seed: each controller's metrics (without the energy series, except for the first
/// seed), the findings of that seed, and the traces for the first seed. Dropping the series
/// keeps `--seeds 100000` within a few hundred bytes per seed.
struct SeedRuns {
    metrics: Vec<Metrics>,
    findings: Vec<Finding>,
    traces: Option<Vec<Vec<Sample>>>,
}

fn run_seeds(
    s: &Scenario,
    kinds: &[ControllerKind],
    engines: &[Engine],
    seeds: &[u64],
    keep_first: bool,
    bar: &ProgressBar,
) -> Vec<SeedRuns> {
    let pair = (
        kinds.iter().position(|k| *k == ControllerKind::Tsm),
        kinds.iter().position(|k| *k == ControllerKind::EsSosmc),
    );
    seeds
        .par_iter()
        .enumerate()
        .map(|(i, &seed)| {
            let keep = keep_first && i == 0;
            let mut traces = Vec::new();
            let mut metrics: Vec<Metrics> = engines
                .iter()
                .map(|e| {
                    if keep {
                        let mut t = Vec::with_capacity(e.scenario().samples() as usize);
                        let m = e.run(seed, &mut t);
                        traces.push(t);
                        m
                    } else {
                        e.run(seed, &mut ())
                    }
                })
                .collect();
            let findings = match pair {
                (Some(t), Some(e)) => evaluate_findings(s, &metrics[t], &metrics[e]),
                _ => Vec::new(),
            };
            if !keep {
                for m in &mut metrics {
                    m.energy_series = Vec::new();
                }
            }
            bar.inc(1);
            SeedRuns {
                metrics,
                findings,
                traces: keep.then_some(traces),
            }
        })
        .collect()
}

fn findings_of(runs: &[SeedRuns]) -> Vec<Finding> {
    if runs.iter().any(|r| r.findings.is_empty()) {
        return Vec::new();
    }
    let per_seed: Vec<Vec<Finding>> = runs.iter().map(|r| r.findings.clone()).collect();
    combine(&per_seed)
}

fn progress(total: u64, label: &str) -> ProgressBar {
    let bar = if std::io::stderr().is_terminal() {
        ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::stderr())
    } else {
        ProgressBar::hidden()
    };
    if let Ok(style) =
        ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} seeds, {per_sec}, eta {eta}")
    {
        bar.set_style(style.progress_chars("=> "));
    }
    bar.set_message(label.to_string());
    bar
}

/// The robustness variants of the report.
pub fn variants() -> Vec<(&'static str, &'static str, Vec<String>)> {
    vec![
        (
            "noise-off",
            "sensor noise off (sigma_n = 0)",
            vec!["sensor.noise_std=0".into()],
        ),
        (
            "load-0.25N",
            "a constant load of 0.25 N",
            vec!["disturbance.constant=0.25".into()],
        ),
        (
            "filter-100Hz",
            "a 100 Hz velocity filter",
            vec!["estimator.cutoff=100".into()],
        ),
    ]
}

/// Runs the comparison for `kinds` and writes everything to `out`.
pub fn compare(a: &CompareArgs, kinds: &[ControllerKind]) -> Result<CompareSummary> {
    let s = super::load_scenario(&a.scenario)?;
    if a.seeds == 0 || a.seeds > MAX_SEEDS {
        return Err(CliError::bad(format!(
            "--seeds {} is out of range: allowed 1 ..= {MAX_SEEDS}",
            a.seeds
        )));
    }
    if s.samples() > MAX_TRACE_SAMPLES {
        return Err(CliError::bad(format!(
            "duration = {} s is out of range for compare: its figures keep every sample, allowed at most {MAX_TRACE_SAMPLES} samples ({} s at {} Hz); use `smcbench run`, which streams",
            s.duration,
            MAX_TRACE_SAMPLES as f64 / s.sensor.rate,
            s.sensor.rate
        )));
    }
    let engines = kinds
        .iter()
        .map(|&k| Engine::new(&s, k))
        .collect::<std::result::Result<Vec<_>, _>>()?;
    let seeds: Vec<u64> = (0..a.seeds).map(|i| s.seed.wrapping_add(i)).collect();
    let bar = progress(a.seeds, "compare");
    let runs = run_seeds(&s, kinds, &engines, &seeds, true, &bar);
    bar.finish_and_clear();
    let names: Vec<String> = kinds.iter().map(|k| k.name().to_string()).collect();
    let first = &runs[0];
    let traces = first
        .traces
        .as_ref()
        .expect("the first seed keeps its traces");
    let mut summaries = BTreeMap::new();
    for (i, k) in kinds.iter().enumerate() {
        summaries.insert(
            k.name().to_string(),
            RunSummary::new(&s, *k, seeds[0], &first.metrics[i]),
        );
    }
    let mut statistics = BTreeMap::new();
    let mut settled = BTreeMap::new();
    for (i, name) in names.iter().enumerate() {
        let per: BTreeMap<String, Option<Stats>> = STAT_METRICS
            .iter()
            .map(|(key, _)| {
                (
                    key.to_string(),
                    Stats::of(runs.iter().filter_map(|r| metric(&r.metrics[i], key))),
                )
            })
            .collect();
        statistics.insert(name.clone(), per);
        settled.insert(
            name.clone(),
            runs.iter()
                .filter(|r| r.metrics[i].settling_time.is_some())
                .count(),
        );
    }
    let findings = findings_of(&runs);
    let c = &s.controller;
    let prediction = harmonic_balance(
        c.beta1,
        c.beta2,
        s.plant.lag,
        s.plant.gain / s.plant.mass,
        c.amplitude,
    )
    .ok();
    let mut robustness = Vec::new();
    if !a.no_robustness {
        for (id, description, set) in variants() {
            let mut args = a.scenario.clone();
            args.overrides.extend(set.iter().cloned());
            let vs = super::load_scenario(&args)?;
            let ve = kinds
                .iter()
                .map(|&k| Engine::new(&vs, k))
                .collect::<std::result::Result<Vec<_>, _>>()?;
            let bar = progress(a.seeds, id);
            let vr = run_seeds(&vs, kinds, &ve, &seeds, false, &bar);
            bar.finish_and_clear();
            robustness.push(Variant {
                id: id.into(),
                description: description.into(),
                set,
                findings: findings_of(&vr),
            });
        }
    }
    let mut scenario = s.clone();
    scenario.seed = seeds[0];
    let summary = CompareSummary {
        version: env!("CARGO_PKG_VERSION").into(),
        seed: seeds[0],
        seeds: seeds.clone(),
        controllers: names.clone(),
        runs: summaries,
        statistics,
        settled,
        findings,
        prediction,
        robustness,
        scenario,
    };
    write_outputs(&a.out, &s, kinds, traces, &first.metrics, &summary)?;
    Ok(summary)
}

fn write_outputs(
    out: &Path,
    s: &Scenario,
    kinds: &[ControllerKind],
    traces: &[Vec<Sample>],
    metrics: &[Metrics],
    summary: &CompareSummary,
) -> Result<()> {
    ensure_dir(out)?;
    let json = serde_json::to_vec_pretty(summary).map_err(|e| CliError::fail(e.to_string()))?;
    write_atomic(&out.join("summary.json"), &json)?;
    for (k, t) in kinds.iter().zip(traces) {
        write_trace(
            &out.join(format!("trace-{}.csv", k.name())),
            summary.seed,
            t,
        )?;
    }
    let views: Vec<RunView> = kinds
        .iter()
        .zip(traces)
        .zip(metrics)
        .map(|((k, t), m)| RunView {
            name: k.name(),
            trace: t,
            metrics: m,
        })
        .collect();
    let surface = smcbench_sim::setup::surface(s).map_err(|e| CliError::bad(e.to_string()))?;
    let figs: Vec<(&str, Figure)> = vec![
        ("position", figures::position(s, &views, summary.seed)),
        ("energy", figures::energy(s, &views, summary.seed)),
        ("control", figures::control(s, &views, summary.seed)),
        ("phase", figures::phase(s, &views, summary.seed, surface)),
    ];
    let rendered: Vec<(&str, String, Vec<u8>)> = figs
        .par_iter()
        .map(|(name, f)| -> anyhow::Result<_> { Ok((*name, plot::svg(f)?, plot::png(f)?)) })
        .collect::<anyhow::Result<Vec<_>>>()?;
    for (name, svg, png) in &rendered {
        write_atomic(&out.join(format!("{name}.svg")), svg.as_bytes())?;
        write_atomic(&out.join(format!("{name}.png")), png)?;
    }
    let svgs: Vec<(&str, &str)> = rendered
        .iter()
        .map(|(n, svg, _)| (*n, svg.as_str()))
        .collect();
    let html = report::html(summary, &svgs);
    write_atomic(&out.join("report.html"), html.as_bytes())?;
    Ok(())
}

/// The terminal report: metrics side by side, statistics over seeds, findings.
pub fn render(summary: &CompareSummary) -> String {
    let names = &summary.controllers;
    let mut out = format!(
        "smcbench {} compare: scenario \"{}\", {} seed(s) from {}\n\n",
        summary.version,
        summary.scenario.name,
        summary.seeds.len(),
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
    let mut t = Table::new(&hdr, &right);
    for (key, unit) in STAT_METRICS {
        let mut row = vec![key.to_string(), unit.to_string()];
        for n in names {
            row.push(opt(summary_metric(&summary.runs[n], key)));
        }
        t.row(row);
    }
    out.push_str(&t.render());
    if summary.seeds.len() > 1 {
        out.push_str(&format!(
            "\nover {} seeds: mean ± std [95 % CI of the mean]\n",
            summary.seeds.len()
        ));
        let mut hdr = vec!["metric".to_string()];
        hdr.extend(names.iter().cloned());
        let h: Vec<&str> = hdr.iter().map(String::as_str).collect();
        let mut right = vec![false];
        right.extend(names.iter().map(|_| true));
        let mut t = Table::new(&h, &right);
        for (key, _) in STAT_METRICS {
            let mut row = vec![key.to_string()];
            for n in names {
                row.push(match summary.statistics[n].get(key).cloned().flatten() {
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
            t.row(row);
        }
        out.push_str(&t.render());
        let settled: Vec<String> = names
            .iter()
            .map(|n| format!("{n} {}/{}", summary.settled[n], summary.seeds.len()))
            .collect();
        out.push_str(&format!("settled: {}\n", settled.join(", ")));
    }
    if let Some(p) = &summary.prediction {
        out.push_str(&format!(
            "\nharmonic balance (derived bound): omega = {} rad/s, paper's eq:2:3:6 value = {}, amplitude = {} m, on-fraction = {}\n",
            num(p.omega),
            num(p.amplitude_paper),
            num(p.amplitude),
            num(p.on_fraction)
        ));
    }
    if summary.findings.is_empty() {
        out.push_str("\nfindings: not evaluated (they compare tsm with es-sosmc; list both in --controllers)\n");
    } else {
        out.push_str("\nfindings (SPEC §13)\n");
    }
    for f in &summary.findings {
        out.push_str(&format!(
            "  {}. {} — {}",
            f.id,
            f.title,
            if f.holds { "HOLDS" } else { "does not hold" }
        ));
        if summary.seeds.len() > 1 {
            out.push_str(&format!(" (share of seeds: {:.0} %)", 100.0 * f.share));
        }
        out.push('\n');
        let vals: Vec<String> = f
            .values
            .iter()
            .map(|(k, v)| format!("{k} = {}", opt(*v)))
            .collect();
        out.push_str(&format!("     {}\n", vals.join(", ")));
    }
    if !summary.robustness.is_empty() && !summary.findings.is_empty() {
        out.push_str("\nrobustness: share of seeds for which each finding holds\n");
        let mut t = Table::new(
            &["variant", "1", "2", "3", "4", "5"],
            &[false, true, true, true, true, true],
        );
        let mut row = vec!["default".to_string()];
        row.extend(
            summary
                .findings
                .iter()
                .map(|f| format!("{:.0} %", 100.0 * f.share)),
        );
        t.row(row);
        for v in &summary.robustness {
            let mut row = vec![v.id.clone()];
            row.extend(
                v.findings
                    .iter()
                    .map(|f| format!("{:.0} %", 100.0 * f.share)),
            );
            t.row(row);
        }
        out.push_str(&t.render());
    }
    out
}

/// Parses `--controllers`: known names, each once, at least one.
pub fn parse_controllers(names: &[String]) -> Result<Vec<ControllerKind>> {
    let mut kinds = Vec::new();
    for n in names {
        let k = super::parse_controller("--controllers", n)?;
        if kinds.contains(&k) {
            return Err(CliError::bad(format!(
                "--controllers: {} is listed twice",
                k.name()
            )));
        }
        kinds.push(k);
    }
    if kinds.is_empty() {
        return Err(CliError::bad("--controllers: name at least one controller"));
    }
    Ok(kinds)
}

/// Runs the command.
pub fn run(a: CompareArgs) -> Result<()> {
    let kinds = parse_controllers(&a.controllers)?;
    let summary = compare(&a, &kinds)?;
    if a.json {
        super::print_json(&summary)?;
    } else {
        print!("{}", render(&summary));
        println!("\nwrote {}/ (summary.json, trace-*.csv, position/energy/control/phase .svg and .png, report.html)", a.out.display());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_stat_metric_resolves_in_both_records() {
        let s = Scenario::paper_default();
        let m = Engine::new(&s, ControllerKind::Tsm)
            .unwrap()
            .run(1, &mut ());
        let r = RunSummary::new(&s, ControllerKind::Tsm, 1, &m);
        for (key, _) in STAT_METRICS {
            let (a, b) = (metric(&m, key), summary_metric(&r, key));
            assert!(a.is_some(), "{key} in Metrics");
            assert_eq!(
                a, b,
                "{key}: the table and the statistics read the same value"
            );
        }
        assert_eq!(summary_metric(&r, "nope"), None);
    }
}
