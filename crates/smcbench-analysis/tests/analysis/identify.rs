//! `identify` on synthetic experiments with known truth (`synthetic`) and on the README's
//! example rig logs. The 8-seed identification study runs as an example, in CI:
//! `cargo run --release -p smcbench-analysis --example identify_study`.

use smcbench_analysis::rig::identify::{Held, Parameter::*};
use smcbench_analysis::rig::{identify, IdentifyOptions, Log, LogFormat};
use smcbench_sim::{ControllerKind, Scenario};

use crate::synthetic::{log_of, tolerances, truth};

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
    o.fixed = [Lag, Coulomb, Viscous, Cogging]
        .map(Held::Parameter)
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
    o.fixed = [Lag, Coulomb, Viscous, Cogging]
        .map(Held::Parameter)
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
/// refused before any fitting, naming the argument (in pieces each skin spells: `--window`,
/// Python's `window`), the value and the bound in seconds.
#[test]
fn tiny_or_too_many_windows_are_refused_before_fitting() {
    use smcbench_analysis::arg::Arg;
    use smcbench_analysis::rig::identify::{MAX_WINDOWS, MIN_WINDOW_SAMPLES};
    let names_the_window_twice = |e: &smcbench_analysis::Error| match e {
        smcbench_analysis::Error::Argument(m) => m.args().eq([Arg::Window, Arg::Window]),
        _ => false,
    };
    let log = rig_log("rig-tsm.csv");
    let s = Scenario::paper_default();
    for w in [1e-3, 1e-4, 4.9e-3] {
        let mut o = IdentifyOptions::new(0.538);
        o.window = w;
        let t = std::time::Instant::now();
        let err = identify(std::slice::from_ref(&log), &s, &o).unwrap_err();
        assert!(t.elapsed().as_secs_f64() < 1.0);
        assert!(names_the_window_twice(&err), "{err:?}");
        let e = err.to_string();
        assert!(e.starts_with(&format!("window = {w} s")), "{e}");
        assert!(
            e.contains(&format!("at least {MIN_WINDOW_SAMPLES} samples"))
                && e.contains("(window >= 0.005 s at this rate)"),
            "{e}"
        );
    }
    // 5 ms is 50 samples: allowed by the size, but ten logs of them are too many windows
    let logs = vec![log; 10];
    let mut o = IdentifyOptions::new(0.538);
    o.window = 0.005;
    let err = identify(&logs, &s, &o).unwrap_err();
    assert!(names_the_window_twice(&err), "{err:?}");
    let e = err.to_string();
    assert!(
        e.contains(&format!("more than {MAX_WINDOWS} windows"))
            && e.contains("use window >= 0.1 s"),
        "{e}"
    );
    // progress: one report per optimizer stage, the last one at the total
    let seen = std::sync::Mutex::new(Vec::new());
    let f = |p: smcbench_analysis::Progress| seen.lock().unwrap().push((p.done, p.total));
    let o = quick(0.538);
    smcbench_analysis::rig::identify_with_progress(&logs[..1], &s, &o, Some(&f)).unwrap();
    let seen = seen.into_inner().unwrap();
    // the window states, the one stage of quick(), the second pass
    assert_eq!(seen, vec![(1, 3), (2, 3), (3, 3)]);
}

/// The README's example logs (testdata/rig, a rig's units), alone and as a pair: the truth
/// within the tolerances, nothing left but noise.
fn example_rig_logs(files: &[&str]) {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../testdata/rig");
    let format = LogFormat::load(&dir.join("log-format.toml")).unwrap();
    let logs: Vec<Log> = files
        .iter()
        .map(|f| Log::read(&dir.join(f), &format).unwrap())
        .collect();
    let s = truth();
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
        // the lag is the least determined parameter (standard errors 8.7 % from the TSM
        // log, 3.7 % from the pair on these logs): one TSM log within its single-log spread
        // (see the single-log study); the pair (two noise realizations, seeds 42 and 43)
        // within the 5 % and its 99 % interval
        let tol = match (name, logs.len()) {
            ("lag", 1) => 0.2,
            ("lag", _) => 0.05,
            _ => tol,
        };
        let [lo, hi] = p.ci99.unwrap();
        assert!(
            lo <= truth && truth <= hi,
            "{name}: truth {truth} outside [{lo}, {hi}]"
        );
        assert!(
            e.abs() <= tol,
            "{} logs: {name} = {} (error {e})",
            logs.len(),
            p.value
        );
    }
    assert!(id.warnings.is_empty(), "{:?}", id.warnings);
    assert!(id.residual_rms <= 1.01 * id.noise_floor);
    // the optimizer's stop in words, not a Rust enum's Debug text
    assert!(
        id.termination.starts_with("converged: ") && !id.termination.contains('{'),
        "{}",
        id.termination
    );
    // the feed-forward that cancels the fitted residual: r = K·u_gr − G, zero at G/K
    let f = id.feedforward.expect("gain and residual are determined");
    let r = id.parameters.iter().find(|p| p.name == "gravity_residual");
    assert!((f.residual - r.unwrap().value).abs() < 1e-9, "{f:?}");
    let (k, g) = (id.scenario.plant.gain, id.scenario.plant.gravity);
    assert!(
        (k * f.cancelling - g).abs() < 1e-12 && f.current == 1.61,
        "{f:?}"
    );
    // truth: G = 5.27 N on K = 3.0 N/V
    assert!((f.cancelling - 5.27 / 3.0).abs() < 0.01, "{f:?}");
}

/// The TSM log alone once sent the optimizer to a negative F_c (before the staged start): a
/// regression test.
#[test]
fn the_example_tsm_rig_log_alone() {
    example_rig_logs(&["rig-tsm.csv"]);
}

#[test]
fn the_example_rig_logs_as_a_pair() {
    example_rig_logs(&["rig-tsm.csv", "rig-es-sosmc.csv"]);
}

/// Issue 28: a sensor that reads 2 samples late. The scenario's delay is held (the fit on
/// the shifted position), or searched: the smallest residual is at the true delay, which
/// the identified scenario carries. (A 0.2 ms delay moves the position by v·0.2 ms, about
/// the paper's 46 µm noise at the transient's speed only, and the windows' initial states
/// absorb most of it: it shows on a quieter sensor, 2 µm here.)
#[test]
fn a_measurement_delay_is_found_by_the_search() {
    let mut s = truth();
    s.sensor.delay = 2;
    s.sensor.noise_std = 2e-6;
    let (log, _) = log_of(&s, ControllerKind::Tsm, 3);
    let mut start = s.clone();
    start.sensor.delay = 0;
    let mut o = quick(0.538);
    o.delays = (0..=4).collect();
    let id = identify(std::slice::from_ref(&log), &start, &o).unwrap();
    assert_eq!(id.delay, 2, "{:?}", id.delay_search);
    assert_eq!(id.scenario.sensor.delay, 2);
    let rms: Vec<f64> = id.delay_search.iter().map(|d| d.1).collect();
    assert_eq!(
        id.delay_search.iter().map(|d| d.0).collect::<Vec<_>>(),
        [0, 1, 2, 3, 4]
    );
    // the profile has its minimum at 2 and rises on both sides
    assert!(
        rms[1] > rms[2] && rms[3] > rms[2] && rms[0] > rms[1],
        "{rms:?}"
    );
    assert!(
        id.residual_rms <= 1.02 * id.noise_floor,
        "{}",
        id.residual_rms
    );
    assert_eq!(id.fits[0].measured.len(), log.len() - 2);
    // held at the scenario's delay: the same fit as the search's best
    let held = identify(std::slice::from_ref(&log), &s, &quick(0.538)).unwrap();
    assert_eq!((held.delay, held.residual_rms), (2, id.residual_rms));
    assert!(held.delay_search.is_empty());
    // holding and searching at once is refused
    o.fixed.push(Held::Delay);
    let e = identify(&[log], &start, &o).unwrap_err().to_string();
    assert!(e.contains("hold the delay or search it, not both"), "{e}");
}

/// Issue 28, the lag: the second pass over 1-s windows (the default) pins μ. On one plant
/// and log pair, against the first pass alone (`refine_window = 0`): the lag's standard
/// error at least 2× smaller, the truth inside both intervals, the fit on 1-s windows
/// (one per log) and its residual the sensor noise.
#[test]
fn the_second_pass_over_long_windows_pins_the_lag() {
    let s = truth();
    let logs: Vec<Log> = [(ControllerKind::Tsm, 5), (ControllerKind::EsSosmc, 1005)]
        .iter()
        .map(|&(k, seed)| log_of(&s, k, seed).0)
        .collect();
    let start = Scenario::paper_default();
    let mut first = IdentifyOptions::new(0.538);
    first.refine_window = 0.0;
    let a = identify(&logs, &start, &first).unwrap();
    let b = identify(&logs, &start, &IdentifyOptions::new(0.538)).unwrap();
    assert_eq!((a.window, a.windows), (0.1, 20));
    assert_eq!((b.window, b.windows), (1.0, 2));
    let lag = |id: &smcbench_analysis::rig::Identification| id.parameters[1].clone();
    let (la, lb) = (lag(&a), lag(&b));
    let (sa, sb) = (la.std_error.unwrap(), lb.std_error.unwrap());
    assert!(sa > 2.0 * sb, "lag SE {sa} (first pass) vs {sb} (second)");
    for l in [&la, &lb] {
        let [lo, hi] = l.ci99.unwrap();
        assert!(lo <= s.plant.lag && s.plant.lag <= hi, "{l:?}");
    }
    assert!(b.residual_rms <= 1.01 * b.noise_floor, "{}", b.residual_rms);
    assert!(b.warnings.is_empty(), "{:?}", b.warnings);
    // a second pass no longer than the first is refused, naming the option and the bound
    let mut o = IdentifyOptions::new(0.538);
    o.refine_window = 0.05;
    let e = identify(&logs, &start, &o).unwrap_err().to_string();
    assert!(
        e.contains("refine_window = 0.05") && e.contains("0 (no second pass) or >= window (0.1 s)"),
        "{e}"
    );
}

/// A force the model does not have (a band-limited random force of 0.3 N): over 1-s windows
/// the model drifts off the data, the second pass fits worse than the first, and it is
/// dropped with a warning that says so; the fit stays on the first pass's windows.
#[test]
fn a_second_pass_that_fits_worse_is_dropped_with_a_warning() {
    let mut s = truth();
    s.disturbance.random = 0.3;
    s.disturbance.random_bandwidth = 20.0;
    let (log, _) = log_of(&s, ControllerKind::Tsm, 7);
    let id = identify(&[log], &Scenario::paper_default(), &quick(0.538)).unwrap();
    assert_eq!(id.window, 0.1, "{:?}", id.warnings);
    assert!(
        id.warnings.iter().any(|w| w
            .starts_with("the second pass over 1 s windows fits worse than the first")
            && w.contains("the 0.1 s windows' fit is kept")),
        "{:?}",
        id.warnings
    );
}
