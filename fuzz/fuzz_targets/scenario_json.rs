//! JSON scenario (or summary) text through `Scenario::from_json`. Invariants: no panic; an
//! error is one non-empty line; an accepted scenario validates to itself and loads back
//! identical from its JSON and TOML forms.
#![no_main]

use libfuzzer_sys::fuzz_target;
use smcbench_sim::Scenario;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    match Scenario::from_json(text, "fuzz.json", &[]) {
        Ok(v) => {
            let s = v.clone().into_inner();
            assert_eq!(
                s.validate().as_ref(),
                Ok(&v),
                "an accepted scenario validates"
            );
            let json = serde_json::to_string(&s).expect("a scenario serializes to JSON");
            let back = Scenario::from_json(&json, "json", &[])
                .unwrap_or_else(|e| panic!("JSON loads back: {e}\n{json}"));
            assert_eq!(back, v, "JSON round-trips");
            let back = Scenario::from_toml(&s.to_toml(), "to_toml", &[])
                .unwrap_or_else(|e| panic!("to_toml loads back: {e}\n{}", s.to_toml()));
            assert_eq!(back, v, "TOML round-trips");
        }
        Err(e) => {
            let m = e.to_string();
            assert!(!m.is_empty() && !m.contains('\n'), "one line: {m:?}");
        }
    }
});
