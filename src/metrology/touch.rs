//! What a touch is for this module: the probe-ball centre at the trigger and the approach.

use nalgebra::Vector3;
use thiserror::Error;

/// One touch of the probe, as the machine reports it.
///
/// `centre` is the probe-ball centre at the trigger in machine coordinates, as the machine
/// model in use computes it from the latched encoders (it assumes an undeflected stylus).
/// `direction` is the unit direction of the probe's motion at the contact, into the surface.
/// At the trigger the stylus has deflected by the pre-travel δ(n) (n the contact normal, from
/// the surface to the ball centre): the reported centre lies δ(n) closer to the surface, along
/// n, than the centre of an undeflected ball touching it (docs/metrology.md, "What a touch is").
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProbeTouch {
    /// Probe-ball centre at the trigger, machine coordinates (m).
    pub centre: Vector3<f64>,
    /// Direction of the probe's motion at contact, into the surface (unit; a non-unit vector
    /// is normalised by the functions that take it).
    pub direction: Vector3<f64>,
}

impl ProbeTouch {
    /// A touch at `centre` (m) approached along `direction` (into the surface).
    #[must_use]
    pub const fn new(centre: Vector3<f64>, direction: Vector3<f64>) -> Self {
        Self { centre, direction }
    }
}

/// A touch that cannot be used.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum TouchError {
    /// The ball centre or the direction has a NaN or infinite coordinate.
    #[error("touch {index}: the {what} is not finite")]
    NonFinite {
        /// Index of the touch (0-based).
        index: usize,
        /// `ball centre` or `approach direction`.
        what: &'static str,
    },
    /// The approach direction is the zero vector.
    #[error("touch {index}: the approach direction is zero (a unit vector into the surface is expected)")]
    ZeroDirection {
        /// Index of the touch (0-based).
        index: usize,
    },
    /// The approach does not go into the surface: `d·n ≥ 0` with n the outward normal there.
    #[error(
        "touch {index}: the approach direction points away from the surface (d·n = {cos:.3} with n the outward normal; the direction of motion into the surface is expected, not the normal)"
    )]
    AwayFromSurface {
        /// Index of the touch (0-based).
        index: usize,
        /// Cosine between the approach and the outward surface normal (≥ 0 here).
        cos: f64,
    },
}

/// Ball centres and unit approach directions, in the touches' order.
pub(crate) type Checked = (Vec<Vector3<f64>>, Vec<Vector3<f64>>);

/// The touches' ball centres and unit approach directions, or the first touch that is unusable.
pub(crate) fn checked(touches: &[ProbeTouch]) -> Result<Checked, TouchError> {
    let mut centres = Vec::with_capacity(touches.len());
    let mut directions = Vec::with_capacity(touches.len());
    for (index, t) in touches.iter().enumerate() {
        if !t.centre.iter().all(|v| v.is_finite()) {
            return Err(TouchError::NonFinite {
                index,
                what: "ball centre",
            });
        }
        if !t.direction.iter().all(|v| v.is_finite()) {
            return Err(TouchError::NonFinite {
                index,
                what: "approach direction",
            });
        }
        let norm = t.direction.norm();
        if norm == 0.0 || !norm.is_finite() {
            return Err(TouchError::ZeroDirection { index });
        }
        centres.push(t.centre);
        directions.push(t.direction / norm);
    }
    Ok((centres, directions))
}

/// Each approach must go into the surface whose outward normals are `normals`.
pub(crate) fn check_into_surface(
    directions: &[Vector3<f64>],
    normals: &[Vector3<f64>],
) -> Result<(), TouchError> {
    for (index, (d, n)) in directions.iter().zip(normals).enumerate() {
        let cos = d.dot(n);
        if cos >= 0.0 {
            return Err(TouchError::AwayFromSurface { index, cos });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unusable_touches_are_named() {
        let ok = ProbeTouch::new(Vector3::new(0.0, 0.0, 0.1), Vector3::new(0.0, 0.0, -2.0));
        let (c, d) = checked(&[ok]).unwrap();
        assert_eq!(c[0], ok.centre);
        assert_eq!(d[0], -Vector3::z());
        let nan = ProbeTouch::new(Vector3::new(f64::NAN, 0.0, 0.0), Vector3::z());
        assert_eq!(
            checked(&[ok, nan]).unwrap_err(),
            TouchError::NonFinite {
                index: 1,
                what: "ball centre"
            }
        );
        let inf = ProbeTouch::new(Vector3::zeros(), Vector3::new(0.0, f64::INFINITY, 0.0));
        assert!(matches!(
            checked(&[inf]).unwrap_err(),
            TouchError::NonFinite {
                index: 0,
                what: "approach direction"
            }
        ));
        let zero = ProbeTouch::new(Vector3::zeros(), Vector3::zeros());
        assert_eq!(
            checked(&[ok, ok, zero]).unwrap_err(),
            TouchError::ZeroDirection { index: 2 }
        );
        // Into the surface: opposite to the outward normal; the normal itself is refused.
        assert!(check_into_surface(&[-Vector3::z()], &[Vector3::z()]).is_ok());
        let e = check_into_surface(&[-Vector3::z(), Vector3::z()], &[Vector3::z(); 2]).unwrap_err();
        assert_eq!(e, TouchError::AwayFromSurface { index: 1, cos: 1.0 });
        assert!(e.to_string().contains("not the normal"), "{e}");
    }
}
