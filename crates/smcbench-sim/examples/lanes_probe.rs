//! Single-run time and batched throughput on one thread, for profiling the batched engine:
//! `cargo run --release -p smcbench-sim --example lanes_probe [-- RUNS]` (`smcbench bench`
//! is the full measurement).
use std::time::Instant;

use smcbench_sim::{ControllerKind, Engine, ValidScenario};

fn main() {
    let runs: u64 = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(800);
    let s = ValidScenario::paper_default();
    let e = Engine::new(&s, ControllerKind::EsSosmc).unwrap();
    e.run(0, &mut ());
    let t = Instant::now();
    for q in 0..20 {
        std::hint::black_box(e.run(q, &mut ()));
    }
    println!(
        "single: {:.3} ms/run",
        t.elapsed().as_secs_f64() * 1e3 / 20.0
    );
    let seeds: Vec<u64> = (0..runs).collect();
    let t = Instant::now();
    std::hint::black_box(e.run_many(&seeds));
    let dt = t.elapsed().as_secs_f64();
    println!(
        "batched ({}): {:.0} runs/s on one thread, {:.1} ns per lane-sample",
        smcbench_sim::batch::instruction_set(),
        runs as f64 / dt,
        dt * 1e9 / (runs * s.samples()) as f64
    );
}
