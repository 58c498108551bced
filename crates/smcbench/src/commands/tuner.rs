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

/// A JSON string literal that is safe inside `<script>` (no `</`).
fn script_string(s: &str) -> Result<String> {
    let j = serde_json::to_string(s).map_err(|e| CliError::fail(e.to_string()))?;
    Ok(j.replace("</", "<\\/"))
}

/// The page for the scenario TOML `base`.
pub fn page(base: &str, name: &str) -> Result<String> {
    Ok(TEMPLATE
        .replace("__SCENARIO_NAME__", &smcbench_report::html::esc(name))
        .replace("\"__SCENARIO_TOML__\"", &script_string(base)?)
        .replace("__VERSION__", env!("CARGO_PKG_VERSION"))
        .replace("__WASM_BASE64__", &base64(WASM)))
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
