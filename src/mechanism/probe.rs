//! The touch-trigger probe as the machine description gives it ([`ProbeSpec`]): which link is
//! the stylus ball, and the figures of a kinematic-resistive probe of the TP20 class — trigger
//! forces, stylus stiffnesses, three-lobed pre-travel variation, repeatability, latency and
//! overtravel — as plain numbers (SI), with the TP20 defaults and the ranges the loaders hold
//! them to.
//!
//! The seat law these figures parametrise is here too, as pure functions of them: the
//! stiffness and the trigger force along a contact normal, the directions the probe senses,
//! the mean pre-travel and its band. The URDF loader needs it to refuse, at load time, a probe
//! whose lobing or scatter reaches past its smallest pre-travel (it cannot see
//! [`crate::probe`], whose `ProbeModel` is the probe in a run, built from this). The law, its
//! derivation from the seat's levers and its figures: docs/probe.md.
//!
//! With `n` the unit contact normal (from the artifact to the ball centre) in the probe frame
//! (the stylus hangs along −z), φ its angle from +z and θ its azimuth:
//! `k(n) = 1/(sin²φ/k_lat + cos²φ/k_ax)`, `F(n) = 1/(sinφ/F_lat + cosφ/F_ax)` with the signed
//! `cos φ = n_z` (a pull along the stylus holds the seat shut; within `atan(F_lat/F_ax)` of
//! straight down it never opens), pre-travel `F(n)/k(n) + a·sinφ·cos 3(θ − θ0)`.

use nalgebra::Vector3;

/// Trigger forces of a TP20-class probe, either direction (N): its force modules go from
/// 0.055 N sideways (low force) to a few newtons along the stylus (extended force); the range
/// leaves room on both sides. The `[probe]` keys and the URDF's `<pcmm:probe>` are held to it.
pub const TRIGGER_FORCE_RANGE_N: (f64, f64) = (0.01, 10.0);
/// Stiffnesses of the seated stylus, either direction (N/mm): from a long thin stylus across
/// its axis (a 1 mm × 50 mm steel stem bends at ≈ 0.2 N/mm) to a short stiff one along its
/// axis (≈ 10⁴ N/mm), with room on both sides.
pub const STIFFNESS_RANGE_N_PER_MM: (f64, f64) = (0.1, 100_000.0);

/// The touch-trigger probe of a machine description (the URDF's `<pcmm:probe>`): plain
/// numbers, SI.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProbeSpec {
    /// Link of the stylus ball (with a sphere collision shape).
    pub ball: usize,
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
    /// Line of the element in the source (for messages; 0 when not known).
    pub line: usize,
}

impl ProbeSpec {
    /// A TP20-class probe with a 10 mm stylus and a ball of `ball_radius` (m) on link `ball`.
    #[must_use]
    pub fn tp20(ball: usize, ball_radius: f64) -> Self {
        Self {
            ball,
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
            line: 0,
        }
    }

    /// `sin φ`, `cos φ` (signed: `n_z`, > 0 for a push into the probe) and θ of the contact
    /// normal `n` (unit) in the probe frame: the stylus hangs along −z, its axis is z.
    fn angles(n: &Vector3<f64>) -> (f64, f64, f64) {
        let s = (n.x * n.x + n.y * n.y).sqrt().min(1.0);
        (s, n.z.clamp(-1.0, 1.0), n.y.atan2(n.x))
    }

    /// Stiffness of the seated stylus along the contact normal `n` (N/m).
    #[must_use]
    pub fn stiffness(&self, n: &Vector3<f64>) -> f64 {
        let (s, c, _) = Self::angles(n);
        1.0 / (s * s / self.stiffness_lateral + c * c / self.stiffness_axial)
    }

    /// Force that opens the seat for a contact along `n` (N), without lobing: infinite for a
    /// pull so close to the stylus axis that the seat never opens (module doc).
    #[must_use]
    pub fn trigger_force(&self, n: &Vector3<f64>) -> f64 {
        let (s, c, _) = Self::angles(n);
        let opening = s / self.trigger_force_lateral + c / self.trigger_force_axial;
        if opening > 0.0 {
            1.0 / opening
        } else {
            f64::INFINITY
        }
    }

    /// Whether the probe senses a contact along `n`: its seat opens at no more than the larger
    /// of the lateral and axial trigger forces (every push does; a pull within
    /// 2·atan(F_lat/F_ax) of straight down does not).
    #[must_use]
    pub fn senses(&self, n: &Vector3<f64>) -> bool {
        let most = self.trigger_force_lateral.max(self.trigger_force_axial);
        self.trigger_force(n) <= most * (1.0 + 1e-12)
    }

    /// Half-angle about straight down (−z) of the cone of contacts the probe does not sense:
    /// `2·atan(min(F_lat, F_ax)/F_ax)` (rad), where the trigger force reaches the larger of
    /// the two (from `sin a/F_lat − cos a/F_ax = 1/max(F_lat, F_ax)` with `t = tan(a/2)`).
    #[must_use]
    pub fn unsensed_half_angle(&self) -> f64 {
        let (fl, fa) = (self.trigger_force_lateral, self.trigger_force_axial);
        2.0 * (fl.min(fa) / fa).atan()
    }

    /// Mean pre-travel along `n`: the overlap at which the probe triggers (m); infinite where
    /// the seat never opens.
    #[must_use]
    pub fn pretravel(&self, n: &Vector3<f64>) -> f64 {
        let (s, _, theta) = Self::angles(n);
        self.trigger_force(n) / self.stiffness(n)
            + self.lobing * s * (3.0 * (theta - self.lobing_phase)).cos()
    }

    /// The band of pre-travels over the directions the probe senses, widened by `sigmas`
    /// standard deviations of repeatability (m): every trigger's overlap lies in it. (F/k is
    /// not monotone in φ: with these laws it dips between the axis and the side and rises
    /// towards the unsensed cone below; the band is found over φ.)
    #[must_use]
    pub fn pretravel_band(&self, sigmas: f64) -> (f64, f64) {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        let steps = 4000;
        // The edge of the unsensed cone, where F/k is steepest, exactly; then samples.
        let edge = std::f64::consts::PI - self.unsensed_half_angle();
        let phis =
            std::iter::once(edge).chain((0..=steps).map(|i| std::f64::consts::PI * i as f64 / steps as f64));
        for phi in phis {
            let n = Vector3::new(phi.sin(), 0.0, phi.cos());
            if !self.senses(&n) {
                continue;
            }
            let base = self.trigger_force(&n) / self.stiffness(&n);
            lo = lo.min(base - self.lobing * phi.sin());
            hi = hi.max(base + self.lobing * phi.sin());
        }
        // Sampling at 0.045° resolves the smooth extremes to far below a nanometre (the rise to
        // the cone's edge ends at the edge, evaluated exactly); widen by a hundredth of the
        // lobing and repeatability for the rest.
        let widen = sigmas * self.repeatability + 0.01 * self.lobing;
        ((lo - widen).max(0.0), hi + widen)
    }

    /// Why the repeatability does not fit the pre-travel, if it does not: when three σ of
    /// scatter reach past the smallest pre-travel (with its lobes), more than one trigger in a
    /// thousand would come before the contact (those latch at its onset) and the force at the
    /// others would stray by up to k·3σ from the trigger force (a 1e5 N/mm stylus with
    /// 0.175 µm: ~50 N). The URDF's TP20-class probe: 0.525 µm against 0.715 µm. The message
    /// names the figures.
    #[must_use]
    pub fn scatter_problem(&self) -> Option<String> {
        let least = self.pretravel_band(0.0).0;
        let three = 3.0 * self.repeatability;
        (three > 0.0 && three >= least).then(|| {
            format!(
                "three σ of the repeatability ({:.3} µm) reach past the smallest pre-travel ({:.4} µm, trigger force over stylus stiffness, less the lobing): triggers would come before the contact; lower repeatability_sigma_um or the stylus stiffness",
                three * 1e6,
                least * 1e6
            )
        })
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
        let p = ProbeSpec {
            lobing: 0.0,
            ..ProbeSpec::tp20(0, 1e-3)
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
        let l = ProbeSpec::tp20(0, 1e-3);
        assert!((l.pretravel(&side) - p.pretravel(&side) - 0.5e-6).abs() < 1e-15);
        let at = |deg: f64| {
            let t = deg.to_radians();
            l.pretravel(&Vector3::new(t.cos(), t.sin(), 0.0))
        };
        assert!((at(60.0) - (p.pretravel(&side) - 0.5e-6)).abs() < 1e-15);
        assert!((at(120.0) - at(0.0)).abs() < 1e-15 && (at(240.0) - at(0.0)).abs() < 1e-15);
        assert_eq!(l.pretravel(&up), p.pretravel(&up));
        // The band holds every direction the probe senses, on both halves of the sphere.
        let (lo, hi) = l.pretravel_band(0.0);
        let (mut below, mut unsensed) = (0, 0);
        for i in 0..2000 {
            let t = i as f64 * 0.01;
            let n = Vector3::new(t.sin() * (7.0 * t).cos(), t.sin() * (7.0 * t).sin(), t.cos()).normalize();
            if !l.senses(&n) {
                unsensed += 1;
                continue;
            }
            below += usize::from(n.z < 0.0);
            let v = l.pretravel(&n);
            assert!(v >= lo - 1e-18 && v <= hi + 1e-18, "{v} outside [{lo}, {hi}]");
        }
        assert!(below > 500 && unsensed > 0, "{below} {unsensed}");
    }

    /// A contact on the lower half of a sphere (normal n_z < 0) pulls the stylus along its axis
    /// out of its seat: the pull adds to the preload that holds the seat shut instead of
    /// lifting it, so the seat opens later than for the mirrored contact on the upper half.
    /// By hand for the TP20 values (0.055 N and 0.65 N, 30 N/mm and 300 N/mm), 30° below the
    /// equator (sin φ = √3/2, n_z = −1/2):
    ///   F = 1/(0.866025/0.055 − 0.5/0.65) = 1/(15.745916 − 0.769231) = 0.0667704 N,
    ///   k = 1/(0.75/30e3 + 0.25/300e3) = 38 709.68 N/m, pre-travel F/k = 1.724903 µm;
    /// mirrored 30° above the equator: F = 1/(15.745916 + 0.769231) = 0.0605505 N, 1.564221 µm.
    /// Within 2·atan(F_lat/F_ax) = 9.673° of straight down the seat would take more than the
    /// axial trigger force (and within atan(F_lat/F_ax) = 4.837° it never opens): not sensed.
    #[test]
    fn a_pull_along_the_stylus_holds_the_seat_shut() {
        let p = ProbeSpec {
            lobing: 0.0,
            ..ProbeSpec::tp20(0, 1e-3)
        };
        let (s, c) = (3f64.sqrt() / 2.0, 0.5);
        let below = Vector3::new(s, 0.0, -c);
        let above = Vector3::new(s, 0.0, c);
        assert!(
            (p.trigger_force(&below) - 0.066_770_447).abs() < 1e-9,
            "{}",
            p.trigger_force(&below)
        );
        assert!(
            (p.trigger_force(&above) - 0.060_550_475).abs() < 1e-9,
            "{}",
            p.trigger_force(&above)
        );
        assert_eq!(p.stiffness(&below), p.stiffness(&above));
        assert!(
            (p.pretravel(&below) - 1.724_903e-6).abs() < 1e-12,
            "{}",
            p.pretravel(&below)
        );
        assert!(
            (p.pretravel(&above) - 1.564_221e-6).abs() < 1e-12,
            "{}",
            p.pretravel(&above)
        );
        // Sideways and along the axis the law is the one of the upper half.
        assert!((p.trigger_force(&Vector3::x()) - 0.055).abs() < 1e-15);
        assert!((p.trigger_force(&Vector3::z()) - 0.65).abs() < 1e-15);
        // The cone around straight down that the probe does not sense.
        let from_down = |deg: f64| {
            let a = deg.to_radians();
            Vector3::new(a.sin(), 0.0, -a.cos())
        };
        let edge = 2.0 * (0.055f64 / 0.65).atan().to_degrees();
        assert!((edge - 9.673).abs() < 1e-3);
        assert!(p.senses(&from_down(edge + 0.01)) && !p.senses(&from_down(edge - 0.01)));
        assert!((p.trigger_force(&from_down(edge + 1e-7)) - 0.65).abs() < 1e-6);
        assert_eq!(p.trigger_force(&-Vector3::z()), f64::INFINITY);
        assert_eq!(p.trigger_force(&from_down(4.8)), f64::INFINITY);
        assert!(p.trigger_force(&from_down(4.9)).is_finite());
        assert_eq!(p.pretravel(&from_down(4.0)), f64::INFINITY);
        // Between the two cones the seat would open, at 19.2 N for 5° (not a touch to make).
        let f5 = 1.0 / (5f64.to_radians().sin() / 0.055 - 5f64.to_radians().cos() / 0.65);
        assert!((p.trigger_force(&from_down(5.0)) - f5).abs() < 1e-9 && (f5 - 19.215).abs() < 1e-3);
        assert!(!p.senses(&from_down(5.0)));
        assert!(p.senses(&Vector3::z()) && p.senses(&Vector3::x()) && p.senses(&above) && p.senses(&below));
        // The band covers the sensed lower half too: up to 0.65 N over the near-axial
        // stiffness at the cone's edge (2.73 µm; the upper half's largest is 0.65/300 N/mm).
        let (lo, hi) = p.pretravel_band(0.0);
        let a = edge.to_radians();
        let k_edge = 1.0 / (a.sin().powi(2) / 30e3 + a.cos().powi(2) / 300e3);
        assert!((hi - 0.65 / k_edge).abs() < 2e-11, "{hi} vs {}", 0.65 / k_edge);
        assert!(lo > 0.0 && lo < p.pretravel(&Vector3::x()));
    }
}
