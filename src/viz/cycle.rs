//! The probing cycle on the twin: deflection, contacts, the measured trigger, misses (the
//! cycle's observer).

use nalgebra::Vector3;

use super::draw::v3;
use super::recorder::Recorder;
use crate::plan::PlannedPoint;
use crate::twin::Twin;

impl crate::cycle::CycleObserver for Recorder {
    fn point_started(&mut self, index: usize, point: &PlannedPoint, twin: &Twin) {
        self.rec.set_duration_secs("sim_time", twin.time());
        // Free of the artifacts between touches: no deflection.
        let _ = self.rec.log("probe/deflection_um", &rerun::Scalars::single(0.0));
        self.event(
            "DEBUG",
            format!(
                "to point #{index} on sphere {} (aim {:.3}, {:.3}, {:.3} mm)",
                point.sphere + 1,
                point.tip.x * 1e3,
                point.tip.y * 1e3,
                point.tip.z * 1e3
            ),
        );
    }

    fn triggered(&mut self, trace: &crate::cycle::TouchTrace, latched: &crate::cycle::Latched, twin: &Twin) {
        let Some(last) = trace.samples.last() else { return };
        // The deflection over the contact phase: the overlap of the undeflected ball with
        // the artifact, zero before the contact.
        for s in &trace.samples {
            self.rec.set_duration_secs("sim_time", s.time);
            let _ = self.rec.log(
                "probe/deflection_um",
                &rerun::Scalars::single(s.overlap.max(0.0) * 1e6),
            );
        }
        // The trigger that was measured: the latch of the first repeat's draw (the one the
        // tables print), and its contact point; the normal of the step it falls in.
        let (time, deflection) = (latched.time, latched.deflection);
        let (tip, contact) = (Vector3::from(latched.tip), Vector3::from(latched.contact));
        let at = trace
            .samples
            .iter()
            .find(|s| s.overlap >= deflection)
            .unwrap_or(last);
        self.rec.set_duration_secs("sim_time", time);
        self.contacts.push(v3(&contact));
        let _ = self.rec.log(
            "probe/contact",
            &rerun::Points3D::new([v3(&contact)])
                .with_radii([0.0005f32])
                .with_colors([rerun::Color::from_rgb(255, 200, 0)])
                .with_labels([format!("#{} contact", trace.index)]),
        );
        let _ = self.rec.log(
            "probe/contacts",
            &rerun::Points3D::new(self.contacts.clone())
                .with_radii([0.0003f32])
                .with_colors([rerun::Color::from_rgb(255, 140, 0)]),
        );
        let _ = self.rec.log(
            "probe/trigger",
            &rerun::Points3D::new([v3(&tip)])
                .with_radii([0.0012f32])
                .with_colors([rerun::Color::from_rgb(255, 40, 40)])
                .with_labels([format!("trigger #{}", trace.index)]),
        );
        let _ = self.rec.log(
            "probe/trigger_normal",
            &rerun::Arrows3D::from_vectors([v3(&(Vector3::from(at.normal) * 0.005))])
                .with_origins([v3(&contact)])
                .with_colors([rerun::Color::from_rgb(255, 40, 40)]),
        );
        self.event(
            "INFO",
            format!(
                "trigger #{} on sphere {} at t = {:.4} s: deflection {:.3} µm (pre-travel), overtravel {:.1} µm; contact at {:.3}, {:.3}, {:.3} mm",
                trace.index,
                trace.sphere + 1,
                time,
                deflection * 1e6,
                trace.max_overtravel * 1e6,
                contact.x * 1e3,
                contact.y * 1e3,
                contact.z * 1e3
            ),
        );
        let _ = twin;
    }

    fn missed(&mut self, miss: &crate::cycle::CycleMiss, twin: &Twin) {
        self.rec.set_duration_secs("sim_time", twin.time());
        self.event(
            "WARN",
            format!(
                "point #{} on sphere {}: {}",
                miss.index,
                miss.sphere + 1,
                miss.reason
            ),
        );
    }

    fn done(&mut self) {
        let _ = self.flush_twin();
    }
}
