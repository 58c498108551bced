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
    pub disturbance_bound: f64,
    /// The design bound D of the scenario \[N\].
    pub disturbance_design_bound: f64,
    /// The control authority K·U \[N\].
    pub authority: f64,
    /// `true` when the computed bound exceeds K·U: the paper's condition U > D is violated.
    pub disturbance_exceeds_authority: bool,
    /// `true` when the computed bound exceeds the design bound D.
    pub disturbance_exceeds_design_bound: bool,
    /// Each component's worst case \[N\].
    pub disturbance_components: DisturbanceBound,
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
        let authority = s.plant.gain * s.controller.amplitude;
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
            chatter_freq: m.chatter_freq,
            chatter_freq_hz: m.chatter_freq.map(|w| w / (2.0 * std::f64::consts::PI)),
            chatter_amp: m.chatter_amp,
            chatter_at_edge: m.chatter_at_edge,
            disturbance_bound: bound.total,
            disturbance_design_bound: s.disturbance.bound,
            authority,
            disturbance_exceeds_authority: bound.total > authority,
            disturbance_exceeds_design_bound: bound.total > s.disturbance.bound,
            disturbance_components: bound,
            sigma_m_updates: m.sigma_m_updates,
            invalid_samples: m.invalid_samples,
            speed_max: m.speed_max,
            custom: kind.is_none(),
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
    /// The value in a summary; `None` where undefined (never settled, no spectrum).
    pub get: fn(&RunSummary) -> Option<f64>,
}

impl MetricDef {
    /// The definition of `name`, if it is a metric.
    pub fn find(name: &str) -> Option<&'static MetricDef> {
        METRICS.iter().find(|m| m.name == name)
    }
}

macro_rules! metric {
    ($name:ident, $unit:expr, $meaning:expr, stat = $stat:expr, table = $table:expr, count = $count:expr, map = $map:expr, |$r:ident| $get:expr) => {
        MetricDef {
            name: stringify!($name),
            unit: $unit,
            meaning: $meaning,
            stat: $stat,
            table: $table,
            count: $count,
            map: $map,
            get: |$r: &RunSummary| $get,
        }
    };
}

/// Every metric of a run, in the order of the sweep's columns.
#[rustfmt::skip]
pub const METRICS: [MetricDef; 16] = [
    metric!(energy, "V s", "E = integral of |u_sm| dt (eq. (32))", stat = true, table = true, count = false, map = Some("mean energy E [V s]"), |r| Some(r.energy)),
    metric!(energy_total, "V s", "integral of |u_sm + u_gr| dt", stat = true, table = true, count = false, map = None, |r| Some(r.energy_total)),
    metric!(on_fraction, "-", "share of samples with u_sm != 0", stat = true, table = true, count = false, map = None, |r| Some(r.on_fraction)),
    metric!(commutations, "-", "changes of u_sm", stat = true, table = true, count = true, map = None, |r| Some(r.commutations as f64)),
    metric!(settling_time, "s", "enters the band for good", stat = true, table = true, count = false, map = Some("mean settling time [s]"), |r| r.settling_time),
    metric!(ss_rms, "m", "steady-state RMS of x - x_r (true)", stat = true, table = true, count = false, map = Some("mean steady-state RMS error [m]"), |r| r.ss_rms),
    metric!(ss_max, "m", "steady-state max |x - x_r|", stat = true, table = true, count = false, map = None, |r| r.ss_max),
    metric!(ss_rms_measured, "m", "steady-state RMS of the measured error", stat = true, table = true, count = false, map = None, |r| r.ss_rms_measured),
    metric!(ss_max_measured, "m", "steady-state max of the measured error", stat = false, table = false, count = false, map = None, |r| r.ss_max_measured),
    metric!(final_error, "m", "x - x_r at the end", stat = true, table = true, count = false, map = None, |r| r.final_error),
    metric!(chatter_freq, "rad/s", "dominant steady-state frequency of x", stat = true, table = true, count = false, map = None, |r| r.chatter_freq),
    metric!(chatter_amp, "m", "its amplitude", stat = true, table = true, count = false, map = None, |r| r.chatter_amp),
    metric!(disturbance_bound, "N", "worst-case |d| over the run's states", stat = false, table = true, count = false, map = None, |r| Some(r.disturbance_bound)),
    metric!(sigma_m_updates, "-", "detected extrema of sigma", stat = true, table = true, count = true, map = None, |r| Some(r.sigma_m_updates as f64)),
    metric!(invalid_samples, "-", "samples rejected as non-finite", stat = false, table = false, count = true, map = None, |r| Some(r.invalid_samples as f64)),
    metric!(diverged_at, "s", "time the state went non-finite (empty: never)", stat = false, table = false, count = false, map = None, |r| r.diverged_at),
];
