//! Numbers in messages and tables.

pub use smcbench_sim::scenario::compact;
use smcbench_sim::{MetricDef, RunSummary, Undefined};

/// A number for tables: four significant digits, exponent form outside [1e-3, 1e5).
pub fn num(v: f64) -> String {
    if !v.is_finite() {
        return format!("{v}");
    }
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if (1e-3..1e5).contains(&a) {
        let digits = (3 - a.log10().floor() as i32).max(0) as usize;
        format!("{v:.digits$}")
    } else {
        format!("{v:.3e}")
    }
}

/// An optional number, "—" for `None` (undefined, reason unknown here: where the reason is
/// known, [`value`] names it; "never" was wrong for every reason but one).
pub fn opt(v: Option<f64>) -> String {
    v.map(num).unwrap_or_else(|| "—".into())
}

/// A number, or the text of the reason it is undefined ("not settled", "— (diverged)",
/// "no steady window", …).
pub fn value(v: Result<f64, Undefined>) -> String {
    match v {
        Ok(x) => num(x),
        Err(u) => u.text().into(),
    }
}

/// The metric `m` of the run `r` as tables show it: an integer for a count, else [`value`]
/// (the reason text where the metric's existence rule says it is undefined).
pub fn metric(m: &MetricDef, r: &RunSummary) -> String {
    match m.value(r) {
        Ok(x) if m.count => format!("{x}"),
        v => value(v),
    }
}

/// A finding's value `k` as tables show it: the number, or why it is undefined.
pub fn finding_value(f: &crate::findings::Finding, k: &str) -> String {
    match (f.values.get(k).copied().flatten(), f.undefined.get(k)) {
        (Some(x), _) => num(x),
        (None, Some(u)) => u.text().into(),
        (None, None) => opt(None),
    }
}

/// A finding's verdict over seeds for the robustness tables: the share of seeds for which
/// it holds, "not evaluated" when no seed could evaluate it, and the not-evaluated share
/// beside when some could not.
pub fn finding_share(f: &crate::findings::Finding) -> String {
    if f.not_evaluated_share >= 1.0 {
        "not evaluated".into()
    } else if f.not_evaluated_share > 0.0 {
        format!(
            "{:.0} % ({:.0} % n/e)",
            100.0 * f.share,
            100.0 * f.not_evaluated_share
        )
    } else {
        format!("{:.0} %", 100.0 * f.share)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn compact_numbers_stay_short() {
        assert_eq!(compact(1e300), "1e300");
        assert_eq!(compact(0.85), "0.85");
        assert_eq!(compact(-0.5), "-0.5");
        assert_eq!(compact(5e-324), "5e-324");
        assert_eq!(compact(1.0 / 3.0), "0.3333");
        assert_eq!(compact(f64::NAN), "NaN");
    }
}
