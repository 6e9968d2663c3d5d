//! Check (b): backlash — reversing an axis crosses the dead band exactly when the statics say the
//! guide friction beats the gravity preload, and the tip moves by the analytic effect.

#[allow(clippy::wildcard_imports)]
use super::*;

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
