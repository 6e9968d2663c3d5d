use nalgebra::{DMatrix, DVector, Vector3};

use super::synth::{iso_angles, iso_normals, range, sphere_touches};
use crate::mechanism::ProbeSpec;
use crate::metrology::iso10360_5::{ProbeCorrection, ProbingTestError, evaluate_iso10360_5, iso10360_5_plan};
use crate::metrology::pretravel_map::PretravelBasis;
use crate::metrology::qualification::{QualificationSettings, QualifiedProbe, ReferenceSphere, qualify};
use crate::metrology::sphere_fit::SphereFitSettings;
use crate::metrology::{ProbeTouch, TouchError};
use crate::plan::{Layout, normals};

const R: f64 = 0.0127;
const BALL: f64 = 1e-3;

fn centre() -> Vector3<f64> {
    Vector3::new(-0.041, 0.058, 0.196)
}

fn sphere() -> ReferenceSphere {
    ReferenceSphere {
        diameter_m: 2.0 * R,
        u_diameter_m: 0.0,
    }
}

#[test]
fn the_plan_is_the_standard_pattern() {
    let plan = iso10360_5_plan(&centre(), 2.0 * R, BALL);
    assert_eq!(plan.len(), 25);
    for (t, n) in plan.iter().zip(iso_normals()) {
        assert!((t.centre - (centre() + n * (R + BALL))).amax() < 1e-15);
        assert!((t.direction + n).amax() < 1e-15);
    }
}

#[test]
fn an_ideal_machine_and_probe_show_no_form_or_size_error() {
    let touches = iso10360_5_plan(&centre(), 2.0 * R, BALL);
    let t = evaluate_iso10360_5(
        &touches,
        &sphere(),
        &QualifiedProbe::nominal(BALL),
        &SphereFitSettings::default(),
    )
    .unwrap();
    assert!(t.form_m < 1e-15 && t.size_m < 1e-15, "{} {}", t.form_m, t.size_m);
    assert_eq!(t.correction, ProbeCorrection::EffectiveRadius(BALL));
    assert_eq!(t.form_label(), "P_Form.Sph.1x25::SS:Tact");
    assert_eq!(t.size_label(), "P_Size.Sph.1x25::SS:Tact");
    // The corrected points are on the surface.
    for p in &t.points {
        assert!(((p - centre()).norm() - R).abs() < 1e-15);
    }
}

/// Lobing a·sinφ·cos 3θ and no map: the ball centres lie at R + r − δ0 − a·sinφ_i·cos 3θ_i.
/// The least-squares sphere absorbs what of that displacement is a centre shift or a radius
/// change; the rest is the form. Linearised, the residuals are (I − A(AᵀA)⁻¹Aᵀ)·v with
/// v_i = −a·sinφ_i·cos 3θ_i and A = [n_i, 1], here from the pattern's angles. The raw range of
/// a·sinφ·cos 3θ over the pattern is 2a (the equator has cos 3θ = ±1). The 4-point rings see
/// cos 3θ as cos θ, a centre shift along x, and the fit follows them: that shift adds
/// ∓s·cos θ to the equator's points, so P_Form is 2.354·a, not 2a (docs/metrology.md).
#[test]
fn lobing_without_a_map_is_the_form_the_pattern_leaves() {
    let (a, delta0) = (0.5e-6, 1.8e-6);
    let lobing = |n: &Vector3<f64>| a * n.x.hypot(n.y) * (3.0 * n.y.atan2(n.x)).cos();
    let touches = sphere_touches(&centre(), R, BALL, &iso_normals(), |n| delta0 + lobing(n));
    let probe = QualifiedProbe::nominal(BALL - delta0);
    let t = evaluate_iso10360_5(&touches, &sphere(), &probe, &SphereFitSettings::default()).unwrap();
    let angles = iso_angles();
    let v = DVector::from_iterator(
        angles.len(),
        angles
            .iter()
            .map(|&(p, az): &(f64, f64)| -a * p.to_radians().sin() * (3.0 * az.to_radians()).cos()),
    );
    let ns = iso_normals();
    let design = DMatrix::from_fn(ns.len(), 4, |i, j| if j < 3 { ns[i][j] } else { 1.0 });
    let hat = &design * (design.transpose() * &design).try_inverse().unwrap() * design.transpose();
    let residual = &v - hat * &v;
    let expected = range(residual.iter().copied());
    let raw = range(v.iter().copied());
    assert!((raw - 2.0 * a).abs() < 1e-18);
    assert!((t.form_m - expected).abs() < 1e-13, "{} vs {expected}", t.form_m);
    assert!((expected / raw - 1.1768).abs() < 1e-4, "{expected} of {raw}");
    // The lobing has no mean over the pattern: no size error, but for second-order terms
    // (the centre shift s ≈ 0.3 µm gives ~s²/ρ).
    assert!(t.size_m < 1e-12, "{}", t.size_m);
}

/// With the map qualified on another point set (100 touches down to 100°), the twin's TP20 law
/// leaves no form on the ISO pattern; with one effective radius, the form of the ball centres.
#[test]
fn the_map_removes_the_probe_law_from_the_form() {
    let p = ProbeSpec::tp20(0, BALL);
    let law = |n: &Vector3<f64>| p.pretravel(n);
    let qualification = sphere_touches(
        &Vector3::new(0.02, 0.01, 0.15),
        R,
        BALL,
        &normals(
            Layout::Cap {
                max_polar: 100f64.to_radians(),
            },
            100,
        ),
        law,
    );
    let test = sphere_touches(&centre(), R, BALL, &iso_normals(), law);
    let s = SphereFitSettings::default();
    let mapped = qualify(
        &qualification,
        &sphere(),
        BALL,
        &QualificationSettings::with_map(PretravelBasis::default()),
    )
    .unwrap();
    let t = evaluate_iso10360_5(&test, &sphere(), &mapped, &s).unwrap();
    assert_eq!(t.correction, ProbeCorrection::Map);
    assert!(t.form_m < 1e-15 && t.size_m < 1e-15, "{} {}", t.form_m, t.size_m);
    let plain = qualify(&qualification, &sphere(), BALL, &QualificationSettings::default()).unwrap();
    let t = evaluate_iso10360_5(&test, &sphere(), &plain, &s).unwrap();
    // One number moves every point radially alike: the form is that of the ball centres.
    let centres: Vec<Vector3<f64>> = test.iter().map(|t| t.centre).collect();
    let of_centres = crate::metrology::sphere_fit::fit_sphere(&centres, &s).unwrap();
    assert!((t.form_m - of_centres.form_range()).abs() < 1e-15);
    assert!((t.form_m - 1.6256e-6).abs() < 0.0001e-6, "{}", t.form_m);
    assert!((t.fitted_diameter_m - (of_centres.diameter() - 2.0 * plain.effective_radius_m)).abs() < 1e-15);
}

/// An effective radius Δr too large puts every corrected point Δr inside the surface: the size
/// error is −2Δr, the form unchanged.
#[test]
fn a_radius_error_is_a_size_error_of_twice_it() {
    let touches = iso10360_5_plan(&centre(), 2.0 * R, BALL);
    let dr = 0.3e-6;
    let t = evaluate_iso10360_5(
        &touches,
        &sphere(),
        &QualifiedProbe::nominal(BALL + dr),
        &SphereFitSettings::default(),
    )
    .unwrap();
    assert!((t.size_error_m + 2.0 * dr).abs() < 1e-15, "{}", t.size_error_m);
    assert!((t.size_m - 2.0 * dr).abs() < 1e-15 && t.form_m < 1e-15);
}

#[test]
fn bad_input_is_refused() {
    let touches = iso10360_5_plan(&centre(), 2.0 * R, BALL);
    let probe = QualifiedProbe::nominal(BALL);
    let s = SphereFitSettings::default();
    let bad = ReferenceSphere {
        diameter_m: f64::NAN,
        u_diameter_m: 0.0,
    };
    assert!(matches!(
        evaluate_iso10360_5(&touches, &bad, &probe, &s),
        Err(ProbingTestError::InvalidSphere { .. })
    ));
    let mut flipped = touches.clone();
    flipped[24] = ProbeTouch::new(flipped[24].centre, -flipped[24].direction);
    assert!(matches!(
        evaluate_iso10360_5(&flipped, &sphere(), &probe, &s),
        Err(ProbingTestError::Touch(TouchError::AwayFromSurface {
            index: 24,
            ..
        }))
    ));
    assert!(matches!(
        evaluate_iso10360_5(&touches[..3], &sphere(), &probe, &s),
        Err(ProbingTestError::Fit(_))
    ));
}
