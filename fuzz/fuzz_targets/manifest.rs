//! Fuzzed bytes as `manifest.json` beside an empty `results.csv`, through `merge` (which
//! reads, checks and re-derives every manifest it is given). Invariants: no panic, no hang,
//! bounded memory; an error is one non-empty line; an accepted manifest describes a grid
//! that checks, with the counts its definition gives.
#![no_main]

use libfuzzer_sys::fuzz_target;
use smcbench_analysis::sweep::{merge, Manifest};

fuzz_target!(|data: &[u8]| {
    let dir = tempfile::tempdir().expect("a temp dir");
    let d = dir.path();
    std::fs::write(d.join("manifest.json"), data).expect("write");
    std::fs::write(d.join("results.csv"), b"").expect("write");
    match merge(&[d], &d.join("merged")) {
        Ok(r) => {
            let m: &Manifest = &r.manifest;
            m.sweep.check().expect("a merged grid checks");
            assert_eq!(m.cells, m.sweep.cells());
            assert_eq!(m.items_total, m.sweep.items());
            assert_eq!(r.cells.len() as u64, m.cells);
        }
        Err(e) => {
            let m = e.to_string();
            assert!(!m.is_empty() && !m.contains('\n'), "one line: {m:?}");
        }
    }
});
