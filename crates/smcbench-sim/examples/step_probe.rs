//! The single-run controller step (estimator, σ_M detector, law) on a recorded error
//! sequence, for counting its instructions, which unlike its time do not move with the
//! machine's load:
//!
//! ```sh
//! cargo build --release -p smcbench-sim --example step_probe
//! valgrind --tool=cachegrind --cache-sim=no target/release/examples/step_probe es-sosmc 20
//! valgrind --tool=cachegrind --cache-sim=no target/release/examples/step_probe es-sosmc 0
//! ```
//!
//! The difference of the two `I refs` over 20 × 10⁴ is the instructions per step (the
//! second run counts the setup alone). Arguments: the controller (`es-sosmc` or `tsm`) and
//! the passes over the sequence (default 20).
use smcbench_sim::{ControllerKind, Engine, ValidScenario};

fn main() {
    let mut args = std::env::args().skip(1);
    let kind = match args.next().as_deref() {
        None | Some("es-sosmc") => ControllerKind::EsSosmc,
        Some("tsm") => ControllerKind::Tsm,
        Some(other) => {
            eprintln!("step_probe: unknown controller `{other}`: es-sosmc or tsm");
            std::process::exit(2);
        }
    };
    let passes: usize = match args.next().map(|v| v.parse()) {
        None => 20,
        Some(Ok(n)) => n,
        Some(Err(e)) => {
            eprintln!("step_probe: passes: {e}");
            std::process::exit(2);
        }
    };
    let s = ValidScenario::paper_default();
    let engine = Engine::new(&s, ControllerKind::EsSosmc).expect("the default scenario runs");
    let mut trace = Vec::new();
    engine.run(1, &mut trace);
    let errors: Vec<f64> = trace.iter().map(|q| q.x_meas - s.reference).collect();
    let mut ctl = kind
        .control_loop(s.parts())
        .expect("the default controller builds");
    let mut acc = 0.0;
    for _ in 0..passes {
        ctl.reset();
        for &e in &errors {
            acc += ctl.update(std::hint::black_box(e)).u_sm;
        }
    }
    println!("{} steps, sum of u_sm {acc}", passes * errors.len());
}
