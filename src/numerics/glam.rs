//! The one conversion between nalgebra (the crate's geometry) and glam (parry's and rapier's
//! public math types).

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3};
use parry3d_f64::math::{Pose, Rot3, Vector};

/// nalgebra vector → glam vector.
pub(crate) fn to_vec(v: &Vector3<f64>) -> Vector {
    Vector::new(v.x, v.y, v.z)
}

/// glam vector → nalgebra vector.
pub(crate) fn to_na(v: Vector) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}

/// nalgebra isometry → parry/rapier pose.
pub(crate) fn to_pose(i: &Isometry3<f64>) -> Pose {
    let t = i.translation.vector;
    let q = i.rotation.quaternion();
    Pose::from_parts(to_vec(&t), Rot3::from_xyzw(q.i, q.j, q.k, q.w).normalize())
}

/// parry/rapier pose → nalgebra isometry.
pub(crate) fn to_iso(p: &Pose) -> Isometry3<f64> {
    let t = p.translation;
    let q = p.rotation;
    Isometry3::from_parts(
        Translation3::new(t.x, t.y, t.z),
        UnitQuaternion::new_normalize(Quaternion::new(q.w, q.x, q.y, q.z)),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_pose_round_trips_through_glam() {
        let i = Isometry3::new(Vector3::new(0.1, -0.2, 0.3), Vector3::new(0.4, 0.5, -0.6));
        let back = to_iso(&to_pose(&i));
        assert!((back.translation.vector - i.translation.vector).norm() < 1e-15);
        assert!(back.rotation.angle_to(&i.rotation) < 1e-12);
        let v = Vector3::new(1.5, -2.5, 3.5);
        assert_eq!(to_na(to_vec(&v)), v);
    }
}
