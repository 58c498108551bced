//! Identification of the voice-coil parameters from measured logs: output-error least squares
//! with the simulator's plant driven by the recorded input, by multiple shooting.
//!
//! ## What is fitted
//! With the mass m given (input-to-position data fix K/m, not m), the parameters the data
//! determine are the gain K, the coil lag μ, the gravity residual r = K·u_gr − G (the net
//! force at u_sm = 0; G alone is not separable from K·u_gr), the Coulomb force F_c, the
//! viscous coefficient b and the cogging amplitude F_cog. The cogging period is the
//! scenario's, or the best of a search
//! ([`IdentifyOptions::cogging_periods`]: one fit per candidate). The
//! remaining scenario values (the Coulomb smoothing velocity, the gain ripple, F_0, …) are
//! held; the measurement delay is the scenario's `sensor.delay` (whole samples), or the best
//! of a search ([`IdentifyOptions::delays`]: one fit per candidate, the position column
//! compared with the simulation that many samples later), and the quantization is taken as
//! part of the noise. Any of the six can be held too ([`IdentifyOptions::fixed`]).
//!
//! ## How
//! Each log is cut into windows of [`IdentifyOptions::window`] seconds. In each window the
//! plant ([`Plant::step`](smcbench_sim::plant::Plant::step), the simulator's own integrator, no random force) is driven by the
//! logged input u = u_sm + u_gr from the window's initial position and velocity, which are
//! nuisance parameters of the fit (so a double integrator cannot drift across the log); the
//! coil force at the window's start follows from the recorded input alone (μ·v̇ = K·u − v,
//! from v = G at the log's start, i.e. a log that starts at rest). The residual is the logged
//! position minus the simulated one at every sample. The sum of squares is minimized by
//! Levenberg–Marquardt (the `levenberg-marquardt` crate, MINPACK's trust-region algorithm
//! with pivoted QR), first over the nuisance parameters alone, then over everything; the
//! Jacobian is by central differences.
//!
//! Then a second pass over longer windows ([`IdentifyOptions::refine_window`], 1 s): it
//! starts from the first pass's values, its windows' initial states taken from the first
//! pass's trajectory. Every window state is a fitted value that absorbs part of what the
//! parameters do to the trajectory, the lag most (its effect on a window is much like a
//! change of the window's initial velocity), so fewer windows pin μ: its standard error
//! on the README's example rig pair (two 1-s logs) is 2.2e-4 s from the 0.1-s windows alone
//! (`--refine-window 0`) and 7.6e-5 s after the second pass. Short windows first, because a
//! long window alone, started from values far from the plant's, can lead the optimizer into
//! a local minimum (a lag several times the truth, with a small standard error). A second
//! pass that fits worse than the first by more than [`REFINE_MARGIN`] is dropped, with a warning.
//!
//! ## Uncertainty
//! cov = σ̂²·(JᵀJ)⁻¹ with σ̂² = SSR/(N − p) at the optimum (pseudo-inverse by SVD); the 99 %
//! interval is value ± 2.576·SE (for μ, fitted as ln μ, the interval of ln μ mapped back).
//!
//! ## Determined or not: one rule
//! A fitted parameter is *determined* only when all of these hold (otherwise its note and a
//! warning give the reasons with numbers, and [`Identification::undetermined`] names it):
//! - its Jacobian column (and every window-state column) is finite, and not zero;
//! - its column is not absorbed by the windows' initial states, and does not lie in the
//!   numerical null space of the Jacobian: the information matrix with the window states
//!   eliminated, scaled to unit diagonal, has no eigenvalue below [`SINGULAR_TOL`]² of its
//!   largest whose eigenvector weighs on the parameter (a relative singular value below
//!   [`SINGULAR_TOL`]);
//! - its standard error is finite and > 0 (a standard error of exactly 0 is never certainty:
//!   it is what a parameter that did not move from its initial value has when the residuals
//!   do not depend on it);
//! - its relative standard error is at most [`UNDETERMINED_RSE`] and its |correlation| with
//!   every other fitted parameter at most [`UNDETERMINED_CORRELATION`];
//! - the logs hold a transient: in at least one log the position's excursion (the 99.5th
//!   minus the 0.5th percentile) exceeds [`TRANSIENT_RATIO`] times that log's noise floor.
//!   A steady state alone (chattering around the setpoint) carries no transient, and every
//!   parameter fitted to it is undetermined, however small its standard error.
//!
//! ## Windows
//! A window holds at least [`MIN_WINDOW_SAMPLES`] samples and the logs at most
//! [`MAX_WINDOWS`] windows (each adds two fitted values and the dense least-squares cost
//! grows with their square); outside these the call is refused naming `--window`, the value
//! and the bound in seconds at the log's rate.

mod parameter;
mod problem;
mod uncertainty;

use parameter::Parameter::{Cogging, Coulomb, Gain, GravityResidual, Lag, Viscous};
use parameter::*;
pub use parameter::{scenario_parameters, Held, Parameter, PARAMETERS};
use problem::*;
use uncertainty::*;

use levenberg_marquardt::{LevenbergMarquardt, TerminationReason};
use nalgebra::DVector;
use serde::Serialize;
use smcbench_sim::Scenario;

use super::log::Log;
use crate::arg::Arg;
use crate::error::{Error, Result};
/// The Welch spectrum of the residuals (it lives with the FFT, in `smcbench_sim::fft`).
pub use smcbench_sim::fft::welch;

/// The relative standard error above which a parameter counts as not determined (50 %).
pub const UNDETERMINED_RSE: f64 = 0.5;

/// The |correlation| with another fitted parameter above which a parameter counts as not
/// determined (0.99).
pub const UNDETERMINED_CORRELATION: f64 = 0.99;

/// How far the residual RMS may exceed the data's noise floor before a warning (5 %).
pub const NOISE_FLOOR_MARGIN: f64 = 0.05;

/// The relative singular value (of the Jacobian with the window states eliminated, columns
/// scaled to unit norm) below which its direction counts as the numerical null space (1e-6).
pub const SINGULAR_TOL: f64 = 1e-6;

/// The position's excursion (99.5th − 0.5th percentile) over its noise floor above which a
/// log holds a transient (20: white noise alone spans about 5 noise floors).
pub const TRANSIENT_RATIO: f64 = 20.0;

/// The fewest samples a window may hold (50).
pub const MIN_WINDOW_SAMPLES: usize = 50;

/// The most windows over all logs (100: 206 fitted values with the six parameters; on one
/// 1-s log at 10 kHz, 50 windows take about 20 s of CPU and 100 windows over 100 s, the dense
/// least-squares cost growing with the square of the fitted values).
pub const MAX_WINDOWS: usize = 100;

/// How much larger the second pass's residual RMS may be than the first pass's before the
/// second pass is dropped (1 %: fewer window states cost a residual RMS of about
/// (windows removed · 2) / (2 · samples), far below; a long window that drifts off the data
/// costs much more).
pub const REFINE_MARGIN: f64 = 0.01;

/// The two-sided 99 % normal quantile.
pub const Z99: f64 = 2.575_829_303_548_901;

/// Choices of an identification.
#[derive(Clone, Debug, PartialEq)]
pub struct IdentifyOptions {
    /// The mover mass m \[kg\].
    pub mass: f64,
    /// Length of the multiple-shooting windows of the first pass \[s\]. Default 0.1.
    pub window: f64,
    /// Length of the windows of the second pass \[s\], which starts from the first pass's
    /// values (0: no second pass; otherwise at least `window`). Default 1.0: the windows'
    /// initial states are fitted values that absorb part of what the lag does to the
    /// trajectory, so fewer, longer windows pin μ (about 2.5× smaller standard error than
    /// 0.1-s windows on 1-s logs), while the short first pass keeps the optimizer out of the
    /// local minima a long window alone can fall into. A second pass that fits worse than the
    /// first by more than [`REFINE_MARGIN`] is dropped with a warning.
    pub refine_window: f64,
    /// What is held at the scenario's values: parameters, and the delay (held unless
    /// searched; holding it and searching it is refused).
    pub fixed: Vec<Held>,
    /// Search the cogging period over these values \[m\] (one full fit each, the smallest
    /// residual wins); empty: the scenario's period is given.
    pub cogging_periods: Vec<f64>,
    /// Search the measurement delay over these values \[samples\] (one fit each, the
    /// smallest residual wins); empty: the scenario's `sensor.delay` is given.
    pub delays: Vec<u32>,
}

impl IdentifyOptions {
    /// The defaults with mass `m`.
    pub fn new(mass: f64) -> Self {
        Self {
            mass,
            window: 0.1,
            refine_window: 1.0,
            fixed: Vec::new(),
            cogging_periods: Vec::new(),
            delays: Vec::new(),
        }
    }
}

/// One estimated (or held) parameter.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Estimate {
    /// Name (see [`PARAMETERS`]).
    pub name: &'static str,
    /// Unit.
    pub unit: &'static str,
    /// The scenario's value, where the fit started.
    pub initial: f64,
    /// The estimate (the initial value when held).
    pub value: f64,
    /// Held at the scenario's value.
    pub fixed: bool,
    /// Standard error (null when held or undefined).
    pub std_error: Option<f64>,
    /// 99 % interval (null when held or undefined).
    pub ci99: Option<[f64; 2]>,
    /// Whether the data determine it (see the module docs).
    pub determined: bool,
    /// Why not, with numbers.
    pub note: Option<String>,
}

/// A fitted log: the logged and the fitted position per sample, and the residual's spectrum.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Fit {
    /// The log.
    pub log: String,
    /// Its rate \[Hz\].
    pub rate: f64,
    /// Logged position \[m\].
    #[serde(skip)]
    pub measured: Vec<f64>,
    /// Fitted position (window by window) \[m\].
    #[serde(skip)]
    pub fitted: Vec<f64>,
    /// RMS of the residual \[m\].
    pub residual_rms: f64,
    /// Amplitude spectrum of the residual: (frequency \[Hz\], amplitude density \[m/√Hz\]),
    /// Welch average of Hann-windowed segments of 1024 samples.
    #[serde(skip)]
    pub spectrum: Vec<(f64, f64)>,
}

/// The gravity feed-forward that cancels the identified residual: the logs were recorded
/// with `current`, which leaves the net force r = K·u_gr − G on the mover; `cancelling` =
/// G/K makes it zero on the identified plant (`identify --retune-feedforward` writes it).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Feedforward {
    /// The scenario's u_gr \[V\], the feed-forward the logs were recorded with.
    pub current: f64,
    /// The identified residual r = K·u_gr − G \[N\] it leaves.
    pub residual: f64,
    /// u_gr = G/K \[V\]: the feed-forward with a zero residual on the identified plant.
    pub cancelling: f64,
}

impl Feedforward {
    /// The feed-forward of `id`: `None` unless the gravity residual is fitted and both it and
    /// the gain are determined (a held residual is the scenario's, not the data's), or when
    /// the identified gain is not positive.
    pub fn of(id: &Identification) -> Option<Self> {
        let known = |name: &str, held_ok: bool| {
            id.parameters
                .iter()
                .any(|p| p.name == name && (p.determined || (held_ok && p.fixed)))
        };
        let plant = &id.scenario.plant;
        let cancelling = plant.gravity / plant.gain;
        let known = known("gain", true) && known("gravity_residual", false);
        (known && cancelling.is_finite()).then_some(Self {
            current: plant.gravity_compensation,
            residual: plant.gain * plant.gravity_compensation - plant.gravity,
            cancelling,
        })
    }
}

/// Why an identification gives no scenario to write (see [`Identification::written`]).
#[derive(Clone, Debug, PartialEq)]
pub enum Refusal {
    /// Fitted parameters the data do not determine (and undetermined ones were not allowed).
    Undetermined(Vec<&'static str>),
    /// The feed-forward was to be retuned, but there is no identified residual to cancel:
    /// it is held (`held`), or it or the gain is not determined.
    NothingToCancel {
        /// The gravity residual was held at the scenario's value.
        held: bool,
    },
    /// The fitted values do not make a scenario the simulator accepts.
    Invalid(String),
}

impl std::fmt::Display for Refusal {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Undetermined(names) => {
                write!(f, "not determined by the data: {}", names.join(", "))
            }
            Self::NothingToCancel { held: true } => f.write_str(
                "the gravity residual is held, so the data say nothing about it: no feed-forward to retune",
            ),
            Self::NothingToCancel { held: false } => f.write_str(
                "the gravity residual or the gain is not determined by the data: no feed-forward to retune",
            ),
            Self::Invalid(e) => {
                write!(f, "the fitted parameters do not make a valid scenario ({e})")
            }
        }
    }
}

/// The scenario `identify` writes to identified.toml, and the comment lines above it.
#[derive(Clone, Debug)]
pub struct Written {
    /// The identified scenario, validated (with the cancelling feed-forward when retuned).
    pub scenario: smcbench_sim::ValidScenario,
    /// Comment lines (without `# `): the caveat of undetermined parameters, the feed-forward.
    pub comments: Vec<String>,
}

impl Identification {
    /// The one rule for the identified scenario (identified.toml, Python's `.scenario`): none
    /// while a fitted parameter is undetermined unless `allow_undetermined` (then a caveat
    /// names them); with `retune_feedforward` the gravity feed-forward is G/K (refused when
    /// there is no identified residual); otherwise the cancelling value is named in a comment.
    pub fn written(
        &self,
        retune_feedforward: bool,
        allow_undetermined: bool,
    ) -> std::result::Result<Written, Refusal> {
        if !self.undetermined.is_empty() && !allow_undetermined {
            return Err(Refusal::Undetermined(self.undetermined.clone()));
        }
        let mut comments = Vec::new();
        if !self.undetermined.is_empty() {
            comments.push(format!(
                "WARNING: not determined by the data (written anyway, as asked): {}",
                self.undetermined.join(", ")
            ));
        }
        let mut s = self.scenario.clone();
        match (self.feedforward, retune_feedforward) {
            (None, true) => {
                let held = self
                    .parameters
                    .iter()
                    .any(|p| p.name == "gravity_residual" && p.fixed);
                return Err(Refusal::NothingToCancel { held });
            }
            (None, false) => {}
            (Some(f), true) => {
                s.plant.gravity_compensation = f.cancelling;
                comments.push(format!(
                    "plant.gravity_compensation retuned, as asked, from {} V to G/K = {} V: it cancels the identified gravity residual {} N",
                    crate::fmt::num(f.current),
                    crate::fmt::num(f.cancelling),
                    crate::fmt::num(f.residual)
                ));
            }
            (Some(f), false) => comments.push(format!(
                "the identified gravity residual K·u_gr − G = {} N is left as the rig had it (u_gr = {} V); plant.gravity_compensation = {} (G/K) cancels it: identify writes that when asked to retune the feed-forward",
                crate::fmt::num(f.residual),
                crate::fmt::num(f.current),
                crate::fmt::num(f.cancelling)
            )),
        }
        let scenario = s.validate().map_err(|e| Refusal::Invalid(e.to_string()))?;
        Ok(Written { scenario, comments })
    }
}

/// The optimizer's stop in words (the crate's reasons are Rust enum variants).
fn termination_words(t: &TerminationReason) -> String {
    match t {
        TerminationReason::Converged { ftol, xtol } => format!(
            "converged: {}",
            match (ftol, xtol) {
                (true, true) => "the cost and the parameters stopped changing (ftol and xtol)",
                (true, false) => "the cost stopped decreasing (relative change below ftol)",
                (false, true) => "the parameters stopped changing (relative step below xtol)",
                (false, false) => "by the optimizer's tolerances",
            }
        ),
        TerminationReason::Orthogonal => {
            "converged: the residuals are orthogonal to the Jacobian's columns (gtol)".into()
        }
        TerminationReason::ResidualsZero => "converged: the residuals are zero".into(),
        TerminationReason::LostPatience => {
            "stopped: the evaluation budget ran out before convergence".into()
        }
        TerminationReason::NoImprovementPossible(what) => {
            format!("stopped: no further improvement possible at machine precision ({what})")
        }
        TerminationReason::Numerical(what) => format!("stopped: a non-finite {what}"),
        TerminationReason::User(what) => format!("stopped: the residuals failed ({what})"),
        TerminationReason::NoParameters => "stopped: nothing to fit".into(),
        TerminationReason::NoResiduals => "stopped: no residuals".into(),
        TerminationReason::WrongDimensions(what) => {
            format!("stopped: wrong dimensions of the {what}")
        }
    }
}

/// The result of [`identify`].
#[derive(Clone, Debug, Serialize)]
pub struct Identification {
    /// The mass given \[kg\].
    pub mass: f64,
    /// The six parameters.
    pub parameters: Vec<Estimate>,
    /// The scenario with the fitted values (mass, gain, lag, gravity = K·u_gr − r, coulomb,
    /// viscous, cogging).
    pub scenario: Scenario,
    /// RMS of all residuals \[m\]: the noise level the fit leaves.
    pub residual_rms: f64,
    /// The sensor-noise level of the logs themselves \[m\]: RMS of the second differences
    /// x\[k+1\] − 2x\[k\] + x\[k−1\] over √6 (white noise; the motion's share is ~a·T_s², far
    /// below). A residual RMS above it by more than [`NOISE_FLOOR_MARGIN`] is warned about.
    pub noise_floor: f64,
    /// Residuals N.
    pub samples: usize,
    /// Windows of the final fit.
    pub windows: usize,
    /// The windows' length \[s\] of the final fit: the second pass's
    /// ([`IdentifyOptions::refine_window`]), or the first pass's when there is no second
    /// pass or it was dropped (a warning says why); a log shorter than it is one window, and
    /// the last window of a log takes in a tail shorter than half a window.
    pub window: f64,
    /// Fitted values p (physical + 2 per window).
    pub fitted_values: usize,
    /// Residual evaluations of the optimizer.
    pub evaluations: usize,
    /// Why the optimizer stopped, in words ("converged: the cost stopped decreasing …").
    pub termination: String,
    /// The feed-forward that cancels the identified gravity residual; null when the residual
    /// or the gain is not determined (see [`Feedforward::of`]).
    pub feedforward: Option<Feedforward>,
    /// Correlation matrix of the fitted physical parameters (in the order of `parameters`,
    /// held ones left out).
    pub correlation: Vec<Vec<f64>>,
    /// Names of the rows of `correlation`.
    pub correlation_names: Vec<&'static str>,
    /// Parameters the data do not determine, with numbers, and the logs' misfits.
    pub warnings: Vec<String>,
    /// The fitted parameters that are not determined (see the module docs); empty when
    /// every fitted one is. `identify` writes `identified.toml` only when it is empty.
    pub undetermined: Vec<&'static str>,
    /// Whether the logs hold a transient (see the module docs).
    pub transient: bool,
    /// The largest over the logs of the position's excursion (99.5th − 0.5th percentile)
    /// over the log's noise floor; null when undefined (a constant log).
    pub excursion_to_noise: Option<f64>,
    /// Where the logs do not fit the scenario (position scale, input range).
    pub log_warnings: Vec<crate::rig::Warning>,
    /// The cogging period \[m\] of the fit (the scenario's, or the best of the search).
    pub cogging_period: f64,
    /// The period search: (period \[m\], residual RMS \[m\]) per candidate; empty without one.
    pub cogging_period_search: Vec<(f64, f64)>,
    /// The measurement delay \[samples\] of the fit (the scenario's, or the best of the
    /// search); the identified scenario's `sensor.delay`.
    pub delay: u32,
    /// The delay search: (delay \[samples\], residual RMS \[m\]) per candidate; empty without.
    pub delay_search: Vec<(u32, f64)>,
    /// Per log (with a delay d, the position from sample d on against the simulation).
    pub fits: Vec<Fit>,
}

/// Identifies the plant from `logs`, starting from scenario `s` (its values are the initial
/// guess and the held values; its u_gr turns a u_sm log into the input).
pub fn identify(logs: &[Log], s: &Scenario, opts: &IdentifyOptions) -> Result<Identification> {
    identify_with_progress(logs, s, opts, None)
}

/// [`identify`], reporting each finished optimizer stage (phase `identify`; the units are the
/// stages of every cogging-period candidate).
pub fn identify_with_progress(
    logs: &[Log],
    s: &Scenario,
    opts: &IdentifyOptions,
    progress: Option<&(dyn Fn(crate::Progress) + Sync)>,
) -> Result<Identification> {
    smcbench_sim::plants::require_voice_coil(s, "identification")?;
    let free = free_parameters(opts)?;
    let candidates = (opts.cogging_periods.len().max(1) * opts.delays.len().max(1)) as u64;
    // per candidate: the window states, the stages, the second pass
    let total = candidates * (2 + stage_sets(&free).len() as u64);
    let done = std::sync::atomic::AtomicU64::new(0);
    let tick = || {
        let d = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
        if let Some(f) = progress {
            f(crate::Progress {
                phase: "identify",
                done: d,
                total,
            });
        }
    };
    let delays = if opts.delays.is_empty() {
        vec![s.sensor.delay]
    } else {
        opts.delays.clone()
    };
    let (mut id, scan) = best_of(&delays, |d| {
        let shifted = delayed(logs, d)?;
        let mut sd = s.clone();
        sd.sensor.delay = 0;
        let mut id = identify_periods(&shifted, &sd, opts, &tick)?;
        id.delay = d;
        id.scenario.sensor.delay = d;
        Ok(id)
    })?;
    if !opts.delays.is_empty() {
        id.delay_search = scan;
    }
    Ok(id)
}

/// The fit of the smallest residual RMS over `candidates` (the first of equals), and the
/// profile: (candidate, residual RMS) per candidate, in order.
fn best_of<T: Copy>(
    candidates: &[T],
    mut fit: impl FnMut(T) -> Result<Identification>,
) -> Result<(Identification, Vec<(T, f64)>)> {
    let mut best: Option<Identification> = None;
    let mut scan = Vec::with_capacity(candidates.len());
    for &c in candidates {
        let id = fit(c)?;
        scan.push((c, id.residual_rms));
        if best
            .as_ref()
            .is_none_or(|b| id.residual_rms < b.residual_rms)
        {
            best = Some(id);
        }
    }
    let best = best.ok_or_else(|| Error::input("identify: no candidate to search"))?;
    Ok((best, scan))
}

/// The logs as an undelayed sensor would have recorded them with a delay of `d` samples:
/// the position from sample d on, against the control up to d samples before the end.
fn delayed(logs: &[Log], d: u32) -> Result<Vec<Log>> {
    crate::check("delay", f64::from(d), "0 ..= 10000 samples", d <= 10_000)?;
    let d = d as usize;
    logs.iter()
        .map(|l| {
            if l.len() < d + 2 {
                return Err(Error::input(format!(
                    "identify: {}: {} samples cannot hold a delay of {d} samples",
                    l.origin,
                    l.len()
                )));
            }
            let mut out = l.clone();
            out.x.drain(..d);
            out.control.truncate(l.len() - d);
            Ok(out)
        })
        .collect()
}

/// [`identify_at`] at the scenario's cogging period, or the best of the period search.
fn identify_periods(
    logs: &[Log],
    s: &Scenario,
    opts: &IdentifyOptions,
    tick: &dyn Fn(),
) -> Result<Identification> {
    if opts.cogging_periods.is_empty() {
        return identify_at(logs, s, opts, tick);
    }
    let (mut id, scan) = best_of(&opts.cogging_periods, |p| {
        crate::check("cogging period", p, "> 0 m", p > 0.0)?;
        let mut sp = s.clone();
        sp.disturbance.cogging_period = p;
        identify_at(logs, &sp, opts, tick)
    })?;
    id.cogging_period_search = scan;
    Ok(id)
}

/// The candidates of a cogging-period search over `min ..= max` \[m\]: `n` equally spaced
/// periods (the CLI's `--cogging-period-search MIN:MAX:N`, Python's
/// `cogging_period_search=(MIN, MAX, N)`); None unless 0 < min < max < ∞ and 2 ≤ n ≤ 100.
pub fn period_grid(min: f64, max: f64, n: usize) -> Option<Vec<f64>> {
    if !(min > 0.0 && max > min && max.is_finite() && (2..=100).contains(&n)) {
        return None;
    }
    Some(
        (0..n)
            .map(|i| min + (max - min) * i as f64 / (n - 1) as f64)
            .collect(),
    )
}

/// `refine_window` is 0 (no second pass) or at least `window`.
fn check_refine(opts: &IdentifyOptions) -> Result<()> {
    let r = opts.refine_window;
    if r == 0.0 || (r.is_finite() && r >= opts.window) {
        return Ok(());
    }
    Err(crate::AnalysisError::new(
        "refine_window",
        r,
        format!(
            "0 (no second pass) or >= window ({} s)",
            crate::fmt::compact(opts.window)
        ),
    )
    .into())
}

/// The indices of the fitted parameters (all but the held ones), after checking the names.
fn free_parameters(opts: &IdentifyOptions) -> Result<Vec<usize>> {
    // the delay is held unless searched: `delay` says so
    if opts.fixed.contains(&Held::Delay) && !opts.delays.is_empty() {
        return Err(Error::argument(crate::message![
            (Arg::Fix, "delay"),
            " with ",
            Arg::DelaySearch,
            ": hold the delay or search it, not both",
        ]));
    }
    Ok(Parameter::ALL
        .into_iter()
        .filter(|&p| !opts.fixed.contains(&Held::Parameter(p)))
        .map(Parameter::index)
        .collect())
}

/// The optimizer's stages after the window states: the gain and the gravity residual
/// (nearly linear in the data), then every parameter but the lag, then everything (each
/// stage with the free ones among them).
fn stage_sets(free: &[usize]) -> Vec<Vec<usize>> {
    let mut stages: Vec<Vec<usize>> = Vec::new();
    let gain_and_residual = [Gain, GravityResidual];
    let all_but_the_lag = [Gain, GravityResidual, Coulomb, Viscous, Cogging];
    for set in [&gain_and_residual[..], &all_but_the_lag, &Parameter::ALL] {
        let st: Vec<usize> = free
            .iter()
            .copied()
            .filter(|&j| set.contains(&Parameter::ALL[j]))
            .collect();
        if !st.is_empty() && stages.last() != Some(&st) {
            stages.push(st);
        }
    }
    stages
}

/// [`identify`] at the scenario's cogging period; `tick` after each optimizer stage.
fn identify_at(
    logs: &[Log],
    s: &Scenario,
    opts: &IdentifyOptions,
    tick: &dyn Fn(),
) -> Result<Identification> {
    crate::check("mass", opts.mass, "> 0 kg", opts.mass > 0.0)?;
    check_refine(opts)?;
    let free = free_parameters(opts)?;
    let windows = make_windows(logs, opts.window, Arg::Window)?;
    if s.sensor.delay > 0 {
        return Err(Error::input(format!(
            "identify: sensor.delay = {} samples: the fit assumes an undelayed position; shift the log's position column by the delay and set sensor.delay = 0",
            s.sensor.delay
        )));
    }
    if s.plant.lag <= 0.0 {
        return Err(Error::input(
            "identify: the scenario's plant.lag is 0; start from a positive coil lag (e.g. 1e-3 s)",
        ));
    }
    let u_gr = s.plant.gravity_compensation;
    let data: Vec<LogData> = logs
        .iter()
        .map(|l| {
            let mut b = s.clone();
            b.sensor.rate = l.rate;
            LogData {
                x: l.x.clone(),
                u: l.u(u_gr),
                plant_base: b,
            }
        })
        .collect();
    let m = windows.last().map_or(0, |w| w.offset + (w.k1 - w.k0));
    let base = scenario_parameters(s);
    let mut nuisance = Vec::with_capacity(2 * windows.len());
    for w in &windows {
        let l = &logs[w.log];
        let (x0, v0) = initial_guess(&l.x[w.k0..w.k1], 1.0 / l.rate);
        nuisance.push(x0);
        nuisance.push(v0);
    }
    if m <= free.len() + nuisance.len() + 1 {
        return Err(Error::input(format!(
            "identify: {m} samples cannot fit {} values; record longer logs",
            free.len() + nuisance.len()
        )));
    }
    // stage 1: the windows' initial states with the scenario's parameters
    let stage1 = Problem {
        logs: &data,
        windows: windows.clone(),
        base,
        free: free.clone(),
        nuisance_free: true,
        theta: DVector::from_vec(nuisance.clone()),
        nuisance: nuisance.clone(),
        physical_free: false,
        m,
        template: s,
        mass: opts.mass,
    };
    let (stage1, r1) = LevenbergMarquardt::new().minimize(stage1);
    tick();
    let mut evaluations = r1.number_of_evaluations;
    let nuisance = stage1.theta.as_slice().to_vec();
    // then the physical parameters in stages (from far-off values of the others, the
    // optimizer can slide into μ → 0 or a negative F_c when all start at once)
    let mut base2 = base;
    let mut nuisance2 = nuisance;
    let mut problem = stage1;
    let mut report = r1;
    for stage_free in stage_sets(&free) {
        let mut theta0: Vec<f64> = stage_free.iter().map(|&j| to_fit(j, base2[j])).collect();
        theta0.extend(&nuisance2);
        let next = Problem {
            theta: DVector::from_vec(theta0),
            physical_free: true,
            free: stage_free,
            base: base2,
            nuisance: nuisance2.clone(),
            ..problem
        };
        let (done, r) = LevenbergMarquardt::new().minimize(next);
        tick();
        evaluations += r.number_of_evaluations;
        if r.termination.was_usage_issue() {
            return Err(Error::Failed(format!(
                "identify: the optimizer stopped: {}",
                termination_words(&r.termination)
            )));
        }
        let (p, nu) = done.split(&done.theta);
        base2 = p;
        nuisance2 = nu;
        problem = done;
        report = r;
    }
    // the second pass: longer windows from the first pass's values and trajectory
    let mut window = opts.window;
    let mut refine_warning = None;
    if opts.refine_window > opts.window {
        let long = make_windows(logs, opts.refine_window, Arg::RefineWindow)?;
        if long.len() < problem.windows.len() {
            let nu_long = problem.states_at(&problem.theta, &long);
            let mut theta0: Vec<f64> = free.iter().map(|&j| to_fit(j, base2[j])).collect();
            theta0.extend(&nu_long);
            let second = Problem {
                logs: problem.logs,
                windows: long,
                base: base2,
                free: free.clone(),
                nuisance_free: true,
                theta: DVector::from_vec(theta0),
                nuisance: nu_long,
                physical_free: true,
                m,
                template: problem.template,
                mass: problem.mass,
            };
            let (done, r) = LevenbergMarquardt::new().minimize(second);
            evaluations += r.number_of_evaluations;
            let rms = |p: &Problem<'_>| p.all_residuals(&p.theta).norm() / (m as f64).sqrt();
            let (first, refined) = (rms(&problem), rms(&done));
            if r.termination.was_usage_issue() || !refined.is_finite() {
                refine_warning = Some(format!(
                    "the second pass over {} s windows stopped ({}): the {} s windows' fit is kept",
                    crate::fmt::compact(opts.refine_window),
                    termination_words(&r.termination),
                    crate::fmt::compact(opts.window)
                ));
            } else if refined > (1.0 + REFINE_MARGIN) * first {
                refine_warning = Some(format!(
                    "the second pass over {} s windows fits worse than the first (residual RMS {} m against {} m, more than {} % above): the {} s windows' fit is kept (the model drifts off the data over long windows: a model that misses something; a shorter second-pass window, or no second pass, keeps it closer)",
                    crate::fmt::compact(opts.refine_window),
                    crate::fmt::compact(refined / RESIDUAL_SCALE),
                    crate::fmt::compact(first / RESIDUAL_SCALE),
                    crate::fmt::compact(100.0 * REFINE_MARGIN),
                    crate::fmt::compact(opts.window)
                ));
            } else {
                window = opts.refine_window;
                problem = done;
                report = r;
            }
        }
    }
    tick();
    let windows = problem.windows.clone();
    let theta = problem.theta.clone();
    let res = problem.all_residuals(&theta);
    if !res.iter().all(|v| v.is_finite()) {
        return Err(Error::Failed(
            "identify: the fitted model diverges on the logs".into(),
        ));
    }
    let (p, _) = problem.split(&theta);
    let n = theta.len();
    let ssr = res.norm_squared();
    let sigma2 = ssr / (m - n) as f64;
    let j = problem.jacobian_at(&theta);
    let Uncertainty { se_fit, se, corr } = uncertainty(&j, sigma2, &free, &p)?;
    let (transient, excursion_to_noise) = transient_of(logs);
    let values: Vec<f64> = free.iter().map(|&q| p[q]).collect();
    let initial: Vec<f64> = free.iter().map(|&q| base[q]).collect();
    let reasons = judge(&Evidence {
        jacobian: &j,
        windows: &windows,
        values: &values,
        initial: &initial,
        std_errors: &se,
        correlation: &corr,
        names: free.iter().map(|&q| PARAMETERS[q].0).collect(),
        transient,
    });
    let mut parameters = Vec::new();
    let mut warnings: Vec<String> = refine_warning.into_iter().collect();
    let mut undetermined = Vec::new();
    if !transient {
        warnings.push(format!(
            "the logs carry no transient: the position's excursion (99.5th - 0.5th percentile) is at most {} times its noise floor (a transient needs more than {}): a steady state alone does not determine the plant, so no fitted parameter counts as determined; log a step",
            excursion_to_noise.map_or("0".into(), crate::fmt::compact),
            crate::fmt::compact(TRANSIENT_RATIO)
        ));
    }
    for (j, &(name, unit, _)) in PARAMETERS.iter().enumerate() {
        let Some(c) = free.iter().position(|&q| q == j) else {
            parameters.push(Estimate {
                name,
                unit,
                initial: base[j],
                value: base[j],
                fixed: true,
                std_error: None,
                ci99: None,
                determined: false,
                note: Some("held at the scenario's value".into()),
            });
            continue;
        };
        let v = p[j];
        let e = se[c];
        let why = &reasons[c];
        let determined = why.is_empty();
        let note = (!determined).then(|| why.join("; "));
        if let Some(n) = &note {
            undetermined.push(name);
            warnings.push(format!(
                "{name} = {} ± {} {unit} is not determined by the data: {n}",
                crate::fmt::compact(v),
                crate::fmt::compact(e)
            ));
        }
        parameters.push(Estimate {
            name,
            unit,
            initial: base[j],
            value: v,
            fixed: false,
            std_error: e.is_finite().then_some(e),
            // the lag's interval in ln μ, where the fit is (always positive)
            ci99: e.is_finite().then_some(if j == Lag.index() {
                [v * (-Z99 * se_fit[c]).exp(), v * (Z99 * se_fit[c]).exp()]
            } else {
                [v - Z99 * e, v + Z99 * e]
            }),
            determined,
            note,
        });
    }
    let (mut sq, mut cnt) = (0.0, 0usize);
    for l in logs {
        for w in l.x.windows(3) {
            let d = w[2] - 2.0 * w[1] + w[0];
            sq += d * d;
            cnt += 1;
        }
    }
    let noise_floor = (sq / cnt.max(1) as f64 / 6.0).sqrt();
    let residual_rms = (ssr / m as f64).sqrt() / RESIDUAL_SCALE;
    if residual_rms > (1.0 + NOISE_FLOOR_MARGIN) * noise_floor {
        warnings.push(format!(
            "the residual RMS {} m exceeds the logs' noise floor {} m by {:.0} %: the fit leaves more than sensor noise (a model that misses something, or a local minimum: hold a parameter at a known value, or start from a scenario closer to the rig)",
            crate::fmt::compact(residual_rms),
            crate::fmt::compact(noise_floor),
            100.0 * (residual_rms / noise_floor - 1.0)
        ));
    }
    let log_warnings: Vec<crate::rig::Warning> = logs
        .iter()
        .flat_map(|l| crate::rig::check_log(l, s, false))
        .collect();
    warnings.extend(log_warnings.iter().map(|w| w.to_string()));
    let mut scenario = params_to_scenario(s, opts.mass, &p, s.sensor.rate);
    scenario.name = format!("{}-identified", s.name);
    let mut fits = Vec::new();
    for (li, l) in logs.iter().enumerate() {
        let mut fitted = vec![0.0; l.len()];
        let mut r = Vec::with_capacity(l.len());
        for w in windows.iter().filter(|w| w.log == li) {
            for k in w.k0..w.k1 {
                let e = res[w.offset + k - w.k0] / RESIDUAL_SCALE;
                fitted[k] = l.x[k] - e;
                r.push(e);
            }
        }
        let rms = (r.iter().map(|e| e * e).sum::<f64>() / r.len().max(1) as f64).sqrt();
        fits.push(Fit {
            log: l.origin.clone(),
            rate: l.rate,
            measured: l.x.clone(),
            fitted,
            residual_rms: rms,
            spectrum: welch(&r, l.rate, 1024),
        });
    }
    let mut id = Identification {
        mass: opts.mass,
        parameters,
        scenario,
        residual_rms,
        noise_floor,
        samples: m,
        windows: windows.len(),
        window,
        fitted_values: n,
        evaluations,
        termination: termination_words(&report.termination),
        feedforward: None,
        correlation: corr,
        correlation_names: free.iter().map(|&j| PARAMETERS[j].0).collect(),
        warnings,
        undetermined,
        transient,
        excursion_to_noise,
        log_warnings,
        cogging_period: s.disturbance.cogging_period,
        cogging_period_search: Vec::new(),
        delay: s.sensor.delay,
        delay_search: Vec::new(),
        fits,
    };
    id.feedforward = Feedforward::of(&id);
    Ok(id)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every reason the optimizer can give reads as words (identify's terminal report,
    /// identified.json and report.html print it), none as Rust's Debug text.
    #[test]
    fn every_stop_of_the_optimizer_is_said_in_words() {
        use TerminationReason as T;
        let all = [
            T::Converged {
                ftol: true,
                xtol: false,
            },
            T::Converged {
                ftol: false,
                xtol: true,
            },
            T::Converged {
                ftol: true,
                xtol: true,
            },
            T::Orthogonal,
            T::ResidualsZero,
            T::LostPatience,
            T::NoParameters,
            T::NoResiduals,
            T::User("residuals"),
            T::Numerical("jacobian"),
            T::NoImprovementPossible("ftol"),
            T::WrongDimensions("jacobian"),
        ];
        let mut seen = std::collections::BTreeSet::new();
        for t in &all {
            let w = termination_words(t);
            let debug = format!("{t:?}");
            assert!(!w.contains('{') && !w.contains(&debug), "{debug}: {w}");
            assert!(
                w.starts_with("converged: ") || w.starts_with("stopped: "),
                "{w}"
            );
            assert_eq!(w.starts_with("converged"), t.was_successful(), "{w}");
            seen.insert(w);
        }
        assert_eq!(seen.len(), all.len(), "two stops read alike");
    }
}
