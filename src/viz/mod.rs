//! Rerun logging: the machine, the artifacts, the touches, the identification and the
//! verification, as observers of the runner, the solver and the twin. The math modules never
//! import rerun; this module implements their observer traits.
//!
//! Entity paths: `machine/<URDF link>` (shapes static, poses as `Transform3D`; the probe's
//! `probe_body`, `stylus` and `ball` links move with the `effector`), `artifacts/sphere<k>`
//! (the ball, `/stem` a cylinder, `/base` a box, where the twin's obstacles are),
//! `cases/<case>/…` (touch path, triggers, identification scalars, verification), `probe/…`
//! (physics runs: `deflection_um`, and at each touch `contact`, `contacts` (all so far),
//! `trigger`, `trigger_normal`), `events` (`TextLog`). Timelines: `touch` (analytic runs),
//! `iteration` (identification), `sim_time` (twin). 3-D positions are f32 in rerun (a step of
//! ~30 nm at 0.3 m), so micrometre errors are logged as f64 scalars and as error vectors
//! magnified by a stated power of ten ([`magnification`]). The default layout
//! ([`ViewerLayout`]) gives each unit its own plot ([`plot_views`]).

use std::path::Path;

use nalgebra::{Isometry3, UnitQuaternion, Vector3};
use rerun::RecordingStream;
use thiserror::Error;

use crate::identify::{Identification, IdentifyObserver, IterState, Model};
use crate::mechanism::{Mechanism, ShapeKind, VirtualLink};
use crate::plan::PlannedPoint;
use crate::run::{CaseOutcome, RunObserver};
use crate::scenario::{Case, Scenario};
use crate::source::Miss;
use crate::twin::{Twin, TwinObserver};

/// Error vectors in the verification view are drawn magnified by a power of ten chosen so that
/// the largest is at most this long (m); the factor is in the entity name (`errors_x1000`).
pub const ERROR_ARROW_MAX: f64 = 0.02;

/// The magnification for errors up to `max_error` (m): a power of ten, at least 1.
#[must_use]
pub fn magnification(max_error: f64) -> f64 {
    if max_error <= 0.0 || !max_error.is_finite() {
        return 1000.0;
    }
    10f64.powf((ERROR_ARROW_MAX / max_error).log10().floor()).max(1.0)
}

/// Why a recording could not be started or written.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum VizError {
    /// The output file cannot be created.
    #[error("cannot write the recording to {path}: {message}")]
    Path {
        /// The path.
        path: String,
        /// Why.
        message: String,
    },
    /// rerun refused.
    #[error("rerun: {0}")]
    Rerun(String),
}

fn rr<E: std::fmt::Display>(e: E) -> VizError {
    VizError::Rerun(e.to_string())
}

fn v3(v: &Vector3<f64>) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

fn transform(p: &Isometry3<f64>) -> rerun::Transform3D {
    let q = p.rotation.quaternion();
    rerun::Transform3D::from_translation_rotation(
        v3(&p.translation.vector),
        rerun::Quaternion::from_xyzw([q.i as f32, q.j as f32, q.k as f32, q.w as f32]),
    )
}

fn quat(r: &UnitQuaternion<f64>) -> rerun::Quaternion {
    let q = r.quaternion();
    rerun::Quaternion::from_xyzw([q.i as f32, q.j as f32, q.k as f32, q.w as f32])
}

/// A stand's stem and base as rerun draws them: the stem from half the sphere's radius inside
/// it to the base, along the stem direction; the base beyond it (as the twin's obstacles).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StandShapes {
    /// Centre of the stem (m).
    pub stem_center: Vector3<f64>,
    /// Length of the drawn stem (m).
    pub stem_length: f64,
    /// Its radius (m).
    pub stem_radius: f64,
    /// From rerun's cylinder axis (z) to the stem direction.
    pub stem_rotation: UnitQuaternion<f64>,
    /// Centre of the base box (m).
    pub base_center: Vector3<f64>,
    /// Its half sizes (m).
    pub base_half: Vector3<f64>,
    /// From the box's z to the direction away from the sphere.
    pub base_rotation: UnitQuaternion<f64>,
}

fn rotation_z_to(axis: &Vector3<f64>) -> UnitQuaternion<f64> {
    UnitQuaternion::rotation_between(&Vector3::z(), axis)
        .unwrap_or_else(|| UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI))
}

/// The drawn shapes of `stand`.
#[must_use]
pub fn stand_shapes(stand: &crate::probe::ArtifactStand) -> StandShapes {
    let d = stand.stem_direction.normalize();
    let start = stand.center + d * (0.5 * stand.radius);
    let end = stand.center + d * (stand.radius + stand.stem_length);
    let [bx, by, bz] = stand.base_size;
    StandShapes {
        stem_center: (start + end) / 2.0,
        stem_length: (end - start).norm(),
        stem_radius: stand.stem_diameter / 2.0,
        stem_rotation: rotation_z_to(&d),
        base_center: end + d * (bz / 2.0),
        base_half: Vector3::new(bx / 2.0, by / 2.0, bz / 2.0),
        base_rotation: rotation_z_to(&(-d)),
    }
}

fn color(rgba: Option<[f64; 4]>) -> rerun::Color {
    let c = rgba.unwrap_or([0.6, 0.6, 0.6, 1.0]);
    rerun::Color::from_unmultiplied_rgba(
        (c[0] * 255.0) as u8,
        (c[1] * 255.0) as u8,
        (c[2] * 255.0) as u8,
        (c[3] * 255.0) as u8,
    )
}

/// Map 0…1 to a blue → green → red ramp.
fn ramp(t: f64) -> rerun::Color {
    let t = t.clamp(0.0, 1.0);
    let (r, g, b) = if t < 0.5 {
        (0.0, 2.0 * t, 1.0 - 2.0 * t)
    } else {
        (2.0 * t - 1.0, 2.0 - 2.0 * t, 0.0)
    };
    rerun::Color::from_rgb((r * 255.0) as u8, (g * 255.0) as u8, (b * 255.0) as u8)
}

fn slug(s: &str) -> String {
    s.chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect()
}

/// What the default layout of a run shows: each case's identification scalars, the twin's
/// stylus deflection (physics runs), and where the 3-D view looks.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ViewerLayout {
    /// The cases' names (their scalars are under `cases/<slug>/identify/`).
    pub cases: Vec<String>,
    /// Whether the touches come from the physics twin (a `sim_time` timeline, a deflection
    /// plot).
    pub physics: bool,
    /// What the 3-D view is aimed at (m): the first sphere; `None` for the whole machine.
    pub focus: Option<Vector3<f64>>,
}

impl ViewerLayout {
    /// The layout of a run of `scenario` (from the physics twin when `physics`).
    #[must_use]
    pub fn of(scenario: &Scenario, physics: bool) -> Self {
        Self {
            cases: scenario.cases.iter().map(|c| c.name.clone()).collect(),
            physics,
            focus: scenario.artifacts.first().map(|a| a.center),
        }
    }
}

/// The eye of the 3-D view: from the front right, above, looking at `focus` (the sphere) from
/// far enough to see the effector, its rods and the carriages (m).
fn eye(focus: Option<Vector3<f64>>) -> (Vector3<f64>, Vector3<f64>) {
    let target = focus.map_or(Vector3::new(0.0, 0.0, 0.05), |f| {
        f + Vector3::new(0.0, 0.0, -0.02)
    });
    (target + Vector3::new(0.26, -0.46, 0.10), target)
}

/// A time-series view of the default layout.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PlotView {
    /// Its title (with the unit).
    pub name: String,
    /// The unit of every series it shows: `µm`, `mm` or `mm²`.
    pub unit: &'static str,
    /// Its space origin.
    pub origin: String,
    /// Its entity queries (`+ /path`).
    pub contents: Vec<String>,
}

/// The plots of the default layout, one unit each: the stylus deflection (physics runs, on
/// `sim_time`), the identification errors (µm), the identified values (mm) and the residual
/// RMS (mm²), each on `iteration`.
#[must_use]
pub fn plot_views(layout: &ViewerLayout) -> Vec<PlotView> {
    let slugs: Vec<String> = layout.cases.iter().map(|c| slug(c)).collect();
    let per_case = |leaf: &str| -> Vec<String> {
        slugs
            .iter()
            .map(|s| format!("+ /cases/{s}/identify/{leaf}"))
            .collect()
    };
    let mut v = Vec::new();
    if layout.physics {
        v.push(PlotView {
            name: "Stylus deflection (µm, sim_time)".into(),
            unit: "µm",
            origin: "/probe".into(),
            contents: vec!["+ /probe/deflection_um".into()],
        });
    }
    v.push(PlotView {
        name: "Identification errors (µm, iteration)".into(),
        unit: "µm",
        origin: "/cases".into(),
        contents: per_case("error_um/**"),
    });
    v.push(PlotView {
        name: "Identified values (mm, iteration)".into(),
        unit: "mm",
        origin: "/cases".into(),
        contents: per_case("value_mm/**"),
    });
    v.push(PlotView {
        name: "Residual RMS (mm², iteration)".into(),
        unit: "mm²",
        origin: "/cases".into(),
        contents: per_case("residual_rms_mm2"),
    });
    v
}

/// The default layout: the 3-D view beside the plots, one view per unit (µm, mm, mm²: no
/// view mixes them), and the event log; the 3-D view's eye (its blueprint path and position).
fn blueprint(layout: &ViewerLayout) -> (rerun::blueprint::Blueprint, String) {
    use rerun::blueprint::components::{PanelState, PlayState};
    use rerun::blueprint::{
        Blueprint, BlueprintPanel, ContainerLike, Horizontal, SelectionPanel, Spatial3DView, Tabs,
        TextLogView, TimePanel, TimeSeriesView, Vertical,
    };
    let spatial: ContainerLike = Spatial3DView::new("Machine, sphere and touches")
        .with_origin("/")
        .into();
    let eye_path = match &spatial {
        ContainerLike::View(v) => v.blueprint_path().to_string(),
        _ => String::new(),
    };
    let plots: Vec<ContainerLike> = plot_views(layout)
        .into_iter()
        .map(|v| {
            TimeSeriesView::new(v.name)
                .with_origin(v.origin)
                .with_contents(v.contents)
                .into()
        })
        .collect();
    let mut time = TimePanel::new().with_play_state(PlayState::Following);
    if layout.physics {
        time = time.with_timeline("sim_time");
    }
    let bp = Blueprint::new(
        Horizontal::new([
            spatial,
            Vertical::new([
                Tabs::new(plots).into(),
                TextLogView::new("Events").with_origin("/events").into(),
            ])
            .with_row_shares([3.0, 2.0])
            .into(),
        ])
        .with_column_shares([3.0, 2.0]),
    )
    .with_blueprint_panel(BlueprintPanel::new().with_state(PanelState::Collapsed))
    .with_selection_panel(SelectionPanel::new().with_state(PanelState::Collapsed))
    .with_time_panel(time);
    (bp, eye_path)
}

/// Send the default layout of `layout` on `rec`, with the 3-D view's eye: the SDK's blueprint
/// has no eye for a 3-D view, so its messages are taken from a memory stream and the eye is
/// added to the same blueprint store before the activation.
fn send_blueprint(rec: &RecordingStream, layout: &ViewerLayout) -> Result<(), VizError> {
    use rerun::external::re_sdk_types::blueprint::archetypes::EyeControls3D;
    use rerun::log::LogMsg;
    let (bp, eye_path) = blueprint(layout);
    let (tmp, storage) = rerun::RecordingStreamBuilder::new("pcmm").memory().map_err(rr)?;
    bp.send(&tmp, rerun::blueprint::BlueprintActivation::default())
        .map_err(rr)?;
    tmp.flush_blocking().map_err(rr)?;
    let mut msgs = Vec::new();
    let mut activation = None;
    for m in storage.take() {
        match m {
            LogMsg::BlueprintActivationCommand(c) => activation = Some(c),
            m if m.store_id().kind() == rerun::StoreKind::Blueprint => msgs.push(m),
            _ => {}
        }
    }
    let activation = activation.ok_or_else(|| VizError::Rerun("the blueprint has no activation".into()))?;
    if !eye_path.is_empty() {
        let (bp_rec, bp_storage) = rerun::RecordingStreamBuilder::new("pcmm")
            .recording_id(activation.blueprint_id.recording_id().clone())
            .blueprint()
            .memory()
            .map_err(rr)?;
        bp_rec.set_time_sequence("blueprint", 0);
        let (pos, target) = eye(layout.focus);
        bp_rec
            .log(
                format!("{eye_path}/EyeControls3D"),
                &EyeControls3D::new()
                    .with_position(v3(&pos))
                    .with_look_target(v3(&target))
                    .with_eye_up([0.0f32, 0.0, 1.0]),
            )
            .map_err(rr)?;
        bp_rec.flush_blocking().map_err(rr)?;
        msgs.extend(
            bp_storage
                .take()
                .into_iter()
                .filter(|m| matches!(m, LogMsg::ArrowMsg(..))),
        );
    }
    rec.send_blueprint(msgs, activation);
    Ok(())
}

/// Where a recording goes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Target {
    /// An `.rrd` file.
    File(std::path::PathBuf),
    /// A viewer started from PATH.
    Spawn,
    /// A running viewer (gRPC URL).
    Connect(String),
}

/// A rerun recording with the logging of the machine, runs and the twin.
pub struct Recorder {
    rec: RecordingStream,
    mech: Option<(Mechanism, VirtualLink)>,
    touch: i64,
    case_slug: String,
    truth: Option<Model>,
    twin_rows: Vec<(f64, Vec<Isometry3<f64>>)>,
    twin_every: u64,
    contacts: Vec<[f32; 3]>,
}

impl std::fmt::Debug for Recorder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Recorder")
            .field("touch", &self.touch)
            .finish_non_exhaustive()
    }
}

impl Recorder {
    /// Start a recording to `target` with the default layout of `layout`.
    pub fn open(target: &Target, name: &str, layout: &ViewerLayout) -> Result<Self, VizError> {
        let builder = rerun::RecordingStreamBuilder::new("pcmm").recording_name(name);
        let rec = match target {
            Target::File(path) => {
                check_path(path)?;
                builder.save(path).map_err(|e| VizError::Path {
                    path: path.display().to_string(),
                    message: e.to_string(),
                })?
            }
            Target::Spawn => builder.spawn().map_err(rr)?,
            Target::Connect(url) => builder.connect_grpc_opts(url.clone()).map_err(rr)?,
        };
        send_blueprint(&rec, layout)?;
        rec.log_static("/", &rerun::ViewCoordinates::RIGHT_HAND_Z_UP())
            .map_err(rr)?;
        Ok(Self::with_stream(rec))
    }

    /// A recording kept in memory (for tests), with its storage.
    pub fn memory(name: &str) -> Result<(Self, rerun::sink::MemorySinkStorage), VizError> {
        let (rec, storage) = rerun::RecordingStreamBuilder::new("pcmm")
            .recording_name(name)
            .memory()
            .map_err(rr)?;
        Ok((Self::with_stream(rec), storage))
    }

    fn with_stream(rec: RecordingStream) -> Self {
        Self {
            rec,
            mech: None,
            touch: 0,
            case_slug: String::new(),
            truth: None,
            twin_rows: Vec::new(),
            twin_every: 10,
            contacts: Vec::new(),
        }
    }

    /// The underlying stream.
    #[must_use]
    pub fn stream(&self) -> &RecordingStream {
        &self.rec
    }

    fn event(&self, level: &str, text: impl Into<String>) {
        let _ = self
            .rec
            .log("events", &rerun::TextLog::new(text.into()).with_level(level));
    }

    /// Log the machine's shapes (static) and its home pose.
    pub fn log_machine(&mut self, mech: &Mechanism) -> Result<(), VizError> {
        let vl = mech.virtual_link().map_err(rr)?;
        for link in &mech.links {
            let base = format!("machine/{}", link.name);
            for (i, s) in link.visuals.iter().enumerate() {
                let path = format!("{base}/visual_{i}");
                let t = transform(&s.origin);
                self.rec.log_static(path.as_str(), &t).map_err(rr)?;
                let c = color(s.rgba);
                match s.kind {
                    ShapeKind::Box { size } => self.rec.log_static(
                        path.as_str(),
                        &rerun::Boxes3D::from_half_sizes([[
                            size[0] as f32 / 2.0,
                            size[1] as f32 / 2.0,
                            size[2] as f32 / 2.0,
                        ]])
                        .with_colors([c])
                        .with_fill_mode(rerun::FillMode::Solid),
                    ),
                    ShapeKind::Cylinder { radius, length } => self.rec.log_static(
                        path.as_str(),
                        &rerun::Cylinders3D::from_lengths_and_radii([length as f32], [radius as f32])
                            .with_colors([c])
                            .with_fill_mode(rerun::FillMode::Solid),
                    ),
                    ShapeKind::Sphere { radius } => self.rec.log_static(
                        path.as_str(),
                        &rerun::Ellipsoids3D::from_radii([radius as f32])
                            .with_colors([c])
                            .with_fill_mode(rerun::FillMode::Solid),
                    ),
                }
                .map_err(rr)?;
            }
        }
        let home = mech.home_poses();
        for (l, link) in mech.links.iter().enumerate() {
            self.rec
                .log_static(format!("machine/{}", link.name), &transform(&home[l]))
                .map_err(rr)?;
        }
        self.mech = Some((mech.clone(), vl));
        Ok(())
    }

    /// Log the sphere artifacts on their stands (static): `artifacts/sphere<k>` the ball,
    /// `…/stem` its stem (a cylinder), `…/base` its magnetic base (a box), where the twin's
    /// obstacles are ([`crate::probe::obstacles`]).
    pub fn log_artifacts(&self, scenario: &Scenario) -> Result<(), VizError> {
        for (k, a) in scenario.artifacts.iter().enumerate() {
            let p = format!("artifacts/sphere{}", k + 1);
            self.rec
                .log_static(
                    p.as_str(),
                    &rerun::Ellipsoids3D::from_centers_and_radii([v3(&a.center)], [a.radius as f32])
                        .with_colors([rerun::Color::from_rgb(200, 200, 210)])
                        .with_fill_mode(rerun::FillMode::Solid)
                        .with_labels([format!("sphere {} (⌀ {:.1} mm)", k + 1, a.radius * 2e3)]),
                )
                .map_err(rr)?;
            let s = stand_shapes(&a.stand);
            self.rec
                .log_static(
                    format!("{p}/stem"),
                    &rerun::Cylinders3D::from_lengths_and_radii(
                        [s.stem_length as f32],
                        [s.stem_radius as f32],
                    )
                    .with_centers([v3(&s.stem_center)])
                    .with_quaternions([quat(&s.stem_rotation)])
                    .with_colors([rerun::Color::from_rgb(150, 150, 160)])
                    .with_fill_mode(rerun::FillMode::Solid),
                )
                .map_err(rr)?;
            self.rec
                .log_static(
                    format!("{p}/base"),
                    &rerun::Boxes3D::from_centers_and_half_sizes([v3(&s.base_center)], [v3(&s.base_half)])
                        .with_quaternions([quat(&s.base_rotation)])
                        .with_colors([rerun::Color::from_rgb(40, 40, 48)])
                        .with_fill_mode(rerun::FillMode::Solid),
                )
                .map_err(rr)?;
        }
        Ok(())
    }

    fn log_poses(&self, poses: &[Isometry3<f64>]) {
        if let Some((m, _)) = &self.mech {
            for (l, link) in m.links.iter().enumerate() {
                let _ = self
                    .rec
                    .log(format!("machine/{}", link.name), &transform(&poses[l]));
            }
        }
    }

    /// Flush everything (the histories of the twin go out as columns).
    pub fn finish(mut self) -> Result<(), VizError> {
        self.flush_twin()?;
        self.rec.flush_blocking().map_err(rr)
    }

    fn flush_twin(&mut self) -> Result<(), VizError> {
        let Some((m, _)) = &self.mech else { return Ok(()) };
        if self.twin_rows.is_empty() {
            return Ok(());
        }
        let times = rerun::TimeColumn::new_duration_secs("sim_time", self.twin_rows.iter().map(|(t, _)| *t));
        for (l, link) in m.links.iter().enumerate() {
            let tr: Vec<[f32; 3]> = self
                .twin_rows
                .iter()
                .map(|(_, p)| v3(&p[l].translation.vector))
                .collect();
            let qs: Vec<rerun::Quaternion> = self
                .twin_rows
                .iter()
                .map(|(_, p)| {
                    let q = p[l].rotation.quaternion();
                    rerun::Quaternion::from_xyzw([q.i as f32, q.j as f32, q.k as f32, q.w as f32])
                })
                .collect();
            let cols = rerun::Transform3D::update_fields()
                .with_many_translation(tr)
                .with_many_quaternion(qs)
                .columns_of_unit_batches()
                .map_err(rr)?;
            self.rec
                .send_columns(format!("machine/{}", link.name), [times.clone()], cols)
                .map_err(rr)?;
        }
        self.twin_rows.clear();
        Ok(())
    }
}

fn check_path(path: &Path) -> Result<(), VizError> {
    let err = |m: &str| VizError::Path {
        path: path.display().to_string(),
        message: m.to_string(),
    };
    if path.is_dir() {
        return Err(err("it is a directory"));
    }
    if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent).map_err(|e| err(&format!("cannot create its folder: {e}")))?;
    }
    std::fs::File::create(path).map_err(|e| err(&e.to_string()))?;
    Ok(())
}

impl IdentifyObserver for Recorder {
    fn observe_iter(&mut self, s: &IterState<'_>) {
        self.rec.set_time_sequence("iteration", s.iteration as i64);
        let base = format!("cases/{}/identify", self.case_slug);
        let _ = self.rec.log(
            format!("{base}/residual_rms_mm2"),
            &rerun::Scalars::single(s.residual_rms * 1e6),
        );
        for (u, v) in s.unknowns.iter().zip(s.theta.iter()) {
            let name = slug(&u.to_string());
            let _ = self.rec.log(
                format!("{base}/value_mm/{name}"),
                &rerun::Scalars::single(v * 1e3),
            );
            if let Some(t) = &self.truth {
                let _ = self.rec.log(
                    format!("{base}/error_um/{name}"),
                    &rerun::Scalars::single((v - t.get(*u)) * 1e6),
                );
            }
        }
    }

    fn observe_final(&mut self, r: &Identification) {
        if !r.converged() {
            self.event(
                "WARN",
                format!("case {}: not converged ({:?})", self.case_slug, r.termination),
            );
        }
        if let Some(s) = &r.statistics {
            for combo in s.null_space_text() {
                self.event(
                    "WARN",
                    format!("case {}: not identifiable: {combo}", self.case_slug),
                );
            }
        }
    }
}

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

    fn identify_observer(&mut self) -> Option<&mut dyn IdentifyObserver> {
        Some(self)
    }

    fn case_finished(&mut self, _index: usize, o: &CaseOutcome, _scenario: &Scenario) {
        let base = format!("cases/{}", self.case_slug);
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

impl Recorder {
    /// A recorder on the same stream for the twin's run (the physics source owns it while it
    /// runs): the machine's poses on `sim_time`, the probe's contacts and triggers.
    #[must_use]
    pub fn twin_recorder(&self) -> Self {
        Self {
            rec: self.rec.clone(),
            mech: self.mech.clone(),
            touch: 0,
            case_slug: String::new(),
            truth: None,
            twin_rows: Vec::new(),
            twin_every: self.twin_every,
            contacts: Vec::new(),
        }
    }
}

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
