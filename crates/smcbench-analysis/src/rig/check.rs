//! Does a log fit the scenario it is read against? One check used by `replay` and
//! `identify`: the control levels judged against the scenario's U by robust shares (a single
//! glitch sample moves a share by 1/N, never the class), the position against the scale of
//! the reference step, and the total input against U + |u_gr|. Each misfit is a structured
//! [`Warning`]; the commands print them on stderr and list them in their reports.
//!
//! ## The levels
//! u_sm = u − u_gr (or the logged u_sm) per sample, U = `controller.amplitude`:
//! - *near 0*: |u_sm| < U/2 (the zero level of ES-SOSMC; the class rule counts these);
//! - *at ±U*: ||u_sm| − U| ≤ [`LEVEL_TOLERANCE`]·U;
//! - *elsewhere*: the rest (neither level).
//!
//! The on level is the median of |u_sm| over the samples with |u_sm| ≥ U/2. The levels fit
//! {±U} or {−U, 0, U} when at most [`OFF_LEVEL_SHARE`] of the samples are elsewhere with
//! the exact zero band |u_sm| ≤ [`LEVEL_TOLERANCE`]·U counted as the zero level, and the on
//! level lies within [`LEVEL_TOLERANCE`] of U (or there is no on level at all, which is its
//! own warning).

use serde::Serialize;
use smcbench_sim::Scenario;

use super::log::Log;

/// How far a level may lie from 0 or ±U, relative to U (5 %).
pub const LEVEL_TOLERANCE: f64 = 0.05;

/// The largest share of samples at neither level before the levels count as not fitting (1 %).
pub const OFF_LEVEL_SHARE: f64 = 0.01;

/// |u| above this multiple of U + |u_gr| is "far outside" the scenario's input range.
pub const INPUT_RANGE_FACTOR: f64 = 1.5;

/// The logged position's largest excursion from x0 must lie within this factor of the
/// reference step |x_r − x0| (above ×100 or below ÷100 it is warned about).
pub const POSITION_SCALE_FACTOR: f64 = 100.0;

/// What kind of misfit a [`Warning`] reports.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum WarningKind {
    /// The control levels fit neither {±U} nor {−U, 0, U}.
    Levels,
    /// The control never leaves the zero level (no on level).
    NoOnLevel,
    /// The position never comes near the scale of the reference step.
    PositionScale,
    /// |u| lies far outside U + |u_gr|.
    InputRange,
}

/// One misfit between a log and its scenario, with the numbers.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Warning {
    /// The log file.
    pub log: String,
    /// What kind.
    pub kind: WarningKind,
    /// One line naming the numbers and the likely cause.
    pub message: String,
}

impl std::fmt::Display for Warning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.log, self.message)
    }
}

/// The control levels of a log, judged against U.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Levels {
    /// The scenario's U \[V\].
    pub amplitude: f64,
    /// Share of samples with |u_sm| < U/2 (the class rule's zero level).
    pub zero_share: f64,
    /// Share of samples with |u_sm| ≤ 5 % of U (exactly at the zero level).
    pub at_zero_share: f64,
    /// Share of samples with ||u_sm| − U| ≤ 5 % of U.
    pub at_u_share: f64,
    /// Share of samples at neither level.
    pub elsewhere_share: f64,
    /// Median of |u_sm| over the samples with |u_sm| ≥ U/2 \[V\]; null without such samples.
    pub on_level: Option<f64>,
}

/// The median of `v` (sorted in place); `None` when empty.
fn median(v: &mut [f64]) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    Some(if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    })
}

/// The levels of u_sm per sample against U.
pub fn levels(u_sm: &[f64], amplitude: f64) -> Levels {
    let n = u_sm.len().max(1) as f64;
    let tol = LEVEL_TOLERANCE * amplitude;
    let (mut zero, mut at_zero, mut at_u) = (0usize, 0usize, 0usize);
    let mut on = Vec::new();
    for &u in u_sm {
        let a = u.abs();
        if a < 0.5 * amplitude {
            zero += 1;
        } else {
            on.push(a);
        }
        if a <= tol {
            at_zero += 1;
        } else if (a - amplitude).abs() <= tol {
            at_u += 1;
        }
    }
    let elsewhere = u_sm.len() - at_zero - at_u;
    Levels {
        amplitude,
        zero_share: zero as f64 / n,
        at_zero_share: at_zero as f64 / n,
        at_u_share: at_u as f64 / n,
        elsewhere_share: elsewhere as f64 / n,
        on_level: median(&mut on),
    }
}

/// Every misfit of `log` against scenario `s`. `levels_apply`: the controller is TSM or
/// ES-SOSMC (the two whose levels are {±U} and {−U, 0, U}); the other checks always apply.
pub fn check_log(log: &Log, s: &Scenario, levels_apply: bool) -> Vec<Warning> {
    let mut out = Vec::new();
    let warn = |kind, message: String| Warning {
        log: log.origin.clone(),
        kind,
        message,
    };
    let c = crate::fmt::compact;
    let amp = s.controller.amplitude;
    let u_gr = s.plant.gravity_compensation;
    let u_sm = log.u_sm(u_gr);
    let lv = levels(&u_sm, amp);
    if lv.on_level.is_none() {
        out.push(warn(
            WarningKind::NoOnLevel,
            format!(
                "the control never reaches U/2 = {} V (max |u_sm| = {} V): the log has no on level, so it counts as es-sosmc by the zero-level rule; is the control column ({}) the right one, at the right scale?",
                c(0.5 * amp),
                c(u_sm.iter().fold(0.0f64, |m, u| m.max(u.abs()))),
                log.format.control.1
            ),
        ));
    } else if levels_apply {
        let on = lv.on_level.unwrap_or(f64::NAN);
        let off_level = (on - amp).abs() > LEVEL_TOLERANCE * amp;
        if off_level || lv.elsewhere_share > OFF_LEVEL_SHARE {
            out.push(warn(
                WarningKind::Levels,
                format!(
                    "the control levels fit neither {{±U}} nor {{−U, 0, U}} with U = {} V: on level (median |u_sm|) {} V, {:.1} % of the samples at 0, {:.1} % at ±U, {:.1} % elsewhere (allowed {:.0} %, each level ± {:.0} % of U); check the control column ({}), its scale, u vs u_sm and the scenario's controller.amplitude and plant.gravity_compensation",
                    c(amp),
                    c(on),
                    100.0 * lv.at_zero_share,
                    100.0 * lv.at_u_share,
                    100.0 * lv.elsewhere_share,
                    100.0 * OFF_LEVEL_SHARE,
                    100.0 * LEVEL_TOLERANCE,
                    log.format.control.1
                ),
            ));
        }
    }
    let step = s.step_size();
    let excursion = log
        .x
        .iter()
        .fold(0.0f64, |m, x| m.max((x - s.plant.x0).abs()));
    if step > 0.0
        && !(excursion <= POSITION_SCALE_FACTOR * step && excursion >= step / POSITION_SCALE_FACTOR)
    {
        out.push(warn(
            WarningKind::PositionScale,
            format!(
                "the position never comes near the reference's scale: its largest distance from x0 = {} m is {} m, {}× the step |x_r − x0| = {} m (allowed 1/{} to {}×); check the position column ({}) and its scale (a factor of 1e-3 for mm)",
                c(s.plant.x0),
                c(excursion),
                c(excursion / step),
                c(step),
                POSITION_SCALE_FACTOR,
                POSITION_SCALE_FACTOR,
                log.format.x
            ),
        ));
    }
    let limit = INPUT_RANGE_FACTOR * (amp + u_gr.abs());
    let u = log.u(u_gr);
    let beyond: Vec<usize> = (0..u.len()).filter(|&k| u[k].abs() > limit).collect();
    if let Some(&first) = beyond.first() {
        let max = u.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        out.push(warn(
            WarningKind::InputRange,
            format!(
                "|u| is far outside U + |u_gr| = {} V: {} sample{} above {} V, max {} V, the first at t = {} s (sample {}); a glitch, swapped columns or a missing scale factor?",
                c(amp + u_gr.abs()),
                beyond.len(),
                if beyond.len() == 1 { "" } else { "s" },
                c(limit),
                c(max),
                c(first as f64 / log.rate),
                first
            ),
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn levels_of_the_two_controllers_and_a_glitch() {
        let tsm: Vec<f64> = (0..1000)
            .map(|k| if k % 3 == 0 { 0.8 } else { -0.8 })
            .collect();
        let l = levels(&tsm, 0.8);
        assert_eq!((l.zero_share, l.elsewhere_share), (0.0, 0.0));
        assert_eq!(l.on_level, Some(0.8));
        let mut glitch = tsm.clone();
        glitch[500] = 12.0 - 1.61;
        let g = levels(&glitch, 0.8);
        assert_eq!(g.zero_share, 0.0);
        assert_eq!(g.on_level, Some(0.8));
        assert_eq!(g.elsewhere_share, 0.001);
        let zeros = levels(&[0.0; 100], 0.8);
        assert_eq!((zeros.zero_share, zeros.on_level), (1.0, None));
    }
}
