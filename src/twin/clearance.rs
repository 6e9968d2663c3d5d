//! Bearing free play as rapier joints.
//!
//! A joint with clearance lets the joint point of one body wander inside a small region fixed
//! in the other ("the socket"): for a ball joint an ellipsoid (semi-axis `axial/2` along the
//! socket axis, `radial/2` across it); for a revolute journal a disc of radius `radial/2` across
//! the axis times a slab of half-width `axial/2` along it. rapier limits a joint's linear axes
//! independently, which would make a box; a smooth region is realised instead as a frictionless
//! contact with its tangent plane: one joint whose first frame has its x axis along the outward
//! normal at the point where the current offset meets the boundary, limited to `±h` (`h` the
//! region's support distance along that normal), re-aimed before every step from the bodies'
//! positions ([`ClearanceJoint::update`]). Flat faces (the journal's slab) and zero play are
//! ordinary limits or locks of a second, fixed joint.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use rapier3d_f64::prelude::*;

use super::build::{to_iso, to_pose};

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

    /// The curved boundary's outward normal for offset `x` and the support distance along it:
    /// the tangent plane to keep the point behind. `None` when the region has no curved part
    /// or `x` gives no direction.
    fn tangent_plane(&self, x: &Vector3<f64>) -> Option<(Vector3<f64>, f64)> {
        let (e, a, r) = self.parts();
        if r <= 0.0 {
            return None;
        }
        let xa = x.dot(&e);
        let xr = x - e * xa;
        let n = match self {
            // Normal at the boundary point nearest to x (the contact normal of a ball pressed
            // slightly past the boundary), found in the meridian plane of x.
            Self::Ellipsoid { .. } if a > 0.0 => {
                let rho = xr.norm();
                let radial = if rho > 0.0 {
                    xr / rho
                } else {
                    any_perpendicular(&e)
                };
                let phi = nearest_normal_angle(a, r, xa.abs(), rho);
                e * (phi.cos() * xa.signum()) + radial * phi.sin()
            }
            // A disc (a = 0) or a journal: the curved part is the circle across the axis.
            _ => xr,
        };
        let norm = n.norm();
        if norm.is_nan() || norm <= 0.0 {
            return None;
        }
        let n = n / norm;
        let na = n.dot(&e);
        let h = match self {
            Self::Ellipsoid { .. } => (a * a * na * na + r * r * (1.0 - na * na)).max(0.0).sqrt(),
            Self::Cylinder { .. } => r,
        };
        Some((n, h))
    }
}

/// A unit vector perpendicular to `e`.
fn any_perpendicular(e: &Vector3<f64>) -> Vector3<f64> {
    let t = if e.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    (t - e * t.dot(e)).normalize()
}

/// For the ellipse `(u/a)² + (v/r)² = 1` and a point `(pu, pv)` with `pu, pv ≥ 0`, the angle φ
/// from the u axis of the outward normal at the ellipse point nearest to it. The normal at the
/// point of normal angle φ is `(cos φ, sin φ)` and the point `(a² cos φ, r² sin φ)/h(φ)`; the
/// nearest point is where `p` minus it is along the normal, found by bisection (the cross
/// product changes sign once on [0, π/2] for points outside; for points inside, the nearest
/// boundary point is the same construction).
fn nearest_normal_angle(a: f64, r: f64, pu: f64, pv: f64) -> f64 {
    let f = |phi: f64| {
        let (c, s) = (phi.cos(), phi.sin());
        let h = (a * a * c * c + r * r * s * s).sqrt();
        let (yu, yv) = (a * a * c / h, r * r * s / h);
        (pu - yu) * s - (pv - yv) * c
    };
    let (mut lo, mut hi) = (0.0f64, std::f64::consts::FRAC_PI_2);
    if pu == 0.0 && pv == 0.0 {
        return 0.0;
    }
    let (flo, fhi) = (f(lo), f(hi));
    if flo == 0.0 {
        return lo;
    }
    if fhi == 0.0 || flo.signum() == fhi.signum() {
        // Not bracketed (a point deep inside near an axis): the ray's normal is as good.
        return (pv / (r * r)).atan2(pu / (a * a));
    }
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if f(mid).signum() == flo.signum() {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// The rapier joints of one joint with clearance, and how to re-aim them.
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
    /// The joint of the joint's own rotations and the box around the play.
    pub fixed: ImpulseJointHandle,
    /// The re-aimed tangent-plane joint, when the region has a curved part.
    pub plane: Option<ImpulseJointHandle>,
    /// Last normal used (socket frame), kept when the offset gives no direction.
    pub normal: Vector3<f64>,
}

/// Least viscous damping of the joint point's motion in its play (N·s/m).
const FILM_DAMPING_MIN: f64 = 200.0;
/// The largest joint load the damping is sized for (N): the heaviest-loaded rod carries ~2 N.
const FILM_LOAD: f64 = 4.0;

/// The safety box around a curved play region, relative to its extent.
const SAFETY: f64 = 1.5;

/// A rotation taking the x axis onto `n`.
pub(crate) fn x_onto(n: &Vector3<f64>) -> UnitQuaternion<f64> {
    UnitQuaternion::rotation_between(&Vector3::x(), n)
        .unwrap_or_else(|| UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI))
}

/// The viscous damping (N·s/m) of the joint point's motion in its play, for a region whose
/// tangent plane is re-aimed every `lag` seconds.
///
/// A load `F` holds the point on a curved boundary of radius `ρ` like a pendulum of stiffness
/// `F/ρ`; a plane re-aimed once per step acts with up to a step's delay, which feeds the motion
/// along the boundary with about `(F/ρ)·lag/2` of negative damping. Twice that, for the
/// largest load, keeps every joint damped; the motion then settles within about `lag`. The
/// film carries no load at rest.
#[must_use]
pub(crate) fn film_damping(region: &PlayRegion, lag: f64) -> f64 {
    let (_, a, r) = region.parts();
    // Smallest radius of curvature of the curved part.
    let rho = match region {
        PlayRegion::Ellipsoid { .. } if a > 0.0 && r > 0.0 => (a.min(r) * a.min(r)) / a.max(r),
        _ => r,
    };
    if rho > 0.0 {
        (FILM_LOAD * lag / rho).max(FILM_DAMPING_MIN)
    } else {
        FILM_DAMPING_MIN
    }
}

/// Insert the joints of a clearance between `socket` and `ball`. `fixed_frame1`/`fixed_frame2`
/// are the frames of the joint's own rotational behaviour (x along the joint axis for a
/// journal); `angular_locked` the rotations it locks (empty for a ball joint). The region is
/// given in the socket body's frame; `initial_normal` aims the plane joint before the first
/// step (e.g. the expected load direction); the plane is re-aimed every `lag` seconds at most
/// (the longest step), which sizes the film damping ([`film_damping`]).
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
    initial_normal: Vector3<f64>,
    lag: f64,
) -> ClearanceJoint {
    let damping = film_damping(&region, lag);
    let (e, a, r) = region.parts();
    let journal = matches!(region, PlayRegion::Cylinder { .. });
    // The fixed joint: the joint's rotations and the box around the play. Its linear axes are
    // in `fixed_frame1`, whose x axis must be the region's axis.
    let fixed =     // The box around the region: exact on the flat parts (a journal's slab, zero play); around
    // the curved ones a looser bound ([`SAFETY`] times the extent, never touched at rest), which
    // only catches the joint point between two re-aimings of the plane.
    {
        let mut locked = angular_locked;
        let mut builder = GenericJointBuilder::new(JointAxesMask::empty());
        let curved = r > 0.0;
        if a <= 0.0 {
            locked |= JointAxesMask::LIN_X;
        } else {
            let ax = if journal || !curved { a } else { SAFETY * a };
            builder = builder.limits(JointAxis::LinX, [-ax, ax]);
        }
        if r <= 0.0 {
            locked |= JointAxesMask::LIN_Y | JointAxesMask::LIN_Z;
        } else {
            builder = builder
                .limits(JointAxis::LinY, [-SAFETY * r, SAFETY * r])
                .limits(JointAxis::LinZ, [-SAFETY * r, SAFETY * r]);
        }
        // A viscous film on every free translation: it carries no load at rest and damps the
        // rattle of the joint point in its play.
        for (axis, mask) in [
            (JointAxis::LinX, JointAxesMask::LIN_X),
            (JointAxis::LinY, JointAxesMask::LIN_Y),
            (JointAxis::LinZ, JointAxesMask::LIN_Z),
        ] {
            if !locked.contains(mask) {
                builder = builder
                    .motor_model(axis, MotorModel::ForceBased)
                    .motor_velocity(axis, 0.0, damping);
            }
        }
        debug_assert!((fixed_frame1.rotation * Vector3::x() - e).norm() < 1e-9);
        let joint = builder
            .locked_axes(locked)
            .local_frame1(to_pose(&fixed_frame1))
            .local_frame2(to_pose(&fixed_frame2))
            .contacts_enabled(false)
            .build();
        joints.insert(socket, ball, joint, true)
    };
    let normal = region
        .tangent_plane(&initial_normal)
        .map_or(initial_normal, |(n, _)| n);
    let plane = region.tangent_plane(&normal).map(|(n, h)| {
        let f1 = Isometry3::from_parts(Translation3::from(socket_anchor), x_onto(&n));
        let f2 = Isometry3::from_parts(Translation3::from(ball_anchor), UnitQuaternion::identity());
        let joint = GenericJointBuilder::new(JointAxesMask::empty())
            .limits(JointAxis::LinX, [-h, h])
            .local_frame1(to_pose(&f1))
            .local_frame2(to_pose(&f2))
            .contacts_enabled(false)
            .build();
        joints.insert(socket, ball, joint, true)
    });
    ClearanceJoint {
        socket,
        ball,
        socket_anchor,
        ball_anchor,
        region,
        fixed,
        plane,
        normal,
    }
}

impl ClearanceJoint {
    /// The joint point's offset from the socket centre, in the socket body's frame (m).
    pub(crate) fn offset(&self, bodies: &RigidBodySet) -> Vector3<f64> {
        let s = to_iso(bodies[self.socket].position());
        let b = to_iso(bodies[self.ball].position());
        let p = b * nalgebra::Point3::from(self.ball_anchor);
        s.inverse_transform_point(&p).coords - self.socket_anchor
    }

    /// The joint point's velocity relative to the socket, in the socket body's frame (m/s).
    fn relative_velocity(&self, bodies: &RigidBodySet) -> Vector3<f64> {
        let vel = |h: RigidBodyHandle, local: &Vector3<f64>| {
            let b = &bodies[h];
            let pose = to_iso(b.position());
            let p = pose * nalgebra::Point3::from(*local);
            let v = b.velocity_at_point(rapier3d_f64::math::Vector::new(p.x, p.y, p.z));
            (Vector3::new(v.x, v.y, v.z), pose)
        };
        let (vb, _) = vel(self.ball, &self.ball_anchor);
        let (vs, sp) = vel(self.socket, &self.socket_anchor);
        sp.rotation.inverse() * (vb - vs)
    }

    /// Re-aim the tangent plane for the coming step of `dt` (s): at the boundary point nearest
    /// to where the joint point will be at the step's end (its offset plus its relative
    /// velocity times `dt`). Aiming at the offset of the step's start would act with a step's
    /// delay, and a delayed restoring force pumps energy into the motion along the boundary.
    pub(crate) fn update(&mut self, bodies: &RigidBodySet, joints: &mut ImpulseJointSet, dt: f64) {
        let Some(h) = self.plane else { return };
        let x = self.offset(bodies) + self.relative_velocity(bodies) * dt;
        // Below a nanometre the offset's direction is noise: keep the plane.
        if x.norm() < 1e-9 {
            return;
        }
        let Some((n, d)) = self.region.tangent_plane(&x) else {
            return;
        };
        self.normal = n;
        if let Some(j) = joints.get_mut(h, false) {
            let f1 = Isometry3::from_parts(Translation3::from(self.socket_anchor), x_onto(&n));
            j.data.set_local_frame1(to_pose(&f1));
            j.data.set_limits(JointAxis::LinX, [-d, d]);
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
                let x = settle_under(region, d);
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

    fn settle_under(region: PlayRegion, d: Vector3<f64>) -> Vector3<f64> {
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
            world.integration_parameters.dt,
        );
        let f = rapier3d_f64::math::Vector::new(d.x, d.y, d.z);
        for _ in 0..4000 {
            cj.update(
                &world.bodies,
                &mut world.impulse_joints,
                world.integration_parameters.dt,
            );
            let b = &mut world.bodies[ball];
            b.reset_forces(false);
            b.add_force(f, true);
            world.step();
        }
        cj.offset(&world.bodies)
    }
}
