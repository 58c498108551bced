//! `identify` on synthetic experiments with known truth.

use smcbench_analysis::rig::{identify, ControlSignal, IdentifyOptions, Log, LogFormat};
use smcbench_sim::{ControllerKind, Engine, Sample, Scenario};

fn truth() -> Scenario {
    let mut s = Scenario::paper_default();
    s.plant.gain = 3.0;
    s.plant.lag = 2.0e-3;
    s.disturbance.coulomb = 0.35;
    s.disturbance.viscous = 1.5;
    s
}

fn log_of(s: &Scenario, kind: ControllerKind, seed: u64) -> (Log, smcbench_sim::Metrics) {
    let v = s.validate().unwrap();
    let mut trace: Vec<Sample> = Vec::new();
    let m = Engine::new(&v, kind).unwrap().run(seed, &mut trace);
    (
        Log {
            origin: format!("{}-{seed}", kind.name()),
            rate: s.sensor.rate,
            t0: 0.0,
            x: trace.iter().map(|q| q.x_meas).collect(),
            control: trace.iter().map(|q| q.u_sm).collect(),
            signal: ControlSignal::USm,
            format: LogFormat::default(),
        },
        m,
    )
}

/// (name, true value, tolerance, relative?) of the issue's tolerances.
fn tolerances(s: &Scenario) -> [(&'static str, f64, f64, bool); 5] {
    let r = s.plant.gain * s.plant.gravity_compensation - s.plant.gravity;
    [
        ("gain", s.plant.gain, 0.03, true),
        ("lag", s.plant.lag, 0.20, true),
        ("gravity_residual", r, 0.05, false),
        ("coulomb", s.disturbance.coulomb, 0.20, true),
        ("viscous", s.disturbance.viscous, 0.30, true),
    ]
}

/// One seed: identify from its TSM and ES-SOSMC logs together; per parameter the error
/// (relative or absolute as in the tolerance) and whether the truth is inside the 99 %
/// interval; and per controller the identified scenario's energy and settling time relative
/// to the run that made the log.
#[allow(clippy::type_complexity)]
fn one_seed(seed: u64) -> (Vec<(&'static str, f64, bool)>, Vec<(f64, f64)>, f64) {
    let s = truth();
    let kinds = [ControllerKind::Tsm, ControllerKind::EsSosmc];
    let runs: Vec<_> = kinds.iter().map(|&k| log_of(&s, k, seed)).collect();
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
    // the identified scenario, simulated with the same controller and seed
    let v = id.scenario.validate().unwrap();
    let mut repro = Vec::new();
    for (k, (_, m)) in kinds.iter().zip(&runs) {
        let mi = Engine::new(&v, *k).unwrap().run(seed, &mut ());
        let de = (mi.energy - m.energy) / m.energy;
        let dt = match (m.settling_time, mi.settling_time) {
            (Some(a), Some(b)) => (b - a) / a,
            (None, None) => 0.0,
            (a, b) => panic!("seed {seed} {k:?}: settling time of the log's run {a:?}, of the identified scenario {b:?}"),
        };
        repro.push((de, dt));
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
        eprintln!("{kind}: identified scenario vs log: worst |energy error| {:.2} %, worst |settling-time error| {:.2} %", 100.0 * de, 100.0 * dt);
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
        for (de, dt) in repro {
            assert!(
                de.abs() <= 0.05 && dt.abs() <= 0.05,
                "seed {seed}: energy {de}, settling {dt}"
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

/// The issue's study: 8 seeds × the two controllers.
#[test]
#[cfg_attr(
    debug_assertions,
    ignore = "the 8-seed study runs in release: cargo test --release -p smcbench-analysis --test identify"
)]
fn identify_recovers_the_truth_on_8_seeds_and_two_controllers() {
    study(1..=8);
}

/// The quick version for the debug test run: the gain and the gravity residual from one TSM
/// log, the other parameters held at the truth.
#[test]
fn identify_gain_and_gravity_residual_from_one_log() {
    let s = truth();
    let (log, _) = log_of(&s, ControllerKind::Tsm, 11);
    let mut start = s.clone();
    start.plant.gain = 3.28;
    start.plant.gravity = 5.27 - 0.2;
    let mut o = IdentifyOptions::new(0.538);
    o.fixed = ["lag", "coulomb", "viscous", "cogging"]
        .map(String::from)
        .to_vec();
    let id = identify(&[log], &start, &o).unwrap();
    let k = &id.parameters[0];
    let r = &id.parameters[2];
    assert!((k.value / 3.0 - 1.0).abs() < 0.03, "K = {}", k.value);
    let r_true = 3.0 * 1.61 - 5.27;
    assert!((r.value - r_true).abs() < 0.05, "r = {}", r.value);
    assert!(k.determined && r.determined && !id.parameters[1].determined);
    assert!(id.parameters[1].fixed && id.parameters[1].std_error.is_none());
    // the residual is the sensor noise
    assert!(
        (id.residual_rms / s.sensor.noise_std - 1.0).abs() < 0.05,
        "{}",
        id.residual_rms
    );
    // identified.toml is a complete scenario with the fitted values
    let back = Scenario::from_toml(&id.scenario.to_toml(), "identified.toml", &[]).unwrap();
    assert_eq!(back.plant.gain, k.value);
    assert_eq!(back.plant.mass, 0.538);
    assert!(
        (back.plant.gain * back.plant.gravity_compensation - back.plant.gravity - r.value).abs()
            < 1e-12
    );
}

/// Data without motion (the steady state of a log only) cannot determine the friction
/// parameters: the fit says so, with numbers.
#[test]
#[cfg_attr(
    debug_assertions,
    ignore = "runs in release: cargo test --release -p smcbench-analysis --test identify"
)]
fn data_without_motion_do_not_determine_everything() {
    let s = truth();
    let (mut log, _) = log_of(&s, ControllerKind::Tsm, 3);
    log.x.drain(..6000);
    log.control.drain(..6000);
    let id = identify(
        &[log],
        &Scenario::paper_default(),
        &IdentifyOptions::new(0.538),
    )
    .unwrap();
    for p in &id.parameters {
        eprintln!(
            "{:18} {:>12.5} ± {:>10.5} {:?}",
            p.name,
            p.value,
            p.std_error.unwrap_or(f64::NAN),
            p.note
        );
    }
    let flagged: Vec<_> = id.parameters.iter().filter(|p| !p.determined).collect();
    assert!(
        !flagged.is_empty(),
        "a steady state determines every parameter?"
    );
    let about_parameters: Vec<_> = id
        .warnings
        .iter()
        .filter(|w| {
            !w.starts_with("the residual RMS") && !w.starts_with("the logs carry no transient")
        })
        .collect();
    assert_eq!(about_parameters.len(), flagged.len());
    for w in about_parameters {
        assert!(
            w.contains("relative standard error")
                || w.contains("correlation")
                || w.contains("no transient in the logs"),
            "{w}"
        );
    }
    // a steady state alone carries no transient: nothing fitted to it is determined
    assert!(!id.transient);
    assert_eq!(flagged.len(), 6);
    assert_eq!(id.undetermined.len(), 6);
}

fn rig_log(file: &str) -> Log {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../testdata/rig");
    let format = LogFormat::load(&dir.join("log-format.toml")).unwrap();
    Log::read(&dir.join(file), &format).unwrap()
}

/// The gain and the gravity residual free, the rest held: a quick fit.
fn quick(mass: f64) -> IdentifyOptions {
    let mut o = IdentifyOptions::new(mass);
    o.fixed = ["lag", "coulomb", "viscous", "cogging"]
        .map(String::from)
        .to_vec();
    o
}

/// Issue 22 class 3: the steady-state-only cut of the example TSM log (rows 6001 on) once
/// came out with every parameter "determined"; it carries no transient, so none is.
#[test]
fn the_steady_state_cut_of_the_rig_log_determines_nothing() {
    let mut log = rig_log("rig-tsm.csv");
    log.x.drain(..6000);
    log.control.drain(..6000);
    assert_eq!(log.len(), 4000);
    let id = identify(&[log], &Scenario::paper_default(), &quick(0.538)).unwrap();
    assert!(!id.transient, "{:?}", id.excursion_to_noise);
    let r = id.excursion_to_noise.unwrap();
    assert!(r > 1.0 && r < 20.0, "{r}");
    assert_eq!(id.undetermined, vec!["gain", "gravity_residual"]);
    for p in id.parameters.iter().filter(|p| !p.fixed) {
        assert!(!p.determined, "{} determined from a steady state", p.name);
        assert!(p
            .note
            .as_deref()
            .unwrap()
            .contains("no transient in the logs"));
    }
    assert!(id.warnings[0].starts_with("the logs carry no transient"));
    // the whole log holds the step: the same two parameters are determined
    let id = identify(
        &[rig_log("rig-tsm.csv")],
        &Scenario::paper_default(),
        &quick(0.538),
    )
    .unwrap();
    assert!(
        id.transient && id.undetermined.is_empty(),
        "{:?}",
        id.warnings
    );
}

/// Issue 22 class 3: a mass of 1e-300 or 1e300 kg (the plant blows up or never moves), or
/// a degenerate cogging-period search (periods of 1e-300 m), left every estimate at its
/// initial value with standard error 0, "determined". Every one is undetermined now, with
/// the reason, whatever the parameters fitted.
#[test]
fn a_fit_the_residuals_do_not_depend_on_determines_nothing() {
    let log = rig_log("rig-tsm.csv");
    let s = Scenario::paper_default();
    let mut degenerate = IdentifyOptions::new(0.538);
    degenerate.cogging_periods = vec![1e-300, 2e-300];
    let mut all_free_huge = IdentifyOptions::new(1e300);
    all_free_huge.fixed.clear();
    for (what, o) in [
        ("mass 1e-300", quick(1e-300)),
        ("mass 1e300", quick(1e300)),
        ("mass 1e300, all six", all_free_huge),
        ("cogging periods 1e-300", degenerate),
    ] {
        let id = identify(std::slice::from_ref(&log), &s, &o).unwrap();
        let fitted: Vec<_> = id.parameters.iter().filter(|p| !p.fixed).collect();
        assert!(!fitted.is_empty());
        for p in &fitted {
            assert!(!p.determined, "{what}: {} determined: {:?}", p.name, p);
            let note = p.note.as_deref().unwrap();
            assert!(
                note.contains("do not depend on it") || note.contains("standard error 0"),
                "{what}: {}: {note}",
                p.name
            );
        }
        assert_eq!(id.undetermined.len(), fitted.len(), "{what}");
    }
}

/// Issue 22 class 5: `--window` had no lower bound (1 ms windows ran past 150 s with no
/// progress). A window needs 50 samples, the logs at most MAX_WINDOWS windows; both are
/// refused before any fitting, naming the flag, the value and the bound in seconds.
#[test]
fn tiny_or_too_many_windows_are_refused_before_fitting() {
    use smcbench_analysis::rig::identify::{MAX_WINDOWS, MIN_WINDOW_SAMPLES};
    let log = rig_log("rig-tsm.csv");
    let s = Scenario::paper_default();
    for w in [1e-3, 1e-4, 4.9e-3] {
        let mut o = IdentifyOptions::new(0.538);
        o.window = w;
        let t = std::time::Instant::now();
        let e = identify(std::slice::from_ref(&log), &s, &o)
            .unwrap_err()
            .to_string();
        assert!(t.elapsed().as_secs_f64() < 1.0);
        assert!(e.starts_with(&format!("--window {w} s")), "{e}");
        assert!(
            e.contains(&format!("at least {MIN_WINDOW_SAMPLES} samples"))
                && e.contains("--window >= 0.005 s at this rate"),
            "{e}"
        );
    }
    // 5 ms is 50 samples: allowed by the size, but ten logs of them are too many windows
    let logs = vec![log; 10];
    let mut o = IdentifyOptions::new(0.538);
    o.window = 0.005;
    let e = identify(&logs, &s, &o).unwrap_err().to_string();
    assert!(
        e.contains(&format!("more than {MAX_WINDOWS} windows")) && e.contains("--window >= 0.1 s"),
        "{e}"
    );
    // progress: one report per optimizer stage, the last one at the total
    let seen = std::sync::Mutex::new(Vec::new());
    let f = |p: smcbench_analysis::Progress| seen.lock().unwrap().push((p.done, p.total));
    let o = quick(0.538);
    smcbench_analysis::rig::identify_with_progress(&logs[..1], &s, &o, Some(&f)).unwrap();
    let seen = seen.into_inner().unwrap();
    assert_eq!(seen, vec![(1, 2), (2, 2)]);
}

/// One log at a time (8 seeds × 2 controllers): less data than a pair, so wider intervals;
/// the gain and the gravity residual still meet the pair's tolerances on every log. Prints
/// the per-parameter errors and interval coverage (the README quotes them).
#[test]
#[ignore = "a 1-minute study in release, run by CI: cargo test --release -p smcbench-analysis --test identify -- --include-ignored"]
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

/// The README's example logs (testdata/rig, a rig's units), each alone and as a pair: the
/// truth within the issue's tolerances, nothing left but noise. The TSM log alone once sent
/// the optimizer to a negative F_c (before the staged start): a regression test.
#[test]
#[cfg_attr(
    debug_assertions,
    ignore = "runs in release: cargo test --release -p smcbench-analysis --test identify"
)]
fn the_example_rig_logs() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../testdata/rig");
    let format = LogFormat::load(&dir.join("log-format.toml")).unwrap();
    let read = |f: &str| Log::read(&dir.join(f), &format).unwrap();
    let s = truth();
    for logs in [
        vec![read("rig-tsm.csv")],
        vec![read("rig-tsm.csv"), read("rig-es-sosmc.csv")],
    ] {
        assert_eq!(logs[0].rate, 10_000.0);
        let id = identify(
            &logs,
            &Scenario::paper_default(),
            &IdentifyOptions::new(0.538),
        )
        .unwrap();
        for (name, truth, tol, rel) in tolerances(&s) {
            let p = id.parameters.iter().find(|p| p.name == name).unwrap();
            let e = if rel {
                p.value / truth - 1.0
            } else {
                p.value - truth
            };
            // one TSM log: the lag within its single-log spread (see the single-log study)
            let tol = if name == "lag" && logs.len() == 1 {
                0.5
            } else {
                tol
            };
            assert!(
                e.abs() <= tol,
                "{} logs: {name} = {} (error {e})",
                logs.len(),
                p.value
            );
        }
        assert!(id.warnings.is_empty(), "{:?}", id.warnings);
        assert!(id.residual_rms <= 1.01 * id.noise_floor);
    }
}
