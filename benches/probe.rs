//! Cost of the probing cycle on the physics twin (criterion), in touches per second on one core:
//! the paper's Table 1 plan (36 points on the upper 60° cap of a 1-inch sphere) at the twin's
//! default settings (those `pcmm twin check` shows hold the tip within 50 nm of the analytic
//! model), each iteration a whole run of the plan on a new twin (build, homing, moves, approaches,
//! triggers, latches).
//!
//! - `table1_plan/prehit_0.5mm`: the machine of `scenarios/paper_table1_physics.toml` (true rods,
//!   10 µm backlash, 8/4 µm clearance, TP20-class probe) with its sphere where the controller
//!   expects it (no zero-offset error, the sphere where it is believed), so the default 0.5 mm
//!   pre-hit distance serves;
//! - `table1_plan/prehit_3mm`: the scenario as it was shipped before it located its sphere
//!   (this benchmark was `table1_plan/scenario` then): its ~1 mm zero-offset errors and the
//!   roughly known sphere need the approaches to start 3 mm out and search 3 mm past the
//!   expected contact;
//! - `table1_plan/located`: the scenario as shipped: the sphere located first (5 touches from
//!   3 mm out, `[cycle] locate`), then the plan from the located centre with the default
//!   0.5 mm pre-hit. Its throughput counts the plan's 36 touches; the time includes the
//!   location's 5.
//!
//! `cargo bench --bench probe`

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use pcmm::mechanism::Mechanism;
use pcmm::scenario::{Scenario, parse_scenario};
use pcmm::source::{PhysicsSource, TouchSource};
use pcmm::twin::TwinConfig;

fn root(p: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(p)
}

fn scenario(edit: impl Fn(String) -> String) -> Scenario {
    let text =
        std::fs::read_to_string(root("scenarios/paper_table1_physics.toml")).expect("shipped scenario");
    parse_scenario(&edit(text), "paper_table1_physics.toml").expect("valid scenario")
}

/// One run of the first case's plan on a new twin; the number of touches made.
fn touches(s: &Scenario, m: &Mechanism) -> usize {
    let source = PhysicsSource::with_machine(s, m, TwinConfig::default()).expect("twin");
    let plan = s.plan_for(&s.cases[0]);
    let measured = source.measure(s, &plan, 0).expect("cycle");
    assert!(measured.misses.is_empty(), "{:?}", measured.misses);
    assert!(
        measured.locations.iter().all(|l| l.located.is_some()),
        "{:?}",
        measured.locations
    );
    measured.touches.len()
}

fn bench(c: &mut Criterion) {
    let m = pcmm::mechanism::standard::pcmm(&pcmm::mechanism::standard::StandardGeometry::default())
        .expect("the shipped machine");
    let located = "locate = true\nlocate_prehit_mm = 3.0\nlocate_search_mm = 3.0\n";
    let near = scenario(|t| {
        t.replace("carriage_offset_error_mm = [-0.9, 0.7, 1.1]\n", "")
            .replace("nominal_center_mm = [-4.2, -26.6, 114.0]\n", "")
            .replace(located, "")
    });
    let generous = scenario(|t| t.replace(located, "prehit_mm = 3.0\nsearch_mm = 3.0\n"));
    let shipped = scenario(|t| t);
    assert_eq!(near.cycle, pcmm::cycle::CycleSettings::default(), "default cycle");
    assert!(near.locate.is_none() && generous.locate.is_none() && shipped.locate.is_some());
    assert_eq!(generous.cycle.prehit, 3e-3);
    assert_eq!(shipped.cycle, near.cycle);
    let mut g = c.benchmark_group("table1_plan");
    g.sample_size(10);
    g.warm_up_time(std::time::Duration::from_secs(1));
    g.measurement_time(std::time::Duration::from_secs(40));
    g.throughput(Throughput::Elements(36));
    g.bench_function("prehit_0.5mm", |b| b.iter(|| assert_eq!(touches(&near, &m), 36)));
    g.bench_function("prehit_3mm", |b| {
        b.iter(|| assert_eq!(touches(&generous, &m), 36))
    });
    g.bench_function("located", |b| b.iter(|| assert_eq!(touches(&shipped, &m), 36)));
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
