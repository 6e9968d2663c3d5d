//! `[plan]`: the point layout and the point counts.

use super::Validator;
use crate::loader::spans::Seg;
use crate::plan::Layout;
use crate::scenario::ScenarioError;
use crate::scenario::file::{LayoutName, PlanFile};

impl Validator<'_> {
    pub(crate) fn plan(&self, plan: &PlanFile) -> Result<Layout, ScenarioError> {
        let v = self;
        let k = Seg::Key;
        let layout = match plan.layout {
            LayoutName::Full => Layout::Full,
            LayoutName::Iso10360 => Layout::Iso10360,
            LayoutName::Cap => {
                let path = [k("plan"), k("max_polar_deg")];
                let deg = plan.max_polar_deg.ok_or_else(|| {
                    v.err(
                        &path,
                        "layout \"cap\" needs max_polar_deg (degrees from the pole)",
                    )
                })?;
                if !(deg.is_finite() && deg > 0.0 && deg <= 180.0) {
                    return Err(v.err(
                        &path,
                        format!("expected an angle in (0, 180] degrees, found {deg}"),
                    ));
                }
                Layout::Cap {
                    max_polar: deg.to_radians(),
                }
            }
        };
        if plan.points_total.is_some() && plan.points_per_sphere.is_some() {
            return Err(v.err(
                &[k("plan"), k("points_per_sphere")],
                "give either points_total or points_per_sphere, not both",
            ));
        }
        Ok(layout)
    }
}
