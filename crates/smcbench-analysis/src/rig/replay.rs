//! Replay of measured experiments: the metrics a measurement allows, computed by the
//! simulator's own [`Accumulator`], the paper's findings from a TSM log and an ES-SOSMC log,
//! and the simulated run of the scenario beside each log ("experiment vs simulation").
//!
//! A log has no true position: every position metric of a replay (settling time, steady-state
//! RMS and max, final error, chattering) is of the logged position, so `ss_rms` equals
//! `ss_rms_measured` there. The scenario supplies what the log does not: the reference x_r,
//! the start x0 (the settling band is `metrics.band`·|x_r − x0|), the steady-state start,
//! the chattering search band and, for a log of the total input u, the gravity
//! compensation u_gr. Its rate and duration are replaced by the log's.
//!
//! Which controller made a log: ES-SOSMC has a zero level (u_sm ∈ {−U, 0, U}), TSM does
//! not (u_sm ∈ {−U, U}). A log is ES-SOSMC when more than [`ZERO_LEVEL_SHARE`] of its
//! samples have |u_sm| below U/2 (U the scenario's `controller.amplitude`), TSM otherwise;
//! an explicit choice overrides this. The threshold is the scenario's U, not the log's
//! largest |u_sm|, so one glitch sample cannot flip the class; a log that never leaves the
//! zero level (all zero) has a zero level and no other, so it is ES-SOSMC, with a warning.
//! Every log is checked against its scenario ([`check_log`]): the warnings are in
//! [`ReplaySummary::warnings`].

use serde::Serialize;
use smcbench_sim::metrics::Accumulator;
use smcbench_sim::{ControllerKind, Engine, Metrics, Sample, Scenario, ValidScenario};

use super::check::{check_log, levels, Warning};
use super::log::{ControlSignal, Log};
use crate::error::Result;
use crate::findings::{evaluate_findings, Finding};

/// The share of near-zero control samples above which a log counts as ES-SOSMC (1 %).
pub const ZERO_LEVEL_SHARE: f64 = 0.01;

/// The scenario adapted to a log: its rate and duration (N/f_s) replace the scenario's.
pub fn scenario_for(log: &Log, s: &Scenario) -> Result<ValidScenario> {
    let mut s = s.clone();
    s.sensor.rate = log.rate;
    s.duration = log.len() as f64 / log.rate;
    s.validate().map_err(|e| {
        crate::Error::input(format!(
            "{} ({} samples at {} Hz): the scenario does not fit the log: {e}",
            log.origin,
            log.len(),
            crate::fmt::compact(log.rate)
        ))
    })
}

/// The metrics of a log, by the simulator's accumulator fed with the logged samples: the
/// logged position stands for both the true and the measured position; the velocity is
/// not measured (0), so the speed range and the disturbance bound are not available.
pub fn log_metrics(log: &Log, s: &ValidScenario) -> Metrics {
    let n = log.len() as u64;
    let u_gr = s.plant.gravity_compensation;
    let band = s.metrics.band * s.step_size();
    let mut acc = Accumulator::new(
        n,
        log.rate,
        s.reference,
        band,
        s.metrics.steady_from,
        s.metrics.chatter_min_freq,
    );
    for (k, (&x, &c)) in log.x.iter().zip(&log.control).enumerate() {
        // the same arithmetic as the engine: u = u_sm + u_gr, or u_sm = u − u_gr
        let (u_sm, u) = match log.signal {
            ControlSignal::USm => (c, c + u_gr),
            ControlSignal::U => (c - u_gr, c),
        };
        acc.push(k as u64, x, 0.0, x, u_sm, u, false, true);
    }
    acc.finish(log.rate)
}

/// The controller a log's control levels point to: ES-SOSMC with a zero level (more than
/// [`ZERO_LEVEL_SHARE`] of the samples with |u_sm| < U/2, U = `amplitude`), TSM without.
pub fn infer_controller(log: &Log, u_gr: f64, amplitude: f64) -> ControllerKind {
    let lv = levels(&log.u_sm(u_gr), amplitude);
    if lv.zero_share > ZERO_LEVEL_SHARE {
        ControllerKind::EsSosmc
    } else {
        ControllerKind::Tsm
    }
}

/// The metrics of one log under the names of `run --json`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ReplaySummary {
    /// The log file.
    pub log: String,
    /// The controller (inferred from the control levels, or given).
    pub controller: String,
    /// `levels` when inferred, `given` when chosen.
    pub controller_from: &'static str,
    /// The control column: `u_sm`, or `u` (u_sm = u − u_gr).
    pub control_signal: ControlSignal,
    /// Sample rate f_s \[Hz\].
    pub rate: f64,
    /// Time of the first row in the file \[s\].
    pub t0: f64,
    /// Duration N/f_s \[s\].
    pub duration: f64,
    /// Samples N.
    pub samples: u64,
    /// E = T_s·Σ|u_sm| \[V·s\].
    pub energy: f64,
    /// ∫|u| dt \[V·s\].
    pub energy_total: f64,
    /// Share of samples with u_sm ≠ 0.
    pub on_fraction: f64,
    /// Changes of u_sm.
    pub commutations: u64,
    /// Settling time of the logged position \[s\].
    pub settling_time: Option<f64>,
    /// Steady-state RMS of the logged error \[m\].
    pub ss_rms: Option<f64>,
    /// Steady-state max of the logged error \[m\].
    pub ss_max: Option<f64>,
    /// The same as `ss_rms` (the log's position is the measured one).
    pub ss_rms_measured: Option<f64>,
    /// The same as `ss_max`.
    pub ss_max_measured: Option<f64>,
    /// Logged x − x_r at the end \[m\].
    pub final_error: Option<f64>,
    /// Dominant steady-state frequency of the logged position \[rad/s\].
    pub chatter_freq: Option<f64>,
    /// The same in Hz.
    pub chatter_freq_hz: Option<f64>,
    /// Its amplitude \[m\].
    pub chatter_amp: Option<f64>,
    /// The peak sits at the lower edge of the search band.
    pub chatter_at_edge: bool,
    /// The simulated run of the scenario with this controller: seed.
    pub simulation_seed: u64,
    /// Its energy \[V·s\].
    pub simulation_energy: f64,
    /// Its settling time (measured position, as for the log) \[s\].
    pub simulation_settling_time: Option<f64>,
    /// RMS of logged x − simulated true x \[m\].
    pub residual_rms: f64,
    /// Where the log does not fit its scenario (levels, position scale, input range).
    pub warnings: Vec<Warning>,
}

impl ReplaySummary {
    fn new(
        log: &Log,
        kind: ControllerKind,
        given: bool,
        m: &Metrics,
        seed: u64,
        sim: &Metrics,
        residual_rms: f64,
    ) -> Self {
        Self {
            log: log.origin.clone(),
            controller: kind.name().into(),
            controller_from: if given { "given" } else { "levels" },
            control_signal: log.signal,
            rate: log.rate,
            t0: log.t0,
            duration: log.duration(),
            samples: m.samples,
            energy: m.energy,
            energy_total: m.energy_total,
            on_fraction: m.on_fraction,
            commutations: m.commutations,
            settling_time: m.settling_time,
            ss_rms: m.ss_rms,
            ss_max: m.ss_max,
            ss_rms_measured: m.ss_rms_measured,
            ss_max_measured: m.ss_max_measured,
            final_error: m.final_error,
            chatter_freq: m.chatter_freq,
            chatter_freq_hz: m.chatter_freq.map(|w| w / (2.0 * std::f64::consts::PI)),
            chatter_amp: m.chatter_amp,
            chatter_at_edge: m.chatter_at_edge,
            simulation_seed: seed,
            simulation_energy: sim.energy,
            simulation_settling_time: sim.settling_time,
            residual_rms,
            warnings: Vec::new(),
        }
    }
}

/// One replayed log.
#[derive(Clone, Debug)]
pub struct ReplayedLog {
    /// The log.
    pub log: Log,
    /// The scenario adapted to it (rate, duration, controller).
    pub scenario: ValidScenario,
    /// Its controller.
    pub controller: ControllerKind,
    /// Its metrics.
    pub metrics: Metrics,
    /// The simulated run of the adapted scenario with the same controller.
    pub simulation: Vec<Sample>,
    /// That run's metrics on its measured position (as for the log).
    pub simulation_metrics: Metrics,
    /// The summary.
    pub summary: ReplaySummary,
}

/// A replay of logs.
#[derive(Clone, Debug)]
pub struct Replay {
    /// Each log.
    pub logs: Vec<ReplayedLog>,
    /// The five findings when there is exactly one TSM and one ES-SOSMC log.
    pub findings: Option<Vec<Finding>>,
}

/// The JSON of a replay (`replay --json`).
#[derive(Clone, Debug, Serialize)]
pub struct ReplayJson<'a> {
    /// Per log.
    pub logs: Vec<&'a ReplaySummary>,
    /// The findings, or null.
    pub findings: Option<&'a [Finding]>,
}

impl Replay {
    /// Every log's warnings, in order.
    pub fn warnings(&self) -> impl Iterator<Item = &Warning> {
        self.logs.iter().flat_map(|l| &l.summary.warnings)
    }

    /// The JSON view.
    pub fn json(&self) -> ReplayJson<'_> {
        ReplayJson {
            logs: self.logs.iter().map(|l| &l.summary).collect(),
            findings: self.findings.as_deref(),
        }
    }
}

/// Replays `logs` against scenario `s`; `controllers[i]`, when given, names log i's
/// controller (otherwise inferred from its control levels).
pub fn replay(
    logs: Vec<Log>,
    s: &Scenario,
    controllers: &[Option<ControllerKind>],
) -> Result<Replay> {
    let mut out = Vec::with_capacity(logs.len());
    for (i, log) in logs.into_iter().enumerate() {
        let u_gr = s.plant.gravity_compensation;
        let given = controllers.get(i).copied().flatten();
        let kind = given.unwrap_or_else(|| infer_controller(&log, u_gr, s.controller.amplitude));
        let warnings = check_log(
            &log,
            s,
            matches!(kind, ControllerKind::Tsm | ControllerKind::EsSosmc),
        );
        let mut sc = scenario_for(&log, s)?;
        sc.set_controller(kind);
        let metrics = log_metrics(&log, &sc);
        let engine = Engine::new(&sc, kind)?;
        let mut simulation = Vec::with_capacity(log.len());
        engine.run(sc.seed, &mut simulation);
        let simulation_metrics = sample_metrics(&simulation, &sc);
        let n = simulation.len().min(log.len()).max(1);
        let residual_rms = (log
            .x
            .iter()
            .zip(&simulation)
            .map(|(x, q)| (x - q.x).powi(2))
            .sum::<f64>()
            / n as f64)
            .sqrt();
        let mut summary = ReplaySummary::new(
            &log,
            kind,
            given.is_some(),
            &metrics,
            sc.seed,
            &simulation_metrics,
            residual_rms,
        );
        summary.warnings = warnings;
        out.push(ReplayedLog {
            log,
            scenario: sc,
            controller: kind,
            metrics,
            simulation,
            simulation_metrics,
            summary,
        });
    }
    let tsm: Vec<_> = out
        .iter()
        .filter(|l| l.controller == ControllerKind::Tsm)
        .collect();
    let es: Vec<_> = out
        .iter()
        .filter(|l| l.controller == ControllerKind::EsSosmc)
        .collect();
    let findings = match (tsm.as_slice(), es.as_slice()) {
        ([t], [e]) => Some(evaluate_findings(&e.scenario, &t.metrics, &e.metrics)),
        _ => None,
    };
    Ok(Replay {
        logs: out,
        findings,
    })
}

/// The metrics of simulated samples computed like a log's (measured position only).
pub fn sample_metrics(samples: &[Sample], s: &ValidScenario) -> Metrics {
    let band = s.metrics.band * s.step_size();
    let rate = s.sensor.rate;
    let mut acc = Accumulator::new(
        samples.len() as u64,
        rate,
        s.reference,
        band,
        s.metrics.steady_from,
        s.metrics.chatter_min_freq,
    );
    for (k, q) in samples.iter().enumerate() {
        acc.push(k as u64, q.x_meas, 0.0, q.x_meas, q.u_sm, q.u, false, true);
    }
    acc.finish(rate)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rig::log::LogFormat;

    fn log_of(trace: &[Sample], true_position: bool) -> Log {
        Log {
            origin: "sim".into(),
            rate: 10_000.0,
            t0: 0.0,
            x: trace
                .iter()
                .map(|q| if true_position { q.x } else { q.x_meas })
                .collect(),
            control: trace.iter().map(|q| q.u_sm).collect(),
            signal: ControlSignal::USm,
            format: LogFormat::default(),
        }
    }

    #[test]
    fn a_simulated_run_replays_to_its_metrics_bit_for_bit() {
        let s = ValidScenario::paper_default();
        for kind in [ControllerKind::Tsm, ControllerKind::EsSosmc] {
            let mut trace = Vec::new();
            let m = Engine::new(&s, kind).unwrap().run(3, &mut trace);
            let sc = scenario_for(&log_of(&trace, true), &s).unwrap();
            let r = log_metrics(&log_of(&trace, true), &sc);
            assert_eq!(infer_controller(&log_of(&trace, true), 1.61, 0.8), kind);
            assert_eq!(
                (r.energy, r.energy_total, r.on_fraction, r.commutations),
                (m.energy, m.energy_total, m.on_fraction, m.commutations)
            );
            assert_eq!(
                (r.settling_time, r.ss_rms, r.ss_max),
                (m.settling_time, m.ss_rms, m.ss_max)
            );
            assert_eq!(
                (r.chatter_freq, r.chatter_amp),
                (m.chatter_freq, m.chatter_amp)
            );
            assert_eq!(r.energy_series, m.energy_series);
            // the measured position: the measured-error metrics are the run's
            let q = log_metrics(&log_of(&trace, false), &sc);
            assert_eq!(
                (q.ss_rms_measured, q.ss_max_measured),
                (m.ss_rms_measured, m.ss_max_measured)
            );
            assert_eq!(q.ss_rms, q.ss_rms_measured);
            // and the simulated samples' own replay metrics agree with it
            assert_eq!(sample_metrics(&trace, &sc).ss_rms, q.ss_rms);
        }
    }

    /// The measured logs of a TSM and an ES-SOSMC run of `s`, seed 1.
    fn tsm_and_es_sosmc_logs(s: &ValidScenario) -> Vec<Log> {
        [ControllerKind::Tsm, ControllerKind::EsSosmc]
            .iter()
            .map(|&k| {
                let mut trace = Vec::new();
                Engine::new(s, k).unwrap().run(1, &mut trace);
                log_of(&trace, false)
            })
            .collect()
    }

    fn kinds(r: &Replay) -> Vec<Vec<crate::rig::WarningKind>> {
        r.logs
            .iter()
            .map(|l| l.summary.warnings.iter().map(|w| w.kind).collect())
            .collect()
    }

    /// Issue 22 class 5: one glitch sample (u = 12 V) once flipped a TSM log to es-sosmc
    /// (the zero level was judged against the log's largest |u_sm|), so the findings were
    /// skipped without a word; an all-zero log was classed TSM against the documented rule.
    #[test]
    fn one_glitch_sample_cannot_flip_the_class_and_an_all_zero_log_is_es_sosmc() {
        use crate::rig::WarningKind;
        let s = ValidScenario::paper_default();
        let logs = tsm_and_es_sosmc_logs(&s);
        let clean = replay(logs.clone(), &s, &[]).unwrap();
        assert_eq!(kinds(&clean), vec![vec![], vec![]]);
        let mut glitched = logs.clone();
        glitched[0].control[5000] = 12.0 - 1.61; // u = 12 V
        let r = replay(glitched, &s, &[]).unwrap();
        assert_eq!(r.logs[0].summary.controller, "tsm");
        assert_eq!(r.findings.as_ref().map(Vec::len), Some(5));
        assert_eq!(kinds(&r), vec![vec![WarningKind::InputRange], vec![]]);
        let w = &r.logs[0].summary.warnings[0].message;
        assert!(
            w.contains("1 sample above") && w.contains("t = 0.5 s"),
            "{w}"
        );
        // all zero: a zero level and no other, so es-sosmc by the rule, with warnings
        let mut zero = logs[0].clone();
        zero.control.iter_mut().for_each(|u| *u = 0.0);
        zero.x.iter_mut().for_each(|x| *x = 0.0);
        let r = replay(vec![zero], &s, &[]).unwrap();
        assert_eq!(r.logs[0].summary.controller, "es-sosmc");
        assert_eq!(
            kinds(&r),
            vec![vec![WarningKind::NoOnLevel, WarningKind::PositionScale]]
        );
    }

    /// Issue 22 class 5: a forgotten `--scale x=1e-3` gave ss_rms 14.9 m for a 15 mm step,
    /// swapped columns an energy of 12.1 V s, exit 0 without a word. Both are warned about.
    #[test]
    fn a_missing_scale_or_swapped_columns_are_warned_about() {
        use crate::rig::WarningKind;
        let s = ValidScenario::paper_default();
        let mut trace = Vec::new();
        Engine::new(&s, ControllerKind::Tsm)
            .unwrap()
            .run(1, &mut trace);
        let log = log_of(&trace, false);
        let mut mm = log.clone();
        mm.x.iter_mut().for_each(|x| *x *= 1e3);
        let r = replay(vec![mm], &s, &[]).unwrap();
        assert_eq!(kinds(&r), vec![vec![WarningKind::PositionScale]]);
        assert!(r.logs[0].summary.warnings[0]
            .message
            .contains("a factor of 1e-3 for mm"));
        // swapped: the control (u = u_sm + u_gr, in V) read as the position, the position
        // in mm read as the control
        let mut swapped = log.clone();
        swapped.signal = ControlSignal::U;
        swapped.x = log.control.iter().map(|u| u + 1.61).collect();
        swapped.control = log.x.iter().map(|x| x * 1e3).collect();
        let r = replay(vec![swapped], &s, &[]).unwrap();
        let k = &kinds(&r)[0];
        for want in [
            WarningKind::Levels,
            WarningKind::PositionScale,
            WarningKind::InputRange,
        ] {
            assert!(k.contains(&want), "{k:?}");
        }
    }

    #[test]
    fn findings_need_one_tsm_and_one_es_sosmc_log() {
        let s = ValidScenario::paper_default();
        let logs = tsm_and_es_sosmc_logs(&s);
        let r = replay(logs.clone(), &s, &[]).unwrap();
        assert_eq!(r.findings.as_ref().map(Vec::len), Some(5));
        assert_eq!(r.logs[0].summary.controller, "tsm");
        assert_eq!(r.logs[1].summary.controller_from, "levels");
        // the scenario's own run beside each log, same seed: the same energy
        assert_eq!(
            r.logs[0].summary.simulation_energy,
            r.logs[0].summary.energy
        );
        // two logs called TSM: no findings
        let r = replay(logs, &s, &[None, Some(ControllerKind::Tsm)]).unwrap();
        assert!(r.findings.is_none());
        assert_eq!(r.logs[1].summary.controller_from, "given");
    }
}
