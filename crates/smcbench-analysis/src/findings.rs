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
//! Each finding is tri-state: it **holds**, it **fails**, or it is **not evaluated** when a
//! number it needs is undefined (a metric that is null by its existence rule in
//! [`smcbench_sim::METRICS`]: a diverged run, an empty steady-state window, a run that did not
//! settle, no spectral peak, no harmonic-balance prediction). A null never makes a finding
//! hold or fail. The one exception is finding 1, whose claim *is* that the settling times
//! exist: a run that did not settle fails it (a diverged one leaves it not evaluated).

use std::collections::BTreeMap;

use serde::Serialize;
use smcbench_sim::{MetricDef, Metrics, Scenario, Undefined};

use crate::harmonic::harmonic_balance;

/// The verdict of a finding.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// It holds.
    Holds,
    /// It does not hold.
    Fails,
    /// A number it needs is undefined (see `reason`).
    NotEvaluated,
}

impl Status {
    /// The verdict as the terminal shows it.
    pub fn text(self) -> &'static str {
        match self {
            Status::Holds => "HOLDS",
            Status::Fails => "does not hold",
            Status::NotEvaluated => "NOT EVALUATED",
        }
    }
}

/// One finding with its verdict and the numbers behind it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Finding {
    /// 1 ..= 5, as in docs/model.md §10.
    pub id: u8,
    /// A one-line statement.
    pub title: String,
    /// Whether it holds for this pair of runs (the first seed, in reports); `false` when it
    /// is not evaluated (see `status`).
    pub holds: bool,
    /// holds / fails / not_evaluated (the first seed's, as `holds`).
    pub status: Status,
    /// Why it is not evaluated: the first undefined input and the reason; null otherwise.
    pub reason: Option<String>,
    /// The fraction of seeds for which it holds (1 or 0 for a single pair).
    pub share: f64,
    /// The fraction of seeds for which it is not evaluated.
    pub not_evaluated_share: f64,
    /// The numbers behind the verdict (SI units; null where undefined).
    pub values: BTreeMap<String, Option<f64>>,
    /// Why each null value is null (the keys of `values` that are null).
    pub undefined: BTreeMap<String, Undefined>,
}

impl Finding {
    /// `true` when a number it needs is undefined.
    pub fn not_evaluated(&self) -> bool {
        self.status == Status::NotEvaluated
    }
}

/// A number a finding uses: its value, or why it is undefined.
type Input = Result<f64, Undefined>;

/// The metric `name` of the run `m`, through the metric's existence rule.
fn metric(m: &Metrics, name: &str) -> Input {
    let raw = match name {
        "settling_time" => m.settling_time,
        "ss_rms" => m.ss_rms,
        "ss_rms_measured" => m.ss_rms_measured,
        "energy" => Some(m.energy),
        "chatter_amp" => m.chatter_amp,
        "chatter_freq" => m.chatter_freq,
        _ => None,
    };
    MetricDef::rule(name).check(m.facts(), raw)
}

/// A finding from its inputs: not evaluated when one of `needs` is undefined (the first such
/// names the reason), else the verdict `holds` computes from the numbers.
fn finding(
    id: u8,
    title: &str,
    values: &[(&str, Input)],
    needs: &[&str],
    holds: impl FnOnce(&dyn Fn(&str) -> f64) -> bool,
) -> Finding {
    let get = |k: &str| values.iter().find(|(n, _)| *n == k).map(|x| x.1);
    let missing = needs
        .iter()
        .find_map(|&k| get(k).and_then(|v| v.err()).map(|u| (k, u)));
    let status = match missing {
        Some(_) => Status::NotEvaluated,
        None if holds(&|k: &str| get(k).and_then(|v| v.ok()).unwrap_or(f64::NAN)) => Status::Holds,
        None => Status::Fails,
    };
    with_status(id, title, values, status, missing)
}

fn with_status(
    id: u8,
    title: &str,
    values: &[(&str, Input)],
    status: Status,
    missing: Option<(&str, Undefined)>,
) -> Finding {
    let holds = status == Status::Holds;
    Finding {
        id,
        title: title.into(),
        holds,
        status,
        reason: missing.map(|(k, u)| format!("{k} is undefined: {}", u.reason())),
        share: if holds { 1.0 } else { 0.0 },
        not_evaluated_share: if status == Status::NotEvaluated {
            1.0
        } else {
            0.0
        },
        values: values
            .iter()
            .map(|(k, v)| (k.to_string(), v.ok()))
            .collect(),
        undefined: values
            .iter()
            .filter_map(|(k, v)| v.err().map(|u| (k.to_string(), u)))
            .collect(),
    }
}

/// The five findings for one TSM run and one ES-SOSMC run of scenario `s`.
///
/// The five hold for any plant: 1–4 compare the two runs and the sensor noise; finding 5's
/// prediction is the harmonic balance of the plant's nominal model (the lagged double
/// integrator: exact for the voice coil's linear part, the DC motor without its back-EMF, the
/// arm without gravity), not evaluated when that model has no lag.
pub fn evaluate_findings(s: &Scenario, tsm: &Metrics, es: &Metrics) -> Vec<Finding> {
    evaluate_findings_on(s, &s.nominal(), tsm, es)
}

/// [`evaluate_findings`] on a plant whose nominal model is `plant` (a user plant's).
pub fn evaluate_findings_on(
    s: &Scenario,
    plant: &smcbench_sim::plants::Nominal,
    tsm: &Metrics,
    es: &Metrics,
) -> Vec<Finding> {
    let sigma_n = s.sensor.noise_std;
    let noise = ("noise_std", Ok(sigma_n));
    let (ts_t, ts_e) = (metric(tsm, "settling_time"), metric(es, "settling_time"));
    let settling = [
        ("settling_time_tsm", ts_t),
        ("settling_time_es_sosmc", ts_e),
    ];
    // finding 1 is about existence: "not settled" is its answer, "diverged" leaves it open
    let f1 = {
        let title = "both controllers reach x_r in finite time (settling times exist)";
        let diverged = settling
            .iter()
            .find(|(_, v)| *v == Err(Undefined::Diverged))
            .map(|(k, _)| (*k, Undefined::Diverged));
        let status = match diverged {
            Some(_) => Status::NotEvaluated,
            None if ts_t.is_ok() && ts_e.is_ok() => Status::Holds,
            None => Status::Fails,
        };
        with_status(1, title, &settling, status, diverged)
    };
    let f2 = finding(
        2,
        "the same steady-state accuracy: both true-position RMS errors are below the sensor noise",
        &[
            ("ss_rms_tsm", metric(tsm, "ss_rms")),
            ("ss_rms_es_sosmc", metric(es, "ss_rms")),
            ("ss_rms_measured_tsm", metric(tsm, "ss_rms_measured")),
            ("ss_rms_measured_es_sosmc", metric(es, "ss_rms_measured")),
            noise,
        ],
        &["ss_rms_tsm", "ss_rms_es_sosmc"],
        |v| v("ss_rms_tsm") < sigma_n && v("ss_rms_es_sosmc") < sigma_n,
    );
    let f3 = finding(
        3,
        "TSM reaches x_r sooner than ES-SOSMC",
        &settling,
        &["settling_time_tsm", "settling_time_es_sosmc"],
        |v| v("settling_time_tsm") < v("settling_time_es_sosmc"),
    );
    let later = ts_t.and_then(|a| ts_e.map(|b| a.max(b)));
    let (e_t, e_e) = (metric(tsm, "energy"), metric(es, "energy"));
    let gap_end = e_t.and_then(|a| e_e.map(|b| a - b));
    let gap_settled = later.map(|t| tsm.energy_at(t) - es.energy_at(t));
    let f4 = finding(
        4,
        "ES-SOSMC uses less energy, and the gap keeps growing after convergence",
        &[
            ("energy_tsm", e_t),
            ("energy_es_sosmc", e_e),
            ("gap_at_settling", gap_settled),
            ("gap_at_end", gap_end),
            ("later_settling_time", later),
        ],
        &[
            "energy_tsm",
            "energy_es_sosmc",
            "gap_at_settling",
            "gap_at_end",
        ],
        |v| v("energy_es_sosmc") < v("energy_tsm") && v("gap_at_end") > v("gap_at_settling"),
    );
    let c = &s.controller;
    let hb = if plant.lag > 0.0 {
        harmonic_balance(c.beta1, c.beta2, plant.lag, plant.input_gain(), c.amplitude).ok()
    } else {
        None
    };
    let predicted = |f: fn(&crate::harmonic::HarmonicBalance) -> f64| -> Input {
        hb.as_ref().map(f).ok_or(Undefined::NoPrediction)
    };
    let f5 = finding(
        5,
        "the predicted and simulated chattering amplitudes are below the sensor noise",
        &[
            ("predicted_omega", predicted(|h| h.omega)),
            (
                "predicted_amplitude_paper",
                predicted(|h| h.amplitude_paper),
            ),
            ("predicted_amplitude", predicted(|h| h.amplitude)),
            ("chatter_amp_tsm", metric(tsm, "chatter_amp")),
            ("chatter_amp_es_sosmc", metric(es, "chatter_amp")),
            ("chatter_freq_tsm", metric(tsm, "chatter_freq")),
            ("chatter_freq_es_sosmc", metric(es, "chatter_freq")),
            noise,
        ],
        &[
            "predicted_amplitude_paper",
            "predicted_amplitude",
            "chatter_amp_tsm",
            "chatter_amp_es_sosmc",
        ],
        |v| {
            [
                "predicted_amplitude_paper",
                "predicted_amplitude",
                "chatter_amp_tsm",
                "chatter_amp_es_sosmc",
            ]
            .iter()
            .all(|k| v(k) < sigma_n)
        },
    );
    vec![f1, f2, f3, f4, f5]
}

/// Combines per-seed findings: the first seed's values and verdicts, with `share` the
/// fraction of seeds for which each holds and `not_evaluated_share` the fraction for which
/// it is not evaluated.
pub fn combine(per_seed: &[Vec<Finding>]) -> Vec<Finding> {
    let Some(first) = per_seed.first() else {
        return Vec::new();
    };
    first
        .iter()
        .enumerate()
        .map(|(i, f)| {
            let count = |p: fn(&Finding) -> bool| {
                per_seed.iter().filter(|v| v.get(i).is_some_and(p)).count() as f64
                    / per_seed.len() as f64
            };
            Finding {
                share: count(|g| g.holds),
                not_evaluated_share: count(Finding::not_evaluated),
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
    fn a_run_that_never_settles_fails_finding_1_and_leaves_3_and_4_not_evaluated() {
        let s = Scenario::paper_default();
        let (t, mut e) = pair(&s, 1);
        e.settling_time = None;
        let f = evaluate_findings(&s, &t, &e);
        assert!(!f[0].holds && !f[2].holds && !f[3].holds);
        assert_eq!(f[0].status, Status::Fails);
        assert_eq!(f[2].status, Status::NotEvaluated);
        assert_eq!(f[3].status, Status::NotEvaluated);
        assert!(f[2]
            .reason
            .as_deref()
            .unwrap()
            .contains("settling_time_es_sosmc"));
        assert_eq!(
            f[2].undefined.get("settling_time_es_sosmc"),
            Some(&Undefined::NotSettled)
        );
    }

    #[test]
    fn a_diverged_run_leaves_every_finding_not_evaluated() {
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
            assert!(f.iter().all(|x| x.not_evaluated()), "{f:?}");
            assert!(f
                .iter()
                .all(|x| x.reason.as_deref().is_some_and(|r| r.contains("diverged"))));
        }
    }

    /// The metrics each finding needs a number of (the test's own list, not the code's).
    const USES: [&[&str]; 5] = [
        &["settling_time"],
        &["ss_rms"],
        &["settling_time"],
        &["settling_time", "energy"],
        &["chatter_amp"],
    ];

    #[test]
    fn a_finding_on_an_undefined_metric_is_not_evaluated_never_holds() {
        // every way a metric can be undefined; the first is the reproducer (finding 2
        // held on ss_rms = 0 over an empty steady-state window)
        for sets in [
            &["metrics.steady_from=0.99995"][..],
            &["metrics.steady_from=0.999"],
            &["metrics.band=1e-9"],
            &["disturbance.viscous=2e4"],
            &["plant.mass=1e-5"],
            &["metrics.steady_from=0.99995", "metrics.band=1e-9"],
            &[],
        ] {
            let mut s = Scenario::paper_default();
            for x in sets {
                s.set(x).unwrap();
            }
            let v = s.validate().unwrap();
            let run = |k| Engine::new(&v, k).unwrap().summarize(1, &mut ());
            let (rt, re) = (run(ControllerKind::Tsm), run(ControllerKind::EsSosmc));
            let (t, e) = pair(&s, 1);
            let f = evaluate_findings(&s, &t, &e);
            for (x, uses) in f.iter().zip(USES) {
                // the registry's verdict on each input, for both runs
                let why: Vec<Undefined> = uses
                    .iter()
                    .flat_map(|&n| {
                        let m = smcbench_sim::MetricDef::find(n).unwrap();
                        [m.value(&rt).err(), m.value(&re).err()]
                    })
                    .flatten()
                    .collect();
                let existence_claim = x.id == 1 && why.iter().all(|u| *u == Undefined::NotSettled);
                let want = match why.first() {
                    Some(_) if existence_claim => Status::Fails,
                    Some(_) => Status::NotEvaluated,
                    None => x.status, // defined inputs: the verdict is the numbers'
                };
                assert_eq!(x.status, want, "{sets:?}: finding {}: {why:?}", x.id);
                assert_eq!(x.holds, x.status == Status::Holds, "{sets:?}: {}", x.id);
                if x.not_evaluated() {
                    assert!(x.reason.is_some(), "{sets:?}: {}", x.id);
                }
                // every null value says why, and only nulls do
                for (k, val) in &x.values {
                    assert_eq!(val.is_none(), x.undefined.contains_key(k), "{sets:?}: {k}");
                }
            }
            if sets.is_empty() {
                assert!(f.iter().all(|x| x.status == Status::Holds), "{f:?}");
            }
        }
    }

    #[test]
    fn no_prediction_leaves_finding_5_not_evaluated() {
        // without the actuator lag there is no harmonic-balance prediction: before, the
        // missing prediction counted as "below the noise"
        let mut s = Scenario::paper_default();
        s.set("plant.lag=0").unwrap();
        let (t, e) = pair(&s, 1);
        let f = evaluate_findings(&s, &t, &e);
        assert_eq!(f[4].status, Status::NotEvaluated);
        assert_eq!(
            f[4].undefined.get("predicted_amplitude"),
            Some(&Undefined::NoPrediction)
        );
    }

    #[test]
    fn combine_counts_shares() {
        let s = Scenario::paper_default();
        let (t, e) = pair(&s, 1);
        let a = evaluate_findings(&s, &t, &e);
        let mut b = a.clone();
        b[0].holds = !a[0].holds;
        let mut n = a.clone();
        n[1].status = Status::NotEvaluated;
        n[1].holds = false;
        let c = combine(&[a.clone(), b]);
        assert_eq!(c[0].share, 0.5);
        let d = combine(&[a.clone(), n]);
        assert_eq!(d[1].not_evaluated_share, 0.5);
        assert_eq!(d[0].not_evaluated_share, 0.0);
        assert_eq!(c[1].share, if a[1].holds { 1.0 } else { 0.0 });
        assert_eq!(c[0].holds, a[0].holds);
    }
}
