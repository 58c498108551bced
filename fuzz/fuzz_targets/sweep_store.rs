//! Two kinds of `results.csv` through `finalize`, `read_results` and `merge`:
//! - raw: fuzzed bytes beside a valid `manifest.json` (2 cells x 2 seeds);
//! - semantic (first byte NUL, which no CSV seed starts with): the rows a real sweep wrote (runnable, diverged and refused
//!   cells), with fields replaced by values chosen by the input (NaN, ±inf, negatives,
//!   shares above 1, times beyond T, flipped booleans, other rows' values, raw text).
//!
//! Invariants: no panic; errors are one non-empty line, and a refused row names its line;
//! when accepted, every cell has every seed once, merge agrees, and (semantic) every row
//! read back is field for field what was written (accepted means it round-trips).
#![no_main]

use std::sync::OnceLock;

use libfuzzer_sys::fuzz_target;
use smcbench_analysis::sweep::{
    finalize, merge, read_results, run_sweep, Manifest, Param, SweepDef, SweepOptions,
};
use smcbench_sim::ValidScenario;

fn manifest() -> &'static (Manifest, Vec<u8>) {
    static M: OnceLock<(Manifest, Vec<u8>)> = OnceLock::new();
    M.get_or_init(|| {
        let p = Param::parse("controller.beta1=0.8,0.85").expect("a valid spec");
        let def = SweepDef::new(&ValidScenario::paper_default(), vec![p], 2).expect("a grid");
        let m = Manifest::new(&def, None);
        let json = serde_json::to_vec_pretty(&m).expect("serializes");
        (m, json)
    })
}

/// A real 2 x 2 sweep of 2 seeds on a 0.2 s run (β₂ = 0.95 > β₁ is refused, viscous
/// friction 2e4 diverges): its manifest (as JSON too) and its rows' fields in file order.
struct Semantic {
    m: Manifest,
    json: Vec<u8>,
    header: Vec<String>,
    rows: Vec<Vec<String>>,
}

fn semantic() -> &'static Semantic {
    static S: OnceLock<Semantic> = OnceLock::new();
    S.get_or_init(|| {
        let mut s = ValidScenario::paper_default().into_inner();
        s.duration = 0.2;
        s.metrics.steady_from = 0.1;
        s.metrics.band = 0.5;
        let params = vec![
            Param::parse("controller.beta2=0.1,0.95").expect("a valid spec"),
            Param::parse("disturbance.viscous=0,2e4").expect("a valid spec"),
        ];
        let def = SweepDef::new(&s.validate().expect("valid"), params, 2).expect("a grid");
        let dir = tempfile::tempdir().expect("a temp dir");
        let r = run_sweep(&def, dir.path(), &SweepOptions::default()).expect("the sweep runs");
        let rows = read_results(&dir.path().join("results.csv"), &r.manifest)
            .expect("its rows read back")
            .into_iter()
            .map(|r| r.row.fields())
            .collect();
        let json = serde_json::to_vec_pretty(&r.manifest).expect("serializes");
        Semantic {
            header: r.manifest.columns.clone(),
            m: r.manifest,
            json,
            rows,
        }
    })
}

/// Replacement values: the corruptions of issue 22 and their neighbours.
const VALUES: [&str; 24] = [
    "", "NaN", "inf", "-inf", "-1", "0", "-0", "1", "2.5", "0.5", "1e308", "5e-324", "true",
    "false", "0.2", "0.2001", "0.19", "2000", "2001", "1.5", "0.0047", "es-sosmc", "tsm", "x",
];

/// One CSV record (fields quoted when they need it).
fn record(fields: &[String]) -> String {
    let f: Vec<String> = fields
        .iter()
        .map(|v| {
            if v.contains([',', '"', '\n', '\r']) {
                format!("\"{}\"", v.replace('"', "\"\""))
            } else {
                v.clone()
            }
        })
        .collect();
    f.join(",") + "\n"
}

fn one_line(m: &str) {
    assert!(!m.is_empty() && !m.contains('\n'), "one line: {m:?}");
}

/// Finalizes and merges `results` beside `json`; returns whether they were accepted.
fn check(m: &Manifest, json: &[u8], results: &[u8]) -> bool {
    let dir = tempfile::tempdir().expect("a temp dir");
    let d = dir.path();
    std::fs::write(d.join("manifest.json"), json).expect("write");
    std::fs::write(d.join("results.csv"), results).expect("write");
    let finalized = finalize(d, m);
    match &finalized {
        Ok(cells) => {
            assert_eq!(cells.len() as u64, m.cells);
            for c in cells {
                assert_eq!(c.runs, m.sweep.seeds, "cell {} has every seed", c.cell);
                assert!(c.errors + c.diverged <= c.runs && c.settled <= c.runs);
            }
        }
        Err(e) => one_line(&e.to_string()),
    }
    let out = d.join("merged");
    match merge(&[d], &out) {
        Ok(r) => {
            assert!(finalized.is_ok(), "merge accepted what finalize refused");
            assert_eq!(r.manifest.items_total, m.items_total);
            assert_eq!(r.cells.len() as u64, m.cells);
        }
        Err(e) => {
            one_line(&e.to_string());
            assert!(
                finalized.is_err(),
                "merge refused what finalize accepted: {e}"
            );
        }
    }
    finalized.is_ok()
}

fuzz_target!(|data: &[u8]| {
    if data.first() == Some(&0) {
        let s = semantic();
        let mut rows = s.rows.clone();
        let mut rest = &data[1..];
        // (row, column, value) triples; value ≥ VALUES.len(): the next bytes up to a 0 as text
        while rest.len() >= 3 {
            let (r, c, v) = (rest[0] as usize, rest[1] as usize, rest[2] as usize);
            rest = &rest[3..];
            let (r, c) = (r % rows.len(), c % s.header.len());
            let value = if v < VALUES.len() {
                VALUES[v].to_string()
            } else if v < 2 * VALUES.len() {
                // another row's value of the same column
                s.rows[v % s.rows.len()][c].clone()
            } else {
                let end = rest.iter().position(|&b| b == 0).unwrap_or(rest.len());
                let t = String::from_utf8_lossy(&rest[..end]).into_owned();
                rest = &rest[(end + 1).min(rest.len())..];
                t
            };
            rows[r][c] = value;
        }
        let mut text = record(&s.header);
        for r in &rows {
            text.push_str(&record(r));
        }
        let dir = tempfile::tempdir().expect("a temp dir");
        let path = dir.path().join("results.csv");
        std::fs::write(&path, &text).expect("write");
        match read_results(&path, &s.m) {
            Ok(back) => {
                // accepted: it round-trips, field for field
                let mut want = rows.clone();
                want.sort_by_key(|f| {
                    (
                        f[0].parse::<u64>().unwrap_or(u64::MAX),
                        f[1].parse::<u64>().unwrap_or(u64::MAX),
                    )
                });
                let got: Vec<Vec<String>> = back.iter().map(|r| r.row.fields()).collect();
                assert_eq!(got, want, "accepted rows round-trip");
            }
            Err(e) => {
                let e = e.to_string();
                one_line(&e);
                assert!(e.contains("results.csv line "), "names the line: {e}");
            }
        }
        check(&s.m, &s.json, text.as_bytes());
    } else {
        let (m, json) = manifest();
        check(m, json, data);
    }
});
