//! What the README and the docs say about the code, checked against it: the firmware
//! block is the file CI builds, and every "Fig. N" names the paper's figure N.

use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The README's `rust,ignore` block (a `no_std` binary, not a doctest) is
/// `examples/firmware/src/bin/minimal.rs` byte for byte, so the block is what CI builds for
/// the Cortex-M4F and runs under QEMU.
#[test]
fn the_readme_firmware_block_is_the_file_ci_builds() {
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    let blocks: Vec<&str> = readme
        .split("```rust,ignore\n")
        .skip(1)
        .map(|b| &b[..b.find("```").unwrap()])
        .collect();
    assert_eq!(blocks.len(), 1, "one firmware block");
    let file =
        std::fs::read_to_string(root().join("examples/firmware/src/bin/minimal.rs")).unwrap();
    assert_eq!(
        blocks[0], file,
        "README's firmware block differs from minimal.rs"
    );
}

/// The words a mention of the paper's figure N must have near it (its line, the one before
/// or the one after): 1 the admissible region, 2 Ĵ(β₁), 3 J − Ĵ, 4 the rig photograph, 5 the noisy
/// signals, 6 the measured responses (a position, b E(t)).
fn figure_words(n: u32) -> &'static [&'static str] {
    match n {
        1 => &["admissible"],
        2 => &["Ĵ", "j_hat", "J_hat"],
        3 => &["J − Ĵ", "j_map", "J - J_hat", "R = 0.3"],
        4 => &["rig", "photo"],
        5 => &["noise", "noisy", "x_meas"],
        6 => &["position", "energy", "E(t)", "x(t)", "respon", "TSM"],
        _ => &[],
    }
}

fn text_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        let p = e.path();
        let name = e.file_name().to_string_lossy().into_owned();
        if p.is_dir() {
            if !["target", ".git", "fuzz", "node_modules", "__pycache__"].contains(&name.as_str())
                && !name.starts_with('.')
                && name != "smcbench-out"
            {
                text_files(&p, out);
            }
        } else if [".md", ".rs", ".py", ".pyi"]
            .iter()
            .any(|x| name.ends_with(x))
        {
            out.push(p);
        }
    }
}

/// Issue 24: the noise figure was called by the rig photograph's number and the responses by
/// the noise figure's, in the README, the report's captions and the Python example. Every
/// "Fig. N" of the repository's text now has the words of the paper's figure N near it.
#[test]
fn every_figure_number_names_the_papers_figure() {
    let mut files = Vec::new();
    text_files(&root(), &mut files);
    let (mut seen, mut wrong) = (0, Vec::new());
    for f in files {
        let text = std::fs::read_to_string(&f).unwrap_or_default();
        let lines: Vec<&str> = text.lines().collect();
        for (i, line) in lines.iter().enumerate() {
            if line.contains("contains(\"Fig. ") {
                continue; // a test's assertion that a wrong number is absent
            }
            let mut rest = *line;
            while let Some(k) = rest.find("Fig. ") {
                rest = &rest[k + 5..];
                let Some(n) = rest.chars().next().and_then(|c| c.to_digit(10)) else {
                    continue;
                };
                if rest[1..].starts_with(|c: char| c.is_ascii_digit()) {
                    continue; // a two-digit figure number is not the paper's
                }
                seen += 1;
                let near = lines[i.saturating_sub(1)..(i + 2).min(lines.len())].join(" ");
                if !figure_words(n).iter().any(|w| near.contains(w)) {
                    wrong.push(format!("{}:{}: {}", f.display(), i + 1, line.trim()));
                }
            }
        }
    }
    assert!(
        seen >= 10,
        "only {seen} mentions found: is the scan looking in the right place?"
    );
    assert!(
        wrong.is_empty(),
        "figure numbers without their figure's words:\n{}",
        wrong.join("\n")
    );
}

/// The README's contents line lists every section, in order, each link to its heading's
/// anchor (GitHub's rule: lower case, punctuation but `-` and `_` dropped, spaces to `-`).
#[test]
fn the_readme_contents_lists_every_section() {
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    let mut fenced = false;
    let mut headings = Vec::new();
    for line in readme.lines() {
        if line.starts_with("```") {
            fenced = !fenced;
        } else if !fenced && line.starts_with("## ") {
            headings.push(line[3..].to_string());
        }
    }
    let anchor = |h: &str| -> String {
        h.to_lowercase()
            .chars()
            .filter(|c| c.is_alphanumeric() || *c == '-' || *c == '_' || *c == ' ')
            .map(|c| if c == ' ' { '-' } else { c })
            .collect()
    };
    let contents = readme
        .lines()
        .find(|l| l.starts_with("**Contents:**"))
        .expect("a contents line");
    let links: Vec<&str> = contents
        .split("](#")
        .skip(1)
        .map(|l| &l[..l.find(')').unwrap()])
        .collect();
    let want: Vec<String> = headings.iter().map(|h| anchor(h)).collect();
    assert_eq!(links, want, "the contents line and the sections differ");
}
