//! The runner against the twin in process (a thread, over a real Unix socket): the log is
//! the simulation's, the twin's record is the log's, and the stop paths stop cleanly.

use std::os::unix::net::UnixListener;
use std::time::Duration;

use smcbench_rt::twin::{serve, Fault, TwinRecord, TwinRig};
use smcbench_rt::{Config, Limits, Record, ScenarioLoop, StopReason};
use smcbench_sim::{Engine, Scenario, ValidScenario};

fn scenario(overrides: &[&str]) -> ValidScenario {
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    Scenario::from_toml(smcbench_sim::DEFAULT_SCENARIO, "t", &o).unwrap()
}

fn limits() -> Limits {
    Limits {
        position: (-0.01, 0.025),
        voltage: 3.0,
        // generous: a test machine may be busy
        watchdog: Duration::from_millis(500),
    }
}

/// A run of `s` against a twin of `twin` (its own scenario, possibly longer or faulty).
fn run(
    s: &ValidScenario,
    twin: &ValidScenario,
    fault: Option<Fault>,
    l: Limits,
) -> (Record, TwinRecord) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("twin.sock");
    let listener = UnixListener::bind(&path).unwrap();
    let t = twin.clone();
    let server = std::thread::spawn(move || serve(&listener, &t, t.seed, fault).unwrap());
    let mut rig = TwinRig::connect(&path, 4 * l.watchdog).unwrap();
    let mut control = ScenarioLoop::new(s, s.controller.kind).unwrap();
    let rec = smcbench_rt::run(&Config::of(s, l), &mut control, &mut rig);
    drop(rig);
    (rec, server.join().unwrap())
}

#[test]
fn the_log_is_the_simulation_and_the_twins_record_is_the_log() {
    for over in [
        &["duration=0.05", "metrics.steady_from=0.03"][..],
        &[
            "duration=0.05",
            "metrics.steady_from=0.03",
            "controller.kind=\"tsm\"",
            "seed=9",
        ],
    ] {
        let s = scenario(over);
        let (rec, twin) = run(&s, &s, None, limits());
        assert_eq!(rec.stop, None);
        assert_eq!(rec.zeroed, Ok(()));
        let mut trace = Vec::new();
        let m = Engine::new(&s, s.controller.kind)
            .unwrap()
            .run(s.seed, &mut trace);
        assert_eq!(rec.rows.len(), trace.len());
        for (r, t) in rec.rows.iter().zip(&trace) {
            assert_eq!(
                [r.t, r.x_meas, r.u_sm, r.u].map(f64::to_bits),
                [t.t, t.x_meas, t.u_sm, t.u].map(f64::to_bits)
            );
            assert_eq!(r.branch, t.branch.code());
        }
        assert!(twin.stopped_cleanly);
        assert_eq!(twin.periods, rec.rows.len() as u64);
        assert_eq!(twin.energy.to_bits(), m.energy.to_bits());
        assert_eq!(twin.commutations, m.commutations);
        let summary = twin.summary.expect("a complete run has its summary");
        assert_eq!(summary.settling_time, m.settling_time);
        assert_eq!(rec.lateness.periods, rec.rows.len() as u64);
    }
}

#[test]
fn every_safety_stop_puts_the_output_to_zero_and_keeps_the_log() {
    let s = scenario(&["duration=0.1", "metrics.steady_from=0.05"]);
    // the position limit: the step to 15 mm leaves [−1, 5] mm
    let tight = Limits {
        position: (-0.001, 0.005),
        ..limits()
    };
    let (rec, twin) = run(&s, &s, None, tight);
    let stop = rec.stop.expect("stopped");
    assert!(
        matches!(stop.reason, StopReason::PositionLimit { x } if x > 0.005),
        "{stop:?}"
    );
    assert_eq!(rec.rows.len() as u64, stop.sample);
    assert!(rec.rows.iter().all(|r| r.x_meas <= 0.005));
    assert!(twin.stopped_cleanly && rec.zeroed.is_ok());
    // the voltage limit: u = U + u_gr at the first period exceeds 1 V
    let (rec, twin) = run(
        &s,
        &s,
        None,
        Limits {
            voltage: 1.0,
            ..limits()
        },
    );
    let stop = rec.stop.expect("stopped");
    assert_eq!(stop.sample, 0);
    assert!(
        matches!(stop.reason, StopReason::VoltageLimit { .. }),
        "{stop:?}"
    );
    assert_eq!((twin.periods, twin.stopped_cleanly), (0, true));
    // a NaN position at read 20
    let (rec, twin) = run(&s, &s, Some(Fault::Nan(20)), limits());
    let stop = rec.stop.expect("stopped");
    assert_eq!(stop.sample, 20);
    assert!(
        matches!(stop.reason, StopReason::NonFinitePosition { .. }),
        "{stop:?}"
    );
    assert_eq!((twin.periods, rec.rows.len()), (20, 20));
    // a read slower than the watchdog but answered within the link's timeout (4 watchdogs):
    // the watchdog's stop
    let fast = Limits {
        watchdog: Duration::from_millis(40),
        ..limits()
    };
    let (rec, twin) = run(&s, &s, Some(Fault::Slow(30, 60)), fast);
    let stop = rec.stop.expect("stopped");
    assert_eq!(stop.sample, 30);
    assert!(
        matches!(stop.reason, StopReason::Watchdog { call: "read_position", took } if took >= 0.06),
        "{stop:?}"
    );
    assert!(twin.stopped_cleanly && rec.zeroed.is_ok());
    // a twin that stops answering: the link's timeout fails the read, and the stop frame is
    // not answered either (the output could not be put to zero, and the record says so)
    let (rec, twin) = run(&s, &s, Some(Fault::Stall(40)), fast);
    let stop = rec.stop.expect("stopped");
    assert_eq!(stop.sample, 40);
    assert!(
        matches!(&stop.reason, StopReason::Rig { call: "read_position", error } if error.contains("did not answer in time")),
        "{stop:?}"
    );
    assert!(rec.zeroed.is_err());
    assert_eq!((twin.periods, twin.stopped_cleanly), (40, false));
}
