//! Rerun logging: the machine, the artifacts, the touches, the identification and the
//! verification, as observers of the runner, the solver and the twin. The math modules never
//! import rerun; this module implements their observer traits.
//!
//! Entity paths: `machine/<URDF link>` (shapes static, poses as `Transform3D`; the probe's
//! `probe_body`, `stylus` and `ball` links move with the `effector`), `artifacts/sphere<k>`
//! (the ball, `/stem` a cylinder, `/base` a box, where the twin's obstacles are),
//! `cases/<case>/…` (touch path, triggers, identification scalars, verification; with
//! `[cycle] locate` the spheres' locations under `locations/sphere<k>/`, see `locate.rs`), `lab/<model>/…`
//! (the lab day through each model: qualification, ISO 10360-5, ISO 10360-2; see `lab.rs`;
//! with `[cycle] locate` the lab spheres' locations under
//! `lab/{qualification,probing}/locations/sphere<k>/`), `probe/…`
//! (physics runs: `deflection_um`, and at each touch `contact`, `contacts` (all so far),
//! `trigger`, `trigger_normal`), `events` (`TextLog`), `session/…` (an I++ DME session: [`SessionRecorder`]).
//! Timelines: `touch` (analytic runs), `iteration` (identification), `sim_time` (twin),
//! `length_mm` (the ISO 10360-2 plots' x axis: E against the calibrated length),
//! `session_time` (a served session's clock). 3-D positions are f32 in rerun (a step of
//! ~30 nm at 0.3 m), so micrometre errors are logged as f64 scalars and as error vectors
//! magnified by a stated power of ten ([`magnification`]). The default layout
//! ([`ViewerLayout`]) gives each unit its own plot ([`plot_views`]).

mod blueprint;
mod cycle;
mod draw;
mod error;
mod lab;
mod locate;
mod recorder;
mod runner;
mod session;
mod solver;
mod twin;

pub use blueprint::{LabLayout, LabTab, PlotView, ViewerLayout, lab_tabs, plot_views, run_view_contents};
pub use draw::{ERROR_ARROW_MAX, StandShapes, magnification, stand_shapes};
pub use error::VizError;
pub use lab::{LENGTH_TIMELINE, lab_root, line_slug, plotted_length_mm};
pub use locate::{LabMeasurement, lab_location_root, location_root};
pub use recorder::{Recorder, Target};
pub use session::{SESSION_TIME, SessionRecorder};
