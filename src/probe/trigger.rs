//! The trigger draw: where in a recorded contact phase the probe's seat opens for one draw of
//! its scatter, and the state interpolated there. Pure: samples and the probe's figures in,
//! the trigger out (the encoders are latched on it by the cycle, which holds the motion).

use rand::Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

use super::model::ProbeModel;

/// The state at one fine step of an approach in contact.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Sample {
    /// Time (s).
    pub time: f64,
    /// Overlap of the undeflected ball with the artifact: the stylus deflection (m).
    pub overlap: f64,
    /// Contact normal, from the artifact to the ball.
    pub normal: [f64; 3],
    /// The rigid ball centre (m).
    pub tip: [f64; 3],
    /// Contact point on the artifact (m).
    pub contact: [f64; 3],
    /// Nut minus carriage along each screw (m).
    pub flank: [f64; 3],
    /// Axial force of each carriage on its nut (N, + outward), over the step.
    pub screw_force: [f64; 3],
}

/// The trigger of one draw: the instant the seat opens and the state there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Trigger {
    /// The trigger instant (s).
    pub time: f64,
    /// The deflection at the trigger (m).
    pub deflection: f64,
    /// The rigid ball centre at the trigger (m).
    pub tip: [f64; 3],
    /// The contact point on the artifact (m).
    pub contact: [f64; 3],
    /// Nut − carriage along each screw at the trigger (m).
    pub flank: [f64; 3],
    /// Nut loads over the step of the trigger (N).
    pub screw_force: [f64; 3],
}

/// One standard normal draw of the trigger scatter per planned point, in plan order, whether
/// the point was touched or not (so that one miss does not shift the others' draws).
pub fn scatter_draws(rng: &mut impl Rng, points: usize) -> Vec<f64> {
    (0..points).map(|_| StandardNormal.sample(rng)).collect()
}

impl ProbeModel {
    /// The deflection (m) at which the seat opens for draw `z` (standard normal) of the
    /// scatter around the mean pre-travel `pretravel` (m). The seat cannot open before the
    /// contact: a draw that would put the trigger at a negative deflection (a very stiff
    /// stylus, pre-travel below σ) triggers at the contact's onset.
    #[must_use]
    pub fn trigger_deflection(&self, pretravel: f64, z: f64) -> f64 {
        (pretravel + self.spec.repeatability * z).max(0.0)
    }

    /// The trigger in the contact phase `samples` (in time order, the first one just before
    /// the contact) for draw `z` of the scatter around `pretravel` (m): the instant where the
    /// recorded deflection reaches [`ProbeModel::trigger_deflection`] (linear within the step),
    /// the state interpolated there. A deflection past the recorded phase latches at its end.
    /// `None` for an empty phase.
    #[must_use]
    pub fn trigger(&self, samples: &[Sample], pretravel: f64, z: f64) -> Option<Trigger> {
        trigger_at(samples, self.trigger_deflection(pretravel, z))
    }
}

/// The trigger at deflection `threshold` (m) in `samples` ([`ProbeModel::trigger`]).
#[must_use]
pub fn trigger_at(s: &[Sample], threshold: f64) -> Option<Trigger> {
    let first = *s.first()?;
    let k = s
        .iter()
        .position(|x| x.overlap >= threshold)
        .unwrap_or(s.len() - 1);
    let (a, b, f) = if k == 0 {
        (first, first, 0.0)
    } else {
        let (a, b) = (s[k - 1], s[k]);
        let f = if b.overlap > a.overlap {
            ((threshold - a.overlap) / (b.overlap - a.overlap)).clamp(0.0, 1.0)
        } else {
            1.0
        };
        (a, b, f)
    };
    let l = |x: f64, y: f64| x + (y - x) * f;
    let l3 = |x: [f64; 3], y: [f64; 3]| std::array::from_fn(|i| l(x[i], y[i]));
    Some(Trigger {
        time: l(a.time, b.time),
        deflection: l(a.overlap, b.overlap),
        tip: l3(a.tip, b.tip),
        contact: l3(a.contact, b.contact),
        flank: l3(a.flank, b.flank),
        screw_force: b.screw_force,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mechanism::ProbeSpec;

    fn sample(time: f64, overlap: f64) -> Sample {
        Sample {
            time,
            overlap,
            normal: [0.0, 0.0, 1.0],
            tip: [0.0, 0.0, -overlap],
            contact: [0.0; 3],
            flank: [0.0; 3],
            screw_force: [time; 3],
        }
    }

    #[test]
    fn the_trigger_interpolates_the_drawn_deflection_within_its_step() {
        let s = [sample(0.0, -1e-6), sample(1.0, 1e-6), sample(2.0, 3e-6)];
        let t = trigger_at(&s, 2e-6).unwrap();
        assert!((t.time - 1.5).abs() < 1e-12 && (t.deflection - 2e-6).abs() < 1e-18);
        assert!((t.tip[2] + 2e-6).abs() < 1e-18);
        assert_eq!(t.screw_force, [2.0; 3]);
        // Past the recorded phase: its end; before it: its start.
        assert_eq!(trigger_at(&s, 1.0).unwrap().time, 2.0);
        assert_eq!(trigger_at(&s, -1.0).unwrap().time, 0.0);
        assert_eq!(trigger_at(&[], 0.0), None);
    }

    #[test]
    fn a_draw_below_the_contact_triggers_at_its_onset() {
        let p = ProbeModel::new(ProbeSpec::tp20(0, 1e-3));
        let sigma = p.spec.repeatability;
        assert!(sigma > 0.0);
        assert_eq!(p.trigger_deflection(1e-6, 2.0), 1e-6 + 2.0 * sigma);
        assert_eq!(p.trigger_deflection(sigma, -3.0), 0.0);
    }
}
