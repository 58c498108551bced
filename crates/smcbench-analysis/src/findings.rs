//! The paper's five findings (docs/model.md §10, §13), evaluated on a TSM run and an ES-SOSMC run of
//! the same scenario and noise:
//! 1. both settling times exist;
//! 2. both steady-state RMS errors (true position) are below σ_n, so the sensor cannot tell
//!    the two apart (the measured-error RMS of both is reported beside);
//! 3. settling time TSM < ES-SOSMC;
//! 4. E_ES < E_TSM at the end, and E_TSM − E_ES is larger at the end than at the later of the
//!    two settling times;
//! 5. the predicted (harmonic balance, both the paper's eq. (27) value and the amplitude in
//!    metres) and the simulated chattering amplitudes are below σ_n.
//!
//! A run that diverged (its state went non-finite) fails every finding: it has no settling
//! time, no steady state and no chattering to compare.

use std::collections::BTreeMap;

use serde::Serialize;
use smcbench_sim::{Metrics, Scenario};

use crate::harmonic::harmonic_balance;

/// One finding with its verdict and the numbers behind it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Finding {
    /// 1 ..= 5, as in docs/model.md §10.
    pub id: u8,
    /// A one-line statement.
    pub title: String,
    /// Whether it holds for this pair of runs (the first seed, in reports).
    pub holds: bool,
    /// The fraction of seeds for which it holds (1 or 0 for a single pair).
    pub share: f64,
    /// The numbers behind the verdict (SI units; null where undefined).
    pub values: BTreeMap<String, Option<f64>>,
}

fn finding(id: u8, title: &str, holds: bool, values: &[(&str, Option<f64>)]) -> Finding {
    Finding {
        id,
        title: title.into(),
        holds,
        share: if holds { 1.0 } else { 0.0 },
        values: values.iter().map(|(k, v)| (k.to_string(), *v)).collect(),
    }
}

/// The five findings for one TSM run and one ES-SOSMC run of scenario `s`.
pub fn evaluate_findings(s: &Scenario, tsm: &Metrics, es: &Metrics) -> Vec<Finding> {
    let sigma_n = s.sensor.noise_std;
    let (ts_t, ts_e) = (tsm.settling_time, es.settling_time);
    let f1 = finding(
        1,
        "both controllers reach x_r in finite time (settling times exist)",
        ts_t.is_some() && ts_e.is_some(),
        &[
            ("settling_time_tsm", ts_t),
            ("settling_time_es_sosmc", ts_e),
        ],
    );
    let f2 = finding(
        2,
        "the same steady-state accuracy: both true-position RMS errors are below the sensor noise",
        tsm.ss_rms.is_some_and(|r| r < sigma_n) && es.ss_rms.is_some_and(|r| r < sigma_n),
        &[
            ("ss_rms_tsm", tsm.ss_rms),
            ("ss_rms_es_sosmc", es.ss_rms),
            ("ss_rms_measured_tsm", tsm.ss_rms_measured),
            ("ss_rms_measured_es_sosmc", es.ss_rms_measured),
            ("noise_std", Some(sigma_n)),
        ],
    );
    let f3 = finding(
        3,
        "TSM reaches x_r sooner than ES-SOSMC",
        matches!((ts_t, ts_e), (Some(a), Some(b)) if a < b),
        &[
            ("settling_time_tsm", ts_t),
            ("settling_time_es_sosmc", ts_e),
        ],
    );
    let later = match (ts_t, ts_e) {
        (Some(a), Some(b)) => Some(a.max(b)),
        _ => None,
    };
    let gap_end = tsm.energy - es.energy;
    let gap_settled = later.map(|t| tsm.energy_at(t) - es.energy_at(t));
    let f4 = finding(
        4,
        "ES-SOSMC uses less energy, and the gap keeps growing after convergence",
        es.energy < tsm.energy && gap_settled.is_some_and(|g| gap_end > g),
        &[
            ("energy_tsm", Some(tsm.energy)),
            ("energy_es_sosmc", Some(es.energy)),
            ("gap_at_settling", gap_settled),
            ("gap_at_end", Some(gap_end)),
            ("later_settling_time", later),
        ],
    );
    let c = &s.controller;
    let hb = if s.plant.lag > 0.0 {
        harmonic_balance(
            c.beta1,
            c.beta2,
            s.plant.lag,
            s.plant.gain / s.plant.mass,
            c.amplitude,
        )
        .ok()
    } else {
        None
    };
    let below = |a: Option<f64>| a.is_none_or(|a| a < sigma_n);
    let sim_ok = !tsm.diverged()
        && !es.diverged()
        && tsm.chatter_amp.is_none_or(|a| a < sigma_n)
        && es.chatter_amp.is_none_or(|a| a < sigma_n);
    let f5 = finding(
        5,
        "the predicted and simulated chattering amplitudes are below the sensor noise",
        below(hb.map(|h| h.amplitude_paper)) && below(hb.map(|h| h.amplitude)) && sim_ok,
        &[
            ("predicted_omega", hb.map(|h| h.omega)),
            ("predicted_amplitude_paper", hb.map(|h| h.amplitude_paper)),
            ("predicted_amplitude", hb.map(|h| h.amplitude)),
            ("chatter_amp_tsm", tsm.chatter_amp),
            ("chatter_amp_es_sosmc", es.chatter_amp),
            ("chatter_freq_tsm", tsm.chatter_freq),
            ("chatter_freq_es_sosmc", es.chatter_freq),
            ("noise_std", Some(sigma_n)),
        ],
    );
    vec![f1, f2, f3, f4, f5]
}

/// Combines per-seed findings: the first seed's values and verdicts, with `share` the
/// fraction of seeds for which each holds.
pub fn combine(per_seed: &[Vec<Finding>]) -> Vec<Finding> {
    let Some(first) = per_seed.first() else {
        return Vec::new();
    };
    first
        .iter()
        .enumerate()
        .map(|(i, f)| {
            let held = per_seed
                .iter()
                .filter(|v| v.get(i).is_some_and(|g| g.holds))
                .count();
            Finding {
                share: held as f64 / per_seed.len() as f64,
                ..f.clone()
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use smcbench_sim::{ControllerKind, Engine};

    fn pair(s: &Scenario, seed: u64) -> (Metrics, Metrics) {
        let s = &s.validate().unwrap();
        let t = Engine::new(s, ControllerKind::Tsm)
            .unwrap()
            .run(seed, &mut ());
        let e = Engine::new(s, ControllerKind::EsSosmc)
            .unwrap()
            .run(seed, &mut ());
        (t, e)
    }

    #[test]
    fn findings_are_consistent_with_their_values() {
        let s = Scenario::paper_default();
        let (t, e) = pair(&s, 1);
        let f = evaluate_findings(&s, &t, &e);
        assert_eq!(f.len(), 5);
        assert_eq!(
            f.iter().map(|x| x.id).collect::<Vec<_>>(),
            vec![1, 2, 3, 4, 5]
        );
        // finding 4's verdict follows from its own numbers
        let v = &f[3].values;
        let expect = v["energy_es_sosmc"].unwrap() < v["energy_tsm"].unwrap()
            && v["gap_at_end"].unwrap() > v["gap_at_settling"].unwrap_or(f64::INFINITY);
        assert_eq!(f[3].holds, expect);
        // the predicted numbers are the paper's
        assert!((f[4].values["predicted_omega"].unwrap() - 520.2).abs() < 0.05);
    }

    #[test]
    fn a_run_that_never_settles_fails_findings_1_3_and_4() {
        let s = Scenario::paper_default();
        let (t, mut e) = pair(&s, 1);
        e.settling_time = None;
        let f = evaluate_findings(&s, &t, &e);
        assert!(!f[0].holds && !f[2].holds && !f[3].holds);
    }

    #[test]
    fn a_diverged_run_fails_every_finding() {
        let s = Scenario::paper_default();
        let (t, _) = pair(&s, 1);
        let mut d = s.clone();
        d.disturbance.viscous = 2e4;
        let e = Engine::new(&d.validate().unwrap(), ControllerKind::EsSosmc)
            .unwrap()
            .run(1, &mut ());
        assert!(e.diverged(), "viscous = 2e4 diverges");
        for (a, b) in [(&t, &e), (&e, &t)] {
            let f = evaluate_findings(&s, a, b);
            assert!(f.iter().all(|x| !x.holds), "{f:?}");
        }
    }

    #[test]
    fn combine_counts_shares() {
        let s = Scenario::paper_default();
        let (t, e) = pair(&s, 1);
        let a = evaluate_findings(&s, &t, &e);
        let mut b = a.clone();
        b[0].holds = !a[0].holds;
        let c = combine(&[a.clone(), b]);
        assert_eq!(c[0].share, 0.5);
        assert_eq!(c[1].share, if a[1].holds { 1.0 } else { 0.0 });
        assert_eq!(c[0].holds, a[0].holds);
    }
}
