//! `smcbench tuner`: writes the interactive tuner, one self-contained HTML page with the
//! simulator compiled to WebAssembly inlined (base64), the scenario it starts from, and the
//! page's script and style. It works from `file://`, offline, with no server.

use smcbench_analysis::output::{claim_file, write_atomic};

use crate::cli::TunerArgs;
use crate::error::{CliError, Result};

/// The wasm module of crates/smcbench-wasm (rebuilt by crates/smcbench-wasm/build.sh).
const WASM: &[u8] = include_bytes!("../../assets/tuner.wasm");

/// The page: markup, style and script, with the placeholders below.
const TEMPLATE: &str = include_str!("../../assets/tuner.html");

/// Standard base64 (RFC 4648, with padding).
pub fn base64(bytes: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for c in bytes.chunks(3) {
        let n = (u32::from(c[0]) << 16)
            | (u32::from(*c.get(1).unwrap_or(&0)) << 8)
            | u32::from(*c.get(2).unwrap_or(&0));
        for (i, shift) in [18, 12, 6, 0].into_iter().enumerate() {
            if i <= c.len() {
                out.push(A[((n >> shift) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

/// A JSON string literal that is safe inside `<script>`: every `<` written `\u003c` (so no
/// `</script>`, `<!--` or `<script` can end or re-open the element: the HTML parser's
/// script states see no `<` at all), and U+2028, U+2029 as escapes (line terminators to
/// older JavaScript engines). The one function every string inlined into the page's script
/// goes through; the value JavaScript reads is exactly `s`.
pub fn script_string(s: &str) -> Result<String> {
    let j = serde_json::to_string(s).map_err(|e| CliError::fail(e.to_string()))?;
    Ok(j.replace('<', "\\u003c")
        .replace('\u{2028}', "\\u2028")
        .replace('\u{2029}', "\\u2029"))
}

/// `template` with each `(placeholder, value)` put in, in one pass: inserted text is never
/// searched again, so a scenario that contains `__VERSION__` or `__WASM_BASE64__` stays as
/// it is.
fn fill(template: &str, slots: &[(&str, &str)]) -> String {
    let mut out = String::with_capacity(template.len());
    let mut rest = template;
    loop {
        let next = slots
            .iter()
            .filter_map(|(k, v)| rest.find(k).map(|i| (i, *k, *v)))
            .min_by_key(|(i, k, _)| (*i, std::cmp::Reverse(k.len())));
        let Some((i, k, v)) = next else {
            out.push_str(rest);
            return out;
        };
        out.push_str(&rest[..i]);
        out.push_str(v);
        rest = &rest[i + k.len()..];
    }
}

/// The page for the scenario TOML `base`.
pub fn page(base: &str, name: &str) -> Result<String> {
    let name = smcbench_report::html::esc(name);
    let base = script_string(base)?;
    let wasm = base64(WASM);
    Ok(fill(
        TEMPLATE,
        &[
            ("__SCENARIO_NAME__", &name),
            ("\"__SCENARIO_TOML__\"", &base),
            ("__VERSION__", env!("CARGO_PKG_VERSION")),
            ("__WASM_BASE64__", &wasm),
        ],
    ))
}

/// Runs the command.
pub fn run(a: TunerArgs) -> Result<()> {
    claim_file(
        &a.out,
        &a.scenario
            .scenario
            .as_deref()
            .into_iter()
            .collect::<Vec<_>>(),
    )?;
    let plain = a.scenario.scenario.is_none()
        && a.scenario.overrides.is_empty()
        && a.scenario.seed.is_none();
    let scenario = super::load_scenario(&a.scenario)?;
    // the embedded default keeps its comments; any other scenario is written out in full
    let base = if plain {
        smcbench_sim::DEFAULT_SCENARIO.to_string()
    } else {
        scenario.to_toml()
    };
    if let Err(errors) = smcbench_wasm::state(&base, "") {
        let first = errors
            .into_iter()
            .next()
            .map(|e| e.message)
            .unwrap_or_default();
        return Err(CliError::bad(format!(
            "the tuner cannot run this scenario: {first}"
        )));
    }
    let html = page(&base, &scenario.name)?;
    write_atomic(&a.out, html.as_bytes())?;
    super::print_out(&format!(
        "wrote {} ({} KiB; open it in a browser, it works offline from file://)\n",
        a.out.display(),
        html.len() / 1024
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    const HOSTILE: [&str; 6] = [
        "<!--<script>",
        "</script><script>alert(1)</script>",
        "x\u{1b}[31mRED\u{7}",
        "]]>&\"'\\",
        "a\u{2028}b\u{2029}c",
        "__VERSION__ __WASM_BASE64__ \"__SCENARIO_TOML__\" __SCENARIO_NAME__",
    ];

    #[test]
    fn a_script_string_has_no_markup_and_reads_back_exactly() {
        for s in HOSTILE {
            let j = script_string(s).unwrap();
            assert!(!j.contains('<') && !j.contains('\u{2028}') && !j.contains('\u{2029}'));
            assert_eq!(serde_json::from_str::<String>(&j).unwrap(), s);
        }
    }

    #[test]
    fn the_page_inlines_a_hostile_scenario_once_and_opens_no_element() {
        let count = |hay: &str, needle: &str| hay.matches(needle).count();
        for s in HOSTILE {
            let base = format!("name = {}\n", toml::Value::from(s));
            let page = page(&base, s).unwrap();
            // the template's elements, no more: no `<script`, `<!--` or `</script` from the name
            for tag in ["<script", "</script", "<!--", "<title", "<b id="] {
                assert_eq!(count(&page, tag), count(TEMPLATE, tag), "{s:?}: {tag}");
            }
            // each placeholder filled once, inserted text not searched again
            assert_eq!(count(&page, &base64(WASM)), 1, "{s:?}");
            let start = page.find("const BASE = ").unwrap() + "const BASE = ".len();
            let line = &page[start..start + page[start..].find(";\n").unwrap()];
            assert_eq!(serde_json::from_str::<String>(line).unwrap(), base, "{s:?}");
        }
    }

    #[test]
    fn fill_puts_each_value_in_once() {
        assert_eq!(
            fill(
                "a __X__ b __Y__ __X__",
                &[("__X__", "__Y__"), ("__Y__", "1")]
            ),
            "a __Y__ b 1 __Y__"
        );
        assert_eq!(fill("none", &[("__X__", "1")]), "none");
    }

    #[test]
    fn base64_matches_rfc4648_vectors() {
        for (i, o) in [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg=="),
            ("fooba", "Zm9vYmE="),
            ("foobar", "Zm9vYmFy"),
        ] {
            assert_eq!(base64(i.as_bytes()), o);
        }
    }
}
