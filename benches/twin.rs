//! Cost of the physics twin (criterion): one step in transit and one fine step (the default
//! settings of [`TwinConfig`]), and one move of ~20 mm + settle. `cargo bench --bench twin`.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::Vector3;
use pcmm::twin::{Twin, TwinConfig};

fn twin() -> Twin {
    let m = pcmm::mechanism::standard::pcmm(&pcmm::mechanism::standard::StandardGeometry::default())
        .expect("the shipped machine");
    Twin::new(m, TwinConfig::default()).expect("twin")
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("twin");
    g.sample_size(10);
    let mut t = twin();
    let cfg = *t.config();
    g.bench_function("step_transit", |b| {
        b.iter(|| t.step(black_box(cfg.transit), &mut ()).unwrap())
    });
    g.bench_function("step_fine", |b| {
        b.iter(|| t.step(black_box(cfg.fine), &mut ()).unwrap())
    });
    let mut t = twin();
    let a = Vector3::new(0.01, 0.0, 0.16);
    let bpt = Vector3::new(-0.01, 0.0, 0.16);
    let mut flip = false;
    g.bench_function("move_20mm_and_settle", |b| {
        b.iter(|| {
            flip = !flip;
            t.move_to(if flip { &a } else { &bpt }, &mut ()).unwrap()
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
