//! The lab day on the analytic machine, where every figure has an independent answer.

use nalgebra::Vector3;

use super::*;
use crate::identify::Touch;
use crate::kinematics::{Params, inverse};
use crate::scenario::parse_scenario;

const SCENARIO: &str = r#"
name = "lab"
seed = 3
[machine]
stroke_mm = [0.0, 360.0]
[machine.nominal]
rod_length_mm = [290.0, 290.0, 290.0]
carriage_offset_error_mm = [0.0, 0.0, 0.0]
probe_length_mm = 20.0
[machine.true]
rod_length_mm = [290.0, 290.0, 290.0]
carriage_offset_error_mm = [0.0, 0.0, 0.0]
probe_length_mm = 20.0
[probe]
ball_diameter_mm = 2.0
[[artifact]]
center_mm = [0.0, 0.0, 150.0]
diameter_mm = 25.4
[plan]
layout = "cap"
max_polar_deg = 60.0
points_per_sphere = 25
[[case]]
name = "rods"
spheres = [1]
unknowns = ["l0", "l1", "l2"]
[qualification]
artifact = 1
[acceptance]
mpe_p_form_um = 2.0
"#;

fn scenario() -> Scenario {
    parse_scenario(SCENARIO, "lab.toml").expect("valid")
}

/// Exact readings of the true machine at the planned tips moved `shift` (m) along each
/// point's normal (a pre-travel of −shift).
fn touches_at(params: &Params, planned: &[PlannedPoint], shift: impl Fn(&Vector3<f64>) -> f64) -> Vec<Touch> {
    planned
        .iter()
        .map(|p| Touch {
            q: inverse(params, &(p.tip + p.normal * shift(&p.normal))).expect("reachable"),
            sphere: p.sphere,
            approach: Some(p.direction.into()),
        })
        .collect()
}

#[test]
fn the_plans_are_the_iso_pattern_on_the_true_sphere_and_turned_for_the_test() {
    let s = scenario();
    let q = qualification_plan(&s).expect("qualification");
    let t = probing_test_plan(&s).expect("acceptance");
    assert_eq!((q.len(), t.len()), (25, 25));
    let c = s.artifacts[0].center;
    for p in q.iter().chain(&t) {
        assert!(((p.tip - c).norm() - 0.0137).abs() < 1e-12);
        assert!((p.direction + p.normal).norm() < 1e-15);
    }
    // The same rings, other azimuths: no point of the test but the pole is a qualification
    // point.
    for p in t.iter().filter(|p| p.normal.z < 1.0 - 1e-12) {
        assert!(q.iter().all(|x| (x.tip - p.tip).norm() > 1e-4), "{:?}", p.tip);
    }
}

#[test]
fn a_uniform_pretravel_is_found_as_the_effective_radius_and_leaves_no_form_error() {
    let s = scenario();
    let q = qualification_plan(&s).unwrap();
    let t = probing_test_plan(&s).unwrap();
    // 1.5 µm of pre-travel in every direction: the centres lie 1.5 µm inside.
    let pre = 1.5e-6;
    let qt = touches_at(&s.truth, &q, |_| -pre);
    let tt = touches_at(&s.truth, &t, |_| -pre);
    let f = model_figures(&s, "nominal".into(), &s.nominal, Some(&qt), Some(&tt));
    let probe = f.probe.unwrap().unwrap();
    assert!(
        (probe.effective_radius_m - (1e-3 - pre)).abs() < 1e-12,
        "{}",
        probe.effective_radius_m
    );
    let test = f.probing.unwrap().unwrap();
    assert!(test.form_m < 1e-12 && test.size_m < 1e-12, "{test:?}");
    // Unqualified (the nominal ball), the same touches read the sphere 2·1.5 µm small.
    let mut s2 = s.clone();
    s2.qualification = None;
    let f2 = model_figures(&s2, "nominal".into(), &s2.nominal, None, Some(&tt));
    let test2 = f2.probing.unwrap().unwrap();
    assert!(
        (test2.size_error_m + 2.0 * pre).abs() < 1e-12,
        "{}",
        test2.size_error_m
    );
}

#[test]
fn a_three_lobe_pretravel_shows_as_form_error_of_its_range() {
    let s = scenario();
    let q = qualification_plan(&s).unwrap();
    let t = probing_test_plan(&s).unwrap();
    // δ(n) = 1 µm + 0.5 µm·cos 3φ·sin θ: the form error is the range of δ over the test's
    // normals, computed here directly.
    let delta = |n: &Vector3<f64>| 1e-6 + 0.5e-6 * (3.0 * n.y.atan2(n.x)).cos() * n.xy().norm();
    let qt = touches_at(&s.truth, &q, |n| -delta(n));
    let tt = touches_at(&s.truth, &t, |n| -delta(n));
    let f = model_figures(&s, "nominal".into(), &s.nominal, Some(&qt), Some(&tt));
    let test = f.probing.unwrap().unwrap();
    let d: Vec<f64> = t.iter().map(|p| delta(&p.normal)).collect();
    let range = d.iter().copied().fold(f64::MIN, f64::max) - d.iter().copied().fold(f64::MAX, f64::min);
    // The fit absorbs a little of the lobing into its centre; the form error is the range of
    // the residuals, within 10 % of the pre-travel's range.
    assert!(
        (test.form_m - range).abs() < 0.1 * range,
        "{} vs {range}",
        test.form_m
    );
}

#[test]
fn qualifying_through_a_wrong_model_costs_radius() {
    // The nominal model believes rods 0.2 mm short: the same touches seen through it give
    // another radius; through the true model, the right one.
    let mut s = scenario();
    s.truth.rod = [290.2e-3, 290.1e-3, 290.05e-3];
    let q = qualification_plan(&s).unwrap();
    let qt = touches_at(&s.truth, &q, |_| 0.0);
    let spec = s.qualification.clone().unwrap();
    let right = qualify_through(&spec, s.ball_radius, &s.truth, &qt).unwrap();
    let wrong = qualify_through(&spec, s.ball_radius, &s.nominal, &qt).unwrap();
    assert!((right.effective_radius_m - 1e-3).abs() < 1e-11);
    assert!(
        (wrong.effective_radius_m - 1e-3).abs() > 1e-8,
        "{}",
        wrong.effective_radius_m
    );
}

#[test]
fn spreads_and_summaries_count_only_what_exists() {
    assert_eq!(Spread::of(&[]).mean, None);
    let s = Spread::of(&[1.0, 3.0]);
    assert_eq!((s.count, s.mean, s.max), (2, Some(2.0), Some(3.0)));
    assert!((s.std.unwrap() - 2f64.sqrt()).abs() < 1e-15);
    assert!(summarize(&[]).is_empty());
}

/// A direction-dependent radius per touch (a qualified map) in the identification: touches
/// made at `R + r + Δ(n)` identify the true rods exactly with the offsets, and with a bias
/// without them.
#[test]
fn per_touch_probe_offsets_take_a_direction_dependent_radius_out_of_the_fit() {
    use crate::identify::{Problem, SolverSettings, Unknown, solve};
    let mut s = scenario();
    s.truth.rod = [290.03e-3, 289.98e-3, 290.01e-3];
    let case = s.cases[0].clone();
    let planned = s.plan_for(&case);
    // Δ(n) = −1 µm·(1 − n_z): a pre-travel growing from the pole to the rim.
    let delta = |n: &Vector3<f64>| -1e-6 * (1.0 - n.z);
    let touches = touches_at(&s.truth, &planned, |n| delta(n));
    let mut base = s.nominal_model();
    base.centers = vec![s.artifacts[0].center];
    let rods = |base: crate::identify::Model| {
        let p = Problem {
            touches: touches.clone(),
            unknowns: case.unknowns.clone(),
            base,
        };
        let id = solve(&p, &SolverSettings::default(), &mut ());
        assert!(id.converged());
        [0, 1, 2].map(|i| id.model.get(Unknown::Rod(i)) - s.truth.rod[i])
    };
    let biased = rods(base.clone());
    assert!(biased.iter().any(|e| e.abs() > 1e-7), "{biased:?}");
    base.probe_offsets = planned.iter().map(|p| delta(&p.normal)).collect();
    let exact = rods(base);
    assert!(exact.iter().all(|e| e.abs() < 1e-10), "{exact:?}");
}

/// ISO 10360-2 on the analytic machine with rod errors, seen through the nominal model: every
/// gauge's error is what the forward kinematics of the nominal model make of the true
/// machine's readings at the two faces, computed here directly (to 1 nm); on the true model
/// every error vanishes.
#[test]
fn length_errors_are_the_nominal_model_s_reading_of_the_true_faces() {
    use crate::kinematics::forward;
    use crate::metrology::iso10360_2::Mpe;
    let mut s = scenario();
    s.truth.rod = [290.03e-3, 289.98e-3, 290.01e-3];
    s.truth.dq = [20e-6, -10e-6, 5e-6];
    let plan = length_plan(&s).unwrap();
    use crate::source::TouchSource;
    let readings = crate::source::AnalyticSource
        .measure_lengths(&s, &plan, &s.nominal, 0)
        .unwrap();
    let probe = QualifiedProbe::nominal(s.ball_radius);
    let mpe = Mpe::new(5.0, 150.0);
    let through_nominal = length_test_through(&readings, &probe, &s.nominal, &mpe).unwrap();
    assert_eq!(through_nominal.report.results.len(), 7 * 5 * 3);
    let r = s.ball_radius;
    for res in &through_nominal.report.results {
        let planned = plan
            .lengths
            .iter()
            .find(|p| p.line == res.record.line && p.length_index == res.record.length_index)
            .unwrap();
        let g = &planned.gauge;
        let seen = |face: &crate::metrology::iso10360_2::GaugeFace| {
            let q = inverse(&s.truth, &(face.centre_m + face.normal * r)).unwrap();
            forward(&s.nominal, &q).unwrap() - face.normal * r
        };
        let u = (g.face_b.centre_m - g.face_a.centre_m).normalize();
        let e = (seen(&g.face_b) - seen(&g.face_a)).dot(&u) - g.calibrated_length_m;
        assert!(
            (res.error_m - e).abs() < 1e-9,
            "{}: {} vs {e}",
            res.record.line,
            res.error_m
        );
    }
    // 30-50 µm of rod error: the lengths are tens of µm off and the test fails.
    assert!(through_nominal.report.e0_max_m > 10e-6 && !through_nominal.report.conforms);
    let through_truth = length_test_through(&readings, &probe, &s.truth, &mpe).unwrap();
    assert!(
        through_truth.report.e0_max_m < 1e-9,
        "{}",
        through_truth.report.e0_max_m
    );
    assert!(through_truth.ball_bar_e_max_m.unwrap() < 1e-9);
    assert!(through_truth.report.conforms);
}
