//! The paper's benchmark as a library call: every controller on the same scenario and the
//! same noise realization (same seed), repeated over seeds in parallel, with statistics over
//! the seeds, the paper's five findings (docs/model.md §13) per seed and their shares, the
//! harmonic-balance prediction, and the findings under robustness variants of the scenario.
//!
//! ```
//! use smcbench_analysis::compare::{compare, CompareOptions};
//! use smcbench_sim::{ControllerKind, ValidScenario};
//!
//! let scenario = ValidScenario::paper_default();
//! let controllers = [ControllerKind::Tsm.into(), ControllerKind::EsSosmc.into()];
//! let opts = CompareOptions { seeds: 2, robustness: false, ..CompareOptions::default() };
//! let c = compare(&scenario, &controllers, &opts)?;
//! assert_eq!(c.summary.findings.len(), 5);
//! assert!(c.summary.findings.iter().all(|f| f.share == 1.0));
//! # Ok::<(), smcbench_analysis::Error>(())
//! ```

use std::collections::BTreeMap;

use rayon::prelude::*;
use serde::Serialize;
use smcbench_sim::batch::group_size;
use smcbench_sim::{ControllerKind, Metrics, RunSummary, Sample, Scenario, ValidScenario, METRICS};

use crate::contender::{check_contenders, Contender, CustomPlant, Runner};
use crate::error::{Error, Result};
use crate::findings::{combine, evaluate_findings_on, Finding};
use crate::harmonic::HarmonicBalance;
use crate::progress::{in_pool, Progress};
use crate::stats::Stats;

/// The largest run whose traces `compare` keeps in memory for its figures (2·10⁶ samples:
/// 200 s at 10 kHz, about 200 MB per controller).
pub const MAX_TRACE_SAMPLES: u64 = 2_000_000;

/// The largest number of seeds.
pub const MAX_SEEDS: u64 = 100_000;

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
    /// The five findings of docs/model.md §13.
    pub findings: Vec<Finding>,
    /// The harmonic-balance prediction for the scenario's ES-SOSMC (derived bound).
    pub prediction: Option<HarmonicBalance>,
    /// The findings under scenario variants.
    pub robustness: Vec<Variant>,
    /// The user plant every run simulated ([`compare_on`]), by name: the scenario's `plant`
    /// is not the plant that ran, so the file cannot be rerun. Absent for a built-in plant.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub custom_plant: Option<String>,
    /// The scenario (with the first seed).
    pub scenario: Scenario,
}

/// The result of [`compare`]: the summary, and the first seed's traces and metrics (for the
/// figures), in controller order.
#[derive(Clone, Debug)]
pub struct Comparison {
    /// The summary (`summary.json`).
    pub summary: CompareSummary,
    /// Every sample of the first seed's run, per controller (empty when not kept).
    pub traces: Vec<Vec<Sample>>,
    /// The first seed's metrics, per controller (with the energy series E(t)).
    pub metrics: Vec<Metrics>,
}

/// How to run a comparison.
#[derive(Clone, Copy)]
pub struct CompareOptions<'a> {
    /// Seeds s, s+1, …, s+N−1 from the scenario's seed (1 ..= [`MAX_SEEDS`]).
    pub seeds: u64,
    /// Evaluate the robustness variants ([`variants`]).
    pub robustness: bool,
    /// Keep the first seed's traces (for figures).
    pub traces: bool,
    /// Worker threads (`None`: all cores).
    pub threads: Option<usize>,
    /// Called as seeds finish (phase = `compare` or a variant's id).
    pub progress: Option<&'a (dyn Fn(Progress) + Sync)>,
}

impl Default for CompareOptions<'_> {
    fn default() -> Self {
        Self {
            seeds: 1,
            robustness: true,
            traces: true,
            threads: None,
            progress: None,
        }
    }
}

/// The robustness variants of the report: (id, description, overrides).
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

/// Per seed: each controller's metrics (without the energy series, except for the first
/// seed), the findings of that seed, and the traces for the first seed.
struct SeedRuns {
    metrics: Vec<Metrics>,
    summaries: Vec<RunSummary>,
    findings: Vec<Finding>,
    traces: Option<Vec<Vec<Sample>>>,
}

fn run_seeds(
    s: &ValidScenario,
    contenders: &[Contender],
    engines: &[Runner],
    seeds: &[u64],
    keep_first: bool,
    phase: &str,
    progress: Option<&(dyn Fn(Progress) + Sync)>,
) -> Vec<SeedRuns> {
    let pair = (
        contenders
            .iter()
            .position(|k| k.kind() == Some(ControllerKind::Tsm)),
        contenders
            .iter()
            .position(|k| k.kind() == Some(ControllerKind::EsSosmc)),
    );
    let done = std::sync::atomic::AtomicU64::new(0);
    let total = seeds.len() as u64;
    // a progress callback that unwinds (to abort the call, as the Python binding does on
    // Ctrl-C) stops the runs not yet started; its payload is resumed once the workers return
    let aborted = std::sync::atomic::AtomicBool::new(false);
    let payload = std::sync::Mutex::new(None);
    // groups of up to LANES seeds run in the batched engine (SIMD lanes, bit for bit the single
    // runs); the first seed of a comparison that keeps traces runs alone with its observer
    let groups: Vec<(usize, &[u64])> = {
        let mut g = Vec::new();
        let mut i = 0;
        if keep_first && !seeds.is_empty() {
            g.push((0, &seeds[..1]));
            i = 1;
        }
        let width = group_size(seeds.len(), rayon::current_num_threads());
        while i < seeds.len() {
            let j = (i + width).min(seeds.len());
            g.push((i, &seeds[i..j]));
            i = j;
        }
        g
    };
    let runs: Vec<Option<SeedRuns>> = groups
        .par_iter()
        .flat_map_iter(|&(i0, group)| {
            let skip = aborted.load(std::sync::atomic::Ordering::Relaxed)
                // the group of a kept first seed runs below, with traces
                || (keep_first && i0 == 0);
            let batch: Vec<Vec<Metrics>> = if skip {
                Vec::new()
            } else {
                engines.iter().map(|e| e.run_many(group)).collect()
            };
            let out: Vec<Option<SeedRuns>> = group
                .iter()
                .enumerate()
                .map(|(j, &seed)| {
                    let i = i0 + j;
                    if aborted.load(std::sync::atomic::Ordering::Relaxed) {
                        return None;
                    }
                    let keep = keep_first && i == 0;
                    let mut traces = Vec::new();
                    let mut metrics: Vec<Metrics> = if keep {
                        engines
                            .iter()
                            .map(|e| {
                                let mut t = Vec::with_capacity(e.scenario().samples() as usize);
                                let m = e.run(seed, &mut t);
                                traces.push(t);
                                m
                            })
                            .collect()
                    } else if batch.is_empty() {
                        return None;
                    } else {
                        batch.iter().map(|ms| ms[j].clone()).collect()
                    };
                    let findings = match pair {
                        (Some(t), Some(e)) => {
                            evaluate_findings_on(s, &engines[e].nominal(), &metrics[t], &metrics[e])
                        }
                        _ => Vec::new(),
                    };
                    let summaries = engines
                        .iter()
                        .zip(&metrics)
                        .map(|(e, m)| e.summary(seed, m))
                        .collect();
                    if i != 0 {
                        for m in &mut metrics {
                            m.energy_series = Default::default();
                        }
                    }
                    let n = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
                    if let Some(p) = progress {
                        let report = || {
                            p(Progress {
                                phase,
                                done: n,
                                total,
                            })
                        };
                        if let Err(e) =
                            std::panic::catch_unwind(std::panic::AssertUnwindSafe(report))
                        {
                            aborted.store(true, std::sync::atomic::Ordering::Relaxed);
                            payload
                                .lock()
                                .unwrap_or_else(std::sync::PoisonError::into_inner)
                                .get_or_insert(e);
                            return None;
                        }
                    }
                    Some(SeedRuns {
                        metrics,
                        summaries,
                        findings,
                        traces: keep.then_some(traces),
                    })
                })
                .collect();
            out
        })
        .collect();
    if let Some(e) = payload
        .into_inner()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
    {
        std::panic::resume_unwind(e);
    }
    runs.into_iter().flatten().collect()
}

fn findings_of(runs: &[SeedRuns]) -> Vec<Finding> {
    if runs.iter().any(|r| r.findings.is_empty()) {
        return Vec::new();
    }
    let per_seed: Vec<Vec<Finding>> = runs.iter().map(|r| r.findings.clone()).collect();
    combine(&per_seed)
}

/// Runs the comparison of `contenders` on `scenario` (see the module docs).
pub fn compare(
    scenario: &ValidScenario,
    contenders: &[Contender],
    opts: &CompareOptions<'_>,
) -> Result<Comparison> {
    compare_on(scenario, None, contenders, opts)
}

/// [`compare`] on your own `plant` instead of the scenario's (`plant.kind`): every
/// controller, seed and robustness variant runs on it (one run at a time, see
/// `Engine::with_plant`), the findings and the prediction use its nominal model, and the
/// summary records its name (`custom_plant`: it cannot be rerun from the CLI).
pub fn compare_on(
    scenario: &ValidScenario,
    plant: Option<&CustomPlant>,
    contenders: &[Contender],
    opts: &CompareOptions<'_>,
) -> Result<Comparison> {
    check_contenders(contenders)?;
    if opts.seeds == 0 || opts.seeds > MAX_SEEDS {
        return Err(Error::Analysis(crate::AnalysisError::new(
            "seeds",
            opts.seeds as f64,
            format!("1 ..= {MAX_SEEDS}"),
        )));
    }
    if opts.traces && scenario.samples() > MAX_TRACE_SAMPLES {
        return Err(Error::input(format!(
            "duration = {} s is out of range for compare: its figures keep every sample, allowed at most {MAX_TRACE_SAMPLES} samples ({} s at {} Hz); use `smcbench run`, which streams",
            scenario.duration,
            MAX_TRACE_SAMPLES as f64 / scenario.sensor.rate,
            scenario.sensor.rate
        )));
    }
    in_pool(opts.threads, || {
        compare_in_pool(scenario, plant, contenders, opts)
    })?
}

fn compare_in_pool(
    s: &ValidScenario,
    plant: Option<&CustomPlant>,
    contenders: &[Contender],
    opts: &CompareOptions<'_>,
) -> Result<Comparison> {
    let engines = contenders
        .iter()
        .map(|c| c.engine_on(s, plant))
        .collect::<std::result::Result<Vec<_>, _>>()?;
    let seeds: Vec<u64> = (0..opts.seeds).map(|i| s.seed.wrapping_add(i)).collect();
    let mut runs = run_seeds(
        s,
        contenders,
        &engines,
        &seeds,
        opts.traces,
        "compare",
        opts.progress,
    );
    let names: Vec<String> = contenders.iter().map(|k| k.name().to_string()).collect();
    let mut summaries = BTreeMap::new();
    for (i, name) in names.iter().enumerate() {
        summaries.insert(name.clone(), runs[0].summaries[i].clone());
    }
    let mut statistics = BTreeMap::new();
    let mut settled = BTreeMap::new();
    for (i, name) in names.iter().enumerate() {
        let per: BTreeMap<String, Option<Stats>> = METRICS
            .iter()
            .filter(|m| m.stat)
            .map(|m| {
                (
                    m.name.to_string(),
                    Stats::of(runs.iter().filter_map(|r| (m.get)(&r.summaries[i]))),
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
    let nominal = engines[0].nominal();
    let prediction = crate::harmonic::harmonic_balance_on(s, &nominal).ok();
    let mut robustness = Vec::new();
    if opts.robustness {
        for (id, description, set) in variants() {
            let values = set
                .iter()
                .map(|a| smcbench_sim::scenario::parse_override(a))
                .collect::<std::result::Result<Vec<_>, _>>()?;
            let vs = s.with_values(&values, "robustness variant")?;
            let ve = contenders
                .iter()
                .map(|c| c.engine_on(&vs, plant))
                .collect::<std::result::Result<Vec<_>, _>>()?;
            let vr = run_seeds(&vs, contenders, &ve, &seeds, false, id, opts.progress);
            robustness.push(Variant {
                id: id.into(),
                description: description.into(),
                set,
                findings: findings_of(&vr),
            });
        }
    }
    let mut scenario = Scenario::clone(s);
    scenario.seed = seeds[0];
    let first = runs.swap_remove(0);
    let runs_custom_plant = first.summaries[0].custom_plant.clone();
    Ok(Comparison {
        summary: CompareSummary {
            version: env!("CARGO_PKG_VERSION").into(),
            seed: seeds[0],
            seeds,
            controllers: names,
            runs: summaries,
            statistics,
            settled,
            findings,
            prediction,
            robustness,
            custom_plant: runs_custom_plant,
            scenario,
        },
        traces: first.traces.unwrap_or_default(),
        metrics: first.metrics,
    })
}
