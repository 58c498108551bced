//! Experiment logs through `LogFormat::from_flags` and `Log::from_csv`: the first line of the
//! input is `COLUMNS;SCALE` (each may be empty for the default), the rest the CSV. Invariants:
//! no panic; errors are one non-empty line; an accepted log has at least 2 finite samples, a
//! finite positive rate and a control column of the same length; its replay metrics on the
//! default scenario (steady state from 0) are finite or the scenario is refused with a one-line error.
#![no_main]

use libfuzzer_sys::fuzz_target;
use smcbench_analysis::rig::{replay, Log, LogFormat};
use smcbench_sim::Scenario;

fn one_line(m: &str) {
    assert!(!m.is_empty() && !m.contains('\n'), "one line: {m:?}");
}

fuzz_target!(|data: &[u8]| {
    let split = data.iter().position(|&b| b == b'\n').unwrap_or(data.len());
    let (head, csv) = data.split_at(split);
    let csv = csv.get(1..).unwrap_or(&[]);
    let Ok(head) = std::str::from_utf8(head) else {
        return;
    };
    let (c, s) = head.split_once(';').unwrap_or((head, ""));
    let opt = |v: &str| (!v.is_empty()).then(|| v.to_string());
    let format = match LogFormat::from_flags(opt(c).as_deref(), opt(s).as_deref()) {
        Ok(f) => f,
        Err(e) => return one_line(&e.to_string()),
    };
    let log = match Log::from_csv(csv, "fuzz.csv", &format) {
        Ok(l) => l,
        Err(e) => return one_line(&e.to_string()),
    };
    assert!(log.len() >= 2 && log.control.len() == log.len());
    assert!(log.rate.is_finite() && log.rate > 0.0, "rate {}", log.rate);
    assert!(log.x.iter().chain(&log.control).all(|v| v.is_finite()));
    if log.len() > 20_000 {
        return; // keep each input fast
    }
    // the paper's scenario with the steady state from t = 0, so short logs are replayed too
    let mut s = Scenario::paper_default();
    s.metrics.steady_from = 0.0;
    match replay(vec![log], &s, &[]) {
        Ok(r) => {
            let m = &r.logs[0].summary;
            assert!(
                m.energy.is_finite() && m.energy >= 0.0,
                "energy {}",
                m.energy
            );
        }
        Err(e) => one_line(&e.to_string()),
    }
});
