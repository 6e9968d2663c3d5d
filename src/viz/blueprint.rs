//! The default layout of the viewer: one plot per unit, the 3-D view's eye.

use nalgebra::Vector3;
use rerun::RecordingStream;

use super::draw::{slug, v3};
use super::error::{VizError, rr};
use super::lab::{lab_root, line_slug, series_points};
use super::locate::LabMeasurement;
use crate::lab::LAB_NOMINAL_MODEL;
use crate::metrology::iso10360_2::LineKind;
use crate::scenario::Scenario;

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
    /// The lab day's tabs: `None` without `[qualification]` and `[acceptance]`.
    pub lab: Option<LabLayout>,
}

/// What the lab day of a run measures, for its tabs in the default layout.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct LabLayout {
    /// The models the lab figures are through: `nominal`, then each case's.
    pub models: Vec<String>,
    /// Whether the ISO 10360-2 length test runs (its E plots).
    pub lengths: bool,
}

impl ViewerLayout {
    /// The layout of a run of `scenario` (from the physics twin when `physics`).
    #[must_use]
    pub fn of(scenario: &Scenario, physics: bool) -> Self {
        Self {
            cases: scenario.cases.iter().map(|c| c.name.clone()).collect(),
            physics,
            focus: scenario.artifacts.first().map(|a| a.center),
            lab: crate::lab::has_lab_day(scenario).then(|| LabLayout {
                models: std::iter::once(LAB_NOMINAL_MODEL.to_string())
                    .chain(scenario.cases.iter().map(|c| c.name.clone()))
                    .collect(),
                lengths: crate::lab::length_test_runs(scenario),
            }),
        }
    }
}

/// The eye of the 3-D view: from the front right, above, looking at `focus` (the sphere) from
/// far enough to see the effector, its rods and the carriages (m).
pub(super) fn eye(focus: Option<Vector3<f64>>) -> (Vector3<f64>, Vector3<f64>) {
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

/// A lab-day tab of the default layout: one model's figures.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LabTab {
    /// Its title.
    pub name: String,
    /// The model.
    pub model: String,
    /// The 3-D view's title and its entity queries (the model's lab entities, the artifacts).
    pub spatial: (String, Vec<String>),
    /// The E-against-length plots (µm on `length_mm`): the gauges', the ball bars'.
    pub plots: Vec<PlotView>,
    /// The figures' text view (its entity).
    pub figures: String,
}

/// The lab day's tabs of the default layout, one per model (none without a lab day): the 3-D
/// view of the qualification, the ISO 10360-5 points and the ISO 10360-2 gauges and ball bars
/// through the model; the E plots of the gauges and of the ball bars with ±MPE_E (when the
/// length test runs); the figures.
#[must_use]
pub fn lab_tabs(layout: &ViewerLayout) -> Vec<LabTab> {
    let Some(lab) = &layout.lab else {
        return Vec::new();
    };
    lab.models
        .iter()
        .map(|model| {
            let root = format!("/{}", lab_root(model));
            let when = if model == LAB_NOMINAL_MODEL {
                "before calibration"
            } else {
                "after calibration"
            };
            let plot = |what: &str, leaf: &str| PlotView {
                name: format!("ISO 10360-2 {what}, {model}: E (µm) against L (mm, timeline length_mm)"),
                unit: "µm",
                origin: format!("{root}/iso10360_2"),
                contents: vec![
                    format!("+ {root}/iso10360_2/{leaf}/**"),
                    format!("+ {root}/iso10360_2/mpe_um/**"),
                ],
            };
            let plots = if lab.lengths {
                vec![plot("gauges", "E_um"), plot("ball bars", "ball_bar_E_um")]
            } else {
                Vec::new()
            };
            LabTab {
                name: format!("Lab day: {model} ({when})"),
                model: model.clone(),
                spatial: (
                    format!("{model}: qualification, ISO 10360-5, ISO 10360-2 (3-D, m)"),
                    vec![format!("+ {root}/**"), "+ /artifacts/**".into()],
                ),
                plots,
                figures: format!("{root}/figures"),
            }
        })
        .collect()
}

/// The entity queries of the run's 3-D view ("Machine, sphere and touches"): everything but
/// the lab day's figures per model (each model's tab has its own), and with a lab day the
/// locations of its spheres before the qualification and the probing test
/// (`lab/{qualification,probing}/locations/**`, in the controller's frame before calibration,
/// beside the cases' locations).
#[must_use]
pub fn run_view_contents(layout: &ViewerLayout) -> Vec<String> {
    let mut v = vec!["+ /**".to_string(), "- /lab/**".to_string()];
    if layout.lab.is_some() {
        for m in [LabMeasurement::Qualification, LabMeasurement::Probing] {
            v.push(format!("+ /lab/{}/locations/**", m.slug()));
        }
    }
    v
}

/// The default layout: the 3-D view beside the plots, one view per unit (µm, mm, mm²: no
/// view mixes them), and the event log; the 3-D view's eye (its blueprint path and position).
pub(super) fn blueprint(layout: &ViewerLayout) -> (rerun::blueprint::Blueprint, String) {
    use rerun::blueprint::TextDocumentView;
    use rerun::blueprint::components::{PanelState, PlayState};
    use rerun::blueprint::{
        Blueprint, BlueprintPanel, ContainerLike, Horizontal, SelectionPanel, Spatial3DView, Tabs,
        TextLogView, TimePanel, TimeSeriesView, Vertical,
    };
    let spatial: ContainerLike = Spatial3DView::new("Machine, sphere and touches")
        .with_origin("/")
        .with_contents(run_view_contents(layout))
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
    let run = Horizontal::new([
        spatial,
        Vertical::new([
            Tabs::new(plots).into(),
            TextLogView::new("Events").with_origin("/events").into(),
        ])
        .with_row_shares([3.0, 2.0])
        .into(),
    ])
    .with_column_shares([3.0, 2.0]);
    let tabs = lab_tabs(layout);
    let root: ContainerLike = if tabs.is_empty() {
        run.into()
    } else {
        let mut all: Vec<ContainerLike> = vec![run.with_name("Run").into()];
        for t in tabs {
            let root = format!("/{}", lab_root(&t.model));
            let mut right: Vec<ContainerLike> = t
                .plots
                .into_iter()
                .map(|v| {
                    let mut view = TimeSeriesView::new(v.name)
                        .with_origin(v.origin)
                        .with_contents(v.contents);
                    // Each repetition a point, each line its own series.
                    for line in LineKind::ALL {
                        for (leaf, marker) in [
                            ("E_um", rerun::components::MarkerShape::Circle),
                            ("ball_bar_E_um", rerun::components::MarkerShape::Diamond),
                        ] {
                            view = view.with_override(
                                format!("{root}/iso10360_2/{leaf}/{}", line_slug(line)),
                                &series_points(line, marker),
                            );
                        }
                    }
                    view.into()
                })
                .collect();
            right.push(
                TextDocumentView::new(format!("Figures through {}", t.model))
                    .with_origin(t.figures)
                    .into(),
            );
            let n = right.len();
            let mut shares = vec![3.0f32; n];
            shares[n - 1] = 2.0;
            all.push(
                Horizontal::new([
                    Spatial3DView::new(t.spatial.0)
                        .with_origin("/")
                        .with_contents(t.spatial.1)
                        .into(),
                    Vertical::new(right).with_row_shares(shares).into(),
                ])
                .with_column_shares([2.0, 3.0])
                .with_name(t.name)
                .into(),
            );
        }
        Tabs::new(all).into()
    };
    let bp = Blueprint::new(root)
        .with_blueprint_panel(BlueprintPanel::new().with_state(PanelState::Collapsed))
        .with_selection_panel(SelectionPanel::new().with_state(PanelState::Collapsed))
        .with_time_panel(time);
    (bp, eye_path)
}

/// Send the default layout of `layout` on `rec`, with the 3-D view's eye: the SDK's blueprint
/// has no eye for a 3-D view, so its messages are taken from a memory stream and the eye is
/// added to the same blueprint store before the activation.
pub(super) fn send_blueprint(rec: &RecordingStream, layout: &ViewerLayout) -> Result<(), VizError> {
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
