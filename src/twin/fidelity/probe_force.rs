//! Check (f): the probe force loading the machine — under a known force on the tip the six
//! rod-end loads the physics carries balance it with the effector's weight, and the tip moves
//! by what the play's statics say: each ball goes to the wall point whose normal is its new
//! load, and the effector follows the six effective rod lengths.
//!
//! The referee is written here from the equations, not from the twin's sliding model or its
//! statics (`mechanics::rod_end_forces`): the loads are the physics' own (the joints' impulses
//! plus the force fed forward), the effector's mass and centre of mass are the rigid body's,
//! the rod directions and joint points are read from the bodies, and the wall point along a
//! load is the quadric's (`M⁻¹F / √(Fᵀ M⁻¹ F)`). A tip force applied elsewhere than at the
//! tip, or with another magnitude, fails the balance; balls placed by a load that leaves the
//! tip force out, or by the wrong one, fail the deflection. With no play the twin must not
//! move at all under the force: the URDF declares no compliance.

use super::friction::quadric;
#[allow(clippy::wildcard_imports)]
use super::*;
use crate::numerics::glam::to_na;
use crate::twin::clearance::PlayRegion;

/// Check (f): the tip forces applied in turn at each pose (N): 1 N each way across the stylus
/// and along it (about 18 times the TP20's lateral trigger force: the 0.02 N·m on the probe's
/// lever turns the loads of a rod pair by enough to carry balls across much of their play).
pub const PROBE_FORCES: [[f64; 3]; 5] = [
    [1.0, 0.0, 0.0],
    [-1.0, 0.0, 0.0],
    [0.0, 1.0, 0.0],
    [0.0, -1.0, 0.0],
    [0.0, 0.0, 1.0],
];
/// Check (f): the effector's force balance may miss by this (N) (measured on the shipped
/// machine, 10 µm of play or none, 1 N on the tip: at most 6.3e-7 N; a tip force 1 % off
/// misses by 1e-2 N) …
pub const BALANCE_FORCE_BAND: f64 = 2e-6;
/// … and its moment balance about the tip by this (N·m) (measured at most 1.1e-8 N·m with
/// the loads taken at the socket centres, before they were taken at the balls).
pub const BALANCE_MOMENT_BAND: f64 = 2e-8;
/// Check (f): measured and predicted deflection may differ by this fraction of the
/// prediction … (the referee knows each load's direction only to the loads' resolution, ≤ 3.3
/// mN under 1 N by check (e)'s figures, which turns a load of 0.1-1 N by up to 0.03 rad and
/// its wall point by up to 0.15 µm; measured over the 25 cases of `pcmm twin check`: at most
/// 0.46 % of deflections of 20-65 µm) …
pub const DEFLECTION_RELATIVE: f64 = 8e-3;
/// … plus this (m) (measured at most 40 nm on deflections of 0.5-4 µm).
pub const DEFLECTION_ABSOLUTE: f64 = 30e-9;
/// Check (f): without play the tip may move by this (m) under the force (measured at most
/// 0.35 nm under 1 N: the solver's resolution; the URDF declares no compliance).
pub const RIGID_DEFLECTION_BAND: f64 = 2e-9;
/// Check (f): the deflection is judged only where every ball with play carries at least this
/// load (N) with and without the tip force: a frictionless ball drifts to its rest at
/// `|F|/c`, too slowly under a smaller load for the settle to see where it would stop.
pub const PROBE_FORCE_MIN_LOAD: f64 = 0.05;

/// One pose and tip force of check (f).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ProbeForceCase {
    /// The pose (m).
    pub at: [f64; 3],
    /// The force on the tip (N).
    pub tip_force: [f64; 3],
    /// Whether the machine has play (else it must not move).
    pub play: bool,
    /// The smallest load of a ball with play, with or without the tip force (N; `None`
    /// without play).
    pub min_load: Option<f64>,
    /// Whether the deflection is judged (see [`PROBE_FORCE_MIN_LOAD`]); the balance always is.
    pub judged: bool,
    /// |Σ rod-end loads + weight + tip force| (N).
    pub force_residual: f64,
    /// |Σ moments about the tip| (N·m).
    pub moment_residual: f64,
    /// Tip under the force minus without it (m).
    pub measured: [f64; 3],
    /// What the play's statics predict (m).
    pub predicted: [f64; 3],
    /// Allowed |measured − predicted| (m).
    pub band: f64,
    /// Both within their bands.
    pub passed: bool,
}

/// Result of check (f).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ProbeForceCheck {
    /// Every pose × tip force, with the play and on the machine without play.
    pub cases: Vec<ProbeForceCase>,
    /// Every case passed, and with play some judged deflection exceeded 100 times its band's
    /// absolute part (the forces did move the balls).
    pub passed: bool,
}

/// The wall point of the ellipsoid `region` whose outward normal is along `f` (m, the
/// region's axes): where a frictionless ball pressed with `f` rests.
fn wall_point(region: &PlayRegion, f: &Vector3<f64>) -> Option<Vector3<f64>> {
    if region.is_point() || f.norm() == 0.0 {
        return Some(Vector3::zeros());
    }
    let m_inv = quadric(region)?.try_inverse()?;
    let g = m_inv * f;
    Some(g / f.dot(&g).sqrt())
}

/// What the physics says at the current state: the six loads (world, N), each rod's
/// direction and effector joint point from the bodies, the effector's mass and centre of mass.
struct Loaded {
    loads: Vec<Vector3<f64>>,
    regions: Vec<Option<PlayRegion>>,
    dirs: Vec<Vector3<f64>>,
    points: Vec<Vector3<f64>>,
    tip: Vector3<f64>,
    mass: f64,
    com: Vector3<f64>,
}

fn read(twin: &Twin) -> Option<Loaded> {
    let vl = twin.virtual_link();
    let loads: Option<Vec<_>> = twin.rod_end_loads().into_iter().collect();
    // Each rod's load acts at its ball (the rod's end, where the joint holds it: the socket
    // centre plus the ball's place in the play), which also fixes the rod's direction.
    let mech = twin.mechanism();
    let ends: Option<Vec<(Vector3<f64>, Vector3<f64>)>> = vl
        .rods
        .iter()
        .map(|(rod, anchor)| {
            let socket = twin.point_of(vl.effector, anchor);
            // The closure whose effector-side point is this rod's socket centre.
            let c = mech.closures.iter().find(|c| {
                (c.child == vl.effector && (twin.point_of(c.child, &c.child_anchor) - socket).norm() < 1e-6)
                    || (c.parent == vl.effector
                        && (twin.point_of(c.parent, &c.parent_anchor) - socket).norm() < 1e-6)
            })?;
            let at = if c.child == vl.effector {
                twin.point_of(c.parent, &c.parent_anchor)
            } else {
                twin.point_of(c.child, &c.child_anchor)
            };
            let pivot = twin.point_of(*rod, &Vector3::zeros());
            Some(((at - pivot).normalize(), at))
        })
        .collect();
    let (dirs, points) = ends?.into_iter().unzip();
    let body = &twin.world.bodies[twin.built.body_of_link[vl.effector]];
    Some(Loaded {
        loads: loads?,
        regions: twin.clearance_regions_world(),
        dirs,
        points,
        tip: twin.tip(),
        mass: body.mass(),
        com: to_na(body.center_of_mass()),
    })
}

/// Residuals of the effector's equilibrium under `tip_force` (N) at the tip: force (N) and
/// moment about the tip (N·m).
fn balance(s: &Loaded, tip_force: &Vector3<f64>, gravity: f64) -> (f64, f64) {
    let weight = Vector3::new(0.0, 0.0, -gravity * s.mass);
    let force: Vector3<f64> = s.loads.iter().sum::<Vector3<f64>>() + weight + tip_force;
    let moment: Vector3<f64> = s
        .loads
        .iter()
        .zip(&s.points)
        .map(|(l, p)| (p - s.tip).cross(l))
        .sum::<Vector3<f64>>()
        + (s.com - s.tip).cross(&weight);
    (force.norm(), moment.norm())
}

/// The tip's shift (m) from state `a` to state `b` that the play's statics predict: each rod's
/// effective length changes by minus the shift of its ball's wall point along the rod, and the
/// effector's translation and small rotation at the tip satisfy the six lengths.
fn predicted_shift(a: &Loaded, b: &Loaded) -> Option<Vector3<f64>> {
    let mut j = Matrix6::zeros();
    let mut rhs = Vector6::zeros();
    for k in 0..b.dirs.len() {
        let n = b.dirs[k];
        let arm = (b.points[k] - b.tip).cross(&n);
        j.set_row(k, &Vector6::new(n.x, n.y, n.z, arm.x, arm.y, arm.z).transpose());
        if let Some(region) = &b.regions[k] {
            let x = wall_point(region, &b.loads[k])? - wall_point(region, &a.loads[k])?;
            rhs[k] = -n.dot(&x);
        }
    }
    let x = j.lu().solve(&rhs)?;
    Some(Vector3::new(x[0], x[1], x[2]))
}

/// Check (f) on `mech` with its clearances as given but frictionless (a frictionless ball's
/// rest is decided by its load alone), and on the same machine without play: at each pose,
/// each force of [`PROBE_FORCES`] on the tip.
pub fn probe_force_check(
    mech: &Mechanism,
    cfg: TwinConfig,
    poses: &[Vector3<f64>],
) -> Result<ProbeForceCheck, TwinError> {
    probe_force_check_judged_with(mech, cfg, poses, 1.0, 1.0)
}

/// [`probe_force_check`], the referee believing the tip force `scale` times what it is and the
/// play `play_scale` times what it is (to show that the check fails when the force on the
/// machine is not the one the probe exerts, or the play not the declared one).
pub(super) fn probe_force_check_judged_with(
    mech: &Mechanism,
    cfg: TwinConfig,
    poses: &[Vector3<f64>],
    scale: f64,
    play_scale: f64,
) -> Result<ProbeForceCheck, TwinError> {
    let mut with = mech.without_imperfections();
    for (name, c) in clearances(mech) {
        let c = ClearanceOverride {
            friction: Some(0.0),
            ..c.into()
        };
        apply(&mut with, &name, Override::Clearance(c))?;
    }
    let mut cases = Vec::new();
    let unreadable = || {
        TwinError::Kinematics(crate::kinematics::KinematicsError::Singular {
            what: "six-rod Jacobian of the effector (or a rod end without its joint)",
            value: 0.0,
            limit: 0.0,
        })
    };
    for (machine, play) in [(with, true), (mech.without_imperfections(), false)] {
        let mut twin = Twin::new(machine, cfg)?;
        for at in poses {
            twin.set_tip_force(Vector3::zeros());
            twin.move_to(at, &mut ())?;
            settle_balls(&mut twin)?;
            let free = read(&twin).ok_or_else(unreadable)?;
            for f in PROBE_FORCES {
                let f = Vector3::from(f);
                twin.set_tip_force(f);
                settle_balls(&mut twin)?;
                let s = read(&twin).ok_or_else(unreadable)?;
                let (force_residual, moment_residual) = balance(&s, &(f * scale), cfg.gravity);
                let measured = s.tip - free.tip;
                let predicted = predicted_shift(&free, &s).ok_or_else(unreadable)? * play_scale;
                let band = if play {
                    DEFLECTION_RELATIVE * predicted.norm() + DEFLECTION_ABSOLUTE
                } else {
                    RIGID_DEFLECTION_BAND
                };
                let min_load = [&free, &s]
                    .iter()
                    .flat_map(|st| st.loads.iter().zip(&st.regions))
                    .filter(|(_, r)| r.is_some_and(|r| !r.is_point()))
                    .map(|(l, _)| l.norm())
                    .reduce(f64::min);
                let judged = min_load.is_none_or(|l| l >= PROBE_FORCE_MIN_LOAD);
                cases.push(ProbeForceCase {
                    at: (*at).into(),
                    tip_force: f.into(),
                    play,
                    min_load,
                    judged,
                    force_residual,
                    moment_residual,
                    measured: measured.into(),
                    predicted: predicted.into(),
                    band,
                    passed: force_residual <= BALANCE_FORCE_BAND
                        && moment_residual <= BALANCE_MOMENT_BAND
                        && (!judged || (measured - predicted).norm() <= band),
                });
            }
            twin.set_tip_force(Vector3::zeros());
        }
    }
    let moved = cases
        .iter()
        .any(|c| c.play && c.judged && Vector3::from(c.measured).norm() > 100.0 * DEFLECTION_ABSOLUTE);
    Ok(ProbeForceCheck {
        passed: moved && cases.iter().all(|c| c.passed),
        cases,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shipped() -> Mechanism {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("urdf/pcmm.urdf");
        let m = crate::urdf::load_urdf(&path).unwrap();
        with_clearance(&m, 10e-6).unwrap()
    }

    fn poses() -> Vec<Vector3<f64>> {
        fidelity_poses(&VerificationVolume::default(), 2)
    }

    /// On the shipped machine with 10 µm of play the loads balance every tip force, the tip
    /// deflects by tens of micrometres as the play's statics say, and without play not at all.
    #[test]
    fn the_probe_force_loads_the_machine_as_its_statics_say() {
        let c = probe_force_check(&shipped(), TwinConfig::default(), &poses()).unwrap();
        let failed: Vec<_> = c.cases.iter().filter(|k| !k.passed).collect();
        assert!(failed.is_empty(), "{failed:#?}");
        assert!(c.passed);
        // 1 N across the stylus moves the tip by more than 10 µm somewhere (the balls cross a
        // good part of their play), along it by more than 1 µm.
        let most = |axis: usize| {
            c.cases
                .iter()
                .filter(|k| k.play && k.tip_force[axis] != 0.0)
                .map(|k| Vector3::from(k.measured).norm())
                .fold(0.0, f64::max)
        };
        assert!(most(0) > 10e-6 && most(2) > 1e-6, "{} {}", most(0), most(2));
        assert_eq!(c.cases.iter().filter(|k| !k.play).count(), 2 * PROBE_FORCES.len());
    }

    /// A force on the machine other than the one the referee knows fails the balance: 1 %
    /// more, or none at all.
    #[test]
    fn a_tip_force_other_than_the_probes_fails() {
        for scale in [1.01, 0.0] {
            let c =
                probe_force_check_judged_with(&shipped(), TwinConfig::default(), &poses()[..1], scale, 1.0)
                    .unwrap();
            assert!(!c.passed, "a referee with {scale} × the tip force passed");
        }
    }

    /// A play other than the one the referee knows fails the deflection: 5 % more or less.
    #[test]
    fn a_play_other_than_the_declared_one_fails() {
        for play in [1.05, 0.95] {
            let c =
                probe_force_check_judged_with(&shipped(), TwinConfig::default(), &poses()[..1], 1.0, play)
                    .unwrap();
            assert!(!c.passed, "a referee with {play} × the play passed");
            assert!(c.cases.iter().all(|k| k.force_residual <= BALANCE_FORCE_BAND));
        }
    }

    /// An ellipsoidal play (8 µm radial, 4 µm axial, as `scenarios/paper_table1_physics.toml`
    /// has): a ball pressed off the axis does not sit along its load, and the moment balance
    /// must take each load at the ball, not at the socket's centre.
    #[test]
    fn an_ellipsoidal_play_balances_at_the_balls() {
        let m = shipped_with_play(8e-6, 4e-6, None);
        let c = probe_force_check(&m, TwinConfig::default(), &poses()[..1]).unwrap();
        let failed: Vec<_> = c.cases.iter().filter(|k| !k.passed).collect();
        assert!(failed.is_empty(), "{failed:#?}");
    }

    /// The referee's wall point: on a sphere it is along the load; on a prolate ellipsoid
    /// pressed at 45° it lies nearer the axis than the load (the normal tilts away from it).
    #[test]
    fn the_wall_point_has_the_load_as_its_normal() {
        let sphere = PlayRegion::Ellipsoid {
            axis: Vector3::z(),
            a: 5e-6,
            r: 5e-6,
        };
        let f = Vector3::new(1.0, 2.0, -2.0);
        let x = wall_point(&sphere, &f).unwrap();
        assert!((x - f.normalize() * 5e-6).norm() < 1e-18);
        let long = PlayRegion::Ellipsoid {
            axis: Vector3::z(),
            a: 8e-6,
            r: 4e-6,
        };
        let f = Vector3::new(1.0, 0.0, 1.0);
        let x = wall_point(&long, &f).unwrap();
        // On the wall, with the normal 2Mx along f.
        let m = quadric(&long).unwrap();
        assert!((x.dot(&(m * x)) - 1.0).abs() < 1e-12);
        assert!((m * x).normalize().cross(&f.normalize()).norm() < 1e-12);
        assert!(x.z > x.x);
    }
}
