//! Sphere artifacts on their stands as parry shapes, the probe's own shapes, and the queries
//! of the probing cycle: the ball's contact with an artifact (exact, parry) and collision
//! checks of straight moves (parry shape casts).

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use parry3d_f64::math::{Pose, Vector};

use crate::numerics::glam::{to_na, to_pose, to_vec};
use parry3d_f64::query::{self, ShapeCastOptions};
use parry3d_f64::shape::{Ball, Cuboid, Cylinder, Shape, SharedShape};
use serde::{Deserialize, Serialize};

/// A sphere artifact on a stem and a magnetic base (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArtifactStand {
    /// Centre of the sphere.
    pub center: Vector3<f64>,
    /// Sphere radius.
    pub radius: f64,
    /// Stem diameter.
    pub stem_diameter: f64,
    /// Stem length, from the sphere's surface to the base.
    pub stem_length: f64,
    /// Unit direction of the stem from the sphere's centre (straight down by default).
    pub stem_direction: Vector3<f64>,
    /// Size of the base box: across, across, along the stem.
    pub base_size: [f64; 3],
}

impl ArtifactStand {
    /// The default stand (design choice, docs/probe.md): a vertical stem of 8 mm × 80 mm on a
    /// 50 × 60 × 55 mm magnetic base.
    #[must_use]
    pub fn new(center: Vector3<f64>, radius: f64) -> Self {
        Self {
            center,
            radius,
            stem_diameter: 0.008,
            stem_length: 0.080,
            stem_direction: -Vector3::z(),
            base_size: [0.050, 0.060, 0.055],
        }
    }
}

/// Which part of which artifact.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Part {
    /// The sphere.
    Sphere,
    /// Its stem.
    Stem,
    /// Its base.
    Base,
    /// A gauge of the ISO 10360-2 length test (a block or a step gauge's faces: probed).
    Gauge,
}

impl Part {
    /// Whether the probe ball is meant to touch it: a sphere or a gauge.
    #[must_use]
    pub fn is_probed(self) -> bool {
        matches!(self, Self::Sphere | Self::Gauge)
    }
}

/// One fixed obstacle of the work volume.
#[derive(Clone)]
pub struct Obstacle {
    /// Artifact index (0-based).
    pub artifact: usize,
    /// The part.
    pub part: Part,
    /// Where it is.
    pub pose: Pose,
    /// Its shape.
    pub shape: SharedShape,
}

impl std::fmt::Debug for Obstacle {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", self.name())
    }
}

impl Obstacle {
    /// e.g. "the stem of sphere 2".
    #[must_use]
    pub fn name(&self) -> String {
        let k = self.artifact + 1;
        match self.part {
            Part::Sphere => format!("sphere {k}"),
            Part::Stem => format!("the stem of sphere {k}"),
            Part::Base => format!("the base of sphere {k}"),
            Part::Gauge => format!("gauge {k}"),
        }
    }
}

fn along(from: &Vector3<f64>, axis: &Vector3<f64>) -> UnitQuaternion<f64> {
    UnitQuaternion::rotation_between(from, axis)
        .unwrap_or_else(|| UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI))
}

/// The obstacles of `stands`: each sphere, stem and base.
#[must_use]
pub fn obstacles(stands: &[ArtifactStand]) -> Vec<Obstacle> {
    let mut out = Vec::new();
    for (k, a) in stands.iter().enumerate() {
        let d = a.stem_direction.normalize();
        out.push(Obstacle {
            artifact: k,
            part: Part::Sphere,
            pose: Pose::from_translation(to_vec(&a.center)),
            shape: SharedShape::new(Ball::new(a.radius)),
        });
        // The stem from inside the sphere (half its radius in) to the base; parry's cylinder
        // runs along its local y.
        let start = a.center + d * (0.5 * a.radius);
        let end = a.center + d * (a.radius + a.stem_length);
        let mid = (start + end) / 2.0;
        out.push(Obstacle {
            artifact: k,
            part: Part::Stem,
            pose: to_pose(&Isometry3::from_parts(
                Translation3::from(mid),
                along(&Vector3::y(), &d),
            )),
            shape: SharedShape::new(Cylinder::new((end - start).norm() / 2.0, a.stem_diameter / 2.0)),
        });
        let [bx, by, bz] = a.base_size;
        let centre = end + d * (bz / 2.0);
        out.push(Obstacle {
            artifact: k,
            part: Part::Base,
            pose: to_pose(&Isometry3::from_parts(
                Translation3::from(centre),
                along(&Vector3::z(), &(-d)),
            )),
            shape: SharedShape::new(Cuboid::new(Vector::new(bx / 2.0, by / 2.0, bz / 2.0))),
        });
    }
    out
}

/// A shape that moves with the tip: the probe ball, the stylus, the probe body, the effector.
#[derive(Clone)]
pub struct ProbePart {
    /// Name of its link.
    pub link: String,
    /// Its pose relative to the tip (world-aligned: the effector translates).
    pub offset: Isometry3<f64>,
    /// Its shape.
    pub shape: SharedShape,
    /// Whether it is the probe ball (the part meant to touch).
    pub is_ball: bool,
}

impl std::fmt::Debug for ProbePart {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", self.link)
    }
}

/// The first collision on the straight move of the tip from `from` to `to` (m): which part
/// hits which obstacle and how far along the move (0…1). The probe ball may touch
/// `allowed_sphere` (the artifact being probed); every other pair must keep `margin` (m).
#[must_use]
pub fn first_collision<'a>(
    parts: &'a [ProbePart],
    obstacles: &'a [Obstacle],
    from: &Vector3<f64>,
    to: &Vector3<f64>,
    margin: f64,
    allowed_sphere: Option<usize>,
) -> Option<(&'a ProbePart, &'a Obstacle, f64)> {
    let motion = to - from;
    let mut best: Option<(&ProbePart, &Obstacle, f64)> = None;
    for part in parts {
        let p = to_pose(&(Translation3::from(*from) * part.offset));
        for o in obstacles {
            if part.is_ball && o.part.is_probed() && Some(o.artifact) == allowed_sphere {
                continue;
            }
            let opts = ShapeCastOptions {
                max_time_of_impact: 1.0,
                target_distance: margin,
                stop_at_penetration: true,
                compute_impact_geometry_on_penetration: false,
            };
            let hit = query::cast_shapes(
                &p,
                to_vec(&motion),
                part.shape.as_ref() as &dyn Shape,
                &o.pose,
                Vector::ZERO,
                o.shape.as_ref(),
                opts,
            );
            if let Ok(Some(h)) = hit
                && best.is_none_or(|b| h.time_of_impact < b.2)
            {
                best = Some((part, o, h.time_of_impact));
            }
        }
    }
    best
}

/// The probe ball's signed distance to artifact `sphere` (m; negative when the undeflected
/// ball overlaps it), with the contact normal (unit, from the artifact to the ball) and the
/// contact point on the artifact. By parry's contact query, `prediction` (m) beyond which
/// `None`.
#[must_use]
pub fn ball_contact(
    ball_centre: &Vector3<f64>,
    ball_radius: f64,
    sphere: &Obstacle,
    prediction: f64,
) -> Option<(f64, Vector3<f64>, Vector3<f64>)> {
    let ball = Ball::new(ball_radius);
    let c = query::contact(
        &Pose::from_translation(to_vec(ball_centre)),
        &ball,
        &sphere.pose,
        sphere.shape.as_ref(),
        prediction,
    )
    .ok()??;
    // normal1 points from the ball towards the artifact.
    Some((c.dist, -to_na(c.normal1), to_na(c.point2)))
}

/// Fraction of the straight move of the ball (radius `ball_radius`) from `from` to `to` at
/// which it first touches `sphere`, by parry's time of impact; `None` when it does not.
#[must_use]
pub fn time_of_impact(
    from: &Vector3<f64>,
    to: &Vector3<f64>,
    ball_radius: f64,
    sphere: &Obstacle,
) -> Option<f64> {
    let ball = Ball::new(ball_radius);
    query::cast_shapes(
        &Pose::from_translation(to_vec(from)),
        to_vec(&(to - from)),
        &ball,
        &sphere.pose,
        Vector::ZERO,
        sphere.shape.as_ref(),
        ShapeCastOptions::with_max_time_of_impact(1.0),
    )
    .ok()
    .flatten()
    .map(|h| h.time_of_impact)
}

/// A URDF shape as a parry shape, and the pose of the parry shape in the URDF shape's frame.
fn parry_shape(kind: crate::mechanism::ShapeKind) -> (SharedShape, Isometry3<f64>) {
    use crate::mechanism::ShapeKind;
    match kind {
        ShapeKind::Box { size } => (
            SharedShape::new(Cuboid::new(Vector::new(
                size[0] / 2.0,
                size[1] / 2.0,
                size[2] / 2.0,
            ))),
            Isometry3::identity(),
        ),
        ShapeKind::Sphere { radius } => (SharedShape::new(Ball::new(radius)), Isometry3::identity()),
        // parry's cylinder runs along y, a URDF cylinder along z.
        ShapeKind::Cylinder { radius, length } => (
            SharedShape::new(Cylinder::new(length / 2.0, radius)),
            Isometry3::from_parts(
                Translation3::identity(),
                UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2),
            ),
        ),
    }
}

/// A part of the machine that never moves (the links rigid with the root: the base plate, the
/// rails), where it is.
#[derive(Clone)]
pub struct FixedPart {
    /// Index of its link (0: the root, the base plate).
    pub link: usize,
    /// Name of its link.
    pub name: String,
    /// Where it is.
    pub pose: Pose,
    /// Its shape.
    pub shape: SharedShape,
}

/// The collision shapes of the links rigid with the root (the root's first), at home.
#[must_use]
pub fn fixed_parts(mech: &crate::mechanism::Mechanism) -> Vec<FixedPart> {
    let home = mech.home_poses();
    let mut out = Vec::new();
    for l in mech.rigid_group(0) {
        for c in &mech.links[l].collisions {
            let (shape, extra) = parry_shape(c.kind);
            out.push(FixedPart {
                link: l,
                name: mech.links[l].name.clone(),
                pose: to_pose(&(home[l] * c.origin * extra)),
                shape,
            });
        }
    }
    out
}

/// Whether two placed shapes intersect (touching counts).
#[must_use]
pub fn shapes_meet(pose1: &Pose, shape1: &dyn Shape, pose2: &Pose, shape2: &dyn Shape) -> bool {
    query::intersection_test(pose1, shape1, pose2, shape2).is_ok_and(|i| i.intersecting)
}

/// The first pair (in the order of `a`, then of `b`) of an obstacle of `a` and one of `b` that
/// intersect: two artifacts in one place.
#[must_use]
pub fn obstacles_meet<'a>(a: &'a [Obstacle], b: &'a [Obstacle]) -> Option<(&'a Obstacle, &'a Obstacle)> {
    a.iter().find_map(|x| {
        b.iter()
            .find(|y| shapes_meet(&x.pose, x.shape.as_ref(), &y.pose, y.shape.as_ref()))
            .map(|y| (x, y))
    })
}

/// The first fixed part of the machine (in the order of `fixed`) that an artifact's sphere,
/// stem or base intersects, with that obstacle: a stand that would go through the base plate
/// or a rail.
#[must_use]
pub fn stand_in_machine<'a>(
    obstacles: &'a [Obstacle],
    fixed: &'a [FixedPart],
) -> Option<(&'a Obstacle, &'a FixedPart)> {
    fixed.iter().find_map(|f| {
        obstacles
            .iter()
            .find(|o| shapes_meet(&o.pose, o.shape.as_ref(), &f.pose, f.shape.as_ref()))
            .map(|o| (o, f))
    })
}

/// A moving part of the machine that is not the probe: a collision shape of a carriage, a
/// nut or a rod (a link rigid neither with the base nor with the effector), in its link's
/// frame.
#[derive(Clone)]
pub struct MovingPart {
    /// Index of its link.
    pub link: usize,
    /// Name of its link.
    pub name: String,
    /// Its pose in its link's frame.
    pub offset: Isometry3<f64>,
    /// Its shape.
    pub shape: SharedShape,
}

/// The machine's moving parts that are not the probe ([`MovingPart`]).
#[must_use]
pub fn moving_parts(mech: &crate::mechanism::Mechanism, effector: usize) -> Vec<MovingPart> {
    let fixed = mech.rigid_group(0);
    let probe = mech.rigid_group(effector);
    let mut out = Vec::new();
    for (l, link) in mech.links.iter().enumerate() {
        if fixed.contains(&l) || probe.contains(&l) {
            continue;
        }
        for c in &link.collisions {
            let (shape, extra) = parry_shape(c.kind);
            out.push(MovingPart {
                link: l,
                name: link.name.clone(),
                offset: c.origin * extra,
                shape,
            });
        }
    }
    out
}

/// The first of `parts` (in their order) that comes within `clearance` (m) of one of
/// `obstacles` with the machine's links at `poses` (world poses of every link, e.g.
/// [`crate::mechanism::Mechanism::analytic_poses`]), with that obstacle and the distance
/// between them (m; 0 when they intersect): a rod that would pass through a stem, a carriage
/// through a sphere.
#[must_use]
pub fn machine_in_stand<'a>(
    parts: &'a [MovingPart],
    poses: &[Isometry3<f64>],
    obstacles: &'a [Obstacle],
    clearance: f64,
) -> Option<(&'a MovingPart, &'a Obstacle, f64)> {
    parts.iter().find_map(|p| {
        let pose = to_pose(&(poses[p.link] * p.offset));
        obstacles.iter().find_map(|o| {
            let d = query::distance(&pose, p.shape.as_ref(), &o.pose, o.shape.as_ref())
                .ok()?
                .distance;
            (d < clearance).then_some((p, o, d))
        })
    })
}

/// The probe's shapes from the machine description: every collision shape of the links rigid
/// with the effector, relative to the tip (the effector translates); the part of the link of
/// `ball` (the stylus ball) is marked as the ball.
#[must_use]
pub fn probe_parts(mech: &crate::mechanism::Mechanism, tip: usize, ball: Option<usize>) -> Vec<ProbePart> {
    use crate::mechanism::ShapeKind;
    let home = mech.home_poses();
    let at_tip = Translation3::from(home[tip].translation.vector).inverse();
    let mut out = Vec::new();
    for l in mech.rigid_group(tip) {
        for c in &mech.links[l].collisions {
            let (shape, extra) = parry_shape(c.kind);
            out.push(ProbePart {
                link: mech.links[l].name.clone(),
                offset: at_tip * home[l] * c.origin * extra,
                shape,
                is_ball: Some(l) == ball && matches!(c.kind, ShapeKind::Sphere { .. }),
            });
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stand() -> ArtifactStand {
        ArtifactStand::new(Vector3::new(0.01, -0.02, 0.114), 0.0127)
    }

    #[test]
    fn contact_is_exact_and_points_from_the_sphere_to_the_ball() {
        let obs = obstacles(&[stand()]);
        let sphere = &obs[0];
        let dir = Vector3::new(0.3, -0.2, 0.9).normalize();
        // Overlapping by 2 µm.
        let b = stand().center + dir * (0.0127 + 0.001 - 2e-6);
        let (dist, n, point) = ball_contact(&b, 0.001, sphere, 1e-3).unwrap();
        assert!((dist + 2e-6).abs() < 1e-15, "{dist}");
        assert!((n - dir).norm() < 1e-14);
        assert!((point - (stand().center + dir * 0.0127)).norm() < 1e-14);
        // A ball moving towards the sphere along −dir from 1 mm out touches it at the aimed
        // point: time of impact exactly where the distance reaches zero.
        let from = stand().center + dir * (0.0137 + 1e-3);
        let to = stand().center + dir * (0.0137 - 1e-3);
        let t = time_of_impact(&from, &to, 0.001, sphere).unwrap();
        assert!((t - 0.5).abs() < 1e-12, "{t}");
    }

    #[test]
    fn stands_block_moves_through_them() {
        let obs = obstacles(&[stand()]);
        assert_eq!(obs.len(), 3);
        let part = ProbePart {
            link: "ball".into(),
            offset: Isometry3::identity(),
            shape: SharedShape::new(Ball::new(0.001)),
            is_ball: true,
        };
        // Horizontally through the stem 40 mm below the sphere: hits the stem.
        let y = stand().center.y;
        let z = 0.114 - 0.0127 - 0.040;
        let (_, o, t) = first_collision(
            std::slice::from_ref(&part),
            &obs,
            &Vector3::new(-0.05, y, z),
            &Vector3::new(0.05, y, z),
            0.0,
            Some(0),
        )
        .unwrap();
        assert_eq!(o.part, Part::Stem);
        // The stem's surface is at x = 0.01 − 4 mm; the ball's at −1 mm from its centre.
        let expect = ((0.01 - 0.004 - 0.001) + 0.05) / 0.1;
        // parry casts against a cylinder iteratively: ~1 nm on this 100 mm move.
        assert!((t - expect).abs() < 1e-7, "{t} vs {expect}");
        assert_eq!(o.name(), "the stem of sphere 1");
        // Below the stem: the base. Far above: nothing.
        let zb = 0.114 - 0.0127 - 0.080 - 0.02;
        let hit = first_collision(
            std::slice::from_ref(&part),
            &obs,
            &Vector3::new(-0.1, y, zb),
            &Vector3::new(0.1, y, zb),
            0.0,
            None,
        );
        assert_eq!(hit.map(|h| h.1.part), Some(Part::Base));
        assert!(
            first_collision(
                std::slice::from_ref(&part),
                &obs,
                &Vector3::new(-0.05, y, 0.2),
                &Vector3::new(0.05, y, 0.2),
                0.0,
                None
            )
            .is_none()
        );
    }
}
