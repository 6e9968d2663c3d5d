//! `[probe]`: the ball, and the overrides of the URDF's probe.

use super::Validator;
use crate::loader::spans::Seg;
use crate::mechanism::{STIFFNESS_RANGE_N_PER_MM, TRIGGER_FORCE_RANGE_N};
use crate::scenario::ProbeOverrides;
use crate::scenario::ScenarioError;
use crate::scenario::file::ProbeFile;
use crate::scenario::limits::MAX_PROBE_SCATTER_UM;

const MM: f64 = 1e-3;

impl Validator<'_> {
    pub(crate) fn ball_radius(&self, pf: &ProbeFile) -> Result<f64, ScenarioError> {
        let v = self;
        let k = Seg::Key;
        // A touch-trigger probe has a stylus ball: 0 passed here and refused every point of a
        // physics run (no ball to touch with).
        let ball_radius = v.positive_mm(&[k("probe"), k("ball_diameter_mm")], pf.ball_diameter_mm)? / 2.0;
        Ok(ball_radius)
    }
}

impl Validator<'_> {
    pub(crate) fn probe(&self, pf: &ProbeFile) -> Result<ProbeOverrides, ScenarioError> {
        let v = self;
        let k = Seg::Key;
        let probe_key = |key: &'static str| [k("probe"), k(key)];
        // Forces and stiffnesses in the physical ranges of a TP20-class probe (as in the URDF),
        // lengths and times as stated.
        let opt_in = |key: &'static str, x: Option<f64>, range: (f64, f64), unit: &str, scale: f64| {
            x.map(|x| v.within(&probe_key(key), x, range, unit).map(|x| x * scale))
                .transpose()
        };
        let opt_pos = |key: &'static str, x: Option<f64>, max: f64, unit: &str, scale: f64| {
            x.map(|x| v.positive_upto(&probe_key(key), x, max, unit).map(|x| x * scale))
                .transpose()
        };
        let opt_nonneg = |key: &'static str, x: Option<f64>, max: f64, unit: &str, scale: f64| {
            x.map(|x| {
                v.non_negative_upto(&probe_key(key), x, max, unit)
                    .map(|x| x * scale)
            })
            .transpose()
        };
        let probe = ProbeOverrides {
            trigger_force_lateral: opt_in(
                "trigger_force_lateral_n",
                pf.trigger_force_lateral_n,
                TRIGGER_FORCE_RANGE_N,
                "N",
                1.0,
            )?,
            trigger_force_axial: opt_in(
                "trigger_force_axial_n",
                pf.trigger_force_axial_n,
                TRIGGER_FORCE_RANGE_N,
                "N",
                1.0,
            )?,
            stiffness_lateral: opt_in(
                "stiffness_lateral_n_per_mm",
                pf.stiffness_lateral_n_per_mm,
                STIFFNESS_RANGE_N_PER_MM,
                "N/mm",
                1e3,
            )?,
            stiffness_axial: opt_in(
                "stiffness_axial_n_per_mm",
                pf.stiffness_axial_n_per_mm,
                STIFFNESS_RANGE_N_PER_MM,
                "N/mm",
                1e3,
            )?,
            lobing: opt_nonneg("lobing_um", pf.lobing_um, MAX_PROBE_SCATTER_UM, "µm", 1e-6)?,
            lobing_phase: opt_nonneg(
                "lobing_phase_deg",
                pf.lobing_phase_deg.map(f64::abs),
                360.0,
                "degrees (magnitude)",
                1.0,
            )?
            .and(pf.lobing_phase_deg.map(f64::to_radians)),
            repeatability: opt_nonneg(
                "repeatability_sigma_um",
                pf.repeatability_sigma_um,
                MAX_PROBE_SCATTER_UM,
                "µm",
                1e-6,
            )?,
            latency: opt_nonneg("latency_us", pf.latency_us, 1e6, "µs", 1e-6)?,
            overtravel: opt_pos("overtravel_mm", pf.overtravel_mm, 100.0, "mm", MM)?,
        };
        Ok(probe)
    }
}
