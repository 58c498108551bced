//! The 1 s default run (noise on) per controller, without trace.
#![allow(missing_docs)]

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use smcbench_sim::{ControllerKind, Engine, ValidScenario};

fn bench(c: &mut Criterion) {
    let s = ValidScenario::paper_default();
    for kind in [ControllerKind::EsSosmc, ControllerKind::Tsm] {
        let e = Engine::new(&s, kind).unwrap();
        let mut seed = 0u64;
        c.bench_function(&format!("default_run_1s_{}", kind.name()), |b| {
            b.iter(|| {
                seed += 1;
                black_box(e.run(black_box(seed), &mut ()))
            })
        });
    }
}

/// 8 runs of the default scenario in the batched engine (SIMD lanes), per batch.
fn batched(c: &mut Criterion) {
    let s = ValidScenario::paper_default();
    let e = Engine::new(&s, ControllerKind::EsSosmc).unwrap();
    let mut seed = 0u64;
    c.bench_function("default_run_1s_es-sosmc_batch_of_8", |b| {
        b.iter(|| {
            seed += 8;
            let seeds: Vec<u64> = (seed..seed + 8).collect();
            black_box(e.run_many(black_box(&seeds)))
        })
    });
}

criterion_group!(benches, bench, batched);
criterion_main!(benches);
