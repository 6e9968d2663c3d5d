//! The verification volume: where the identified model is checked over the workspace (the
//! paper's 1000 random points), and the points spread over it (pure geometry).

use nalgebra::Vector3;
use rand::Rng;
use serde::{Deserialize, Serialize};

/// The verification volume for the probe tip: a vertical cylinder (default r ≤ 100 mm,
/// z 120-240 mm; docs/geometry.md). Metres.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct VerificationVolume {
    /// Radius about the z axis (m).
    pub radius: f64,
    /// Lowest tip z (m).
    pub z_min: f64,
    /// Highest tip z (m).
    pub z_max: f64,
}

impl Default for VerificationVolume {
    fn default() -> Self {
        Self {
            radius: 0.100,
            z_min: 0.120,
            z_max: 0.240,
        }
    }
}

/// `n` points uniformly distributed in the volume.
pub fn sample_volume(volume: &VerificationVolume, n: usize, rng: &mut impl Rng) -> Vec<Vector3<f64>> {
    (0..n)
        .map(|_| {
            let r = volume.radius * rng.random::<f64>().sqrt();
            let phi = std::f64::consts::TAU * rng.random::<f64>();
            let z = volume.z_min + (volume.z_max - volume.z_min) * rng.random::<f64>();
            Vector3::new(r * phi.cos(), r * phi.sin(), z)
        })
        .collect()
}
