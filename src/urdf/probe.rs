//! `<pcmm:probe>`: the touch-trigger probe of the machine, into a [`ProbeSpec`].

use super::UrdfError;
use super::xml::Ctx;
use crate::mechanism::{LinkDesc, ProbeSpec, STIFFNESS_RANGE_N_PER_MM, ShapeKind, TRIGGER_FORCE_RANGE_N};

impl Ctx<'_> {
    /// `<pcmm:probe ball=… trigger_force_lateral_n=… …/>`: the touch-trigger probe; every value
    /// positive (or ≥ 0 where zero means none), defaults those of a TP20-class probe.
    pub(super) fn probe(
        &self,
        e: roxmltree::Node<'_, '_>,
        links: &[LinkDesc],
        find_link: &dyn Fn(&str) -> Option<usize>,
    ) -> Result<ProbeSpec, UrdfError> {
        const ATTRS: [&str; 11] = [
            "ball",
            "trigger_force_lateral_n",
            "trigger_force_axial_n",
            "stiffness_lateral_n_per_mm",
            "stiffness_axial_n_per_mm",
            "lobing_um",
            "lobing_phase_deg",
            "repeatability_sigma_um",
            "latency_us",
            "overtravel_mm",
            "overtravel_stiffness_n_per_mm",
        ];
        self.only_attrs(e, &ATTRS)?;
        let err = |m: String| self.elem_err(e, "pcmm:probe".into(), m);
        let name = e
            .attribute("ball")
            .ok_or_else(|| err("missing attribute `ball` (the link of the stylus ball)".into()))?;
        let ball = find_link(name).ok_or_else(|| err(format!("ball link `{name}` does not exist")))?;
        let radius = links[ball]
            .collisions
            .iter()
            .find_map(|c| match c.kind {
                ShapeKind::Sphere { radius } => Some(radius),
                _ => None,
            })
            .ok_or_else(|| {
                err(format!(
                    "ball link `{name}` has no sphere collision shape (the stylus ball)"
                ))
            })?;
        let d = ProbeSpec::tp20(ball, radius);
        // Each value in its physical range (in the attribute's unit), scaled to SI.
        let get =
            |attr: &str, default: f64, scale: f64, range: (f64, f64), unit: &str| -> Result<f64, UrdfError> {
                Ok(self.ranged(e, attr, Some(default / scale), range, unit)? * scale)
            };
        let pos = |attr: &str, default: f64, scale: f64, max: f64, unit: &str| -> Result<f64, UrdfError> {
            let v = get(attr, default, scale, (0.0, max), unit)?;
            if v > 0.0 {
                Ok(v)
            } else {
                Err(err(format!("attribute `{attr}` = 0: expected a value > 0")))
            }
        };
        // Forces and stiffnesses in the physical ranges of a TP20-class probe (as `[probe]`).
        let (force, stiffness) = (TRIGGER_FORCE_RANGE_N, STIFFNESS_RANGE_N_PER_MM);
        let spec = ProbeSpec {
            ball,
            ball_radius: radius,
            trigger_force_lateral: get(
                "trigger_force_lateral_n",
                d.trigger_force_lateral,
                1.0,
                force,
                "N",
            )?,
            trigger_force_axial: get("trigger_force_axial_n", d.trigger_force_axial, 1.0, force, "N")?,
            stiffness_lateral: get(
                "stiffness_lateral_n_per_mm",
                d.stiffness_lateral,
                1e3,
                stiffness,
                "N/mm",
            )?,
            stiffness_axial: get(
                "stiffness_axial_n_per_mm",
                d.stiffness_axial,
                1e3,
                stiffness,
                "N/mm",
            )?,
            lobing: get("lobing_um", d.lobing, 1e-6, (0.0, 1000.0), "µm")?,
            lobing_phase: get("lobing_phase_deg", 0.0, 1.0, (-360.0, 360.0), "degrees")?.to_radians(),
            repeatability: get(
                "repeatability_sigma_um",
                d.repeatability,
                1e-6,
                (0.0, 1000.0),
                "µm",
            )?,
            latency: get("latency_us", d.latency, 1e-6, (0.0, 1e6), "µs")?,
            overtravel: pos("overtravel_mm", d.overtravel, 1e-3, 100.0, "mm")?,
            // A touch-trigger probe's overtravel spring is soft (~0.1-2 N/mm): one stiffer
            // than the machine would stop the approach at the seat (1e6 N/mm: no trigger).
            overtravel_stiffness: get(
                "overtravel_stiffness_n_per_mm",
                d.overtravel_stiffness,
                1e3,
                (0.0, 100.0),
                "N/mm",
            )?,
            line: self.line(e),
        };
        if !spec.is_valid() {
            return Err(err("the lobing is as large as the smallest pre-travel: the probe would trigger on touch in some direction".into()));
        }
        if let Some(m) = spec.scatter_problem() {
            return Err(err(m));
        }
        Ok(spec)
    }
}
