//! Fidelity checks of the twin against the analytic model: (a) with every imperfection at zero
//! the tip agrees with FK(encoder q); (b) backlash shifts the carriage against the encoder by
//! its width when the loaded flank changes, and the tip by the analytic effect of that q error;
//! (c) clearance in the effector joints moves the tip within its geometric bound.

use nalgebra::{Matrix6, Point3, Vector3, Vector6};
use serde::{Deserialize, Serialize};

use super::{Reading, Twin, TwinConfig, TwinError, TwinObserver};
use crate::kinematics::forward;
use crate::simulate::VerificationVolume;
use crate::urdf::{Clearance, Mechanism, Override};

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
        TwinError::Urdf(crate::urdf::UrdfError::Mechanism {
            file: m.source.clone(),
            message,
        })
    })
}

/// Tip error of a reading against FK of its encoder readings with the nominal model (m).
fn fk_error(twin: &Twin, r: &Reading) -> Result<Vector3<f64>, TwinError> {
    let fk = forward(&twin.virtual_link().params, &r.q)?;
    Ok(Vector3::from(r.tip) - fk)
}

/// Result of check (a).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ZeroCheck {
    /// Poses measured.
    pub poses: usize,
    /// |tip from the world − FK(q from the encoders)| at each pose (m).
    pub errors: Vec<f64>,
    /// Largest (m).
    pub max_error: f64,
    /// Median (m).
    pub median_error: f64,
    /// Simulated steps.
    pub steps: u64,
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
    let mut errors = Vec::with_capacity(poses.len());
    for p in poses {
        let r = twin.move_to(p, observer)?;
        errors.push(fk_error(&twin, &r)?.norm());
    }
    let mut sorted = errors.clone();
    sorted.sort_by(f64::total_cmp);
    Ok(ZeroCheck {
        poses: errors.len(),
        max_error: sorted.last().copied().unwrap_or(0.0),
        median_error: sorted.get(sorted.len() / 2).copied().unwrap_or(0.0),
        errors,
        steps: twin.steps(),
    })
}

/// Result of check (b).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BacklashCheck {
    /// Axis with the backlash.
    pub axis: usize,
    /// Dead-band width (m).
    pub backlash: f64,
    /// Guide friction of that axis (N).
    pub friction: f64,
    /// Carriage − nut offset after approaching the pose with q increasing (m).
    pub offset_increasing: f64,
    /// The same after approaching it with q decreasing (m).
    pub offset_decreasing: f64,
    /// (offset_increasing − offset_decreasing) / backlash, in absolute value: 1 when the loaded
    /// flank changed on reversal, 0 when a preload held the nut on one flank.
    pub shift_ratio: f64,
    /// Change of the tip error (world − FK(encoders)) between the two approaches (m).
    pub tip_shift: f64,
    /// Analytic effect of the measured carriage shift: |FK(q + Δ e_axis) − FK(q)| (m).
    pub tip_shift_expected: f64,
    /// Analytic effect of a q error of the full width b (m).
    pub tip_shift_for_b: f64,
    /// Whether the flank changed (shift ratio above 0.5).
    pub flank_changed: bool,
    /// Nut travel after the reversal at which the carriage crossed the middle of the dead band
    /// (m), when it did.
    pub flank_change_after_nut_travel: Option<f64>,
    /// Axial force of the carriage on the nut before the reversal (N).
    pub screw_force_before: f64,
}

struct FlankWatch {
    axis: usize,
    start_nut: f64,
    start_offset: f64,
    half: f64,
    crossed_at: Option<f64>,
}

impl TwinObserver for FlankWatch {
    fn observe_step(&mut self, twin: &Twin) {
        if self.crossed_at.is_some() {
            return;
        }
        let r = twin.reading();
        let off = r.q_true[self.axis] - r.q_nut[self.axis];
        if (off - self.start_offset).abs() >= self.half {
            self.crossed_at = Some((r.q_nut[self.axis] - self.start_nut).abs());
        }
    }
}

/// Check (b): backlash `b` (m) on `axis`, optionally with the guide friction set to `friction`
/// (N). The pose `at` is approached once with q_axis increasing and once decreasing, moving by
/// `stroke` (m) of tip travel along the axis direction.
pub fn backlash_check(
    mech: &Mechanism,
    cfg: TwinConfig,
    axis: usize,
    b: f64,
    friction: Option<f64>,
    at: Vector3<f64>,
) -> Result<BacklashCheck, TwinError> {
    let mut m = mech.without_imperfections();
    let vl = m.virtual_link()?;
    let drive_name = m.joints[vl.drive_joint[axis]].name.clone();
    let guide_name = m.joints[vl.guide_joint[axis]].name.clone();
    apply(&mut m, &drive_name, Override::Backlash(b))?;
    if let Some(f) = friction {
        apply(&mut m, &guide_name, Override::Friction(f))?;
    }
    let friction = m.joints[vl.guide_joint[axis]].friction;
    let mut twin = Twin::new(m, cfg)?;
    // Moving the tip along u_axis raises q_axis (q = a + sqrt(…), a = P·u).
    let u = Vector3::new(
        crate::kinematics::AXES[axis][0],
        crate::kinematics::AXES[axis][1],
        0.0,
    );
    let stroke = 0.010;
    twin.move_to(&(at - u * stroke), &mut ())?;
    let r1 = twin.move_to(&at, &mut ())?;
    let f_before = twin.screw_force(axis);
    twin.move_to(&(at + u * stroke), &mut ())?;
    let r_b = twin.reading();
    let mut watch = FlankWatch {
        axis,
        start_nut: r_b.q_nut[axis],
        start_offset: r_b.q_true[axis] - r_b.q_nut[axis],
        half: b / 2.0,
        crossed_at: None,
    };
    let r2 = twin.move_to(&at, &mut watch)?;
    let d1 = r1.q_true[axis] - r1.q_nut[axis];
    let d2 = r2.q_true[axis] - r2.q_nut[axis];
    let e1 = fk_error(&twin, &r1)?;
    let e2 = fk_error(&twin, &r2)?;
    let params = twin.virtual_link().params;
    let shifted = |qm: &[f64; 3], d: f64| {
        let mut q = *qm;
        q[axis] += d;
        forward(&params, &q)
    };
    let base = forward(&params, &r2.q)?;
    let expected = (shifted(&r2.q, d1 - d2)? - base).norm();
    let for_b = (shifted(&r2.q, b)? - base).norm();
    let ratio = if b > 0.0 { ((d1 - d2) / b).abs() } else { 0.0 };
    Ok(BacklashCheck {
        axis,
        backlash: b,
        friction,
        offset_increasing: d1,
        offset_decreasing: d2,
        shift_ratio: ratio,
        tip_shift: (e1 - e2).norm(),
        tip_shift_expected: expected,
        tip_shift_for_b: for_b,
        flank_changed: ratio > 0.5,
        flank_change_after_nut_travel: watch.crossed_at,
        screw_force_before: f_before,
    })
}

/// Result of check (c).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ClearanceCheck {
    /// Clearance set on every clearance site (m).
    pub clearance: f64,
    /// |tip from the world − FK(encoders)| at the pose (m).
    pub tip_error: f64,
    /// The same without clearance, at the same pose (m).
    pub tip_error_without: f64,
    /// Linearised geometric bound: each joint's play lets the effector's joint point sit up to
    /// (√3/2)·c from where the rod puts it; mapped through the effector's six-rod Jacobian to
    /// the tip (translation and tilt over the probe lever) (m).
    pub bound: f64,
}

/// Check (c): clearance `c` (m, radial = axial) on every clearance site; settle at `at`.
pub fn clearance_check(
    mech: &Mechanism,
    cfg: TwinConfig,
    c: f64,
    at: Vector3<f64>,
) -> Result<ClearanceCheck, TwinError> {
    let clean = mech.without_imperfections();
    let mut twin0 = Twin::new(clean.clone(), cfg)?;
    let r0 = twin0.move_to(&at, &mut ())?;
    let e0 = fk_error(&twin0, &r0)?.norm();
    let mut m = clean;
    for site in m.clearance_sites() {
        apply(
            &mut m,
            &site,
            Override::Clearance(Clearance { radial: c, axial: c }),
        )?;
    }
    let mut twin = Twin::new(m, cfg)?;
    let r = twin.move_to(&at, &mut ())?;
    let e = fk_error(&twin, &r)?.norm();
    // Bound: J6 (rows [n_k, r_k × n_k]) maps effector twist (δ, θ) to rod-length changes.
    let vl = twin.virtual_link().clone();
    let pe = twin.link_pose(vl.effector);
    let p = pe.translation.vector;
    let mut j6 = Matrix6::zeros();
    for (k, (cl, anchor)) in vl.rods.iter().enumerate().take(6) {
        let ck = twin.link_pose(*cl).translation.vector;
        let ek = (pe * Point3::from(*anchor)).coords;
        let n = (ek - ck).normalize();
        let rk = ek - p;
        let row = Vector6::new(n.x, n.y, n.z, 0.0, 0.0, 0.0) + {
            let m = rk.cross(&n);
            Vector6::new(0.0, 0.0, 0.0, m.x, m.y, m.z)
        };
        j6.set_row(k, &row.transpose());
    }
    let rt = Vector3::from(r.tip) - p;
    let bound = match j6.try_inverse() {
        Some(inv) => {
            let mut sum = 0.0;
            for k in 0..6 {
                let col = inv.column(k);
                let d = Vector3::new(col[0], col[1], col[2]);
                let th = Vector3::new(col[3], col[4], col[5]);
                sum += (d + th.cross(&rt)).norm();
            }
            sum * 3f64.sqrt() / 2.0 * c
        }
        None => f64::INFINITY,
    };
    Ok(ClearanceCheck {
        clearance: c,
        tip_error: e,
        tip_error_without: e0,
        bound,
    })
}

/// All fidelity figures of the default checks, as `pcmm twin check` prints them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FidelityReport {
    /// Check (a).
    pub zero: ZeroCheck,
    /// Check (b) with the machine's own guide friction.
    pub backlash: BacklashCheck,
    /// Check (b) with no guide friction (gravity preload only).
    pub backlash_frictionless: BacklashCheck,
    /// Check (c).
    pub clearance: ClearanceCheck,
}
