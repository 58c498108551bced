//! `smcbench config`: print the default scenario, or a loaded and overridden one.

use crate::cli::ConfigArgs;
use crate::error::Result;

/// Prints the embedded default verbatim (with its comments), or the resolved scenario when a
/// file, overrides or a seed are given: the merged result, every key with its unit comment.
/// Either output loads back to the same scenario.
pub fn run(a: ConfigArgs) -> Result<()> {
    let s = &a.scenario;
    if s.scenario.is_none() && s.overrides.is_empty() && s.seed.is_none() {
        super::print_out(smcbench_sim::DEFAULT_SCENARIO)
    } else {
        // the printed scenario is for any controller: every built-in one must build from it
        let v = super::load_scenario(s)?;
        v.check_every_loop()?;
        super::print_out(&terminal_toml(&v.to_annotated_toml()))
    }
}

/// `toml` with every string that holds a DEL, a C1 control or a bidirectional formatting
/// character (which TOML allows raw, and toml writes raw, in literal strings too, where no
/// escape is read) rewritten as a basic string with `\uXXXX` escapes: the same document, and
/// nothing left for the terminal escaping of [`super::print_out`] to change (toml escapes the
/// C0 controls itself).
fn terminal_toml(toml: &str) -> String {
    use smcbench_analysis::fmt::is_hidden;
    let raw = |c: char| c >= '\u{7f}' && is_hidden(c);
    if !toml.chars().any(raw) {
        return toml.to_string();
    }
    let Ok(mut doc) = toml.parse::<toml_edit::DocumentMut>() else {
        return toml.to_string();
    };
    fn basic(s: &str) -> String {
        let mut out = String::from("\"");
        for c in s.chars() {
            match c {
                '"' => out.push_str("\\\""),
                '\\' => out.push_str("\\\\"),
                c if is_hidden(c) => out.push_str(&format!("\\u{:04X}", c as u32)),
                c => out.push(c),
            }
        }
        out.push('"');
        out
    }
    fn value(v: &mut toml_edit::Value) {
        match v {
            toml_edit::Value::String(s) if s.value().chars().any(is_hidden) => {
                if let Ok(mut new) = basic(s.value()).parse::<toml_edit::Value>() {
                    *new.decor_mut() = s.decor().clone();
                    *v = new;
                }
            }
            toml_edit::Value::Array(a) => a.iter_mut().for_each(value),
            toml_edit::Value::InlineTable(t) => t.iter_mut().for_each(|(_, v)| value(v)),
            _ => {}
        }
    }
    fn item(i: &mut toml_edit::Item) {
        match i {
            toml_edit::Item::Value(v) => value(v),
            toml_edit::Item::Table(t) => t.iter_mut().for_each(|(_, i)| item(i)),
            toml_edit::Item::ArrayOfTables(a) => a
                .iter_mut()
                .for_each(|t| t.iter_mut().for_each(|(_, i)| item(i))),
            toml_edit::Item::None => {}
        }
    }
    doc.as_table_mut().iter_mut().for_each(|(_, i)| item(i));
    doc.to_string()
}

#[cfg(test)]
mod tests {
    use super::terminal_toml;

    #[test]
    fn toml_strings_with_del_or_c1_read_back_exactly_and_carry_no_raw_control() {
        for name in [
            "a\u{85}b",
            "a\\b\u{85}",
            "a\"b\u{9b}",
            "a'b\u{7f}\"",
            "a\nb'\"\u{85}",
            "abc\u{202e}fdp.exe",
            "a'\u{2066}b\u{2069}\u{200f}",
        ] {
            let t: toml::Table = [("name".to_string(), toml::Value::from(name))]
                .into_iter()
                .collect();
            let text = format!("# a comment\n{}", toml::to_string(&t).unwrap());
            let safe = terminal_toml(&text);
            assert!(
                safe.chars()
                    .all(|c| !smcbench_analysis::fmt::is_hidden(c) || c == '\n'),
                "{name:?}: {safe}"
            );
            assert!(safe.starts_with("# a comment\n"));
            let back: toml::Table = safe.parse().unwrap();
            assert_eq!(back["name"].as_str(), Some(name), "{safe}");
        }
    }
}
