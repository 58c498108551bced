//! Fuzzed bytes as `results.csv` beside a valid `manifest.json` (2 cells x 2 seeds), through
//! `finalize` and `merge`. Invariants: no panic; errors are one non-empty line; when accepted,
//! every cell has every seed once, and merge agrees.
#![no_main]

use std::sync::OnceLock;

use libfuzzer_sys::fuzz_target;
use smcbench_analysis::sweep::{finalize, merge, Manifest, Param, SweepDef};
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

fn one_line(m: &str) {
    assert!(!m.is_empty() && !m.contains('\n'), "one line: {m:?}");
}

fuzz_target!(|data: &[u8]| {
    let (m, json) = manifest();
    let dir = tempfile::tempdir().expect("a temp dir");
    let d = dir.path();
    std::fs::write(d.join("manifest.json"), json).expect("write");
    std::fs::write(d.join("results.csv"), data).expect("write");
    let finalized = finalize(d, m);
    match &finalized {
        Ok(cells) => {
            assert_eq!(cells.len() as u64, m.cells);
            for c in cells {
                assert_eq!(c.runs, m.sweep.seeds, "cell {} has every seed", c.cell);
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
});
