//! The one reader of `results.csv` rows: every field is parsed into a typed [`Row`] and
//! checked as a value against the manifest and the cell's scenario, so that a row the tool
//! writes reads back and a row it cannot write is refused naming its line and column.
//!
//! What the writer ([`SweepDef::run_items`]) can produce, and so what a row must be:
//! - `cell`, `seed`: canonical integers of the grid (and of the shard: the store checks that);
//!   the parameters: exactly the cell's values as text.
//! - a cell whose scenario is refused: an error, no controller, `admissible = false`, no
//!   metrics. A cell that runs: its controller (the custom one, or the cell's
//!   `controller.kind`), `admissible` as eq. (14)–(16) (ES-SOSMC) or β > D/(K·U) (SOSMC) give
//!   for its parameters (always true otherwise), and an error only when its controller
//!   cannot be built (a custom controller, or a built-in one its engine refuses).
//! - metrics: empty (undefined) or a number in the shortest round-trip form of an `f64`,
//!   finite, within its range ([`rule`]): energies, amplitudes, RMS and maxima ≥ 0, the
//!   on-fraction in \[0, 1\], counts whole and at most the run's samples, settling time and
//!   divergence time in \[0, T\]. A completed run (no error, no `diverged_at`) has every
//!   metric its summary always defines (energy, counts, …); a diverged run has none of the
//!   metrics of its settled motion (settling time, steady state, final error, chattering).

use std::collections::HashMap;

use smcbench_sim::{ControllerKind, Exists, ValidScenario, METRICS};

use super::grid::{Row, SweepDef};
use crate::contender::Contender;

/// The upper end of a metric's range.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Upper {
    /// Unbounded above (still finite).
    Any,
    /// 1 (a share).
    One,
    /// The run's duration T \[s\].
    Duration,
    /// The run's number of samples N (a count of samples or of changes between them).
    Samples,
}

/// What a metric's value can be, derived from how the run computes it. When it exists is
/// the registry's rule ([`smcbench_sim::Exists`] in [`METRICS`]), read from there.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Rule {
    /// The metric's name.
    pub name: &'static str,
    /// Whether its values are ≥ 0 (otherwise any finite number).
    pub non_negative: bool,
    /// The upper end.
    pub upper: Upper,
}

const fn r(name: &'static str, non_negative: bool, upper: Upper) -> Rule {
    Rule {
        name,
        non_negative,
        upper,
    }
}

/// The range of every metric of the registry (a test checks that each has one).
#[rustfmt::skip]
const RULES: [Rule; 16] = [
    r("energy", true, Upper::Any),
    r("energy_total", true, Upper::Any),
    r("on_fraction", true, Upper::One),
    r("commutations", true, Upper::Samples),
    r("settling_time", true, Upper::Duration),
    r("ss_rms", true, Upper::Any),
    r("ss_max", true, Upper::Any),
    r("ss_rms_measured", true, Upper::Any),
    r("ss_max_measured", true, Upper::Any),
    r("final_error", false, Upper::Any),
    r("chatter_freq", true, Upper::Any),
    r("chatter_amp", true, Upper::Any),
    r("disturbance_bound", true, Upper::Any),
    r("sigma_m_updates", true, Upper::Samples),
    r("invalid_samples", true, Upper::Samples),
    r("diverged_at", true, Upper::Duration),
];

/// The rule for a metric not listed (a finite number): a metric added to the registry is
/// never read unchecked.
const FALLBACK: Rule = r("", false, Upper::Any);

/// The range of metric `name`.
pub(crate) fn rule(name: &str) -> &'static Rule {
    RULES.iter().find(|r| r.name == name).unwrap_or(&FALLBACK)
}

/// Whether a metric with rule `e` is defined on every completed run (not diverged, no
/// error) of a cell with facts `f`: its summary always gives it.
pub(crate) fn always(e: Exists, f: &CellFacts) -> bool {
    match e {
        Exists::Always => true,
        Exists::IfPlantBound => f.plant_bound,
        _ => false,
    }
}

/// Whether a metric with rule `e` describes the settled motion: a diverged run has none.
pub(crate) fn settled_motion(e: Exists) -> bool {
    matches!(
        e,
        Exists::IfSettled | Exists::IfSteadyWindow | Exists::IfNotDiverged | Exists::IfSpectralPeak
    )
}

/// Whether a metric with rule `e` is defined by the part of a diverged run before it
/// diverged, and so averaged over diverged runs too (only `diverged_at`: the other means
/// are over completed runs).
pub(crate) fn of_diverged(e: Exists) -> bool {
    e == Exists::IfDiverged
}

/// The position of `diverged_at` in the registry, when it is a metric.
fn diverged_index() -> Option<usize> {
    METRICS.iter().position(|k| k.name == "diverged_at")
}

/// Whether `row` is of a diverged run (it has a `diverged_at`).
pub(crate) fn is_diverged(row: &Row) -> bool {
    diverged_in(&row.metrics)
}

/// Whether a run's `metrics` (registry order) are of a diverged run (a `diverged_at`).
pub(crate) fn diverged_in(metrics: &[Option<f64>]) -> bool {
    diverged_index().is_some_and(|i| metrics.get(i).copied().flatten().is_some())
}

/// What a cell's rows must say, computed from the cell's parameters.
#[derive(Clone, Debug)]
pub(crate) struct CellFacts {
    /// The cell's scenario is refused: its rows are errors.
    pub invalid: bool,
    /// The controller its rows name (empty when `invalid`).
    pub controller: String,
    /// Its (β₁, β₂) or β is admissible.
    pub admissible: bool,
    /// A row may carry an error although the scenario is valid (its controller cannot be
    /// built: always possible for a custom controller).
    pub may_fail: bool,
    /// T \[s\].
    pub duration: f64,
    /// N.
    pub samples: u64,
    /// The plant states a bound of its own disturbance, so `disturbance_bound` is required:
    /// every built-in plant does; a user plant may or may not.
    pub plant_bound: bool,
}

/// Whether the parameters of `s` are admissible for `kind` (eq. (14)–(16) with D/(K·U) for
/// ES-SOSMC, β > D/(K·U) for SOSMC; always for the other kinds and a custom controller).
/// `gain`: a user plant's nominal gain K, which replaces the scenario plant's in D/(K·U).
pub(crate) fn admissible_for(
    kind: Option<ControllerKind>,
    s: &ValidScenario,
    gain: Option<f64>,
) -> bool {
    let ratio = match gain {
        Some(k) => s.disturbance.bound / (k * s.controller.amplitude),
        None => s.ratio(),
    };
    match kind {
        Some(ControllerKind::EsSosmc) => {
            smcbench_core::admissible(s.controller.beta1, s.controller.beta2, ratio).is_ok()
        }
        Some(ControllerKind::Sosmc) => s.controller.beta > ratio,
        _ => true,
    }
}

impl CellFacts {
    /// The facts of a valid cell scenario `s` run by `name` (`kind`: its built-in kind, `None`
    /// for a custom controller), and whether its controller failed to build. `gain`: a
    /// user plant's nominal gain, `None` on the cell's own plant (a user plant may state no
    /// bound of its own disturbance: its rows may leave `disturbance_bound` empty).
    pub(crate) fn valid(
        s: &ValidScenario,
        name: &str,
        kind: Option<ControllerKind>,
        may_fail: bool,
        gain: Option<f64>,
    ) -> Self {
        Self {
            invalid: false,
            controller: name.to_string(),
            admissible: admissible_for(kind, s, gain),
            may_fail,
            duration: s.duration,
            samples: s.samples(),
            plant_bound: gain.is_none(),
        }
    }

    /// The facts of a cell whose scenario is refused.
    pub(crate) fn refused() -> Self {
        Self {
            invalid: true,
            controller: String::new(),
            admissible: false,
            may_fail: true,
            duration: 0.0,
            samples: 0,
            plant_bound: false,
        }
    }

    /// The facts of `cell` of `def`, run by the custom controller `custom` or by each cell's
    /// `controller.kind`, on the user plant of nominal gain `plant_gain` or the cell's own
    /// (a loop on a user plant may fail to build where the scenario's builds).
    pub(crate) fn of(
        def: &SweepDef,
        cell: u64,
        custom: Option<&str>,
        plant_gain: Option<f64>,
    ) -> Self {
        match def.cell_scenario(cell) {
            Err(_) => Self::refused(),
            Ok(s) => match custom {
                Some(name) => Self::valid(&s, name, None, true, plant_gain),
                None => {
                    let kind = s.controller.kind;
                    let fails =
                        plant_gain.is_some() || Contender::Builtin(kind).engine(&s).is_err();
                    Self::valid(&s, kind.name(), Some(kind), fails, plant_gain)
                }
            },
        }
    }
}

/// A bounded cache of [`CellFacts`] (rows arrive grouped by cell, so it mostly hits; it is
/// emptied when full so that memory stays bounded on any grid).
#[derive(Default)]
pub(crate) struct FactsCache(HashMap<u64, CellFacts>);

impl FactsCache {
    const MAX: usize = 4096;

    pub(crate) fn get(
        &mut self,
        def: &SweepDef,
        cell: u64,
        custom: Option<&str>,
        plant_gain: Option<f64>,
    ) -> &CellFacts {
        if self.0.len() >= Self::MAX && !self.0.contains_key(&cell) {
            self.0.clear();
        }
        self.0
            .entry(cell)
            .or_insert_with(|| CellFacts::of(def, cell, custom, plant_gain))
    }
}

/// What is wrong with a row: the column (its name) when one field is at fault, and why.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Bad {
    /// The column at fault.
    pub column: Option<String>,
    /// What is wrong.
    pub what: String,
}

fn bad(column: &str, what: String) -> Bad {
    Bad {
        column: Some(column.to_string()),
        what,
    }
}

/// Whether `v` is a number exactly as [`Row::fields`] writes one (the shortest round-trip
/// form of an `f64`).
fn parse_number(v: &str) -> Option<f64> {
    v.parse::<f64>().ok().filter(|x| writes_as(*x, v))
}

/// `format!("{x}") == v`, without allocating: the text is compared as it is written.
fn writes_as(x: f64, v: &str) -> bool {
    struct Compare<'a>(&'a [u8]);
    impl std::fmt::Write for Compare<'_> {
        fn write_str(&mut self, s: &str) -> std::fmt::Result {
            match self.0.strip_prefix(s.as_bytes()) {
                Some(rest) => {
                    self.0 = rest;
                    Ok(())
                }
                None => Err(std::fmt::Error),
            }
        }
    }
    let mut rest = Compare(v.as_bytes());
    std::fmt::write(&mut rest, format_args!("{x}")).is_ok() && rest.0.is_empty()
}

/// `v` as a non-negative integer in its canonical form (no sign, no leading zero).
fn canonical_u64(v: &str) -> Option<u64> {
    v.parse::<u64>().ok().filter(|n| n.to_string() == v)
}

/// Parses one record (fields by name through `field`) into a [`Row`] of `def`: the syntax
/// of every field, the cell, seed and parameter values of the grid.
pub(crate) fn parse_row<'r>(
    def: &SweepDef,
    cells: u64,
    field: impl Fn(&str) -> &'r str,
) -> Result<Row, Bad> {
    let cell_text = field("cell");
    let cell = canonical_u64(cell_text)
        .ok_or_else(|| bad("cell", format!("cell `{cell_text}` is not a cell number")))?;
    if cell >= cells {
        return Err(bad(
            "cell",
            format!(
                "cell {cell} is out of range: allowed 0 ..= {}",
                cells.saturating_sub(1)
            ),
        ));
    }
    let seed_text = field("seed");
    let seed = canonical_u64(seed_text)
        .ok_or_else(|| bad("seed", format!("seed `{seed_text}` is not a seed")))?;
    if seed.wrapping_sub(def.base_seed) >= def.seeds {
        return Err(bad(
            "seed",
            format!(
                "seed {seed} is not one of this sweep's ({} ..= {})",
                def.base_seed,
                def.base_seed.wrapping_add(def.seeds - 1)
            ),
        ));
    }
    let idx = def.indices(cell);
    let mut values = Vec::with_capacity(def.params.len());
    for (p, &i) in def.params.iter().zip(&idx) {
        let want = p.text(i);
        let got = field(&p.key);
        if got != want {
            return Err(bad(
                &p.key,
                format!("{} = `{got}` is not cell {cell}'s value {want}", p.key),
            ));
        }
        values.push(want);
    }
    let admissible = match field("admissible") {
        "true" => true,
        "false" => false,
        other => {
            return Err(bad(
                "admissible",
                format!("admissible `{other}` is not true or false"),
            ))
        }
    };
    let mut metrics = Vec::with_capacity(METRICS.len());
    for k in &METRICS {
        let v = field(k.name);
        if v.is_empty() {
            metrics.push(None);
            continue;
        }
        let x = parse_number(v).ok_or_else(|| {
            bad(
                k.name,
                format!("{} = `{v}` is not a number as smcbench writes it", k.name),
            )
        })?;
        metrics.push(Some(x));
    }
    Ok(Row {
        cell,
        seed,
        values,
        controller: field("controller").to_string(),
        admissible,
        error: field("error").to_string(),
        metrics,
    })
}

/// Checks a row's values against what its cell gives (`facts`): controller, admissibility,
/// error, and every metric against its [`rule`].
pub(crate) fn check_row(facts: &CellFacts, row: &Row) -> Result<(), Bad> {
    let cell = row.cell;
    if facts.invalid {
        if row.error.is_empty() {
            return Err(bad(
                "error",
                format!(
                    "cell {cell}'s scenario is refused, so its rows are errors; this one has none"
                ),
            ));
        }
        if !row.controller.is_empty() {
            return Err(bad(
                "controller",
                format!(
                    "controller `{}` on cell {cell}, whose scenario is refused (its rows name none)",
                    row.controller
                ),
            ));
        }
    } else {
        // a run that failed before its controller was built names none
        let unnamed_failure = row.controller.is_empty() && !row.error.is_empty();
        if row.controller != facts.controller && !unnamed_failure {
            return Err(bad(
                "controller",
                format!(
                    "controller `{}` is not cell {cell}'s controller {}",
                    row.controller, facts.controller
                ),
            ));
        }
        if !row.error.is_empty() && !facts.may_fail {
            return Err(bad(
                "error",
                format!(
                    "error `{}` on cell {cell}, whose scenario and controller are valid (its runs cannot fail)",
                    row.error
                ),
            ));
        }
    }
    if row.admissible != facts.admissible {
        return Err(bad(
            "admissible",
            format!(
                "admissible = {} but cell {cell}'s parameters give {}",
                row.admissible, facts.admissible
            ),
        ));
    }
    let has_error = !row.error.is_empty();
    let diverged = is_diverged(row);
    for (k, v) in METRICS.iter().zip(&row.metrics) {
        let rule = rule(k.name);
        let Some(x) = *v else {
            if always(k.exists, facts) && !has_error && !diverged {
                return Err(bad(
                    k.name,
                    format!(
                        "{} is empty on a completed run (every run that did not fail or diverge has one)",
                        k.name
                    ),
                ));
            }
            continue;
        };
        if has_error {
            return Err(bad(
                k.name,
                format!(
                    "{} = {x} on a row with an error (a failed run has no metrics)",
                    k.name
                ),
            ));
        }
        if !x.is_finite() {
            return Err(bad(
                k.name,
                format!("{} = {x} is not a finite number", k.name),
            ));
        }
        let (upper, upper_text) = match rule.upper {
            Upper::Any => (f64::INFINITY, String::new()),
            Upper::One => (1.0, "1".to_string()),
            Upper::Duration => (facts.duration, format!("T = {}", facts.duration)),
            Upper::Samples => (
                facts.samples as f64,
                format!("N = {} samples", facts.samples),
            ),
        };
        let lower = if rule.non_negative {
            0.0
        } else {
            f64::NEG_INFINITY
        };
        if x < lower || x > upper {
            let allowed = match (rule.non_negative, rule.upper) {
                (true, Upper::Any) => "allowed >= 0".to_string(),
                (true, _) => format!("allowed 0 ..= {upper_text}"),
                (false, Upper::Any) => "allowed a finite number".to_string(),
                (false, _) => format!("allowed at most {upper_text}"),
            };
            return Err(bad(
                k.name,
                format!("{} = {x} is out of range: {allowed}", k.name),
            ));
        }
        if k.count && x.fract() != 0.0 {
            return Err(bad(
                k.name,
                format!("{} = `{x}` is not a whole number", k.name),
            ));
        }
        if diverged && settled_motion(k.exists) {
            return Err(bad(
                k.name,
                format!(
                    "{} = {x} on a diverged run (diverged_at is set): a diverged run has none",
                    k.name
                ),
            ));
        }
    }
    // the chattering peak gives both numbers or neither
    let at = |name: &str| METRICS.iter().position(|k| k.name == name);
    if let (Some(f), Some(a)) = (at("chatter_freq"), at("chatter_amp")) {
        if row.metrics[f].is_some() != row.metrics[a].is_some() {
            let (given, empty) = if row.metrics[f].is_some() {
                ("chatter_freq", "chatter_amp")
            } else {
                ("chatter_amp", "chatter_freq")
            };
            return Err(bad(
                empty,
                format!("{empty} is empty but {given} is not (the chattering peak gives both)"),
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    #[test]
    fn a_number_reads_back_only_as_it_is_written() {
        // the definition: parsed, and written again as the same text
        let reference = |v: &str| v.parse::<f64>().ok().filter(|x| format!("{x}") == v);
        let same = |v: &str| {
            assert_eq!(
                parse_number(v).map(f64::to_bits),
                reference(v).map(f64::to_bits),
                "{v:?}"
            )
        };
        for k in 0..20_000_u64 {
            // a fixed spread of test inputs (the streams' SplitMix64 mix)
            let state = smcbench_sim::rng::mix(k);
            let x = match k % 4 {
                0 => f64::from_bits(state),
                1 => (state >> 11) as f64 / (1u64 << 40) as f64,
                2 => (state % 1000) as f64 * 0.001,
                _ => -((state % 7) as f64) * 1e-5,
            };
            let v = format!("{x}");
            same(&v);
            assert!(parse_number(&v).is_some() || x.is_nan(), "{v}");
            for other in [
                format!("{v}0"),
                format!("+{v}"),
                format!(" {v}"),
                format!("{x:e}"),
                v[..v.len() - 1].to_string(),
                format!("{}", x * (1.0 + f64::EPSILON)),
            ] {
                same(&other);
            }
        }
        for v in [
            "", "NaN", "inf", "-inf", "1.0", "01", "1e3", "0x1", ".5", "-0", "1_0",
        ] {
            same(v);
        }
        assert_eq!(parse_number("1.0"), None);
        assert_eq!(parse_number("0.30585"), Some(0.30585));
    }

    use super::*;

    #[test]
    fn every_metric_of_the_registry_has_its_own_rule() {
        for k in &METRICS {
            assert!(
                RULES.iter().any(|r| r.name == k.name),
                "metric {} has no rule in sweep/rows.rs: say what its values can be",
                k.name
            );
        }
        for r in &RULES {
            assert!(
                METRICS.iter().any(|k| k.name == r.name),
                "rule {} names no metric",
                r.name
            );
        }
    }
}
