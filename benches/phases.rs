//! Wall time per simulated second of the physics twin in each stepping regime of a touch
//! (criterion): every iteration simulates 1 ms, so criterion's time per iteration in µs reads
//! as milliseconds of wall per simulated second. The machine is the one of
//! `scenarios/paper_table1_physics.toml` (true rods, 10 µm backlash on every screw, 8/4 µm
//! clearance in the six effector joints), without the zero-offset errors.
//!
//! - `move`: coordinated line moves of 20 mm back and forth at the drives' limits with the
//!   transit settings (the cycle's moves, and its stops and retracts, which step transit too);
//! - `approach_transit`: line moves at the probing speed (5 mm/s) with the transit settings
//!   (an approach until `CycleSettings::fine_distance` before the contact);
//! - `approach`: the same with the approach settings (from there to the fine steps);
//! - `fine`: the same with the fine settings split, each substep a rapier step of its own,
//!   and a contact force of 0.1 N on the tip re-evaluated before every substep (the approach
//!   from ~10 µm before the contact to the trigger);
//! - `settle`: the fine settings unsplit at rest (homing, `Twin::settle`, `pcmm twin check`).
//!
//! `cargo bench --bench phases`

use std::time::{Duration, Instant};

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::Vector3;
use pcmm::scenario::parse_scenario;
use pcmm::source::true_machine;
use pcmm::twin::{Phase, Twin, TwinConfig};

fn twin() -> Twin {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(root.join("scenarios/paper_table1_physics.toml")).expect("scenario");
    let text = text.replace("carriage_offset_error_mm = [-0.9, 0.7, 1.1]\n", "");
    let s = parse_scenario(&text, "paper_table1_physics.toml").expect("scenario");
    let urdf = pcmm::urdf::load_urdf(&root.join("urdf/pcmm.urdf")).expect("URDF");
    let m = true_machine(&s, &urdf).expect("machine");
    Twin::with_controller(m, TwinConfig::default(), s.nominal).expect("twin")
}

/// A twin going back and forth between two points `stroke` apart at `speed` (m/s; `None`: the
/// drives' limits), stepped with `phase` and the tip force `force` (N, along −z).
struct Regime {
    twin: Twin,
    phase: Phase,
    ends: [Vector3<f64>; 2],
    next: usize,
    speed: Option<f64>,
    force: f64,
}

impl Regime {
    fn new(phase: Phase, stroke: f64, speed: Option<f64>, force: f64) -> Self {
        let twin = twin();
        let c = twin.commanded_tip();
        let d = Vector3::new(1.0, 1.0, -1.0).normalize() * (stroke / 2.0);
        Self {
            twin,
            phase,
            ends: [c + d, c - d],
            next: 0,
            speed,
            force,
        }
    }

    /// Simulate 1 ms.
    fn run_1ms(&mut self) {
        let t_end = self.twin.time() + 1e-3 - 1e-12;
        while self.twin.time() < t_end {
            if self.speed.is_some_and(|v| v == 0.0) {
                // At rest.
            } else if !self.twin.moving() {
                self.twin
                    .start_line(&self.ends[self.next], self.speed, None)
                    .expect("line");
                self.next = 1 - self.next;
            }
            let f = Vector3::new(0.0, 0.0, -self.force);
            self.twin
                .step_with(self.phase, &mut (), &mut |_| f)
                .expect("step");
        }
    }
}

fn bench(c: &mut Criterion) {
    let cfg = TwinConfig::default();
    let mut contact = cfg.fine;
    contact.split = true;
    let mut fine = cfg.fine;
    fine.split = false;
    let regimes = [
        ("move", cfg.transit, 20e-3, None, 0.0),
        ("approach_transit", cfg.transit, 1e-3, Some(5e-3), 0.0),
        ("approach", cfg.approach, 1e-3, Some(5e-3), 0.0),
        ("fine", contact, 1e-3, Some(5e-3), 0.1),
        ("settle", fine, 0.0, Some(0.0), 0.0),
    ];
    let mut g = c.benchmark_group("wall_per_simulated_ms");
    g.sample_size(10);
    g.warm_up_time(Duration::from_secs(1));
    g.measurement_time(Duration::from_secs(5));
    for (name, phase, stroke, speed, force) in regimes {
        let mut r = Regime::new(phase, stroke, speed, force);
        g.bench_function(name, |b| {
            b.iter_custom(|iters| {
                let t = Instant::now();
                for _ in 0..iters {
                    r.run_1ms();
                }
                t.elapsed()
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
