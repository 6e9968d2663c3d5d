//! Every plan a run of the scenario probes: each case's points, the qualification's points on
//! the reference sphere and the ISO 10360-5 test's points on its sphere; all on the true
//! spheres (a physics source moves them to where the user believes the spheres are).

use nalgebra::{Rotation3, Vector3};

use super::Scenario;
use super::lab_sections::QualificationSpec;
use crate::plan::{Layout, PlannedPoint, normals};

/// The ISO 10360-5 test's pattern is the qualification's turned by this much about the stylus
/// axis (degrees): the test probes the sphere anew, at points the qualification did not use
/// (ISO 10360-5 leaves the pattern's orientation free).
pub const PROBING_TEST_TURN_DEG: f64 = 11.25;

/// The planned points on sphere `k` with the normals of `layout` (`count` of them), turned
/// by `turn` (rad) about +z.
fn sphere_plan(s: &Scenario, k: usize, layout: Layout, count: usize, turn: f64) -> Vec<PlannedPoint> {
    let a = &s.artifacts[k];
    let r = a.radius + s.ball_radius;
    let rot = Rotation3::from_axis_angle(&Vector3::z_axis(), turn);
    normals(layout, count)
        .into_iter()
        .map(|n0| {
            let n = rot * n0;
            PlannedPoint {
                sphere: k,
                normal: n,
                tip: a.center + n * r,
                direction: -n,
            }
        })
        .collect()
}

fn layout_of(spec: &QualificationSpec) -> Layout {
    if spec.points == 25 {
        Layout::Iso10360
    } else {
        Layout::Cap {
            max_polar: spec.max_polar,
        }
    }
}

/// The qualification's points on the reference sphere (`None` without `[qualification]`).
#[must_use]
pub fn qualification_plan(s: &Scenario) -> Option<Vec<PlannedPoint>> {
    let q = s.qualification.as_ref()?;
    Some(sphere_plan(s, q.artifact, layout_of(q), q.points, 0.0))
}

/// The ISO 10360-5 test's 25 points on its sphere (`None` without `[acceptance]`).
#[must_use]
pub fn probing_test_plan(s: &Scenario) -> Option<Vec<PlannedPoint>> {
    let a = s.acceptance.as_ref()?;
    Some(sphere_plan(
        s,
        a.probing_sphere,
        Layout::Iso10360,
        25,
        PROBING_TEST_TURN_DEG.to_radians(),
    ))
}

impl Scenario {
    /// The planned point `p` as the program commands it: on its sphere's nominal centre, where
    /// the user believes the sphere is (a physics run probes so).
    #[must_use]
    pub fn commanded(&self, p: &PlannedPoint) -> PlannedPoint {
        let a = &self.artifacts[p.sphere];
        PlannedPoint {
            tip: p.tip - a.center + a.nominal_center,
            ..*p
        }
    }

    /// Every distinct plan a run probes, in the order it probes them: the cases' (a plan two
    /// cases share once), then the qualification's and the probing test's.
    #[must_use]
    pub fn plans(&self) -> Vec<Vec<PlannedPoint>> {
        let mut plans: Vec<Vec<PlannedPoint>> = Vec::new();
        let lab = [qualification_plan(self), probing_test_plan(self)];
        for p in self
            .cases
            .iter()
            .map(|c| self.plan_for(c))
            .chain(lab.into_iter().flatten())
        {
            if !plans.contains(&p) {
                plans.push(p);
            }
        }
        plans
    }
}
