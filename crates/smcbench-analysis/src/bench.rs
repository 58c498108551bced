//! The figures a user needs to plan a study on this machine (`smcbench bench`).
//!
//! - `run_ms`: median wall time of one 1 s default run (no trace), per controller;
//! - `runs_per_s_1`, `runs_per_s_all`: Monte Carlo throughput (ES-SOSMC, distinct seeds) of
//!   the batched engine (`lanes` runs per batch in SIMD lanes, `simd` the instruction set it
//!   dispatched to) on one thread and on all `threads`; every run is simulated (nothing is
//!   refused in this scenario), and `single_runs_per_s_1` is the one-run-at-a-time rate;
//! - `step_ns`: one ES-SOSMC step including velocity estimation and σ_M detection;
//! - `accuracy_m`: the integrator's max |Δx| on the default run against a 64-substep
//!   reference, at the scenario's setting (recorded inputs replayed open loop).

use std::collections::BTreeMap;
use std::hint::black_box;
use std::time::Instant;

use rayon::prelude::*;
use serde::Serialize;
use smcbench_sim::batch::LANES;
use smcbench_sim::{integrator_accuracy, ControllerKind, Engine, ValidScenario};

use crate::error::{Error, Result};

/// What `bench --json` prints.
#[derive(Debug, Serialize)]
pub struct BenchOutput {
    /// Median single-run time per controller \[ms\].
    pub run_ms: BTreeMap<String, f64>,
    /// Runs per second on one thread.
    pub runs_per_s_1: f64,
    /// Runs per second on all threads.
    pub runs_per_s_all: f64,
    /// Runs per batch of the batched engine (SIMD lanes of `f64`).
    pub lanes: usize,
    /// The instruction set the batched plant step dispatched to on this machine.
    pub simd: String,
    /// Runs per second on one thread, one run at a time (not batched).
    pub single_runs_per_s_1: f64,
    /// The thread count of `runs_per_s_all`.
    pub threads: usize,
    /// runs_per_s_all / runs_per_s_1.
    pub speedup: f64,
    /// One ES-SOSMC controller step \[ns\].
    pub step_ns: f64,
    /// The integrator's max |Δx| at the setting in use \[m\].
    pub accuracy_m: f64,
    /// Integration substeps per sample in use.
    pub substeps: u32,
    /// The step-halving study on the default run without noise: max |Δx| \[m\] at 1, 2 and 4
    /// substeps against 64 (fourth order: each halving divides it by about 16).
    pub halving_m: Vec<(u32, f64)>,
    /// Repetitions behind each `run_ms` median.
    pub reps: u64,
    /// The processor, from /proc/cpuinfo when available.
    pub machine: String,
    /// Tool version.
    pub version: String,
}

fn cpu() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split_once(':'))
                .map(|(_, v)| v.trim().to_string())
        })
        .unwrap_or_else(|| std::env::consts::ARCH.to_string())
}

/// Runs per second of `runs` distinct seeds on `threads`, batched (groups of [`LANES`]) or
/// one at a time.
fn throughput(engine: &Engine, threads: usize, runs: u64, batched: bool) -> Result<f64> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| Error::Failed(e.to_string()))?;
    let seeds: Vec<u64> = (0..runs).collect();
    let start = Instant::now();
    let energy: f64 = pool.install(|| {
        if batched {
            seeds
                .par_chunks(LANES)
                .map(|c| engine.run_many(c).iter().map(|m| m.energy).sum::<f64>())
                .sum()
        } else {
            seeds
                .par_iter()
                .map(|&seed| engine.run(seed, &mut ()).energy)
                .sum()
        }
    });
    black_box(energy);
    Ok(runs as f64 / start.elapsed().as_secs_f64())
}

/// Measures everything on the embedded default scenario; `quick` takes fewer repetitions.
pub fn bench(quick: bool) -> Result<BenchOutput> {
    let s = ValidScenario::paper_default();
    let reps = if quick { 9 } else { 51 };
    let mut run_ms = BTreeMap::new();
    for kind in [ControllerKind::Tsm, ControllerKind::EsSosmc] {
        let e = Engine::new(&s, kind)?;
        e.run(0, &mut ()); // warm-up (FFT plan, caches)
        let mut t: Vec<f64> = (0..reps)
            .map(|seed| {
                let start = Instant::now();
                black_box(e.run(seed, &mut ()));
                start.elapsed().as_secs_f64() * 1e3
            })
            .collect();
        t.sort_by(f64::total_cmp);
        run_ms.insert(kind.name().to_string(), t[t.len() / 2]);
    }
    let es = Engine::new(&s, ControllerKind::EsSosmc)?;
    let threads = rayon::current_num_threads();
    let n1 = if quick { 80 } else { 1600 };
    let single_runs_per_s_1 = throughput(&es, 1, n1 / 4, false)?;
    let runs_per_s_1 = throughput(&es, 1, n1, true)?;
    let runs_per_s_all = throughput(&es, threads, n1 * threads as u64, true)?;
    // controller step: the loop on a recorded measurement sequence
    let mut trace = Vec::new();
    es.run(1, &mut trace);
    let xs: Vec<f64> = trace.iter().map(|q| q.x_meas - s.reference).collect();
    let mut ctl = ControllerKind::EsSosmc
        .control_loop(s.parts())
        .map_err(|e| Error::Failed(e.to_string()))?;
    let passes = if quick { 50 } else { 500 };
    let start = Instant::now();
    let mut acc = 0.0;
    for _ in 0..passes {
        ctl.reset();
        for &x in &xs {
            acc += ctl.update(black_box(x)).u_sm;
        }
    }
    black_box(acc);
    let step_ns = start.elapsed().as_secs_f64() * 1e9 / (passes * xs.len()) as f64;
    let accuracy_m = integrator_accuracy(&es, 1, &[s.integrator.substeps], 64)[0].1;
    let mut quiet = s.clone().into_inner();
    quiet.sensor.noise_std = 0.0;
    let halving_m = integrator_accuracy(
        &Engine::new(&quiet.validate()?, ControllerKind::EsSosmc)?,
        1,
        &[1, 2, 4],
        64,
    );
    let out = BenchOutput {
        run_ms,
        runs_per_s_1,
        runs_per_s_all,
        lanes: LANES,
        simd: smcbench_sim::batch::instruction_set().into(),
        single_runs_per_s_1,
        threads,
        speedup: runs_per_s_all / runs_per_s_1,
        step_ns,
        accuracy_m,
        substeps: s.integrator.substeps,
        halving_m,
        reps,
        machine: cpu(),
        version: env!("CARGO_PKG_VERSION").into(),
    };
    Ok(out)
}
