//! The touch-trigger probe: a kinematic-resistive probe of the TP20 class.
//!
//! The stylus sits on three ball–cylinder contacts under a spring; it triggers when the
//! contact force opens one of them. Before that the stylus deflects elastically: a contact
//! along the unit normal `n` (from the artifact to the ball centre) meets the stiffness
//! `k(n) = 1/(sin²φ/k_lat + cos²φ/k_ax)`, φ the angle between `n` and the stylus axis, so the
//! force is `k(n)·s` for an overlap `s` of the undeflected ball with the artifact. The seat
//! opens at `F(n) = 1/(sinφ/F_lat + |cosφ|/F_ax)` (tipping about a seat for a lateral force,
//! lifting for an axial one, linear in between), which gives the pre-travel `F(n)/k(n)`; the
//! three seats add a three-lobed variation `a·sinφ·cos 3(θ − θ0)` (θ the azimuth of `n`), and
//! each trigger scatters with the probe's repeatability σ. After the trigger the stylus is off
//! its seat and the force only rises slowly (`overtravel_stiffness`) up to the allowance.
//!
//! Defaults ([`ProbeModel::tp20`]): standard force module figures (0.055 N lateral, 0.65 N
//! axial), a 10 mm steel stylus (≈ 30 N/mm lateral), ±0.5 µm lobing, 0.35 µm 2σ
//! repeatability; see docs/probe.md. Units SI.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// Trigger forces of a TP20-class probe, either direction (N): its force modules go from
/// 0.055 N sideways (low force) to a few newtons along the stylus (extended force); the range
/// leaves room on both sides. The `[probe]` keys and the URDF's `<pcmm:probe>` are held to it.
pub const TRIGGER_FORCE_RANGE_N: (f64, f64) = (0.01, 10.0);
/// Stiffnesses of the seated stylus, either direction (N/mm): from a long thin stylus across
/// its axis (a 1 mm × 50 mm steel stem bends at ≈ 0.2 N/mm) to a short stiff one along its
/// axis (≈ 10⁴ N/mm), with room on both sides.
pub const STIFFNESS_RANGE_N_PER_MM: (f64, f64) = (0.1, 100_000.0);

/// Parameters of the probe.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ProbeModel {
    /// Radius of the stylus ball (m).
    pub ball_radius: f64,
    /// Force that opens the seat for a contact across the stylus (N).
    pub trigger_force_lateral: f64,
    /// The same along the stylus (N).
    pub trigger_force_axial: f64,
    /// Stiffness of the seated stylus across its axis (N/m).
    pub stiffness_lateral: f64,
    /// The same along its axis (N/m).
    pub stiffness_axial: f64,
    /// Amplitude of the three-lobed pre-travel variation (m).
    pub lobing: f64,
    /// Azimuth of its first maximum in the probe frame (rad).
    pub lobing_phase: f64,
    /// Standard deviation of the trigger point along the contact normal (m).
    pub repeatability: f64,
    /// Time from the trigger to the latch of the encoders (s).
    pub latency: f64,
    /// Largest deflection the stylus allows after the trigger (m).
    pub overtravel: f64,
    /// Force rise per metre of deflection after the trigger, off the seat (N/m).
    pub overtravel_stiffness: f64,
}

impl ProbeModel {
    /// A TP20-class probe with a 10 mm stylus and a ball of `ball_radius` (m).
    #[must_use]
    pub fn tp20(ball_radius: f64) -> Self {
        Self {
            ball_radius,
            trigger_force_lateral: 0.055,
            trigger_force_axial: 0.65,
            stiffness_lateral: 30e3,
            stiffness_axial: 300e3,
            lobing: 0.5e-6,
            lobing_phase: 0.0,
            repeatability: 0.175e-6,
            latency: 20e-6,
            overtravel: 2e-3,
            overtravel_stiffness: 100.0,
        }
    }

    /// `sin φ`, `|cos φ|` and θ of the contact normal `n` (unit) in the probe frame: the stylus
    /// hangs along −z, its axis is z.
    fn angles(n: &Vector3<f64>) -> (f64, f64, f64) {
        let s = (n.x * n.x + n.y * n.y).sqrt().min(1.0);
        (s, n.z.abs().min(1.0), n.y.atan2(n.x))
    }

    /// Stiffness of the seated stylus along the contact normal `n` (N/m).
    #[must_use]
    pub fn stiffness(&self, n: &Vector3<f64>) -> f64 {
        let (s, c, _) = Self::angles(n);
        1.0 / (s * s / self.stiffness_lateral + c * c / self.stiffness_axial)
    }

    /// Force that opens the seat for a contact along `n` (N), without lobing.
    #[must_use]
    pub fn trigger_force(&self, n: &Vector3<f64>) -> f64 {
        let (s, c, _) = Self::angles(n);
        1.0 / (s / self.trigger_force_lateral + c / self.trigger_force_axial)
    }

    /// Mean pre-travel along `n`: the overlap at which the probe triggers (m).
    #[must_use]
    pub fn pretravel(&self, n: &Vector3<f64>) -> f64 {
        let (s, _, theta) = Self::angles(n);
        self.trigger_force(n) / self.stiffness(n)
            + self.lobing * s * (3.0 * (theta - self.lobing_phase)).cos()
    }

    /// The band of pre-travels over all directions, widened by `sigmas` standard deviations of
    /// repeatability (m): every trigger's overlap lies in it. (F/k is not monotone in φ: with
    /// these laws it dips between the axis and the side; the band is found over φ.)
    #[must_use]
    pub fn pretravel_band(&self, sigmas: f64) -> (f64, f64) {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        let steps = 2000;
        for i in 0..=steps {
            let phi = std::f64::consts::FRAC_PI_2 * i as f64 / steps as f64;
            let n = Vector3::new(phi.sin(), 0.0, phi.cos());
            let base = self.trigger_force(&n) / self.stiffness(&n);
            lo = lo.min(base - self.lobing * phi.sin());
            hi = hi.max(base + self.lobing * phi.sin());
        }
        // Sampling at 0.045° resolves the smooth extremes to far below a nanometre; widen by
        // a hundredth of the lobing and repeatability for the rest.
        let widen = sigmas * self.repeatability + 0.01 * self.lobing;
        ((lo - widen).max(0.0), hi + widen)
    }

    /// Contact force (N, along `n`) at overlap `s` (m): elastic on the seat up to the trigger
    /// overlap `triggered_at`, then off the seat.
    #[must_use]
    pub fn contact_force(&self, n: &Vector3<f64>, s: f64, triggered_at: Option<f64>) -> f64 {
        if s <= 0.0 {
            return 0.0;
        }
        let k = self.stiffness(n);
        match triggered_at {
            Some(t) if s > t => k * t + self.overtravel_stiffness * (s - t),
            _ => k * s,
        }
    }

    /// Whether every value is finite and in its physical range.
    #[must_use]
    pub fn is_valid(&self) -> bool {
        let pos = |v: f64| v.is_finite() && v > 0.0;
        let nonneg = |v: f64| v.is_finite() && v >= 0.0;
        pos(self.ball_radius)
            && pos(self.trigger_force_lateral)
            && pos(self.trigger_force_axial)
            && pos(self.stiffness_lateral)
            && pos(self.stiffness_axial)
            && nonneg(self.lobing)
            && self.lobing_phase.is_finite()
            && nonneg(self.repeatability)
            && nonneg(self.latency)
            && pos(self.overtravel)
            && nonneg(self.overtravel_stiffness)
            // The lobes must not make the pre-travel vanish in any direction.
            && self.pretravel_band(0.0).0 > 0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pretravel_is_force_over_stiffness_with_three_lobes() {
        let p = ProbeModel {
            lobing: 0.0,
            ..ProbeModel::tp20(1e-3)
        };
        // Axial (a downward approach onto a sphere's pole): 0.65 N over 300 N/mm.
        let up = Vector3::z();
        assert!((p.pretravel(&up) - 0.65 / 300e3).abs() < 1e-15);
        assert!((p.stiffness(&up) - 300e3).abs() < 1e-6);
        // Lateral: 0.055 N over 30 N/mm.
        let side = Vector3::x();
        assert!((p.pretravel(&side) - 0.055 / 30e3).abs() < 1e-15);
        // In between, the seat law 1/(s/Fl + c/Fa) and the series stiffness.
        let n = Vector3::new(0.6, 0.0, 0.8);
        let f = 1.0 / (0.6 / 0.055 + 0.8 / 0.65);
        let k = 1.0 / (0.36 / 30e3 + 0.64 / 300e3);
        assert!((p.pretravel(&n) - f / k).abs() < 1e-15);
        // Lobing: three maxima around the stylus, none along it.
        let l = ProbeModel::tp20(1e-3);
        assert!((l.pretravel(&side) - p.pretravel(&side) - 0.5e-6).abs() < 1e-15);
        let at = |deg: f64| {
            let t = deg.to_radians();
            l.pretravel(&Vector3::new(t.cos(), t.sin(), 0.0))
        };
        assert!((at(60.0) - (p.pretravel(&side) - 0.5e-6)).abs() < 1e-15);
        assert!((at(120.0) - at(0.0)).abs() < 1e-15 && (at(240.0) - at(0.0)).abs() < 1e-15);
        assert_eq!(l.pretravel(&up), p.pretravel(&up));
        // The band holds every direction.
        let (lo, hi) = l.pretravel_band(0.0);
        for i in 0..200 {
            let t = i as f64 * 0.1;
            let n = Vector3::new(t.sin() * (0.7 * t).cos(), t.sin() * (0.7 * t).sin(), t.cos()).normalize();
            let v = l.pretravel(&n);
            assert!(v >= lo - 1e-18 && v <= hi + 1e-18, "{v} outside [{lo}, {hi}]");
        }
    }

    #[test]
    fn force_is_elastic_to_the_trigger_then_soft() {
        let p = ProbeModel::tp20(1e-3);
        let n = Vector3::z();
        assert_eq!(p.contact_force(&n, -1e-6, None), 0.0);
        assert!((p.contact_force(&n, 1e-6, None) - 0.3).abs() < 1e-12);
        let f = p.contact_force(&n, 11e-6, Some(1e-6));
        assert!((f - (0.3 + 100.0 * 10e-6)).abs() < 1e-12);
    }
}
