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
