//! Speed of the kinematic core and of one identification (criterion).
//!
//! `cargo bench --bench kinematics`. Targets on the 2-core CI machine: FK ≤ 10 ns,
//! identification of 9 unknowns from 36 touches ≤ 50 µs. FK is measured one call at a time
//! (`fk`) and as the batch the identification and the verification use (`fk_many`, whose
//! per-pose time is the reported time divided by 1000; criterion also prints it as a rate).

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use nalgebra::Vector3;
use pcmm::identify::{Problem, SolverSettings, solve};
use pcmm::kinematics::{Params, forward, forward_many, inverse, param_jacobian};
use pcmm::scenario::{Case, Scenario, parse_scenario};
use pcmm::simulate::{rng_for, simulate_touches};

fn table3() -> Scenario {
    let text = include_str!("../scenarios/paper_table3.toml");
    parse_scenario(text, "paper_table3.toml").expect("shipped scenario")
}

fn problem(s: &Scenario, case: &Case, points_total: usize) -> Problem {
    let mut s = s.clone();
    s.points_total = Some(points_total);
    let plan = s.plan_for(case);
    let touches = simulate_touches(
        &s.truth,
        &s.stroke,
        &s.limits,
        &plan,
        s.sigma_q,
        &mut rng_for(1, 0),
    )
    .0;
    assert_eq!(touches.len(), points_total);
    Problem {
        touches,
        unknowns: case.unknowns.clone(),
        base: s.nominal_model(),
    }
}

fn bench(c: &mut Criterion) {
    let p = Params {
        rod: [0.2902, 0.2901, 0.29005],
        dq: [-0.001, 0.0008, 0.0003],
        probe: 0.02,
    };
    let tip = Vector3::new(0.03, -0.04, 0.18);
    let q = inverse(&p, &tip).unwrap();
    c.bench_function("fk", |b| b.iter(|| forward(black_box(&p), black_box(&q))));
    // 1000 poses in a cylinder of radius 100 mm, z 100-200 mm: around the centre of the
    // workspace (the verification volume itself is r ≤ 100 mm, z 120-240 mm; docs/geometry.md).
    let qs: Vec<[f64; 3]> = (0..1000)
        .map(|i| {
            let t = f64::from(i);
            let r = 0.1 * (0.5 + 0.5 * (0.61 * t).sin()).sqrt();
            let tip = Vector3::new(
                r * (0.37 * t).cos(),
                r * (0.37 * t).sin(),
                0.15 + 0.05 * (0.13 * t).sin(),
            );
            inverse(&p, &tip).unwrap()
        })
        .collect();
    let mut tips = vec![Vector3::zeros(); qs.len()];
    let mut group = c.benchmark_group("fk_many");
    group.throughput(Throughput::Elements(qs.len() as u64));
    group.bench_function("1000_poses", |b| {
        b.iter(|| forward_many(black_box(&p), black_box(&qs), &mut tips))
    });
    group.finish();
    c.bench_function("ik", |b| b.iter(|| inverse(black_box(&p), black_box(&tip))));
    c.bench_function("fk_with_param_jacobian", |b| {
        b.iter(|| param_jacobian(black_box(&p), black_box(&q)))
    });
    let s = table3();
    let p9 = problem(&s, &s.cases[0], 36);
    let p18 = problem(&s, &s.cases[3], 144);
    let settings = SolverSettings::default();
    c.bench_function("identify_9_unknowns_36_touches", |b| {
        b.iter(|| solve(black_box(&p9), &settings, &mut ()))
    });
    c.bench_function("identify_18_unknowns_144_touches", |b| {
        b.iter(|| solve(black_box(&p18), &settings, &mut ()))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
