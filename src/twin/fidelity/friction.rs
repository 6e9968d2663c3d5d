//! Check (e): socket friction — under a sequence of tip loads each rod end's ball keeps still
//! while its load stays inside the friction cone at its place, and when the load leaves the
//! cone it slides, or crosses the play, to where Coulomb's law lets it rest.
//!
//! The referee is written here from the equations, not from the twin's sliding model: the
//! wall's normal is the gradient of the ellipsoid's quadratic form, a crossing lands where the
//! ray along the load meets the quadric, and the loads are the physics' own (the joints'
//! impulses plus the force fed forward), not the statics that drive the sliding model. A load
//! whose direction the twin got wrong, a friction other than the declared one, or a ball that
//! does not follow its rod fails it.

#[allow(clippy::wildcard_imports)]
use super::*;
use crate::twin::clearance::PlayRegion;
use crate::twin::play::BallInSocket;

/// Check (e): a rod end is only judged where its load is at least this (N): below, the film
/// drives the ball too slowly for the settle to see where it would rest.
pub const FRICTION_MIN_LOAD: f64 = 0.02;
/// Check (e): a load within this angle (rad) of the cone's edge at the ball's old place is not
/// classified as inside or outside it (the settle moves the rods by micrometres, which turns
/// the load by far less).
pub const FRICTION_CONE_MARGIN: f64 = 0.5 * std::f64::consts::PI / 180.0;
/// Check (e): at rest the angle between the load and the wall's normal may exceed `atan μ` by
/// this (rad) plus the angle the load's resolution subtends ([`FRICTION_LOAD_RELATIVE`]);
/// after a slide it must be within that of `atan μ`.
pub const FRICTION_ANGLE_BAND: f64 = 0.05 * std::f64::consts::PI / 180.0;
/// Check (e): the loads the referee reads from the joints' impulses (plus the force fed
/// forward) resolve the load that drives the ball (the statics of the pose and tip force) to
/// this fraction of the tip force … (measured on the shipped machine with 10 µm of play: up to
/// 4.2 mN under the 2 N tip loads, 0.56 mN under none after a load cycle; the solver's joint
/// impulses are the statics to that) …
pub const FRICTION_LOAD_RELATIVE: f64 = 2.5e-3;
/// … plus this (N).
pub const FRICTION_LOAD_ABSOLUTE: f64 = 8e-4;
/// Check (e): a ball held by friction may move by this (m), and a ball on its wall may be off
/// it by this (the solver's resolution: measured 0.012 nm and 0.02 nm; a slip moves it by
/// hundreds of nm).
pub const FRICTION_STICK_BAND: f64 = 1e-10;
/// Check (e): a ball that crossed the play and stuck where it landed rests this close (m) to
/// where the ray along its load meets the wall (measured: within 5 nm on the shipped machine's
/// 10 µm spheres, 5.17 nm after a 3.8 µm crossing on the 8/4 µm ellipsoids of
/// `scenarios/paper_table1_physics.toml`, where 5 nm failed `pcmm twin check --scenario` of a
/// shipped scenario; the load's resolution alone, 2 mN on 0.19 N, turns the ray by 0.01 rad).
pub const FRICTION_LANDING_BAND: f64 = 10e-9;
/// Check (e): the lateral tip forces applied in turn at each pose (N): on, reversed, turned a
/// quarter, off; large enough to reverse some rods' loads.
const TIP_LOADS: [[f64; 3]; 5] = [
    [2.0, 0.0, 0.0],
    [-2.0, 0.0, 0.0],
    [0.0, 2.0, 0.0],
    [0.0, -0.5, 0.0],
    [0.0, 0.0, 0.0],
];

/// What Coulomb's law says of a ball after a load change, from its old place.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FrictionCase {
    /// The load at the old place lies inside the cone: the ball does not move.
    Stick,
    /// It presses the wall outside the cone: the ball slides to where the load is on the
    /// cone's edge.
    Slide,
    /// It pulls away from the wall: the ball crosses the play along it and sticks where it
    /// lands (the load inside the cone there).
    CrossAndStick,
    /// As [`FrictionCase::CrossAndStick`], but it lands outside the cone and slides on.
    CrossAndSlide,
    /// Not classified: the load is within [`FRICTION_CONE_MARGIN`] of the cone's edge or of the
    /// wall's tangent plane, or the old place is unknown (the first load at a pose) or was
    /// unloaded. Only the rest condition is judged.
    Rest,
}

/// One rod end after one load change.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FrictionJudgement {
    /// The pose (m).
    pub at: [f64; 3],
    /// The force on the tip (N).
    pub tip_force: [f64; 3],
    /// The rod.
    pub rod: usize,
    /// Its load at rest (N).
    pub load: f64,
    /// The cone's half angle, `atan μ` (deg).
    pub cone_deg: f64,
    /// Angle of the load from the wall's normal at the old place (deg; `None` at a pose's
    /// first load).
    pub angle_before_deg: Option<f64>,
    /// The same at the new place (deg).
    pub angle_deg: f64,
    /// How far the ball moved (m).
    pub moved: f64,
    /// What Coulomb's law expects.
    pub case: FrictionCase,
    /// The judged deviation, in the unit of `band` (deg for angles, m for places).
    pub error: f64,
    /// Its bound.
    pub band: f64,
    /// The ball rests on its wall with its load inside the cone (within the band) and the
    /// case's own condition holds.
    pub passed: bool,
}

/// Result of check (e).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FrictionCheck {
    /// Clearance and friction per site as applied: (name, radial m, axial m, μ).
    pub sites: Vec<(String, f64, f64, f64)>,
    /// Every judged rod end after every load change.
    pub judgements: Vec<FrictionJudgement>,
    /// Rod ends not judged (load under [`FRICTION_MIN_LOAD`]).
    pub unjudged: usize,
    /// Every judgement passed, and the sequence made at least one ball stick and one move.
    pub passed: bool,
}

/// The ellipsoid's matrix `M` (its wall `xᵀ M x = 1`), semi-axes floored as the twin floors a
/// flat region (1e-3 of the other).
pub(super) fn quadric(region: &PlayRegion) -> Option<nalgebra::Matrix3<f64>> {
    let PlayRegion::Ellipsoid { axis, a, r } = *region else {
        return None;
    };
    let floor = 1e-3 * a.max(r);
    let (a, r) = (a.max(floor), r.max(floor));
    let ee = axis * axis.transpose();
    Some(ee / (a * a) + (nalgebra::Matrix3::identity() - ee) / (r * r))
}

/// Outward unit normal of the quadric through `x`: `∇(xᵀMx) = 2Mx`.
fn normal(m: &nalgebra::Matrix3<f64>, x: &Vector3<f64>) -> Vector3<f64> {
    (m * x).normalize()
}

/// Angle (rad) between `u` and `v`.
fn angle(u: &Vector3<f64>, v: &Vector3<f64>) -> f64 {
    u.normalize().dot(&v.normalize()).clamp(-1.0, 1.0).acos()
}

/// Where the ray from `x` along `d` leaves the quadric: the positive root of
/// `(x + s d)ᵀ M (x + s d) = 1`.
fn landing(m: &nalgebra::Matrix3<f64>, x: &Vector3<f64>, d: &Vector3<f64>) -> Vector3<f64> {
    let d = d.normalize();
    let (qa, qb, qc) = (d.dot(&(m * d)), 2.0 * x.dot(&(m * d)), x.dot(&(m * x)) - 1.0);
    let s = (-qb + (qb * qb - 4.0 * qa * qc).max(0.0).sqrt()) / (2.0 * qa);
    x + d * s.max(0.0)
}

/// What [`judge`] found (angles in rad, `error` and `band` in deg or m as the case has it).
pub(super) struct Verdict {
    pub(super) case: FrictionCase,
    pub(super) angle_before: Option<f64>,
    pub(super) angle: f64,
    pub(super) moved: f64,
    pub(super) error: f64,
    pub(super) band: f64,
    pub(super) passed: bool,
}

/// Judge one rod end that went from `before` (at rest under the previous load; `None` at a
/// pose's first load) to `after` (at rest under the new one), against the cone `atan mu`.
/// `resolution` (N) is how well the load is known: its angle widens the bands.
fn judge(before: Option<&BallInSocket>, after: &BallInSocket, mu: f64, resolution: f64) -> Option<Verdict> {
    judge_within(before, after, mu, resolution, FRICTION_ANGLE_BAND)
}

/// [`judge`] with `angle_floor` (rad) in place of [`FRICTION_ANGLE_BAND`] (check (g) knows its
/// loads at rest better than (e) knows the impulses).
pub(super) fn judge_within(
    before: Option<&BallInSocket>,
    after: &BallInSocket,
    mu: f64,
    resolution: f64,
    angle_floor: f64,
) -> Option<Verdict> {
    // A site without play has no wall to judge.
    if after.region.is_point() {
        return None;
    }
    let m = quadric(&after.region)?;
    let cone = mu.atan();
    let f = after.load;
    let angle_band = angle_floor + (resolution / f.norm()).atan();
    let theta = angle(&f, &normal(&m, &after.place));
    // On the wall to the solver's resolution: the level's square root is the distance from
    // the centre relative to the wall's along the same ray.
    let PlayRegion::Ellipsoid { a, r, .. } = after.region else {
        return None;
    };
    let on_wall = (after.place.dot(&(m * after.place)).sqrt() - 1.0).abs() * a.min(r) <= FRICTION_STICK_BAND;
    let at_rest = on_wall && theta <= cone + angle_band;
    let old = before.filter(|b| b.load.norm() >= FRICTION_MIN_LOAD);
    let (case, theta0) = match old {
        None => (FrictionCase::Rest, None),
        Some(b) => {
            let t0 = angle(&f, &normal(&m, &b.place));
            let right = std::f64::consts::FRAC_PI_2;
            let case = if t0 < cone - FRICTION_CONE_MARGIN {
                FrictionCase::Stick
            } else if t0 > cone + FRICTION_CONE_MARGIN && t0 < right - FRICTION_CONE_MARGIN {
                FrictionCase::Slide
            } else if t0 > right + FRICTION_CONE_MARGIN {
                let land = landing(&m, &b.place, &f);
                let tl = angle(&f, &normal(&m, &land));
                if tl < cone - FRICTION_CONE_MARGIN {
                    FrictionCase::CrossAndStick
                } else if tl > cone + FRICTION_CONE_MARGIN {
                    FrictionCase::CrossAndSlide
                } else {
                    FrictionCase::Rest
                }
            } else {
                FrictionCase::Rest
            };
            (case, Some(t0))
        }
    };
    let moved = old.map_or(0.0, |b| (after.place - b.place).norm());
    let (error, band, ok) = match case {
        FrictionCase::Stick => (moved, FRICTION_STICK_BAND, moved <= FRICTION_STICK_BAND),
        FrictionCase::Slide | FrictionCase::CrossAndSlide => {
            let e = (theta - cone).abs();
            (e.to_degrees(), angle_band.to_degrees(), e <= angle_band)
        }
        FrictionCase::CrossAndStick => {
            let b = old.map_or(after.place, |b| b.place);
            let e = (after.place - landing(&m, &b, &f)).norm();
            (e, FRICTION_LANDING_BAND, e <= FRICTION_LANDING_BAND)
        }
        FrictionCase::Rest => {
            let e = (theta - cone).max(0.0);
            (e.to_degrees(), angle_band.to_degrees(), true)
        }
    };
    Some(Verdict {
        case,
        angle_before: theta0,
        angle: theta,
        moved,
        error,
        band,
        passed: ok && at_rest,
    })
}

/// Check (e) on `mech` with its clearances and socket friction as given (backlash and homing
/// errors set to zero): at each pose the tip loads of [`TIP_LOADS`] in turn, each ball judged
/// against Coulomb's law with its site's own μ.
pub fn friction_check(
    mech: &Mechanism,
    cfg: TwinConfig,
    poses: &[Vector3<f64>],
) -> Result<FrictionCheck, TwinError> {
    friction_check_judged_with(mech, cfg, poses, None)
}

/// [`friction_check`], judged with `referee_mu` instead of each ball's own μ when given (to
/// show that the check fails when the physics' friction is not the declared one).
pub(super) fn friction_check_judged_with(
    mech: &Mechanism,
    cfg: TwinConfig,
    poses: &[Vector3<f64>],
    referee_mu: Option<f64>,
) -> Result<FrictionCheck, TwinError> {
    let mut m = mech.without_imperfections();
    let mut sites = Vec::new();
    for (name, c) in clearances(mech) {
        apply(&mut m, &name, Override::Clearance(c.into()))?;
        sites.push((name, c.radial, c.axial, c.friction));
    }
    let mut twin = Twin::new(m, cfg)?;
    let mut judgements = Vec::new();
    let mut unjudged = 0;
    for at in poses {
        twin.set_tip_force(Vector3::zeros());
        twin.move_to(at, &mut ())?;
        let mut before = settle_balls(&mut twin)?;
        let mut first = true;
        for f in TIP_LOADS {
            twin.set_tip_force(Vector3::from(f));
            let after = settle_balls(&mut twin)?;
            for (rod, (b, a)) in before.iter().zip(&after).enumerate() {
                let Some(a) = a else { continue };
                if a.load.norm() < FRICTION_MIN_LOAD {
                    unjudged += 1;
                    continue;
                }
                let mu = referee_mu.unwrap_or(a.friction);
                let old = if first { None } else { b.as_ref() };
                let resolution = FRICTION_LOAD_RELATIVE * Vector3::from(f).norm() + FRICTION_LOAD_ABSOLUTE;
                if let Some(v) = judge(old, a, mu, resolution) {
                    judgements.push(FrictionJudgement {
                        at: (*at).into(),
                        tip_force: f,
                        rod,
                        load: a.load.norm(),
                        cone_deg: mu.atan().to_degrees(),
                        angle_before_deg: v.angle_before.map(f64::to_degrees),
                        angle_deg: v.angle.to_degrees(),
                        moved: v.moved,
                        case: v.case,
                        error: v.error,
                        band: v.band,
                        passed: v.passed,
                    });
                }
            }
            before = after;
            first = false;
        }
    }
    twin.set_tip_force(Vector3::zeros());
    let stuck = judgements.iter().any(|j| j.case == FrictionCase::Stick);
    let moved = judgements.iter().any(|j| {
        matches!(
            j.case,
            FrictionCase::Slide | FrictionCase::CrossAndSlide | FrictionCase::CrossAndStick
        )
    });
    let any_play = sites.iter().any(|(_, r, a, _)| *r > 0.0 || *a > 0.0);
    let all_frictionless = sites.iter().all(|s| s.3 == 0.0) && referee_mu.is_none_or(|mu| mu == 0.0);
    Ok(FrictionCheck {
        passed: any_play && (stuck || all_frictionless) && moved && judgements.iter().all(|j| j.passed),
        sites,
        judgements,
        unjudged,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shipped(friction: f64) -> Mechanism {
        shipped_with_play(10e-6, 10e-6, Some(friction))
    }

    fn poses() -> Vec<Vector3<f64>> {
        fidelity_poses(&VerificationVolume::default(), 2)
    }

    /// A sphere of radius 5 µm, the load at 30° from the normal through the ball's old place:
    /// with μ = 0.7 (cone 35°) it must not move, with μ = 0.5 (26.6°) it slides to the cone's
    /// edge; a load pulling straight off the wall crosses to the antipode and sticks there.
    #[test]
    fn the_referee_knows_coulombs_cases_on_a_sphere() {
        let region = PlayRegion::Ellipsoid {
            axis: Vector3::x(),
            a: 5e-6,
            r: 5e-6,
        };
        let place = Vector3::new(0.0, 0.0, 5e-6);
        let load = Vector3::new(30f64.to_radians().sin(), 0.0, 30f64.to_radians().cos());
        let ball = |place: Vector3<f64>, load: Vector3<f64>| BallInSocket {
            region,
            friction: 0.0,
            place,
            load,
        };
        let old = ball(place, Vector3::z());
        let v = judge(Some(&old), &ball(place, load), 0.7, 0.0).unwrap();
        assert_eq!(v.case, FrictionCase::Stick);
        assert!(v.passed);
        // The same ball having moved 2 nm is a failed stick.
        let v = judge(
            Some(&old),
            &ball(place + Vector3::new(2e-9, 0.0, 0.0), load),
            0.7,
            0.0,
        )
        .unwrap();
        assert!(!v.passed, "a stuck ball that moved 2 nm passed");
        let v = judge(Some(&old), &ball(place, load), 0.5, 0.0).unwrap();
        assert_eq!(v.case, FrictionCase::Slide);
        assert!(!v.passed, "a ball left outside the cone passed");
        // At the cone's edge: the place at 0.5.atan() from the load, in the x-z plane.
        let edge = 30f64.to_radians() - 0.5f64.atan();
        let rest = Vector3::new(edge.sin(), 0.0, edge.cos()) * 5e-6;
        let v = judge(Some(&old), &ball(rest, load), 0.5, 0.0).unwrap();
        assert!(v.passed, "a ball at the cone's edge failed: {} deg", v.error);
        let v = judge(Some(&old), &ball(-place, -Vector3::z()), 0.5, 0.0).unwrap();
        assert_eq!(v.case, FrictionCase::CrossAndStick);
        assert!(v.passed);
        let v = judge(
            Some(&old),
            &ball(-place + Vector3::new(2e-8, 0.0, 0.0), -Vector3::z()),
            0.5,
            0.0,
        )
        .unwrap();
        assert!(!v.passed, "a crossing that landed 20 nm off the ray passed");
    }

    /// On the shipped machine with its default friction every ball obeys Coulomb's law, and the
    /// loads made some stick and some move.
    #[test]
    fn the_shipped_machines_balls_obey_coulombs_law() {
        let mu = crate::mechanism::DEFAULT_SOCKET_FRICTION;
        let c = friction_check(&shipped(mu), TwinConfig::default(), &poses()).unwrap();
        let failed: Vec<_> = c.judgements.iter().filter(|j| !j.passed).collect();
        assert!(failed.is_empty(), "{failed:#?}");
        assert!(c.passed, "no stick or no move: {:#?}", c.judgements);
    }

    /// The ellipsoidal play of `scenarios/paper_table1_physics.toml` (8 µm radial, 4 µm axial)
    /// at the pose where a ball crosses 3.8 µm and lands 5.2 nm from the ray: within the band.
    #[test]
    fn the_table1_scenarios_ellipsoids_obey_coulombs_law() {
        let m = shipped_with_play(8e-6, 4e-6, Some(crate::mechanism::DEFAULT_SOCKET_FRICTION));
        let at: Vec<_> = fidelity_poses(&VerificationVolume::default(), 5)
            .into_iter()
            .filter(|p| p.x > 0.04 && p.y.abs() < 1e-3 && (p.z - 0.15).abs() < 1e-3)
            .collect();
        assert_eq!(at.len(), 1, "{at:?}");
        let c = friction_check(&m, TwinConfig::default(), &at).unwrap();
        let crossed: Vec<_> = c
            .judgements
            .iter()
            .filter(|j| j.case == FrictionCase::CrossAndStick)
            .collect();
        assert!(!crossed.is_empty());
        let failed: Vec<_> = c.judgements.iter().filter(|j| !j.passed).collect();
        assert!(failed.is_empty(), "{failed:#?}");
    }

    /// Physics whose friction is not the declared one fails: frictionless balls slide where
    /// μ = 0.1 must hold them; balls with μ = 0.2 rest outside μ = 0.1's cone.
    #[test]
    fn a_friction_other_than_the_declared_one_fails() {
        for physics in [0.0, 0.2] {
            let c = friction_check_judged_with(&shipped(physics), TwinConfig::default(), &poses(), Some(0.1))
                .unwrap();
            assert!(!c.passed, "physics μ = {physics} passed a referee of μ = 0.1");
        }
    }
}
