//! The lab day (the runner's observer, once every case of the first repeat is identified):
//! per machine model — `nominal` before calibration, each identified case after — what the
//! lab measured through it, under `lab/<model>/`:
//!
//! - `qualification/ball_centres` (the ball centres at the qualification's triggers through
//!   the model, on the reference sphere), `qualification/fit` (the fitted sphere, wireframe,
//!   radius ρ = D/2 + r_eff), `qualification/{fit_radius_mm, r_eff_mm, u_r_eff_um}` (static
//!   scalars, f64);
//! - `iso10360_5/points` (the corrected surface points), `iso10360_5/fit` (their sphere),
//!   `iso10360_5/{p_form_um, p_size_um, size_error_um}`;
//! - `iso10360_2/gauges` (each planned gauge, face A to face B), `iso10360_2/gauge_faces`,
//!   `iso10360_2/ball_bars` (their balls) and `iso10360_2/ball_bar_stems`, at their planned
//!   positions, coloured by the worst |E|/MPE_E of the length's repetitions (blue 0, green
//!   ½, red at or beyond the MPE);
//! - `iso10360_2/E_um/<line>` and `iso10360_2/ball_bar_E_um/<line>`: E (µm) of each
//!   repetition on the `length_mm` timeline (the calibrated length rounded to a whole mm), one
//!   point series per measuring line; `iso10360_2/mpe_um/{plus,minus}`: ±MPE_E = ±(A + L/K)
//!   at L = 0 and at every plotted length, two line series;
//! - `figures`: the model's figures as a markdown table;
//!
//! and, once (every model reads the same touches), with `[cycle] locate` the location of the
//! qualification's and the probing test's sphere before their points under
//! `lab/qualification/locations/sphere<k>/` and `lab/probing/locations/sphere<k>/`
//! (`locate.rs`).
//!
//! A time-series view on `length_mm` is rerun's plot with real axes: E (µm) against L (mm),
//! the lines as point series and the MPE as two line series is the plot of ISO 10360-2.

use super::draw::{quat, ramp, rotation_z_to, slug, v3};
use super::error::{VizError, rr};
use super::locate::LabMeasurement;
use super::recorder::Recorder;
use crate::kinematics::Params;
use crate::lab::{LAB_NOMINAL_MODEL, LabOutcome, LabTouches, LengthFigures, ModelFigures, probe_touches};
use crate::metrology::iso10360_2::{LengthPlan, LengthRecord, LineKind, Mpe};
use crate::metrology::iso10360_5::ProbingTest;
use crate::metrology::qualification::QualifiedProbe;
use crate::run::CaseOutcome;
use crate::scenario::Scenario;

/// The timeline of the length plots: the calibrated length, rounded to a whole millimetre
/// (the plan's lengths are whole millimetres).
pub const LENGTH_TIMELINE: &str = "length_mm";

/// The entity name of a measuring line (`diagonal_1` … `diagonal_4`, `along_x`, `along_y`,
/// `vertical`).
#[must_use]
pub fn line_slug(kind: LineKind) -> String {
    match kind {
        LineKind::SpaceDiagonal { index } => format!("diagonal_{index}"),
        LineKind::AlongX => "along_x".into(),
        LineKind::AlongY => "along_y".into(),
        LineKind::Vertical => "vertical".into(),
    }
}

/// Where a length of `length_m` (m) is plotted on [`LENGTH_TIMELINE`] (mm).
#[must_use]
pub fn plotted_length_mm(length_m: f64) -> i64 {
    (length_m * 1e3).round() as i64
}

/// The entity root of a model's lab figures: `lab/<slug of the model>`.
#[must_use]
pub fn lab_root(model: &str) -> String {
    format!("lab/{}", slug(model))
}

/// E = measured − calibrated (m).
fn error_m(r: &LengthRecord) -> f64 {
    r.measured_length_m - r.calibrated_length_m
}

/// The seven lines' colours, in [`LineKind::ALL`]'s order.
pub(super) fn line_colour(kind: LineKind) -> rerun::Color {
    const C: [[u8; 3]; 7] = [
        [31, 119, 180],
        [255, 127, 14],
        [44, 160, 44],
        [214, 39, 40],
        [148, 103, 189],
        [140, 86, 75],
        [227, 119, 194],
    ];
    let i = LineKind::ALL.iter().position(|k| *k == kind).unwrap_or(0);
    let [r, g, b] = C[i];
    rerun::Color::from_rgb(r, g, b)
}

/// A model's colour in the 3-D views: the nominal model orange, the identified ones blue.
fn model_colour(model: &str) -> rerun::Color {
    if model == LAB_NOMINAL_MODEL {
        rerun::Color::from_rgb(255, 140, 0)
    } else {
        rerun::Color::from_rgb(40, 120, 255)
    }
}

/// The machine parameters of a lab model: the nominal ones, or the case's identified ones.
fn model_params<'a>(scenario: &'a Scenario, cases: &'a [CaseOutcome], model: &str) -> Option<&'a Params> {
    if model == LAB_NOMINAL_MODEL {
        return Some(&scenario.nominal);
    }
    cases
        .iter()
        .find(|c| c.case.name == model)
        .map(|c| &c.identification.model.params)
}

impl Recorder {
    /// Log the lab day `lab` of `scenario` (the figures of the first repeat), the identified
    /// models in `cases` (see the module docs). Static, but the E plots on `length_mm`.
    pub fn log_lab(
        &mut self,
        scenario: &Scenario,
        lab: &LabOutcome,
        cases: &[CaseOutcome],
    ) -> Result<(), VizError> {
        self.rec.reset_time();
        // The lab measurements' own locations (with `[cycle] locate`), once: every model reads
        // the same touches.
        for (m, t) in [
            (LabMeasurement::Qualification, &lab.qualification),
            (LabMeasurement::Probing, &lab.probing),
        ] {
            if let Some(t) = t {
                self.log_lab_locations(m, &t.locations);
            }
        }
        let mpe = scenario.acceptance.as_ref().and_then(|a| a.mpe_e);
        let plan = lab
            .models
            .iter()
            .any(|m| matches!(m.lengths, Some(Ok(_))))
            .then(|| crate::lab::length_plan(scenario).ok())
            .flatten();
        for m in &lab.models {
            let root = lab_root(&m.model);
            let params = model_params(scenario, cases, &m.model);
            match (&m.probe, &lab.qualification, params, &scenario.qualification) {
                (Some(Ok(p)), Some(q), Some(params), Some(spec)) => {
                    self.log_qualification(&root, &m.model, p, q, params, spec.reference.diameter_m)?;
                }
                (Some(Err(e)), ..) => self.event("WARN", format!("lab `{}`: qualification: {e}", m.model)),
                _ => {}
            }
            match &m.probing {
                Some(Ok(t)) => self.log_probing(&root, &m.model, t)?,
                Some(Err(e)) => self.event("WARN", format!("lab `{}`: ISO 10360-5: {e}", m.model)),
                None => {}
            }
            match (&m.lengths, mpe) {
                (Some(Ok(l)), Some(mpe)) => {
                    self.log_length_plots(&root, l, &mpe)?;
                    if let Some(plan) = &plan {
                        self.log_length_geometry(&root, l, plan, &mpe, scenario.ball_radius)?;
                    }
                }
                (Some(Err(e)), _) => self.event("WARN", format!("lab `{}`: ISO 10360-2: {e}", m.model)),
                _ => {}
            }
            self.rec
                .log_static(
                    format!("{root}/figures"),
                    &rerun::TextDocument::from_markdown(figures_markdown(scenario, m)),
                )
                .map_err(rr)?;
        }
        self.rec.reset_time();
        Ok(())
    }

    fn log_qualification(
        &self,
        root: &str,
        model: &str,
        p: &QualifiedProbe,
        q: &LabTouches,
        params: &Params,
        diameter_m: f64,
    ) -> Result<(), VizError> {
        let base = format!("{root}/qualification");
        let colour = model_colour(model);
        let centres: Vec<[f32; 3]> = probe_touches(params, &q.touches)
            .map(|c| c.iter().map(|t| v3(&t.centre)).collect())
            .unwrap_or_default();
        let scalar = |leaf: &str, v: f64| {
            self.rec
                .log_static(format!("{base}/{leaf}"), &rerun::Scalars::single(v))
                .map_err(rr)
        };
        scalar("r_eff_mm", p.effective_radius_m * 1e3)?;
        scalar("u_r_eff_um", p.u_effective_radius_m * 1e6)?;
        if let Some(fit) = &p.sphere_fit {
            scalar("fit_radius_mm", fit.radius * 1e3)?;
            let label = format!(
                "{model}: ρ = D/2 + r_eff = {:.4} + {:.4} mm",
                diameter_m / 2.0 * 1e3,
                p.effective_radius_m * 1e3
            );
            self.log_points_and_sphere(
                &base,
                "ball_centres",
                centres,
                &fit.centre,
                fit.radius,
                colour,
                label,
            )?;
        }
        Ok(())
    }

    /// Points (`<base>/<points>`) and the sphere fitted to them (`<base>/fit`, a labelled
    /// wireframe).
    #[allow(clippy::too_many_arguments)]
    fn log_points_and_sphere(
        &self,
        base: &str,
        points: &str,
        pts: Vec<[f32; 3]>,
        centre: &nalgebra::Vector3<f64>,
        radius: f64,
        colour: rerun::Color,
        label: String,
    ) -> Result<(), VizError> {
        self.rec
            .log_static(
                format!("{base}/{points}"),
                &rerun::Points3D::new(pts)
                    .with_radii([0.00015f32])
                    .with_colors([colour]),
            )
            .map_err(rr)?;
        self.rec
            .log_static(
                format!("{base}/fit"),
                &rerun::Ellipsoids3D::from_centers_and_radii([v3(centre)], [radius as f32])
                    .with_colors([colour])
                    .with_fill_mode(rerun::FillMode::MajorWireframe)
                    .with_labels([label]),
            )
            .map_err(rr)
    }

    fn log_probing(&self, root: &str, model: &str, t: &ProbingTest) -> Result<(), VizError> {
        let base = format!("{root}/iso10360_5");
        let colour = model_colour(model);
        let label = format!(
            "{model}: P_Form {:.3} µm, P_Size {:.3} µm",
            t.form_m * 1e6,
            t.size_m * 1e6
        );
        let pts = t.points.iter().map(v3).collect();
        let radius = t.fitted_diameter_m / 2.0;
        self.log_points_and_sphere(&base, "points", pts, &t.fit.centre, radius, colour, label)?;
        for (leaf, v) in [
            ("p_form_um", t.form_m),
            ("p_size_um", t.size_m),
            ("size_error_um", t.size_error_m),
        ] {
            self.rec
                .log_static(format!("{base}/{leaf}"), &rerun::Scalars::single(v * 1e6))
                .map_err(rr)?;
        }
        Ok(())
    }

    /// E of every gauge and ball-bar repetition on `length_mm`, one series per line, and
    /// ±MPE_E at 0 and at every plotted length.
    fn log_length_plots(&self, root: &str, l: &LengthFigures, mpe: &Mpe) -> Result<(), VizError> {
        let base = format!("{root}/iso10360_2");
        let gauges = l.report.results.iter().map(|r| &r.record);
        let mut xs: Vec<i64> = vec![0];
        for (leaf, records, marker) in [
            (
                "E_um",
                gauges.collect::<Vec<_>>(),
                rerun::components::MarkerShape::Circle,
            ),
            (
                "ball_bar_E_um",
                l.ball_bar_records.iter().collect(),
                rerun::components::MarkerShape::Diamond,
            ),
        ] {
            let mut styled: Vec<LineKind> = Vec::new();
            for r in records {
                let entity = format!("{base}/{leaf}/{}", line_slug(r.line));
                if !styled.contains(&r.line) {
                    styled.push(r.line);
                    self.rec
                        .log_static(entity.as_str(), &series_points(r.line, marker))
                        .map_err(rr)?;
                }
                let x = plotted_length_mm(r.calibrated_length_m);
                xs.push(x);
                self.rec.set_time_sequence(LENGTH_TIMELINE, x);
                self.rec
                    .log(entity.as_str(), &rerun::Scalars::single(error_m(r) * 1e6))
                    .map_err(rr)?;
            }
        }
        let max = xs.iter().copied().max().unwrap_or(0);
        if let Some(b) = mpe.b_um {
            // Where the cap takes over, so that the drawn line bends there.
            let kink = (b - mpe.a_um) * mpe.k;
            xs.extend(
                [kink.floor() as i64, kink.ceil() as i64]
                    .into_iter()
                    .filter(|x| *x > 0),
            );
        }
        xs.sort_unstable();
        xs.dedup();
        for (leaf, sign, name) in [
            ("plus", 1.0, "+MPE_E = +(A + L/K)"),
            ("minus", -1.0, "−MPE_E = −(A + L/K)"),
        ] {
            self.rec
                .log_static(
                    format!("{base}/mpe_um/{leaf}"),
                    &rerun::SeriesLines::new()
                        .with_names([name])
                        .with_colors([rerun::Color::from_rgb(220, 20, 20)])
                        .with_widths([2.0f32]),
                )
                .map_err(rr)?;
            for &x in xs.iter().filter(|x| **x <= max) {
                self.rec.set_time_sequence(LENGTH_TIMELINE, x);
                self.rec
                    .log(
                        format!("{base}/mpe_um/{leaf}"),
                        &rerun::Scalars::single(sign * mpe.value_m(x as f64 * 1e-3) * 1e6),
                    )
                    .map_err(rr)?;
            }
        }
        self.rec.reset_time();
        Ok(())
    }

    /// The gauges and ball bars of `plan` where they stand, coloured by the worst |E|/MPE_E of
    /// their repetitions in `l`.
    fn log_length_geometry(
        &self,
        root: &str,
        l: &LengthFigures,
        plan: &LengthPlan,
        mpe: &Mpe,
        ball_radius: f64,
    ) -> Result<(), VizError> {
        let base = format!("{root}/iso10360_2");
        let (mut strips, mut strip_colours) = (Vec::new(), Vec::new());
        let (mut faces, mut face_rot, mut face_colours, mut face_labels) =
            (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        let (mut balls, mut ball_radii, mut ball_colours) = (Vec::new(), Vec::new(), Vec::new());
        let (mut stems, mut stem_colours) = (Vec::new(), Vec::new());
        for p in &plan.lengths {
            let gauge_records = l.report.results.iter().map(|r| &r.record);
            if let Some(ratio) = worst(gauge_records, p.line, p.length_index, mpe) {
                let g = &p.gauge;
                let c = ramp(ratio);
                strips.push(vec![v3(&g.face_a.centre_m), v3(&g.face_b.centre_m)]);
                strip_colours.push(c);
                for (f, label) in [(&g.face_a, None), (&g.face_b, Some(ratio))] {
                    faces.push(v3(&f.centre_m));
                    face_rot.push(quat(&rotation_z_to(&f.normal)));
                    face_colours.push(c);
                    face_labels.push(label.map_or_else(String::new, |ratio| {
                        format!(
                            "{} L = {:.0} mm: |E|/MPE {:.0} %",
                            p.line,
                            g.calibrated_length_m * 1e3,
                            ratio * 100.0
                        )
                    }));
                }
            }
            if let (Some(bar), Some(ratio)) = (
                &p.ball_bar,
                worst(l.ball_bar_records.iter(), p.line, p.length_index, mpe),
            ) {
                let c = ramp(ratio);
                for centre in [bar.centre_a_m, bar.centre_b_m] {
                    balls.push(v3(&centre));
                    ball_radii.push((bar.ball_diameter_m / 2.0) as f32);
                    ball_colours.push(c);
                }
                stems.push(vec![v3(&bar.centre_a_m), v3(&bar.centre_b_m)]);
                stem_colours.push(c);
            }
        }
        let half = (4.0 * ball_radius) as f32;
        self.rec
            .log_static(format!("{base}/gauges"), &segments(strips, strip_colours, 0.0004))
            .map_err(rr)?;
        let n = faces.len();
        self.rec
            .log_static(
                format!("{base}/gauge_faces"),
                &rerun::Boxes3D::from_centers_and_half_sizes(faces, vec![[half, half, 0.0003f32]; n])
                    .with_quaternions(face_rot)
                    .with_colors(face_colours)
                    .with_labels(face_labels)
                    .with_fill_mode(rerun::FillMode::Solid),
            )
            .map_err(rr)?;
        if !balls.is_empty() {
            self.rec
                .log_static(
                    format!("{base}/ball_bars"),
                    &rerun::Ellipsoids3D::from_centers_and_radii(balls, ball_radii)
                        .with_colors(ball_colours)
                        .with_fill_mode(rerun::FillMode::MajorWireframe),
                )
                .map_err(rr)?;
            self.rec
                .log_static(
                    format!("{base}/ball_bar_stems"),
                    &segments(stems, stem_colours, 0.0002),
                )
                .map_err(rr)?;
        }
        Ok(())
    }
}

/// Segments with their colours, `radius` thick (m).
fn segments(strips: Vec<Vec<[f32; 3]>>, colours: Vec<rerun::Color>, radius: f32) -> rerun::LineStrips3D {
    rerun::LineStrips3D::new(strips)
        .with_colors(colours)
        .with_radii([radius])
}

/// The largest |E|/MPE_E of the repetitions of length `index` on `line`.
fn worst<'a>(
    records: impl Iterator<Item = &'a LengthRecord>,
    line: LineKind,
    index: usize,
    mpe: &Mpe,
) -> Option<f64> {
    records
        .filter(|r| r.line == line && r.length_index == index)
        .map(|r| error_m(r).abs() / mpe.value_m(r.calibrated_length_m))
        .reduce(f64::max)
}

pub(super) fn series_points(line: LineKind, marker: rerun::components::MarkerShape) -> rerun::SeriesPoints {
    rerun::SeriesPoints::new()
        .with_names([line.to_string()])
        .with_colors([line_colour(line)])
        .with_markers([marker])
        .with_marker_sizes([3.0f32])
}

/// A model's lab figures as a markdown table.
fn figures_markdown(scenario: &Scenario, m: &ModelFigures) -> String {
    let um = |v: f64| format!("{:.3} µm", v * 1e6);
    let mpe = |v: Option<f64>| v.map_or_else(String::new, |v| format!(" (MPE {})", um(v)));
    let mut s = format!(
        "### Lab day through `{}`\n\n| figure | value |\n|---|---|\n",
        m.model
    );
    match &m.probe {
        Some(Ok(p)) => {
            s += &format!(
                "| r_eff (qualified) | {:.5} mm, u {} |\n",
                p.effective_radius_m * 1e3,
                um(p.u_effective_radius_m)
            );
            if let (Some(fit), Some(q)) = (&p.sphere_fit, &scenario.qualification) {
                s += &format!(
                    "| fit of the ball centres | ρ = D/2 + r_eff = {:.5} mm (D = {:.4} mm) |\n",
                    fit.radius * 1e3,
                    q.reference.diameter_m * 1e3
                );
            }
        }
        Some(Err(e)) => s += &format!("| qualification | failed: {e} |\n"),
        None => {}
    }
    let acceptance = scenario.acceptance.as_ref();
    match &m.probing {
        Some(Ok(t)) => {
            s += &format!(
                "| {} | {}{} |\n| {} | {}{} (fitted − certified {:+.3} µm) |\n",
                t.form_label(),
                um(t.form_m),
                mpe(acceptance.and_then(|a| a.mpe_p_form)),
                t.size_label(),
                um(t.size_m),
                mpe(acceptance.and_then(|a| a.mpe_p_size)),
                t.size_error_m * 1e6
            );
        }
        Some(Err(e)) => s += &format!("| ISO 10360-5 | failed: {e} |\n"),
        None => {}
    }
    match &m.lengths {
        Some(Ok(l)) => {
            let r = &l.report;
            s += &format!(
                "| E0 (ISO 10360-2, {} gauge measurements) | {}, {} |\n| worst | {} |\n",
                r.results.len(),
                um(r.e0_max_m),
                if r.conforms {
                    "conforms"
                } else {
                    "does not conform"
                },
                r.worst_case_text()
            );
            if let Some(e) = l.ball_bar_e_max_m {
                s += &format!("| ball bars ({}) | max |E| {} |\n", l.ball_bars, um(e));
            }
            if let Some(a) = acceptance.and_then(|a| a.mpe_e) {
                s += &format!("| MPE_E | A + L/K = {} µm + L/{} (L in mm) |\n", a.a_um, a.k);
            }
        }
        Some(Err(e)) => s += &format!("| ISO 10360-2 | failed: {e} |\n"),
        None => {}
    }
    s
}

#[cfg(test)]
#[path = "lab_tests.rs"]
mod tests;
