//! Cases, touches and verification of a run (the runner's observer).

use nalgebra::Vector3;

use super::draw::{magnification, ramp, slug, v3};
use super::recorder::Recorder;
use crate::identify::IdentifyObserver;
use crate::plan::PlannedPoint;
use crate::run::{CaseOutcome, RunObserver};
use crate::scenario::{Case, Scenario};
use crate::source::Miss;

impl RunObserver for Recorder {
    fn case_started(&mut self, _index: usize, case: &Case, scenario: &Scenario) {
        self.case_slug = slug(&case.name);
        self.truth = Some(scenario.true_model());
        self.event(
            "INFO",
            format!("case `{}`: {} unknowns", case.name, case.unknowns.len()),
        );
    }

    fn touches(
        &mut self,
        _index: usize,
        planned: &[PlannedPoint],
        touches: &[crate::identify::Touch],
        misses: &[Miss],
    ) {
        let base = format!("cases/{}", self.case_slug);
        let mut path: Vec<[f32; 3]> = Vec::new();
        let mut ti = touches.iter();
        for (i, p) in planned.iter().enumerate() {
            if let Some(m) = misses.iter().find(|m| m.index == i) {
                self.event(
                    "WARN",
                    format!("touch {i} on sphere {} missed: {}", m.sphere + 1, m.reason),
                );
                continue;
            }
            let Some(t) = ti.next() else { break };
            self.rec.set_time_sequence("touch", self.touch);
            // Approach from 2 mm outside along the normal, then the contact.
            let pre = p.tip + p.normal * 0.002;
            path.push(v3(&pre));
            path.push(v3(&p.tip));
            path.push(v3(&pre));
            if let Some((m, vl)) = &self.mech {
                let truth = self.truth.as_ref().map_or(vl.params, |t| t.params);
                let qv = [t.q[0] + truth.dq[0], t.q[1] + truth.dq[1], t.q[2] + truth.dq[2]];
                let poses = m.analytic_poses(vl, &qv, &p.tip);
                self.log_poses(&poses);
            }
            let _ = self.rec.log(
                format!("{base}/trigger"),
                &rerun::Points3D::new([v3(&p.tip)])
                    .with_radii([0.0015f32])
                    .with_labels([format!("#{i}")]),
            );
            self.event(
                "DEBUG",
                format!(
                    "trigger #{i} on sphere {}: q = {:.4} {:.4} {:.4} mm",
                    p.sphere + 1,
                    t.q[0] * 1e3,
                    t.q[1] * 1e3,
                    t.q[2] * 1e3
                ),
            );
            self.touch += 1;
        }
        let _ = self.rec.log_static(
            format!("{base}/probe_path"),
            &rerun::LineStrips3D::new([path]).with_radii([0.0003f32]),
        );
    }

    fn lab_day(&mut self, lab: &crate::lab::LabOutcome, cases: &[CaseOutcome], scenario: &Scenario) {
        if let Err(e) = self.log_lab(scenario, lab, cases) {
            self.event("WARN", format!("the lab day is not logged: {e}"));
        }
    }

    fn identify_observer(&mut self) -> Option<&mut dyn IdentifyObserver> {
        Some(self)
    }

    fn case_finished(&mut self, _index: usize, o: &CaseOutcome, _scenario: &Scenario) {
        let base = format!("cases/{}", self.case_slug);
        self.log_locations(&o.case.name, &o.locations);
        // All triggers of the case, coloured by |residual| (relative to the largest).
        if let Some(f) = &o.identification.residuals {
            let fmax = f.amax().max(f64::MIN_POSITIVE);
            let pts: Vec<[f32; 3]> = o
                .planned
                .iter()
                .enumerate()
                .filter(|(i, _)| !o.misses.iter().any(|m| m.index == *i))
                .map(|(_, p)| v3(&p.tip))
                .collect();
            let colors: Vec<rerun::Color> = f.iter().map(|r| ramp(r.abs() / fmax)).collect();
            let labels: Vec<String> = f
                .iter()
                .enumerate()
                .map(|(i, r)| format!("#{i} f={:.2e} mm²", r * 1e6))
                .collect();
            let _ = self.rec.log_static(
                format!("{base}/triggers_by_residual"),
                &rerun::Points3D::new(pts)
                    .with_colors(colors)
                    .with_labels(labels)
                    .with_radii([0.001f32]),
            );
        }
        if let Some((v, max_error, rms_error)) = o
            .verification
            .as_ref()
            .and_then(|v| Some((v, v.max_error?, v.rms_error?)))
        {
            let vmax = max_error.max(f64::MIN_POSITIVE);
            let mag = magnification(max_error);
            let pts: Vec<[f32; 3]> = v
                .errors
                .iter()
                .map(|(p, _)| [p[0] as f32, p[1] as f32, p[2] as f32])
                .collect();
            let colors: Vec<rerun::Color> = v
                .errors
                .iter()
                .map(|(_, e)| ramp(Vector3::from(*e).norm() / vmax))
                .collect();
            let vecs: Vec<[f32; 3]> = v
                .errors
                .iter()
                .map(|(_, e)| [(e[0] * mag) as f32, (e[1] * mag) as f32, (e[2] * mag) as f32])
                .collect();
            let _ = self.rec.log_static(
                format!("{base}/verification/points"),
                &rerun::Points3D::new(pts.clone())
                    .with_colors(colors.clone())
                    .with_radii([0.0008f32]),
            );
            let _ = self.rec.log_static(
                format!("{base}/verification/errors_x{}", mag as i64),
                &rerun::Arrows3D::from_vectors(vecs)
                    .with_origins(pts)
                    .with_colors(colors),
            );
            self.event(
                "INFO",
                format!(
                    "case `{}`: verification max {:.3} µm, RMS {:.3} µm over {} points, {} model failure(s) (arrows ×{})",
                    o.case.name,
                    max_error * 1e6,
                    rms_error * 1e6,
                    v.points,
                    v.model_failures,
                    mag
                ),
            );
        }
    }
}
