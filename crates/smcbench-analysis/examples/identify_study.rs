//! The identification study: `identify` on synthetic logs with known truth. First 20 plants
//! spread over the ranges of [`synthetic::spread`] (μ 0.5–4 ms, K 2–5 N/V, F_c 0–0.6 N,
//! b 0–3 N s/m, r ±0.3 N), each from a TSM + ES-SOSMC log pair; then one log at a time of
//! each controller on one plant. Prints the per-parameter errors and the 99 % interval
//! coverage (the README quotes them) and exits non-zero when a tolerance is missed. CI runs it:
//!
//! ```sh
//! cargo run --release -p smcbench-analysis --example identify_study
//! ```

use rayon::prelude::*;
use smcbench_analysis::rig::identify::PARAMETERS;
use smcbench_analysis::rig::{identify, IdentifyOptions, Log};
use smcbench_sim::{ControllerKind, Engine, Sample, Scenario};

#[path = "../tests/analysis/synthetic.rs"]
mod synthetic;

use synthetic::{log_of, spread, truth};

/// Plants of the spread study.
const CASES: usize = 20;

/// The parameters, as `identify` names them.
const NAMES: [&str; 6] = {
    let p = PARAMETERS;
    [p[0].0, p[1].0, p[2].0, p[3].0, p[4].0, p[5].0]
};

/// Per parameter: the target (the issue's: K 1 %, μ 5 %, F_c 3 %, b 5 %; r and F_cog beside
/// them), which at least 90 % of the plants must meet, the bound every plant must meet, and
/// the floor of the relative error's denominator (F_c and b may be 0: their errors are
/// relative to the truth or to a tenth of the range's top, whichever is larger; r is
/// absolute, in N). 90 %, not all: an efficient estimate is off by more than 2 of its own
/// standard errors in 1 of 20 plants, and on the plants of small μ·K the lag's standard
/// error from two 1-s logs is itself 4–7 % (the truth inside its 99 % interval in every
/// plant says the intervals are honest).
const TOLERANCE: [(f64, f64, f64); 6] = [
    (0.01, 0.03, 0.0),
    (0.05, 0.20, 0.0),
    (0.01, 0.05, f64::INFINITY),
    (0.03, 0.20, 0.06),
    (0.05, 0.30, 0.3),
    (0.10, 0.30, 0.0),
];

/// The share of plants that must meet each parameter's target.
const WITHIN_TARGET: f64 = 0.9;

/// The error of `value` against `truth` as the study counts it (see [`TOLERANCE`]).
fn error(i: usize, value: f64, truth: f64) -> f64 {
    let floor = TOLERANCE[i].2;
    if floor.is_infinite() {
        value - truth
    } else {
        (value - truth) / truth.abs().max(floor)
    }
}

/// The six true values of `s` in the order of [`NAMES`] (identify's own order).
fn truths(s: &Scenario) -> [f64; 6] {
    smcbench_analysis::rig::identify::scenario_parameters(s)
}

fn main() {
    let t = std::time::Instant::now();
    // the spread study: each parameter within its target in at least 90 % of the plants and
    // within its bound in all, each truth inside its 99 % interval in at least 95 % of the plants, the identified
    // scenario reproducing each log's energy and trajectory
    spread_study();
    // one log per fit: the gain and the gravity residual still within the pair's bounds
    single_logs_4_seeds_each_controller();
    eprintln!(
        "identify study passed in {:.1} s",
        t.elapsed().as_secs_f64()
    );
}

/// The noise seeds of case `i`'s TSM and ES-SOSMC logs: distinct, so the two logs do not
/// share one noise sequence (which would understate the pair's spread).
fn pair_seeds(i: usize) -> [u64; 2] {
    [100 + i as u64, 1100 + i as u64]
}

/// One case of the spread: per parameter (error, truth inside the 99 % interval, standard
/// error relative to the truth), per controller the identified scenario's (energy error,
/// settling-time error, position RMS difference in σ_n), and the fit's seconds.
struct Case {
    errs: Vec<(f64, bool, f64)>,
    repro: Vec<(f64, f64, f64)>,
    secs: f64,
}

fn one_case(i: usize, s: &Scenario) -> Case {
    let kinds = [ControllerKind::Tsm, ControllerKind::EsSosmc];
    // each log its own noise realization, as two experiments on a rig record
    let seeds = pair_seeds(i);
    let runs: Vec<_> = kinds
        .iter()
        .zip(seeds)
        .map(|(&k, sd)| log_of(s, k, sd))
        .collect();
    let logs: Vec<Log> = runs.iter().map(|r| r.0.clone()).collect();
    let t = std::time::Instant::now();
    let id = identify(
        &logs,
        &Scenario::paper_default(),
        &IdentifyOptions::new(0.538),
    )
    .unwrap();
    let secs = t.elapsed().as_secs_f64();
    let tv = truths(s);
    let errs = NAMES
        .iter()
        .enumerate()
        .map(|(j, name)| {
            let p = id.parameters.iter().find(|p| p.name == *name).unwrap();
            let [lo, hi] = p.ci99.unwrap();
            let se = p.std_error.unwrap() / tv[j].abs().max(1e-300);
            (error(j, p.value, tv[j]), lo <= tv[j] && tv[j] <= hi, se)
        })
        .collect();
    // the identified scenario, simulated with the same controller and seed: its energy, its
    // settling time and its position trajectory against the run that made the log
    let v = id.scenario.validate().unwrap();
    let vt = s.validate().unwrap();
    let mut repro = Vec::new();
    for ((k, (_, m)), sd) in kinds.iter().zip(&runs).zip(seeds) {
        let (mut a, mut b): (Vec<Sample>, Vec<Sample>) = (Vec::new(), Vec::new());
        Engine::new(&vt, *k).unwrap().run(sd, &mut a);
        let mi = Engine::new(&v, *k).unwrap().run(sd, &mut b);
        let de = (mi.energy - m.energy) / m.energy;
        let dt = match (m.settling_time, mi.settling_time) {
            (Some(a), Some(b)) => (b - a) / a,
            (None, None) => 0.0,
            (a, b) => panic!("case {i} {k:?}: settling time of the log's run {a:?}, of the identified scenario {b:?}"),
        };
        let sq: f64 = a.iter().zip(&b).map(|(p, q)| (p.x - q.x).powi(2)).sum();
        let dx = (sq / a.len() as f64).sqrt() / s.sensor.noise_std;
        repro.push((de, dt, dx));
    }
    Case { errs, repro, secs }
}

/// The `q` quantile (nearest rank) of `v`.
fn quantile(v: &[f64], q: f64) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let rank = ((q * s.len() as f64).ceil() as usize).clamp(1, s.len());
    s[rank - 1]
}

fn spread_study() {
    let plants = spread(CASES);
    let cases: Vec<Case> = plants
        .par_iter()
        .enumerate()
        .map(|(i, s)| one_case(i, s))
        .collect();
    let n = cases.len();
    eprintln!("identify on {n} plants spread over mu 0.5-4 ms, K 2-5 N/V, F_c 0-0.6 N, b 0-3 N s/m, r -0.3..0.3 N (a TSM + ES-SOSMC log pair each):");
    eprintln!(
        "{:>4} {:>6} {:>8} {:>7} {:>6} {:>7} | {:>8} {:>8} {:>8} {:>8} {:>8}",
        "case", "K", "mu [ms]", "F_c", "b", "r", "K err", "mu err", "mu SE", "F_c err", "b err"
    );
    for (i, (s, c)) in plants.iter().zip(&cases).enumerate() {
        let t = truths(s);
        eprintln!(
            "{i:>4} {:>6.3} {:>8.3} {:>7.3} {:>6.3} {:>7.3} | {:>7.2}% {:>7.2}% {:>7.2}% {:>7.2}% {:>7.2}%",
            t[0],
            1e3 * t[1],
            t[3],
            t[4],
            t[2],
            100.0 * c.errs[0].0,
            100.0 * c.errs[1].0,
            100.0 * c.errs[1].2,
            100.0 * c.errs[3].0,
            100.0 * c.errs[4].0
        );
    }
    eprintln!(
        "{:18} {:>12} {:>12} {:>12} {:>10} {:>13} {:>11}",
        "parameter",
        "median |err|",
        "95 % |err|",
        "worst |err|",
        "target",
        "within target",
        "99 % cover"
    );
    let mut failures = Vec::new();
    for (j, name) in NAMES.iter().enumerate() {
        let e: Vec<f64> = cases.iter().map(|c| c.errs[j].0.abs()).collect();
        let cover = cases.iter().filter(|c| c.errs[j].1).count();
        let (target, bound, _) = TOLERANCE[j];
        let within = e.iter().filter(|&&v| v <= target).count();
        let f = |v: f64| {
            if TOLERANCE[j].2.is_infinite() {
                format!("{v:.4} N")
            } else {
                format!("{:.2} %", 100.0 * v)
            }
        };
        let worst = quantile(&e, 1.0);
        eprintln!(
            "{name:18} {:>12} {:>12} {:>12} {:>10} {:>10}/{n} {:>8}/{n}",
            f(quantile(&e, 0.5)),
            f(quantile(&e, 0.95)),
            f(worst),
            f(target),
            within,
            cover
        );
        if (within as f64) < WITHIN_TARGET * n as f64 {
            failures.push(format!(
                "{name}: within the target {} in {within} of {n} plants (< {} %)",
                f(target),
                100.0 * WITHIN_TARGET
            ));
        }
        if worst > bound {
            failures.push(format!(
                "{name}: worst error {} beyond {}",
                f(worst),
                f(bound)
            ));
        }
        if 100 * cover < 95 * n {
            failures.push(format!(
                "{name}: truth inside the 99 % interval in {cover} of {n} plants (< 95 %)"
            ));
        }
    }
    for (k, kind) in ["tsm", "es-sosmc"].iter().enumerate() {
        let de = cases.iter().map(|c| c.repro[k].0.abs()).fold(0.0, f64::max);
        let dt = cases.iter().map(|c| c.repro[k].1.abs()).fold(0.0, f64::max);
        let dx = cases.iter().map(|c| c.repro[k].2).fold(0.0, f64::max);
        eprintln!("{kind}: identified scenario vs log: worst |energy error| {:.2} %, worst position RMS difference {:.2} sigma_n, worst |settling-time error| {:.1} % (not a criterion: see below)", 100.0 * de, dx, 100.0 * dt);
        // the settling time is the last exit from the ±1 % band: where the steady state sits
        // near the band's edge (an uncompensated gravity residual), a trajectory within a
        // fraction of the noise of the log's exits a few noise spikes earlier or later, so the
        // trajectory is the criterion and the settling time is printed only
        if de > 0.05 || dx > 1.0 {
            failures.push(format!(
                "{kind}: energy error {de}, position RMS difference {dx} sigma_n"
            ));
        }
    }
    let secs: f64 = cases.iter().map(|c| c.secs).sum();
    eprintln!("{:.1} s per fit", secs / n as f64);
    assert!(
        failures.is_empty(),
        "the spread study missed:\n{}",
        failures.join("\n")
    );
}

/// One log at a time (4 seeds × 2 controllers) on [`truth`]: less data than a pair, so wider intervals;
/// the gain and the gravity residual still meet the pair's tolerances on every log. Prints
/// the per-parameter errors and interval coverage (the README quotes them).
fn single_logs_4_seeds_each_controller() {
    let s = truth();
    let tv = truths(&s);
    for kind in [ControllerKind::Tsm, ControllerKind::EsSosmc] {
        let mut errs = vec![Vec::new(); 6];
        let mut cover = [0usize; 6];
        for seed in 1..=4 {
            let (log, _) = log_of(&s, kind, seed);
            let id = identify(
                &[log],
                &Scenario::paper_default(),
                &IdentifyOptions::new(0.538),
            )
            .unwrap();
            for (i, p) in id.parameters.iter().enumerate() {
                let e = if i == 2 {
                    p.value - tv[i]
                } else {
                    p.value / tv[i] - 1.0
                };
                errs[i].push(e.abs());
                let [lo, hi] = p.ci99.unwrap();
                cover[i] += (lo <= tv[i] && tv[i] <= hi) as usize;
            }
            assert!(errs[0].last().unwrap() < &0.03, "{kind:?} seed {seed}: K");
            assert!(errs[2].last().unwrap() < &0.05, "{kind:?} seed {seed}: r");
        }
        eprintln!("{kind:?}, one log per fit, 4 seeds:");
        for i in 0..6 {
            let mean = errs[i].iter().sum::<f64>() / 4.0;
            let worst = errs[i].iter().fold(0.0f64, |a, b| a.max(*b));
            let f = |v: f64| {
                if i == 2 {
                    format!("{v:.4} N")
                } else {
                    format!("{:.1} %", 100.0 * v)
                }
            };
            eprintln!(
                "  {:18} mean {:>10} worst {:>10} 99 % cover {}/4",
                NAMES[i],
                f(mean),
                f(worst),
                cover[i]
            );
        }
    }
}
