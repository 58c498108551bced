//! Rows read back from `results.csv` are validated as values (issue 22, class 4), and sweep
//! cells leave diverged runs out of their means (class 3): an edited row the tool could not
//! have written is refused by finalize, `--resume` and merge naming its line and column;
//! every row the tool writes reads back; a cell whose runs all diverged has empty means and
//! counts them.

use std::path::Path;
use std::sync::OnceLock;

use smcbench_analysis::sweep::{
    finalize, finalize_in_chunks, merge, read_results, run_sweep, Manifest, Param, SweepDef,
    SweepOptions,
};
use smcbench_analysis::CustomController;
use smcbench_core::{Branch, Controller};
use smcbench_sim::ValidScenario;

/// T of the test sweeps \[s\].
const T: f64 = 0.2;

/// A 2 × 2 grid × 2 seeds on a 0.2 s run: β₂ = 0.1 (runs) or 0.95 (> β₁: the cell's
/// scenario is refused), viscous friction 0 (settles) or 2·10⁴ N·s/m (diverges).
fn def() -> SweepDef {
    let mut s = ValidScenario::paper_default().into_inner();
    s.duration = T;
    s.metrics.steady_from = 0.1;
    s.metrics.band = 0.5;
    SweepDef::new(
        &s.validate().unwrap(),
        vec![
            Param::parse("controller.beta2=0.1,0.95").unwrap(),
            Param::parse("disturbance.viscous=0,2e4").unwrap(),
        ],
        2,
    )
    .unwrap()
}

/// The manifest and results.csv of that sweep, run once.
fn good() -> &'static (Manifest, String) {
    static G: OnceLock<(Manifest, String)> = OnceLock::new();
    G.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let r = run_sweep(&def(), dir.path(), &SweepOptions::default()).unwrap();
        let text = std::fs::read_to_string(dir.path().join("results.csv")).unwrap();
        (r.manifest, text)
    })
}

fn header(text: &str) -> Vec<String> {
    text.lines()
        .next()
        .unwrap()
        .split(',')
        .map(String::from)
        .collect()
}

fn col(text: &str, name: &str) -> usize {
    header(text).iter().position(|h| h == name).unwrap()
}

/// The fields of data row `row` (0-based).
fn fields(text: &str, row: usize) -> Vec<String> {
    let mut rdr = csv::Reader::from_reader(text.as_bytes());
    let rec = rdr.records().nth(row).unwrap().unwrap();
    rec.iter().map(String::from).collect()
}

/// A row's fields by name.
type Field<'a> = &'a dyn Fn(&str) -> String;

/// The first data row (0-based) for which `pick` holds on its fields by name.
fn find(text: &str, pick: &dyn Fn(Field) -> bool) -> usize {
    let n = text.lines().count() - 1;
    (0..n)
        .find(|&i| {
            let f = fields(text, i);
            pick(&|name: &str| f[col(text, name)].clone())
        })
        .expect("a row of that kind")
}

/// `text` with fields of data row `row` set.
fn with(text: &str, row: usize, set: &[(&str, &str)]) -> String {
    let mut f = fields(text, row);
    for (name, v) in set {
        f[col(text, name)] = v.to_string();
    }
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(&f).unwrap();
    let line = String::from_utf8(w.into_inner().unwrap()).unwrap();
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    lines[row + 1] = line.trim_end().to_string();
    lines.join("\n") + "\n"
}

fn settled_row(text: &str) -> usize {
    find(text, &|f| {
        f("error").is_empty() && f("diverged_at").is_empty() && !f("settling_time").is_empty()
    })
}

fn diverged_row(text: &str) -> usize {
    find(text, &|f| !f("diverged_at").is_empty())
}

fn refused_row(text: &str) -> usize {
    find(text, &|f| !f("error").is_empty())
}

/// A directory holding `m`'s manifest and `results` as results.csv.
fn store(m: &Manifest, results: &str) -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("manifest.json"),
        serde_json::to_vec_pretty(m).unwrap(),
    )
    .unwrap();
    std::fs::write(dir.path().join("results.csv"), results).unwrap();
    dir
}

/// Every corruption of the issue (and its neighbours): (what, row, fields set, column named).
type Case = (
    &'static str,
    usize,
    Vec<(&'static str, String)>,
    &'static str,
);

fn cases(text: &str) -> Vec<Case> {
    let (ok, div, bad) = (settled_row(text), diverged_row(text), refused_row(text));
    let flip = |r: usize| {
        let a = fields(text, r)[col(text, "admissible")].clone();
        if a == "true" { "false" } else { "true" }.to_string()
    };
    let beyond = format!("{}", T + 0.01);
    let cell = fields(text, ok)[col(text, "cell")].clone();
    vec![
        (
            "cell past the grid",
            ok,
            vec![("cell", "99".into())],
            "cell",
        ),
        ("cell not a number", ok, vec![("cell", "x".into())], "cell"),
        (
            "cell with a leading zero",
            ok,
            vec![("cell", format!("0{cell}"))],
            "cell",
        ),
        ("energy NaN", ok, vec![("energy", "NaN".into())], "energy"),
        ("energy inf", ok, vec![("energy", "inf".into())], "energy"),
        ("energy -inf", ok, vec![("energy", "-inf".into())], "energy"),
        ("energy empty", ok, vec![("energy", "".into())], "energy"),
        ("energy -1", ok, vec![("energy", "-1".into())], "energy"),
        (
            "on_fraction 2.5",
            ok,
            vec![("on_fraction", "2.5".into())],
            "on_fraction",
        ),
        (
            "on_fraction -0.1",
            ok,
            vec![("on_fraction", "-0.1".into())],
            "on_fraction",
        ),
        (
            "settling time beyond T",
            ok,
            vec![("settling_time", beyond.clone())],
            "settling_time",
        ),
        (
            "negative settling time",
            ok,
            vec![("settling_time", "-0.01".into())],
            "settling_time",
        ),
        (
            "flipped admissible",
            ok,
            vec![("admissible", flip(ok))],
            "admissible",
        ),
        (
            "flipped admissible on a refused cell",
            bad,
            vec![("admissible", flip(bad))],
            "admissible",
        ),
        (
            "diverged_at with a settling time",
            ok,
            vec![("diverged_at", "0.01".into())],
            "settling_time",
        ),
        (
            "settling time on a diverged run",
            div,
            vec![("settling_time", "0.01".into())],
            "settling_time",
        ),
        (
            "steady state on a diverged run",
            div,
            vec![("ss_rms", "0.001".into())],
            "ss_rms",
        ),
        (
            "diverged_at beyond T",
            div,
            vec![("diverged_at", beyond)],
            "diverged_at",
        ),
        (
            "diverged_at NaN",
            div,
            vec![("diverged_at", "NaN".into())],
            "diverged_at",
        ),
        (
            "negative RMS",
            ok,
            vec![("ss_rms", "-0.001".into())],
            "ss_rms",
        ),
        (
            "more commutations than samples",
            ok,
            vec![("commutations", "100000".into())],
            "commutations",
        ),
        (
            "negative count",
            ok,
            vec![("sigma_m_updates", "-1".into())],
            "sigma_m_updates",
        ),
        (
            "empty count on a completed run",
            ok,
            vec![("invalid_samples", "".into())],
            "invalid_samples",
        ),
        (
            "empty disturbance bound on a plant that states it (every built-in one)",
            ok,
            vec![("disturbance_bound", "".into())],
            "disturbance_bound",
        ),
        (
            "disturbance bound inf",
            ok,
            vec![("disturbance_bound", "inf".into())],
            "disturbance_bound",
        ),
        (
            "final error NaN",
            ok,
            vec![("final_error", "NaN".into())],
            "final_error",
        ),
        (
            "an error on a cell that runs",
            ok,
            vec![("error", "boom".into())],
            "error",
        ),
        (
            "a refused cell's row without its error",
            bad,
            vec![("error", "".into()), ("controller", "es-sosmc".into())],
            "error",
        ),
    ]
}

fn assert_names(e: &str, what: &str, line: usize, text: &str, column: &str) {
    let c = col(text, column) + 1;
    let want = format!("results.csv line {line}, column {c} ({column})");
    assert!(e.contains(&want), "{what}: `{e}` should name `{want}`");
    assert!(!e.contains('\n'), "{what}: one line: {e}");
}

#[test]
fn every_row_the_tool_writes_reads_back() {
    let (m, text) = good();
    // the grid has what the cases need: settled, diverged and refused rows
    let (_, _, _) = (settled_row(text), diverged_row(text), refused_row(text));
    let dir = store(m, text);
    let rows = read_results(&dir.path().join("results.csv"), m).unwrap();
    assert_eq!(rows.len() as u64, m.items);
    let mut sorted: Vec<String> = text.lines().skip(1).map(String::from).collect();
    sorted.sort_by_key(|l| {
        let f: Vec<u64> = l.split(',').take(2).map(|v| v.parse().unwrap()).collect();
        (f[0], f[1])
    });
    for (r, line) in rows.iter().zip(&sorted) {
        let mut w = csv::Writer::from_writer(Vec::new());
        w.write_record(r.row.fields()).unwrap();
        let again = String::from_utf8(w.into_inner().unwrap()).unwrap();
        assert_eq!(again.trim_end(), line, "row {} round-trips", r.id);
    }
    assert!(finalize(dir.path(), m).is_ok());
}

#[test]
fn corrupted_rows_are_refused_by_finalize_resume_and_merge_naming_line_and_column() {
    let (m, text) = good();
    let def = def();
    for (what, row, set, column) in cases(text) {
        let set: Vec<(&str, &str)> = set.iter().map(|(k, v)| (*k, v.as_str())).collect();
        let bad = with(text, row, &set);
        assert_ne!(&bad, text, "{what}: the case changes the file");
        let line = row + 2;
        let dir = store(m, &bad);
        let e = finalize(dir.path(), m).unwrap_err().to_string();
        assert_names(&e, what, line, text, column);
        // one cell per pass: each pass reads only its cell's rows in full
        let e = finalize_in_chunks(dir.path(), m, 1)
            .unwrap_err()
            .to_string();
        assert_names(&e, what, line, text, column);
        assert!(
            !dir.path().join("cells.csv").exists(),
            "{what}: no cells.csv"
        );
        let e = read_results(&dir.path().join("results.csv"), m)
            .unwrap_err()
            .to_string();
        assert_names(&e, what, line, text, column);
        let e = merge(&[dir.path()], &dir.path().join("merged"))
            .unwrap_err()
            .to_string();
        assert_names(&e, what, line, text, column);
        let opts = SweepOptions {
            resume: true,
            ..Default::default()
        };
        let e = run_sweep(&def, dir.path(), &opts).unwrap_err().to_string();
        assert_names(&e, what, line, text, column);
        assert_eq!(
            std::fs::read_to_string(dir.path().join("results.csv")).unwrap(),
            bad,
            "{what}: resume leaves the file as it was"
        );
    }
}

#[test]
fn cells_csv_is_the_same_for_any_chunk_of_cells_and_every_row_is_counted_once() {
    let (m, text) = good();
    let dir = store(m, text);
    finalize(dir.path(), m).unwrap();
    let whole = std::fs::read(dir.path().join("cells.csv")).unwrap();
    for rows in [1, 2, 3, 4, 7, 1 << 20] {
        let dir = store(m, text);
        finalize_in_chunks(dir.path(), m, rows).unwrap();
        let got = std::fs::read(dir.path().join("cells.csv")).unwrap();
        assert_eq!(got, whole, "{rows} rows per chunk");
    }
    let lines: Vec<&str> = text.lines().collect();
    for rows in [1, 1 << 20] {
        // a row repeated at the end (in the last chunk's pass) is refused as such
        let twice = format!("{text}{}\n", lines[1]);
        let dir = store(m, &twice);
        let e = finalize_in_chunks(dir.path(), m, rows)
            .unwrap_err()
            .to_string();
        assert!(e.contains("appears twice"), "{rows}: {e}");
        assert!(
            e.contains(&format!("line {}", lines.len() + 1)),
            "{rows}: {e}"
        );
        assert!(!dir.path().join("cells.csv").exists());
        // a missing row is counted after the last pass
        let short = lines[..lines.len() - 1].join("\n") + "\n";
        let dir = store(m, &short);
        let e = finalize_in_chunks(dir.path(), m, rows)
            .unwrap_err()
            .to_string();
        assert!(e.contains("1 of 8 runs are missing"), "{rows}: {e}");
        assert!(!dir.path().join("cells.csv").exists());
    }
}

/// The fields of cells.csv in `dir`, by cell, as (column → value).
fn cells_csv(dir: &Path) -> Vec<std::collections::HashMap<String, String>> {
    let mut rdr = csv::Reader::from_path(dir.join("cells.csv")).unwrap();
    let h: Vec<String> = rdr.headers().unwrap().iter().map(String::from).collect();
    rdr.records()
        .map(|r| {
            h.iter()
                .cloned()
                .zip(r.unwrap().iter().map(String::from))
                .collect()
        })
        .collect()
}

#[test]
fn a_cell_whose_runs_all_diverged_has_empty_means_and_counts_them() {
    let (m, text) = good();
    let dir = store(m, text);
    let cells = finalize(dir.path(), m).unwrap();
    let csv = cells_csv(dir.path());
    let mut seen = 0;
    for (c, row) in cells.iter().zip(&csv) {
        let viscous: f64 = row["disturbance.viscous"].parse().unwrap();
        assert_eq!(row["runs"], "2");
        assert_eq!(row["diverged"], c.diverged.to_string());
        assert_eq!(row["settled"], c.settled.to_string());
        if c.errors > 0 {
            continue;
        }
        if viscous > 0.0 {
            seen += 1;
            assert_eq!((c.diverged, c.settled), (2, 0), "cell {}", c.cell);
            // the truncated runs' energy is not a mean of the cell
            for k in ["energy", "energy_total", "on_fraction", "commutations"] {
                assert_eq!(row[&format!("{k}_mean")], "", "cell {} {k}", c.cell);
            }
            assert!(row["diverged_at_mean"].parse::<f64>().unwrap() > 0.0);
        } else {
            assert_eq!(c.diverged, 0);
            assert!(row["energy_mean"].parse::<f64>().unwrap() > 0.0);
        }
    }
    assert_eq!(seen, 1, "one runnable cell diverged");
    // the columns before the new count keep their places
    let h = header(&std::fs::read_to_string(dir.path().join("cells.csv")).unwrap());
    assert_eq!(h.last().map(String::as_str), Some("diverged"));
    let at = |n: &str| h.iter().position(|c| c == n).unwrap();
    assert_eq!(
        (at("runs"), at("errors"), at("settled"), at("energy_mean")),
        (5, 6, 7, 8)
    );
}

/// A custom controller whose output is not finite (it breaks the `Controller` contract).
#[derive(Clone)]
struct Wild(f64);

impl Controller for Wild {
    fn update(&mut self, e: f64, w: f64) -> smcbench_core::controller::Step {
        smcbench_core::controller::Step {
            u_sm: self.0,
            e,
            w,
            sigma: 0.0,
            sigma_m: 0.0,
            branch: Branch::On,
            sigma_m_updated: false,
            valid: true,
        }
    }
    fn reset(&mut self) {}
    fn amplitude(&self) -> f64 {
        1.0
    }
}

#[test]
fn rows_of_a_custom_controller_with_non_finite_output_read_back() {
    for u in [f64::NAN, f64::INFINITY, 1e308] {
        let custom = CustomController::new("wild", move |_: &ValidScenario| Ok(Wild(u)));
        let dir = tempfile::tempdir().unwrap();
        let opts = SweepOptions {
            custom: Some(&custom),
            plant: None,
            ..Default::default()
        };
        let r = run_sweep(&def(), dir.path(), &opts).unwrap();
        let text = std::fs::read_to_string(dir.path().join("results.csv")).unwrap();
        assert!(
            !text.contains("NaN") && !text.contains("inf"),
            "u = {u}: {text}"
        );
        let rows = read_results(&dir.path().join("results.csv"), &r.manifest).unwrap();
        assert_eq!(rows.len() as u64, r.manifest.items, "u = {u}");
    }
}
