//! Synthetic touches: exact geometry plus a pre-travel law, optionally with Gaussian scatter.

use nalgebra::Vector3;
use rand::Rng;
use rand_chacha::ChaCha20Rng;
use rand_distr::{Distribution, StandardNormal};

use crate::metrology::ProbeTouch;
use crate::numerics::rng_for;

/// A unit vector at polar angle `polar_deg` from +z and azimuth `azimuth_deg`.
pub fn direction(polar_deg: f64, azimuth_deg: f64) -> Vector3<f64> {
    let (p, a) = (polar_deg.to_radians(), azimuth_deg.to_radians());
    Vector3::new(p.sin() * a.cos(), p.sin() * a.sin(), p.cos())
}

/// The ISO 10360-5 pattern built from its definition (pole; 4 at 22.5° from 0°; 8 at 45°
/// from 22.5°; 4 at 67.5° from 45°; 8 on the equator from 0°), as (polar, azimuth) in degrees.
pub fn iso_angles() -> Vec<(f64, f64)> {
    let mut v = vec![(0.0, 0.0)];
    for (count, polar, offset) in [(4, 22.5, 0.0), (8, 45.0, 22.5), (4, 67.5, 45.0), (8, 90.0, 0.0)] {
        for j in 0..count {
            v.push((polar, offset + 360.0 * f64::from(j) / f64::from(count)));
        }
    }
    v
}

/// The ISO pattern's unit normals.
pub fn iso_normals() -> Vec<Vector3<f64>> {
    iso_angles().into_iter().map(|(p, a)| direction(p, a)).collect()
}

/// Rings of `per_ring` equally spaced azimuths (from 0°) at each of `polars_deg`.
pub fn rings(polars_deg: &[f64], per_ring: u32) -> Vec<Vector3<f64>> {
    polars_deg
        .iter()
        .flat_map(|&p| (0..per_ring).map(move |j| direction(p, 360.0 * f64::from(j) / f64::from(per_ring))))
        .collect()
}

/// Touches on a sphere of centre `c` and radius `big_r` by a ball of radius `r` whose
/// pre-travel along n is `pretravel(n)`: ball centre `c + (R + r − δ(n))·n`, approach `−n`.
pub fn sphere_touches(
    c: &Vector3<f64>,
    big_r: f64,
    r: f64,
    normals: &[Vector3<f64>],
    pretravel: impl Fn(&Vector3<f64>) -> f64,
) -> Vec<ProbeTouch> {
    normals
        .iter()
        .map(|n| ProbeTouch::new(c + n * (big_r + r - pretravel(n)), -n))
        .collect()
}

/// The same touches with Gaussian scatter σ along each normal (seeded stream).
pub fn scattered(touches: &[ProbeTouch], sigma: f64, seed: u64) -> Vec<ProbeTouch> {
    let mut rng: ChaCha20Rng = rng_for(seed, 7);
    touches
        .iter()
        .map(|t| {
            let z: f64 = StandardNormal.sample(&mut rng);
            ProbeTouch::new(t.centre - t.direction * (sigma * z), t.direction)
        })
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

/// max − min.
pub fn range(v: impl IntoIterator<Item = f64>) -> f64 {
    let (lo, hi) = v
        .into_iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), x| {
            (l.min(x), h.max(x))
        });
    hi - lo
}
