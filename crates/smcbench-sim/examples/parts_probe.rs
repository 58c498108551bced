//! Cost of the parts of a sample (probe).
use smcbench_sim::metrics::Accumulator;
use smcbench_sim::sensor::{RandomForce, Sensor};
use smcbench_sim::{ControllerKind, Engine, ValidScenario};
use std::hint::black_box;
use std::time::Instant;

fn main() {
    let s = ValidScenario::paper_default();
    let e = Engine::new(&s, ControllerKind::EsSosmc).unwrap();
    let mut trace = Vec::new();
    e.run(1, &mut trace);
    let n = trace.len();
    let reps = 100;
    let mut ctl = ControllerKind::EsSosmc.control_loop(s.parts()).unwrap();
    let t = Instant::now();
    let mut acc = 0.0;
    for _ in 0..reps {
        ctl.reset();
        for q in &trace {
            acc += ctl.update(black_box(q.x_meas - 0.015)).u_sm;
        }
    }
    black_box(acc);
    println!(
        "controller: {:.1} ns",
        t.elapsed().as_secs_f64() * 1e9 / (reps * n) as f64
    );
    let mut sensor = Sensor::new(&s, 1);
    let mut rf = RandomForce::new(&s, 1);
    let t = Instant::now();
    for _ in 0..reps {
        for q in &trace {
            acc += sensor.measure(black_box(q.x)) + rf.next_force();
        }
    }
    black_box(acc);
    println!(
        "sensor+force: {:.1} ns",
        t.elapsed().as_secs_f64() * 1e9 / (reps * n) as f64
    );
    let t = Instant::now();
    for _ in 0..reps {
        let mut a = Accumulator::new(n as u64, 1e4, 0.015, 1.5e-4, 0.5, 10.0);
        for (k, q) in trace.iter().enumerate() {
            a.push(
                k as u64,
                q.x,
                q.xdot,
                q.x_meas,
                q.u_sm,
                q.u,
                q.sigma_m_updated,
                true,
            );
        }
        black_box(&a);
    }
    println!(
        "accumulator push: {:.1} ns",
        t.elapsed().as_secs_f64() * 1e9 / (reps * n) as f64
    );
    let t = Instant::now();
    for _ in 0..reps {
        let a = Accumulator::new(n as u64, 1e4, 0.015, 1.5e-4, 0.5, 10.0);
        black_box(a.finish(1e4));
    }
    println!(
        "accumulator finish (FFT): {:.1} us/run",
        t.elapsed().as_secs_f64() * 1e6 / reps as f64
    );
}
