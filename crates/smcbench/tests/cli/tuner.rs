//! `smcbench tuner`, tested as a user runs it (the page itself is driven in headless
//! Chromium by .ci/tuner-test.py).

use crate::common::*;

#[test]
fn tuner_writes_one_self_contained_page_with_the_scenario_and_the_module() {
    let dir = tempfile::tempdir().unwrap();
    let o = run_in(
        dir.path(),
        &[
            "tuner",
            "--scenario",
            concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/../../scenarios/double-integrator.toml"
            ),
            "--out",
            "smcbench-out/pages/t.html",
        ],
    );
    // the missing folders of --out are made, as a directory output makes its own
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).starts_with("wrote smcbench-out/pages/t.html"));
    let page = std::fs::read_to_string(dir.path().join("smcbench-out/pages/t.html")).unwrap();
    // no placeholder left, nothing loaded from elsewhere
    assert!(!page.contains("__"), "a placeholder is left");
    for external in ["src=\"http", "href=\"http", "<link", "import(", "fetch("] {
        assert!(!page.contains(external), "{external}");
    }
    // the scenario is the file's, as a JSON string in the script
    assert!(page.contains("name = \\\"double-integrator\\\""));
    // the module: base64 of a wasm binary (magic \0asm)
    let start = page.find("const WASM = \"").unwrap() + 14;
    assert!(page[start..].starts_with("AGFzbQ"));
}

#[test]
fn tuner_refuses_a_scenario_the_page_cannot_run() {
    let dir = tempfile::tempdir().unwrap();
    let o = run_in(
        dir.path(),
        &["tuner", "--set", "duration=1000", "--out", "t.html"],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("the tuner runs at most"),
        "{}",
        stderr(&o)
    );
    assert!(!dir.path().join("t.html").exists());
    let o = run_in(dir.path(), &["tuner", "--set", "plant.mass=-1"]);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(
        stderr(&o).trim(),
        "smcbench: error: --set: plant.mass = -1 is out of range: allowed (0, inf)"
    );
}

/// The page's tables are the library's, not hand-kept copies that drift: every field is a key
/// the engine reports back (and every reported key has a field), the controller list and its
/// colours are the built-in kinds, the plant selector's choices are the plant kinds, and each
/// plant's group holds exactly its section's keys.
#[test]
fn the_pages_tables_are_the_librarys() {
    let page = include_str!("../../assets/tuner.html");
    let block = |start: &str, end: &str| {
        let i = page
            .find(start)
            .unwrap_or_else(|| panic!("{start} not in the page"));
        let j = i + page[i..].find(end).unwrap();
        &page[i..j]
    };
    let quoted = |text: &str| -> Vec<String> {
        text.split('"')
            .skip(1)
            .step_by(2)
            .map(str::to_string)
            .collect()
    };
    // GROUPS: a field is a line `  ["key","label",…`
    let groups = block("const GROUPS = [", "\nconst $ =");
    let mut fields = Vec::new();
    let mut by_plant: std::collections::BTreeMap<String, Vec<String>> = Default::default();
    let mut current = Vec::new();
    for line in groups.lines() {
        if let Some(rest) = line.strip_prefix("  [\"") {
            current.push(rest.split('"').next().unwrap().to_string());
        }
        if line.starts_with(" [\"") {
            current.clear();
        }
        // a group's last line closes it, with its plant kind when it has one
        if line.contains("]]") {
            fields.extend(current.iter().cloned());
            if let Some(kind) = line
                .rsplit("]], \"")
                .next()
                .filter(|_| line.contains("]], \""))
            {
                by_plant.insert(
                    kind.trim_end_matches(['"', ']', ',']).to_string(),
                    current.clone(),
                );
            }
            current.clear();
        }
    }
    let mut page_keys = fields.clone();
    page_keys.sort();
    let mut engine_keys: Vec<String> = smcbench_wasm::SCENARIO_KEYS
        .iter()
        .map(|k| k.to_string())
        .collect();
    engine_keys.sort();
    assert_eq!(
        page_keys, engine_keys,
        "the page's fields and the keys the engine reports"
    );
    let kinds: Vec<String> = smcbench_sim::ControllerKind::ALL
        .iter()
        .map(|k| k.name().to_string())
        .collect();
    let listed: Vec<String> = quoted(block("const KINDS = ", ";\n"))
        .into_iter()
        .step_by(2)
        .collect();
    assert_eq!(listed, kinds, "KINDS");
    let mut colored: Vec<String> = quoted(block("const COLORS = ", ";\n"))
        .into_iter()
        .step_by(2)
        .collect();
    colored.sort();
    let mut sorted = kinds.clone();
    sorted.sort();
    assert_eq!(colored, sorted, "COLORS");
    // the plant selector and each kind's group
    let selector = groups
        .lines()
        .find(|l| l.contains("[\"plant.kind\""))
        .expect("a plant selector");
    let choices: Vec<String> = quoted(&selector[selector.rfind('[').unwrap()..]);
    let plants: Vec<String> = smcbench_sim::plants::PlantKind::ALL
        .iter()
        .map(|k| k.name().to_string())
        .collect();
    assert_eq!(choices, plants, "the plant selector");
    for kind in smcbench_sim::plants::PlantKind::ALL {
        let group = by_plant
            .get(kind.name())
            .unwrap_or_else(|| panic!("no group for {}", kind.name()));
        if kind.is_voice_coil() {
            assert!(group.iter().all(|k| k.starts_with("plant.")), "{group:?}");
        } else {
            let section: Vec<String> = kind
                .section_units()
                .iter()
                .map(|(k, _)| k.to_string())
                .collect();
            assert_eq!(group, &section, "{}'s group", kind.name());
        }
    }
}
