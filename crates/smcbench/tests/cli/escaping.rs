//! Issue 22, class 6: text reaches the terminal only escaped. A scenario named with every
//! C0 control, DEL, C1 controls, bidirectional formatting and markup breakers goes through `run`, `run --json`,
//! `compare`, `config` and an error: no byte of stdout or stderr is a control other than
//! newline and tab, and the machine-readable outputs (JSON, TOML) still read back to the
//! exact name.

use std::process::Output;

use crate::common::*;

/// Every C0 control, DEL, two C1 controls (NEL, CSI) and the markup breakers.
fn hostile_name() -> String {
    let mut s = String::from("x\u{1b}[31mRED\u{7}<!--<script>]]>&\"'");
    s.extend((0u32..0x20).filter_map(char::from_u32));
    s.extend(['\u{7f}', '\u{85}', '\u{9b}', 'z']);
    // bidirectional formatting: a right-to-left override, an isolate, a mark
    s.extend([
        '\u{202e}', 'f', 'd', 'p', '\u{2067}', '\u{2069}', '\u{200f}', '\u{61c}',
    ]);
    s
}

/// `name="…"` as a `--set` argument: a TOML basic string with every control as `\uXXXX`.
fn set_name(name: &str) -> String {
    let mut v = String::from("name=\"");
    for c in name.chars() {
        match c {
            '"' | '\\' => {
                v.push('\\');
                v.push(c);
            }
            c if c.is_control() => v.push_str(&format!("\\u{:04X}", c as u32)),
            c => v.push(c),
        }
    }
    v.push('"');
    v
}

/// The bytes a terminal would act on: C0 controls but newline and tab, DEL, the UTF-8
/// encodings of the C1 controls (C2 80 ..= C2 9F), and of the bidirectional formatting
/// characters (U+061C: D8 9C; U+200E, U+200F: E2 80 8E/8F; U+202A..=U+202E: E2 80 AA..=AE;
/// U+2066..=U+2069: E2 81 A6..=A9).
fn control_bytes(bytes: &[u8]) -> Vec<(usize, u8)> {
    let mut bad = Vec::new();
    for (i, &b) in bytes.iter().enumerate() {
        let next = |k: usize| bytes.get(i + k).copied().unwrap_or(0);
        let bidi = (b == 0xd8 && next(1) == 0x9c)
            || (b == 0xe2
                && ((next(1) == 0x80 && matches!(next(2), 0x8e | 0x8f | 0xaa..=0xae))
                    || (next(1) == 0x81 && (0xa6..=0xa9).contains(&next(2)))));
        if bidi {
            bad.push((i, next(2)));
        }
        if (b < 0x20 && b != b'\n' && b != b'\t') || b == 0x7f {
            bad.push((i, b));
        }
        if b == 0xc2 && bytes.get(i + 1).is_some_and(|n| (0x80..=0x9f).contains(n)) {
            bad.push((i, bytes[i + 1]));
        }
    }
    bad
}

fn assert_terminal_safe(what: &str, o: &Output) {
    for (stream, bytes) in [("stdout", &o.stdout), ("stderr", &o.stderr)] {
        let bad = control_bytes(bytes);
        assert!(
            bad.is_empty(),
            "{what}: {stream} carries control bytes {bad:?}: {:?}",
            String::from_utf8_lossy(bytes)
        );
    }
}

/// A short run of the default scenario with the hostile name.
fn args<'a>(cmd: &'a str, name: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut a = vec![
        cmd,
        "--set",
        name,
        "--set",
        "duration=0.05",
        "--set",
        "metrics.steady_from=0.02",
    ];
    a.extend_from_slice(extra);
    a
}

/// The string values of a JSON document.
fn json_strings(v: &serde_json::Value, out: &mut Vec<String>) {
    match v {
        serde_json::Value::String(s) => out.push(s.clone()),
        serde_json::Value::Array(a) => a.iter().for_each(|v| json_strings(v, out)),
        serde_json::Value::Object(m) => m.values().for_each(|v| json_strings(v, out)),
        _ => {}
    }
}

#[test]
fn a_hostile_scenario_name_reaches_stdout_and_stderr_only_escaped() {
    let name = hostile_name();
    let set = set_name(&name);
    let dir = tempfile::tempdir().unwrap();

    let o = run_in(dir.path(), &args("run", &set, &[]));
    assert!(o.status.success(), "{}", stderr(&o));
    assert_terminal_safe("run", &o);
    assert!(
        stdout(&o).contains("x\\u{1b}[31mRED\\u{7}"),
        "{}",
        stdout(&o)
    );

    // JSON: the same value (DEL and C1 as \u00XX escapes)
    let o = run_in(dir.path(), &args("run", &set, &["--json"]));
    assert!(o.status.success(), "{}", stderr(&o));
    assert_terminal_safe("run --json", &o);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let mut strings = Vec::new();
    json_strings(&v, &mut strings);
    assert!(
        strings.contains(&name),
        "the name does not read back from --json"
    );

    let o = run_in(
        dir.path(),
        &args("compare", &set, &["--no-robustness", "--out", "c"]),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert_terminal_safe("compare", &o);

    // config: TOML that reads back to the same name
    let o = run_in(dir.path(), &["config", "--set", &set]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_terminal_safe("config", &o);
    let t: toml::Table = stdout(&o).parse().unwrap();
    assert_eq!(t["name"].as_str(), Some(name.as_str()));

    // an error whose message carries user text: a hostile key
    let o = run_in(dir.path(), &["run", "--set", "x\u{1b}[2Jy\u{7}\u{9b}=1"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert_terminal_safe("run --set <hostile key>", &o);
    assert!(stderr(&o).contains("x\\u{1b}[2Jy"), "{}", stderr(&o));
}
