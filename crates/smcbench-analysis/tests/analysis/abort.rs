//! A long call whose progress callback unwinds to abort it (as the Python binding does on
//! Ctrl-C) stops its workers instead of running the rest: a sweep (its writer stops) and a
//! compare (the seeds not yet started are skipped).

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

use smcbench_analysis::compare::{compare, CompareOptions};
use smcbench_analysis::sweep::{run_sweep, Param, SweepDef, SweepOptions};
use smcbench_analysis::{Contender, CustomController};
use smcbench_sim::{ControllerKind, ScenarioError, ValidScenario};

struct Abort;

#[test]
fn aborted_sweep_stops_its_workers_and_leaves_complete_rows() {
    let mut s = ValidScenario::paper_default().into_inner();
    s.duration = 0.05;
    s.metrics.steady_from = 0.025;
    let def = SweepDef::new(
        &s.validate().unwrap(),
        vec![Param::parse("controller.beta1=0.5:0.95:400").unwrap()],
        10,
    )
    .unwrap();
    // counts the runs started: the custom controller is built once per run
    let started = Arc::new(AtomicU64::new(0));
    let counter = started.clone();
    let custom = CustomController::new("counted", move |s: &ValidScenario| {
        counter.fetch_add(1, Ordering::Relaxed);
        ControllerKind::EsSosmc
            .build(s.parts())
            .map_err(ScenarioError::from_param)
    });
    let dir = tempfile::tempdir().unwrap();
    let abort = |p: smcbench_analysis::Progress| {
        if p.done >= 3 {
            std::panic::resume_unwind(Box::new(Abort));
        }
    };
    let opts = SweepOptions {
        threads: Some(2),
        custom: Some(&custom),
        plant: None,
        progress: Some(&abort),
        ..SweepOptions::default()
    };
    let out = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        run_sweep(&def, dir.path(), &opts)
    }));
    let Err(payload) = out else {
        panic!("the callback's unwind reaches the caller");
    };
    assert!(payload.is::<Abort>());
    let total = def.items();
    let ran = started.load(Ordering::Relaxed);
    assert!(
        ran < total / 2,
        "{ran} of {total} runs started after the abort"
    );
    // the rows written are complete, and a resume finishes the grid
    let text = std::fs::read_to_string(dir.path().join("results.csv")).unwrap();
    assert_eq!(text.lines().count(), 1 + 3);
    let report = run_sweep(
        &def,
        dir.path(),
        &SweepOptions {
            resume: true,
            custom: Some(&custom),
            plant: None,
            ..SweepOptions::default()
        },
    )
    .unwrap();
    assert_eq!(report.already + report.ran, total);
}

#[test]
fn aborted_compare_skips_the_seeds_not_yet_started() {
    let mut s = ValidScenario::paper_default().into_inner();
    s.duration = 0.05;
    s.metrics.steady_from = 0.025;
    let s = s.validate().unwrap();
    let calls = AtomicU64::new(0);
    let abort = |p: smcbench_analysis::Progress| {
        calls.fetch_add(1, Ordering::Relaxed);
        if p.done >= 3 {
            std::panic::resume_unwind(Box::new(Abort));
        }
    };
    let seeds = 5_000;
    let opts = CompareOptions {
        seeds,
        robustness: false,
        traces: false,
        threads: Some(2),
        progress: Some(&abort),
    };
    let contenders = [
        Contender::Builtin(ControllerKind::Tsm),
        Contender::Builtin(ControllerKind::EsSosmc),
    ];
    let out = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        compare(&s, &contenders, &opts)
    }));
    let Err(payload) = out else {
        panic!("the callback's unwind reaches the caller");
    };
    assert!(payload.is::<Abort>());
    // the seeds in flight when the abort came (one a thread) still finish; no other starts
    let n = calls.load(Ordering::Relaxed);
    assert!(n <= 3 + 2, "{n} of {seeds} seeds ran after the abort");
}
