//! Fidelity checks of the twin against the analytic model and hand statics:
//! (a) with every imperfection at zero the tip agrees with FK(encoder q);
//! (b) backlash: at several poses, reversing an axis moves its carriage across the dead band
//!     exactly when the statics say the guide friction beats the gravity preload, and the tip
//!     moves by the analytic effect of that carriage shift;
//! (c) clearance: the tip error equals the linearised prediction from the joint play, loaded
//!     by the statics' joint forces;
//! (d) preload: the axial force the twin's nuts carry equals the statics of the rods.
//!
//! Every check states its bound and whether it passed ([`FidelityReport::passed`]).

use nalgebra::{Matrix6, Vector3, Vector6};
use serde::{Deserialize, Serialize};

use super::{Reading, Twin, TwinConfig, TwinError, TwinObserver};
use crate::kinematics::{AXES, Params, forward};
use crate::mechanics::{rod_directions, rod_end_forces, virtual_statics};
use crate::mechanism::{Clearance, Mechanism, MechanismError, Override};
use crate::plan::VerificationVolume;

/// Bound of check (a) (m): tip against FK of the encoders, every imperfection zero.
pub const ZERO_BOUND: f64 = 50e-9;
/// Check (b): the carriage shift on reversal, relative to the backlash, must be within this of
/// 1 where the flank must change and of 0 where it must not.
pub const BACKLASH_RATIO_TOLERANCE: f64 = 0.05;
/// Check (b): the tip shift must match the analytic effect of the measured carriage shift
/// within this fraction of the effect of the full width.
pub const BACKLASH_TIP_TOLERANCE: f64 = 0.03;
/// Check (b): a pose is only judged where the preload and the friction differ by more than
/// this (N); closer, the statics cannot say which flank wins.
pub const PRELOAD_MARGIN: f64 = 0.2;
/// Check (c): measured and predicted tip error may differ by this fraction of the prediction …
pub const CLEARANCE_RELATIVE_BAND: f64 = 1e-4;
/// … plus this (m): the settled solver's resolution (measured differences 0.1-0.3 nm on tip
/// errors of 7-9 µm with 10 µm of play).
pub const CLEARANCE_ABSOLUTE_BAND: f64 = 1e-9;
/// Check (c): the load each joint with play carries in the physics (read from its impulses)
/// may differ from the statics' load that places its joint point by this fraction of it …
/// (measured 0.06-0.24 mN on loads of 0.6-1.5 N) …
pub const CLEARANCE_LOAD_RELATIVE_BAND: f64 = 1e-3;
/// … plus this (N).
pub const CLEARANCE_LOAD_ABSOLUTE_BAND: f64 = 1e-4;
/// Check (b): path speed (m/s) and acceleration (m/s²) of the last approach to each pose.
const SLOW_SPEED: f64 = 5e-3;
/// See [`SLOW_SPEED`].
const SLOW_ACCEL: f64 = 0.05;
/// Check (d): the nut force must match the statics within this fraction.
pub const PRELOAD_TOLERANCE: f64 = 0.05;

/// `n` poses spread over the verification volume, in an order that keeps moves short:
/// z levels from low to high, on each a ring of points (alternating direction) plus the axis.
#[must_use]
pub fn fidelity_poses(volume: &VerificationVolume, n: usize) -> Vec<Vector3<f64>> {
    let levels = ((n as f64).sqrt() / 2.0).ceil().max(1.0) as usize;
    let per = n.div_ceil(levels);
    let mut out = Vec::with_capacity(n);
    for k in 0..levels {
        let z = volume.z_min + (volume.z_max - volume.z_min) * (k as f64 + 0.5) / levels as f64;
        let mut ring: Vec<Vector3<f64>> = (0..per)
            .map(|i| {
                // Radii over (0, R], angles around: area-uniform sunflower on the disc.
                let r = volume.radius * ((i as f64 + 0.5) / per as f64).sqrt();
                let phi = 2.399_963_229_728_653 * i as f64 + k as f64;
                Vector3::new(r * phi.cos(), r * phi.sin(), z)
            })
            .collect();
        ring.sort_by(|a, b| a.y.atan2(a.x).total_cmp(&b.y.atan2(b.x)));
        if k % 2 == 1 {
            ring.reverse();
        }
        out.extend(ring);
    }
    out.truncate(n);
    out
}

/// [`Mechanism::apply`] with its message as a twin error.
fn apply(m: &mut Mechanism, name: &str, what: Override) -> Result<(), TwinError> {
    m.apply(name, what).map_err(|message| {
        TwinError::Mechanism(MechanismError::Inconsistent {
            file: m.source.clone(),
            message,
        })
    })
}

/// Tip error of a reading against FK of its encoder readings with `params` (m).
fn fk_error(params: &Params, r: &Reading) -> Result<Vector3<f64>, TwinError> {
    Ok(Vector3::from(r.tip) - forward(params, &r.q)?)
}

fn median(v: &[f64]) -> Option<f64> {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    s.get(s.len() / 2).copied()
}

/// Result of check (a).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ZeroCheck {
    /// |tip from the world − FK(q from the encoders)| at each pose (m).
    pub errors: Vec<f64>,
    /// Largest (m); `None` over no pose.
    pub max_error: Option<f64>,
    /// Median (m); `None` over no pose.
    pub median_error: Option<f64>,
    /// The bound (m).
    pub bound: f64,
    /// Simulated steps.
    pub steps: u64,
    /// Every pose within the bound (and at least one pose).
    pub passed: bool,
}

/// Check (a): all imperfections zero; at each pose, after settling, compare the world's tip
/// with the analytic FK of the encoder readings.
pub fn zero_check(
    mech: &Mechanism,
    cfg: TwinConfig,
    poses: &[Vector3<f64>],
    observer: &mut dyn TwinObserver,
) -> Result<ZeroCheck, TwinError> {
    let mut twin = Twin::new(mech.without_imperfections(), cfg)?;
    let params = twin.virtual_link().params;
    let mut errors = Vec::with_capacity(poses.len());
    for p in poses {
        let r = twin.move_to(p, observer)?;
        errors.push(fk_error(&params, &r)?.norm());
    }
    let max_error = errors.iter().copied().reduce(f64::max);
    Ok(ZeroCheck {
        median_error: median(&errors),
        passed: max_error.is_some_and(|m| m <= ZERO_BOUND),
        max_error,
        errors,
        bound: ZERO_BOUND,
        steps: twin.steps(),
    })
}

/// One pose of check (b).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BacklashPose {
    /// The pose (m).
    pub at: [f64; 3],
    /// Axis reversed.
    pub axis: usize,
    /// Its dead-band width (m).
    pub backlash: f64,
    /// Its guide friction (N).
    pub friction: f64,
    /// Outward load of the carriage on the nut from the rods, by the statics (N).
    pub preload_statics: f64,
    /// The same measured in the twin at rest before the reversal (N).
    pub preload_twin: f64,
    /// Whether the statics say the flank must change on reversal (friction > preload), `None`
    /// when the two are within [`PRELOAD_MARGIN`].
    pub flank_must_change: Option<bool>,
    /// Carriage − nut after approaching with q rising (m).
    pub offset_increasing: f64,
    /// The same after approaching with q falling (m).
    pub offset_decreasing: f64,
    /// (offset_decreasing − offset_increasing) / backlash: 1 when the flank changed as the
    /// statics predict, 0 when it stayed.
    pub shift_ratio: f64,
    /// Change of the tip error (world − FK(encoders)) between the two approaches (m).
    pub tip_shift: f64,
    /// Analytic effect of the measured carriage shift: |FK(q + Δ e_axis) − FK(q)| (m).
    pub tip_shift_expected: f64,
    /// Analytic effect of a carriage shift of the full width b (m).
    pub tip_shift_for_b: f64,
    /// Nut travel after the reversal at which the carriage crossed the middle of the dead band
    /// (m), interpolated within the step; `None` when it did not cross.
    pub flank_change_after_nut_travel: Option<f64>,
    /// The pose agrees with the statics and the analytic model.
    pub passed: bool,
}

struct FlankWatch {
    axis: usize,
    start_nut: f64,
    start_offset: f64,
    half: f64,
    last: Option<(f64, f64)>,
    crossed_at: Option<f64>,
}

impl TwinObserver for FlankWatch {
    fn observe_step(&mut self, twin: &Twin) {
        if self.crossed_at.is_some() {
            return;
        }
        let r = twin.reading();
        let nut = r.q_nut[self.axis];
        let moved = (r.q_true[self.axis] - nut - self.start_offset).abs();
        if let Some((last_nut, last_moved)) = self.last
            && moved >= self.half
            && moved > last_moved
        {
            // Linear in between: where |offset − start| reached half the width.
            let s = ((self.half - last_moved) / (moved - last_moved)).clamp(0.0, 1.0);
            let at = last_nut + s * (nut - last_nut);
            self.crossed_at = Some((at - self.start_nut).abs());
        }
        self.last = Some((nut, moved));
    }
}

/// Fine steps over which a nut's load at rest on a flank is averaged.
const FLANK_LOAD_STEPS: usize = 12;

/// The axial load of nut `axis` at rest (N), averaged over [`FLANK_LOAD_STEPS`] fine steps: a
/// carriage resting on its flank is held by a joint limit, which rapier switches on and off
/// from substep to substep, so one step's mean cycles about the load (at (81, −42, 210) mm
/// through 0.489, 0.561 and 0.630 N about the statics' 0.560 N, with a period of 3 steps).
fn mean_screw_force(twin: &mut Twin, axis: usize) -> Result<f64, TwinError> {
    let fine = twin.config().fine;
    let mut sum = 0.0;
    for _ in 0..FLANK_LOAD_STEPS {
        twin.step(fine, &mut ())?;
        sum += twin.screw_force(axis);
    }
    Ok(sum / FLANK_LOAD_STEPS as f64)
}

/// The pose `at` (m) approached once with q_axis rising and once falling (moves of `stroke`
/// of tip travel along u_axis), on a twin of `mech` whose axis has backlash `b` (m).
fn backlash_pose(
    mech: &Mechanism,
    cfg: TwinConfig,
    axis: usize,
    at: Vector3<f64>,
) -> Result<BacklashPose, TwinError> {
    let vl = mech.virtual_link()?;
    let b = mech.joints[vl.drive_joint[axis]]
        .drive
        .as_ref()
        .map_or(0.0, |d| d.backlash);
    let friction = mech.joints[vl.guide_joint[axis]].friction;
    let mass = mech.mass_model(cfg.gravity)?;
    let preload = virtual_statics(&mass, &vl.params, &at, &Vector3::zeros())?.carriage_load[axis];
    let mut twin = Twin::new(mech.clone(), cfg)?;
    let params = vl.params;
    // Moving the tip along u_axis raises q_axis (q = a + sqrt(…), a = P·u).
    let u = Vector3::new(AXES[axis][0], AXES[axis][1], 0.0);
    // Fast moves to 10 mm on either side, then a slow straight approach to the pose, so that
    // the carriage arrives with the quasi-static load the statics describe (at the machine's
    // full acceleration the carriage's and the effector's inertia alone reach ~0.5 N).
    let stroke = 0.010;
    let approach =
        |twin: &mut Twin, from: Vector3<f64>, watch: &mut dyn TwinObserver| -> Result<Reading, TwinError> {
            twin.move_to(&from, &mut ())?;
            twin.start_line(&at, Some(SLOW_SPEED), Some(SLOW_ACCEL))?;
            twin.run_motion(twin.config().transit, watch)?;
            twin.settle(watch)
        };
    let r1 = approach(&mut twin, at - u * stroke, &mut ())?;
    let preload_twin = mean_screw_force(&mut twin, axis)?;
    twin.move_to(&(at + u * stroke), &mut ())?;
    let r_b = twin.reading();
    let mut watch = FlankWatch {
        axis,
        start_nut: r_b.q_nut[axis],
        start_offset: r_b.q_true[axis] - r_b.q_nut[axis],
        half: b / 2.0,
        last: None,
        crossed_at: None,
    };
    let r2 = approach(&mut twin, at + u * stroke, &mut watch)?;
    let d1 = r1.q_true[axis] - r1.q_nut[axis];
    let d2 = r2.q_true[axis] - r2.q_nut[axis];
    let e1 = fk_error(&params, &r1)?;
    let e2 = fk_error(&params, &r2)?;
    let shifted = |qm: &[f64; 3], d: f64| {
        let mut q = *qm;
        q[axis] += d;
        forward(&params, &q)
    };
    let base = forward(&params, &r2.q)?;
    let expected = (shifted(&r2.q, d1 - d2)? - base).norm();
    let for_b = (shifted(&r2.q, b)? - base).norm();
    // Rising, friction beats the preload and the carriage trails the nut (carriage − nut =
    // −b/2); falling, both push it outward (+b/2): a flank change makes this 1.
    let ratio = if b > 0.0 { (d2 - d1) / b } else { 0.0 };
    let flank_must_change = ((friction - preload).abs() > PRELOAD_MARGIN).then_some(friction > preload);
    let tip_shift = (e1 - e2).norm();
    let passed = b > 0.0
        && flank_must_change.is_none_or(|change| {
            let target = if change { 1.0 } else { 0.0 };
            (ratio - target).abs() <= BACKLASH_RATIO_TOLERANCE
        })
        && (tip_shift - expected).abs() <= BACKLASH_TIP_TOLERANCE * for_b;
    Ok(BacklashPose {
        at: at.into(),
        axis,
        backlash: b,
        friction,
        preload_statics: preload,
        preload_twin,
        flank_must_change,
        offset_increasing: d1,
        offset_decreasing: d2,
        shift_ratio: ratio,
        tip_shift,
        tip_shift_expected: expected,
        tip_shift_for_b: for_b,
        flank_change_after_nut_travel: watch.crossed_at,
        passed,
    })
}

/// Result of check (b).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BacklashCheck {
    /// One entry per pose and axis with backlash.
    pub poses: Vec<BacklashPose>,
    /// Every judged pose passed (and there is at least one).
    pub passed: bool,
}

/// Check (b) on `mech` as given (its backlash and friction): every axis with backlash is
/// reversed at each of `poses`. Clearance and homing errors are set to zero to isolate the
/// dead band.
pub fn backlash_check(
    mech: &Mechanism,
    cfg: TwinConfig,
    poses: &[Vector3<f64>],
) -> Result<BacklashCheck, TwinError> {
    let vl = mech.virtual_link()?;
    let mut m = mech.without_imperfections();
    let mut axes = Vec::new();
    for axis in 0..3 {
        let name = mech.joints[vl.drive_joint[axis]].name.clone();
        let b = mech.joints[vl.drive_joint[axis]]
            .drive
            .as_ref()
            .map_or(0.0, |d| d.backlash);
        if b > 0.0 {
            apply(&mut m, &name, Override::Backlash(b))?;
            axes.push(axis);
        }
    }
    let mut out = Vec::new();
    for &axis in &axes {
        // One axis at a time: the others without their dead band.
        let mut one = m.clone();
        for &other in axes.iter().filter(|&&o| o != axis) {
            let name = m.joints[vl.drive_joint[other]].name.clone();
            apply(&mut one, &name, Override::Backlash(0.0))?;
        }
        for p in poses {
            out.push(backlash_pose(&one, cfg, axis, *p)?);
        }
    }
    Ok(BacklashCheck {
        passed: !out.is_empty() && out.iter().all(|p| p.passed),
        poses: out,
    })
}

/// `mech` with backlash `b` (m) on drive `axis` and, when given, guide friction `friction` (N)
/// on that axis (for the CLI's default checks).
pub fn with_backlash(
    mech: &Mechanism,
    axis: usize,
    b: f64,
    friction: Option<f64>,
) -> Result<Mechanism, TwinError> {
    let vl = mech.virtual_link()?;
    let mut m = mech.clone();
    let drive = m.joints[vl.drive_joint[axis]].name.clone();
    apply(&mut m, &drive, Override::Backlash(b))?;
    if let Some(f) = friction {
        let guide = m.joints[vl.guide_joint[axis]].name.clone();
        apply(&mut m, &guide, Override::Friction(f))?;
    }
    Ok(m)
}

/// Check (c): a pose is only judged where every rod carries at least this axial force (N):
/// on a nearly unloaded rod the joint point may rest anywhere in its play (frictionless, its
/// side is then decided by the path, not by the load), and the prediction does not apply.
pub const CLEARANCE_MIN_AXIAL_FORCE: f64 = 0.25;

/// One pose of check (c).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ClearancePose {
    /// The pose (m).
    pub at: [f64; 3],
    /// The smallest axial force of a rod there, by the statics (N, + compression).
    pub min_axial_force: f64,
    /// Whether the pose is judged (see [`CLEARANCE_MIN_AXIAL_FORCE`]).
    pub judged: bool,
    /// Tip error with clearance minus without, both against FK of the encoders (m).
    pub measured: [f64; 3],
    /// The linearised prediction (m).
    pub predicted: [f64; 3],
    /// Allowed |measured − predicted| (m).
    pub band: f64,
    /// Largest difference, over the rods, between the load the rod's end joint carries in the
    /// physics and the statics' load there (N): the load that places the joint point is the
    /// one the mechanism carries.
    pub load_error: f64,
    /// Allowed `load_error` (N), for the most loaded rod.
    pub load_band: f64,
    /// Within the band.
    pub passed: bool,
}

/// Result of check (c).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ClearanceCheck {
    /// Clearance per site, as applied: (name, radial m, axial m).
    pub sites: Vec<(String, f64, f64)>,
    /// Per pose.
    pub poses: Vec<ClearancePose>,
    /// Every judged pose within its band (and at least one judged pose and one site with play).
    pub passed: bool,
}

/// The smallest axial rod force (N, + compression) at tip `at` (m) under gravity, by the
/// statics of `mech`.
fn min_axial_force(
    mech: &Mechanism,
    params: &Params,
    gravity: f64,
    at: &Vector3<f64>,
) -> Result<f64, TwinError> {
    let mass = mech.mass_model(gravity)?;
    let forces = rod_end_forces(&mass, params, at, &Vector3::zeros())?;
    let dirs = rod_directions(&mass, params, at)?;
    Ok(mass
        .rods
        .iter()
        .zip(forces.iter().zip(&dirs))
        // The rod's own weight share is vertical: the axial part is along n.
        .map(|(rod, (f, n))| (f + Vector3::new(0.0, 0.0, rod.effector_end_mass * gravity)).dot(n))
        .fold(f64::INFINITY, f64::min))
}

/// The linearised tip displacement (m) that joint play causes at tip `at` (m) under gravity:
/// each joint point is pressed to the support point of its play region in the direction of
/// the force the rod exerts on the effector (statics), which changes that rod's effective
/// length by the support point's component along the rod; the effector's six-rod Jacobian maps
/// the length changes to a translation and tilt, and the tilt acts over the probe's lever.
pub fn clearance_prediction(twin: &Twin, at: &Vector3<f64>) -> Result<Vector3<f64>, TwinError> {
    let mech = twin.mechanism();
    let vl = twin.virtual_link();
    let mass = mech.mass_model(twin.config().gravity)?;
    let forces = rod_end_forces(&mass, &vl.params, at, &Vector3::zeros())?;
    let regions = twin.clearance_regions_world();
    let p = at + Vector3::new(0.0, 0.0, vl.params.probe);
    let mut j = Matrix6::zeros();
    let mut rhs = Vector6::zeros();
    for (k, (rod, n)) in mass
        .rods
        .iter()
        .zip(rod_directions(&mass, &vl.params, at)?)
        .enumerate()
    {
        let m = rod.effector_anchor.cross(&n);
        j.set_row(k, &Vector6::new(n.x, n.y, n.z, m.x, m.y, m.z).transpose());
        // The joint point is pressed against its socket along the force the rod exerts on the
        // effector: the socket's centre sits behind it by the support point, which shortens
        // the rod's effective length by the support point's component along it.
        if let Some(region) = regions.get(k).and_then(|r| *r) {
            rhs[k] = -n.dot(&region.support(&forces[k]));
        }
    }
    let x = j.lu().solve(&rhs).ok_or(TwinError::Kinematics(
        crate::kinematics::KinematicsError::Singular {
            what: "six-rod Jacobian of the effector",
            value: 0.0,
            limit: 0.0,
        },
    ))?;
    let d = Vector3::new(x[0], x[1], x[2]);
    let th = Vector3::new(x[3], x[4], x[5]);
    Ok(d + th.cross(&(at - p)))
}

/// Check (c) on `mech` with its clearances as given (backlash and homing errors set to zero):
/// at each pose, the tip error against FK of the encoders minus the same without clearance
/// is compared with [`clearance_prediction`].
pub fn clearance_check(
    mech: &Mechanism,
    cfg: TwinConfig,
    poses: &[Vector3<f64>],
) -> Result<ClearanceCheck, TwinError> {
    let vl = mech.virtual_link()?;
    let mut with = mech.without_imperfections();
    let mut sites = Vec::new();
    for j in &mech.joints {
        if let Some(c) = j.clearance {
            apply(&mut with, &j.name, Override::Clearance(c))?;
            sites.push((j.name.clone(), c.radial, c.axial));
        }
    }
    for c in &mech.closures {
        if let Some(k) = c.clearance {
            apply(&mut with, &c.name, Override::Clearance(k))?;
            sites.push((c.name.clone(), k.radial, k.axial));
        }
    }
    let any_play = sites.iter().any(|(_, r, a)| *r > 0.0 || *a > 0.0);
    let mass = mech.mass_model(cfg.gravity)?;
    let mut clean = Twin::new(mech.without_imperfections(), cfg)?;
    let mut twin = Twin::new(with, cfg)?;
    let mut out = Vec::new();
    for at in poses {
        let r0 = clean.move_to(at, &mut ())?;
        let r = twin.move_to(at, &mut ())?;
        let measured = fk_error(&vl.params, &r)? - fk_error(&vl.params, &r0)?;
        let predicted = clearance_prediction(&twin, at)?;
        let band = CLEARANCE_RELATIVE_BAND * predicted.norm() + CLEARANCE_ABSOLUTE_BAND;
        let min_axial = min_axial_force(mech, &vl.params, cfg.gravity, at)?;
        let judged = min_axial >= CLEARANCE_MIN_AXIAL_FORCE;
        let statics = rod_end_forces(&mass, &vl.params, at, &Vector3::zeros())?;
        let (mut load_error, mut load_band) = (0.0f64, 0.0f64);
        let mut loads_ok = true;
        for (physics, f) in twin.rod_end_loads().iter().zip(&statics) {
            if let Some(p) = physics {
                let e = (p - f).norm();
                let allowed = CLEARANCE_LOAD_RELATIVE_BAND * f.norm() + CLEARANCE_LOAD_ABSOLUTE_BAND;
                loads_ok &= e <= allowed;
                load_error = load_error.max(e);
                load_band = load_band.max(allowed);
            }
        }
        out.push(ClearancePose {
            at: (*at).into(),
            min_axial_force: min_axial,
            judged,
            measured: measured.into(),
            predicted: predicted.into(),
            band,
            load_error,
            load_band,
            passed: !judged || ((measured - predicted).norm() <= band && loads_ok),
        });
    }
    Ok(ClearanceCheck {
        sites,
        passed: any_play && out.iter().any(|p| p.judged) && out.iter().all(|p| p.passed),
        poses: out,
    })
}

/// `mech` with clearance `c` (m, radial = axial) on every site that carries a clearance
/// element (for the CLI's default check).
pub fn with_clearance(mech: &Mechanism, c: f64) -> Result<Mechanism, TwinError> {
    let mut m = mech.clone();
    for site in mech.clearance_sites() {
        apply(
            &mut m,
            &site,
            Override::Clearance(Clearance { radial: c, axial: c }),
        )?;
    }
    Ok(m)
}

/// One axis of check (d).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PreloadAxis {
    /// Axis.
    pub axis: usize,
    /// Outward force of the carriage on the nut in the twin (N).
    pub twin: f64,
    /// The same by the statics (N).
    pub statics: f64,
    /// Within [`PRELOAD_TOLERANCE`].
    pub passed: bool,
}

/// Result of check (d).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PreloadCheck {
    /// The pose (m).
    pub at: [f64; 3],
    /// Per axis.
    pub axes: Vec<PreloadAxis>,
    /// All axes within the tolerance.
    pub passed: bool,
}

/// Check (d): at rest at each pose, with the guide friction off (it would take an indefinite
/// share of the load at rest), the twin's nut forces against the statics of the rods.
pub fn preload_check(
    mech: &Mechanism,
    cfg: TwinConfig,
    poses: &[Vector3<f64>],
) -> Result<Vec<PreloadCheck>, TwinError> {
    let vl = mech.virtual_link()?;
    let mut m = mech.without_imperfections();
    for axis in 0..3 {
        let name = m.joints[vl.guide_joint[axis]].name.clone();
        apply(&mut m, &name, Override::Friction(0.0))?;
    }
    let mass = m.mass_model(cfg.gravity)?;
    let mut twin = Twin::new(m, cfg)?;
    let mut out = Vec::new();
    for at in poses {
        twin.move_to(at, &mut ())?;
        let s = virtual_statics(&mass, &vl.params, at, &Vector3::zeros())?;
        let axes: Vec<PreloadAxis> = (0..3)
            .map(|axis| {
                let t = twin.screw_force(axis);
                let st = s.carriage_load[axis];
                PreloadAxis {
                    axis,
                    twin: t,
                    statics: st,
                    passed: (t - st).abs() <= PRELOAD_TOLERANCE * st.abs(),
                }
            })
            .collect();
        out.push(PreloadCheck {
            at: (*at).into(),
            passed: axes.iter().all(|a| a.passed),
            axes,
        });
    }
    Ok(out)
}

/// All fidelity figures, as `pcmm twin check` prints them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FidelityReport {
    /// The URDF.
    pub urdf: String,
    /// The virtual-link model derived from it (m).
    pub nominal: Params,
    /// Virtual carriage positions at home (m).
    pub q_home: [f64; 3],
    /// Carriage travel = q + this (m).
    pub joint_radius_difference: f64,
    /// What each check was run with (the scenario's imperfections or the defaults).
    pub notes: Vec<String>,
    /// Check (a).
    pub zero: ZeroCheck,
    /// Wall time of check (a) (s).
    pub zero_wall_s: f64,
    /// Check (b) with the machine's guide friction.
    pub backlash: BacklashCheck,
    /// Check (b) with no guide friction (the gravity preload alone holds one flank).
    pub backlash_frictionless: BacklashCheck,
    /// Check (c).
    pub clearance: ClearanceCheck,
    /// Check (d).
    pub preload: Vec<PreloadCheck>,
}

impl FidelityReport {
    /// Every check passed.
    #[must_use]
    pub fn passed(&self) -> bool {
        self.zero.passed
            && self.backlash.passed
            && self.backlash_frictionless.passed
            && self.clearance.passed
            && self.preload.iter().all(|p| p.passed)
    }
}

/// What `pcmm twin check` runs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FidelityOptions {
    /// Poses of check (a).
    pub zero_poses: usize,
    /// Poses of checks (b)-(d).
    pub check_poses: usize,
    /// Backlash for check (b) on axis 0 when the machine has none (m).
    pub default_backlash: f64,
    /// Clearance for check (c) on every site when the machine has none (m).
    pub default_clearance: f64,
    /// Where the poses lie.
    pub volume: VerificationVolume,
}

impl Default for FidelityOptions {
    fn default() -> Self {
        Self {
            zero_poses: 50,
            check_poses: 5,
            default_backlash: 10e-6,
            default_clearance: 10e-6,
            volume: VerificationVolume::default(),
        }
    }
}

/// Run every check on `mech` (the URDF with any scenario overrides already applied; `urdf`
/// names it): each check uses the machine's own imperfection where it has one and the
/// option's default otherwise, and says which in [`FidelityReport::notes`].
pub fn fidelity_report(
    mech: &Mechanism,
    urdf: &str,
    cfg: TwinConfig,
    opts: &FidelityOptions,
    observer: &mut dyn TwinObserver,
) -> Result<FidelityReport, TwinError> {
    let vl = mech.virtual_link()?;
    let mut notes = Vec::new();
    let t0 = std::time::Instant::now();
    let zero = zero_check(
        mech,
        cfg,
        &fidelity_poses(&opts.volume, opts.zero_poses),
        observer,
    )?;
    let zero_wall_s = t0.elapsed().as_secs_f64();
    notes.push("(a) guide friction as given; clearance, backlash and homing errors zero".to_string());
    let poses = fidelity_poses(&opts.volume, opts.check_poses);
    let backlash_axes: Vec<(usize, f64)> = (0..3)
        .filter_map(|i| {
            let b = mech.joints[vl.drive_joint[i]]
                .drive
                .as_ref()
                .map_or(0.0, |d| d.backlash);
            (b > 0.0).then_some((i, b))
        })
        .collect();
    let with_b = if backlash_axes.is_empty() {
        notes.push(format!(
            "(b) the machine has no backlash: {:.1} µm on axis 0 (the default)",
            opts.default_backlash * 1e6
        ));
        with_backlash(mech, 0, opts.default_backlash, None)?
    } else {
        notes.push(format!(
            "(b) the machine's own backlash: {}",
            backlash_axes
                .iter()
                .map(|(i, b)| format!("axis {i} {:.1} µm", b * 1e6))
                .collect::<Vec<_>>()
                .join(", ")
        ));
        mech.clone()
    };
    let backlash = backlash_check(&with_b, cfg, &poses)?;
    let mut frictionless = with_b.clone();
    for i in 0..3 {
        let name = frictionless.joints[vl.guide_joint[i]].name.clone();
        apply(&mut frictionless, &name, Override::Friction(0.0))?;
    }
    let backlash_frictionless = backlash_check(&frictionless, cfg, &poses)?;
    notes.push("(b) again without guide friction: the gravity preload alone".to_string());
    let has_clearance = mech
        .joints
        .iter()
        .filter_map(|j| j.clearance)
        .chain(mech.closures.iter().filter_map(|c| c.clearance))
        .any(|c| c.radial > 0.0 || c.axial > 0.0);
    let with_c = if has_clearance {
        notes.push("(c) the machine's own clearances".to_string());
        mech.clone()
    } else {
        notes.push(format!(
            "(c) the machine has no clearance: {:.1} µm radial and axial on every site (the default)",
            opts.default_clearance * 1e6
        ));
        with_clearance(mech, opts.default_clearance)?
    };
    // Where every rod is loaded: elsewhere the joints' side of their play is not decided by
    // the load and the check cannot judge (see CLEARANCE_MIN_AXIAL_FORCE).
    let mut candidates = Vec::new();
    for p in fidelity_poses(&opts.volume, 8 * opts.check_poses) {
        if min_axial_force(mech, &vl.params, cfg.gravity, &p)? >= CLEARANCE_MIN_AXIAL_FORCE {
            candidates.push(p);
        }
    }
    // Evenly over the candidates (they run from low to high z).
    let n = opts.check_poses.min(candidates.len());
    let loaded: Vec<Vector3<f64>> = (0..n)
        .map(|k| candidates[k * candidates.len() / n.max(1)])
        .collect();
    notes.push(format!(
        "(c) at {} poses where every rod carries at least {:.2} N",
        loaded.len(),
        CLEARANCE_MIN_AXIAL_FORCE
    ));
    let clearance = clearance_check(&with_c, cfg, &loaded)?;
    notes.push("(d) guide friction off (at rest it would take an indefinite share of the load)".to_string());
    let preload = preload_check(mech, cfg, &poses)?;
    Ok(FidelityReport {
        urdf: urdf.to_string(),
        nominal: vl.params,
        q_home: vl.q_home,
        joint_radius_difference: vl.joint_radius_difference,
        notes,
        zero,
        zero_wall_s,
        backlash,
        backlash_frictionless,
        clearance,
        preload,
    })
}
