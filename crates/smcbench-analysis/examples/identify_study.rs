//! The identification study: `identify` on synthetic logs with known truth, 8 seeds, first
//! from TSM + ES-SOSMC log pairs, then from one log at a time of each controller. Prints the
//! per-parameter errors and the 99 % interval coverage (the README quotes them) and exits
//! non-zero when a seed misses a tolerance. CI runs it:
//!
//! ```sh
//! cargo run --release -p smcbench-analysis --example identify_study
//! ```

use smcbench_analysis::rig::{identify, IdentifyOptions, Log};
use smcbench_sim::{ControllerKind, Engine, Sample, Scenario};

#[path = "../tests/analysis/synthetic.rs"]
mod synthetic;

use synthetic::{log_of, tolerances, truth};

fn main() {
    let t = std::time::Instant::now();
    // the pair study: every seed within every tolerance, each truth inside its 99 % interval
    // in most seeds, the identified scenario reproducing each log's energy and settling time
    study(1..=8);
    // one log per fit: the gain and the gravity residual still within the pair's tolerances
    single_logs_8_seeds_each_controller();
    eprintln!(
        "identify study passed in {:.1} s",
        t.elapsed().as_secs_f64()
    );
}

/// The noise seeds of pair `seed`'s TSM and ES-SOSMC logs: distinct, so the two logs do not
/// share one noise sequence (which would understate the pair's spread).
fn pair_seeds(seed: u64) -> [u64; 2] {
    [seed, seed + 1000]
}

/// One seed: identify from its TSM and ES-SOSMC logs together; per parameter the error
/// (relative or absolute as in the tolerance) and whether the truth is inside the 99 %
/// interval; and per controller the identified scenario's energy and settling time relative
/// to the run that made the log.
#[allow(clippy::type_complexity)]
fn one_seed(seed: u64) -> (Vec<(&'static str, f64, bool)>, Vec<(f64, f64, f64)>, f64) {
    let s = truth();
    let kinds = [ControllerKind::Tsm, ControllerKind::EsSosmc];
    // each log its own noise realization, as two experiments on a rig record
    let seeds = pair_seeds(seed);
    let runs: Vec<_> = kinds
        .iter()
        .zip(seeds)
        .map(|(&k, sd)| log_of(&s, k, sd))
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
    let mut errs = Vec::new();
    for (name, truth, _, rel) in tolerances(&s) {
        let p = id.parameters.iter().find(|p| p.name == name).unwrap();
        let e = if rel {
            (p.value - truth) / truth
        } else {
            p.value - truth
        };
        let [lo, hi] = p.ci99.unwrap();
        errs.push((name, e, lo <= truth && truth <= hi));
    }
    let p = id.parameters.iter().find(|p| p.name == "cogging").unwrap();
    let [lo, hi] = p.ci99.unwrap();
    let c = s.disturbance.cogging;
    errs.push(("cogging", (p.value - c) / c, lo <= c && c <= hi));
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
            (a, b) => panic!("seed {seed} {k:?}: settling time of the log's run {a:?}, of the identified scenario {b:?}"),
        };
        let sq: f64 = a.iter().zip(&b).map(|(p, q)| (p.x - q.x).powi(2)).sum();
        let dx = (sq / a.len() as f64).sqrt() / s.sensor.noise_std;
        repro.push((de, dt, dx));
    }
    (errs, repro, secs)
}

fn study(seeds: std::ops::RangeInclusive<u64>) {
    let s = truth();
    let tol = tolerances(&s);
    let results: Vec<_> = seeds.clone().map(one_seed).collect();
    let n = results.len();
    eprintln!("identify on {n} seeds (TSM + ES-SOSMC logs per seed), truth K = 3.0, mu = 2 ms, F_c = 0.35, b = 1.5:");
    eprintln!(
        "{:18} {:>12} {:>12} {:>12}",
        "parameter", "mean |err|", "worst |err|", "99 % cover"
    );
    for (i, name) in [
        "gain",
        "lag",
        "gravity_residual",
        "coulomb",
        "viscous",
        "cogging",
    ]
    .iter()
    .enumerate()
    {
        let e: Vec<f64> = results.iter().map(|r| r.0[i].1.abs()).collect();
        let cover = results.iter().filter(|r| r.0[i].2).count();
        let unit = if *name == "gravity_residual" { "N" } else { "" };
        let pct = |v: f64| {
            if unit.is_empty() {
                format!("{:.1} %", 100.0 * v)
            } else {
                format!("{v:.4} N")
            }
        };
        eprintln!(
            "{name:18} {:>12} {:>12} {:>9}/{n}",
            pct(e.iter().sum::<f64>() / n as f64),
            pct(e.iter().fold(0.0, |a: f64, b| a.max(*b))),
            cover
        );
    }
    for (j, kind) in ["tsm", "es-sosmc"].iter().enumerate() {
        let de = results.iter().map(|r| r.1[j].0.abs()).fold(0.0, f64::max);
        let dt = results.iter().map(|r| r.1[j].1.abs()).fold(0.0, f64::max);
        let dx = results.iter().map(|r| r.1[j].2).fold(0.0, f64::max);
        eprintln!("{kind}: identified scenario vs log: worst |energy error| {:.2} %, worst position RMS difference {:.2} sigma_n, worst |settling-time error| {:.1} % (not a criterion: see below)", 100.0 * de, dx, 100.0 * dt);
    }
    let secs: f64 = results.iter().map(|r| r.2).sum();
    eprintln!("{:.1} s per seed", secs / n as f64);
    for (seed, (errs, repro, _)) in seeds.zip(&results) {
        for ((name, e, _), (_, _, tolv, _)) in errs.iter().zip(&tol) {
            assert!(
                e.abs() <= *tolv,
                "seed {seed}: {name} error {e} beyond {tolv}"
            );
        }
        // the settling time is the last exit from the ±1 % band: where the steady state sits
        // near the band's edge (an uncompensated gravity residual), a trajectory within a
        // fraction of the noise of the log's exits a few noise spikes earlier or later, so the
        // trajectory is the criterion and the settling time is printed only
        for (de, _, dx) in repro {
            assert!(
                de.abs() <= 0.05 && *dx <= 1.0,
                "seed {seed}: energy {de}, position RMS difference {dx} sigma_n"
            );
        }
    }
    for i in 0..6 {
        let cover = results.iter().filter(|r| r.0[i].2).count();
        assert!(
            2 * cover > n,
            "{}: truth inside the 99 % interval for {cover} of {n} seeds",
            results[0].0[i].0
        );
    }
}

/// One log at a time (8 seeds × 2 controllers): less data than a pair, so wider intervals;
/// the gain and the gravity residual still meet the pair's tolerances on every log. Prints
/// the per-parameter errors and interval coverage (the README quotes them).
fn single_logs_8_seeds_each_controller() {
    let s = truth();
    let names = [
        "gain",
        "lag",
        "gravity_residual",
        "coulomb",
        "viscous",
        "cogging",
    ];
    let r_true = s.plant.gain * s.plant.gravity_compensation - s.plant.gravity;
    let truths = [s.plant.gain, s.plant.lag, r_true, 0.35, 1.5, 0.2];
    for kind in [ControllerKind::Tsm, ControllerKind::EsSosmc] {
        let mut errs = vec![Vec::new(); 6];
        let mut cover = [0usize; 6];
        for seed in 1..=8 {
            let (log, _) = log_of(&s, kind, seed);
            let id = identify(
                &[log],
                &Scenario::paper_default(),
                &IdentifyOptions::new(0.538),
            )
            .unwrap();
            for (i, p) in id.parameters.iter().enumerate() {
                let e = if i == 2 {
                    p.value - truths[i]
                } else {
                    p.value / truths[i] - 1.0
                };
                errs[i].push(e.abs());
                let [lo, hi] = p.ci99.unwrap();
                cover[i] += (lo <= truths[i] && truths[i] <= hi) as usize;
            }
            assert!(errs[0].last().unwrap() < &0.03, "{kind:?} seed {seed}: K");
            assert!(errs[2].last().unwrap() < &0.05, "{kind:?} seed {seed}: r");
        }
        eprintln!("{kind:?}, one log per fit, 8 seeds:");
        for i in 0..6 {
            let mean = errs[i].iter().sum::<f64>() / 8.0;
            let worst = errs[i].iter().fold(0.0f64, |a, b| a.max(*b));
            let f = |v: f64| {
                if i == 2 {
                    format!("{v:.4} N")
                } else {
                    format!("{:.1} %", 100.0 * v)
                }
            };
            eprintln!(
                "  {:18} mean {:>10} worst {:>10} 99 % cover {}/8",
                names[i],
                f(mean),
                f(worst),
                cover[i]
            );
        }
    }
}
