//! Servo drive model: a trapezoidal velocity profile per axis, followed exactly by the motor
//! (a stiff position servo: a rapier motor is a PD spring without integral action and droops
//! by micrometres under load, docs/rapier-facts.md, so the nut is prescribed kinematically),
//! a ball screw, and a quadrature encoder on the motor side: backlash is invisible to it, as
//! on the real machine.

/// A trapezoidal (or triangular) velocity profile from `p0` to `p1` (any unit `u`; speeds in
/// u/s, accelerations in u/s²).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Trapezoid {
    p0: f64,
    dir: f64,
    dist: f64,
    v: f64,
    a: f64,
    t_acc: f64,
    t_flat: f64,
}

impl Trapezoid {
    /// Profile from `p0` to `p1` with speed limit `vmax` and acceleration limit `amax` (> 0).
    #[must_use]
    pub fn new(p0: f64, p1: f64, vmax: f64, amax: f64) -> Self {
        let dist = (p1 - p0).abs();
        let dir = if p1 >= p0 { 1.0 } else { -1.0 };
        // Triangular when the speed limit is not reached.
        let v = vmax.min((dist * amax).sqrt());
        let t_acc = if amax > 0.0 { v / amax } else { 0.0 };
        let d_acc = 0.5 * amax * t_acc * t_acc;
        let t_flat = if v > 0.0 {
            (dist - 2.0 * d_acc).max(0.0) / v
        } else {
            0.0
        };
        Self {
            p0,
            dir,
            dist,
            v,
            a: amax,
            t_acc,
            t_flat,
        }
    }

    /// Acceleration of the profile (its limit, m/s² or counts/s²).
    #[must_use]
    pub fn accel(&self) -> f64 {
        self.a
    }

    /// Total duration (s).
    #[must_use]
    pub fn duration(&self) -> f64 {
        2.0 * self.t_acc + self.t_flat
    }

    /// Position at time `t` (s) from the start; exactly `p1` from the end on.
    #[must_use]
    pub fn position(&self, t: f64) -> f64 {
        let s = if t <= 0.0 {
            0.0
        } else if t < self.t_acc {
            0.5 * self.a * t * t
        } else if t < self.t_acc + self.t_flat {
            0.5 * self.a * self.t_acc * self.t_acc + self.v * (t - self.t_acc)
        } else if t < self.duration() {
            let td = self.duration() - t;
            self.dist - 0.5 * self.a * td * td
        } else {
            self.dist
        };
        self.p0 + self.dir * s
    }

    /// Velocity at time `t` (s).
    #[must_use]
    pub fn velocity(&self, t: f64) -> f64 {
        let v = if t <= 0.0 || t >= self.duration() {
            0.0
        } else if t < self.t_acc {
            self.a * t
        } else if t < self.t_acc + self.t_flat {
            self.v
        } else {
            self.a * (self.duration() - t)
        };
        self.dir * v
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn profile_reaches_the_target_within_limits() {
        for (p0, p1) in [(0.0, 1000.0), (500.0, -20.0), (3.0, 3.0), (0.0, 0.4)] {
            let t = Trapezoid::new(p0, p1, 200.0, 1000.0);
            assert_eq!(t.position(t.duration() + 1e-9), p1);
            assert_eq!(t.position(0.0), p0);
            let n = 2000;
            let mut prev = p0;
            for k in 1..=n {
                let tt = t.duration() * k as f64 / n as f64;
                let p = t.position(tt);
                let dt = t.duration() / n as f64;
                assert!((p - prev).abs() <= 200.0 * dt * (1.0 + 1e-9) + 1e-12);
                assert!(t.velocity(tt).abs() <= 200.0 + 1e-9);
                prev = p;
            }
        }
    }
}
