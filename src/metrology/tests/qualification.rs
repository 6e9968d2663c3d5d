use nalgebra::{DMatrix, DVector, Vector3};

use super::synth::{iso_normals, rings, scattered, sphere_touches};
use crate::mechanism::ProbeSpec;
use crate::metrology::pretravel_map::{MapTerm, PretravelBasis};
use crate::metrology::qualification::{QualificationError, QualificationSettings, ReferenceSphere, qualify};
use crate::metrology::{ProbeTouch, TouchError};
use crate::plan::{Layout, normals};

const R: f64 = 0.0127;
const BALL: f64 = 1e-3;

fn centre() -> Vector3<f64> {
    Vector3::new(0.035, -0.062, 0.171)
}

fn reference() -> ReferenceSphere {
    ReferenceSphere {
        diameter_m: 2.0 * R,
        u_diameter_m: 0.0,
    }
}

fn seat_map() -> QualificationSettings {
    QualificationSettings::with_map(PretravelBasis::default())
}

#[test]
fn an_ideal_probe_qualifies_at_its_nominal_radius() {
    let touches = sphere_touches(&centre(), R, BALL, &iso_normals(), |_| 0.0);
    let q = qualify(&touches, &reference(), BALL, &QualificationSettings::default()).unwrap();
    assert!(
        (q.effective_radius_m - BALL).abs() < 1e-14,
        "{}",
        q.effective_radius_m - BALL
    );
    assert!(q.u_effective_radius_m < 1e-14 && q.mean_pretravel_m().abs() < 1e-14);
    assert!(q.map.is_none());
    let fit = q.sphere_fit.as_ref().unwrap();
    assert!((fit.centre - centre()).amax() < 1e-14);
    // With the map: every coefficient ~0 and r0 = r.
    let q = qualify(&touches, &reference(), BALL, &seat_map()).unwrap();
    let map = q.map.as_ref().unwrap();
    assert!((map.radius_m - BALL).abs() < 1e-14 && map.coefficients_m.iter().all(|a| a.abs() < 1e-14));
    for n in iso_normals() {
        assert!((q.radius_along(&n) - BALL).abs() < 1e-14);
    }
}

/// A constant pre-travel δ0 is the mean pre-travel; the certificate's uncertainty adds to the
/// fit's in quadrature (u(D)/2).
#[test]
fn a_constant_pretravel_shortens_the_radius_and_the_certificate_adds_its_uncertainty() {
    let touches = scattered(
        &sphere_touches(&centre(), R, BALL, &iso_normals(), |_| 2e-6),
        0.2e-6,
        1,
    );
    let plain = qualify(&touches, &reference(), BALL, &QualificationSettings::default()).unwrap();
    let u_fit = plain.sphere_fit.as_ref().unwrap().u_radius.unwrap();
    assert!((plain.u_effective_radius_m - u_fit).abs() < 1e-18);
    assert!((plain.effective_radius_m - (BALL - 2e-6)).abs() < 4.0 * u_fit);
    let certified = ReferenceSphere {
        diameter_m: 2.0 * R,
        u_diameter_m: 0.2e-6,
    };
    let q = qualify(&touches, &certified, BALL, &QualificationSettings::default()).unwrap();
    assert!((q.u_effective_radius_m - u_fit.hypot(0.1e-6)).abs() < 1e-18);
    assert_eq!(q.effective_radius_m, plain.effective_radius_m);
}

/// A degree-1 pre-travel b·n puts the ball centres at c + (R + r − δ0 − b·n)·n, which is the
/// sphere of centre c − b and radius R + r − δ0 to second order: |m − (c − b)|² =
/// ρ² − (b·n)² + |b|². So the fit moves the centre by −b and leaves the radius: within
/// |b|²/(2ρ) = 1.4e-11 m here.
#[test]
fn a_degree_one_pretravel_is_absorbed_by_the_centre() {
    let b = Vector3::new(0.3e-6, -0.2e-6, 0.5e-6);
    let delta0 = 1.5e-6;
    let ns = normals(Layout::Full, 60);
    let touches = sphere_touches(&centre(), R, BALL, &ns, |n| delta0 + b.dot(n));
    let q = qualify(&touches, &reference(), BALL, &QualificationSettings::default()).unwrap();
    let fit = q.sphere_fit.as_ref().unwrap();
    let bound = b.norm_squared() / (2.0 * (R + BALL));
    assert!(bound < 1.5e-11);
    assert!(
        (fit.centre - (centre() - b)).amax() < bound,
        "{:?}",
        fit.centre - (centre() - b)
    );
    assert!((q.effective_radius_m - (BALL - delta0)).abs() < bound);
    assert!(fit.form_range() < 2.0 * bound, "{}", fit.form_range());
    // The same on the ISO pattern's hemisphere.
    let touches = sphere_touches(&centre(), R, BALL, &iso_normals(), |n| delta0 + b.dot(n));
    let q = qualify(&touches, &reference(), BALL, &QualificationSettings::default()).unwrap();
    assert!((q.effective_radius_m - (BALL - delta0)).abs() < bound);
}

/// The test's own design matrix of the default basis' model at the unit normals: columns
/// −n (centre), −1 (r0), −g_k(n), with g from the closed forms.
fn design(ns: &[Vector3<f64>], ratio: f64) -> DMatrix<f64> {
    DMatrix::from_fn(ns.len(), 8, |i, j| {
        let n = ns[i];
        let (s, c, t) = (n.x.hypot(n.y), n.z, n.y.atan2(n.x));
        let seat = 1.0 / (ratio * s + c);
        -match j {
            0..=2 => n[j],
            3 => 1.0,
            4 => seat,
            5 => seat * c * c,
            6 => s * (3.0 * t).cos(),
            _ => s * (3.0 * t).sin(),
        }
    })
}

const SET: [f64; 4] = [0.9e-6, 1.3e-6, 0.35e-6, -0.2e-6];

/// δ(n) = 0.4 µm − Σ a_k g_k(n): the effective radius r − 0.4 µm + Σ a_k g_k(n).
fn set_pretravel(n: &Vector3<f64>) -> f64 {
    let basis = PretravelBasis::default();
    0.4e-6
        - basis
            .terms()
            .iter()
            .zip(SET)
            .map(|(t, a)| a * t.value(n))
            .sum::<f64>()
}

/// A probe whose pre-travel is a map in the default basis (r − δ(n) = r − 0.4 µm + Σ a_k g_k)
/// is recovered: exactly from exact touches; from touches with 0.1 µm scatter within the bound
/// 4σ·sqrt(h_iᵀ(JᵀJ)⁻¹h_i) at each pattern direction (h = (1, g(n_i)), J the test's own design
/// matrix). The lever sqrt(hᵀ(JᵀJ)⁻¹h) is 2.04 at the pole, 1.99 on the 22.5° ring, 1.17 at
/// 45°, 0.63 at 67.5° and 0.50 on the equator: the bound is 0.82 µm at the pole
/// (docs/metrology.md).
#[test]
fn a_map_in_the_basis_is_recovered_at_every_pattern_direction() {
    let ns = iso_normals();
    let truth = |n: &Vector3<f64>| BALL - set_pretravel(n);
    let exact = sphere_touches(&centre(), R, BALL, &ns, set_pretravel);
    let q = qualify(&exact, &reference(), BALL, &seat_map()).unwrap();
    let map = q.map.as_ref().unwrap();
    for n in &ns {
        assert!(
            (q.radius_along(n) - truth(n)).abs() < 1e-12,
            "{}",
            q.radius_along(n) - truth(n)
        );
    }
    for (a, b) in map.coefficients_m.iter().zip(SET) {
        assert!((a - b).abs() < 1e-12, "{a} vs {b}");
    }
    assert!(
        map.polar_range_rad[0].abs() < 1e-6
            && (map.polar_range_rad[1] - std::f64::consts::FRAC_PI_2).abs() < 1e-6
    );
    // The bound for 0.1 µm scatter, from the test's own (JᵀJ)⁻¹.
    let j = design(&ns, PretravelBasis::TP20_FORCE_RATIO);
    let cofactor = (j.transpose() * &j).try_inverse().unwrap();
    let block = cofactor.view((3, 3), (5, 5)).into_owned();
    assert!(
        (&block - &map.cofactor).amax() < 1e-6 * block.amax(),
        "the map's cofactor"
    );
    let sigma = 0.1e-6;
    let lever = |n: &Vector3<f64>| {
        let h = DVector::from_fn(5, |k, _| {
            if k == 0 {
                1.0
            } else {
                -j[(ns.iter().position(|m| m == n).unwrap(), 3 + k)]
            }
        });
        h.dot(&(&block * &h)).sqrt()
    };
    let bound = ns.iter().map(|n| 4.0 * sigma * lever(n)).fold(0.0, f64::max);
    assert!(
        (bound - 0.815e-6).abs() < 0.001e-6,
        "the bound the docs state: {bound:e}"
    );
    for seed in 1..=20 {
        let noisy = scattered(&exact, sigma, seed);
        let q = qualify(&noisy, &reference(), BALL, &seat_map()).unwrap();
        for n in &ns {
            let err = (q.radius_along(n) - truth(n)).abs();
            assert!(err <= 4.0 * sigma * lever(n), "seed {seed}: {err:e} at {n:?}");
        }
    }
}

/// The twin's TP20 law (pre-travel F(n)/k(n) + lobing, `ProbeSpec::tp20(0, 1e-3)`) through the
/// default map: how well it represents the law, at the touches and between them (every sensed
/// direction of a dense check set over the same cap), with the force module's ratio and with
/// one 30 % off. The error for a contact normal n is as in
/// `a_harmonic_map_misses_the_cone_at_the_axis`. The figures are in docs/metrology.md.
#[test]
fn the_default_map_represents_the_twin_probe_law() {
    let p = ProbeSpec::tp20(0, BALL);
    let iso = iso_normals();
    let cap = |deg: f64, n: usize| {
        normals(
            Layout::Cap {
                max_polar: deg.to_radians(),
            },
            n,
        )
    };
    let ratio = PretravelBasis::TP20_FORCE_RATIO;
    // (name, touches, check set, force ratio, bound at the touches, bound between them, the
    // map fit's condition number)
    let cases = [
        ("ISO 25", iso.clone(), cap(90.0, 4000), ratio, 1e-15, 1e-15, 285.5),
        (
            "100 to 100°",
            cap(100.0, 100),
            cap(100.0, 4000),
            ratio,
            1e-15,
            1e-15,
            403.2,
        ),
        (
            "ISO 25, ratio −30 %",
            iso.clone(),
            cap(90.0, 4000),
            0.7 * ratio,
            0.0062e-6,
            0.108e-6,
            219.1,
        ),
        (
            "ISO 25, ratio +30 %",
            iso,
            cap(90.0, 4000),
            1.3 * ratio,
            0.0038e-6,
            0.086e-6,
            353.5,
        ),
        (
            "100 to 100°, ratio −30 %",
            cap(100.0, 100),
            cap(100.0, 4000),
            0.7 * ratio,
            0.0098e-6,
            0.187e-6,
            315.8,
        ),
    ];
    for (name, ns, check, force_ratio, at_touches, between, condition) in cases {
        assert!(ns.iter().all(|n| p.senses(n)));
        let touches = sphere_touches(&centre(), R, BALL, &ns, |n| p.pretravel(n));
        let basis = PretravelBasis::kinematic_seat(force_ratio).unwrap();
        let q = qualify(
            &touches,
            &reference(),
            BALL,
            &QualificationSettings::with_map(basis),
        )
        .unwrap();
        let map = q.map.as_ref().unwrap();
        let err = |n: &Vector3<f64>| {
            let v = centre() + n * (R + BALL - p.pretravel(n)) - map.centre_m;
            R + map.radius_along(&v) - v.norm()
        };
        let worst_touch = map.residuals_m.iter().map(|r| r.abs()).fold(0.0, f64::max);
        let worst_between = check
            .iter()
            .filter(|n| p.senses(n))
            .map(|n| err(n).abs())
            .fold(0.0, f64::max);
        assert!(worst_touch < at_touches, "{name}: {worst_touch:e}");
        assert!(
            (map.condition_number - condition).abs() < 0.1,
            "{name}: {}",
            map.condition_number
        );
        assert!(
            (map.condition_number - condition).abs() < 0.1,
            "{name}: {}",
            map.condition_number
        );
        assert!(worst_between < between, "{name}: {worst_between:e}");
        // Without a map, the one number leaves the whole variation as form.
        let plain = qualify(&touches, &reference(), BALL, &QualificationSettings::default()).unwrap();
        assert!(plain.sphere_fit.unwrap().form_range() > 1e-6);
    }
}

/// A harmonic map (zonal degree 2 and 3 with the lobing terms) cannot follow the law's cone at
/// the stylus axis. Its error for the contact normal n is the map's prediction of the ball
/// centre's distance from the fitted centre less the true distance:
/// `e(n) = D/2 + map(n') − ‖m(n) − c_fit‖`, m(n) = c + (D/2 + r − δ(n))·n the true ball centre
/// and n' its direction from c_fit (at a touch, minus its residual). The figures are in
/// docs/metrology.md.
#[test]
fn a_harmonic_map_misses_the_cone_at_the_axis() {
    let p = ProbeSpec::tp20(0, BALL);
    let basis = PretravelBasis::new(vec![
        MapTerm::zonal(2),
        MapTerm::zonal(3),
        MapTerm::LobingCos,
        MapTerm::LobingSin,
    ])
    .unwrap();
    let ns = iso_normals();
    let touches = sphere_touches(&centre(), R, BALL, &ns, |n| p.pretravel(n));
    let q = qualify(
        &touches,
        &reference(),
        BALL,
        &QualificationSettings::with_map(basis),
    )
    .unwrap();
    let map = q.map.as_ref().unwrap();
    let err = |n: &Vector3<f64>| {
        let m = centre() + n * (R + BALL - p.pretravel(n));
        let v = m - map.centre_m;
        R + map.radius_along(&v) - v.norm()
    };
    for (n, r) in ns.iter().zip(&map.residuals_m) {
        assert!((err(n) + r).abs() < 1e-14, "{} vs {r}", err(n));
    }
    let at_touches = map.residuals_m.iter().map(|r| r.abs()).fold(0.0, f64::max);
    let check = normals(
        Layout::Cap {
            max_polar: 90f64.to_radians(),
        },
        4000,
    );
    let (between, at) = check
        .iter()
        .map(|n| (err(n).abs(), n.z.acos().to_degrees()))
        .fold((0.0, 0.0), |a, b| if b.0 > a.0 { b } else { a });
    assert!((at_touches - 0.773e-6).abs() < 0.001e-6, "{at_touches:e}");
    assert!(
        (map.condition_number - 92.0).abs() < 0.1,
        "{}",
        map.condition_number
    );
    assert!(
        (map.condition_number - 92.0).abs() < 0.1,
        "{}",
        map.condition_number
    );
    assert!(
        (between - 0.466e-6).abs() < 0.001e-6 && (at - 12.4).abs() < 0.1,
        "{between:e} at {at}°"
    );
}

#[test]
fn maps_the_touches_cannot_determine_are_refused_with_what_is_missing() {
    let touches = sphere_touches(&centre(), R, BALL, &iso_normals(), |_| 1e-6);
    // Five zonal terms with r0 and the centre's z on five polar angles.
    let zonal = PretravelBasis::new(
        (2..=6)
            .map(MapTerm::zonal)
            .chain([MapTerm::LobingCos, MapTerm::LobingSin])
            .collect(),
    )
    .unwrap();
    let e = qualify(
        &touches,
        &reference(),
        BALL,
        &QualificationSettings::with_map(zonal),
    )
    .unwrap_err();
    let text = e.to_string();
    assert!(matches!(e, QualificationError::MapUndetermined { .. }), "{e}");
    assert!(
        text.contains("5 distinct polar angles") && text.contains("7 or more"),
        "{text}"
    );
    // Rings of four touches see cos 3θ as cos θ: the lobing is a centre shift to them.
    let four = rings(&[0.0, 30.0, 60.0, 90.0], 4);
    let t4 = sphere_touches(&centre(), R, BALL, &four, |_| 1e-6);
    let lob = PretravelBasis::new(vec![MapTerm::LobingCos, MapTerm::LobingSin]).unwrap();
    let e = qualify(&t4, &reference(), BALL, &QualificationSettings::with_map(lob)).unwrap_err();
    let text = e.to_string();
    assert!(
        text.contains("azimuth") && text.contains("lobing sinφ·") && text.contains("centre "),
        "{text}"
    );
    // More unknowns than touches.
    let many = PretravelBasis::harmonics(5).unwrap();
    let e = qualify(
        &touches,
        &reference(),
        BALL,
        &QualificationSettings::with_map(many),
    )
    .unwrap_err();
    assert_eq!(
        e,
        QualificationError::TooFewTouchesForMap {
            given: 25,
            needed: 36,
            terms: 32
        }
    );
    // Determined, but poorly: P2…P4 with the lobing on the ISO pattern (condition ~1.3e3).
    let poor = PretravelBasis::new(
        (2..=4)
            .map(MapTerm::zonal)
            .chain([MapTerm::LobingCos, MapTerm::LobingSin])
            .collect(),
    )
    .unwrap();
    let e = qualify(
        &touches,
        &reference(),
        BALL,
        &QualificationSettings::with_map(poor),
    )
    .unwrap_err();
    assert!(
        matches!(e, QualificationError::MapIllConditioned { condition_number, .. } if condition_number > 1e3),
        "{e}"
    );
}

#[test]
fn bad_input_is_refused_by_name() {
    let touches = sphere_touches(&centre(), R, BALL, &iso_normals(), |_| 1e-6);
    let s = QualificationSettings::default();
    let bad = ReferenceSphere {
        diameter_m: -1.0,
        u_diameter_m: 0.0,
    };
    assert!(matches!(
        qualify(&touches, &bad, BALL, &s),
        Err(QualificationError::InvalidSphere { .. })
    ));
    let bad = ReferenceSphere {
        diameter_m: 0.0254,
        u_diameter_m: f64::NAN,
    };
    assert!(matches!(
        qualify(&touches, &bad, BALL, &s),
        Err(QualificationError::InvalidSphere { .. })
    ));
    assert!(matches!(
        qualify(&touches, &reference(), 0.0, &s),
        Err(QualificationError::InvalidNominalRadius { .. })
    ));
    assert_eq!(
        qualify(&touches[..4], &reference(), BALL, &s),
        Err(QualificationError::TooFewTouches { given: 4 })
    );
    // A sphere certified larger than the ball centres' sphere.
    let big = ReferenceSphere {
        diameter_m: 2.0 * (R + 2e-3),
        u_diameter_m: 0.0,
    };
    let e = qualify(&touches, &big, BALL, &s).unwrap_err();
    assert!(
        matches!(e, QualificationError::NonPositiveRadius { .. }) && e.to_string().contains("wrong sphere"),
        "{e}"
    );
    // The outward normal given as the approach direction.
    let mut flipped = touches.clone();
    flipped[3] = ProbeTouch::new(flipped[3].centre, -flipped[3].direction);
    assert!(matches!(
        qualify(&flipped, &reference(), BALL, &s),
        Err(QualificationError::Touch(TouchError::AwayFromSurface {
            index: 3,
            ..
        }))
    ));
    let mut nan = touches;
    nan[0].centre.z = f64::NAN;
    assert!(matches!(
        qualify(&nan, &reference(), BALL, &s),
        Err(QualificationError::Touch(TouchError::NonFinite { index: 0, .. }))
    ));
}
