//! The move-report daemon of OnMoveReportE (§6.3.2.7): when a position report is due. Pure.
//!
//! A report is due when `Time` has passed since the last one or the tip has moved more than
//! `Dis` from it, and never sooner than [`MIN_INTERVAL`] after the last (at most 10 reports a
//! second). Time is the machine's simulated time, accumulated over its moves; reports are made
//! only while the machine moves (a daemon with neither `Time` nor `Dis` reports at the highest
//! rate), and once more where a move ends when the tip has moved since the last report.

use nalgebra::Vector3;

use super::command::Item;

/// The shortest time between two reports (s, simulated): at most 10 a second.
pub const MIN_INTERVAL: f64 = 0.1;

/// A running OnMoveReportE daemon.
#[derive(Debug, Clone, PartialEq)]
pub struct MoveDaemon {
    /// Its event tag (the number of `Ennnn`).
    pub tag: u16,
    /// Report after this time (s), at least [`MIN_INTERVAL`].
    pub time: Option<f64>,
    /// Report after this distance (m).
    pub dis: Option<f64>,
    /// What each report carries.
    pub items: Vec<Item>,
    last_time: f64,
    last_position: Vector3<f64>,
}

impl MoveDaemon {
    /// A daemon started at simulated time `now` (s) with the tip at `position` (m).
    #[must_use]
    pub fn new(
        tag: u16,
        time: Option<f64>,
        dis: Option<f64>,
        items: Vec<Item>,
        now: f64,
        position: Vector3<f64>,
    ) -> Self {
        Self {
            tag,
            time: time.map(|t| t.max(MIN_INTERVAL)),
            dis,
            items,
            last_time: now,
            last_position: position,
        }
    }

    /// Whether a report is due at time `now` (s) with the tip at `position` (m), during a move.
    #[must_use]
    pub fn due(&self, now: f64, position: &Vector3<f64>) -> bool {
        let dt = now - self.last_time;
        if dt < MIN_INTERVAL - 1e-12 {
            return false;
        }
        let moved = (position - self.last_position).norm();
        match (self.time, self.dis) {
            (None, None) => moved > 0.0,
            (t, d) => t.is_some_and(|t| dt >= t - 1e-12) || d.is_some_and(|d| moved > d),
        }
    }

    /// Whether a move that ended at `position` needs a last report (the tip moved since the
    /// last one).
    #[must_use]
    pub fn due_at_stop(&self, position: &Vector3<f64>) -> bool {
        (position - self.last_position).norm() > 0.0
    }

    /// Note a report made at `now` with the tip at `position`.
    pub fn reported(&mut self, now: f64, position: Vector3<f64>) {
        self.last_time = now;
        self.last_position = position;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn time_distance_and_the_rate_limit() {
        let p0 = Vector3::zeros();
        let mut d = MoveDaemon::new(1, Some(0.5), Some(1e-3), vec![Item::X], 0.0, p0);
        // Moving 0.5 mm in 0.3 s: not due; 1.2 mm: due by distance.
        assert!(!d.due(0.3, &Vector3::new(0.5e-3, 0.0, 0.0)));
        assert!(d.due(0.3, &Vector3::new(1.2e-3, 0.0, 0.0)));
        // Far moved but only 50 ms after the last report: the rate limit.
        assert!(!d.due(0.05, &Vector3::new(0.1, 0.0, 0.0)));
        // By time alone.
        assert!(d.due(0.5, &Vector3::new(1e-4, 0.0, 0.0)));
        d.reported(0.5, Vector3::new(1e-4, 0.0, 0.0));
        assert!(!d.due(0.9, &Vector3::new(2e-4, 0.0, 0.0)));
        assert!(d.due(1.0, &Vector3::new(2e-4, 0.0, 0.0)));
        assert!(d.due_at_stop(&Vector3::new(2e-4, 0.0, 0.0)));
        assert!(!d.due_at_stop(&Vector3::new(1e-4, 0.0, 0.0)));
        // Time below the minimum is raised to it.
        let fast = MoveDaemon::new(2, Some(0.01), None, vec![Item::X], 0.0, p0);
        assert_eq!(fast.time, Some(MIN_INTERVAL));
        assert!(!fast.due(0.05, &Vector3::new(1.0, 0.0, 0.0)));
        assert!(fast.due(0.1, &Vector3::new(1.0, 0.0, 0.0)));
        // Neither: every 0.1 s while moving.
        let any = MoveDaemon::new(3, None, None, vec![Item::X], 0.0, p0);
        assert!(!any.due(0.2, &p0));
        assert!(any.due(0.1, &Vector3::new(1e-6, 0.0, 0.0)));
    }
}
