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

criterion_group!(benches, bench);
criterion_main!(benches);
