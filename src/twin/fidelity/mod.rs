//! Fidelity checks of the twin against the analytic model and hand statics:
//! (a) with every imperfection at zero the tip agrees with FK(encoder q);
//! (b) backlash: at several poses, reversing an axis moves its carriage across the dead band
//!     exactly when the statics say the guide friction beats the gravity preload, and the tip
//!     moves by the analytic effect of that carriage shift;
//! (c) clearance: the tip error equals the linearised prediction from the joint play, loaded
//!     by the statics' joint forces;
//! (d) preload: the axial force the twin's nuts carry equals the statics of the rods;
//! (e) socket friction: under changing tip loads each rod end's ball sticks inside its friction
//!     cone and slides, or crosses its play, to where Coulomb's law lets it rest;
//! (f) probe force: a known force on the tip is balanced by the rod-end loads the physics
//!     carries, and deflects the tip by what the play's statics say (not at all without play);
//! (g) load reversal in motion: along moves that turn rod ends' loads by more than their
//!     friction cones each ball sticks, slides or crosses as Coulomb's law says of the loads
//!     of the equations of motion, and rests after each move where it lets it.
//!
//! Every check states its bound and whether it passed ([`FidelityReport::passed`]).

use nalgebra::{Matrix6, Vector3, Vector6};
use serde::{Deserialize, Serialize};

use super::{Reading, Twin, TwinConfig, TwinError, TwinObserver};

mod backlash;
mod clearance;
mod friction;
mod preload;
mod probe_force;
mod reversal;
mod zero;

use crate::kinematics::{AXES, Params, forward};
use crate::mechanics::{rod_directions, rod_end_forces, virtual_statics};
use crate::mechanism::{Clearance, ClearanceOverride, Mechanism, MechanismError, Override};
use crate::plan::VerificationVolume;
pub use backlash::*;
pub use clearance::*;
pub use friction::*;
pub use preload::*;
pub use probe_force::*;
pub use reversal::*;
pub use zero::*;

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

/// The shipped machine (`urdf/pcmm.urdf`) with `radial`/`axial` play (m) on every clearance
/// site and socket friction `friction` (`None`: the default): the machine the checks' tests
/// judge.
#[cfg(test)]
pub(super) fn shipped_with_play(radial: f64, axial: f64, friction: Option<f64>) -> Mechanism {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("urdf/pcmm.urdf");
    let mut m = crate::urdf::load_urdf(&path).unwrap();
    for site in m.clearance_sites() {
        let c = ClearanceOverride {
            friction,
            ..ClearanceOverride::play(radial, axial)
        };
        apply(&mut m, &site, Override::Clearance(c)).unwrap();
    }
    m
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

/// Every site with a clearance element, tree joints then closures: (name, clearance).
fn clearances(mech: &Mechanism) -> Vec<(String, Clearance)> {
    mech.joints
        .iter()
        .filter_map(|j| j.clearance.map(|c| (j.name.clone(), c)))
        .chain(
            mech.closures
                .iter()
                .filter_map(|c| c.clearance.map(|k| (c.name.clone(), k))),
        )
        .collect()
}

/// Tip error of a reading against FK of its encoder readings with `params` (m).
fn fk_error(params: &Params, r: &Reading) -> Result<Vector3<f64>, TwinError> {
    Ok(Vector3::from(r.tip) - forward(params, &r.q)?)
}

/// Settle until no rod end's ball moves by more than 0.05 nm over one settle (at most 40
/// settles): a ball sliding on its wall nears its rest exponentially, with the time constant
/// `c·R/F` of the film (tens of ms under 0.1-0.3 N), longer than the tip's settle waits for.
pub(super) fn settle_balls(twin: &mut Twin) -> Result<Vec<Option<super::play::BallInSocket>>, TwinError> {
    let mut last = twin.rod_end_balls();
    for _ in 0..40 {
        twin.settle(&mut ())?;
        let now = twin.rod_end_balls();
        let moved = last
            .iter()
            .zip(&now)
            .filter_map(|(a, b)| Some((a.as_ref()?.place - b.as_ref()?.place).norm()))
            .fold(0.0, f64::max);
        last = now;
        if moved <= 5e-11 {
            break;
        }
    }
    Ok(last)
}

fn median(v: &[f64]) -> Option<f64> {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    s.get(s.len() / 2).copied()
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
    /// Check (e).
    pub friction: FrictionCheck,
    /// Check (f).
    pub probe_force: ProbeForceCheck,
    /// Check (g).
    pub reversal: ReversalCheck,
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
            && self.friction.passed
            && self.probe_force.passed
            && self.reversal.passed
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
    notes.push(format!(
        "(e) the clearances of (c) with the machine's socket friction, at {} poses under lateral tip loads of up to 2 N",
        poses.len()
    ));
    let friction = friction_check(&with_c, cfg, &poses)?;
    notes.push(format!(
        "(f) the clearances of (c), frictionless, and none, at {} poses under 1 N on the tip along ±x, ±y, +z",
        poses.len()
    ));
    let probe_force = probe_force_check(&with_c, cfg, &poses)?;
    notes.push(format!(
        "(g) the clearances of (c) with the machine's socket friction, {} line moves at the drives' limits",
        REVERSAL_MOVES.len()
    ));
    let reversal = reversal_check(&with_c, cfg)?;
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
        friction,
        probe_force,
        reversal,
    })
}
