//! Mechanism → rapier world ("describe, then insert"). The only place that converts between
//! nalgebra (the description) and glam (rapier's public math).

use nalgebra::{Isometry3, Matrix3, UnitQuaternion, Vector3};
use rapier3d_f64::math::{Pose, Rotation, Vector};
use rapier3d_f64::prelude::*;

use crate::urdf::{Clearance, JointKind, Mechanism, ShapeKind};

/// nalgebra isometry → rapier pose.
pub(crate) fn to_pose(i: &Isometry3<f64>) -> Pose {
    let t = i.translation.vector;
    let q = i.rotation.quaternion();
    Pose::from_parts(
        Vector::new(t.x, t.y, t.z),
        Rotation::from_xyzw(q.i, q.j, q.k, q.w).normalize(),
    )
}

/// rapier pose → nalgebra isometry.
pub(crate) fn to_iso(p: &Pose) -> Isometry3<f64> {
    let t = p.translation;
    let q = p.rotation;
    Isometry3::from_parts(
        nalgebra::Translation3::new(t.x, t.y, t.z),
        UnitQuaternion::new_normalize(nalgebra::Quaternion::new(q.w, q.x, q.y, q.z)),
    )
}

pub(crate) fn to_vec(v: &Vector3<f64>) -> Vector {
    Vector::new(v.x, v.y, v.z)
}

pub(crate) fn to_na(v: Vector) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}

fn mat3(m: &Matrix3<f64>) -> rapier3d_f64::math::Matrix {
    rapier3d_f64::math::Matrix::from_cols(
        Vector::new(m[(0, 0)], m[(1, 0)], m[(2, 0)]),
        Vector::new(m[(0, 1)], m[(1, 1)], m[(2, 1)]),
        Vector::new(m[(0, 2)], m[(1, 2)], m[(2, 2)]),
    )
}

/// A rotation taking the x axis onto `axis` (the frame in which a rapier joint's free axis
/// is its local x).
fn axis_frame(axis: &Vector3<f64>) -> Isometry3<f64> {
    let r = UnitQuaternion::rotation_between(&Vector3::x(), axis)
        .unwrap_or_else(|| UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI));
    Isometry3::from_parts(nalgebra::Translation3::identity(), r)
}

/// Collision groups: the mechanism's own parts never collide with each other; group 2 is for
/// artifacts and stands.
pub(crate) const MECHANISM: Group = Group::GROUP_1;
/// Artifacts.
pub(crate) const ARTIFACTS: Group = Group::GROUP_2;

/// Handles of what was inserted, in the description's order.
#[derive(Debug, Clone)]
pub(crate) struct Built {
    /// Rigid body of every link (links merged by fixed joints share one).
    pub body_of_link: Vec<RigidBodyHandle>,
    /// Pose of each link frame in its body's frame.
    pub link_in_body: Vec<Isometry3<f64>>,
    /// The backlash (nut–carriage) joint per drive joint index.
    pub backlash_joints: Vec<(usize, ImpulseJointHandle)>,
}

fn play_limits(
    builder: GenericJointBuilder,
    axes: &[(JointAxis, f64)],
) -> (GenericJointBuilder, JointAxesMask) {
    let mut b = builder;
    let mut locked = JointAxesMask::empty();
    for &(axis, play) in axes {
        let mask = match axis {
            JointAxis::LinX => JointAxesMask::LIN_X,
            JointAxis::LinY => JointAxesMask::LIN_Y,
            JointAxis::LinZ => JointAxesMask::LIN_Z,
            JointAxis::AngX => JointAxesMask::ANG_X,
            JointAxis::AngY => JointAxesMask::ANG_Y,
            JointAxis::AngZ => JointAxesMask::ANG_Z,
        };
        if play > 0.0 {
            b = b.limits(axis, [-play / 2.0, play / 2.0]);
        } else {
            locked |= mask;
        }
    }
    (b, locked)
}

/// Insert the mechanism into `world` at its home pose. Returns the handles.
pub(crate) fn insert(mech: &Mechanism, world: &mut PhysicsWorld) -> Built {
    let n = mech.links.len();
    let home = mech.home_poses();
    // Body groups: a link joins its parent's body through a fixed joint.
    let mut group = (0..n).collect::<Vec<_>>();
    let mut link_in_body = vec![Isometry3::identity(); n];
    // Links fixed directly to the root become fixed bodies of their own, so that each arm
    // is a separate multibody rooted on its rail: the multibody mass matrix costs O(n²-n³) in
    // its degrees of freedom, and three trees of 5-6 are far cheaper than one of 16.
    let mut fixed_root = vec![false; n];
    fixed_root[0] = true;
    for j in &mech.joints {
        if j.kind == JointKind::Fixed {
            if j.parent == 0 {
                fixed_root[j.child] = true;
            } else {
                group[j.child] = group[j.parent];
                link_in_body[j.child] = link_in_body[j.parent] * j.origin;
            }
        }
    }
    let drive_children: Vec<usize> = mech
        .joints
        .iter()
        .filter(|j| j.drive.is_some())
        .map(|j| j.child)
        .collect();
    let mut body_of_group = vec![None; n];
    for g in 0..n {
        if group[g] != g {
            continue;
        }
        let builder = if fixed_root[g] {
            RigidBodyBuilder::fixed()
        } else if drive_children.contains(&g) {
            RigidBodyBuilder::kinematic_position_based()
        } else {
            RigidBodyBuilder::dynamic()
        };
        // Mass properties from the URDF inertials of every link of the group.
        let mut mp = MassProperties::default();
        for l in (0..n).filter(|&l| group[l] == g) {
            let link = &mech.links[l];
            if link.mass > 0.0 {
                let local = MassProperties::with_inertia_matrix(Vector::ZERO, link.mass, mat3(&link.inertia));
                mp += local.transform_by(&to_pose(&(link_in_body[l] * link.inertial_origin)));
            }
        }
        let body = builder
            .pose(to_pose(&home[g]))
            .additional_mass_properties(mp)
            .can_sleep(false)
            .build();
        body_of_group[g] = Some(world.bodies.insert(body));
    }
    let body_of_link: Vec<RigidBodyHandle> = (0..n)
        .map(|l| body_of_group[group[l]].expect("group body"))
        .collect();
    // Colliders (massless: the mass comes from the inertials).
    for (l, link) in mech.links.iter().enumerate() {
        for s in &link.collisions {
            let (shape, extra) = match s.kind {
                ShapeKind::Box { size } => (
                    ColliderBuilder::cuboid(size[0] / 2.0, size[1] / 2.0, size[2] / 2.0),
                    Isometry3::identity(),
                ),
                ShapeKind::Sphere { radius } => (ColliderBuilder::ball(radius), Isometry3::identity()),
                // rapier's cylinder is along y; URDF's along z.
                ShapeKind::Cylinder { radius, length } => (
                    ColliderBuilder::cylinder(length / 2.0, radius),
                    Isometry3::from_parts(
                        nalgebra::Translation3::identity(),
                        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2),
                    ),
                ),
            };
            let c = shape
                .density(0.0)
                .position(to_pose(&(link_in_body[l] * s.origin * extra)))
                .collision_groups(InteractionGroups::new(
                    MECHANISM,
                    ARTIFACTS,
                    InteractionTestMode::And,
                ))
                .build();
            world
                .colliders
                .insert_with_parent(c, body_of_link[l], &mut world.bodies);
        }
    }
    // Tree joints.
    let mut backlash_joints = Vec::new();
    for (ji, j) in mech.joints.iter().enumerate() {
        if j.kind == JointKind::Fixed {
            // Merged into the parent's body, or (children of the root) a fixed body of its own:
            // two fixed bodies need no constraint between them.
            continue;
        }
        let b1 = body_of_link[j.parent];
        let b2 = body_of_link[j.child];
        let f = axis_frame(&j.axis);
        let frame1 = to_pose(&(link_in_body[j.parent] * j.origin * f));
        let frame2 = to_pose(&(link_in_body[j.child] * f));
        if let Some(d) = &j.drive {
            // The nut is kinematic (moved by the servo); the backlash joint couples it to the
            // carriage along the screw axis only.
            let bc = body_of_link[d.carriage];
            let rel = home[d.carriage].inverse() * home[j.child];
            let fr1 = to_pose(&(link_in_body[j.child] * f));
            let fr2 = to_pose(&(link_in_body[d.carriage] * rel * f));
            let (b, locked) = play_limits(
                GenericJointBuilder::new(JointAxesMask::empty()),
                &[(JointAxis::LinX, d.backlash)],
            );
            let joint = b
                .locked_axes(locked)
                .local_frame1(fr1)
                .local_frame2(fr2)
                .contacts_enabled(false)
                .build();
            let h = world.impulse_joints.insert(b2, bc, joint, true);
            backlash_joints.push((ji, h));
            continue;
        }
        let locked_kind = match j.kind {
            JointKind::Prismatic => JointAxesMask::LOCKED_PRISMATIC_AXES,
            _ => JointAxesMask::LOCKED_REVOLUTE_AXES,
        };
        let free_axis = if j.kind == JointKind::Prismatic {
            JointAxis::LinX
        } else {
            JointAxis::AngX
        };
        if let Some(c) = j.clearance {
            // Free play: the joint's own freedom, plus limited translations (radial across the
            // axis, axial along it); the two other rotations locked.
            let Clearance { radial, axial } = c;
            let base = GenericJointBuilder::new(JointAxesMask::empty())
                .local_frame1(frame1)
                .local_frame2(frame2);
            let lin: Vec<(JointAxis, f64)> = if j.kind == JointKind::Prismatic {
                vec![(JointAxis::LinY, radial), (JointAxis::LinZ, radial)]
            } else {
                vec![
                    (JointAxis::LinX, axial),
                    (JointAxis::LinY, radial),
                    (JointAxis::LinZ, radial),
                ]
            };
            let (b, mut locked) = play_limits(base, &lin);
            locked |= JointAxesMask::ANG_Y | JointAxesMask::ANG_Z;
            if j.kind == JointKind::Prismatic {
                locked |= JointAxesMask::ANG_X;
            }
            let joint = b.locked_axes(locked).contacts_enabled(false).build();
            world.impulse_joints.insert(b1, b2, joint, true);
            continue;
        }
        let mut b = GenericJointBuilder::new(locked_kind)
            .local_frame1(frame1)
            .local_frame2(frame2)
            .contacts_enabled(false);
        if j.friction > 0.0 {
            // Coulomb friction as a velocity motor with target 0, capped at the friction force.
            b = b
                .motor_model(free_axis, MotorModel::ForceBased)
                .motor_velocity(free_axis, 0.0, 1.0e8)
                .motor_max_force(free_axis, j.friction);
        }
        let joint = b.build();
        if world.multibody_joints.insert(b1, b2, joint, true).is_none() {
            // rapier refuses a multibody link that would close a loop; the validated tree never
            // does, but keep the joint as an impulse joint rather than dropping it.
            world.impulse_joints.insert(b1, b2, joint, true);
        }
    }
    // Loop closures: spherical, with free play when a clearance is given.
    for c in &mech.closures {
        let b1 = body_of_link[c.parent];
        let b2 = body_of_link[c.child];
        // World-aligned joint frames at home, so that the play box is the same in both.
        let p1 = link_in_body[c.parent] * nalgebra::Translation3::from(c.parent_anchor);
        let p2 = link_in_body[c.child] * nalgebra::Translation3::from(c.child_anchor);
        let r1 = (home[c.parent] * link_in_body[c.parent].inverse())
            .rotation
            .inverse();
        let r2 = (home[c.child] * link_in_body[c.child].inverse())
            .rotation
            .inverse();
        let f1 = Isometry3::from_parts(p1.translation, r1);
        let f2 = Isometry3::from_parts(p2.translation, r2);
        let play = c.clearance.map_or(0.0, |k| k.radial.max(k.axial));
        let (b, locked) = play_limits(
            GenericJointBuilder::new(JointAxesMask::empty())
                .local_frame1(to_pose(&f1))
                .local_frame2(to_pose(&f2)),
            &[
                (JointAxis::LinX, play),
                (JointAxis::LinY, play),
                (JointAxis::LinZ, play),
            ],
        );
        let joint = b.locked_axes(locked).contacts_enabled(false).build();
        world.impulse_joints.insert(b1, b2, joint, true);
    }
    Built {
        body_of_link,
        link_in_body,
        backlash_joints,
    }
}
