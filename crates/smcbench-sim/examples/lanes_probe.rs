//! Single-run time and batched throughput on one thread (a quick probe; `smcbench bench`
//! is the full measurement).
use smcbench_sim::{ControllerKind, Engine, ValidScenario};
use std::time::Instant;

fn main() {
    let s = ValidScenario::paper_default();
    let e = Engine::new(&s, ControllerKind::EsSosmc).unwrap();
    e.run(0, &mut ());
    let t = Instant::now();
    for q in 0..50 {
        std::hint::black_box(e.run(q, &mut ()));
    }
    println!(
        "single: {:.3} ms/run",
        t.elapsed().as_secs_f64() * 1e3 / 50.0
    );
    let seeds: Vec<u64> = (0..400).collect();
    let t = Instant::now();
    std::hint::black_box(e.run_many(&seeds));
    println!(
        "batched ({}): {:.0} runs/s on one thread",
        smcbench_sim::batch::instruction_set(),
        400.0 / t.elapsed().as_secs_f64()
    );
}

#[allow(dead_code)]
fn parts() {}
