//! The probing cycle on the physics twin: physics touches against the analytic simulation, the
//! trigger's contact on the sphere, convergence in the step size, misses and refusals, and
//! determinism over runs and thread counts.

use std::sync::{Arc, Mutex};

use nalgebra::Vector3;
use pcmm::cycle::{CycleMissReason, CycleObserver, CycleStage};
use pcmm::identify::Unknown;
use pcmm::mechanism::Mechanism;
use pcmm::mechanism::standard::{self, StandardGeometry};
use pcmm::plan::PlannedPoint;
use pcmm::run::{RunResult, run, run_with};
use pcmm::scenario::{Scenario, parse_scenario};
use pcmm::source::{MissReason, PhysicsSource};
use pcmm::twin::{Twin, TwinConfig, TwinObserver};

use crate::harness::{pcmm, root, text};

/// A Table-1-like scenario on the physics twin: one 1-inch sphere on its stem, `points`
/// touches on the upper 60° cap; true rods tens of µm off the nominal ones.
pub(crate) fn table1(points: usize, extra: &str) -> String {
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
points_total = {points}

[[case]]
name = "3 parameters"
unknowns = ["l0", "l1", "l2"]

[[case]]
name = "6 parameters"
unknowns = ["l0", "l1", "l2", "sphere1.x", "sphere1.y", "sphere1.z"]
{extra}
"#
    )
}

/// No imperfection of the machine (the URDF's backlash and clearance are 0) and a probe
/// without pre-travel or scatter that a reading could see: stiff stylus, light trigger, no
/// latency, no lobing, no repeatability scatter.
fn ideal_probe(s: &str) -> String {
    s.replace(
        "[probe]\nball_diameter_mm = 2.0\n",
        "[probe]\nball_diameter_mm = 2.0\ntrigger_force_lateral_n = 0.01\ntrigger_force_axial_n = 0.01\n\
         stiffness_lateral_n_per_mm = 30000.0\nstiffness_axial_n_per_mm = 30000.0\nlobing_um = 0.0\n\
         repeatability_sigma_um = 0.0\nlatency_us = 0.0\n",
    )
}

pub(crate) fn scenario(text: &str) -> Scenario {
    parse_scenario(text, "probe_test.toml").unwrap_or_else(|e| panic!("{e}"))
}

/// The shipped machine (`urdf/pcmm.urdf`), built in code.
pub(crate) fn urdf() -> Mechanism {
    standard::pcmm(&StandardGeometry::default()).unwrap()
}

/// The URDF's machine with encoders of `counts_per_rev` counts per screw turn.
pub(crate) fn with_encoders(mut m: Mechanism, counts_per_rev: u32) -> Mechanism {
    for j in &mut m.joints {
        if let Some(d) = j.drive.as_mut() {
            d.counts_per_rev = counts_per_rev;
        }
    }
    m
}

pub(crate) fn physics(s: &Scenario, m: &Mechanism, cfg: TwinConfig) -> RunResult {
    let source = PhysicsSource::with_machine(s, m, cfg).unwrap_or_else(|e| panic!("{e}"));
    run_with(s, &source, &mut ()).unwrap_or_else(|e| panic!("{e}"))
}

fn rods(r: &RunResult, case: usize) -> [f64; 3] {
    std::array::from_fn(|i| r.cases[case].identification.model.get(Unknown::Rod(i)))
}

/// With every imperfection and the probe's pre-travel and scatter at zero, and encoders fine
/// enough not to matter (62.5 pm per count), the identification from the twin's touches
/// equals the analytic identification of the same plan: rods within 0.2 µm (measured 0.15 µm
/// with the sphere centre unknown: the 60° cap makes that fit ill-conditioned), and within
/// 0.05 µm for the rods alone (measured 0.014 µm).
#[test]
fn ideal_physics_touches_identify_as_the_analytic_ones() {
    let text = ideal_probe(&table1(36, ""));
    let s = scenario(&text);
    let analytic = run(
        &Scenario {
            mode: pcmm::scenario::Mode::Analytic,
            ..s.clone()
        },
        &mut (),
    );
    let source =
        PhysicsSource::with_machine(&s, &with_encoders(urdf(), 80_000_000), TwinConfig::default()).unwrap();
    let twin = run_with(&s, &source, &mut ()).unwrap();
    let mut worst_tip: f64 = 0.0;
    for case in 0..2 {
        let (a, p) = (&analytic.cases[case], &twin.cases[case]);
        assert_eq!(p.touches.len(), 36, "{:?}", p.misses);
        assert!(p.misses.is_empty());
        assert!(a.identification.converged() && p.identification.converged());
        // The latch is inside the step: each trigger's deflection is the probe's pre-travel
        // along the contact normal (0.24-0.33 nm), where a fine step advances the approach
        // by 1.25 µm.
        for (t, x) in p.truth.iter().zip(&p.touches) {
            // At the trigger the twin's ball is where the true machine's kinematics put it for
            // the latched readings: within 50 nm (measured 30.5 nm, moving at 5 mm/s).
            let fk = pcmm::kinematics::forward(&s.truth, &x.q).unwrap();
            let e = (fk - Vector3::from(t.tip)).norm();
            worst_tip = worst_tip.max(e);
            assert!(
                e <= 50e-9,
                "touch {}: tip {:.1} nm from the kinematics",
                t.index,
                e * 1e9
            );
            let d = t.deflection.unwrap();
            let n = (Vector3::from(t.contact.unwrap()) - s.artifacts[0].center).normalize();
            let pre = source.probe().spec.pretravel(&n);
            assert!(
                (d - pre).abs() < 1e-12,
                "touch {}: deflection {d:e} m, pre-travel {pre:e} m",
                t.index
            );
        }
        let (ra, rp) = (rods(&analytic, case), rods(&twin, case));
        for i in 0..3 {
            // The analytic fit recovers the truth; the physics one within 0.2 µm of it.
            assert!((ra[i] - s.truth.rod[i]).abs() < 1e-9);
            let d = (rp[i] - ra[i]).abs();
            let bound = [0.05e-6, 0.2e-6][case];
            assert!(d <= bound, "case {case}: l{i} differs by {:.3} µm", d * 1e6);
        }
    }
    eprintln!("largest tip error at a trigger: {:.1} nm", worst_tip * 1e9);
}

/// Backlash and clearance of a realistic machine (10 µm on every screw, 8/4 µm in the
/// effector's ball joints) and the URDF's TP20-class probe.
pub(crate) const IMPERFECT: &str = r#"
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

/// Every trigger of a realistic machine and probe: the true contact point lies on the sphere,
/// and the true ball centre is inside the sphere (radius + ball radius) by a deflection within
/// the probe's configured pre-travel band (six σ of scatter wide), which is the deflection
/// the touch reports.
#[test]
fn every_trigger_is_on_the_sphere_within_the_pretravel_band() {
    let s = scenario(&table1(18, IMPERFECT).replace("repeats = 1", "repeats = 3"));
    let source = PhysicsSource::with_machine(&s, &urdf(), TwinConfig::default()).unwrap();
    let probe = *source.probe();
    let (lo, hi) = probe.spec.pretravel_band(6.0);
    // The URDF probe: 0.72-2.80 µm of pre-travel over the directions it senses (the most at
    // the edge of the unsensed cone below), 6 σ = 1.05 µm of scatter, a hundredth of the lobing.
    assert!(
        (lo - 0.0).abs() < 1e-12 && (hi - 3.856e-6).abs() < 1e-9,
        "{lo} {hi}"
    );
    let six_sigma = 6.0 * probe.spec.repeatability;
    let r = run_with(&s, &source, &mut ()).unwrap();
    let a = &s.artifacts[0];
    let reach = a.radius + s.ball_radius;
    for c in &r.cases {
        assert_eq!(c.truth.len(), 18, "{:?}", c.misses);
        for t in &c.truth {
            let contact = Vector3::from(t.contact.unwrap());
            let on = (contact - a.center).norm() - a.radius;
            assert!(
                on.abs() <= 1e-9,
                "touch {}: contact {:.3} nm off the sphere",
                t.index,
                on * 1e9
            );
            let overlap = reach - (Vector3::from(t.tip) - a.center).norm();
            assert!(
                overlap >= lo - 1e-9 && overlap <= hi + 1e-9,
                "touch {}: deflection {:.4} µm outside [{:.4}, {:.4}] µm",
                t.index,
                overlap * 1e6,
                lo * 1e6,
                hi * 1e6
            );
            // And within six σ of the mean pre-travel of its own direction.
            let mean = probe
                .spec
                .pretravel(&(Vector3::from(t.tip) - a.center).normalize());
            assert!(
                (overlap - mean).abs() <= six_sigma + 2e-9,
                "touch {}: deflection {:.4} µm, the mean pre-travel of its direction {:.4} µm",
                t.index,
                overlap * 1e6,
                mean * 1e6
            );
            let reported = t.deflection.unwrap();
            assert!(
                (reported - overlap).abs() <= 2e-9,
                "touch {}: {reported} vs {overlap}",
                t.index
            );
        }
    }
}

/// The deflection at which a touch latches is the drawn trigger deflection whatever
/// `[cycle] fine_distance_um` is: with 1 nm the approach stepped from beyond it straight into
/// the contact with the transit step (2.5 µm at 5 mm/s), so no step before the contact was
/// recorded and the touch latched at the first step in contact, up to 1.6 µm past the drawn
/// deflection (2 counts). The fine steps now begin an approach and a fine step's travel out at
/// the least, and never after the approach settings.
#[test]
fn a_tiny_fine_distance_latches_at_the_drawn_deflection() {
    let deflections = |extra: &str| -> Vec<(usize, f64)> {
        let s = scenario(&table1(12, &format!("{IMPERFECT}{extra}")));
        let r = physics(&s, &urdf(), TwinConfig::default());
        assert!(r.cases[0].misses.is_empty(), "{:?}", r.cases[0].misses);
        r.cases[0]
            .truth
            .iter()
            .map(|t| (t.index, t.deflection.unwrap()))
            .collect()
    };
    let default = deflections("");
    let tiny = deflections("[cycle]\nfine_distance_um = 0.001\n");
    assert_eq!(default.len(), 12);
    assert_eq!(tiny.len(), 12);
    for ((i, d), (j, t)) in default.iter().zip(&tiny) {
        assert_eq!(i, j);
        assert!(
            (d - t).abs() <= 5e-9,
            "touch {i}: latched at {:.4} µm with fine_distance_um = 0.001, {:.4} µm by default",
            t * 1e6,
            d * 1e6
        );
    }
}

/// What halving the step of every phase (transit, approach and fine) changes over the touches
/// of a run: the latched encoder counts (counts of 0.625 µm) and, continuously, the true tip
/// at the trigger and the identified rod lengths.
#[derive(Debug, Clone, Copy)]
struct Halving {
    /// Largest change of a latched count.
    counts: i64,
    /// Largest change of the true tip at a trigger (nm).
    tip_nm: f64,
    /// Largest change of an identified rod length l0 l1 l2, over every case (µm).
    rods_um: f64,
}

fn change_on_halving(s: &Scenario, m: &Mechanism) -> Halving {
    let base = TwinConfig::default();
    let mut half = base;
    half.transit.dt /= 2.0;
    half.approach.dt /= 2.0;
    half.fine.dt /= 2.0;
    let (a, b) = (physics(s, m, base), physics(s, m, half));
    let counts = |r: &RunResult| -> Vec<(usize, [i64; 3])> {
        r.cases[0]
            .truth
            .iter()
            .map(|t| (t.index, t.counts.unwrap()))
            .collect()
    };
    let (ca, cb) = (counts(&a), counts(&b));
    assert_eq!(ca.len(), s.plan_for(&s.cases[0]).len(), "{:?}", a.cases[0].misses);
    assert_eq!(
        ca.iter().map(|c| c.0).collect::<Vec<_>>(),
        cb.iter().map(|c| c.0).collect::<Vec<_>>()
    );
    // The counts are real readings, not all zero or equal.
    assert!(ca.windows(2).all(|w| w[0].1 != w[1].1));
    let counts = ca
        .iter()
        .zip(&cb)
        .flat_map(|((_, x), (_, y))| (0..3).map(move |k| (x[k] - y[k]).abs()))
        .max()
        .unwrap_or(0);
    let tip_nm = a.cases[0]
        .truth
        .iter()
        .zip(&b.cases[0].truth)
        .map(|(x, y)| {
            let d: f64 = (0..3).map(|k| (x.tip[k] - y.tip[k]).powi(2)).sum();
            d.sqrt() * 1e9
        })
        .fold(0.0, f64::max);
    let mut rods_um = 0.0f64;
    let mut rods_seen = 0;
    for (x, y) in a.cases.iter().zip(&b.cases) {
        let (ix, iy) = (&x.identification, &y.identification);
        assert!(ix.converged() && iy.converged(), "{}", x.case.name);
        for (k, u) in ix.unknowns.iter().enumerate() {
            if matches!(u, Unknown::Rod(_)) {
                rods_seen += 1;
                rods_um = rods_um.max((ix.estimate[k] - iy.estimate[k]).abs() * 1e6);
            }
        }
    }
    assert!(rods_seen > 0, "no rod length among the unknowns");
    Halving {
        counts,
        tip_nm,
        rods_um,
    }
}

/// Halving the step of both phases changes no latched encoder count by more than one
/// (0.625 µm) on the rigid machine with the URDF's probe: the trigger instant is found inside
/// the step and the encoders are read on the drive's motion there. Continuously: the true tip at
/// the trigger moves by at most 0.0005 nm (measured 0.00019 nm over 12 touches: the rigid
/// machine's state at a trigger does not depend on the step), and with the same counts the
/// identified rods do not move at all (the fit sees only the counts).
#[test]
fn halving_the_step_changes_no_count_by_more_than_one() {
    let h = change_on_halving(&scenario(&table1(12, "")), &urdf());
    eprintln!("on halving the step, rigid: {h:?}");
    assert!(h.counts <= 1, "{h:?}");
    assert!(h.tip_nm <= 0.0005, "{h:?}");
    if h.counts == 0 {
        assert_eq!(h.rods_um, 0.0, "{h:?}");
    }
}

/// With play the reading must be converged in the step too: clearance alone (8/4 µm in the six
/// effector joints), and clearance with 10 µm of backlash on every screw, over 36 touches.
/// Frictionless sockets (the ball rests at the support point of its load, wherever it came
/// from): no count changes (measured 0 and 0), the true tip at the trigger within 1 nm with
/// clearance alone (measured 0.21 nm) and 8 nm with backlash as well (3.4 nm), the rods not at
/// all. With the default socket friction (μ = 0.1) a ball rests where its history left it inside
/// the friction cone, and a stick or a slip is a threshold of that history, which the step
/// samples: halving it changes at most one count (measured 1 and 1), the tip at the trigger by
/// up to 90 nm and the identified rods by up to 2.1 µm (bounds 180 nm and 4 µm; docs/twin.md,
/// known limits). Before the clearance model of docs/twin.md the frictionless comparisons gave
/// 26 and 16 counts.
#[test]
fn halving_the_step_with_play_changes_counts_little() {
    let clearance = |mu: &str| -> String {
        let sites: String = (0..3)
            .flat_map(|a| {
                ["a", "b"]
                    .map(move |k| format!("rod_{a}_{k}_effector = {{ radial = 8.0, axial = 4.0{mu} }}\n"))
            })
            .collect();
        format!("[twin.clearance_um]\n{sites}")
    };
    let backlash = "[twin.backlash_um]\naxis_0_screw = 10.0\naxis_1_screw = 10.0\naxis_2_screw = 10.0\n";
    let m = urdf();
    let (free, with_mu) = (clearance(", friction = 0.0"), clearance(""));
    let c = change_on_halving(&scenario(&table1(36, &free)), &m);
    let bc = change_on_halving(&scenario(&table1(36, &format!("{backlash}{free}"))), &m);
    let cf = change_on_halving(&scenario(&table1(36, &with_mu)), &m);
    let bcf = change_on_halving(&scenario(&table1(36, &format!("{backlash}{with_mu}"))), &m);
    eprintln!(
        "on halving the step: frictionless clearance {c:?}; with backlash {bc:?}; clearance with friction {cf:?}; with backlash {bcf:?}"
    );
    for (what, h, tip_nm, rods_um) in [
        ("frictionless clearance", c, 1.0, 0.0),
        ("backlash and frictionless clearance", bc, 8.0, 0.0),
        ("clearance with friction", cf, 180.0, 4.0),
        ("backlash and clearance with friction", bcf, 180.0, 4.0),
    ] {
        assert!(h.counts <= 1, "{what}: {h:?}");
        assert!(h.tip_nm <= tip_nm, "{what}: {h:?}");
        if h.counts == 0 {
            assert!(h.rods_um <= rods_um, "{what}: {h:?}");
        } else {
            assert!(h.rods_um <= 4.0, "{what}: {h:?}");
        }
    }
}

/// A sphere 1.5 mm from where the scenario says: the points that do not trigger are reported
/// as misses with the reason, kept with the touches, and the run goes on (no panic; the CLI
/// exits normally and writes the miss rows).
#[test]
fn a_displaced_sphere_gives_reported_misses() {
    let file_text = table1(12, "").replace(
        "center_mm = [-4.7, -27.0, 114.0]\n",
        "center_mm = [-3.2, -27.0, 114.0]\nnominal_center_mm = [-4.7, -27.0, 114.0]\n",
    );
    let s = scenario(&file_text);
    let r = physics(&s, &urdf(), TwinConfig::default());
    for c in &r.cases {
        assert_eq!(c.touches.len() + c.misses.len(), 12);
        assert!(!c.misses.is_empty());
        assert!(
            c.misses.iter().any(|m| matches!(
                m.reason,
                MissReason::Cycle(CycleMissReason::NoTrigger { sphere: 0, .. })
            )),
            "{:?}",
            c.misses
        );
        assert!(c.touches.iter().all(|t| t.q.iter().all(|v| v.is_finite())));
    }
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("displaced.toml");
    std::fs::write(&file, &file_text).unwrap();
    let out = tmp.path().join("out");
    let o = pcmm(
        &["run", file.to_str().unwrap(), "--out", out.to_str().unwrap()],
        &root(),
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    let csv = std::fs::read_to_string(out.join("touches.csv")).unwrap();
    let misses = r.cases.iter().map(|c| c.misses.len()).sum::<usize>();
    assert!(csv.lines().any(|l| l.contains("is sphere 1 where")));
    assert_eq!(csv.lines().count() - 1, 24, "{misses} misses among 24 rows");
}

/// A sphere 1 mm from where the scenario believes it, with the default 0.5 mm pre-hit: some
/// moves between points meet it. Each such point is a miss that says so and gives the stylus
/// deflection of the stop, which decelerates at the move's own (drive-limited) rate, and the
/// run goes on (the deflection was not reported; the stop used the gentle probing rate).
#[test]
fn an_unexpected_trigger_reports_the_stop_deflection() {
    let text = table1(36, "").replace(
        "center_mm = [-4.7, -27.0, 114.0]\n",
        "center_mm = [-4.7, -27.0, 114.0]\nnominal_center_mm = [-3.7, -27.0, 114.0]\n",
    );
    let r = physics(&scenario(&text), &urdf(), TwinConfig::default());
    let c = &r.cases[0];
    assert_eq!(c.touches.len() + c.misses.len(), 36);
    let unexpected: Vec<f64> = c
        .misses
        .iter()
        .filter_map(|m| match m.reason {
            MissReason::Cycle(CycleMissReason::UnexpectedTrigger { deflection, .. }) => {
                Some(deflection * 1e3)
            }
            _ => None,
        })
        .collect();
    assert!(!unexpected.is_empty(), "{:?}", c.misses);
    eprintln!("stop deflections after unexpected triggers: {unexpected:?} mm");
    assert!(
        unexpected.iter().all(|d| d.is_finite() && *d > 0.0 && *d < 0.5),
        "{unexpected:?}"
    );
}

/// Records which planned point the cycle is on and the tip's height at every step.
#[derive(Clone, Default)]
struct Heights(Arc<Mutex<HeightLog>>);

/// The planned point being worked on, and (point, tip z) at every step.
type HeightLog = (Option<usize>, Vec<(usize, f64)>);

impl TwinObserver for Heights {
    fn observe_step(&mut self, twin: &Twin) {
        let mut g = self.0.lock().unwrap();
        if let Some(i) = g.0 {
            g.1.push((i, twin.tip().z));
        }
    }
}

impl CycleObserver for Heights {
    fn point_started(&mut self, index: usize, _point: &PlannedPoint, _twin: &Twin) {
        self.0.lock().unwrap().0 = Some(index);
    }
}

/// Run the first case's plan of `s` on the URDF's twin, every one of its `touches` points
/// touched; the plan, the visiting order and the tip heights recorded.
fn heights_of_plan(s: &Scenario, touches: usize) -> (Vec<PlannedPoint>, Vec<usize>, HeightLog) {
    let source = PhysicsSource::with_machine(s, &urdf(), TwinConfig::default()).unwrap();
    let heights = Heights::default();
    source.set_observer(Box::new(heights.clone()));
    let plan = s.plan_for(&s.cases[0]);
    let measured = pcmm::source::TouchSource::measure(&source, s, &plan, 0).unwrap();
    assert!(measured.misses.is_empty(), "{:?}", measured.misses);
    assert_eq!(measured.touches.len(), touches);
    let order = pcmm::source::visiting_order(&plan);
    let log = heights.0.lock().unwrap().clone();
    (plan, order, log)
}

/// What the cycle reports to an observer: the events in order, each with the number of steps
/// since the previous one, and the steps since the last event.
type StageLog = (Vec<(String, usize)>, usize);

#[derive(Clone, Default)]
struct Stages(Arc<Mutex<StageLog>>);

impl TwinObserver for Stages {
    fn observe_step(&mut self, _twin: &Twin) {
        self.0.lock().unwrap().1 += 1;
    }
}

impl Stages {
    fn event(&self, what: String) {
        let mut g = self.0.lock().unwrap();
        let n = std::mem::take(&mut g.1);
        g.0.push((what, n));
    }
}

impl CycleObserver for Stages {
    fn point_started(&mut self, index: usize, _point: &PlannedPoint, _twin: &Twin) {
        self.event(format!("point {index}"));
    }
    fn stage(&mut self, stage: CycleStage, _twin: &Twin) {
        self.event(format!("{stage:?}"));
    }
    fn triggered(&mut self, t: &pcmm::cycle::TouchTrace, _l: &pcmm::cycle::Latched, _twin: &Twin) {
        self.event(format!("triggered {}", t.index));
    }
    fn done(&mut self) {
        self.event("done".into());
    }
}

/// The stages the cycle reports to its observer ([`CycleStage`], used to account the cost of a
/// touch by stage): per point a move (of one or more legs), the approach, the stop after the trigger
/// (the trigger reported after it), the retract; each stage takes steps; a last move up.
#[test]
fn the_cycle_reports_its_stages_in_order() {
    let s = scenario(&table1(3, ""));
    let source = PhysicsSource::with_machine(&s, &urdf(), TwinConfig::default()).unwrap();
    let stages = Stages::default();
    source.set_observer(Box::new(stages.clone()));
    let plan = s.plan_for(&s.cases[0]);
    let measured = pcmm::source::TouchSource::measure(&source, &s, &plan, 0).unwrap();
    assert_eq!(measured.touches.len(), 3, "{:?}", measured.misses);
    let log = stages.0.lock().unwrap().0.clone();
    let names: Vec<&str> = log.iter().map(|(w, _)| w.as_str()).collect();
    let order = pcmm::source::visiting_order(&plan);
    let mut expected = Vec::new();
    for i in &order {
        expected.extend([
            format!("point {i}"),
            "Move".into(),
            "Approach".into(),
            "Stop".into(),
        ]);
        expected.extend([format!("triggered {i}"), "Retract".into()]);
    }
    expected.extend(["Move".to_string(), "done".into()]);
    assert_eq!(names, expected.iter().map(String::as_str).collect::<Vec<_>>());
    // Each stage's steps are counted at the next event: every move, approach, stop, retract
    // and the last move up took steps; nothing happens between a trigger and its retract.
    for (k, (what, _)) in log.iter().enumerate().skip(1) {
        let steps_of_previous = log[k].1;
        let previous = log[k - 1].0.as_str();
        match previous {
            "Move" | "Approach" | "Stop" | "Retract" => {
                assert!(steps_of_previous > 0, "{previous} took no step (before {what})");
            }
            _ => assert_eq!(steps_of_previous, 0, "{steps_of_previous} steps after {previous}"),
        }
    }
}

/// Two spheres probed with a third one between them at the same height: the straight move from
/// the first sphere to the second, which is taken without the third sphere, would hit it and is
/// re-routed over the safe height (10 mm over the highest sphere's top), not around the third
/// sphere (a point lifted radially past the farther end's distance from its centre went 67 mm
/// over the spheres' centres, 44 mm over the safe height); nothing is missed. (The third sphere
/// is off the home pose, where the tip starts.)
#[test]
fn a_blocked_move_is_rerouted_over_the_safe_height() {
    let layout = |third: &str| {
        table1(16, "")
            .replace(
                "[[artifact]]\ncenter_mm = [-4.7, -27.0, 114.0]\ndiameter_mm = 25.4\n",
                &format!(
                    "[[artifact]]\ncenter_mm = [-100.0, 40.0, 140.0]\ndiameter_mm = 25.4\n\n\
                     [[artifact]]\ncenter_mm = [100.0, 40.0, 140.0]\ndiameter_mm = 25.4\n{third}"
                ),
            )
            .replace(
                "unknowns = [\"l0\", \"l1\", \"l2\"]\n",
                "unknowns = [\"l0\", \"l1\", \"l2\"]\nspheres = [1, 2]\n",
            )
    };
    // The highest tip while going for the first point of sphere 2, with or without the third.
    let transfer = |text: &str| -> f64 {
        let s = scenario(text);
        let (plan, order, g) = heights_of_plan(&s, 16);
        let first2 = order.iter().position(|&i| plan[i].sphere == 1).unwrap();
        assert!(first2 > 0 && order[..first2].iter().all(|&i| plan[i].sphere == 0));
        g.1.iter()
            .filter(|(k, _)| *k == order[first2])
            .map(|(_, z)| *z)
            .fold(f64::MIN, f64::max)
    };
    let top = 0.140 + 0.0127 + 0.001;
    let free = transfer(&layout(""));
    assert!(free < top + 0.004, "without the third sphere: {} mm", free * 1e3);
    let blocked = transfer(&layout(
        "\n[[artifact]]\ncenter_mm = [0.0, 40.0, 140.0]\ndiameter_mm = 25.4\n",
    ));
    assert!(blocked >= top + 0.010 - 1e-6, "with it: {} mm", blocked * 1e3);
    // Over the safe height, not higher (the servo's overshoot is well under 0.5 mm).
    assert!(blocked < top + 0.010 + 0.5e-3, "with it: {} mm", blocked * 1e3);
}

/// On the Table 1 plan the moves between neighbouring pre-hit points whose chord would cut
/// too close to the sphere go around it, over one point lifted a few mm radially, not over the
/// safe height (10 mm over the sphere's top): no move between points rises more than 5.5 mm
/// over the highest pre-hit point, and every point is touched. (Over the safe height, 4 of the
/// 35 moves rose 9.6 mm.)
#[test]
fn moves_between_points_of_one_sphere_go_around_it() {
    let s = scenario(&table1(36, ""));
    let (plan, order, g) = heights_of_plan(&s, 36);
    let prehit = s.cycle.prehit;
    let highest_prehit = plan
        .iter()
        .map(|p| (p.tip - p.approach().normalize() * prehit).z)
        .fold(f64::MIN, f64::max);
    // The first point's move comes from home, and the last point's steps include the final
    // rise to the safe height.
    for &i in &order[1..order.len() - 1] {
        let top =
            g.1.iter()
                .filter(|(k, _)| *k == i)
                .map(|(_, z)| *z)
                .fold(f64::MIN, f64::max);
        assert!(
            top < highest_prehit + 0.0055,
            "point {i}: the tip rose to {:.3} mm, {:.3} mm over the highest pre-hit point",
            top * 1e3,
            (top - highest_prehit) * 1e3
        );
    }
}

/// The stiffest stylus the scenario accepts (1e5 N/mm, pre-travel ~0.5 nm) with the URDF's
/// 0.175 µm scatter is refused, naming the key: three σ reach past the pre-travel, so triggers
/// would come before the contact (they latched at deflections down to −0.31 µm) and the force
/// at the others would stray by ~50 N. Without scatter it runs, with the stiffest overtravel
/// spring the URDF accepts (100 N/mm; 1e6 N/mm used to be accepted and stopped the approach
/// at the seat: no trigger) and 1000 N/mm is refused: the stops and retracts, which
/// run with the coarse transit step where the spring allows it, stay stable (every point
/// touched, no deflection below zero).
#[test]
fn the_stiffest_probe_is_refused_with_scatter_and_stable_without() {
    let stiff_probe = |extra: &str| {
        table1(12, "").replace(
            "[probe]\nball_diameter_mm = 2.0\n",
            &format!(
                "[probe]\nball_diameter_mm = 2.0\nstiffness_lateral_n_per_mm = 100000.0\n\
                 stiffness_axial_n_per_mm = 100000.0\nlobing_um = 0.0\n{extra}"
            ),
        )
    };
    let e = PhysicsSource::new(&scenario(&stiff_probe("")), &urdf())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("three σ of the repeatability (0.525 µm) reach past the smallest pre-travel"),
        "{e}"
    );
    assert!(e.contains("probe_test.toml:15: key `probe`"), "{e}");
    let s = scenario(&stiff_probe("repeatability_sigma_um = 0.0\n"));
    let urdf_text = std::fs::read_to_string(root().join("urdf/pcmm.urdf")).unwrap();
    let stiff = urdf_text.replace(
        "overtravel_stiffness_n_per_mm=\"0.1\"",
        "overtravel_stiffness_n_per_mm=\"100\"",
    );
    assert_ne!(stiff, urdf_text);
    let m = pcmm::urdf::parse_urdf(&stiff, "stiff.urdf").unwrap();
    let too_stiff = stiff.replace(
        "overtravel_stiffness_n_per_mm=\"100\"",
        "overtravel_stiffness_n_per_mm=\"1000\"",
    );
    let e = pcmm::urdf::parse_urdf(&too_stiff, "stiff.urdf")
        .unwrap_err()
        .to_string();
    assert!(e.contains("overtravel_stiffness_n_per_mm"), "{e}");
    let r = physics(&s, &m, TwinConfig::default());
    for c in &r.cases {
        assert!(c.misses.is_empty(), "{:?}", c.misses);
        assert_eq!(c.touches.len(), 12);
        for t in &c.truth {
            let d = t.deflection.unwrap();
            assert!(d >= 0.0, "touch {}: deflection {} µm", t.index, d * 1e6);
        }
    }
}

/// A full-sphere plan on a sphere on its stem: the points the probe cannot reach are refused
/// before any motion, each with a message naming the point's obstacle; the upper points are
/// touched.
#[test]
fn unreachable_points_are_refused_naming_the_obstacle() {
    let text = table1(14, "").replace("layout = \"cap\"\nmax_polar_deg = 60.0\n", "layout = \"full\"\n");
    let s = scenario(&text);
    let r = physics(&s, &urdf(), TwinConfig::default());
    let c = &r.cases[0];
    assert_eq!(c.touches.len() + c.misses.len(), 14);
    assert!(c.touches.len() >= 3, "{:?}", c.misses);
    assert!(!c.misses.is_empty());
    for m in &c.misses {
        assert!(m.reason.is_refusal(), "{}", m.reason);
        let named = ["sphere 1", "the stem of sphere 1", "the base of sphere 1"];
        assert!(
            match &m.reason {
                MissReason::Cycle(CycleMissReason::ApproachBlocked { obstacle, .. }) =>
                    named.contains(&obstacle.as_str()),
                MissReason::Cycle(CycleMissReason::RouteBlocked(why)) =>
                    named.iter().any(|o| why.contains(o)),
                _ => false,
            },
            "{}",
            m.reason
        );
        // Refused points are below the reachable cap.
        let p = &c.planned[m.index];
        assert!(p.tip.z - s.artifacts[0].center.z < 0.0127 * 0.5, "{m:?}");
    }
}

/// The same physics run twice gives bit-identical touches, truth and statistics, and so do one
/// and two threads (the plans and repeats run in parallel).
#[test]
fn physics_runs_are_bit_identical_over_runs_and_threads() {
    let s = scenario(&table1(10, IMPERFECT).replace("repeats = 1", "repeats = 4"));
    let m = urdf();
    let digest = |threads: usize| digest(&s, &m, threads);
    let a = digest(2);
    assert_eq!(a, digest(2));
    assert_eq!(a, digest(1));
    assert!(a.contains("screw_force"));
}

/// A physics run of `s` on `m` on `threads` threads, as text: every case's locations, touches,
/// truth, misses and estimate, and the repeats' statistics.
pub(crate) fn digest(s: &Scenario, m: &Mechanism, threads: usize) -> String {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        let r = physics(s, m, TwinConfig::default());
        let cases: Vec<_> = r
            .cases
            .iter()
            .map(|c| {
                (
                    &c.locations,
                    &c.touches,
                    &c.truth,
                    &c.misses,
                    c.identification.estimate.as_slice(),
                )
            })
            .collect();
        format!("{cases:?} {:?}", r.summaries)
    })
}

/// `pcmm identify` on a physics run's touches.csv (truth columns, a miss row, two cases) finds
/// the identification the run reports, to 1 nm (measured up to 0.2 nm on the
/// ill-conditioned 6-unknown fit: the solver stops on a step below 1e-10 of ‖θ‖, about 50 pm, and the mm values
/// read back differ from the run's metres in the last bit): the file carries the latched
/// readings at full precision and the reader skips what is not a touch.
#[test]
fn identify_on_a_physics_touches_file_gives_the_runs_identification() {
    let file_text = table1(12, IMPERFECT).replace(
        "center_mm = [-4.7, -27.0, 114.0]\n",
        "center_mm = [-4.2, -27.0, 114.0]\nnominal_center_mm = [-4.7, -27.0, 114.0]\n",
    );
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("physics.toml");
    std::fs::write(&file, &file_text).unwrap();
    let out = tmp.path().join("run");
    let o = pcmm(
        &["run", file.to_str().unwrap(), "--out", out.to_str().unwrap()],
        &root(),
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    let json = |p: &std::path::Path| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
    };
    let run = json(&out.join("results.json"));
    let csv = std::fs::read_to_string(out.join("touches.csv")).unwrap();
    assert!(csv.lines().next().unwrap().contains("true_tip_x_mm"));
    for (k, case) in ["3 parameters", "6 parameters"].iter().enumerate() {
        let rc = &run["cases"][k];
        assert_eq!(rc["name"], *case);
        let id = tmp.path().join(format!("id{k}"));
        let o = pcmm(
            &[
                "identify",
                out.join("touches.csv").to_str().unwrap(),
                "--scenario",
                file.to_str().unwrap(),
                "--case",
                case,
                "--out",
                id.to_str().unwrap(),
            ],
            &root(),
        );
        assert!(o.status.success(), "{}", text(&o.stderr));
        let m = &json(&id.join("results.json"))["cases"][0];
        assert_eq!(m["touches"], rc["touches"]);
        let identified = rc["identified"].as_object().unwrap();
        assert_eq!(identified.len(), [3, 6][k]);
        for (name, v) in identified {
            let (a, b) = (v.as_f64().unwrap(), m["identified"][name].as_f64().unwrap());
            assert!(
                (a - b).abs() <= 1e-6,
                "{case} {name}: run {a} mm, identify {b} mm"
            );
        }
    }
}

/// The attribution of a machine whose only imperfection is 10 µm of backlash on every screw
/// (no Δq, no clearance, a probe without lobing or scatter): the Δq, clearance and probe rows
/// have nothing to switch on and equal the ideal row bit for bit; the backlash row equals the
/// scenario as written; and backlash moves the identified rods by more than a micrometre.
/// (With the sphere centre unknown, 12 touches on the 60° cap magnify the encoders' 0.625 µm
/// counts to ~8 µm on the rods even on the ideal machine.)
#[test]
fn attribution_switches_on_one_imperfection_at_a_time() {
    let backlash = IMPERFECT.split("[twin.clearance_um]").next().unwrap();
    let s = scenario(&ideal_probe(&table1(12, backlash)));
    let a = pcmm::run::attribution(&s, &urdf()).unwrap();
    let labels: Vec<&str> = a.rows.iter().map(|r| r.label.as_str()).collect();
    assert_eq!(a.rows.len(), 6, "{labels:?}");
    let (ideal, all) = (&a.rows[0], &a.rows[5]);
    assert!(ideal.label.starts_with("ideal") && all.label.starts_with("all together"));
    let row = |key: &str| {
        a.rows[1..5]
            .iter()
            .find(|r| r.label.to_lowercase().contains(key))
            .unwrap_or_else(|| panic!("no {key} row in {labels:?}"))
    };
    for key in ["zero-offset", "clearance", "probe"] {
        assert_eq!(row(key).cases, ideal.cases, "{key}");
    }
    let b = row("backlash");
    assert_eq!(b.cases, all.cases);
    assert_eq!(b.magnitude_um, Some(10.0));
    for (bc, ic) in b.cases.iter().zip(&ideal.cases) {
        let shift = (0..3)
            .map(|i| (bc.rod_error_um[i].unwrap() - ic.rod_error_um[i].unwrap()).abs())
            .fold(0.0, f64::max);
        assert!(
            shift > 1.0,
            "{}: backlash moves the rods by {shift:.3} µm",
            bc.case
        );
    }
    // The ideal machine's rods, three unknowns: within the 0.625 µm encoder count.
    assert!(
        ideal.cases[0].rod_error_um.iter().all(|e| e.unwrap().abs() < 0.7),
        "{:?}",
        ideal.cases[0]
    );
}

/// A physics run whose every approach is refused (50 mm/s with a stop at 10 mm/s² cannot stop
/// within the stylus's reach) makes no touch: each case says it did not converge, with why, and gives no
/// verification figure (it used to print "converged yes" and the nominal model's verification);
/// `run` exits 1.
#[test]
fn a_run_without_touches_identifies_nothing_and_says_so() {
    let file_text = table1(8, "").replace(
        "[probe]\n",
        "[cycle]\nprobing_speed_mm_s = 50.0\nprobing_accel_mm_s2 = 10.0\n\n[probe]\n",
    );
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("none.toml");
    std::fs::write(&file, &file_text).unwrap();
    let out = tmp.path().join("out");
    let o = pcmm(
        &["run", file.to_str().unwrap(), "--out", out.to_str().unwrap()],
        &root(),
    );
    let stdout = text(&o.stdout);
    assert_eq!(o.status.code(), Some(1), "{stdout}{}", text(&o.stderr));
    assert!(
        stdout.contains("NOT CONVERGED: 0 touch(es) for 3 unknowns"),
        "{stdout}"
    );
    assert!(!stdout.contains("converged                 yes"), "{stdout}");
    // The refusals say that it is the stop that does not fit (50 mm/s at 10 mm/s²: 125 mm).
    let csv = std::fs::read_to_string(out.join("touches.csv")).unwrap();
    assert!(csv.contains("the stop after a trigger runs 125."), "{csv}");
    let line = stdout
        .lines()
        .find(|l| l.starts_with("verification max error"))
        .unwrap();
    assert!(!line.chars().any(|c| c.is_ascii_digit()), "{line}");
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("results.json")).unwrap()).unwrap();
    for c in r["cases"].as_array().unwrap() {
        assert_eq!(c["converged"], false);
        assert_eq!(c["termination"]["reason"], "too_few_touches");
    }
}

/// The `[twin]` play overrides have the URDF's bounds (backlash and clearance ≤ 10 000 µm,
/// zero-offset errors ±100 mm): 1e7 µm of backlash, which gave misleading misses on every
/// point, is refused naming the key and its line.
#[test]
fn twin_play_overrides_are_bounded_like_the_urdf() {
    let ok = table1(
        4,
        &IMPERFECT.replace("axis_0_screw = 10.0", "axis_0_screw = 10000.0"),
    );
    assert!(parse_scenario(&ok, "ok.toml").is_ok());
    for (from, to, key) in [
        (
            "axis_0_screw = 10.0",
            "axis_0_screw = 10000.5",
            "twin.backlash_um.axis_0_screw",
        ),
        (
            "rod_0_a_effector = { radial = 8.0, axial = 4.0 }",
            "rod_0_a_effector = { radial = 1e7, axial = 4.0 }",
            "twin.clearance_um.rod_0_a_effector",
        ),
    ] {
        let bad = table1(4, &IMPERFECT.replace(from, to));
        let e = parse_scenario(&bad, "bad.toml").unwrap_err().to_string();
        assert!(e.contains(key) && e.contains("at most 10000"), "{e}");
        let line = bad
            .lines()
            .position(|l| l.starts_with(to.split(' ').next().unwrap()))
            .unwrap()
            + 1;
        assert!(e.starts_with(&format!("bad.toml:{line}:")), "{e} (line {line})");
    }
}

/// Artifacts that cannot stand where the scenario puts them are refused naming the entry: two
/// spheres that intersect, a sphere inside another's stem or base, two bases in one place, a
/// stem as thick as its sphere.
#[test]
fn impossible_artifact_layouts_are_refused() {
    let second = |entry: &str| {
        table1(4, "").replace(
            "[plan]\n",
            &format!("[[artifact]]\n{entry}\ndiameter_mm = 25.4\n\n[plan]\n"),
        )
    };
    for (text, says) in [
        (
            second("center_mm = [-4.7, -17.0, 114.0]"),
            "would intersect sphere 1",
        ),
        (
            second("center_mm = [-4.7, -27.0, 60.0]"),
            "would intersect the stem of sphere 1",
        ),
        (
            table1(4, "").replace(
                "diameter_mm = 25.4\n",
                "diameter_mm = 25.4\nstem_diameter_mm = 30.0\n",
            ),
            "expected a stem thinner than its sphere",
        ),
        // The default base (50 x 60 x 55 mm under an 80 mm stem) of sphere 1 spans x from
        // -29.7 to 20.3 mm and z from -33.7 to 21.3 mm: a small sphere inside it, and a second
        // stand whose base (x from 10 to 60 mm) overlaps it.
        (
            second("center_mm = [10.0, -27.0, 0.0]")
                .replace("diameter_mm = 25.4\n\n[plan]", "diameter_mm = 10.0\n\n[plan]"),
            "sphere 2 would intersect the base of sphere 1",
        ),
        (
            second("center_mm = [35.0, -27.0, 114.0]"),
            "the base of sphere 2 would intersect the base of sphere 1",
        ),
    ] {
        let e = parse_scenario(&text, "layout.toml").unwrap_err().to_string();
        assert!(e.contains(says) && e.contains("artifact["), "{e}");
    }
    // Apart, they are accepted.
    assert!(parse_scenario(&second("center_mm = [60.0, 0.0, 114.0]"), "ok.toml").is_ok());
}

/// Probe and cycle values outside the physical range of a TP20-class probe are refused by
/// `check` and `run`, naming the file, the line, the key and the range: a probing speed of
/// 1 m/s and a stiffness of 1e-300 N/mm used to pass. The URDF's `<pcmm:probe>` has the same
/// ranges.
#[test]
fn probe_and_cycle_values_outside_their_physical_ranges_are_refused() {
    let cases = [
        ("probing_speed_mm_s", "1000.0", "1000", "cycle", "[0.1, 50] mm/s"),
        ("probing_speed_mm_s", "0.05", "0.05", "cycle", "[0.1, 50] mm/s"),
        (
            "stiffness_lateral_n_per_mm",
            "1e-300",
            "1e-300",
            "probe",
            "[0.1, 100000] N/mm",
        ),
        (
            "stiffness_axial_n_per_mm",
            "2e5",
            "200000",
            "probe",
            "[0.1, 100000] N/mm",
        ),
        (
            "trigger_force_lateral_n",
            "0.001",
            "0.001",
            "probe",
            "[0.01, 10] N",
        ),
        ("trigger_force_axial_n", "50.0", "50", "probe", "[0.01, 10] N"),
    ];
    for (key, value, found, table, range) in cases {
        let setting = format!("{key} = {value}\n");
        let file_text = table1(4, "").replace(
            "[probe]\nball_diameter_mm = 2.0\n",
            &if table == "cycle" {
                format!("[cycle]\n{setting}\n[probe]\nball_diameter_mm = 2.0\n")
            } else {
                format!("[probe]\nball_diameter_mm = 2.0\n{setting}")
            },
        );
        let line = file_text
            .lines()
            .position(|l| l.starts_with(&format!("{key} =")))
            .unwrap()
            + 1;
        let e = parse_scenario(&file_text, "range.toml").unwrap_err().to_string();
        assert!(
            e.starts_with(&format!("range.toml:{line}: key `{table}.{key}`:")) && e.contains(range),
            "{e}"
        );
        assert!(e.ends_with(&format!("found {found}")), "{e}");
    }
    // The bounds themselves are accepted.
    let edges = table1(4, "").replace(
        "[probe]\nball_diameter_mm = 2.0\n",
        "[cycle]\nprobing_speed_mm_s = 50.0\n\n[probe]\nball_diameter_mm = 2.0\ntrigger_force_lateral_n = 0.01\n\
         trigger_force_axial_n = 10.0\nstiffness_lateral_n_per_mm = 0.1\nstiffness_axial_n_per_mm = 100000.0\n",
    );
    parse_scenario(&edges, "edges.toml").unwrap_or_else(|e| panic!("{e}"));
    // Through the command line: `check` and `run` exit 2 with the same message.
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("fast.toml");
    std::fs::write(
        &file,
        table1(4, "").replace("[probe]\n", "[cycle]\nprobing_speed_mm_s = 1000.0\n\n[probe]\n"),
    )
    .unwrap();
    for cmd in ["check", "run"] {
        let o = pcmm(&[cmd, file.to_str().unwrap()], tmp.path());
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{cmd}: {err}");
        assert!(
            err.contains(&format!("{}:", file.display()))
                && err.contains("key `cycle.probing_speed_mm_s`")
                && err.contains("[0.1, 50] mm/s"),
            "{cmd}: {err}"
        );
    }
    // The URDF's probe element: the attribute, the element's line and the range.
    let urdf_text = std::fs::read_to_string(root().join("urdf/pcmm.urdf")).unwrap();
    for (from, to, says) in [
        (
            "stiffness_lateral_n_per_mm=\"30\"",
            "stiffness_lateral_n_per_mm=\"1e-300\"",
            "stiffness_lateral_n_per_mm",
        ),
        (
            "trigger_force_axial_n=\"0.65\"",
            "trigger_force_axial_n=\"50\"",
            "trigger_force_axial_n",
        ),
    ] {
        let bad = urdf_text.replace(from, to);
        let line = bad.lines().position(|l| l.contains(to)).unwrap() + 1;
        let e = pcmm::urdf::parse_urdf(&bad, "p.urdf").unwrap_err().to_string();
        assert!(
            e.starts_with(&format!("p.urdf:{line}: <pcmm:probe>: attribute `{says}`")),
            "{e}"
        );
        assert!(
            e.ends_with("= 1e-300: expected a value ≥ 0.1 and ≤ 100000 N/mm")
                || e.ends_with("= 50: expected a value ≥ 0.01 and ≤ 10 N"),
            "{e}"
        );
    }
}

/// Errors that show when the scenario meets the URDF name the key's line in the scenario: a
/// `[probe]` lobing as large as the pre-travel, a `[twin] urdf` that cannot be read (both used
/// to give no line).
#[test]
fn twin_and_probe_key_errors_name_their_line() {
    let file_text = table1(4, "").replace(
        "[probe]\nball_diameter_mm = 2.0\n",
        "[probe]\nball_diameter_mm = 2.0\nlobing_um = 5.0\n",
    );
    let line = file_text.lines().position(|l| l == "lobing_um = 5.0").unwrap() + 1;
    let s = parse_scenario(&file_text, "lobes.toml").unwrap();
    let e = PhysicsSource::with_machine(&s, &urdf(), TwinConfig::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with(&format!("lobes.toml:{line}: key `probe.lobing_um`:")) && e.contains("lobing"),
        "{e} (line {line})"
    );
    let file_text = table1(4, "[twin]\nurdf = \"no/such.urdf\"\n");
    let line = file_text.lines().position(|l| l.starts_with("urdf = ")).unwrap() + 1;
    let s = parse_scenario(&file_text, "missing.toml").unwrap();
    let e = s.load_machine().unwrap_err().to_string();
    assert!(
        e.starts_with(&format!("missing.toml:{line}: key `twin.urdf`:")) && e.contains("no/such.urdf"),
        "{e} (line {line})"
    );
}

/// An artifact whose stand (stem and magnetic base) would go through the machine's base plate
/// is refused by `check` and `run`, naming `artifact[k]`, the key and its line (it used to
/// pass, the base box inside the plate). The plate's top is at z = −60 mm; the default stand
/// reaches 12.7 + 80 + 55 mm below a 1-inch sphere's centre.
#[test]
fn a_stand_through_the_base_plate_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    for (edit, key, lowest) in [
        // A 150 mm stem under the sphere at z = 114 mm: down to z = −103.7 mm.
        (
            "diameter_mm = 25.4\nstem_length_mm = 150.0\n",
            "artifact[0].stem_length_mm",
            "-103.7",
        ),
        // The sphere at z = 60 mm on the default stand: down to z = −87.7 mm.
        ("diameter_mm = 25.4\n", "artifact[0].center_mm", "-87.7"),
    ] {
        let mut file_text = table1(4, "").replacen("diameter_mm = 25.4\n", edit, 1);
        if key.ends_with("center_mm") {
            file_text = file_text.replace(
                "center_mm = [-4.7, -27.0, 114.0]",
                "center_mm = [-4.7, -27.0, 60.0]",
            );
        }
        let field = key.rsplit('.').next().unwrap();
        let line = file_text
            .lines()
            .position(|l| l.starts_with(&format!("{field} =")))
            .unwrap()
            + 1;
        let file = tmp.path().join("stand.toml");
        std::fs::write(&file, &file_text).unwrap();
        for cmd in ["check", "run"] {
            let out = tmp.path().join("out");
            let o = pcmm(
                &[cmd, file.to_str().unwrap(), "--out", out.to_str().unwrap()]
                    [..if cmd == "run" { 4 } else { 2 }],
                &root(),
            );
            let err = text(&o.stderr);
            assert_eq!(o.status.code(), Some(2), "{cmd}: {}{err}", text(&o.stdout));
            assert!(
                err.contains(&format!("{}:{line}: key `{key}`:", file.display()))
                    && err.contains("base plate")
                    && err.contains(&format!("z = {lowest} mm"))
                    && err.contains("z = -60.0 mm"),
                "{cmd}: {err}"
            );
        }
    }
    // Standing clear of it (the shipped layout): accepted.
    let s = parse_scenario(&table1(4, ""), "ok.toml").unwrap();
    assert!(PhysicsSource::with_machine(&s, &urdf(), TwinConfig::default()).is_ok());
}
