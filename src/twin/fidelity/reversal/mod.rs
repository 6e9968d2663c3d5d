//! Check (g): load reversal in motion — along a move whose accelerations turn some rod ends'
//! loads by more than their friction cones, each ball sticks while its load stays inside the
//! cone at its place, slides along its wall or crosses its play when the load leaves the cone,
//! and after the move it rests where Coulomb's law lets it.
//!
//! The referee writes the loads from the equations of motion, not from the joints' impulses
//! (in motion they do not show the inertial load, see docs/twin.md "Known limits") and not
//! from the twin's statics or sliding model: each rod is a rigid body whose Newton–Euler
//! equations, with its measured motion, give the part of its effector-end force across the
//! rod; the effector's Newton–Euler equations, with its measured motion, give the six axial
//! parts. The masses, centres of mass and inertias are the rigid bodies' own; the
//! accelerations are the bodies' velocity changes over each step.

use nalgebra::{Matrix3, UnitQuaternion};

use super::friction::{judge_within, quadric};
#[allow(clippy::wildcard_imports)]
use super::*;
use crate::numerics::glam::to_na;
use crate::twin::clearance::PlayRegion;
use crate::twin::play::BallInSocket;

/// One rigid body's state after a step: centre of mass (m), its velocity (m/s), angular
/// velocity (rad/s), angular momentum about the centre of mass (kg·m²/s), mass (kg).
#[derive(Debug, Clone, Copy)]
struct BodyState {
    com: Vector3<f64>,
    v: Vector3<f64>,
    h: Vector3<f64>,
    mass: f64,
}

fn body_state(twin: &Twin, link: usize) -> BodyState {
    let b = &twin.world.bodies[twin.built.body_of_link[link]];
    let rot = crate::numerics::glam::to_iso(b.position()).rotation;
    let il = b.mass_properties().local_mprops.reconstruct_inertia_matrix();
    let il = Matrix3::from_fn(|i, j| il.col(j)[i]);
    let r = rot.to_rotation_matrix().into_inner();
    let iw = r * il * r.transpose();
    BodyState {
        com: to_na(b.center_of_mass()),
        v: to_na(b.linvel()),
        h: iw * to_na(b.angvel()),
        mass: b.mass(),
    }
}

/// A ball as the referee reads it: in its socket (region frame; its place where the bodies
/// have it), the region frame's rotation into world axes, and the place where the clearance
/// model holds the joint's anchor (region frame, m).
type Ball = (BallInSocket, UnitQuaternion<f64>, Vector3<f64>);

/// What the referee reads after each step: the bodies and the balls.
#[derive(Debug, Clone)]
pub(super) struct Sample {
    t: f64,
    effector: BodyState,
    tip: Vector3<f64>,
    tip_force: Vector3<f64>,
    #[cfg(test)]
    cmd_accel: Vector3<f64>,
    /// Per rod: its body, its carriage-end pivot and its effector-end joint point (world, m).
    rods: Vec<(BodyState, Vector3<f64>, Vector3<f64>)>,
    /// Per rod: the ball in its socket (region frame; its place where the bodies have it), the
    /// region frame's rotation, and the place where the clearance model holds the joint's
    /// anchor (region frame).
    balls: Vec<Option<Ball>>,
}

/// Records a [`Sample`] after every step.
#[derive(Default)]
pub(super) struct Recorder {
    pub samples: Vec<Sample>,
}

/// The rod body of the closure at the effector's socket `anchor` (effector frame) and its
/// joint point on that body: (link, point in the link's frame).
fn rod_end(twin: &Twin, anchor: &Vector3<f64>) -> Option<(usize, Vector3<f64>)> {
    let vl = twin.virtual_link();
    let socket = twin.point_of(vl.effector, anchor);
    twin.mechanism().closures.iter().find_map(|c| {
        if c.child == vl.effector && (twin.point_of(c.child, &c.child_anchor) - socket).norm() < 1e-6 {
            Some((c.parent, c.parent_anchor))
        } else if c.parent == vl.effector
            && (twin.point_of(c.parent, &c.parent_anchor) - socket).norm() < 1e-6
        {
            Some((c.child, c.child_anchor))
        } else {
            None
        }
    })
}

pub(super) fn sample(twin: &Twin) -> Sample {
    let vl = twin.virtual_link();
    let balls = twin.rod_end_balls();
    let rods = vl
        .rods
        .iter()
        .filter_map(|(pivot, anchor)| {
            let (body, end) = rod_end(twin, anchor)?;
            Some((
                body_state(twin, body),
                twin.point_of(*pivot, &Vector3::zeros()),
                twin.point_of(body, &end),
            ))
        })
        .collect();
    let balls = balls
        .into_iter()
        .enumerate()
        .map(|(k, b)| {
            let b = b?;
            let c = &twin.built.clearance[twin.clearance_of_rod(k)?];
            Some((b, c.region_rotation(&twin.world.bodies), c.place_in_region))
        })
        .collect();
    Sample {
        t: twin.time(),
        effector: body_state(twin, vl.effector),
        tip: twin.tip(),
        tip_force: twin.tip_force,
        #[cfg(test)]
        cmd_accel: twin.commanded_accel(twin.time(), 1e-3),
        rods,
        balls,
    }
}

impl TwinObserver for Recorder {
    fn observe_step(&mut self, twin: &Twin) {
        self.samples.push(sample(twin));
    }
}

/// The referee's loads (N, world: the force each rod exerts on the effector at its joint
/// point) over the step from `a` to `b`, from the equations of motion with the bodies'
/// velocity changes over it; positions at `a`. `None` where the six-rod matrix is singular.
pub(super) fn loads_in_motion(a: &Sample, b: &Sample, gravity: f64) -> Option<(Vec<Vector3<f64>>, f64)> {
    let dt = b.t - a.t;
    let g = Vector3::new(0.0, 0.0, -gravity);
    let mut lateral = Vec::with_capacity(a.rods.len());
    let mut dirs = Vec::with_capacity(a.rods.len());
    let mut spin = 0.0f64;
    for ((ra, pivot, end), (rb, _, _)) in a.rods.iter().zip(&b.rods) {
        // The rod: (B − A) × L = (A − c) × m (a_c − g) − dH/dt, with L its force on the
        // effector (the effector's on it is −L), so the force's part across the rod.
        let acc = (rb.v - ra.v) / dt;
        let dh = (rb.h - ra.h) / dt;
        let u = end - pivot;
        let r = (pivot - ra.com).cross(&(ra.mass * (acc - g))) - dh;
        spin = spin.max(r.dot(&u.normalize()).abs());
        lateral.push(r.cross(&u) / u.norm_squared());
        dirs.push(u.normalize());
    }
    // The effector: Σ L + m g + F_tip = m a; Σ (p − c) × L + (tip − c) × F_tip = dH/dt.
    let e = &a.effector;
    let acc = (b.effector.v - e.v) / dt;
    let dh = (b.effector.h - e.h) / dt;
    let mut force = e.mass * (acc - g) - a.tip_force;
    let mut moment = dh - (a.tip - e.com).cross(&a.tip_force);
    let mut j = Matrix6::zeros();
    for (k, ((_, _, end), (n, l))) in a.rods.iter().zip(dirs.iter().zip(&lateral)).enumerate() {
        let arm = end - e.com;
        let m = arm.cross(n);
        j.set_column(k, &Vector6::new(n.x, n.y, n.z, m.x, m.y, m.z));
        force -= l;
        moment -= arm.cross(l);
    }
    let t = j.lu().solve(&Vector6::new(
        force.x, force.y, force.z, moment.x, moment.y, moment.z,
    ))?;
    Some((
        dirs.iter()
            .zip(&lateral)
            .enumerate()
            .map(|(k, (n, l))| n * t[k] + l)
            .collect(),
        spin,
    ))
}

/// Check (g): a rod end is judged only where the referee's load is at least this (N), as (e).
pub const REVERSAL_MIN_LOAD: f64 = FRICTION_MIN_LOAD;
/// Check (g): the referee knows each load to this (N) … (measured on the shipped machine,
/// 10 µm of play, μ = 0.1, the moves of [`REVERSAL_MOVES`]: the load from the equations of
/// motion and the load the twin drives the ball with differ by up to 0.020 N while the
/// machine accelerates steadily — the twin lumps half of each rod at the effector, moving
/// with it, and leaves out the carriage end's acceleration and the rods' turning — and by
/// 4e-4 N at constant speed) …
pub const REVERSAL_LOAD_ABSOLUTE: f64 = 0.03;
/// … plus this fraction of the moving mass times the change of the measured acceleration
/// between the step and its neighbours up to [`REVERSAL_JERK_WINDOW`] steps away (kg·m/s² per
/// kg·m/s²): where the acceleration jumps the twin sets the load at the start of the step
/// from the commanded acceleration, the referee knows the step's mean, and the servos ring
/// for a few steps after.
pub const REVERSAL_JERK_SHARE: f64 = 1.0;
/// See [`REVERSAL_JERK_SHARE`] (steps): with ±1 step, on the 8/4 µm ellipsoids of
/// `scenarios/paper_table1_physics.toml` two balls off their walls 3 steps after a move's
/// start (the servos ringing) moved 22.5° off the referee's 0.127 N, where ±1 step allowed
/// 20.5°; with ±2 the band there is 32°.
pub const REVERSAL_JERK_WINDOW: usize = 2;
/// Check (g): a load within this angle (rad) of the cone's edge or of the wall's tangent
/// plane, plus the angle the load's resolution subtends, is not classified.
pub const REVERSAL_CONE_MARGIN: f64 = FRICTION_CONE_MARGIN;
/// Check (g): a stuck ball may move by this (m) over a step (the clearance model's record:
/// it holds a stuck ball exactly).
pub const REVERSAL_STICK_BAND: f64 = 1e-12;
/// Check (g): a sliding or crossing ball moves within this angle (rad) of the direction the
/// referee's load drives it, plus the angle the load's resolution subtends there.
pub const REVERSAL_DIRECTION_BAND: f64 = 2.0 * std::f64::consts::PI / 180.0;
/// Check (g): at rest after a move the angle between the referee's load and the wall's normal
/// may exceed `atan μ` by this (rad), and after a slide must be within it of `atan μ`: (e)'s
/// band ([`FRICTION_ANGLE_BAND`]); at rest the equations of motion are the statics (measured:
/// slides ended within 0.0023° of the edge by the referee's loads with 10 µm of play in all
/// six rod ends, within 0.0186° with 6 µm in one rod end and the others rigid).
pub const REVERSAL_REST_ANGLE_BAND: f64 = FRICTION_ANGLE_BAND;
/// Check (g): transit steps recorded and judged after each motion's end (the ringing).
pub const REVERSAL_TAIL_STEPS: usize = 10;
/// Check (g): the moves, tip from → to (m): along y and back, then along x and back, at the
/// drives' limits (≈ 0.95 m/s² along the line).
pub const REVERSAL_MOVES: [([f64; 3], [f64; 3]); 4] = [
    ([0.0, -0.04, 0.18], [0.0, 0.04, 0.18]),
    ([0.0, 0.04, 0.18], [0.0, -0.04, 0.18]),
    ([-0.04, 0.0, 0.18], [0.04, 0.0, 0.18]),
    ([0.04, 0.0, 0.18], [-0.04, 0.0, 0.18]),
];

/// What Coulomb's law says of a ball over one step in motion.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MotionCase {
    /// On the wall with the load inside the cone: it must not move.
    Stick,
    /// On the wall, pressed, the load outside the cone: it must slide along the wall the way
    /// the load's tangential part drives it, and not past the cone's edge.
    Slide,
    /// Off the wall, or the load pulling away from it: it must move along the load.
    Cross,
    /// Within the margins, or the load under [`REVERSAL_MIN_LOAD`]: not judged.
    Unclassified,
}

/// One rod end over one step of a move.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MotionJudgement {
    /// Which move ([`REVERSAL_MOVES`]).
    pub motion: usize,
    /// Time at the step's start (s, from the move's start).
    pub t: f64,
    /// The rod.
    pub rod: usize,
    /// The referee's load (N).
    pub load: f64,
    /// How well it is known (N).
    pub resolution: f64,
    /// Angle of the load from the wall's normal at the ball's place (deg).
    pub angle_deg: f64,
    /// How far the ball moved over the step (m).
    pub moved: f64,
    /// What Coulomb's law expects.
    pub case: MotionCase,
    /// The judged deviation, in the unit of `band` (m for a stick, deg for a direction).
    pub error: f64,
    /// Its bound.
    pub band: f64,
    /// Within it.
    pub passed: bool,
}

/// One case's judgements over every move: how many, and the worst.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MotionCaseSummary {
    /// The case.
    pub case: MotionCase,
    /// Judgements of it.
    pub count: usize,
    /// The judgement with the largest error relative to its band (`None` if there is none).
    pub worst: Option<MotionJudgement>,
}

/// One move of check (g).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReversalMove {
    /// Tip from (m).
    pub from: [f64; 3],
    /// Tip to (m).
    pub to: [f64; 3],
    /// Steps in motion judged.
    pub steps: usize,
    /// Largest measured acceleration of the effector (m/s²).
    pub max_accel: f64,
    /// Per rod, the largest angle (deg) between its referee loads over the move: more than
    /// the cone's full angle means the load left any cone it started in.
    pub load_turn_deg: Vec<f64>,
    /// Per rod, how far its ball travelled over the move (m, summed over the steps).
    pub travel: Vec<f64>,
    /// Every loaded ball at rest after the move, judged as (e) judges at rest, on the
    /// referee's statics, against its place at the end of the motion.
    pub rest: Vec<FrictionJudgement>,
}

/// Result of check (g).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReversalCheck {
    /// Clearance and friction per site as applied: (name, radial m, axial m, μ).
    pub sites: Vec<(String, f64, f64, f64)>,
    /// The moves.
    pub moves: Vec<ReversalMove>,
    /// The judgements in motion per case.
    pub cases: Vec<MotionCaseSummary>,
    /// The failed judgements in motion (at most 20).
    pub failures: Vec<MotionJudgement>,
    /// How many judgements in motion failed.
    pub failed: usize,
    /// Largest distance between where the bodies put a ball and where the clearance model
    /// holds its joint (m, over every step in motion): the solver's joint error, not judged.
    pub joint_error: f64,
    /// Every judgement passed, some load turned by more than its cone's full angle, and the
    /// moves made some ball stick and some slide or cross.
    pub passed: bool,
}

fn angle(u: &Vector3<f64>, v: &Vector3<f64>) -> f64 {
    u.normalize().dot(&v.normalize()).clamp(-1.0, 1.0).acos()
}

/// Judge one ball over one step: from `x0` to `x1` (region frame, m) under `f` (N, region
/// frame) known to `resolution` (N), against the cone `atan mu`.
fn judge_step(
    region: &PlayRegion,
    mu: f64,
    f: &Vector3<f64>,
    resolution: f64,
    x0: &Vector3<f64>,
    x1: &Vector3<f64>,
) -> Option<(MotionCase, f64, f64, f64, bool)> {
    let m = quadric(region)?;
    let cone = mu.atan();
    let n0 = (m * x0).normalize();
    let theta = angle(f, &n0);
    let d = x1 - x0;
    let moved = d.norm();
    let slack = REVERSAL_CONE_MARGIN + (resolution / f.norm()).min(1.0).asin();
    let on_wall = x0.dot(&(m * x0)) >= 1.0 - 1e-9;
    let right = std::f64::consts::FRAC_PI_2;
    if f.norm() < REVERSAL_MIN_LOAD {
        return Some((MotionCase::Unclassified, theta, 0.0, 0.0, true));
    }
    if on_wall && theta < cone - slack {
        return Some((
            MotionCase::Stick,
            theta,
            moved,
            REVERSAL_STICK_BAND,
            moved <= REVERSAL_STICK_BAND,
        ));
    }
    if on_wall && theta > cone + slack && theta < right - slack {
        // Along the load's tangential part at the old place, and not past the cone's edge.
        let ft = f - n0 * f.dot(&n0);
        let band = REVERSAL_DIRECTION_BAND + (resolution / ft.norm()).min(1.0).asin();
        let off = if moved > 0.0 {
            angle(&d, &ft)
        } else {
            std::f64::consts::PI
        };
        let n1 = (m * x1).normalize();
        let past = angle(f, &n1) < cone - slack;
        return Some((
            MotionCase::Slide,
            theta,
            off.to_degrees(),
            band.to_degrees(),
            off <= band && !past,
        ));
    }
    if !on_wall || theta > right + slack {
        let band = REVERSAL_DIRECTION_BAND + (resolution / f.norm()).min(1.0).asin();
        let off = if moved > 0.0 {
            angle(&d, f)
        } else {
            std::f64::consts::PI
        };
        return Some((
            MotionCase::Cross,
            theta,
            off.to_degrees(),
            band.to_degrees(),
            off <= band,
        ));
    }
    Some((MotionCase::Unclassified, theta, 0.0, 0.0, true))
}

/// Check (g) on `mech` with its clearances and socket friction as given (other imperfections
/// off): the moves of [`REVERSAL_MOVES`], each ball judged at every step in motion and at rest
/// after each move.
pub fn reversal_check(mech: &Mechanism, cfg: TwinConfig) -> Result<ReversalCheck, TwinError> {
    reversal_check_with(mech, cfg, None, true)
}

/// [`reversal_check`], judged with `referee_mu` instead of each ball's own μ when given, and
/// with the twin's balls driven without the inertia of the commanded acceleration when
/// `inertia` is false (to show that the check fails when the physics is not the declared one).
pub(super) fn reversal_check_with(
    mech: &Mechanism,
    cfg: TwinConfig,
    referee_mu: Option<f64>,
    inertia: bool,
) -> Result<ReversalCheck, TwinError> {
    let mut m = mech.without_imperfections();
    let mut sites = Vec::new();
    for (name, c) in clearances(mech) {
        apply(&mut m, &name, Override::Clearance(c.into()))?;
        sites.push((name, c.radial, c.axial, c.friction));
    }
    let mut twin = Twin::new(m, cfg)?;
    twin.play_inertia = inertia;
    let unreadable = || {
        TwinError::Kinematics(crate::kinematics::KinematicsError::Singular {
            what: "six-rod matrix of the effector's equations of motion",
            value: 0.0,
            limit: 0.0,
        })
    };
    let mut moves = Vec::new();
    let mut all = Vec::new();
    let mut joint_error = 0.0f64;
    for (k, (from, to)) in REVERSAL_MOVES.iter().enumerate() {
        let (from, to) = (Vector3::from(*from), Vector3::from(*to));
        twin.set_tip_force(Vector3::zeros());
        if (twin.commanded_tip() - from).norm() > 1e-9 {
            twin.move_to(&from, &mut ())?;
        }
        settle_balls(&mut twin)?;
        let mut rec = Recorder::default();
        rec.samples.push(sample(&twin));
        let t0 = twin.time();
        twin.start_line(&to, None, None)?;
        twin.run_motion(cfg.transit, &mut rec)?;
        // And the ringing after it, while the balls still feel it.
        for _ in 0..REVERSAL_TAIL_STEPS {
            twin.step(cfg.transit, &mut rec)?;
        }
        let s = &rec.samples;
        let mut loads = Vec::with_capacity(s.len());
        let mut accel = Vec::with_capacity(s.len());
        for w in s.windows(2) {
            loads.push(
                loads_in_motion(&w[0], &w[1], cfg.gravity)
                    .ok_or_else(unreadable)?
                    .0,
            );
            accel.push((w[1].effector.v - w[0].effector.v) / (w[1].t - w[0].t));
        }
        let nrod = s[0].rods.len();
        // The bodies that move with the tip: the effector and the rods (the bodies' masses).
        let moving_mass = s[0].effector.mass + s[0].rods.iter().map(|r| r.0.mass).sum::<f64>();
        let mut turn = vec![0.0f64; nrod];
        let mut travel = vec![0.0f64; nrod];
        let mut max_accel = 0.0f64;
        // The last steps have no neighbours after them to bound their jump: not judged.
        let judged = loads.len().saturating_sub(REVERSAL_JERK_WINDOW);
        for n in 0..judged {
            max_accel = max_accel.max(accel[n].norm());
            // Before the first step the machine was at rest (settled).
            let at = |i: isize| usize::try_from(i).map_or(Vector3::zeros(), |i| accel[i]);
            let w = REVERSAL_JERK_WINDOW as isize;
            let jump = (-w..=w)
                .map(|d| (at(n as isize + d) - accel[n]).norm())
                .fold(0.0, f64::max);
            let resolution = REVERSAL_LOAD_ABSOLUTE + REVERSAL_JERK_SHARE * moving_mass * jump;
            for rod in 0..nrod {
                let (Some((b0, rot, x0)), Some((_, _, x1))) = (&s[n].balls[rod], &s[n + 1].balls[rod]) else {
                    continue;
                };
                if b0.region.is_point() {
                    continue;
                }
                joint_error = joint_error.max((b0.place - x0).norm());
                travel[rod] += (x1 - x0).norm();
                for l in &loads[..n] {
                    turn[rod] = turn[rod].max(angle(&l[rod], &loads[n][rod]));
                }
                let f = rot.inverse() * loads[n][rod];
                let mu = referee_mu.unwrap_or(b0.friction);
                let Some((case, theta, error, band, passed)) =
                    judge_step(&b0.region, mu, &f, resolution, x0, x1)
                else {
                    continue;
                };
                all.push(MotionJudgement {
                    motion: k,
                    t: s[n].t - t0,
                    rod,
                    load: f.norm(),
                    resolution,
                    angle_deg: theta.to_degrees(),
                    moved: (x1 - x0).norm(),
                    case,
                    error,
                    band,
                    passed,
                });
            }
        }
        // At rest: the referee's statics, against the place at the end of the motion.
        let end = s.last().cloned().ok_or_else(unreadable)?;
        settle_balls(&mut twin)?;
        // At rest the bodies do not accelerate: the equations of motion with no acceleration
        // (the velocities' changes over a step at rest are the settle's residual vibration,
        // ~1e-4 N of noise on the loads).
        let b = sample(&twin);
        let still = Sample {
            t: b.t + 1.0,
            ..b.clone()
        };
        let (rest_loads, _) = loads_in_motion(&b, &still, cfg.gravity).ok_or_else(unreadable)?;
        let mut rest = Vec::new();
        for (rod, load) in rest_loads.iter().enumerate() {
            let (Some((b_end, rot_end, x_end)), Some((b_rest, rot, _))) = (&end.balls[rod], &b.balls[rod])
            else {
                continue;
            };
            let f = rot.inverse() * load;
            if f.norm() < REVERSAL_MIN_LOAD {
                continue;
            }
            let mu = referee_mu.unwrap_or(b_rest.friction);
            let before = BallInSocket {
                place: *x_end,
                load: rot_end.inverse() * load,
                ..*b_end
            };
            // Where the bodies put it at rest, as (e) judges.
            let after = BallInSocket { load: f, ..*b_rest };
            if let Some(v) = judge_within(Some(&before), &after, mu, 0.0, REVERSAL_REST_ANGLE_BAND) {
                rest.push(FrictionJudgement {
                    at: to.into(),
                    tip_force: [0.0; 3],
                    rod,
                    load: f.norm(),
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
        moves.push(ReversalMove {
            from: from.into(),
            to: to.into(),
            steps: judged,
            max_accel,
            load_turn_deg: turn.iter().map(|t| t.to_degrees()).collect(),
            travel,
            rest,
        });
    }
    let cases = [
        MotionCase::Stick,
        MotionCase::Slide,
        MotionCase::Cross,
        MotionCase::Unclassified,
    ]
    .into_iter()
    .map(|case| {
        let of: Vec<&MotionJudgement> = all.iter().filter(|j| j.case == case).collect();
        let ratio = |j: &MotionJudgement| if j.band > 0.0 { j.error / j.band } else { 0.0 };
        MotionCaseSummary {
            case,
            count: of.len(),
            worst: of
                .iter()
                .max_by(|a, b| ratio(a).total_cmp(&ratio(b)))
                .map(|j| (*j).clone()),
        }
    })
    .collect::<Vec<_>>();
    let failed: Vec<MotionJudgement> = all.iter().filter(|j| !j.passed).cloned().collect();
    let cone_full = 2.0
        * sites
            .iter()
            .map(|s| referee_mu.unwrap_or(s.3).atan())
            .fold(0.0, f64::max)
            .to_degrees();
    let turned = moves
        .iter()
        .any(|mv| mv.load_turn_deg.iter().any(|t| *t > cone_full));
    let count = |c: MotionCase| all.iter().filter(|j| j.case == c).count();
    let rest_ok = moves.iter().all(|mv| mv.rest.iter().all(|j| j.passed));
    Ok(ReversalCheck {
        passed: failed.is_empty()
            && rest_ok
            && turned
            && count(MotionCase::Stick) > 0
            && count(MotionCase::Slide) + count(MotionCase::Cross) > 0,
        sites,
        moves,
        cases,
        failed: failed.len(),
        failures: failed.into_iter().take(20).collect(),
        joint_error,
    })
}

#[cfg(test)]
mod tests;
