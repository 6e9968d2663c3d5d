//! Wall time of one PtMeas on the physics machine that `pcmm serve` drives, against one touch
//! of the probing cycle on the same twin (criterion). The machine is the one of
//! `scenarios/paper_table1_physics.toml` (true rods, Δq, 10 µm backlash, 8/4 µm clearance,
//! TP20-class probe); the point the top of its sphere where the controller believes it, probed
//! straight down with the scenario's cycle settings (pre-hit / Approach 3 mm, search 3 mm past
//! the contact, 5 mm/s at 250 mm/s², the tool's limit).
//!
//! - `ptmeas_vs_touch/ptmeas`: `Machine::ptmeas` from its approach point, Retract < 0 (back to
//!   the approach point, as the cycle retracts to its pre-hit point): the positioning check, the
//!   cycle's touch, the latch through the model, the session's samples;
//! - `ptmeas_vs_touch/cycle_touch`: `Cycle::touch` of the same planned point from its pre-hit
//!   point on a twin built as a physics run builds it.
//!
//! PtMeas must cost no more than the touch (docs/ippdme.md has the figures).
//! `cargo bench --bench ippdme`

use std::sync::atomic::AtomicBool;

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::Vector3;
use pcmm::cycle::{Cycle, CycleSettings, Probed};
use pcmm::ippdme::{Motion, MoveSample, Probing, prepare};
use pcmm::plan::PlannedPoint;
use pcmm::probe::{ArtifactStand, obstacles, probe_parts};
use pcmm::scenario::load_scenario;
use pcmm::source::PhysicsSource;
use pcmm::twin::{Twin, TwinConfig};

fn root(p: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(p)
}

const SCENARIO: &str = "scenarios/paper_table1_physics.toml";
/// The tool's acceleration limit (m/s²): PtMeasPar.Accel at most.
const ACCEL: f64 = 0.25;

fn bench(c: &mut Criterion) {
    let s = load_scenario(&root(SCENARIO)).expect("shipped scenario");
    let a = &s.artifacts[0];
    let r = s.ball_radius;
    let nominal = a.nominal_center + Vector3::z() * a.radius;
    let settings = CycleSettings {
        probing_accel: ACCEL.min(s.cycle.probing_accel),
        ..s.cycle
    };

    // The served machine, homed, at its approach point.
    let mut m = prepare(&root(SCENARIO), None, None).expect("machine").machine;
    let never = AtomicBool::new(false);
    let mut quiet = |_: &MoveSample| {};
    m.home(&mut quiet, &never).expect("home");
    let positioning = Motion {
        speed: 0.025,
        accel: ACCEL,
    };
    let approach = nominal + Vector3::z() * (settings.prehit + r);
    m.goto(&(approach + Vector3::z() * 0.01), positioning, &mut quiet, &never)
        .expect("above");
    m.goto(&approach, positioning, &mut quiet, &never)
        .expect("approach");
    let probing = Probing {
        approach: settings.prehit,
        search: settings.search - r,
        retract: -1.0,
        probing: Motion {
            speed: settings.probing_speed,
            accel: settings.probing_accel,
        },
        positioning,
    };

    // The cycle on a twin of the same scenario, at its pre-hit point.
    let urdf = s.load_machine().expect("URDF");
    let source = PhysicsSource::with_machine(&s, &urdf, TwinConfig::default()).expect("twin");
    let mech = source.machine().clone();
    let vl = mech.virtual_link().expect("virtual link");
    let parts = probe_parts(&mech, vl.tip, mech.probe.as_ref().map(|p| p.ball));
    let stands: Vec<_> = s.artifacts.iter().map(|a| a.stand).collect();
    let believed: Vec<_> = s
        .artifacts
        .iter()
        .map(|a| ArtifactStand {
            center: a.nominal_center,
            ..a.stand
        })
        .collect();
    let (real, planned) = (obstacles(&stands), obstacles(&believed));
    let mut twin = Twin::with_controller(mech, TwinConfig::default(), s.nominal).expect("twin");
    twin.home(&mut ()).expect("home");
    let point = PlannedPoint {
        sphere: 0,
        normal: Vector3::z(),
        tip: nominal + Vector3::z() * r,
        direction: -Vector3::z(),
    };
    let draws = [0.0];
    for to in [approach + Vector3::z() * 0.01, approach] {
        twin.start_line(&to, None, None).expect("move");
        while twin.moving() {
            let transit = twin.config().transit;
            twin.step(transit, &mut ()).expect("step");
        }
    }

    let mut g = c.benchmark_group("ptmeas_vs_touch");
    g.sample_size(20);
    g.measurement_time(std::time::Duration::from_secs(20));
    g.bench_function("ptmeas", |b| {
        b.iter(|| {
            m.ptmeas(&nominal, Some(Vector3::z()), &probing, &mut quiet, &never)
                .expect("a point")
        });
    });
    g.bench_function("cycle_touch", |b| {
        b.iter(|| {
            let mut cycle = Cycle {
                twin: &mut twin,
                probe: *source.probe(),
                parts: &parts,
                obstacles: &real,
                planned_obstacles: &planned,
                settings,
                draws: &draws,
            };
            let p = cycle.touch(0, &point, &mut ()).expect("twin");
            assert!(matches!(p, Probed::Touch(_)), "{p:?}");
        });
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
