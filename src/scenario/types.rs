//! The validated scenario: every value SI, no file text.

use nalgebra::Vector3;

use super::{Mode, ProbeOverrides, TwinSettings};
use crate::cycle::{CycleSettings, LocateSettings};
use crate::identify::{Model, Unknown};
use crate::kinematics::{Params, SingularityLimits, Stroke};
use crate::plan::{Layout, PlannedPoint, VerificationVolume, plan, split_evenly};
use crate::probe::ArtifactStand;

/// One sphere artifact, SI.
#[derive(Debug, Clone, PartialEq)]
pub struct Artifact {
    /// True centre (m).
    pub center: Vector3<f64>,
    /// Centre as known before calibration (m).
    pub nominal_center: Vector3<f64>,
    /// Sphere radius (m), without the probe ball.
    pub radius: f64,
    /// The sphere on its stem and base, where it really is.
    pub stand: ArtifactStand,
}

/// One identification case.
#[derive(Debug, Clone, PartialEq)]
pub struct Case {
    /// Column title.
    pub name: String,
    /// The unknowns, in the order given.
    pub unknowns: Vec<Unknown>,
    /// Spheres touched (0-based).
    pub spheres: Vec<usize>,
    /// The rod lengths a publication identified for this case (m), to compare with.
    pub paper_rods: Option<[f64; 3]>,
}

/// A validated scenario, all values SI.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// Name.
    pub name: String,
    /// Description.
    pub description: String,
    /// Seed of every random draw.
    pub seed: u64,
    /// Monte-Carlo repeats (≥ 1).
    pub repeats: usize,
    /// Parameters believed before calibration.
    pub nominal: Params,
    /// True parameters.
    pub truth: Params,
    /// Virtual carriage stroke.
    pub stroke: Stroke,
    /// Singularity limits for planned touches.
    pub limits: SingularityLimits,
    /// Probe-ball radius (m).
    pub ball_radius: f64,
    /// Sphere artifacts.
    pub artifacts: Vec<Artifact>,
    /// Point layout.
    pub layout: Layout,
    /// Points per case (split over its spheres), or
    pub points_total: Option<usize>,
    /// points per sphere.
    pub points_per_sphere: Option<usize>,
    /// Encoder noise σ (m).
    pub sigma_q: f64,
    /// Verification volume.
    pub volume: VerificationVolume,
    /// Verification points.
    pub verification_points: usize,
    /// Identification cases.
    pub cases: Vec<Case>,
    /// The physics twin's description and overrides.
    pub twin: TwinSettings,
    /// Where the touches come from.
    pub mode: Mode,
    /// The scenario's changes to the URDF's probe.
    pub probe: ProbeOverrides,
    /// The probing cycle (physics mode).
    pub cycle: CycleSettings,
    /// Locate each sphere before its plan's points (physics mode, `[cycle] locate`), with these
    /// settings; `None` to run the plan on the nominal centres.
    pub locate: Option<LocateSettings>,
    /// Run the attribution of the physics errors to each imperfection too.
    pub attribution: bool,
    /// The `[sweep]` grid, when the file has one.
    pub sweep: Option<super::sweep::SweepSpec>,
    /// Qualify the probe on a reference sphere before the cases.
    pub qualification: Option<super::lab_sections::QualificationSpec>,
    /// The acceptance tests after the calibration.
    pub acceptance: Option<super::lab_sections::AcceptanceSpec>,
    /// The stylus the identification assumes: `None` for the nominal ball; the qualified
    /// probe (its effective radius, and its map per touch) when the run qualified it.
    pub fit_probe: Option<crate::metrology::qualification::QualifiedProbe>,
}

impl Scenario {
    /// Number of points on each of the case's spheres.
    #[must_use]
    pub fn point_counts(&self, case: &Case) -> Vec<usize> {
        match (self.points_total, self.points_per_sphere) {
            (_, Some(n)) => vec![n; case.spheres.len()],
            (Some(t), None) => split_evenly(t, case.spheres.len()),
            (None, None) => vec![25; case.spheres.len()],
        }
    }

    /// Planned touches of `case`, on the true sphere positions.
    #[must_use]
    pub fn plan_for(&self, case: &Case) -> Vec<PlannedPoint> {
        let centers: Vec<_> = case.spheres.iter().map(|&k| self.artifacts[k].center).collect();
        let radii: Vec<_> = case
            .spheres
            .iter()
            .map(|&k| self.artifacts[k].radius + self.ball_radius)
            .collect();
        let mut points = plan(self.layout, &centers, &radii, &self.point_counts(case));
        for p in &mut points {
            p.sphere = case.spheres[p.sphere];
        }
        points
    }

    /// The model as known before calibration: nominal parameters and nominal sphere centres;
    /// the stylus at its qualified radius once qualified ([`Scenario::fit_probe`]).
    #[must_use]
    pub fn nominal_model(&self) -> Model {
        let ball = self
            .fit_probe
            .as_ref()
            .map_or(self.ball_radius, |p| p.effective_radius_m);
        Model {
            params: self.nominal,
            centers: self.artifacts.iter().map(|a| a.nominal_center).collect(),
            radii: self.artifacts.iter().map(|a| a.radius + ball).collect(),
            backlash: crate::identify::Backlash::default(),
            probe_offsets: Vec::new(),
        }
    }

    /// The true model.
    #[must_use]
    pub fn true_model(&self) -> Model {
        Model {
            params: self.truth,
            centers: self.artifacts.iter().map(|a| a.center).collect(),
            radii: self
                .artifacts
                .iter()
                .map(|a| a.radius + self.ball_radius)
                .collect(),
            backlash: crate::identify::Backlash::default(),
            probe_offsets: Vec::new(),
        }
    }
}
