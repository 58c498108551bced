//! Numbers in messages and tables, and the one rule for text that reaches a terminal.

use std::borrow::Cow;
use std::fmt::Write;

pub use smcbench_sim::scenario::compact;
/// The one rule of what text for a terminal never shows raw (controls, bidi formatting).
pub use smcbench_sim::scenario::is_hidden;
/// User text in a one-line message: every control character escaped (see [`terminal`]).
pub use smcbench_sim::scenario::Esc;

/// `text` as it may reach a terminal: every control character (C0, DEL, C1) other than
/// newline and tab, and every bidirectional formatting character ([`is_hidden`]), is written
/// as its Rust escape, as [`Esc`] writes it in one-line messages (`\r`, `\u{1b}`, `\u{7}`,
/// `\u{9b}`, `\u{202e}`), so a name `x\u{1b}[31mRED\u{7}` cannot colour, move or ring the
/// terminal, and a right-to-left override cannot make a name read as another; everything else
/// as is (borrowed when nothing is escaped). The CLI writes all of its stdout and stderr
/// through it.
pub fn terminal(text: &str) -> Cow<'_, str> {
    let escaped = |c: char| is_hidden(c) && c != '\n' && c != '\t';
    if !text.chars().any(escaped) {
        return Cow::Borrowed(text);
    }
    let mut out = String::with_capacity(text.len() + 16);
    for c in text.chars() {
        if escaped(c) {
            let _ = write!(out, "{}", c.escape_default());
        } else {
            out.push(c);
        }
    }
    Cow::Owned(out)
}

/// JSON text with every raw DEL, C1 control and bidirectional formatting character (which
/// JSON allows unescaped inside strings, and serde_json writes as is) written as a `\uXXXX`
/// escape: the same value, and nothing left for [`terminal`] to escape (C0 controls are
/// escaped by serde_json already).
pub fn json_ascii_controls(json: &str) -> Cow<'_, str> {
    let raw = |c: char| c >= '\u{7f}' && is_hidden(c);
    if !json.chars().any(raw) {
        return Cow::Borrowed(json);
    }
    let mut out = String::with_capacity(json.len() + 16);
    for c in json.chars() {
        if raw(c) {
            let _ = write!(out, "\\u{:04x}", c as u32);
        } else {
            out.push(c);
        }
    }
    Cow::Owned(out)
}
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
    fn terminal_text_carries_no_control_but_newline_and_tab() {
        for c in (0u32..=0x10ffff).filter_map(char::from_u32) {
            let text = format!("a{c}b\n\tc");
            let t = terminal(&text);
            let kept = !is_hidden(c) || c == '\n' || c == '\t';
            assert_eq!(t == text, kept, "{c:?}");
            assert!(
                t.chars().all(|c| !is_hidden(c) || c == '\n' || c == '\t'),
                "{c:?}: {t:?}"
            );
        }
        assert_eq!(terminal("x\u{1b}[31mRED\u{7}"), "x\\u{1b}[31mRED\\u{7}");
        assert_eq!(terminal("x\u{1b}"), Esc("x\u{1b}").to_string());
        // a right-to-left override would show "abc\u{202e}fdp.exe" as "abcexe.pdf"
        assert_eq!(terminal("abc\u{202e}fdp.exe"), "abc\\u{202e}fdp.exe");
        let bidi = (0u32..=0x10ffff)
            .filter_map(char::from_u32)
            .filter(|&c| is_hidden(c) && !c.is_control())
            .count();
        assert_eq!(
            bidi, 12,
            "the bidi formatting characters: 3 marks, 5 embeddings and overrides, 4 isolates"
        );
    }

    #[test]
    fn json_controls_are_escaped_and_read_back_to_the_same_value() {
        let v =
            serde_json::json!({"name": "x\u{1b}\u{7f}\u{85}\u{9f}\u{a0}\u{202e}\u{2066}\u{200f}y"});
        let raw = serde_json::to_string(&v).unwrap();
        let safe = json_ascii_controls(&raw);
        assert_eq!(terminal(&safe), safe);
        assert_eq!(serde_json::from_str::<serde_json::Value>(&safe).unwrap(), v);
    }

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
