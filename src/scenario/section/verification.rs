//! `[verification]`: the volume and the number of points.

use super::Validator;
use crate::loader::spans::Seg;
use crate::plan::VerificationVolume;
use crate::scenario::ScenarioError;
use crate::scenario::file::VerificationFile;
use crate::scenario::limits::MAX_VERIFICATION_POINTS;

impl Validator<'_> {
    pub(crate) fn verification(
        &self,
        vf: &VerificationFile,
    ) -> Result<(usize, VerificationVolume), ScenarioError> {
        let v = self;
        let k = Seg::Key;
        let verification_points = v.count(
            &[k("verification"), k("points")],
            vf.points,
            MAX_VERIFICATION_POINTS,
            "points",
        )?;
        let volume = VerificationVolume {
            radius: v.positive_mm(&[k("verification"), k("radius_mm")], vf.radius_mm)?,
            z_min: v.coordinate_mm(&[k("verification"), k("z_min_mm")], vf.z_min_mm)?,
            z_max: v.coordinate_mm(&[k("verification"), k("z_max_mm")], vf.z_max_mm)?,
        };
        if volume.z_min >= volume.z_max {
            return Err(v.err(
                &[k("verification"), k("z_max_mm")],
                "expected z_max_mm > z_min_mm",
            ));
        }
        Ok((verification_points, volume))
    }
}
