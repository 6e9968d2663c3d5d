//! The machine description made in code: the standard machine equals what the URDF loader
//! reads from the shipped file, other dimensions build other machines, and what is derived
//! from a machine (masses, the machine rebuilt to true dimensions).

use nalgebra::{Isometry3, Matrix3, Vector3};
use pcmm::mechanism::standard::{StandardGeometry, pcmm};
use pcmm::mechanism::{
    JointDesc, JointKind, LinkDesc, Mechanism, MechanismBuilder, ProbeSpec, ShapeDesc, ShapeKind,
};
use pcmm::urdf::load_urdf;

use crate::harness::root;

fn standard() -> Mechanism {
    pcmm(&StandardGeometry::default()).unwrap()
}

/// Equal within 1e-12 relative (the file writes 15 significant digits; its rotations go
/// through roll-pitch-yaw): lengths in m, masses in kg, inertias in kg·m², forces in N.
fn near(a: f64, b: f64, what: &str) {
    assert!(
        (a - b).abs() <= 1e-12 * a.abs().max(b.abs()).max(1.0),
        "{what}: {a} (code) vs {b} (file)"
    );
}

fn near_vec(a: &Vector3<f64>, b: &Vector3<f64>, what: &str) {
    for i in 0..3 {
        near(a[i], b[i], what);
    }
}

fn near_iso(a: &Isometry3<f64>, b: &Isometry3<f64>, what: &str) {
    near_vec(&a.translation.vector, &b.translation.vector, what);
    let (ra, rb) = (a.rotation.to_rotation_matrix(), b.rotation.to_rotation_matrix());
    for (x, y) in ra.matrix().iter().zip(rb.matrix().iter()) {
        near(*x, *y, what);
    }
}

fn near_shapes(a: &[ShapeDesc], b: &[ShapeDesc], what: &str) {
    assert_eq!(a.len(), b.len(), "{what}: number of shapes");
    for (x, y) in a.iter().zip(b) {
        match (x.kind, y.kind) {
            (ShapeKind::Box { size: s }, ShapeKind::Box { size: t }) => {
                near_vec(&Vector3::from(s), &Vector3::from(t), what);
            }
            (ShapeKind::Cylinder { radius: r, length: l }, ShapeKind::Cylinder { radius: q, length: m }) => {
                near(r, q, what);
                near(l, m, what);
            }
            (ShapeKind::Sphere { radius: r }, ShapeKind::Sphere { radius: q }) => near(r, q, what),
            (k, l) => panic!("{what}: {k:?} (code) vs {l:?} (file)"),
        }
        near_iso(&x.origin, &y.origin, what);
        assert_eq!(x.rgba, y.rgba, "{what}: colour");
    }
}

fn near_link(a: &LinkDesc, b: &LinkDesc) {
    assert_eq!(a.name, b.name);
    let what = &a.name;
    near(a.mass, b.mass, what);
    near_iso(&a.inertial_origin, &b.inertial_origin, what);
    for (x, y) in a.inertia.iter().zip(b.inertia.iter()) {
        near(*x, *y, what);
    }
    near_shapes(&a.visuals, &b.visuals, what);
    near_shapes(&a.collisions, &b.collisions, what);
}

fn near_joint(a: &JointDesc, b: &JointDesc) {
    assert_eq!(a.name, b.name);
    let what = &a.name;
    assert_eq!((a.kind, a.parent, a.child), (b.kind, b.parent, b.child), "{what}");
    near_iso(&a.origin, &b.origin, what);
    near_vec(&a.axis, &b.axis, what);
    near(a.lower, b.lower, what);
    near(a.upper, b.upper, what);
    near(a.friction, b.friction, what);
    assert_eq!(a.clearance, b.clearance, "{what}");
    match (&a.drive, &b.drive) {
        (None, None) => {}
        (Some(x), Some(y)) => {
            assert_eq!(
                (x.carriage, x.counts_per_rev),
                (y.carriage, y.counts_per_rev),
                "{what}"
            );
            for (u, v) in [
                (x.lead, y.lead),
                (x.zero_offset_error, y.zero_offset_error),
                (x.max_speed, y.max_speed),
                (x.max_accel, y.max_accel),
                (x.backlash, y.backlash),
            ] {
                near(u, v, what);
            }
        }
        (x, y) => panic!("{what}: drive {x:?} (code) vs {y:?} (file)"),
    }
}

fn near_probe(a: &ProbeSpec, b: &ProbeSpec) {
    assert_eq!(a.ball, b.ball);
    for (x, y, what) in [
        (a.ball_radius, b.ball_radius, "ball radius"),
        (
            a.trigger_force_lateral,
            b.trigger_force_lateral,
            "lateral trigger force",
        ),
        (
            a.trigger_force_axial,
            b.trigger_force_axial,
            "axial trigger force",
        ),
        (a.stiffness_lateral, b.stiffness_lateral, "lateral stiffness"),
        (a.stiffness_axial, b.stiffness_axial, "axial stiffness"),
        (a.lobing, b.lobing, "lobing"),
        (a.lobing_phase, b.lobing_phase, "lobing phase"),
        (a.repeatability, b.repeatability, "repeatability"),
        (a.latency, b.latency, "latency"),
        (a.overtravel, b.overtravel, "overtravel"),
        (
            a.overtravel_stiffness,
            b.overtravel_stiffness,
            "overtravel stiffness",
        ),
    ] {
        near(x, y, what);
    }
}

/// The machine built in code is the one the URDF loader reads from `urdf/pcmm.urdf`: every
/// link, joint, closure and the probe, in the same order, equal to 1e-12 (the file rounds
/// to 15 digits); its source and line numbers aside. What is derived from both agrees too.
#[test]
fn the_standard_machine_is_the_shipped_urdf() {
    let code = standard();
    let file = load_urdf(&root().join("urdf/pcmm.urdf")).unwrap();
    assert_eq!(code.name, file.name);
    assert_eq!(code.source, "standard pcmm");
    assert_eq!(code.links.len(), file.links.len());
    for (a, b) in code.links.iter().zip(&file.links) {
        near_link(a, b);
    }
    assert_eq!(code.joints.len(), file.joints.len());
    for (a, b) in code.joints.iter().zip(&file.joints) {
        near_joint(a, b);
    }
    assert_eq!(code.closures.len(), file.closures.len());
    for (a, b) in code.closures.iter().zip(&file.closures) {
        assert_eq!((&a.name, a.parent, a.child), (&b.name, b.parent, b.child));
        near_vec(&a.parent_anchor, &b.parent_anchor, &a.name);
        near_vec(&a.child_anchor, &b.child_anchor, &a.name);
        assert_eq!(a.clearance, b.clearance, "{}", a.name);
    }
    near_probe(code.probe.as_ref().unwrap(), file.probe.as_ref().unwrap());
    let (vc, vf) = (code.virtual_link().unwrap(), file.virtual_link().unwrap());
    for i in 0..3 {
        near(vc.params.rod[i], vf.params.rod[i], "virtual rod");
        near(vc.q_home[i], vf.q_home[i], "q at home");
    }
    near(vc.params.probe, vf.params.probe, "virtual probe");
    assert_eq!(
        (vc.drive_joint, vc.guide_joint, vc.effector, vc.tip),
        (vf.drive_joint, vf.guide_joint, vf.effector, vf.tip)
    );
    let (mc, mf) = (code.mass_model(9.81).unwrap(), file.mass_model(9.81).unwrap());
    near(mc.effector_mass, mf.effector_mass, "effector mass");
    near_vec(&mc.effector_com, &mf.effector_com, "effector centre of mass");
    for (a, b) in mc.rods.iter().zip(&mf.rods) {
        near(a.effector_end_mass, b.effector_end_mass, "rod end mass");
        near_vec(&a.carriage_end_home, &b.carriage_end_home, "rod carriage end");
    }
}

/// Other dimensions build another machine, whose derived virtual-link model has them: rods
/// of 300 mm, a 25 mm probe, effector joints on 45 mm and carriage joints 12 mm out (so
/// carriage travel = q + 33 mm), the tip 160 mm up at home, q = √(300² − 185²) mm.
#[test]
fn other_dimensions_build_another_machine() {
    let g = StandardGeometry {
        rod_length: 0.300,
        probe_length: 0.025,
        effector_radius: 0.045,
        carriage_offset: 0.012,
        rod_spacing: 0.050,
        tip_home_z: 0.160,
    };
    let m = pcmm(&g).unwrap();
    let vl = m.virtual_link().unwrap();
    let q_home = (0.300f64.powi(2) - 0.185f64.powi(2)).sqrt();
    for i in 0..3 {
        assert!((vl.params.rod[i] - 0.300).abs() < 1e-12, "{:?}", vl.params.rod);
        assert!((vl.q_home[i] - q_home).abs() < 1e-12, "{:?}", vl.q_home);
    }
    assert!((vl.params.probe - 0.025).abs() < 1e-12);
    assert!((vl.joint_radius_difference - 0.033).abs() < 1e-12);
    let tip = m.home_poses()[vl.tip].translation.vector;
    assert!((tip - Vector3::new(0.0, 0.0, 0.160)).norm() < 1e-12, "{tip}");
    // A pair's rods are 50 mm apart at the effector.
    let ends: Vec<_> = m.closures[..2].iter().map(|c| c.child_anchor).collect();
    assert!(((ends[0] - ends[1]).norm() - 0.050).abs() < 1e-12);
}

/// Dimensions that cannot assemble are refused, naming the machine.
#[test]
fn dimensions_that_cannot_assemble_are_refused() {
    let short = StandardGeometry {
        rod_length: 0.15,
        ..StandardGeometry::default()
    };
    let e = pcmm(&short).unwrap_err().to_string();
    assert!(
        e.starts_with("standard pcmm: ") && e.contains("cannot reach"),
        "{e}"
    );
    let nan = StandardGeometry {
        rod_spacing: f64::NAN,
        ..StandardGeometry::default()
    };
    let e = pcmm(&nan).unwrap_err().to_string();
    assert!(e.contains("positive and finite"), "{e}");
    let stub = StandardGeometry {
        probe_length: 0.010,
        ..StandardGeometry::default()
    };
    assert!(
        pcmm(&stub)
            .unwrap_err()
            .to_string()
            .contains("shorter than its body")
    );
}

fn bare(name: &str) -> LinkDesc {
    LinkDesc {
        name: name.into(),
        mass: 1.0,
        inertial_origin: Isometry3::identity(),
        inertia: Matrix3::identity() * 1e-3,
        visuals: Vec::new(),
        collisions: Vec::new(),
    }
}

fn fixed(parent: usize, child: usize) -> JointDesc {
    JointDesc {
        name: format!("j{parent}{child}"),
        kind: JointKind::Fixed,
        parent,
        child,
        origin: Isometry3::translation(0.0, 0.0, 0.1),
        axis: Vector3::x(),
        lower: 0.0,
        upper: 0.0,
        friction: 0.0,
        clearance: None,
        drive: None,
    }
}

/// The builder puts the root first and the joints parents first, renumbering what refers to
/// links; a second root, a cycle or an index past the links is refused.
#[test]
fn the_builder_orders_the_tree_and_refuses_what_is_not_one() {
    // Links added leaf first: c ← b ← a (root a is link 2).
    let mut b = MechanismBuilder::new("chain", "test chain");
    let (c, bb, a) = (b.link(bare("c")), b.link(bare("b")), b.link(bare("a")));
    b.joint(fixed(bb, c));
    b.joint(fixed(a, bb));
    let m = b.build().unwrap();
    let names: Vec<&str> = m.links.iter().map(|l| l.name.as_str()).collect();
    assert_eq!(names, ["a", "b", "c"]);
    let order: Vec<(usize, usize)> = m.joints.iter().map(|j| (j.parent, j.child)).collect();
    assert_eq!(order, [(0, 1), (1, 2)]);
    assert!((m.home_poses()[2].translation.z - 0.2).abs() < 1e-15);
    // Two roots.
    let mut b = MechanismBuilder::new("two", "test two");
    let (x, y, z) = (b.link(bare("x")), b.link(bare("y")), b.link(bare("z")));
    b.joint(fixed(x, y));
    let _ = z;
    let e = b.build().unwrap_err().to_string();
    assert!(
        e == "test two: expected exactly one root link, found 2 (x, z): a cycle or a detached link",
        "{e}"
    );
    // An index past the links.
    let mut b = MechanismBuilder::new("bad", "test bad");
    let x = b.link(bare("x"));
    b.joint(fixed(x, 7));
    let e = b.build().unwrap_err().to_string();
    assert!(e.contains("joint `j07`: child link 7: no such link"), "{e}");
}

/// The mass model for the statics, from the machine's inertials by hand: the effector group
/// (effector 150 g, probe body 50 g, stylus 2 g, ball 0.3 g) and per rod half of the 30 g
/// tube (centre of mass at mid-rod) at the effector end; every rod's carriage-end cross (5 g)
/// sits at the carriage.
#[test]
fn mass_model_lumps_the_inertials_by_the_lever_rule() {
    let m = standard();
    let mm = m.mass_model(9.81).unwrap();
    assert!((mm.effector_mass - 0.2023).abs() < 1e-12, "{}", mm.effector_mass);
    assert_eq!(mm.rods.len(), 6);
    for r in &mm.rods {
        assert!((r.mass - 0.035).abs() < 1e-12, "{r:?}");
        assert!((r.effector_end_mass - 0.015).abs() < 1e-9, "{r:?}");
    }
    assert_eq!(
        (0..3)
            .map(|a| mm.rods.iter().filter(|r| r.axis == a).count())
            .collect::<Vec<_>>(),
        vec![2, 2, 2]
    );
    assert_eq!(mm.guide_friction, [2.0; 3]);
}

/// The machine rebuilt to other dimensions (a scenario's `[machine.true]`): the derived
/// virtual-link model has exactly the asked rod lengths and probe length, the closures coincide
/// at the new home, the carriages stay at their home positions, and the tip sits where the
/// forward kinematics of the new model puts it.
#[test]
fn machine_rebuilt_to_true_dimensions_derives_them() {
    let m = standard();
    let rod = [0.29102, 0.28995, 0.290043];
    let probe = 0.02004;
    let t = m.with_geometry(rod, probe, Some(0.0011)).unwrap();
    let vl = t.virtual_link().unwrap();
    let home_q = m.virtual_link().unwrap().q_home;
    for (i, want) in rod.iter().enumerate() {
        assert!((vl.params.rod[i] - want).abs() < 1e-12, "{:?}", vl.params.rod);
        assert!((vl.q_home[i] - home_q[i]).abs() < 1e-12);
    }
    assert!((vl.params.probe - probe).abs() < 1e-12);
    let tip = t.home_poses()[vl.tip].translation.vector;
    let fk = pcmm::kinematics::forward_virtual(&vl.params, &vl.q_home).unwrap();
    assert!((tip - fk).norm() < 1e-12, "{tip} vs {fk}");
    assert!((t.probe.as_ref().unwrap().ball_radius - 0.0011).abs() < 1e-15);
    // The rods' mass stays at mid-rod.
    let mm = t.mass_model(9.81).unwrap();
    assert!(mm.rods.iter().all(|r| (r.effector_end_mass - 0.015).abs() < 1e-9));
}
