//! The recording: where it goes, the stream, the machine and artifacts logged once.

use std::path::Path;

use nalgebra::Isometry3;
use rerun::RecordingStream;

use super::blueprint::{ViewerLayout, send_blueprint};
use super::draw::{color, quat, stand_shapes, transform, v3};
use super::error::{VizError, rr};
use crate::identify::Model;
use crate::mechanism::{Mechanism, ShapeKind, VirtualLink};
use crate::scenario::Scenario;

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
    pub(super) rec: RecordingStream,
    pub(super) mech: Option<(Mechanism, VirtualLink)>,
    pub(super) touch: i64,
    pub(super) case_slug: String,
    pub(super) truth: Option<Model>,
    pub(super) twin_rows: Vec<(f64, Vec<Isometry3<f64>>)>,
    pub(super) twin_every: u64,
    pub(super) contacts: Vec<[f32; 3]>,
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

    pub(super) fn with_stream(rec: RecordingStream) -> Self {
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

    pub(super) fn event(&self, level: &str, text: impl Into<String>) {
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

    pub(super) fn log_poses(&self, poses: &[Isometry3<f64>]) {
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

    pub(super) fn flush_twin(&mut self) -> Result<(), VizError> {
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

pub(super) fn check_path(path: &Path) -> Result<(), VizError> {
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
