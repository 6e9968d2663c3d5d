//! Bearing free play as rapier joints.
//!
//! A joint with clearance lets the joint point of one body (the "ball") sit anywhere inside a
//! small region fixed in the other (the "socket"): for a ball joint an ellipsoid (semi-axis
//! `axial/2` along the socket axis, `radial/2` across it); for a revolute journal a disc of
//! radius `radial/2` across the axis times a slab of half-width `axial/2` along it.
//!
//! The play is modelled by where the load puts the joint point, not by a contact inside the
//! socket: one locked rapier joint (the joint's own rotations as declared, all three
//! translations locked) whose socket-side anchor is moved, before every rapier step, toward
//! the region's support point in the direction of the load the joint carried over the last
//! substep, at the speed the load drives it against a lubricant film
//! ([`ClearanceJoint::update`]). At rest under a load the point is exactly at the support
//! point (the frictionless equilibrium of a ball pressed into a convex socket); when the load
//! turns, it follows along the boundary; when it reverses, it crosses the play in a time set
//! by the film. A contact model with rigid socket walls (a re-aimed tangent-plane limit, which
//! this replaces) let the effector rattle inside its play while moving, with impulses of tens
//! to hundreds of newtons and readings that changed with the step (docs/twin.md).

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use rapier3d_f64::prelude::*;

use crate::numerics::glam::{to_iso, to_pose};

/// Where a joint point may be relative to its socket centre, in the socket body's frame (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum PlayRegion {
    /// Ball in socket: `(x·e)²/a² + |x − (x·e)e|²/r² ≤ 1`.
    Ellipsoid {
        /// Socket axis (unit), in the socket body's frame.
        axis: Vector3<f64>,
        /// Half the axial play (m).
        a: f64,
        /// Half the radial play (m).
        r: f64,
    },
    /// Journal: `|x·e| ≤ a` and `|x − (x·e)e| ≤ r`.
    Cylinder {
        /// Journal axis (unit), in the socket body's frame.
        axis: Vector3<f64>,
        /// Half the axial play (m).
        a: f64,
        /// Half the radial play (m).
        r: f64,
    },
}

impl PlayRegion {
    fn parts(&self) -> (Vector3<f64>, f64, f64) {
        match *self {
            Self::Ellipsoid { axis, a, r } | Self::Cylinder { axis, a, r } => (axis, a, r),
        }
    }

    /// The point of the region farthest along `d`: where a load along `d` presses the joint
    /// point (frictionless). For a flat face met head-on (a load exactly along a journal's axis,
    /// or across a disc) the face's centre.
    #[must_use]
    pub(crate) fn support(&self, d: &Vector3<f64>) -> Vector3<f64> {
        let (e, a, r) = self.parts();
        let da = d.dot(&e);
        let dr = d - e * da;
        match self {
            Self::Ellipsoid { .. } => {
                let m = e * (a * a * da) + dr * (r * r);
                let h = (a * a * da * da + r * r * dr.norm_squared()).sqrt();
                if h > 0.0 { m / h } else { Vector3::zeros() }
            }
            Self::Cylinder { .. } => {
                let axial = if da.abs() > 1e-12 * d.norm() {
                    e * (a * da.signum())
                } else {
                    Vector3::zeros()
                };
                let radial = if dr.norm() > 1e-12 * d.norm() {
                    dr.normalize() * r
                } else {
                    Vector3::zeros()
                };
                axial + radial
            }
        }
    }

    /// No play at all: the joint is a plain locked joint.
    pub(crate) fn is_point(&self) -> bool {
        let (_, a, r) = self.parts();
        a <= 0.0 && r <= 0.0
    }
}

/// One joint with clearance: a locked joint whose socket-side anchor sits where the load has
/// carried the joint point inside its play region, and how to move it.
#[derive(Debug, Clone)]
pub(crate) struct ClearanceJoint {
    /// The socket body and the joint point's body.
    pub socket: RigidBodyHandle,
    /// The body of the joint point (the "ball").
    pub ball: RigidBodyHandle,
    /// Socket centre in the socket body's frame.
    pub socket_anchor: Vector3<f64>,
    /// Joint point in the ball body's frame.
    pub ball_anchor: Vector3<f64>,
    /// The free region, in the socket body's frame.
    pub region: PlayRegion,
    /// The joint: the joint's own locked rotations and all three translations locked, its
    /// first frame at `socket_anchor + place`.
    pub joint: ImpulseJointHandle,
    /// Rotation of the joint's first frame in the socket body (x along the region's axis).
    rotation: UnitQuaternion<f64>,
    /// Where the joint point is in its play (socket frame, from the socket centre; m).
    pub place: Vector3<f64>,
}

/// The lubricant film between ball and socket (N·s/m): the joint point moves through its play
/// at the speed its load drives it against the film, `v = |F| / c`. A 1 N load carries it across
/// 8 µm of play in 8 ms; at rest it sits at the support point of its load.
pub(crate) const FILM_DAMPING: f64 = 1000.0;

/// Below this load (N) the joint point stays where it is: no direction to move in.
const LOAD_FLOOR: f64 = 1e-6;

/// A rotation taking the x axis onto `n`.
pub(crate) fn x_onto(n: &Vector3<f64>) -> UnitQuaternion<f64> {
    UnitQuaternion::rotation_between(&Vector3::x(), n)
        .unwrap_or_else(|| UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI))
}

/// Insert the joint of a clearance between `socket` and `ball`. `fixed_frame1`/`fixed_frame2`
/// are the frames of the joint's own rotational behaviour (x along the joint axis for a
/// journal; their translations are ignored: the anchors are `socket_anchor` and `ball_anchor`);
/// `angular_locked` the rotations it locks (empty for a ball joint). The region is given in
/// the socket body's frame; the joint point starts at its support point along
/// `initial_load` (the expected load, socket frame).
#[allow(clippy::too_many_arguments)]
pub(crate) fn insert_clearance(
    joints: &mut ImpulseJointSet,
    socket: RigidBodyHandle,
    ball: RigidBodyHandle,
    socket_anchor: Vector3<f64>,
    ball_anchor: Vector3<f64>,
    fixed_frame1: Isometry3<f64>,
    fixed_frame2: Isometry3<f64>,
    angular_locked: JointAxesMask,
    region: PlayRegion,
    initial_load: Vector3<f64>,
) -> ClearanceJoint {
    let place = region.support(&initial_load);
    let rotation = fixed_frame1.rotation;
    let f1 = Isometry3::from_parts(Translation3::from(socket_anchor + place), rotation);
    let f2 = Isometry3::from_parts(Translation3::from(ball_anchor), fixed_frame2.rotation);
    let joint = GenericJointBuilder::new(angular_locked | JointAxesMask::LIN_AXES)
        .local_frame1(to_pose(&f1))
        .local_frame2(to_pose(&f2))
        .contacts_enabled(false)
        .build();
    let joint = joints.insert(socket, ball, joint, true);
    ClearanceJoint {
        socket,
        ball,
        socket_anchor,
        ball_anchor,
        region,
        joint,
        rotation,
        place,
    }
}

impl ClearanceJoint {
    /// The joint point's offset from the socket centre, in the socket body's frame (m): where
    /// the bodies are (equal to [`ClearanceJoint::place`] within the solver's error).
    pub(crate) fn offset(&self, bodies: &RigidBodySet) -> Vector3<f64> {
        let s = to_iso(bodies[self.socket].position());
        let b = to_iso(bodies[self.ball].position());
        let p = b * nalgebra::Point3::from(self.ball_anchor);
        s.inverse_transform_point(&p).coords - self.socket_anchor
    }

    /// The load the joint point presses on its socket with (N, socket frame), from the
    /// joint's impulses over the last substep of length `h` (s).
    pub(crate) fn load(&self, joints: &ImpulseJointSet, h: f64) -> Vector3<f64> {
        joints.get(self.joint).map_or(Vector3::zeros(), |j| {
            // rapier's impulses of a joint act on its first body (the socket) along the axes
            // of its first frame: that is the load the ball presses the socket with (sign
            // checked by `free_displacement_under_1n_is_the_declared_play`).
            let on_socket = Vector3::new(j.impulses[0], j.impulses[1], j.impulses[2]) / h;
            self.rotation * on_socket
        })
    }

    /// Move the joint point for the coming step of `dt` (s) under `load` (N, socket frame: the
    /// force the ball presses its socket with): toward the support point of that load, at the
    /// film's speed ([`FILM_DAMPING`]). Where the load keeps its direction the point rests at
    /// the support point (the frictionless equilibrium of a ball pressed into a convex
    /// socket); where it turns, the point follows; where it reverses, the point crosses the
    /// play.
    pub(crate) fn update(&mut self, joints: &mut ImpulseJointSet, load: &Vector3<f64>, dt: f64) {
        let f = load.norm();
        // Also a NaN load: no direction.
        if f.is_nan() || f <= LOAD_FLOOR || self.region.is_point() {
            return;
        }
        let target = self.region.support(load);
        let to = target - self.place;
        let reach = f / FILM_DAMPING * dt;
        let d = to.norm();
        self.place = if d <= reach {
            target
        } else {
            self.place + to * (reach / d)
        };
        if let Some(j) = joints.get_mut(self.joint, false) {
            let f1 =
                Isometry3::from_parts(Translation3::from(self.socket_anchor + self.place), self.rotation);
            j.data.set_local_frame1(to_pose(&f1));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// A ball body held in a fixed socket by the clearance joints, pushed with 1 N along each
    /// of 100 random directions: it must come to rest at the region's support point for that
    /// direction (the ellipsoid of radial and axial play), within 2 %.
    #[test]
    fn free_displacement_under_1n_is_the_declared_play() {
        let e = Vector3::new(0.3, -0.5, 0.8).normalize();
        let regions = [
            PlayRegion::Ellipsoid {
                axis: e,
                a: 2e-6,
                r: 5e-6,
            },
            PlayRegion::Ellipsoid {
                axis: e,
                a: 6e-6,
                r: 3e-6,
            },
            PlayRegion::Ellipsoid {
                axis: e,
                a: 4e-6,
                r: 4e-6,
            },
            PlayRegion::Cylinder {
                axis: Vector3::x(),
                a: 2e-6,
                r: 5e-6,
            },
        ];
        let mut rng = rand_chacha::ChaCha20Rng::seed_from_u64(7);
        for region in regions {
            let mut worst: f64 = 0.0;
            for _ in 0..25 {
                let d = loop {
                    let v = Vector3::new(
                        rng.random::<f64>() * 2.0 - 1.0,
                        rng.random::<f64>() * 2.0 - 1.0,
                        rng.random::<f64>() * 2.0 - 1.0,
                    );
                    if v.norm() > 0.2 && v.norm() <= 1.0 {
                        break v.normalize();
                    }
                };
                let (x, load) = settle_under(region, d);
                // The lock carries the push: the load read from its impulses is the 1 N.
                assert!((load - d).norm() < 0.02, "{region:?} d {d:?}: load {load:?}");
                let s = region.support(&d);
                let err = (x - s).norm() / s.norm();
                worst = worst.max(err);
                assert!(
                    err < 0.02,
                    "{region:?} d {d:?}: at {x:?}, support {s:?} ({:.2} %)",
                    err * 100.0
                );
            }
            assert!(worst > 0.0);
        }
    }

    /// Where the joint point comes to rest under a push `d` (N) on the ball body, and the load
    /// the joint reads.
    fn settle_under(region: PlayRegion, d: Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
        let mut world = PhysicsWorld::new();
        world.gravity = rapier3d_f64::math::Vector::ZERO;
        // The twin's fine settings (where readings are taken).
        world.integration_parameters.dt = 0.25e-3;
        world.integration_parameters.num_solver_iterations = 4;
        world.integration_parameters.num_internal_pgs_iterations = 32;
        let socket = world.bodies.insert(RigidBodyBuilder::fixed().build());
        let ball = world.bodies.insert(
            RigidBodyBuilder::dynamic()
                // About the effector's mass, lightly damped so that it comes to rest.
                .additional_mass_properties(MassProperties::new(
                    rapier3d_f64::math::Vector::ZERO,
                    0.3,
                    rapier3d_f64::math::Vector::splat(1e-4),
                ))
                .linear_damping(5.0)
                .angular_damping(5.0)
                .can_sleep(false)
                .build(),
        );
        let (axis, locked) = match region {
            PlayRegion::Cylinder { axis, .. } => (axis, JointAxesMask::ANG_Y | JointAxesMask::ANG_Z),
            PlayRegion::Ellipsoid { axis, .. } => (axis, JointAxesMask::empty()),
        };
        let frame = Isometry3::from_parts(Translation3::identity(), x_onto(&axis));
        let mut cj = insert_clearance(
            &mut world.impulse_joints,
            socket,
            ball,
            Vector3::zeros(),
            Vector3::zeros(),
            frame,
            frame,
            locked,
            region,
            // Aimed at an arbitrary direction, not at the answer: the point must find its way.
            Vector3::new(0.6, 0.0, -0.8),
        );
        let f = rapier3d_f64::math::Vector::new(d.x, d.y, d.z);
        let ip = world.integration_parameters;
        for _ in 0..4000 {
            cj.update(&mut world.impulse_joints, &d, ip.dt);
            let b = &mut world.bodies[ball];
            b.reset_forces(false);
            b.add_force(f, true);
            world.step();
        }
        let h = ip.dt / ip.num_solver_iterations as f64;
        (cj.offset(&world.bodies), cj.load(&world.impulse_joints, h))
    }
}
