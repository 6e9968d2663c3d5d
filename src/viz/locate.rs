//! The locations of a case's spheres before its plan (physics mode with `[cycle] locate`),
//! under `cases/<case>/locations/sphere<k>/` (k from 1), static, in the controller's frame
//! (where the location read them and the plan was then commanded; on an uncalibrated machine
//! not where the sphere truly is):
//!
//! - `touches`: the ball centres the controller read at the location's triggers (labels `#i`,
//!   0 the pole, with the radial residual about the fitted sphere);
//! - `believed`: the centre the location was planned on; `located`: the fitted centre;
//!   `shift`: the arrow from the one to the other (not magnified: a location shifts by
//!   millimetres), by which the plan's points were shifted;
//! - `shift_mm/{x,y,z}`, `max_residual_um`: the same figures as f64 scalars (3-D positions are
//!   f32), as results.json `cases[].locations[]` has them;
//!
//! and an event per sphere (its failure, when it was not located).
//!
//! The lab day's own measurements locate their spheres too: the qualification's reference
//! sphere under `lab/qualification/locations/sphere<k>/`, the ISO 10360-5 test's sphere under
//! `lab/probing/locations/sphere<k>/`, the same entities ([`lab_location_root`]).

use super::draw::{slug, v3};
use super::recorder::Recorder;
use crate::cycle::SphereLocation;

/// The entity root of the location of sphere `sphere` (0-based) in the case named `case`.
#[must_use]
pub fn location_root(case: &str, sphere: usize) -> String {
    format!("cases/{}/locations/sphere{}", slug(case), sphere + 1)
}

/// The lab day's measurements whose spheres are located: the qualification (on the reference
/// sphere) and the ISO 10360-5 probing test (on its sphere).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LabMeasurement {
    /// The stylus qualification.
    Qualification,
    /// The ISO 10360-5 probing test.
    Probing,
}

impl LabMeasurement {
    /// Its entity name under `lab/`: `qualification`, `probing`.
    #[must_use]
    pub fn slug(self) -> &'static str {
        match self {
            Self::Qualification => "qualification",
            Self::Probing => "probing",
        }
    }

    /// Its name in the event log.
    fn words(self) -> &'static str {
        match self {
            Self::Qualification => "lab day's qualification",
            Self::Probing => "lab day's ISO 10360-5 test",
        }
    }
}

/// The entity root of the location of sphere `sphere` (0-based) before the lab day's
/// measurement `m`: `lab/<qualification|probing>/locations/sphere<k>` (k from 1).
#[must_use]
pub fn lab_location_root(m: LabMeasurement, sphere: usize) -> String {
    format!("lab/{}/locations/sphere{}", m.slug(), sphere + 1)
}

impl Recorder {
    /// Log the locations `locations` of the case named `case` (see the module).
    pub(super) fn log_locations(&self, case: &str, locations: &[SphereLocation]) {
        self.log_locations_at(&format!("case `{case}`"), |k| location_root(case, k), locations);
    }

    /// Log the locations `locations` made before the lab day's measurement `m` (see the
    /// module).
    pub(super) fn log_lab_locations(&self, m: LabMeasurement, locations: &[SphereLocation]) {
        self.log_locations_at(m.words(), |k| lab_location_root(m, k), locations);
    }

    /// Log `locations`, each under `root(sphere)`, their events saying `whose` they are.
    fn log_locations_at(&self, whose: &str, root: impl Fn(usize) -> String, locations: &[SphereLocation]) {
        for l in locations {
            let base = root(l.sphere);
            let tips: Vec<[f32; 3]> = l.touches.iter().map(|t| v3(&t.tip.into())).collect();
            let labels: Vec<String> = l
                .touches
                .iter()
                .map(|t| format!("#{} r={:+.2} µm", t.index, t.residual * 1e6))
                .collect();
            let _ = self.rec.log_static(
                format!("{base}/touches"),
                &rerun::Points3D::new(tips)
                    .with_labels(labels)
                    .with_colors([rerun::Color::from_rgb(255, 160, 0)])
                    .with_radii([0.0006f32]),
            );
            let _ = self.rec.log_static(
                format!("{base}/believed"),
                &rerun::Points3D::new([v3(&l.nominal)])
                    .with_labels([format!("sphere {}: believed centre", l.sphere + 1)])
                    .with_colors([rerun::Color::from_rgb(160, 160, 160)])
                    .with_radii([0.0008f32]),
            );
            match (l.located, l.shift()) {
                (Some(c), Some(shift)) => {
                    let _ = self.rec.log_static(
                        format!("{base}/located"),
                        &rerun::Points3D::new([v3(&c)])
                            .with_labels([format!("sphere {}: located centre", l.sphere + 1)])
                            .with_colors([rerun::Color::from_rgb(0, 200, 80)])
                            .with_radii([0.0008f32]),
                    );
                    let _ = self.rec.log_static(
                        format!("{base}/shift"),
                        &rerun::Arrows3D::from_vectors([v3(&shift)])
                            .with_origins([v3(&l.nominal)])
                            .with_colors([rerun::Color::from_rgb(0, 200, 80)]),
                    );
                    for (axis, v) in ["x", "y", "z"].iter().zip(shift.iter()) {
                        let _ = self.rec.log_static(
                            format!("{base}/shift_mm/{axis}"),
                            &rerun::Scalars::single(v * 1e3),
                        );
                    }
                    let _ = self.rec.log_static(
                        format!("{base}/max_residual_um"),
                        &rerun::Scalars::single(l.max_residual() * 1e6),
                    );
                    self.event(
                        "INFO",
                        format!(
                            "{whose}: sphere {} located from {} touches, shifted by ({:.4}, {:.4}, {:.4}) mm from its believed centre, residuals up to {:.3} µm",
                            l.sphere + 1,
                            l.touches.len(),
                            shift.x * 1e3,
                            shift.y * 1e3,
                            shift.z * 1e3,
                            l.max_residual() * 1e6
                        ),
                    );
                }
                _ => self.event(
                    "WARN",
                    format!(
                        "{whose}: sphere {} not located ({}): its plan ran from the believed centre",
                        l.sphere + 1,
                        l.failure.as_deref().unwrap_or("no centre")
                    ),
                ),
            }
        }
    }
}
