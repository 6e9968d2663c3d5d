//! ISO 10360-2 on the twin: gauge blocks and ball bars set up one at a time and probed by the
//! cycle, judged against answers derived independently of the twin (the ideal machine's exact
//! lengths; the probe's own pre-travel law at the two faces).

use pcmm::lab::{LengthReadings, length_test_through, probe_touches};
use pcmm::mechanism::ProbeSpec;
use pcmm::metrology::iso10360_2::{
    LengthPlan, LengthPlanSettings, LineKind, Mpe, measure_ball_bar, plan_length_test,
};
use pcmm::metrology::qualification::QualifiedProbe;
use pcmm::metrology::sphere_fit::{SphereFitSettings, fit_sphere};
use pcmm::scenario::Scenario;
use pcmm::source::{PhysicsSource, TWIN_BALL_BAR_STEM_CLEARANCE_RAD, TouchSource};
use pcmm::twin::TwinConfig;

// The ideal machine (true = nominal) of the lab-day tests, with the shipped machine's encoders
// made fine enough not to matter.
use crate::lab::{IDEAL_PROBE, lab_scenario as scenario, machine};

/// The scenario's length-test plan with 2 lengths per line and one repetition, on the lines
/// `keep`; Ø 10 mm ball bars.
fn plan(s: &Scenario, keep: &[LineKind]) -> LengthPlan {
    let settings = LengthPlanSettings {
        lengths_per_line: 2,
        repetitions: 1,
        ball_radius_m: s.ball_radius,
        ball_bar_diameter_m: Some(0.010),
        ..LengthPlanSettings::default()
    };
    let mut p = plan_length_test(&s.volume, &settings).unwrap();
    p.lengths.retain(|l| keep.contains(&l.line));
    p
}

fn measure(s: &Scenario, plan: &LengthPlan) -> (LengthReadings, ProbeSpec) {
    let source =
        PhysicsSource::with_machine(s, &machine(), TwinConfig::default()).unwrap_or_else(|e| panic!("{e}"));
    let r = source
        .length_test(s, plan, &s.nominal, 0)
        .unwrap_or_else(|e| panic!("{e}"));
    (r, source.probe().spec)
}

const MPE: Mpe = Mpe {
    a_um: 5.0,
    k: 150.0,
    b_um: None,
};

/// The ideal twin with a near-ideal probe measures the horizontal gauges and ball bars to
/// their calibrated lengths: within 5 nm (measured 0.7 nm for the gauges, 0.3 nm for the ball
/// bars; the twin's bound per reading is 50 nm, `pcmm twin check`, check (a)).
#[test]
fn the_ideal_twin_measures_gauges_and_ball_bars_within_its_fidelity_bound() {
    let s = scenario(IDEAL_PROBE);
    let p = plan(&s, &[LineKind::AlongX, LineKind::AlongY]);
    assert_eq!(p.lengths.len(), 4);
    let (r, _) = measure(&s, &p);
    assert!(r.misses.is_empty(), "{:?}", r.misses);
    let f = length_test_through(&r, &QualifiedProbe::nominal(s.ball_radius), &s.truth, &MPE).unwrap();
    assert_eq!(f.report.results.len(), 4);
    assert_eq!(f.ball_bars, 4);
    assert!(f.report.e0_max_m < 5e-9, "E0 {} µm", f.report.e0_max_m * 1e6);
    assert!(
        f.ball_bar_e_max_m.unwrap() < 2e-9,
        "ball bars {} µm",
        f.ball_bar_e_max_m.unwrap() * 1e6
    );
}

/// The TP20 without scatter or latency: a block probed from both ends reads short by the
/// probe's mean pre-travel at its two faces, δ(n_A) + δ(n_B) from the probe's own law (3.67
/// µm here), within 0.3 nm (measured: 0.04 nm). A ball bar (centre to centre) hides the
/// pre-travel's mean but not its lobing, which moves each ball's fitted centre: its E is what
/// sphere fits of the law's points give, within 0.3 nm.
#[test]
fn a_gauge_reads_short_by_the_pretravel_at_its_two_faces() {
    let s = scenario("repeatability_sigma_um = 0.0\nlatency_us = 0.0");
    let p = plan(&s, &[LineKind::AlongX, LineKind::AlongY]);
    let (r, spec) = measure(&s, &p);
    assert!(r.misses.is_empty(), "{:?}", r.misses);
    let f = length_test_through(&r, &QualifiedProbe::nominal(s.ball_radius), &s.truth, &MPE).unwrap();
    for (res, planned) in f.report.results.iter().zip(&p.lengths) {
        let g = &planned.gauge;
        let expected = -(spec.pretravel(&g.face_a.normal) + spec.pretravel(&g.face_b.normal));
        assert!(expected < -2e-6, "{expected}");
        let e = res.error_m;
        assert!(
            (e - expected).abs() < 0.3e-9,
            "{}: E {} µm, the pre-travel law gives {} µm",
            res.record.line,
            e * 1e6,
            expected * 1e6
        );
    }
    // Each ball bar: the free-radius fits of its balls' centres at `R + r − δ(n)` along the
    // normals of the points touched (the law again) give its length, the lobing moving each
    // fitted centre. The points the cycle refused (next to the bar) are reported.
    let refused = r.misses.iter().filter(|m| m.what == "ball-bar point").count();
    assert!(
        r.misses.iter().all(|m| m.what == "ball-bar point"),
        "{:?}",
        r.misses
    );
    let mut bars = 0;
    let mut touched = 0;
    for (planned, reps) in p.lengths.iter().zip(&r.readings) {
        let bar = planned.ball_bar.as_ref().unwrap();
        let rr = bar.ball_diameter_m / 2.0 + s.ball_radius;
        let law = |c: nalgebra::Vector3<f64>, touches: &[pcmm::identify::Touch]| {
            let points: Vec<_> = touches
                .iter()
                .map(|t| {
                    let n = -nalgebra::Vector3::from(t.approach.unwrap());
                    c + n * (rr - spec.pretravel(&n))
                })
                .collect();
            fit_sphere(&points, &SphereFitSettings::default()).unwrap().centre
        };
        for rd in reps {
            let [a, b] = &rd.bar;
            touched += a.len() + b.len();
            let expected = (law(bar.centre_b_m, b) - law(bar.centre_a_m, a)).norm() - bar.calibrated_length_m;
            let (a, b) = (
                probe_touches(&s.truth, a).unwrap(),
                probe_touches(&s.truth, b).unwrap(),
            );
            let m = measure_ball_bar(&a, &b, &SphereFitSettings::default()).unwrap();
            let e = m.length_m - bar.calibrated_length_m;
            assert!(
                (e - expected).abs() < 0.3e-9,
                "{}: ball bar E {} µm, the law gives {} µm",
                planned.line,
                e * 1e6,
                expected * 1e6
            );
            bars += 1;
        }
    }
    let planned: usize = p
        .lengths
        .iter()
        .map(|l| {
            let [a, b] = l
                .ball_bar
                .as_ref()
                .unwrap()
                .planned_touches(s.ball_radius, TWIN_BALL_BAR_STEM_CLEARANCE_RAD);
            a.len() + b.len()
        })
        .sum();
    assert_eq!(touched + refused, planned);
    assert_eq!(bars, 4);
}

/// What the twin's probe cannot reach is refused, with why, never measured wrong: a rising
/// gauge's lower face (the probe body would meet the block), a ball bar on a diagonal (the
/// effector would meet the upper ball), the vertical step gauge (not set up: the twin has no
/// step gauge).
#[test]
fn gauges_the_hanging_probe_cannot_reach_are_reported_not_measured() {
    let s = scenario(IDEAL_PROBE);
    let p = plan(&s, &[LineKind::SpaceDiagonal { index: 1 }, LineKind::Vertical]);
    let (r, _) = measure(&s, &p);
    assert!(r.readings.iter().all(Vec::is_empty), "{:?}", r.readings);
    assert_eq!(r.misses.len(), 8, "{:?}", r.misses);
    let why = |line: LineKind, what: &str| {
        r.misses
            .iter()
            .find(|m| m.line == line && m.what == what)
            .map(|m| m.reason.clone())
            .unwrap()
    };
    let d = LineKind::SpaceDiagonal { index: 1 };
    assert!(
        why(d, "gauge").starts_with("face A: refused: on the approach the"),
        "{}",
        why(d, "gauge")
    );
    assert!(why(d, "ball bar").contains("effector"), "{}", why(d, "ball bar"));
    let step = why(LineKind::Vertical, "gauge");
    assert!(
        step.starts_with("a step gauge") && step.contains("not checked by the cycle"),
        "{step}"
    );
}

/// Review finding: in analytic mode one gauge out of the true machine's reach (a verification
/// volume larger than the workspace) lost the whole test, as "touch 0: no tip through the
/// model". It is a miss of its line, as on the twin, named with why; the rest is measured.
#[test]
fn an_analytic_gauge_out_of_reach_is_a_miss_of_its_line() {
    let mut s = scenario(IDEAL_PROBE);
    s.mode = pcmm::scenario::Mode::Analytic;
    s.volume.radius = 0.130;
    s.volume.z_min = 0.100;
    s.volume.z_max = 0.300;
    let p = plan(&s, &LineKind::ALL);
    let n = p.lengths.len();
    let r = pcmm::source::AnalyticSource
        .measure_lengths(&s, &p, &s.nominal, 0)
        .unwrap_or_else(|e| panic!("{e}"));
    let gauges = r.misses.iter().filter(|m| m.what == "gauge").count();
    assert!(gauges > 0 && gauges < n, "{gauges} of {n}: {:?}", r.misses);
    // Out of the true machine's reach, or of its carriages' stroke, as a calibration touch.
    assert!(
        r.misses
            .iter()
            .all(|m| m.reason.contains("out of reach") || m.reason.contains("outside its stroke")),
        "{:?}",
        r.misses
    );
    let f = length_test_through(&r, &QualifiedProbe::nominal(s.ball_radius), &s.truth, &MPE).unwrap();
    assert_eq!(f.report.results.len(), n - gauges);
    assert!(!f.is_complete());
    // The ideal machine's exact readings: what was measured has no error.
    assert!(f.report.e0_max_m < 1e-9, "{}", f.report.e0_max_m);
}

/// The ideal machine in analytic mode with the TP20's data-sheet trigger force deciding its
/// flanks, its physics, and its length-test readings (every line, 2 lengths, 1 repetition)
/// with `b` of backlash on every screw.
fn analytic_backlash() -> (
    Scenario,
    pcmm::mechanics::FlankPhysics,
    impl Fn(f64) -> LengthReadings,
) {
    use pcmm::mechanics::TriggerForce;
    use pcmm::source::{AnalyticBacklashSource, machine_physics};
    let mut s = scenario(IDEAL_PROBE);
    s.mode = pcmm::scenario::Mode::Analytic;
    let p = plan(&s, &LineKind::ALL);
    let trigger = TriggerForce {
        lateral: 0.055,
        axial: 0.65,
    };
    let (physics, _) = machine_physics(&s, &machine(), trigger).unwrap_or_else(|e| panic!("{e}"));
    let (s2, ph) = (s.clone(), physics.clone());
    let readings = move |b: f64| {
        let src = AnalyticBacklashSource {
            width: [b; 3],
            physics: ph.clone(),
        };
        src.measure_lengths(&s2, &p, &s2.nominal, 0)
            .unwrap_or_else(|e| panic!("{e}"))
    };
    (s, physics, readings)
}

/// The analytic machine with backlash reads its gauges as it reads its calibration touches:
/// each carriage on the flank its statics decide, the encoders on the nuts. The flanks do not
/// depend on the width, so every gauge error through the true model grows linearly with it
/// (E(2b) − E(b) = E(b) − E(0), to the nm the forward kinematics' curvature leaves), and is
/// nothing without backlash.
#[test]
fn analytic_backlash_enters_the_gauge_readings_linearly() {
    let (s, _, readings) = analytic_backlash();
    let errors = |b: f64| -> Vec<f64> {
        let r = readings(b);
        let f = length_test_through(&r, &QualifiedProbe::nominal(s.ball_radius), &s.truth, &MPE).unwrap();
        assert!(f.is_complete(), "{:?}", f.misses);
        f.report.results.iter().map(|r| r.error_m).collect()
    };
    let (e0, e1, e2) = (errors(0.0), errors(10e-6), errors(20e-6));
    assert!(e0.iter().all(|e| e.abs() < 1e-9), "{e0:?}");
    for (a, b) in e1.iter().zip(&e2) {
        assert!((b - 2.0 * a).abs() < 1e-9, "E(10 µm) {a}, E(20 µm) {b}");
    }
    // The two faces are approached from opposite sides: some carriage changes flank between
    // them on some gauge, so the backlash shows in E.
    let worst = e1.iter().fold(0.0f64, |m, e| m.max(e.abs()));
    assert!(worst > 1e-6, "largest |E| at 10 µm of backlash: {worst} m");
}

/// A backlash-aware controller's compensation of the gauge readings (`lab::compensate_lengths`)
/// on the analytic machine with 10 µm of backlash on every screw: with the true flanks and the
/// true widths it gives back, touch by touch, the readings of the same machine without
/// backlash (the same noise draws), so E through the true model is nothing again; so does the
/// load model given the machine's own masses, friction, probe and geometry.
#[test]
fn compensating_the_true_flanks_gives_back_the_backlash_free_readings() {
    use pcmm::lab::compensate_lengths;
    use pcmm::mechanics::{FlankCompensation, FlankModel};
    let (s, physics, readings) = analytic_backlash();
    let (free, play) = (readings(0.0), readings(10e-6));
    let comp = |model| FlankCompensation {
        model,
        physics: physics.clone(),
        geometry: s.truth,
        width: [10e-6; 3],
        margin: 0.2,
    };
    let qs = |r: &LengthReadings| -> Vec<[f64; 3]> {
        let mut out = Vec::new();
        for rd in r.readings.iter().flatten() {
            out.extend(rd.gauge.iter().flatten().map(|t| t.q));
            out.extend(rd.bar.iter().flatten().map(|t| t.q));
        }
        out
    };
    let truth = compensate_lengths(&play, &comp(FlankModel::Truth)).unwrap_or_else(|e| panic!("{e}"));
    let (q_free, q_play, q_truth) = (qs(&free), qs(&play), qs(&truth));
    assert_eq!(q_free.len(), q_truth.len());
    let worst = |a: &[[f64; 3]], b: &[[f64; 3]]| {
        a.iter()
            .zip(b)
            .flat_map(|(x, y)| (0..3).map(move |i| (x[i] - y[i]).abs()))
            .fold(0.0f64, f64::max)
    };
    // Uncompensated, every carriage reads b/2 off; compensated, the free machine's readings.
    assert!(
        (worst(&q_free, &q_play) - 5e-6).abs() < 1e-12,
        "{}",
        worst(&q_free, &q_play)
    );
    assert!(worst(&q_free, &q_truth) < 1e-15, "{}", worst(&q_free, &q_truth));
    let probe = QualifiedProbe::nominal(s.ball_radius);
    let e_max = |r: &LengthReadings| {
        let f = length_test_through(r, &probe, &s.truth, &MPE).unwrap();
        assert!(f.is_complete(), "{:?}", f.misses);
        f.report.e0_max_m
    };
    assert!(e_max(&play) > 1e-6, "{}", e_max(&play));
    assert!(e_max(&truth) < 1e-9, "{}", e_max(&truth));
    // The load model on the machine's own physics and geometry: the truth's flank at every
    // carriage, also those within its margin (a test reading is compensated by the model's
    // best guess, not left out).
    let load = qs(&compensate_lengths(&play, &comp(FlankModel::Load)).unwrap_or_else(|e| panic!("{e}")));
    assert!(worst(&load, &q_truth) < 1e-15, "{}", worst(&load, &q_truth));
}
