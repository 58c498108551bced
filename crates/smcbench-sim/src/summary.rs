//! The summary of one run (`run --json`) and the registry of its metrics.

use serde::{Deserialize, Serialize};

use crate::disturbance::DisturbanceBound;
use crate::metrics::Metrics;
use crate::scenario::{ControllerKind, Scenario};

/// The summary of one run (docs/model.md §12): `smcbench run --json` prints exactly this object.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunSummary {
    /// Controller name.
    pub controller: String,
    /// Seed of every random stream of the run.
    pub seed: u64,
    /// Simulated time T \[s\].
    pub duration: f64,
    /// Control samples N.
    pub samples: u64,
    /// E = ∫|u_sm| dt \[V·s\] (eq. (32)).
    pub energy: f64,
    /// ∫|u| dt of the total input u = u_sm + u_gr \[V·s\].
    pub energy_total: f64,
    /// Share of samples with u_sm ≠ 0 \[-\].
    pub on_fraction: f64,
    /// Number of changes of u_sm.
    pub commutations: u64,
    /// Settling time into the band \[s\]; null if never, and for a diverged run.
    pub settling_time: Option<f64>,
    /// Steady-state RMS of x − x_r (true position) \[m\]; null for a diverged run.
    pub ss_rms: Option<f64>,
    /// Steady-state max |x − x_r| \[m\]; null for a diverged run.
    pub ss_max: Option<f64>,
    /// Steady-state RMS of the measured error \[m\]; null for a diverged run.
    pub ss_rms_measured: Option<f64>,
    /// Steady-state max of the measured error \[m\]; null for a diverged run.
    pub ss_max_measured: Option<f64>,
    /// x − x_r at the end \[m\]; null for a diverged run.
    pub final_error: Option<f64>,
    /// Time \[s\] of the first sample whose plant state is not finite: the run diverged
    /// and stopped there. Absent (not serialized) for a run that stayed finite.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub diverged_at: Option<f64>,
    /// The samples actually simulated when the run diverged (fewer than `samples`; the
    /// energies, `on_fraction` and counts cover these). Absent for a run that stayed finite.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub samples_simulated: Option<u64>,
    /// Dominant steady-state frequency of x \[rad/s\].
    pub chatter_freq: Option<f64>,
    /// The same in Hz.
    pub chatter_freq_hz: Option<f64>,
    /// Its amplitude \[m\].
    pub chatter_amp: Option<f64>,
    /// `true` when that peak sits at the lower edge of the search band
    /// (`metrics.chatter_min_freq`): the spectrum rises towards it, no chattering line stands out.
    #[serde(default)]
    pub chatter_at_edge: bool,
    /// Worst-case |d| over the run's state range \[N\] (computed; see `disturbance_components`).
    /// `None` (null) on a user plant that states no bound of its own disturbance
    /// ([`crate::plants::PlantModel::disturbance_bound`]).
    pub disturbance_bound: Option<f64>,
    /// The design bound D of the scenario \[N\].
    pub disturbance_design_bound: f64,
    /// The control authority K·U \[N\].
    pub authority: f64,
    /// `true` when the computed bound exceeds K·U: the paper's condition U > D is violated.
    /// `None` where the bound is.
    pub disturbance_exceeds_authority: Option<bool>,
    /// `true` when the computed bound exceeds the design bound D. `None` where the bound is.
    pub disturbance_exceeds_design_bound: Option<bool>,
    /// Each component's worst case \[N\]. `None` where the bound is.
    pub disturbance_components: Option<DisturbanceBound>,
    /// Number of σ_M updates.
    pub sigma_m_updates: u64,
    /// Number of rejected samples.
    pub invalid_samples: u64,
    /// Largest |ẋ| \[m/s\].
    pub speed_max: f64,
    /// `true` for a custom controller's run (Python's, or a library `CustomController`):
    /// its scenario's `controller.kind` is not the controller that ran, so the file cannot be
    /// rerun from the CLI and loading it as a scenario is refused. Absent (not serialized)
    /// for a built-in controller.
    #[serde(default, skip_serializing_if = "is_false")]
    pub custom: bool,
    /// The name of the user plant the run simulated (a library `PlantModel`, a Python
    /// `Plant`): its scenario's `plant` is not the plant that ran, so, as for `custom`, the
    /// file cannot be rerun and loading it as a scenario is refused. Absent (not serialized)
    /// for a built-in plant.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub custom_plant: Option<String>,
    /// The tool version that made the run.
    pub version: String,
    /// The whole scenario (with the seed), so that the run can be reproduced from this file.
    pub scenario: Scenario,
}

impl RunSummary {
    /// The summary of metrics `m` of a run of the built-in `kind` with `seed` on `s`.
    pub fn new(s: &Scenario, kind: ControllerKind, seed: u64, m: &Metrics) -> Self {
        Self::named(s, kind.name(), Some(kind), seed, m)
    }

    /// The summary of a run of the controller `name` (a built-in `kind`, or `None` for a
    /// custom controller: the scenario's `controller.kind` is then left as it is).
    pub fn named(
        s: &Scenario,
        name: &str,
        kind: Option<ControllerKind>,
        seed: u64,
        m: &Metrics,
    ) -> Self {
        let bound = DisturbanceBound::over(s, m.x_min, m.x_max, m.speed_max, m.u_max);
        Self::with_bound(s, name, kind, seed, m, bound, s.nominal().gain, None)
    }

    /// [`RunSummary::named`] with the disturbance bound, the plant's nominal gain and the
    /// user plant's name given (an engine on a user plant: [`crate::Engine::summary`]).
    #[allow(clippy::too_many_arguments)]
    pub fn with_bound(
        s: &Scenario,
        name: &str,
        kind: Option<ControllerKind>,
        seed: u64,
        m: &Metrics,
        bound: Option<DisturbanceBound>,
        gain: f64,
        custom_plant: Option<String>,
    ) -> Self {
        let authority = gain * s.controller.amplitude;
        let mut scenario = s.clone();
        scenario.seed = seed;
        if let Some(kind) = kind {
            scenario.controller.kind = kind;
        }
        Self {
            controller: name.into(),
            seed,
            duration: s.duration,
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
            diverged_at: m.diverged_at,
            samples_simulated: m.diverged_at.map(|_| m.samples_simulated),
            chatter_freq: m.chatter_freq,
            chatter_freq_hz: m.chatter_freq.map(|w| w / (2.0 * std::f64::consts::PI)),
            chatter_amp: m.chatter_amp,
            chatter_at_edge: m.chatter_at_edge,
            disturbance_bound: bound.map(|b| b.total),
            disturbance_design_bound: s.disturbance.bound,
            authority,
            disturbance_exceeds_authority: bound.map(|b| b.total > authority),
            disturbance_exceeds_design_bound: bound.map(|b| b.total > s.disturbance.bound),
            disturbance_components: bound,
            sigma_m_updates: m.sigma_m_updates,
            invalid_samples: m.invalid_samples,
            speed_max: m.speed_max,
            custom: kind.is_none(),
            custom_plant,
            version: env!("CARGO_PKG_VERSION").into(),
            scenario,
        }
    }
}

fn is_false(b: &bool) -> bool {
    !*b
}

impl RunSummary {
    /// `true` when the run diverged (its state went non-finite at `diverged_at`): its
    /// settling, steady-state and chattering metrics are then `None`.
    pub fn diverged(&self) -> bool {
        self.diverged_at.is_some()
    }

    /// What decides which of its metrics exist: the divergence, and the samples of the
    /// steady-state window (from the scenario's `metrics.steady_from`, as the run counted them).
    pub fn facts(&self) -> Facts {
        let start = steady_start(self.scenario.metrics.steady_from, self.scenario.sensor.rate);
        Facts {
            diverged: self.diverged(),
            steady_samples: self.samples.saturating_sub(start),
        }
    }
}

/// The first sample k of the steady-state window [t_ss, T]: ⌈t_ss·rate⌉ (the accumulator and
/// the existence rules both count the window from here).
pub fn steady_start(steady_from: f64, rate: f64) -> u64 {
    (steady_from * rate).ceil() as u64
}

/// The facts of a run that decide which metrics exist ([`Exists`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Facts {
    /// The state went non-finite: the run stopped early.
    pub diverged: bool,
    /// Samples in the steady-state window (0: `metrics.steady_from` leaves none).
    pub steady_samples: u64,
}

/// When a metric exists: each [`MetricDef`] carries one rule, and a metric is null (`None`)
/// wherever its rule says so, in every output (JSON, CSV, tables, maps, findings).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Exists {
    /// Always: sums, counts and ranges over the samples simulated.
    Always,
    /// A run that stayed finite and entered the band for good.
    IfSettled,
    /// A run that stayed finite with at least one sample in the steady-state window.
    IfSteadyWindow,
    /// A run that stayed finite (the last sample's value).
    IfNotDiverged,
    /// A run that stayed finite and whose steady-state window shows a spectral peak.
    IfSpectralPeak,
    /// A run that diverged (the time it did).
    IfDiverged,
    /// A plant that states a bound of the disturbance it adds to its nominal model (every
    /// built-in plant; a user plant may not), on any run, diverged or not.
    IfPlantBound,
}

/// Why a metric (or a finding's input) has no value.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Undefined {
    /// The run diverged and stopped: nothing after it is defined.
    Diverged,
    /// The last sample is outside the settling band.
    NotSettled,
    /// The steady-state window [t_ss, T] holds no sample.
    NoSteadyWindow,
    /// The steady-state window is too short for a spectrum, or no bin lies in the search band.
    NoSpectralPeak,
    /// The value came out non-finite.
    NotFinite,
    /// The run never diverged (for `diverged_at`).
    NotDiverged,
    /// The thresholds are not an admissible pair (eq. (14)–(16)).
    Inadmissible,
    /// No harmonic-balance prediction for this loop (no actuator lag, or out of its range).
    NoPrediction,
    /// The plant (a user's) states no bound of the disturbance it adds to its nominal model.
    NoPlantBound,
}

impl Undefined {
    /// Every reason.
    pub const ALL: [Undefined; 9] = [
        Undefined::Diverged,
        Undefined::NotSettled,
        Undefined::NoSteadyWindow,
        Undefined::NoSpectralPeak,
        Undefined::NotFinite,
        Undefined::NotDiverged,
        Undefined::Inadmissible,
        Undefined::NoPrediction,
        Undefined::NoPlantBound,
    ];

    /// The text that tables show in place of the number.
    pub fn text(self) -> &'static str {
        match self {
            Undefined::Diverged => "— (diverged)",
            Undefined::NotSettled => "not settled",
            Undefined::NoSteadyWindow => "no steady window",
            Undefined::NoSpectralPeak => "no spectral peak",
            Undefined::NotFinite => "— (not finite)",
            Undefined::NotDiverged => "never",
            Undefined::Inadmissible => "n/a (inadmissible)",
            Undefined::NoPrediction => "n/a (no prediction)",
            Undefined::NoPlantBound => "n/a (plant states none)",
        }
    }

    /// A sentence saying why.
    pub fn reason(self) -> &'static str {
        match self {
            Undefined::Diverged => "the run diverged (its state went non-finite) and stopped",
            Undefined::NotSettled => "the run did not settle (its last sample is outside the band)",
            Undefined::NoSteadyWindow => {
                "the steady-state window holds no sample (metrics.steady_from is too close to the duration)"
            }
            Undefined::NoSpectralPeak => {
                "the steady-state window is too short for a spectrum, or no bin lies above metrics.chatter_min_freq"
            }
            Undefined::NotFinite => "the value is not finite",
            Undefined::NotDiverged => "the run did not diverge",
            Undefined::Inadmissible => "the thresholds are not an admissible pair (eq. (14)-(16))",
            Undefined::NoPrediction => {
                "no harmonic-balance prediction (plant.lag = 0, or an input outside its range)"
            }
            Undefined::NoPlantBound => {
                "the plant states no bound of the disturbance it adds to its nominal model (its disturbance_bound)"
            }
        }
    }
}

impl Exists {
    /// The value `v` of a metric with this rule in a run with facts `f`: the rule decides
    /// first (a value the rule excludes is dropped), then a missing or non-finite value is
    /// undefined for the rule's own reason.
    pub fn check(self, f: Facts, v: Option<f64>) -> Result<f64, Undefined> {
        use Undefined::*;
        let stopped = f.diverged
            && !matches!(
                self,
                Exists::IfDiverged | Exists::Always | Exists::IfPlantBound
            );
        if stopped {
            return Err(Diverged);
        }
        let window = matches!(self, Exists::IfSteadyWindow | Exists::IfSpectralPeak);
        if window && f.steady_samples == 0 {
            return Err(NoSteadyWindow);
        }
        let missing = match self {
            Exists::Always | Exists::IfSteadyWindow | Exists::IfNotDiverged => NotFinite,
            Exists::IfSettled => NotSettled,
            Exists::IfSpectralPeak => NoSpectralPeak,
            Exists::IfDiverged => NotDiverged,
            Exists::IfPlantBound => NoPlantBound,
        };
        match v {
            Some(x) if x.is_finite() => Ok(x),
            // a value that exists but overflowed (e.g. a bound over a huge speed)
            Some(_) => Err(NotFinite),
            None => Err(missing),
        }
    }
}

/// One metric of a run: its name (the JSON key and CSV column), unit and meaning, and how to
/// read it from a [`RunSummary`]. [`METRICS`] is the one list from which the run table, the
/// sweep's columns, compare's statistics and the heat maps all derive.
#[derive(Clone, Copy, Debug)]
pub struct MetricDef {
    /// The name: the key in `run --json`, the column in `results.csv`.
    pub name: &'static str,
    /// The unit (`-` for none).
    pub unit: &'static str,
    /// What it is, in a few words.
    pub meaning: &'static str,
    /// Summarized over seeds by `compare` (mean, std, CI).
    pub stat: bool,
    /// Shown in the terminal table of `run`.
    pub table: bool,
    /// A count (printed as an integer).
    pub count: bool,
    /// The heat-map title for sweeps, when the metric gets a map.
    pub map: Option<&'static str>,
    /// When the metric exists; `get` is `None` exactly where this rule says so.
    pub exists: Exists,
    /// The value in a summary; `None` where undefined (see `exists`).
    pub get: fn(&RunSummary) -> Option<f64>,
}

impl MetricDef {
    /// The value in `r`, or why it is undefined (the rule [`MetricDef::exists`] applied to
    /// the run's [`Facts`]).
    pub fn value(&self, r: &RunSummary) -> Result<f64, Undefined> {
        self.exists.check(r.facts(), (self.get)(r))
    }

    /// The rule of the metric `name` ([`Exists::Always`] for a name that is not a metric).
    pub fn rule(name: &str) -> Exists {
        Self::find(name).map_or(Exists::Always, |m| m.exists)
    }

    /// The definition of `name`, if it is a metric.
    pub fn find(name: &str) -> Option<&'static MetricDef> {
        METRICS.iter().find(|m| m.name == name)
    }
}

macro_rules! metric {
    ($name:ident, $unit:expr, $meaning:expr, stat = $stat:expr, table = $table:expr, count = $count:expr, map = $map:expr, exists = $exists:ident, |$r:ident| $get:expr) => {
        MetricDef {
            name: stringify!($name),
            unit: $unit,
            meaning: $meaning,
            stat: $stat,
            table: $table,
            count: $count,
            map: $map,
            exists: Exists::$exists,
            get: |$r: &RunSummary| $get,
        }
    };
}

/// Every metric of a run, in the order of the sweep's columns.
#[rustfmt::skip]
pub const METRICS: [MetricDef; 16] = [
    metric!(energy, "V s", "E = integral of |u_sm| dt (eq. (32))", stat = true, table = true, count = false, map = Some("mean energy E [V s]"), exists = Always, |r| Some(r.energy)),
    metric!(energy_total, "V s", "integral of |u_sm + u_gr| dt", stat = true, table = true, count = false, map = None, exists = Always, |r| Some(r.energy_total)),
    metric!(on_fraction, "-", "share of samples with u_sm != 0", stat = true, table = true, count = false, map = None, exists = Always, |r| Some(r.on_fraction).filter(|v| v.is_finite())),
    metric!(commutations, "-", "changes of u_sm", stat = true, table = true, count = true, map = None, exists = Always, |r| Some(r.commutations as f64)),
    metric!(settling_time, "s", "enters the band for good", stat = true, table = true, count = false, map = Some("mean settling time [s]"), exists = IfSettled, |r| r.settling_time),
    metric!(ss_rms, "m", "steady-state RMS of x - x_r (true)", stat = true, table = true, count = false, map = Some("mean steady-state RMS error [m]"), exists = IfSteadyWindow, |r| r.ss_rms),
    metric!(ss_max, "m", "steady-state max |x - x_r|", stat = true, table = true, count = false, map = None, exists = IfSteadyWindow, |r| r.ss_max),
    metric!(ss_rms_measured, "m", "steady-state RMS of the measured error", stat = true, table = true, count = false, map = None, exists = IfSteadyWindow, |r| r.ss_rms_measured),
    metric!(ss_max_measured, "m", "steady-state max of the measured error", stat = false, table = false, count = false, map = None, exists = IfSteadyWindow, |r| r.ss_max_measured),
    metric!(final_error, "m", "x - x_r at the end", stat = true, table = true, count = false, map = None, exists = IfNotDiverged, |r| r.final_error),
    metric!(chatter_freq, "rad/s", "dominant steady-state frequency of x", stat = true, table = true, count = false, map = None, exists = IfSpectralPeak, |r| r.chatter_freq),
    metric!(chatter_amp, "m", "its amplitude", stat = true, table = true, count = false, map = None, exists = IfSpectralPeak, |r| r.chatter_amp),
    metric!(disturbance_bound, "N", "worst-case |d| over the run's states", stat = false, table = true, count = false, map = None, exists = IfPlantBound, |r| r.disturbance_bound),
    metric!(sigma_m_updates, "-", "detected extrema of sigma", stat = true, table = true, count = true, map = None, exists = Always, |r| Some(r.sigma_m_updates as f64)),
    metric!(invalid_samples, "-", "samples rejected as non-finite", stat = false, table = false, count = true, map = None, exists = Always, |r| Some(r.invalid_samples as f64)),
    metric!(diverged_at, "s", "time the state went non-finite (empty: never)", stat = false, table = false, count = false, map = None, exists = IfDiverged, |r| r.diverged_at),
];

#[cfg(test)]
mod existence_tests {
    use super::*;
    use crate::{ControllerKind, Engine};
    use Undefined::*;

    /// The ways a metric can be undefined, each with the metrics it leaves undefined and why
    /// (every other metric of the registry has a value).
    /// A case: its name, its `--set`s, and the metrics it leaves undefined with the reason.
    type Case = (
        &'static str,
        Vec<&'static str>,
        Vec<(&'static str, Undefined)>,
    );

    fn cases() -> Vec<Case> {
        let steady = ["ss_rms", "ss_max", "ss_rms_measured", "ss_max_measured"];
        let chatter = ["chatter_freq", "chatter_amp"];
        let with = |names: &[&'static str], why: Undefined| -> Vec<(&'static str, Undefined)> {
            names.iter().map(|&n| (n, why)).collect()
        };
        let mut diverged = with(&steady, Diverged);
        diverged.extend(with(&chatter, Diverged));
        diverged.extend(with(&["settling_time", "final_error"], Diverged));
        let mut empty = with(&steady, NoSteadyWindow);
        empty.extend(with(&chatter, NoSteadyWindow));
        let not_diverged = (("diverged_at"), NotDiverged);
        let plus = |mut v: Vec<(&'static str, Undefined)>| {
            v.push(not_diverged);
            v
        };
        vec![
            ("default", vec![], plus(vec![])),
            // the reproducer: ⌈0.99995 · 10⁴⌉ = 10⁴ = N, no sample in [t_ss, T]
            (
                "empty steady window",
                vec!["metrics.steady_from=0.99995"],
                plus(empty),
            ),
            // 10 samples: a window, but too short for a spectrum
            (
                "short steady window",
                vec!["metrics.steady_from=0.999"],
                plus(with(&chatter, NoSpectralPeak)),
            ),
            (
                "never settled",
                vec!["metrics.band=1e-9"],
                plus(vec![("settling_time", NotSettled)]),
            ),
            ("diverged", vec!["disturbance.viscous=2e4"], diverged),
        ]
    }

    fn summary(sets: &[&str], kind: ControllerKind) -> RunSummary {
        let mut s = Scenario::paper_default();
        for set in sets {
            s.set(set).unwrap();
        }
        Engine::new(&s.validate().unwrap(), kind)
            .unwrap()
            .summarize(1, &mut ())
    }

    /// For every rule: a value that exists is itself, a missing one is undefined for the
    /// rule's own reason, and one that exists but is not finite (an overflow) is `NotFinite`,
    /// never the rule's reason (an overflowed disturbance bound is not "plant states none").
    #[test]
    fn a_missing_value_has_its_rules_reason_a_non_finite_one_is_not_finite() {
        let f = Facts {
            diverged: false,
            steady_samples: 10,
        };
        let rules = [
            (Exists::Always, NotFinite),
            (Exists::IfSettled, NotSettled),
            (Exists::IfSteadyWindow, NotFinite),
            (Exists::IfNotDiverged, NotFinite),
            (Exists::IfSpectralPeak, NoSpectralPeak),
            (Exists::IfDiverged, NotDiverged),
            (Exists::IfPlantBound, NoPlantBound),
        ];
        for (rule, missing) in rules {
            assert_eq!(rule.check(f, Some(1.5)), Ok(1.5), "{rule:?}");
            assert_eq!(rule.check(f, None), Err(missing), "{rule:?}");
            for v in [f64::INFINITY, f64::NEG_INFINITY, f64::NAN] {
                assert_eq!(rule.check(f, Some(v)), Err(NotFinite), "{rule:?} {v}");
            }
        }
        // a diverged run: the plant's bound and the always-defined sums still exist
        let d = Facts {
            diverged: true,
            ..f
        };
        assert_eq!(Exists::IfPlantBound.check(d, Some(2.0)), Ok(2.0));
        assert_eq!(Exists::Always.check(d, Some(2.0)), Ok(2.0));
        assert_eq!(Exists::IfSettled.check(d, Some(2.0)), Err(Diverged));
    }

    #[test]
    fn every_metric_is_null_exactly_where_its_rule_says_and_says_why() {
        for (case, sets, undefined) in cases() {
            for kind in [ControllerKind::Tsm, ControllerKind::EsSosmc] {
                let r = summary(&sets, kind);
                let json = serde_json::to_value(&r).unwrap();
                for m in &METRICS {
                    let want = undefined.iter().find(|(n, _)| *n == m.name).map(|x| x.1);
                    let got = m.value(&r);
                    assert_eq!(got.err(), want, "{case}, {kind:?}: {}", m.name);
                    // the summary's own field agrees with the rule: null, never a number
                    assert_eq!((m.get)(&r).is_none(), want.is_some(), "{case}: {}", m.name);
                    let key = &json[m.name];
                    assert_eq!(key.is_null(), want.is_some(), "{case}: {} = {key}", m.name);
                    if let Ok(v) = got {
                        assert!(v.is_finite(), "{case}: {}", m.name);
                    }
                }
            }
        }
    }

    #[test]
    fn a_diverged_run_counts_its_on_fraction_over_the_samples_simulated() {
        let r = summary(&["disturbance.viscous=2e4"], ControllerKind::Tsm);
        let simulated = r
            .samples_simulated
            .expect("a diverged run says how far it got");
        assert!(simulated < r.samples);
        assert_eq!(
            r.diverged_at,
            Some(simulated as f64 / r.scenario.sensor.rate)
        );
        // TSM is on at every sample: 1, not simulated / scheduled (≈ 0.004 before the fix)
        assert_eq!(r.on_fraction, 1.0);
        let f = summary(&[], ControllerKind::Tsm);
        assert_eq!(f.samples_simulated, None);
        assert!(serde_json::to_value(&f)
            .unwrap()
            .get("samples_simulated")
            .is_none());
    }

    #[test]
    fn the_rules_decide_before_the_value() {
        let f = |diverged, steady_samples| Facts {
            diverged,
            steady_samples,
        };
        assert_eq!(
            Exists::IfSteadyWindow.check(f(false, 0), Some(0.0)),
            Err(NoSteadyWindow)
        );
        assert_eq!(
            Exists::IfSteadyWindow.check(f(true, 9), Some(1.0)),
            Err(Diverged)
        );
        assert_eq!(Exists::IfSettled.check(f(false, 9), None), Err(NotSettled));
        assert_eq!(
            Exists::IfSpectralPeak.check(f(false, 9), None),
            Err(NoSpectralPeak)
        );
        assert_eq!(Exists::Always.check(f(true, 0), Some(2.0)), Ok(2.0));
        assert_eq!(
            Exists::Always.check(f(false, 0), Some(f64::NAN)),
            Err(NotFinite)
        );
        assert_eq!(
            Exists::IfDiverged.check(f(false, 0), None),
            Err(NotDiverged)
        );
        assert_eq!(Exists::IfDiverged.check(f(true, 0), Some(0.1)), Ok(0.1));
        // every reason has its own text, none is "never" but "did not diverge"
        let all = Undefined::ALL;
        let texts: std::collections::BTreeSet<_> = all.iter().map(|u| u.text()).collect();
        assert_eq!(texts.len(), all.len());
        assert!(all.iter().all(|u| u.text() != "never" || *u == NotDiverged));
    }
}
