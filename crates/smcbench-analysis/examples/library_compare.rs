//! The paper's benchmark through the library: TSM against ES-SOSMC on the embedded default
//! scenario (the paper's Section IV) over 8 seeds, with the robustness variants; prints the
//! report's JSON, the same object as `smcbench compare --seeds 8 --json`.
//!
//! `cargo run --release -p smcbench-analysis --example library_compare`

use smcbench_analysis::compare::{compare, CompareOptions};
use smcbench_sim::{ControllerKind, ValidScenario};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let scenario = ValidScenario::paper_default();
    let controllers = [ControllerKind::Tsm.into(), ControllerKind::EsSosmc.into()];
    let opts = CompareOptions {
        seeds: 8,
        traces: false, // no figures here: keep no trace
        ..CompareOptions::default()
    };
    let report = compare(&scenario, &controllers, &opts)?;
    println!("{}", serde_json::to_string_pretty(&report.summary)?);
    Ok(())
}
