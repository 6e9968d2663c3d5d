use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// Unit vectors of the three linear axes in the base plane (eq. 1): `u_0 = (0, 1, 0)`,
/// `u_1 = (−√3/2, −1/2, 0)`, `u_2 = (√3/2, −1/2, 0)`.
pub const AXES: [[f64; 2]; 3] = [
    [0.0, 1.0],
    [-0.866_025_403_784_438_6, -0.5],
    [0.866_025_403_784_438_6, -0.5],
];

/// Kinematic parameters of the virtual link model. All lengths in metres.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Params {
    /// Virtual rod lengths `l_0, l_1, l_2` in metres.
    pub rod: [f64; 3],
    /// Carriage zero-offset errors `Δq_0, Δq_1, Δq_2` in metres: virtual carriage position
    /// `q_i = q^m_i + Δq_i`, with `q^m_i` the encoder-derived position.
    pub dq: [f64; 3],
    /// Probe length `l_p` in metres: from the effector's virtual vertex down to the ball centre.
    pub probe: f64,
}

impl Params {
    /// Equal rods of length `rod` (m), no offset error, probe length `probe` (m).
    #[must_use]
    pub fn symmetric(rod: f64, probe: f64) -> Self {
        Self {
            rod: [rod; 3],
            dq: [0.0; 3],
            probe,
        }
    }

    /// The nominal design (docs/geometry.md): rods 290 mm, probe 20 mm.
    #[must_use]
    pub fn nominal() -> Self {
        Self::symmetric(0.290, 0.020)
    }

    /// `true` when every value is finite and the rods and probe are positive.
    #[must_use]
    pub fn is_valid(&self) -> bool {
        self.rod.iter().all(|l| l.is_finite() && *l > 0.0)
            && self.dq.iter().all(|d| d.is_finite())
            && self.probe.is_finite()
    }
}

/// Position of virtual carriage `i` on its axis, at distance `q` (m) from the origin.
#[must_use]
pub(crate) fn carriage_point(i: usize, q: f64) -> Vector3<f64> {
    Vector3::new(q * AXES[i][0], q * AXES[i][1], 0.0)
}

/// Stroke of the virtual carriages in metres (default 0 … 360 mm, docs/geometry.md).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Stroke {
    /// Lowest virtual carriage position in metres.
    pub min: f64,
    /// Highest virtual carriage position in metres.
    pub max: f64,
}

impl Default for Stroke {
    fn default() -> Self {
        Self { min: 0.0, max: 0.360 }
    }
}

impl Stroke {
    /// Check that every carriage in `q` (m) lies inside the stroke.
    pub fn check(&self, q: &[f64; 3]) -> Result<(), super::KinematicsError> {
        for (axis, &qi) in q.iter().enumerate() {
            if !(self.min..=self.max).contains(&qi) {
                return Err(super::KinematicsError::OutOfStroke {
                    axis,
                    q: qi,
                    min: self.min,
                    max: self.max,
                });
            }
        }
        Ok(())
    }
}
