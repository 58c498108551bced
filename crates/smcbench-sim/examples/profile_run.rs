//! Runs the default scenario many times, for profilers:
//! `cargo run --release -p smcbench-sim --example profile_run -- 500`.
use smcbench_sim::{ControllerKind, Engine, ValidScenario};

fn main() {
    let n: u64 = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(200);
    let e = Engine::new(&ValidScenario::paper_default(), ControllerKind::EsSosmc)
        .expect("default scenario is valid");
    let t = std::time::Instant::now();
    let mut energy = 0.0;
    for seed in 0..n {
        energy += e.run(seed, &mut ()).energy;
    }
    let ms = t.elapsed().as_secs_f64() * 1e3 / n as f64;
    println!(
        "{n} runs, {ms:.3} ms per run, mean energy {:.6}",
        energy / n as f64
    );
}
