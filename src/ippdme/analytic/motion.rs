//! A straight move of the commanded tip: its trapezoidal profile along the path (pure).

use nalgebra::Vector3;

use crate::ippdme::machine::Motion;
use crate::twin::Trapezoid;

/// How a segment ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum End {
    /// It ran to its end.
    Done,
    /// Stopped by the abort flag at path position `at` (m).
    Aborted {
        /// Where the path stopped (m from the start).
        at: f64,
    },
    /// The probe triggered at path position `s` (m) at path speed `v` (m/s).
    Triggered {
        /// Path position of the trigger (m).
        s: f64,
        /// Path speed then (m/s).
        v: f64,
    },
}

/// The commanded straight line from `start` to `start + length·dir` with its profile.
#[derive(Debug, Clone, Copy)]
pub(super) struct Segment {
    start: Vector3<f64>,
    dir: Vector3<f64>,
    /// Path length (m).
    pub length: f64,
    /// Speed and acceleration.
    pub motion: Motion,
    profile: Trapezoid,
}

impl Segment {
    pub(super) fn new(from: Vector3<f64>, to: Vector3<f64>, motion: Motion) -> Self {
        let d = to - from;
        let length = d.norm();
        let dir = if length > 0.0 {
            d / length
        } else {
            Vector3::zeros()
        };
        Self {
            start: from,
            dir,
            length,
            motion,
            profile: Trapezoid::new(0.0, length, motion.speed, motion.accel),
        }
    }

    /// The point at path position `s` (m); exactly the end at `s = length`.
    pub(super) fn point(&self, s: f64) -> Vector3<f64> {
        if s >= self.length {
            self.end()
        } else {
            self.start + self.dir * s
        }
    }

    /// The end.
    pub(super) fn end(&self) -> Vector3<f64> {
        self.start + self.dir * self.length
    }

    /// Duration (s).
    pub(super) fn duration(&self) -> f64 {
        self.profile.duration()
    }

    /// Path position at time `t` (m).
    pub(super) fn distance(&self, t: f64) -> f64 {
        self.profile.position(t)
    }

    /// Path speed at time `t` (m/s).
    pub(super) fn speed(&self, t: f64) -> f64 {
        self.profile.velocity(t).abs()
    }

    /// The time in `[t0, t1]` at which the path reaches `s` (the profile is monotonic).
    pub(super) fn time_at(&self, s: f64, t0: f64, t1: f64) -> f64 {
        let (mut lo, mut hi) = (t0, t1);
        for _ in 0..80 {
            let mid = 0.5 * (lo + hi);
            if self.distance(mid) >= s {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        hi
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn profile_along_the_line_and_its_inverse() {
        let m = Motion {
            speed: 0.02,
            accel: 0.2,
        };
        let seg = Segment::new(Vector3::new(0.0, 0.0, 0.1), Vector3::new(0.03, 0.04, 0.1), m);
        assert!((seg.length - 0.05).abs() < 1e-15);
        // 0.1 s to reach 20 mm/s over 1 mm, 48 mm at speed: 2.4 s, 0.1 s down.
        assert!((seg.duration() - 2.6).abs() < 1e-12, "{}", seg.duration());
        assert_eq!(seg.point(seg.length), seg.end());
        assert!((seg.point(0.025) - Vector3::new(0.015, 0.02, 0.1)).norm() < 1e-15);
        let t = seg.time_at(0.025, 0.0, seg.duration());
        assert!((seg.distance(t) - 0.025).abs() < 1e-12);
        assert!((seg.speed(t) - 0.02).abs() < 1e-12);
        let still = Segment::new(seg.end(), seg.end(), m);
        assert_eq!(still.duration(), 0.0);
        assert_eq!(still.point(0.0), still.end());
    }
}
