use nalgebra::Vector3;
use rand_distr::{Distribution, StandardNormal};

use super::synth::{direction, jitter, rings};
use crate::metrology::sphere_fit::{SphereFitError, SphereFitSettings, fit_sphere, fit_sphere_with_radius};
use crate::numerics::rng_for;
use crate::plan::{Layout, normals};

fn centre() -> Vector3<f64> {
    Vector3::new(0.121, -0.047, 0.183)
}
const R: f64 = 0.0137;

fn on_sphere(ns: &[Vector3<f64>]) -> Vec<Vector3<f64>> {
    ns.iter().map(|n| centre() + n * R).collect()
}

#[test]
fn exact_points_are_recovered_to_rounding() {
    let s = SphereFitSettings::default();
    for (name, ns) in [
        ("full sphere", normals(Layout::Full, 40)),
        ("iso pattern", normals(Layout::Iso10360, 25)),
        (
            "30° cap",
            normals(
                Layout::Cap {
                    max_polar: 30f64.to_radians(),
                },
                30,
            ),
        ),
    ] {
        let pts = on_sphere(&ns);
        let f = fit_sphere(&pts, &s).unwrap();
        assert!(
            (f.centre - centre()).amax() < 1e-14,
            "{name}: {:?}",
            f.centre - centre()
        );
        assert!((f.radius - R).abs() < 1e-14, "{name}: {}", f.radius - R);
        assert!(f.residuals.iter().all(|r| r.abs() < 1e-12), "{name}");
        assert_eq!(f.dof, pts.len() - 4);
        assert!(
            f.sigma_hat.unwrap() < 1e-12 && f.iterations <= 5,
            "{name}: {} iterations",
            f.iterations
        );
        // The fixed-radius fit finds the same centre.
        let g = fit_sphere_with_radius(&pts, R, &s).unwrap();
        assert!((g.centre - centre()).amax() < 1e-12, "{name}");
        assert!(g.radius_fixed && g.u_radius.is_none() && g.dof == pts.len() - 3);
    }
}

#[test]
fn a_wrong_fixed_radius_leaves_the_difference_in_the_residuals() {
    // Points on a full, symmetric set; held to R + 1 µm, every residual is −1 µm and the
    // centre does not move (by symmetry, the points pull it equally every way).
    let pts = on_sphere(&rings(&[0.0, 45.0, 90.0, 135.0, 180.0], 8));
    let f = fit_sphere_with_radius(&pts, R + 1e-6, &SphereFitSettings::default()).unwrap();
    assert!((f.centre - centre()).amax() < 1e-12);
    assert!(f.residuals.iter().all(|r| (r + 1e-6).abs() < 1e-12));
}

/// The reported standard uncertainties match the Monte-Carlo spread of the fit over noise
/// draws (2000 fits: the spread's own relative standard error is 1/sqrt(2·2000) = 1.6 %, so
/// 6 % is ~4 of it), and σ̂ estimates the noise.
#[test]
fn uncertainties_match_a_monte_carlo_spread() {
    let sigma = 1e-6;
    let ns = normals(Layout::Iso10360, 25);
    let exact = on_sphere(&ns);
    let mut rng = rng_for(11, 0);
    let trials = 2000;
    let (mut fits, mut u_r, mut u_c, mut sig) = (Vec::new(), 0.0, Vector3::zeros(), 0.0);
    for _ in 0..trials {
        // Scatter along the radius only: the model's assumption.
        let pts: Vec<Vector3<f64>> = exact
            .iter()
            .zip(&ns)
            .map(|(p, n)| {
                let z: f64 = StandardNormal.sample(&mut rng);
                p + n * (sigma * z)
            })
            .collect();
        let f = fit_sphere(&pts, &SphereFitSettings::default()).unwrap();
        u_r += f.u_radius.unwrap() / trials as f64;
        u_c += f.u_centre.unwrap() / trials as f64;
        sig += f.sigma_hat.unwrap().powi(2) / trials as f64;
        fits.push(f);
    }
    let spread = |get: &dyn Fn(&crate::metrology::sphere_fit::SphereFit) -> f64| {
        let m = fits.iter().map(get).sum::<f64>() / trials as f64;
        (fits.iter().map(|f| (get(f) - m).powi(2)).sum::<f64>() / (trials - 1) as f64).sqrt()
    };
    let sr = spread(&|f| f.radius);
    assert!(
        (u_r / sr - 1.0).abs() < 0.06,
        "radius: reported {u_r:e}, spread {sr:e}"
    );
    for k in 0..3 {
        let sc = spread(&|f| f.centre[k]);
        assert!(
            (u_c[k] / sc - 1.0).abs() < 0.06,
            "centre {k}: reported {:e}, spread {sc:e}",
            u_c[k]
        );
    }
    // E[σ̂²] = σ² for the linearised model.
    assert!((sig.sqrt() / sigma - 1.0).abs() < 0.02, "σ̂ {}", sig.sqrt());
}

/// On a cap the centre along the cap's axis and the radius trade off. With rings of equally
/// spaced azimuths the x and y columns are orthogonal to the others, so the (c_z, ρ) block of
/// (JᵀJ)⁻¹ is the inverse of [[Σcos²φ, Σcos φ], [Σcos φ, N]]: correlation −Σcos φ/sqrt(N·Σcos²φ).
#[test]
fn a_cap_correlates_radius_and_axial_centre_as_the_geometry_says() {
    let polars = [0.0, 10.0, 20.0, 30.0];
    let ns = rings(&polars, 8);
    let mut pts = on_sphere(&ns);
    // A little scatter so that σ̂ > 0 (the correlation does not depend on it).
    let mut rng = rng_for(3, 0);
    pts = jitter(&pts, 1e-7, &mut rng);
    let f = fit_sphere(&pts, &SphereFitSettings::default()).unwrap();
    let cov = f.covariance.as_ref().unwrap();
    let corr = cov[(2, 3)] / (cov[(2, 2)] * cov[(3, 3)]).sqrt();
    let n = ns.len() as f64;
    let sc: f64 = ns.iter().map(|v| v.z).sum();
    let sc2: f64 = ns.iter().map(|v| v.z * v.z).sum();
    let expected = -sc / (n * sc2).sqrt();
    assert!((corr - expected).abs() < 1e-6, "{corr} vs {expected}");
    assert!(expected < -0.99);
    // The cap amplifies scatter: condition number and radius uncertainty well above the full
    // sphere's for the same noise.
    let full = fit_sphere(
        &jitter(&on_sphere(&normals(Layout::Full, 32)), 1e-7, &mut rng),
        &Default::default(),
    )
    .unwrap();
    assert!(
        f.condition_number > 10.0 * full.condition_number,
        "{} {}",
        f.condition_number,
        full.condition_number
    );
    assert!(f.u_radius.unwrap() > 5.0 * full.u_radius.unwrap());
}

#[test]
fn degenerate_sets_are_refused_with_the_reason() {
    let s = SphereFitSettings::default();
    let few = on_sphere(&normals(Layout::Full, 3));
    assert_eq!(
        fit_sphere(&few, &s).unwrap_err(),
        SphereFitError::TooFewPoints { given: 3, needed: 4 }
    );
    // A circle: coplanar.
    let circle = on_sphere(&rings(&[60.0], 12));
    assert!(matches!(
        fit_sphere(&circle, &s).unwrap_err(),
        SphereFitError::Coplanar { .. }
    ));
    assert!(matches!(
        fit_sphere_with_radius(&circle, R, &s).unwrap_err(),
        SphereFitError::Coplanar { .. }
    ));
    // A line, and one point repeated.
    let line: Vec<Vector3<f64>> = (0..6)
        .map(|i| centre() + Vector3::new(1.0, 2.0, 3.0) * (i as f64 * 1e-3))
        .collect();
    assert!(matches!(
        fit_sphere(&line, &s).unwrap_err(),
        SphereFitError::Collinear { .. }
    ));
    assert!(matches!(
        fit_sphere(&[centre(); 5], &s).unwrap_err(),
        SphereFitError::Collinear { .. }
    ));
    // Non-finite input names the point.
    let mut bad = on_sphere(&normals(Layout::Full, 10));
    bad[7].y = f64::NAN;
    assert_eq!(
        fit_sphere(&bad, &s).unwrap_err(),
        SphereFitError::NonFinite { index: 7 }
    );
    bad[7].y = f64::INFINITY;
    assert_eq!(
        fit_sphere(&bad, &s).unwrap_err(),
        SphereFitError::NonFinite { index: 7 }
    );
    let good = on_sphere(&normals(Layout::Full, 10));
    for r in [0.0, -1.0, f64::NAN] {
        assert!(matches!(
            fit_sphere_with_radius(&good, r, &s).unwrap_err(),
            SphereFitError::InvalidRadius { .. }
        ));
    }
    // A cap of 0.006° (1e-4 rad) half-angle: thick enough not to be a plane (its thickness is
    // ~β/4 of its extent, above 1e-6), but its fit amplifies scatter ~1/β² times.
    let tiny: Vec<Vector3<f64>> = on_sphere(&rings(&[0.0, 0.003, 0.006], 6));
    let e = fit_sphere(&tiny, &s).unwrap_err();
    assert!(
        matches!(e, SphereFitError::IllConditioned { condition_number, .. } if condition_number > 1e6),
        "{e}"
    );
    // Gauss-Newton stopped before converging.
    let mut rng = rng_for(5, 0);
    let noisy = jitter(&good, 1e-6, &mut rng);
    let mut stop = s;
    stop.solver.max_iterations = 0;
    assert!(matches!(
        fit_sphere(&noisy, &stop).unwrap_err(),
        SphereFitError::NotConverged { iterations: 0, .. }
    ));
    // Absurd magnitudes end in an error, never a NaN.
    let huge: Vec<Vector3<f64>> = good.iter().map(|p| p * 1e300).collect();
    assert!(fit_sphere(&huge, &s).is_err());
}

#[test]
fn messages_name_what_is_wrong() {
    let s = SphereFitSettings::default();
    let e = fit_sphere(&on_sphere(&rings(&[60.0], 12)), &s)
        .unwrap_err()
        .to_string();
    assert!(e.contains("plane") && e.contains("circle"), "{e}");
    let e = fit_sphere(&on_sphere(&[direction(0.0, 0.0)]), &s)
        .unwrap_err()
        .to_string();
    assert!(e.contains("1 points") && e.contains("at least 4"), "{e}");
}
