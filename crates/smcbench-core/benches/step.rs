//! One ES-SOSMC step including velocity estimation and σ_M detection.
#![allow(missing_docs)]

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use smcbench_core::{
    AnyController, ControlLoop, EsSosmc, EsSosmcParams, EstimatorParams, Surface, Tsm, TsmParams,
};

fn signal(k: u32) -> f64 {
    // a decaying oscillation around the target plus a deterministic ±40 µm pseudo-noise
    let t = k as f64 * 1e-4;
    let noise = ((k.wrapping_mul(2_654_435_761) >> 16) as f64 / 65_536.0 - 0.5) * 8e-5;
    -0.015 * (-5.0 * t).exp() * (300.0 * t).cos() + noise
}

fn bench(c: &mut Criterion) {
    let surface = Surface::terminal(1.2, 0.538, 3.28, 0.8).unwrap();
    let xs: Vec<f64> = (0..10_000).map(signal).collect();
    let mut es = ControlLoop::new(
        EstimatorParams::default(),
        AnyController::EsSosmc(EsSosmc::new(EsSosmcParams::default(), surface).unwrap()),
    )
    .unwrap();
    let mut tsm = ControlLoop::new(
        EstimatorParams::default(),
        AnyController::Tsm(Tsm::new(TsmParams::default(), surface).unwrap()),
    )
    .unwrap();
    let mut i = 0usize;
    c.bench_function("es_sosmc_step", |b| {
        b.iter(|| {
            i = (i + 1) % xs.len();
            black_box(es.update(black_box(xs[i])))
        })
    });
    c.bench_function("tsm_step", |b| {
        b.iter(|| {
            i = (i + 1) % xs.len();
            black_box(tsm.update(black_box(xs[i])))
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
