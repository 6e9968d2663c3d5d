//! How coarse the twin's stepping may be before the state at the triggers changes: the Table 1
//! plan (36 points) on the machine of the step-halving test (true rods, 10 µm backlash on every
//! screw, 8/4 µm clearance in the six effector joints, TP20-class probe), run with the
//! settings given and compared touch by touch against the default settings with both steps
//! halved (the reference of `halving_the_step_with_play_changes_counts_little`): the largest
//! change of a latched count, of a flank (nut − carriage) and of the true tip at the trigger,
//! and whether any carriage changed the flank it bears on.
//!
//! `cargo run --release --example phase_sweep -- [near|shipped|test] SETTINGS...`, each
//! SETTINGS `transit[;fine[;fine_distance_um[;approach]]]`, each phase
//! `dt_us,substeps,iterations` (empty: the default), e.g. `500,4,24` (a transit) or
//! `1000,1,24;250,8,16;30;500,2,16`, and `@noff` at the end
//! for the settings without [`TwinConfig::feedforward`]. The reference is the default with both
//! steps halved, without the feed-forward unless `REF_FF=1` is set.

use std::time::Instant;

use pcmm::scenario::{Scenario, parse_scenario};
use pcmm::source::{PhysicsSource, TouchSource};
use pcmm::twin::{Phase, TwinConfig};
use pcmm::urdf::load_urdf;

const IMPERFECT: &str = r#"
[twin.backlash_um]
axis_0_screw = 10.0
axis_1_screw = 10.0
axis_2_screw = 10.0

[twin.clearance_um]
rod_0_a_effector = { radial = 8.0, axial = 4.0 }
rod_0_b_effector = { radial = 8.0, axial = 4.0 }
rod_1_a_effector = { radial = 8.0, axial = 4.0 }
rod_1_b_effector = { radial = 8.0, axial = 4.0 }
rod_2_a_effector = { radial = 8.0, axial = 4.0 }
rod_2_b_effector = { radial = 8.0, axial = 4.0 }
"#;

fn test_scenario() -> String {
    format!(
        r#"
name = "probe_test"
seed = 5
repeats = 1
mode = "physics"

[machine.nominal]
rod_length_mm = [290.0, 290.0, 290.0]
probe_length_mm = 20.0

[machine.true]
rod_length_mm = [290.035, 289.970, 290.020]
probe_length_mm = 20.0

[probe]
ball_diameter_mm = 2.0

[[artifact]]
center_mm = [-4.7, -27.0, 114.0]
diameter_mm = 25.4

[plan]
layout = "cap"
max_polar_deg = 60.0
points_total = 36

[[case]]
name = "6 parameters"
unknowns = ["l0", "l1", "l2", "sphere1.x", "sphere1.y", "sphere1.z"]
{IMPERFECT}
"#
    )
}

struct Run {
    counts: Vec<[i64; 3]>,
    flank: Vec<[f64; 3]>,
    tip: Vec<[f64; 3]>,
    sim: f64,
    cpu: f64,
}

fn run(s: &Scenario, cfg: TwinConfig, fine_distance: Option<f64>) -> Run {
    let urdf = load_urdf(&std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("urdf/pcmm.urdf")).unwrap();
    let mut s = s.clone();
    if let Some(f) = fine_distance {
        s.cycle.fine_distance = f;
    }
    let source = PhysicsSource::with_machine(&s, &urdf, cfg).unwrap();
    let plan = s.plan_for(&s.cases[0]);
    let t = Instant::now();
    let m = source.measure(&s, &plan, 0).unwrap();
    let cpu = t.elapsed().as_secs_f64();
    assert!(m.misses.is_empty(), "{:?}", m.misses);
    Run {
        counts: m.truth.iter().map(|t| t.counts.unwrap()).collect(),
        flank: m.truth.iter().map(|t| t.flank).collect(),
        tip: m.truth.iter().map(|t| t.tip).collect(),
        sim: m.truth.last().and_then(|t| t.time).unwrap_or(0.0),
        cpu,
    }
}

fn parse_phase(p: &str, split: bool) -> Phase {
    let v: Vec<f64> = p.split(',').map(|x| x.trim().parse().expect("number")).collect();
    Phase {
        dt: v[0] * 1e-6,
        substeps: v[1] as usize,
        iterations: v[2] as usize,
        split,
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let shipped = std::fs::read_to_string(root.join("scenarios/paper_table1_physics.toml")).unwrap();
    let text = match args[1].as_str() {
        "near" => shipped
            .replace("carriage_offset_error_mm = [-0.9, 0.7, 1.1]\n", "")
            .replace("nominal_center_mm = [-4.2, -26.6, 114.0]\n", "")
            .replace("prehit_mm = 3.0\nsearch_mm = 3.0\n", ""),
        "shipped" => shipped,
        "test" => test_scenario(),
        w => panic!("workload {w}"),
    };
    let s = parse_scenario(&text, "sweep.toml").unwrap();
    let base = TwinConfig::default();
    let mut half = base;
    half.feedforward = std::env::var("REF_FF").is_ok_and(|v| v == "1");
    half.transit.dt /= 2.0;
    half.approach.dt /= 2.0;
    half.fine.dt /= 2.0;
    let reference = run(&s, half, None);
    println!(
        "reference (default, both steps halved, feed-forward {}): {} touches, {:.2} s simulated, {:.1} s",
        half.feedforward,
        reference.counts.len(),
        reference.sim,
        reference.cpu
    );
    println!(
        "{:<34} {:>7} {:>9} {:>10} {:>9} {:>8} {:>8}",
        "settings", "dcount", "dflank_um", "flank_flip", "dtip_nm", "cpu_s", "ms/sim_s"
    );
    for a in &args[2..] {
        let (settings, noff) = match a.strip_suffix("@noff") {
            Some(s) => (s, true),
            None => (a.as_str(), false),
        };
        let parts: Vec<&str> = settings.split(';').collect();
        let mut cfg = base;
        cfg.feedforward = !noff;
        if !parts[0].is_empty() {
            cfg.transit = parse_phase(parts[0], false);
        }
        if let Some(f) = parts.get(1).filter(|f| !f.is_empty()) {
            cfg.fine = parse_phase(f, true);
        }
        let fd = parts
            .get(2)
            .filter(|x| !x.is_empty())
            .map(|x| x.parse::<f64>().unwrap() * 1e-6);
        if let Some(a) = parts.get(3) {
            cfg.approach = parse_phase(a, false);
        }
        let r = run(&s, cfg, fd);
        let mut dc = 0i64;
        let mut df: f64 = 0.0;
        let mut flips = 0;
        let mut dt: f64 = 0.0;
        for k in 0..r.counts.len() {
            for i in 0..3 {
                dc = dc.max((r.counts[k][i] - reference.counts[k][i]).abs());
                df = df.max((r.flank[k][i] - reference.flank[k][i]).abs());
                // A flank is the side the nut bears on: beyond ±b/4 of the dead band's middle.
                let side = |f: f64| (f / 2.5e-6).round().clamp(-1.0, 1.0);
                if side(r.flank[k][i]) != side(reference.flank[k][i]) {
                    flips += 1;
                    if std::env::var_os("VERBOSE").is_some() {
                        eprintln!(
                            "  {a}: touch {k} axis {i}: flank {:+.3} µm, reference {:+.3} µm; counts {:?} vs {:?}",
                            r.flank[k][i] * 1e6,
                            reference.flank[k][i] * 1e6,
                            r.counts[k],
                            reference.counts[k]
                        );
                    }
                }
                dt = dt.max((r.tip[k][i] - reference.tip[k][i]).abs());
            }
        }
        println!(
            "{:<34} {:>7} {:>9.3} {:>10} {:>9.1} {:>8.1} {:>8.1}",
            a,
            dc,
            df * 1e6,
            flips,
            dt * 1e9,
            r.cpu,
            r.cpu / r.sim * 1e3
        );
    }
}
