use nalgebra::Vector3;
use rand::Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};

use crate::identify::Touch;
use crate::kinematics::{
    KinematicsError, Params, SingularityLimits, Stroke, forward, inverse, singularity_measures,
};
use crate::plan::PlannedPoint;

pub use crate::numerics::rng_for;

/// Random stream of the verification points (the repeats use streams 0, 1, 2, …).
pub const VERIFICATION_STREAM: u64 = u64::MAX;

/// A planned touch that the analytic machine could not make, with why.
#[derive(Debug, Clone, PartialEq)]
pub struct AnalyticMiss {
    /// Index in the plan.
    pub index: usize,
    /// Sphere index (0-based).
    pub sphere: usize,
    /// Why it was not made.
    pub reason: AnalyticMissReason,
}

/// Why the analytic machine made no touch at a planned point.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AnalyticMissReason {
    /// The true machine cannot reach the tip, it is out of stroke, or too close to a
    /// singularity.
    #[error("{0}")]
    Kinematics(KinematicsError),
    /// The encoder noise is no noise model: no touch can be simulated.
    #[error("encoder noise σ = {sigma_q} m is not a finite non-negative number")]
    NoiseModel {
        /// The σ given (m).
        sigma_q: f64,
    },
}

/// Simulate the touches of `plan` on the true machine `truth`: inverse kinematics gives the
/// carriage positions, and the encoders report them with i.i.d. Gaussian noise of `sigma_q`
/// (m) per axis (the paper's "measuring error"). Points that the machine cannot reach, that
/// leave the stroke or lie too close to a singularity become [`AnalyticMiss`]es.
pub fn simulate_touches(
    truth: &Params,
    stroke: &Stroke,
    limits: &SingularityLimits,
    plan: &[PlannedPoint],
    sigma_q: f64,
    rng: &mut impl Rng,
) -> (Vec<Touch>, Vec<AnalyticMiss>) {
    let (touches, misses, _) =
        simulate_flanked_touches(truth, stroke, limits, plan, sigma_q, rng, |_| Ok([0.0; 3]));
    (touches, misses)
}

/// [`simulate_touches`] on a machine whose encoders read the ball-screw nuts: `flank(p)` gives,
/// per axis, nut − carriage (m) at the trigger of planned touch `p`, and the reading is the
/// carriage's plus that flank. Returns the flank of every touch too (same order as the
/// touches). The noise draws are those of [`simulate_touches`], so zero flanks give its
/// touches bit for bit.
pub fn simulate_flanked_touches(
    truth: &Params,
    stroke: &Stroke,
    limits: &SingularityLimits,
    plan: &[PlannedPoint],
    sigma_q: f64,
    rng: &mut impl Rng,
    flank: impl Fn(&PlannedPoint) -> Result<[f64; 3], KinematicsError>,
) -> (Vec<Touch>, Vec<AnalyticMiss>, Vec<[f64; 3]>) {
    let mut touches = Vec::with_capacity(plan.len());
    let mut flanks = Vec::with_capacity(plan.len());
    let mut misses = Vec::new();
    let Ok(normal) = Normal::new(0.0, sigma_q).map_err(|_| ()).and_then(|n| {
        if sigma_q.is_finite() && sigma_q >= 0.0 {
            Ok(n)
        } else {
            Err(())
        }
    }) else {
        // No touch can be simulated without a noise model: every point is a miss, with why.
        for (index, p) in plan.iter().enumerate() {
            misses.push(AnalyticMiss {
                index,
                sphere: p.sphere,
                reason: AnalyticMissReason::NoiseModel { sigma_q },
            });
        }
        return (touches, misses, flanks);
    };
    for (index, p) in plan.iter().enumerate() {
        let reading = inverse(truth, &p.tip).and_then(|qm| {
            let virt = [qm[0] + truth.dq[0], qm[1] + truth.dq[1], qm[2] + truth.dq[2]];
            stroke.check(&virt)?;
            singularity_measures(truth, &qm)?.check(limits)?;
            Ok((qm, flank(p)?))
        });
        // Draw the noise even for a miss, so that one miss does not shift the others' noise.
        let noise = [normal.sample(rng), normal.sample(rng), normal.sample(rng)];
        match reading {
            Ok((qm, f)) => {
                touches.push(Touch {
                    q: [
                        qm[0] + f[0] + noise[0],
                        qm[1] + f[1] + noise[1],
                        qm[2] + f[2] + noise[2],
                    ],
                    sphere: p.sphere,
                    approach: Some(p.approach().into()),
                });
                flanks.push(f);
            }
            Err(e) => misses.push(AnalyticMiss {
                index,
                sphere: p.sphere,
                reason: AnalyticMissReason::Kinematics(e),
            }),
        }
    }
    (touches, misses, flanks)
}

/// Tip errors of a calibrated model over a set of points (paper §5, "1,000 points").
///
/// Every requested point is counted once: evaluated, out of the true machine's reach, or a
/// failure of the identified model. The maximum and RMS are over the evaluated points and
/// absent when there are none.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Verification {
    /// Points requested.
    pub requested: usize,
    /// Points evaluated.
    pub points: usize,
    /// Points the true machine cannot reach (not evaluated).
    pub unreachable: usize,
    /// Points the true machine reaches where the identified model has no forward solution:
    /// the model fails there, so its error is unknown (and unbounded).
    pub model_failures: usize,
    /// Largest tip error over the evaluated points (m); `None` when none was evaluated.
    pub max_error: Option<f64>,
    /// RMS tip error over the evaluated points (m); `None` when none was evaluated.
    pub rms_error: Option<f64>,
    /// Per evaluated point: (true tip, error vector = identified − true), in m.
    pub errors: Vec<([f64; 3], [f64; 3])>,
}

impl Verification {
    /// Whether every point the true machine reaches was evaluated (no model failure) and
    /// there was at least one: only then is the maximum the maximum over the volume.
    #[must_use]
    pub fn complete(&self) -> bool {
        self.points > 0 && self.model_failures == 0
    }
}

/// For every point: the true machine's encoder reading (no noise), mapped through the
/// identified model's forward kinematics, compared with the true tip.
#[must_use]
pub fn verify(truth: &Params, identified: &Params, points: &[Vector3<f64>]) -> Verification {
    let mut v = Verification {
        requested: points.len(),
        points: 0,
        unreachable: 0,
        model_failures: 0,
        max_error: None,
        rms_error: None,
        errors: Vec::with_capacity(points.len()),
    };
    let mut sum2 = 0.0;
    let mut max: f64 = 0.0;
    for p in points {
        let Ok(qm) = inverse(truth, p) else {
            v.unreachable += 1;
            continue;
        };
        match forward(identified, &qm) {
            Ok(x) if (x - p).norm().is_finite() => {
                let e = x - p;
                v.points += 1;
                max = max.max(e.norm());
                sum2 += e.norm_squared();
                v.errors.push(((*p).into(), e.into()));
            }
            _ => v.model_failures += 1,
        }
    }
    if v.points > 0 {
        v.max_error = Some(max);
        v.rms_error = Some((sum2 / v.points as f64).sqrt());
    }
    v
}
