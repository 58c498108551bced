//! The libraries never spell a flag of the CLI: a message about an argument names it through
//! [`smcbench_analysis::arg::Arg`], and each skin spells it (the CLI `--window`, Python
//! `window`). This scans every string literal of the library crates' code (not comments, not
//! their unit tests) for `--` followed by a letter.
//!
//! Two kinds are allowed: the provenance label of a scenario override (`--set`, and `--param`
//! for a sweep's grid values), the `origin` of a `ScenarioError` (Python's `Scenario.set` is a
//! `--set` by design: its errors read as the CLI's on the same key, their `str()` is the CLI's
//! message, tested in python/tests/test_errors.py); and a whole command line that a report
//! gives beside the Python call doing the same (`smcbench compare --scenario FILE`).

use std::path::{Path, PathBuf};

/// Literals allowed to hold a flag: the override provenance labels.
const ALLOWED: [&str; 4] = ["--set", "--param", "--param {spec}", "--set {}: {}"];

/// Whole command lines a literal may hold (a report's rerun recipe, beside Python's).
const COMMANDS: [&str; 1] = ["smcbench compare --scenario FILE"];

/// The string literals of Rust source `text` before its `#[cfg(test)]` module, with the line
/// each starts on: a small lexer that skips `//` comments and char literals and follows
/// escapes (enough for this codebase's sources, which a test below holds to).
fn literals(text: &str) -> Vec<(usize, String)> {
    let code = text.split("\n#[cfg(test)]").next().unwrap_or(text);
    let b: Vec<char> = code.chars().collect();
    let (mut i, mut line) = (0, 1);
    let mut out = Vec::new();
    while i < b.len() {
        match b[i] {
            '\n' => line += 1,
            '/' if b.get(i + 1) == Some(&'/') => {
                while i < b.len() && b[i] != '\n' {
                    i += 1;
                }
                continue;
            }
            // a char literal ('"', '\\', 'x') or a lifetime ('a): skip it whole when it is one
            '\'' => {
                if b.get(i + 1) == Some(&'\\') && b.get(i + 3) == Some(&'\'') {
                    i += 4;
                    continue;
                }
                if b.get(i + 2) == Some(&'\'') {
                    i += 3;
                    continue;
                }
            }
            '"' => {
                let start = line;
                let mut s = String::new();
                i += 1;
                while i < b.len() && b[i] != '"' {
                    if b[i] == '\\' {
                        s.push(b[i]);
                        i += 1;
                    }
                    if b[i] == '\n' {
                        line += 1;
                    }
                    s.push(b[i]);
                    i += 1;
                }
                out.push((start, s));
            }
            _ => {}
        }
        i += 1;
    }
    out
}

fn sources(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            sources(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs")
            // a module's unit tests in their own file (`#[cfg(test)] mod tests;`)
            && p.file_name().is_some_and(|n| n != "tests.rs")
        {
            out.push(p);
        }
    }
}

/// Whether `s` holds `--` followed by a letter (a flag).
fn spells_a_flag(s: &str) -> bool {
    s.as_bytes()
        .windows(3)
        .any(|w| w[0] == b'-' && w[1] == b'-' && w[2].is_ascii_lowercase())
}

#[test]
fn the_lexer_finds_literals_and_skips_comments_chars_and_tests() {
    let src = "// \"--no\"\nlet a = '\"'; let b = '\\\\';\nf(\"x \\\"--yes\\\" y\", \"two\nlines --also\");\n/// \"--doc\"\n#[cfg(test)]\nmod tests { \"--test\" }\n";
    let lits = literals(src);
    let flagged: Vec<usize> = lits
        .iter()
        .filter(|(_, s)| spells_a_flag(s))
        .map(|(l, _)| *l)
        .collect();
    assert_eq!(flagged, [3, 3], "{lits:?}");
    assert!(!spells_a_flag("a - -b --1 ---"));
}

#[test]
fn no_library_text_spells_a_cli_flag() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut files = Vec::new();
    for krate in [
        "smcbench-core",
        "smcbench-sim",
        "smcbench-analysis",
        "smcbench-report",
    ] {
        sources(&root.join(krate).join("src"), &mut files);
    }
    assert!(files.len() > 30, "found only {} files", files.len());
    let mut found = Vec::new();
    for f in &files {
        let text = std::fs::read_to_string(f).unwrap();
        for (line, s) in literals(&text) {
            let rest = COMMANDS.iter().fold(s.clone(), |t, c| t.replace(c, ""));
            if spells_a_flag(&rest) && !ALLOWED.contains(&s.as_str()) {
                found.push(format!("{}:{line}: \"{s}\"", f.display()));
            }
        }
    }
    assert!(
        found.is_empty(),
        "library text that spells a CLI flag (name the argument with arg::Arg and \
         crate::message! instead):\n{}",
        found.join("\n")
    );
}
