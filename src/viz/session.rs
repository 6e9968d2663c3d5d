//! An I++ DME session (the served machine's observer): the tip and its paths, each PtMeas,
//! errors and the server's log as events, on the session's clock (`session_time`); a physics
//! machine's twin logs its poses and the probe's contacts on `sim_time` besides
//! ([`Recorder::twin_recorder`]).
//!
//! Entities: `session/tip` (the reported tip at each move sample), `session/moves` (each Home
//! or GoTo's path), `session/probe_path` (each PtMeas's approach, search and retract),
//! `session/point` (the latest measured centre, labelled with its number) and `session/points`
//! (all so far), the carriages' poses of an analytic machine (its inverse kinematics of the
//! tip), `events`.

use nalgebra::Vector3;

use super::draw::v3;
use super::recorder::Recorder;
use crate::ippdme::{MachineError, PathKind, Probed, SessionObserver};
use crate::kinematics::inverse;

/// The timeline of a session: the machine's time summed over its moves (s).
pub const SESSION_TIME: &str = "session_time";

/// Rerun logging of an I++ DME session (see the module docs).
pub struct SessionRecorder {
    rec: Recorder,
    poses: bool,
    points: Vec<[f32; 3]>,
}

impl std::fmt::Debug for SessionRecorder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SessionRecorder")
            .field("points", &self.points.len())
            .finish_non_exhaustive()
    }
}

fn mm(p: &Vector3<f64>) -> String {
    format!("({:.6}, {:.6}, {:.6}) mm", p.x * 1e3, p.y * 1e3, p.z * 1e3)
}

impl SessionRecorder {
    /// Log the session to `rec` (the machine and artifacts already logged on it). With
    /// `carriage_poses` the machine's links are posed from the tip by the inverse kinematics
    /// of the drawn machine (for a machine without a twin, whose twin recorder poses them).
    #[must_use]
    pub fn new(rec: Recorder, carriage_poses: bool) -> Self {
        Self {
            rec,
            poses: carriage_poses,
            points: Vec::new(),
        }
    }

    /// The recording (to finish it).
    #[must_use]
    pub fn into_recorder(self) -> Recorder {
        self.rec
    }

    fn at(&self, clock: f64) {
        // The twin's clock is its own: a session entity is not placed on it.
        self.rec.rec.disable_timeline("sim_time");
        self.rec.rec.set_duration_secs(SESSION_TIME, clock);
    }
}

impl SessionObserver for SessionRecorder {
    fn command(&mut self, clock: f64, what: &str) {
        self.at(clock);
        self.rec.event("DEBUG", what);
    }

    fn sample(&mut self, clock: f64, position: &Vector3<f64>) {
        self.at(clock);
        let _ = self.rec.rec.log(
            "session/tip",
            &rerun::Points3D::new([v3(position)])
                .with_radii([0.0008f32])
                .with_colors([rerun::Color::from_rgb(80, 160, 255)]),
        );
        if self.poses
            && let Some((m, vl)) = &self.rec.mech
            && let Ok(q) = inverse(&vl.params, position)
        {
            let qv = [
                q[0] + vl.params.dq[0],
                q[1] + vl.params.dq[1],
                q[2] + vl.params.dq[2],
            ];
            let poses = m.analytic_poses(vl, &qv, position);
            self.rec.log_poses(&poses);
        }
    }

    fn path(&mut self, clock: f64, kind: PathKind, path: &[Vector3<f64>]) {
        self.at(clock);
        let (entity, colour) = match kind {
            PathKind::Move => ("session/moves", rerun::Color::from_rgb(120, 120, 255)),
            PathKind::Probe => ("session/probe_path", rerun::Color::from_rgb(255, 140, 0)),
        };
        let strip: Vec<[f32; 3]> = path.iter().map(v3).collect();
        let _ = self.rec.rec.log(
            entity,
            &rerun::LineStrips3D::new([strip])
                .with_radii([0.0003f32])
                .with_colors([colour]),
        );
    }

    fn measured(&mut self, clock: f64, index: usize, nominal: &Vector3<f64>, probed: &Probed) {
        self.at(clock);
        let c = v3(&probed.centre);
        self.points.push(c);
        let _ = self.rec.rec.log(
            "session/point",
            &rerun::Points3D::new([c])
                .with_radii([0.0012f32])
                .with_colors([rerun::Color::from_rgb(255, 40, 40)])
                .with_labels([format!("PtMeas #{index}")]),
        );
        let _ = self.rec.rec.log(
            "session/points",
            &rerun::Points3D::new(self.points.clone())
                .with_radii([0.0006f32])
                .with_colors([rerun::Color::from_rgb(255, 90, 60)]),
        );
        let d = probed.direction;
        self.rec.event(
            "INFO",
            format!(
                "PtMeas #{index}: centre {} (nominal {}), IJK ({:.6}, {:.6}, {:.6}), ER {:.6} mm",
                mm(&probed.centre),
                mm(nominal),
                d.x,
                d.y,
                d.z,
                probed.radius * 1e3
            ),
        );
    }

    fn failed(&mut self, clock: f64, what: &str, error: &MachineError) {
        self.at(clock);
        self.rec.event("ERROR", format!("{what}: {error}"));
    }

    fn note(&mut self, text: &str) {
        self.rec.event("INFO", text);
    }

    fn flush(&mut self) {
        let _ = self.rec.flush_twin();
        let _ = self.rec.rec.flush_blocking();
    }
}
