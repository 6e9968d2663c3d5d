//! `[machine]`: the nominal and true parameters and the stroke.

use super::Validator;
use crate::kinematics::{Params, Stroke};
use crate::loader::spans::Seg;
use crate::scenario::ScenarioError;
use crate::scenario::file::{MachineFile, ParamsFile};

impl Validator<'_> {
    pub(crate) fn machine(&self, m: &MachineFile) -> Result<(Params, Params, Stroke), ScenarioError> {
        let v = self;
        let k = Seg::Key;
        let nominal = v.params(&m.nominal, &[k("machine"), k("nominal")])?;
        let truth = v.params(&m.truth, &[k("machine"), k("true")])?;
        let stroke_path = [k("machine"), k("stroke_mm")];
        let [smin, smax] = m.stroke_mm;
        let stroke = Stroke {
            min: v.coordinate_mm(&[k("machine"), k("stroke_mm"), Seg::Index(0)], smin)?,
            max: v.coordinate_mm(&[k("machine"), k("stroke_mm"), Seg::Index(1)], smax)?,
        };
        if stroke.min >= stroke.max {
            return Err(v.err(
                &stroke_path,
                format!("expected [min, max] with min < max, found [{smin}, {smax}]"),
            ));
        }
        Ok((nominal, truth, stroke))
    }
}

impl Validator<'_> {
    /// Virtual-link parameters in mm at `base` (a table of a scenario, or a parameter file).
    pub(crate) fn params(&self, p: &ParamsFile, base: &[Seg<'_>]) -> Result<Params, ScenarioError> {
        let mut rod = [0.0; 3];
        let mut dq = [0.0; 3];
        for i in 0..3 {
            let path = [base, &[Seg::Key("rod_length_mm"), Seg::Index(i)]].concat();
            rod[i] = self.positive_mm(&path, p.rod_length_mm[i])?;
            let path = [base, &[Seg::Key("carriage_offset_error_mm"), Seg::Index(i)]].concat();
            dq[i] = self.coordinate_mm(&path, p.carriage_offset_error_mm[i])?;
        }
        let path = [base, &[Seg::Key("probe_length_mm")]].concat();
        let probe = self.positive_mm(&path, p.probe_length_mm)?;
        Ok(Params { rod, dq, probe })
    }
}
