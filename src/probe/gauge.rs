//! The ISO 10360-2 length test's material standards as parry shapes on their stands, for the
//! twin's probing cycle: a gauge block (a 9 × 9 mm section, its two end faces probed) on a
//! post, and a ball bar (two spheres on a bar) on a post. Each is placed alone in the work
//! volume, where the plan has it, as a lab sets up one standard at a time.

use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};
use parry3d_f64::math::Vector;
use parry3d_f64::shape::{Ball, Cuboid, Cylinder, SharedShape};

use super::artifact::{Obstacle, Part};
use crate::metrology::iso10360_2::{BallBar, LengthGauge};
use crate::numerics::glam::{to_pose, to_vec};
use parry3d_f64::math::Pose;

/// The section of a gauge block, across its faces (m): 9 mm, the short side of a rectangular
/// gauge block (ISO 3650's 9 × 35 mm); square here, so that the block's top stays below the
/// probe body when the stylus probes a face at its centre.
pub const GAUGE_SECTION_M: f64 = 0.009;
/// Diameter of the posts that carry a gauge or a ball bar (m).
pub const POST_DIAMETER_M: f64 = 0.008;
/// How far a post runs below the standard it carries (m).
pub const POST_LENGTH_M: f64 = 0.040;
/// Diameter of a ball bar's bar (m).
pub const BAR_DIAMETER_M: f64 = 0.006;

/// The unit direction in a face of normal `u` that looks most upwards (`z` projected onto the
/// face); `x` when the face is level.
fn face_up(u: &Vector3<f64>) -> Vector3<f64> {
    let e = Vector3::z() - u * u.z;
    if e.norm() < 1e-9 {
        Vector3::x()
    } else {
        e.normalize()
    }
}

/// A vertical post from `top` (m) down [`POST_LENGTH_M`] below `bottom_z` (m).
fn post(artifact: usize, top: &Vector3<f64>, bottom_z: f64) -> Obstacle {
    let low = bottom_z - POST_LENGTH_M;
    let mid = Vector3::new(top.x, top.y, (top.z + low) / 2.0);
    // parry's cylinder runs along its local y.
    let along_z = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2);
    Obstacle {
        artifact,
        part: Part::Stem,
        pose: to_pose(&Isometry3::from_parts(Translation3::from(mid), along_z)),
        shape: SharedShape::new(Cylinder::new((top.z - low) / 2.0, POST_DIAMETER_M / 2.0)),
    }
}

/// A bidirectional gauge `gauge` (a block: its faces' normals opposed) as artifact `artifact`:
/// the block, faces where the plan has them and a [`GAUGE_SECTION_M`] square section (one side
/// level where the block is not vertical), and a post from its centre down. `None` for a
/// unidirectional (step) gauge, which is not modelled: its two faces on the line look the same
/// way, the lower one below the upper, and a hanging stylus is taken not to reach the lower
/// one past the upper (an argument, not a checked collision).
#[must_use]
pub fn gauge_obstacles(gauge: &LengthGauge, artifact: usize) -> Option<Vec<Obstacle>> {
    if !gauge.is_bidirectional() {
        return None;
    }
    let (a, b) = (gauge.face_a.centre_m, gauge.face_b.centre_m);
    let u = (b - a).normalize();
    let e = face_up(&u);
    let w = e.cross(&u);
    let rot =
        UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[
            u, w, e,
        ])));
    let centre = (a + b) / 2.0;
    let h = GAUGE_SECTION_M / 2.0;
    let block = Obstacle {
        artifact,
        part: Part::Gauge,
        pose: to_pose(&Isometry3::from_parts(Translation3::from(centre), rot)),
        shape: SharedShape::new(Cuboid::new(Vector::new((b - a).norm() / 2.0, h, h))),
    };
    let lowest = block.shape.compute_aabb(&block.pose).mins.z;
    Some(vec![block.clone(), post(artifact, &centre, lowest)])
}

/// A ball bar as artifacts `first` (ball A) and `first + 1` (ball B): the two spheres, the
/// bar between them (the stem of ball A) and a post from the bar's middle down.
#[must_use]
pub fn ball_bar_obstacles(bar: &BallBar, first: usize) -> Vec<Obstacle> {
    let r = bar.ball_diameter_m / 2.0;
    let sphere = |artifact: usize, c: &Vector3<f64>| Obstacle {
        artifact,
        part: Part::Sphere,
        pose: Pose::from_translation(to_vec(c)),
        shape: SharedShape::new(Ball::new(r)),
    };
    let (a, b) = (bar.centre_a_m, bar.centre_b_m);
    let t = (b - a).normalize();
    let mid = (a + b) / 2.0;
    // parry's cylinder runs along its local y; the bar from inside ball A to inside ball B.
    let along = UnitQuaternion::rotation_between(&Vector3::y(), &t)
        .unwrap_or_else(|| UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI));
    let half = ((b - a).norm() - r) / 2.0;
    let rod = Obstacle {
        artifact: first,
        part: Part::Stem,
        pose: to_pose(&Isometry3::from_parts(Translation3::from(mid), along)),
        shape: SharedShape::new(Cylinder::new(half.max(0.0), BAR_DIAMETER_M / 2.0)),
    };
    // A bar steeper than 45° stands on a post under its lower ball, a flatter one on a post
    // under its middle.
    let stand = if t.z.abs() > std::f64::consts::FRAC_1_SQRT_2 {
        let low = if a.z < b.z { a } else { b };
        post(first, &low, low.z - r)
    } else {
        post(first, &mid, rod.shape.compute_aabb(&rod.pose).mins.z)
    };
    vec![sphere(first, &a), sphere(first + 1, &b), rod, stand]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::probe::ProbePart;
    use crate::probe::artifact::{ball_contact, first_collision};

    fn ball_part() -> ProbePart {
        ProbePart {
            link: "ball".into(),
            offset: Isometry3::identity(),
            shape: SharedShape::new(Ball::new(0.001)),
            is_ball: true,
        }
    }

    #[test]
    fn a_block_s_faces_are_where_the_plan_has_them() {
        // A 40 mm block along a rising diagonal: each face's planned touch is a ball exactly
        // touching the block at the face centre, with the face's normal.
        let u = Vector3::new(0.6, -0.5, 0.4).normalize();
        let g = LengthGauge::block(&Vector3::new(0.01, 0.02, 0.12), &u, 0.040);
        let obs = gauge_obstacles(&g, 3).unwrap();
        assert_eq!(obs[0].part, Part::Gauge);
        assert_eq!(obs[0].name(), "gauge 4");
        for face in [g.face_a, g.face_b] {
            let c = face.centre_m + face.normal * (0.001 - 3e-6);
            let (d, n, p) = ball_contact(&c, 0.001, &obs[0], 1e-3).unwrap();
            assert!((d + 3e-6).abs() < 1e-14, "{d}");
            assert!((n - face.normal).norm() < 1e-12, "{n}");
            assert!((p - face.centre_m).norm() < 1e-12);
        }
        // The section: 4.5 mm from the axis across it (level) the ball just touches the side.
        let e = face_up(&u);
        let w = e.cross(&u);
        let c = (g.face_a.centre_m + g.face_b.centre_m) / 2.0 + w * (0.0045 + 0.001);
        let (d, _, _) = ball_contact(&c, 0.001, &obs[0], 1e-3).unwrap();
        assert!(d.abs() < 1e-14, "{d}");
        assert!(w.z.abs() < 1e-15, "one side is level");
        // The post stands under the block.
        assert_eq!(obs[1].part, Part::Stem);
        assert!(obs[1].shape.compute_aabb(&obs[1].pose).maxs.z <= 0.12 + 1e-12);
    }

    #[test]
    fn a_step_gauge_is_refused_and_a_ball_bar_is_two_spheres_on_a_bar() {
        let g = LengthGauge::unidirectional(&Vector3::zeros(), &Vector3::z(), 0.05, &Vector3::z());
        assert!(gauge_obstacles(&g, 0).is_none());
        let bar = BallBar::centred(&Vector3::new(0.0, 0.0, 0.12), &Vector3::x(), 0.1, 0.01);
        let obs = ball_bar_obstacles(&bar, 2);
        assert_eq!(obs.iter().filter(|o| o.part == Part::Sphere).count(), 2);
        assert_eq!(obs[1].name(), "sphere 4");
        // Lowered 4 mm onto the bar's middle from 2 mm above its top, the ball meets the bar
        // (not a ball, which it may touch) halfway.
        let above = Vector3::new(0.0, 0.0, 0.12 + 0.003 + 0.001 + 0.002);
        let ball = ball_part();
        let hit = first_collision(
            std::slice::from_ref(&ball),
            &obs,
            &above,
            &(above - Vector3::z() * 0.004),
            0.0,
            Some(2),
        )
        .unwrap();
        assert_eq!(hit.1.part, Part::Stem);
        // parry casts against a cylinder iteratively: 6e-6 of the move (25 nm) found.
        assert!((hit.2 - 0.5).abs() < 1e-5, "{}", hit.2);
    }
}
