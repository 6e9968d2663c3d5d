//! The cost of a touch on the physics twin, per stage of the probing cycle: simulated time,
//! twin steps, rapier steps and solver substeps, wall time, and wall per simulated second and
//! per substep (the wall figures are this thread's CPU time). The source of the cost model in docs/twin.md ("Cost of a touch").
//!
//! `cargo run --release --example touch_cost -- [near|shipped] [POINTS] [noff|old]`
//!
//! - `near` (default): the machine of `scenarios/paper_table1_physics.toml` (true rods, 10 µm
//!   backlash, 8/4 µm clearance, TP20-class probe) with its sphere where the controller expects
//!   it and the default cycle (0.5 mm pre-hit), as `table1_plan/prehit_0.5mm` of
//!   `cargo bench --bench probe`;
//! - `shipped`: the scenario as shipped (Δq uncalibrated, 3 mm pre-hit and search).
//!
//! `POINTS` (default 36) runs the first points of the plan only (a short workload for
//! `valgrind --tool=callgrind`); `noff` turns [`TwinConfig::feedforward`] off, `old` runs the
//! settings of commit 56360e9 (no feed-forward; transit 0.5 ms × 4 × 24; the approach's last
//! 100 µm with the fine settings unsplit, 0.25 ms × 8 × 16) for a comparison in one build.

use std::collections::BTreeMap;
use std::sync::{Arc, Mutex};

/// This thread's CPU time (s): unlike the wall clock, it does not count the time the thread
/// waits for a core on a loaded machine.
fn cpu_now() -> f64 {
    let mut t = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `t` is a valid timespec for the call to write.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut t) };
    assert_eq!(rc, 0, "clock_gettime");
    t.tv_sec as f64 + t.tv_nsec as f64 * 1e-9
}

use pcmm::cycle::{CycleObserver, CycleStage};
use pcmm::scenario::parse_scenario;
use pcmm::source::{PhysicsSource, TouchSource, true_machine};
use pcmm::twin::{Twin, TwinConfig, TwinObserver};
use pcmm::urdf::load_urdf;

/// Totals of one row of the table.
#[derive(Debug, Default, Clone, Copy)]
struct Cost {
    sim: f64,
    steps: u64,
    world_steps: u64,
    substeps: u64,
    wall: f64,
}

impl Cost {
    fn add(&mut self, o: &Cost) {
        self.sim += o.sim;
        self.steps += o.steps;
        self.world_steps += o.world_steps;
        self.substeps += o.substeps;
        self.wall += o.wall;
    }
}

struct Stats {
    cfg: TwinConfig,
    stage: &'static str,
    last_time: f64,
    last_wall: f64,
    rows: BTreeMap<(&'static str, &'static str), Cost>,
}

#[derive(Clone)]
struct Recorder(Arc<Mutex<Stats>>);

impl TwinObserver for Recorder {
    fn observe_step(&mut self, twin: &Twin) {
        let mut s = self.0.lock().expect("stats");
        let now = cpu_now();
        let p = twin.last_world_phase();
        let same = |q: &pcmm::twin::Phase| q.dt == p.dt && q.substeps == p.substeps;
        let (settings, world_steps, substeps) = if same(&s.cfg.transit) {
            ("transit", 1, p.substeps as u64)
        } else if same(&s.cfg.approach) {
            ("approach", 1, p.substeps as u64)
        } else if same(&s.cfg.fine) {
            ("fine", 1, p.substeps as u64)
        } else {
            // One substep of a split fine step.
            (
                "fine split",
                s.cfg.fine.substeps as u64,
                s.cfg.fine.substeps as u64,
            )
        };
        let c = Cost {
            sim: twin.time() - s.last_time,
            steps: 1,
            world_steps,
            substeps,
            wall: now - s.last_wall,
        };
        let stage = s.stage;
        s.rows.entry((stage, settings)).or_default().add(&c);
        s.last_time = twin.time();
        s.last_wall = now;
    }
}

impl CycleObserver for Recorder {
    fn point_started(&mut self, _index: usize, _point: &pcmm::plan::PlannedPoint, twin: &Twin) {
        let mut s = self.0.lock().expect("stats");
        if s.rows.is_empty() {
            // The cycle's twin was built and homed just now: count from here.
            s.last_wall = cpu_now();
            s.last_time = twin.time();
        }
    }

    fn stage(&mut self, stage: CycleStage, _twin: &Twin) {
        self.0.lock().expect("stats").stage = match stage {
            CycleStage::Move => "move",
            CycleStage::Approach => "approach",
            CycleStage::Stop => "stop",
            CycleStage::Retract => "retract",
        };
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let which = args.get(1).map_or("near", String::as_str);
    let points: usize = args.get(2).map_or(36, |n| n.parse().expect("POINTS: a number"));
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(root.join("scenarios/paper_table1_physics.toml")).expect("scenario");
    let text = match which {
        "near" => text
            .replace("carriage_offset_error_mm = [-0.9, 0.7, 1.1]\n", "")
            .replace("nominal_center_mm = [-4.2, -26.6, 114.0]\n", "")
            .replace("prehit_mm = 3.0\nsearch_mm = 3.0\n", ""),
        "shipped" => text,
        other => panic!("unknown workload {other}: near or shipped"),
    };
    let s = parse_scenario(&text, "paper_table1_physics.toml").expect("scenario");
    let urdf = load_urdf(&root.join("urdf/pcmm.urdf")).expect("URDF");
    let variant = args.get(3).map_or("", String::as_str);
    let mut cfg = TwinConfig {
        feedforward: variant.is_empty(),
        ..TwinConfig::default()
    };
    let mut s = s;
    if variant == "old" {
        let p = |dt: f64, substeps: usize, iterations: usize, split: bool| pcmm::twin::Phase {
            dt,
            substeps,
            iterations,
            split,
        };
        cfg.transit = p(0.5e-3, 4, 24, false);
        cfg.approach = p(0.25e-3, 8, 16, false);
        cfg.fine = p(0.25e-3, 8, 16, true);
        s.cycle.fine_distance = 100e-6;
    }

    // Homing and the first settle, on a twin of its own (the cycle's twin homes unobserved).
    let wall = cpu_now();
    let twin =
        Twin::with_controller(true_machine(&s, &urdf).expect("machine"), cfg, s.nominal).expect("twin");
    let homing = Cost {
        sim: twin.time(),
        steps: twin.steps(),
        world_steps: 0,
        substeps: 0,
        wall: cpu_now() - wall,
    };

    let stats = Arc::new(Mutex::new(Stats {
        cfg,
        stage: "move",
        last_time: 0.0,
        last_wall: cpu_now(),
        rows: BTreeMap::new(),
    }));
    let source = PhysicsSource::with_machine(&s, &urdf, cfg).expect("source");
    source.set_observer(Box::new(Recorder(stats.clone())));
    let plan = s.plan_for(&s.cases[0]);
    let plan = &plan[..points.min(plan.len())];
    let wall = cpu_now();
    let measured = source.measure(&s, plan, 0).expect("cycle");
    let total_wall = cpu_now() - wall;
    let touches = measured.touches.len();
    let st = stats.lock().expect("stats");
    let mut total = Cost::default();
    for c in st.rows.values() {
        total.add(c);
    }
    println!(
        "workload {which}: {touches} touches ({} misses); homing and settle {:.3} s simulated, {} steps, {:.3} s wall (a twin of its own)",
        measured.misses.len(),
        homing.sim,
        homing.steps,
        homing.wall
    );
    println!(
        "cycle: {:.3} s simulated, {:.3} s wall (incl. homing {:.3} s): {:.1} ms wall per simulated s, {:.2} touches/s",
        total.sim,
        total_wall,
        homing.wall,
        (total_wall - homing.wall) / total.sim * 1e3,
        touches as f64 / total_wall
    );
    println!(
        "{:<9} {:<10} {:>9} {:>7} {:>8} {:>9} {:>9} {:>8} {:>8} {:>7}",
        "stage",
        "settings",
        "sim_ms",
        "steps",
        "rapier",
        "substeps",
        "wall_ms",
        "ms/sim_s",
        "us/sub",
        "share"
    );
    let mut by_stage: BTreeMap<&str, Cost> = BTreeMap::new();
    for ((stage, settings), c) in &st.rows {
        by_stage.entry(stage).or_default().add(c);
        println!(
            "{:<9} {:<10} {:>9.1} {:>7} {:>8} {:>9} {:>9.1} {:>8.1} {:>8.2} {:>6.1}%",
            stage,
            settings,
            c.sim * 1e3,
            c.steps,
            c.world_steps,
            c.substeps,
            c.wall * 1e3,
            c.wall / c.sim * 1e3,
            c.wall / c.substeps as f64 * 1e6,
            c.wall / total.wall * 100.0
        );
    }
    for (stage, c) in &by_stage {
        println!(
            "{:<9} {:<10} {:>9.1} {:>7} {:>8} {:>9} {:>9.1} {:>8.1} {:>8.2} {:>6.1}%",
            stage,
            "(all)",
            c.sim * 1e3,
            c.steps,
            c.world_steps,
            c.substeps,
            c.wall * 1e3,
            c.wall / c.sim * 1e3,
            c.wall / c.substeps as f64 * 1e6,
            c.wall / total.wall * 100.0
        );
    }
    println!(
        "{:<9} {:<10} {:>9.1} {:>7} {:>8} {:>9} {:>9.1} {:>8.1} {:>8.2} {:>6.1}%",
        "total",
        "",
        total.sim * 1e3,
        total.steps,
        total.world_steps,
        total.substeps,
        total.wall * 1e3,
        total.wall / total.sim * 1e3,
        total.wall / total.substeps as f64 * 1e6,
        100.0
    );
}
