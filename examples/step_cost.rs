//! A fixed stepping workload for instruction counts: the machine of the Table 1 scenario (without
//! its zero-offset errors) going back and forth along a line for a given simulated time with
//! the given settings. Under `valgrind --tool=callgrind --toggle-collect='*step_cost::run*'`
//! the count is the cost of that much simulated time in that regime.
//!
//! `cargo run --release --example step_cost -- DT_US,SUBSTEPS,ITERATIONS[,SPLIT] SIM_MS STROKE_MM [SPEED_MM_S]`
//! (no speed: the drives' limits; speed 0: at rest).

use nalgebra::Vector3;
use pcmm::scenario::parse_scenario;
use pcmm::source::true_machine;
use pcmm::twin::{Phase, Twin, TwinConfig};

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let v: Vec<f64> = a[1].split(',').map(|x| x.parse().expect("number")).collect();
    let phase = Phase {
        dt: v[0] * 1e-6,
        substeps: v[1] as usize,
        iterations: v[2] as usize,
        split: v.get(3).is_some_and(|s| *s != 0.0),
    };
    let sim: f64 = a[2].parse::<f64>().expect("SIM_MS") * 1e-3;
    let stroke: f64 = a[3].parse::<f64>().expect("STROKE_MM") * 1e-3;
    let speed: Option<f64> = a.get(4).map(|s| s.parse::<f64>().expect("SPEED") * 1e-3);
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(root.join("scenarios/paper_table1_physics.toml")).expect("scenario");
    let text = text.replace("carriage_offset_error_mm = [-0.9, 0.7, 1.1]\n", "");
    let s = parse_scenario(&text, "paper_table1_physics.toml").expect("scenario");
    let urdf = pcmm::urdf::load_urdf(&root.join("urdf/pcmm.urdf")).expect("URDF");
    let m = true_machine(&s, &urdf).expect("machine");
    let mut twin = Twin::with_controller(m, TwinConfig::default(), s.nominal).expect("twin");
    run(&mut twin, phase, sim, stroke, speed);
}

/// The workload (`--toggle-collect='*step_cost::run*'` counts it alone, without the homing).
#[inline(never)]
fn run(twin: &mut Twin, phase: Phase, sim: f64, stroke: f64, speed: Option<f64>) {
    let c = twin.commanded_tip();
    let d = Vector3::new(1.0, 1.0, -1.0).normalize() * (stroke / 2.0);
    let ends = [c + d, c - d];
    let mut next = 0;
    let t0 = twin.time();
    let wall = std::time::Instant::now();
    let mut steps = 0u64;
    while twin.time() - t0 < sim - 1e-12 {
        if speed != Some(0.0) && !twin.moving() {
            twin.start_line(&ends[next], speed, None).expect("line");
            next = 1 - next;
        }
        twin.step(phase, &mut ()).expect("step");
        steps += 1;
    }
    println!(
        "{} s simulated in {steps} steps, {:.3} s wall: {:.1} ms per simulated s",
        twin.time() - t0,
        wall.elapsed().as_secs_f64(),
        wall.elapsed().as_secs_f64() / (twin.time() - t0) * 1e3
    );
}
