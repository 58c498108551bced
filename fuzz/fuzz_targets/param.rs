//! `--param` specs (one a line, up to four) through `Param::parse` and `SweepDef::new` on the
//! default scenario. Invariants: no panic; errors are one non-empty line; an accepted grid
//! passes `check`, has `cells` = the product of the value counts, survives a manifest
//! round trip, and its first and last cells either validate or fail with a one-line error.
#![no_main]

use libfuzzer_sys::fuzz_target;
use smcbench_analysis::sweep::{Manifest, Param, SweepDef};
use smcbench_sim::ValidScenario;

fn one_line(m: &str) {
    assert!(!m.is_empty() && !m.contains('\n'), "one line: {m:?}");
}

fuzz_target!(|data: &[u8]| {
    let Some((&seeds, rest)) = data.split_first() else {
        return;
    };
    let Ok(text) = std::str::from_utf8(rest) else {
        return;
    };
    let mut params = Vec::new();
    for spec in text.split('\n').take(4) {
        match Param::parse(spec) {
            Ok(p) => {
                assert!(!p.values.is_empty(), "a parsed param has values: {spec:?}");
                params.push(p);
            }
            Err(e) => return one_line(&e.to_string()),
        }
    }
    let scenario = ValidScenario::paper_default();
    match SweepDef::new(&scenario, params, u64::from(seeds % 5)) {
        Ok(def) => {
            def.check().expect("a made grid checks");
            let cells: u64 = def.params.iter().map(|p| p.values.len() as u64).product();
            assert_eq!(def.cells(), cells);
            let m = Manifest::new(&def, None);
            let json = serde_json::to_string(&m).expect("a manifest serializes");
            let back: Manifest = serde_json::from_str(&json).expect("a manifest loads back");
            assert_eq!(back.sweep, def, "the manifest round-trips");
            back.sweep.check().expect("a loaded grid checks");
            for cell in [0, cells - 1] {
                if let Err(e) = def.cell_scenario(cell) {
                    one_line(&e.to_string());
                }
            }
        }
        Err(e) => one_line(&e.to_string()),
    }
});
