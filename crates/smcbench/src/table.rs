//! Plain-text tables for the terminal, fit to its width.
//!
//! No table crate: the tables here are simple (a header, left or right aligned columns), and
//! the two things needed on a narrow terminal are small: a table with many value columns
//! (one per controller) is split into blocks of columns that each repeat the label columns,
//! and a long text column (a meaning) is word-wrapped inside its cell.

use std::io::IsTerminal;

/// The width used when stdout is not a terminal and `$COLUMNS` is not set.
pub const PIPED_WIDTH: usize = 100;

/// The narrowest width a table is fit to.
const MIN_WIDTH: usize = 40;

/// The width to fit tables to: `$COLUMNS` when set to a positive number, else the width of
/// the terminal on stdout, else [`PIPED_WIDTH`].
pub fn width() -> usize {
    let columns = std::env::var("COLUMNS").ok();
    let terminal = || {
        let out = std::io::stdout();
        if out.is_terminal() {
            console::Term::stdout()
                .size_checked()
                .map(|(_, cols)| cols as usize)
        } else {
            None
        }
    };
    width_from(columns.as_deref(), terminal)
}

/// [`width`] from the value of `$COLUMNS` and the terminal's width (asked only when needed).
fn width_from(columns: Option<&str>, terminal: impl FnOnce() -> Option<usize>) -> usize {
    columns
        .and_then(|c| c.trim().parse::<usize>().ok())
        .filter(|&c| c > 0)
        .or_else(terminal)
        .filter(|&c| c > 0)
        .unwrap_or(PIPED_WIDTH)
        .max(MIN_WIDTH)
}

/// A table with a header row; columns are padded to their widest cell.
pub struct Table {
    rows: Vec<Vec<String>>,
    right: Vec<bool>,
    keep: usize,
}

impl Table {
    /// A table with the given header; `right\[i\]` right-aligns column i. The first column
    /// labels the rows (see [`Table::labels`]).
    pub fn new(header: &[&str], right: &[bool]) -> Self {
        Self {
            rows: vec![header.iter().map(|s| s.to_string()).collect()],
            right: right.to_vec(),
            keep: 1,
        }
    }

    /// The first `n` columns label the rows: when the table is split into blocks of
    /// columns, each block repeats them.
    pub fn labels(mut self, n: usize) -> Self {
        self.keep = n;
        self
    }

    /// Adds a row, its cells escaped for the terminal before they are measured
    /// ([`smcbench_analysis::fmt::terminal`]).
    pub fn row(&mut self, cells: Vec<String>) {
        self.rows.push(
            cells
                .into_iter()
                .map(|c| smcbench_analysis::fmt::terminal(&c).into_owned())
                .collect(),
        );
    }

    fn cols(&self) -> usize {
        self.rows.iter().map(|r| r.len()).max().unwrap_or(0)
    }

    fn col_width(&self, c: usize) -> usize {
        self.rows
            .iter()
            .filter_map(|r| r.get(c))
            .map(|s| s.chars().count())
            .max()
            .unwrap_or(0)
    }

    /// Renders with two spaces between columns and a rule under the header, in at most
    /// `width` columns: the value columns are split into blocks that fit (each repeating the
    /// label columns, blocks separated by a blank line), and a last column of left-aligned
    /// text that still does not fit is word-wrapped. Only a single word wider than the
    /// room makes a line longer.
    pub fn render(&self, width: usize) -> String {
        let cols = self.cols();
        let keep = self.keep.min(cols);
        let w: Vec<usize> = (0..cols).map(|c| self.col_width(c)).collect();
        let span = |cs: &[usize]| cs.iter().map(|&c| w[c]).sum::<usize>() + 2 * cs.len() - 2;
        let labels: Vec<usize> = (0..keep).collect();
        let mut blocks: Vec<Vec<usize>> = Vec::new();
        for c in keep..cols {
            match blocks.last_mut() {
                Some(b)
                    if {
                        let mut t = b.clone();
                        t.push(c);
                        span(&t) <= width
                    } =>
                {
                    b.push(c)
                }
                _ => {
                    let mut b = labels.clone();
                    b.push(c);
                    blocks.push(b);
                }
            }
        }
        if blocks.is_empty() {
            blocks.push(labels);
        }
        let parts: Vec<String> = blocks.iter().map(|b| self.render_block(b, width)).collect();
        parts.join("\n")
    }

    fn render_block(&self, cs: &[usize], width: usize) -> String {
        if cs.is_empty() {
            return String::new();
        }
        let mut w: Vec<usize> = cs.iter().map(|&c| self.col_width(c)).collect();
        let n = cs.len();
        let total = |w: &[usize]| w.iter().sum::<usize>() + 2 * n.saturating_sub(1);
        let last = n.saturating_sub(1);
        let wrap =
            n > 1 && total(&w) > width && !self.right.get(cs[last]).copied().unwrap_or(false);
        if wrap {
            let others = total(&w) - w[last];
            w[last] = width.saturating_sub(others).max(12).min(w[last]);
        }
        let mut out = String::new();
        for (i, r) in self.rows.iter().enumerate() {
            let cell = |k: usize| r.get(cs[k]).map(String::as_str).unwrap_or("");
            let wrapped = if wrap {
                wrap_words(cell(last), w[last])
            } else {
                vec![cell(last).to_string()]
            };
            for (j, tail) in wrapped.iter().enumerate() {
                let mut line = String::new();
                for k in 0..n {
                    let text = if k == last {
                        tail.as_str()
                    } else if j == 0 {
                        cell(k)
                    } else {
                        ""
                    };
                    if k > 0 {
                        line.push_str("  ");
                    }
                    let pad = w[k].saturating_sub(text.chars().count());
                    if self.right.get(cs[k]).copied().unwrap_or(false) {
                        line.push_str(&" ".repeat(pad));
                        line.push_str(text);
                    } else {
                        line.push_str(text);
                        line.push_str(&" ".repeat(pad));
                    }
                }
                out.push_str(line.trim_end());
                out.push('\n');
            }
            if i == 0 {
                out.push_str(&"-".repeat(total(&w)));
                out.push('\n');
            }
        }
        out
    }
}

/// `text` broken at spaces into lines of at most `width` characters (a longer word gets a
/// line of its own).
fn wrap_words(text: &str, width: usize) -> Vec<String> {
    fill(text.split_whitespace(), "", "", width)
        .lines()
        .map(String::from)
        .collect()
}

/// The `tokens` joined by spaces into lines of at most `width` characters (a token wider
/// than the room gets a line of its own), the first line starting with `first`, the others
/// with `rest`; every line ends in a newline.
pub fn fill<'a>(
    tokens: impl IntoIterator<Item = &'a str>,
    first: &str,
    rest: &str,
    width: usize,
) -> String {
    let mut out = String::new();
    let mut line = first.to_string();
    let mut empty = true;
    for t in tokens {
        let len = line.chars().count();
        if !empty && len + 1 + t.chars().count() > width {
            out.push_str(&line);
            out.push('\n');
            line = rest.to_string();
            empty = true;
        }
        if !empty {
            line.push(' ');
        }
        line.push_str(t);
        empty = false;
    }
    out.push_str(&line);
    out.push('\n');
    out
}

/// The words of `text` to [`fill`]: split at spaces, except before a per cent sign (`100 %`
/// stays on one line).
pub fn words(text: &str) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for w in text.split(' ').filter(|w| !w.is_empty()) {
        match out.last_mut() {
            Some(prev) if w.starts_with('%') => {
                prev.push(' ');
                prev.push_str(w);
            }
            _ => out.push(w.to_string()),
        }
    }
    out
}

/// `text` as lines of at most `width` characters, broken at spaces, each ending in a newline.
pub fn wrap(text: &str, width: usize) -> String {
    fill(text.split_whitespace(), "", "", width)
}

/// `n` and the noun, plural unless n = 1: "1 thread", "4000 runs".
pub fn count(n: impl Into<u64>, singular: &str, plural: &str) -> String {
    let n = n.into();
    format!("{n} {}", if n == 1 { singular } else { plural })
}

/// One finding as the terminal shows it: its number, title and verdict (with `share` of seeds
/// when given), then its values, each wrapped to `width`.
pub fn finding(f: &smcbench_analysis::findings::Finding, share: bool, width: usize) -> String {
    let mut line = format!("{}. {} — {}", f.id, f.title, f.status.text());
    if let Some(r) = &f.reason {
        line.push_str(&format!(" ({r})"));
    }
    if share {
        line.push_str(&format!(
            " (share of seeds: {})",
            smcbench_analysis::fmt::finding_share(f)
        ));
    }
    let mut out = fill(
        words(&line).iter().map(String::as_str),
        "  ",
        "     ",
        width,
    );
    let vals: Vec<String> = f
        .values
        .keys()
        .enumerate()
        .map(|(i, k)| {
            let sep = if i + 1 < f.values.len() { "," } else { "" };
            format!("{k} = {}{sep}", smcbench_analysis::fmt::finding_value(f, k))
        })
        .collect();
    out.push_str(&fill(
        vals.iter().map(String::as_str),
        "     ",
        "     ",
        width,
    ));
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use smcbench_analysis::fmt::{num, opt};

    #[test]
    fn numbers_and_alignment() {
        assert_eq!(num(0.0), "0");
        assert_eq!(num(1.234567), "1.235");
        assert_eq!(num(520.2), "520.2");
        assert_eq!(num(3.1e-6), "3.100e-6");
        // undefined without a reason is a dash, never "never"
        assert_eq!(opt(None), "—");
        let mut t = Table::new(&["a", "value"], &[false, true]);
        t.row(vec!["xx".into(), "1".into()]);
        assert_eq!(t.render(100), "a   value\n---------\nxx      1\n");
    }

    #[test]
    fn a_wide_table_splits_into_blocks_that_repeat_the_labels() {
        let mut t = Table::new(&["metric", "unit", "aaaa", "bbbb", "cccc"], &[false; 5]).labels(2);
        t.row(vec![
            "energy".into(),
            "V s".into(),
            "1".into(),
            "2".into(),
            "3".into(),
        ]);
        // one line is 6 + 2 + 4 + 3 × (2 + 4) = 30 wide
        assert_eq!(t.render(30).lines().count(), 3);
        let narrow = t.render(24);
        assert_eq!(
            narrow,
            "metric  unit  aaaa  bbbb\n------------------------\nenergy  V s   1     2\n\n\
             metric  unit  cccc\n------------------\nenergy  V s   3\n"
        );
        assert!(narrow.lines().all(|l| l.chars().count() <= 24));
    }

    #[test]
    fn a_long_text_column_wraps_inside_its_cell() {
        let mut t = Table::new(&["metric", "meaning"], &[false, false]);
        t.row(vec![
            "ss_rms".into(),
            "steady-state RMS of x - x_r (true position)".into(),
        ]);
        let s = t.render(30);
        assert!(s.lines().all(|l| l.chars().count() <= 30), "{s}");
        assert!(s.contains("ss_rms  steady-state RMS of x"), "{s}");
        assert!(s.contains("\n        - x_r (true position)\n"), "{s}");
    }

    #[test]
    fn width_is_columns_else_the_terminal_else_100() {
        assert_eq!(width_from(Some("120"), || Some(80)), 120);
        assert_eq!(width_from(None, || Some(80)), 80);
        assert_eq!(width_from(Some("wide"), || None), PIPED_WIDTH);
        assert_eq!(width_from(Some("0"), || None), PIPED_WIDTH);
        assert_eq!(width_from(None, || None), PIPED_WIDTH);
    }

    #[test]
    fn filled_lines_fit_and_keep_their_indent() {
        let items = ["alpha = 1,", "beta = 2,", "gamma = 3"];
        let s = fill(items, "   ", "   ", 24);
        assert_eq!(s, "   alpha = 1, beta = 2,\n   gamma = 3\n");
        assert_eq!(wrap("one two three", 7), "one two\nthree\n");
        assert_eq!(words("share: 100 %)"), ["share:", "100 %)"]);
    }

    #[test]
    fn a_table_without_columns_renders_nothing() {
        assert_eq!(Table::new(&[], &[]).render(80), "");
    }

    #[test]
    fn counts_are_pluralized() {
        assert_eq!(count(1u64, "thread", "threads"), "1 thread");
        assert_eq!(count(4000u64, "run", "runs"), "4000 runs");
        assert_eq!(count(0u64, "seed", "seeds"), "0 seeds");
    }

    /// A run summary of the default scenario with `sets`.
    fn summary(sets: &[&str], kind: smcbench_sim::ControllerKind) -> smcbench_sim::RunSummary {
        let mut s = smcbench_sim::Scenario::paper_default();
        for x in sets {
            s.set(x).unwrap();
        }
        smcbench_sim::Engine::new(&s.validate().unwrap(), kind)
            .unwrap()
            .summarize(1, &mut ())
    }

    #[test]
    fn undefined_metrics_print_their_reason_never_never() {
        use smcbench_sim::{Undefined, METRICS};
        // before the fix every undefined value printed "never" (and the empty window 0)
        for (sets, why) in [
            (&["disturbance.viscous=2e4"][..], Undefined::Diverged),
            (&["metrics.steady_from=0.99995"], Undefined::NoSteadyWindow),
            (&["metrics.band=1e-9"], Undefined::NotSettled),
        ] {
            let r = summary(sets, smcbench_sim::ControllerKind::EsSosmc);
            let text = crate::commands::run::render_summary(&r, 200);
            assert!(!text.contains("never"), "{sets:?}:\n{text}");
            let mut seen = 0;
            for m in METRICS.iter().filter(|m| m.table) {
                let row = text
                    .lines()
                    .find(|l| l.split_whitespace().next() == Some(m.name))
                    .unwrap_or_else(|| panic!("{}: {text}", m.name));
                match m.value(&r) {
                    Err(u) => {
                        assert!(row.contains(u.text()), "{sets:?}: {row}");
                        seen += (u == why) as usize;
                    }
                    Ok(_) => assert!(
                        Undefined::ALL.iter().all(|u| !row.contains(u.text())),
                        "{row}"
                    ),
                }
            }
            assert!(seen > 0, "{sets:?}: no row says {why:?}\n{text}");
        }
    }

    #[test]
    fn a_finding_not_evaluated_prints_the_verdict_and_why() {
        let s = smcbench_sim::Scenario::paper_default();
        let mut e = s.clone();
        e.set("metrics.steady_from=0.99995").unwrap();
        let v = e.validate().unwrap();
        let run = |k| smcbench_sim::Engine::new(&v, k).unwrap().run(1, &mut ());
        let (t, es) = (
            run(smcbench_sim::ControllerKind::Tsm),
            run(smcbench_sim::ControllerKind::EsSosmc),
        );
        let f = smcbench_analysis::evaluate_findings(&e, &t, &es);
        let text = finding(&f[1], false, 1000);
        assert!(text.contains("NOT EVALUATED"), "{text}");
        assert!(!text.contains("HOLDS") && !text.contains("never"), "{text}");
        assert!(text.contains("ss_rms_tsm = no steady window"), "{text}");
        assert!(
            text.contains("steady-state window holds no sample"),
            "{text}"
        );
    }
}
