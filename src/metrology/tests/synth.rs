//! Synthetic touches: exact geometry plus a pre-travel law, optionally with Gaussian scatter.

use nalgebra::Vector3;
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};

/// A unit vector at polar angle `polar_deg` from +z and azimuth `azimuth_deg`.
pub fn direction(polar_deg: f64, azimuth_deg: f64) -> Vector3<f64> {
    let (p, a) = (polar_deg.to_radians(), azimuth_deg.to_radians());
    Vector3::new(p.sin() * a.cos(), p.sin() * a.sin(), p.cos())
}

/// Rings of `per_ring` equally spaced azimuths (from 0°) at each of `polars_deg`.
pub fn rings(polars_deg: &[f64], per_ring: u32) -> Vec<Vector3<f64>> {
    polars_deg
        .iter()
        .flat_map(|&p| (0..per_ring).map(move |j| direction(p, 360.0 * f64::from(j) / f64::from(per_ring))))
        .collect()
}

/// Points with Gaussian scatter σ in each coordinate (seeded stream).
pub fn jitter(points: &[Vector3<f64>], sigma: f64, rng: &mut impl Rng) -> Vec<Vector3<f64>> {
    points
        .iter()
        .map(|p| {
            let mut d = || -> f64 { StandardNormal.sample(&mut *rng) };
            p + Vector3::new(d(), d(), d()) * sigma
        })
        .collect()
}

