//! The machine's poses on the twin's clock (the twin's observer).

use nalgebra::Isometry3;

use super::recorder::Recorder;
use crate::twin::{Twin, TwinObserver};

impl TwinObserver for Recorder {
    fn observe_step(&mut self, twin: &Twin) {
        if self.mech.is_none() || !twin.steps().is_multiple_of(self.twin_every) {
            return;
        }
        let n = twin.mechanism().links.len();
        let poses: Vec<Isometry3<f64>> = (0..n).map(|l| twin.link_pose(l)).collect();
        self.twin_rows.push((twin.time(), poses));
    }
}
