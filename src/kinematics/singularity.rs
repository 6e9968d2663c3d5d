use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

use super::params::{AXES, carriage_point};
use super::{KinematicsError, Params, forward};

/// How far a pose is from the singularities of paper §2.4. All values are dimensionless.
///
/// With `n_i` the unit direction of virtual rod `i` (carriage → effector vertex):
/// - *under-mobility* (all rods in the base plane, `z + l_p → 0`): `min_elevation` = the
///   smallest `n_i·ẑ`, the sine of the lowest rod's elevation;
/// - *over-mobility* (all rods parallel; the effector moves with the motors locked): the
///   middle singular value `sigma[1]` of the matrix of rows `n_iᵀ` goes to 0;
/// - any direct (parallel) singularity (rods coplanar, incl. both of the above): the smallest
///   singular value `sigma[2]` goes to 0;
/// - inverse (serial) singularity, the workspace boundary where IK's root vanishes:
///   `min_rail_alignment` = the smallest `|n_i·u_i|`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SingularityMeasures {
    /// Singular values of the unit rod-direction matrix, largest first.
    pub sigma: [f64; 3],
    /// Smallest sine of a rod's elevation above the base plane.
    pub min_elevation: f64,
    /// Smallest `|n_i·u_i|` (cosine between rod and its rail).
    pub min_rail_alignment: f64,
}

/// Thresholds below which a pose is refused as too close to a singularity.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SingularityLimits {
    /// Minimum `sigma[2]`.
    pub min_sigma: f64,
    /// Minimum rod elevation sine.
    pub min_elevation: f64,
    /// Minimum rod/rail alignment.
    pub min_rail_alignment: f64,
}

impl Default for SingularityLimits {
    /// Design choice: 0.05 on each measure (rods at least ~3° off each singular configuration).
    fn default() -> Self {
        Self {
            min_sigma: 0.05,
            min_elevation: 0.05,
            min_rail_alignment: 0.05,
        }
    }
}

impl SingularityMeasures {
    /// Err when any measure is below its limit.
    pub fn check(&self, limits: &SingularityLimits) -> Result<(), KinematicsError> {
        let tests = [
            (
                "smallest singular value of rod directions",
                self.sigma[2],
                limits.min_sigma,
            ),
            (
                "rod elevation (under-mobility)",
                self.min_elevation,
                limits.min_elevation,
            ),
            (
                "rod/rail alignment (workspace boundary)",
                self.min_rail_alignment,
                limits.min_rail_alignment,
            ),
        ];
        for (what, value, limit) in tests {
            if value < limit {
                return Err(KinematicsError::Singular { what, value, limit });
            }
        }
        Ok(())
    }
}

/// Singularity measures at encoder reading `qm` (m).
pub fn singularity_measures(params: &Params, qm: &[f64; 3]) -> Result<SingularityMeasures, KinematicsError> {
    let tip = forward(params, qm)?;
    let top = tip + Vector3::new(0.0, 0.0, params.probe);
    let mut n = Matrix3::zeros();
    let mut min_elevation = f64::INFINITY;
    let mut min_rail = f64::INFINITY;
    for i in 0..3 {
        let r = top - carriage_point(i, qm[i] + params.dq[i]);
        let ni = r / r.norm();
        n.set_row(i, &ni.transpose());
        min_elevation = min_elevation.min(ni.z);
        min_rail = min_rail.min((ni.x * AXES[i][0] + ni.y * AXES[i][1]).abs());
    }
    // The capped SVD (a 3×3 with finite unit rows converges in a few sweeps).
    let dynamic = nalgebra::DMatrix::from_iterator(3, 3, n.iter().copied());
    let mut s = crate::numerics::svd(dynamic, false, false, "the rod-direction matrix")
        .map_err(|e| KinematicsError::NotConverged {
            message: e.to_string(),
        })?
        .singular_values;
    s.as_mut_slice().sort_by(|a, b| b.total_cmp(a));
    Ok(SingularityMeasures {
        sigma: [s[0], s[1], s[2]],
        min_elevation,
        min_rail_alignment: min_rail,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::inverse;

    #[test]
    fn measures_fall_towards_the_singularities() {
        let p = Params::nominal();
        let centre = singularity_measures(&p, &inverse(&p, &Vector3::new(0.0, 0.0, 0.18)).unwrap()).unwrap();
        assert!(centre.check(&SingularityLimits::default()).is_ok());
        // Low effector: rods nearly in the base plane.
        let low = singularity_measures(&p, &inverse(&p, &Vector3::new(0.0, 0.0, -0.015)).unwrap()).unwrap();
        assert!(low.min_elevation < 0.02 && low.sigma[2] < 0.05);
        assert!(low.check(&SingularityLimits::default()).is_err());
        // High effector: rods nearly vertical, hence nearly parallel (over-mobility).
        let high = singularity_measures(&p, &inverse(&p, &Vector3::new(0.0, 0.0, 0.268)).unwrap()).unwrap();
        assert!(high.sigma[1] < 0.25 && high.min_rail_alignment < 0.25);
        // Symmetric pose: the two smaller singular values are equal.
        assert!((centre.sigma[1] - centre.sigma[2]).abs() < 1e-12);
    }
}
