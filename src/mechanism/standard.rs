//! The shipped machine built in code: the 3-DOF linear-delta PCMM that `urdf/pcmm.urdf`
//! describes (`tools/gen_urdf.py` writes that file from the same design values), for tests
//! and tools that need a machine without reading a file. docs/geometry.md gives the
//! dimensions and the masses.
//!
//! The zero configuration of every joint is the home pose, the probe tip at
//! `(0, 0, tip_home_z)`, so that the loop closures coincide there.

use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};

use super::{
    Clearance, ClosureDesc, Drive, JointDesc, JointKind, LinkDesc, Mechanism, MechanismBuilder,
    MechanismError, ProbeSpec, ShapeDesc, ShapeKind,
};
use crate::kinematics::AXES;

/// The design dimensions of the machine (m); the default is the shipped machine's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StandardGeometry {
    /// Length of every rod between its joint points, the virtual rod length `l_i` (m).
    pub rod_length: f64,
    /// Effector joint plane → probe-ball centre, the virtual probe length `l_p` (m); more
    /// than the 14 mm the effector's lower half and the probe body take.
    pub probe_length: f64,
    /// Radius of the effector's joint points about its centre (m).
    pub effector_radius: f64,
    /// Radial offset of the carriage's joint points outward from the carriage origin (m).
    pub carriage_offset: f64,
    /// Spacing of the two rods of a parallelogram (m).
    pub rod_spacing: f64,
    /// Height of the probe tip at the home pose (m).
    pub tip_home_z: f64,
}

impl Default for StandardGeometry {
    /// The shipped machine: rods 290 mm, probe 20 mm, effector joints on a 50 mm radius,
    /// carriage joints 10 mm out, rods 40 mm apart, the tip 150 mm up at home.
    fn default() -> Self {
        Self {
            rod_length: 0.290,
            probe_length: 0.020,
            effector_radius: 0.050,
            carriage_offset: 0.010,
            rod_spacing: 0.040,
            tip_home_z: 0.150,
        }
    }
}

/// The effector's half thickness plus the probe body's height (m): the stylus is the rest of
/// the probe length.
const PROBE_BODY_DROP: f64 = 0.014;

/// The colours of the parts (RGBA).
mod colour {
    pub const BASE: [f64; 4] = [0.35, 0.36, 0.38, 1.0];
    pub const RAIL: [f64; 4] = [0.7, 0.7, 0.72, 1.0];
    pub const CARRIAGE: [f64; 4] = [0.15, 0.35, 0.75, 1.0];
    pub const NUT: [f64; 4] = [0.85, 0.6, 0.1, 1.0];
    pub const ROD: [f64; 4] = [0.1, 0.1, 0.1, 1.0];
    pub const JOINT: [f64; 4] = [0.8, 0.1, 0.1, 1.0];
    pub const EFFECTOR: [f64; 4] = [0.2, 0.7, 0.3, 1.0];
    pub const PROBE: [f64; 4] = [0.9, 0.9, 0.9, 1.0];
    pub const RUBY: [f64; 4] = [0.8, 0.0, 0.2, 1.0];
}

fn pose(xyz: [f64; 3], rotation: UnitQuaternion<f64>) -> Isometry3<f64> {
    Isometry3::from_parts(Translation3::new(xyz[0], xyz[1], xyz[2]), rotation)
}

fn at(xyz: [f64; 3]) -> Isometry3<f64> {
    pose(xyz, UnitQuaternion::identity())
}

/// Principal moments of a box of mass `m` and sides `s` (kg·m²).
fn box_inertia(m: f64, s: [f64; 3]) -> [f64; 3] {
    [
        m * (s[1] * s[1] + s[2] * s[2]) / 12.0,
        m * (s[0] * s[0] + s[2] * s[2]) / 12.0,
        m * (s[0] * s[0] + s[1] * s[1]) / 12.0,
    ]
}

/// Principal moments of a solid cylinder along z of mass `m`, radius `r`, length `h`.
fn cylinder_inertia(m: f64, r: f64, h: f64) -> [f64; 3] {
    let i = m * (3.0 * r * r + h * h) / 12.0;
    [i, i, m * r * r / 2.0]
}

/// A link of mass `mass` (kg) with principal moments `inertia` about its centre of mass `com`
/// (link frame, m), and one shape, seen in `rgba` and colliding when `collides`.
fn link(
    name: &str,
    (mass, inertia, com): (f64, [f64; 3], [f64; 3]),
    (kind, origin): (ShapeKind, Isometry3<f64>),
    rgba: [f64; 4],
    collides: bool,
) -> LinkDesc {
    let shape = ShapeDesc {
        kind,
        origin,
        rgba: Some(rgba),
    };
    LinkDesc {
        name: name.to_string(),
        mass,
        inertial_origin: at(com),
        inertia: Matrix3::from_diagonal(&Vector3::from(inertia)),
        collisions: if collides {
            vec![ShapeDesc { rgba: None, ..shape }]
        } else {
            Vec::new()
        },
        visuals: vec![shape],
    }
}

/// A joint of `kind` from `parent` to `child` at `origin`, turning or sliding about `axis`
/// within `limits` (m or rad); no friction, clearance or drive.
fn joint(
    name: &str,
    kind: JointKind,
    (parent, child): (usize, usize),
    origin: Isometry3<f64>,
    axis: Vector3<f64>,
    (lower, upper): (f64, f64),
) -> JointDesc {
    JointDesc {
        name: name.to_string(),
        kind,
        parent,
        child,
        origin,
        axis,
        lower,
        upper,
        friction: 0.0,
        clearance: None,
        drive: None,
    }
}

fn fixed(name: &str, links: (usize, usize), origin: Isometry3<f64>) -> JointDesc {
    joint(name, JointKind::Fixed, links, origin, Vector3::x(), (0.0, 0.0))
}

/// The machine that `urdf/pcmm.urdf` describes, built to `g`: a base, three rails at 120°
/// each with a carriage on a prismatic guide (2 N of friction) and a ball-screw nut (lead
/// 5 mm, 2000 lines × 4, 100 mm/s, 1000 mm/s², no backlash or homing error), per carriage a
/// parallelogram of two rods on two-axis joints, each rod's far end a spherical loop closure
/// (no clearance) on the effector, which hangs from the base on a floating joint; under it
/// the probe body, the stylus, the 2 mm ruby ball and the tip frame, and a TP20-class probe
/// ([`ProbeSpec::tp20`]). Its source is `standard pcmm`.
///
/// Dimensions that cannot assemble (not finite and positive; rods too short to reach the
/// home pose; a probe shorter than the probe body) are an error.
pub fn pcmm(g: &StandardGeometry) -> Result<Mechanism, MechanismError> {
    const SOURCE: &str = "standard pcmm";
    let err = |message: String| MechanismError::Inconsistent {
        file: SOURCE.to_string(),
        message,
    };
    let lengths = [
        g.rod_length,
        g.probe_length,
        g.effector_radius,
        g.carriage_offset,
        g.rod_spacing,
        g.tip_home_z,
    ];
    if !lengths.iter().all(|v| v.is_finite() && *v > 0.0) {
        return Err(err(format!("the dimensions {g:?} must be positive and finite")));
    }
    let w_home = g.tip_home_z + g.probe_length;
    if g.rod_length <= w_home || g.probe_length <= PROBE_BODY_DROP {
        return Err(err(format!(
            "rods of {} m cannot reach an effector {w_home} m up, or a probe of {} m is shorter than its body ({PROBE_BODY_DROP} m)",
            g.rod_length, g.probe_length
        )));
    }
    let rod = g.rod_length;
    // Virtual carriage position and carriage travel at home.
    let q_home = (rod * rod - w_home * w_home).sqrt();
    let s_home = q_home + g.effector_radius - g.carriage_offset;
    let quarter = UnitQuaternion::from_euler_angles(0.0, std::f64::consts::FRAC_PI_2, 0.0);
    let mut b = MechanismBuilder::new("pcmm", SOURCE);
    let base = b.link(link(
        "base",
        (20.0, cylinder_inertia(20.0, 0.47, 0.02), [0.0; 3]),
        (
            ShapeKind::Cylinder {
                radius: 0.47,
                length: 0.02,
            },
            at([0.0, 0.0, -0.07]),
        ),
        colour::BASE,
        true,
    ));
    let mut rods = Vec::new();
    for (i, u) in AXES.iter().enumerate() {
        let psi = u[1].atan2(u[0]);
        let rail = b.link(link(
            &format!("rail_{i}"),
            (2.0, box_inertia(2.0, [0.42, 0.03, 0.02]), [0.0; 3]),
            (
                ShapeKind::Box {
                    size: [0.42, 0.03, 0.02],
                },
                at([0.23, 0.0, -0.05]),
            ),
            colour::RAIL,
            true,
        ));
        b.joint(fixed(
            &format!("base_to_rail_{i}"),
            (base, rail),
            pose([0.0; 3], UnitQuaternion::from_euler_angles(0.0, 0.0, psi)),
        ));
        let carriage = b.link(link(
            &format!("carriage_{i}"),
            (0.5, box_inertia(0.5, [0.06, 0.07, 0.03]), [0.0; 3]),
            (
                ShapeKind::Box {
                    size: [0.06, 0.07, 0.025],
                },
                at([0.0, 0.0, -0.0275]),
            ),
            colour::CARRIAGE,
            true,
        ));
        let travel = (0.04 - s_home, 0.40 - s_home);
        b.joint(JointDesc {
            friction: 2.0,
            ..joint(
                &format!("axis_{i}_guide"),
                JointKind::Prismatic,
                (rail, carriage),
                at([s_home, 0.0, 0.0]),
                Vector3::x(),
                travel,
            )
        });
        let nut = b.link(link(
            &format!("nut_{i}"),
            (0.2, cylinder_inertia(0.2, 0.012, 0.03), [0.0; 3]),
            (
                ShapeKind::Cylinder {
                    radius: 0.012,
                    length: 0.03,
                },
                pose([0.0, 0.0, -0.05], quarter),
            ),
            colour::NUT,
            false,
        ));
        b.joint(JointDesc {
            drive: Some(Drive {
                carriage,
                lead: 5e-3,
                counts_per_rev: 8000,
                zero_offset_error: 0.0,
                max_speed: 0.1,
                max_accel: 1.0,
                backlash: 0.0,
                line: 0,
            }),
            ..joint(
                &format!("axis_{i}_screw"),
                JointKind::Prismatic,
                (rail, nut),
                at([s_home, 0.0, 0.0]),
                Vector3::x(),
                travel,
            )
        });
        // The rod frame in the carriage frame: x along the rod (carriage → effector), y along
        // the rail frame's y (the pair's tangent), z = x × y, the normal of the parallelogram.
        let d = Vector3::new(-q_home / rod, 0.0, w_home / rod);
        let t = Vector3::y();
        let rod_turn = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(
            Matrix3::from_columns(&[d, t, d.cross(&t)]),
        ));
        for (side, sign) in [("a", 1.0), ("b", -1.0)] {
            let name = format!("rod_{i}_{side}");
            let cross = b.link(link(
                &format!("{name}_cross_c"),
                (0.005, [2e-7; 3], [0.0; 3]),
                (ShapeKind::Sphere { radius: 0.004 }, at([0.0; 3])),
                colour::JOINT,
                false,
            ));
            b.joint(joint(
                &format!("{name}_carriage_swing"),
                JointKind::Revolute,
                (carriage, cross),
                pose([g.carriage_offset, sign * g.rod_spacing / 2.0, 0.0], rod_turn),
                Vector3::y(),
                (-1.2, 1.2),
            ));
            // The tube's mass sits where its visual is: centre of mass at mid-rod.
            let m_rod = 0.03;
            let tube = b.link(link(
                &name,
                (
                    m_rod,
                    [
                        m_rod * 0.006 * 0.006 / 2.0,
                        m_rod * rod * rod / 12.0,
                        m_rod * rod * rod / 12.0,
                    ],
                    [rod / 2.0, 0.0, 0.0],
                ),
                (
                    ShapeKind::Cylinder {
                        radius: 0.004,
                        length: rod - 0.012,
                    },
                    pose([rod / 2.0, 0.0, 0.0], quarter),
                ),
                colour::ROD,
                true,
            ));
            b.joint(joint(
                &format!("{name}_carriage_shear"),
                JointKind::Revolute,
                (cross, tube),
                at([0.0; 3]),
                Vector3::z(),
                (-0.6, 0.6),
            ));
            // The far end's joint point in the effector frame (world-aligned, at P):
            // R_E·u ± (W/2)·t with t the pair's tangent in the base plane.
            let end = Vector3::new(
                g.effector_radius * u[0] - sign * g.rod_spacing / 2.0 * u[1],
                g.effector_radius * u[1] + sign * g.rod_spacing / 2.0 * u[0],
                0.0,
            );
            rods.push((name, tube, end));
        }
    }
    let effector = b.link(link(
        "effector",
        (0.15, cylinder_inertia(0.15, 0.065, 0.012), [0.0; 3]),
        (
            ShapeKind::Cylinder {
                radius: 0.065,
                length: 0.012,
            },
            at([0.0; 3]),
        ),
        colour::EFFECTOR,
        true,
    ));
    // The effector hangs on the six rods only (loop closures); in the tree it is a child of
    // the base through a floating joint, at the home pose (virtual vertex P).
    b.joint(joint(
        "base_to_effector",
        JointKind::Floating,
        (base, effector),
        at([0.0, 0.0, w_home]),
        Vector3::x(),
        (0.0, 0.0),
    ));
    // Probe body: a TP20-class module (13.2 mm diameter), 8 mm under the effector's 6 mm half
    // thickness; the stylus shank (1 mm) from it down to the ball centre.
    let stylus_len = g.probe_length - PROBE_BODY_DROP;
    let body = b.link(link(
        "probe_body",
        (0.05, cylinder_inertia(0.05, 0.0066, 0.008), [0.0; 3]),
        (
            ShapeKind::Cylinder {
                radius: 0.0066,
                length: 0.008,
            },
            at([0.0, 0.0, -0.004]),
        ),
        colour::PROBE,
        true,
    ));
    b.joint(fixed(
        "effector_to_probe",
        (effector, body),
        at([0.0, 0.0, -0.006]),
    ));
    let stylus = b.link(link(
        "stylus",
        (0.002, cylinder_inertia(0.002, 0.0005, stylus_len), [0.0; 3]),
        (
            ShapeKind::Cylinder {
                radius: 0.0005,
                length: stylus_len,
            },
            at([0.0, 0.0, -stylus_len / 2.0]),
        ),
        colour::PROBE,
        true,
    ));
    b.joint(fixed("probe_to_stylus", (body, stylus), at([0.0, 0.0, -0.008])));
    let ball_radius = 0.001;
    let ball = b.link(link(
        "ball",
        (0.0003, [1e-10; 3], [0.0; 3]),
        (ShapeKind::Sphere { radius: ball_radius }, at([0.0; 3])),
        colour::RUBY,
        true,
    ));
    b.joint(fixed(
        "stylus_to_ball",
        (stylus, ball),
        at([0.0, 0.0, -stylus_len]),
    ));
    let tip = b.link(LinkDesc {
        name: "tip".into(),
        mass: 0.0,
        inertial_origin: Isometry3::identity(),
        inertia: Matrix3::zeros(),
        visuals: Vec::new(),
        collisions: Vec::new(),
    });
    b.joint(fixed("ball_to_tip", (ball, tip), Isometry3::identity()));
    // Every effector end is a ball joint (loop closure): with six two-pivot rods the effector
    // is statically determinate, and each joint's play is a ball in a socket.
    for (name, tube, end) in rods {
        b.closure(ClosureDesc {
            name: format!("{name}_effector"),
            parent: tube,
            child: effector,
            parent_anchor: Vector3::new(rod, 0.0, 0.0),
            child_anchor: end,
            clearance: Some(Clearance::default()),
            line: 0,
        });
    }
    // The touch-trigger probe (TP20 class, standard force): docs/probe.md.
    b.probe(ProbeSpec::tp20(ball, ball_radius));
    b.build()
}
