//! TOML scenario text plus up to three `--set` overrides through `Scenario::from_toml`.
//! Input: the TOML text, then NUL-separated overrides. Invariants: no panic; an error is one
//! non-empty line; an accepted scenario validates to itself and loads back identical from
//! both of its TOML forms (`to_toml`, `to_annotated_toml`).
#![no_main]

use libfuzzer_sys::fuzz_target;
use smcbench_sim::Scenario;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let mut parts = text.split('\0');
    let toml = parts.next().unwrap_or_default();
    let overrides: Vec<String> = parts.take(3).map(String::from).collect();
    match Scenario::from_toml(toml, "fuzz.toml", &overrides) {
        Ok(v) => {
            let s = v.clone().into_inner();
            assert_eq!(
                s.validate().as_ref(),
                Ok(&v),
                "an accepted scenario validates"
            );
            let back = Scenario::from_toml(&s.to_toml(), "to_toml", &[])
                .unwrap_or_else(|e| panic!("to_toml loads back: {e}\n{}", s.to_toml()));
            assert_eq!(back, v, "to_toml round-trips");
            let annotated = s.to_annotated_toml();
            let back = Scenario::from_toml(&annotated, "annotated", &[])
                .unwrap_or_else(|e| panic!("to_annotated_toml loads back: {e}\n{annotated}"));
            assert_eq!(back, v, "to_annotated_toml round-trips");
        }
        Err(e) => {
            let m = e.to_string();
            assert!(!m.is_empty() && !m.contains('\n'), "one line: {m:?}");
        }
    }
});
