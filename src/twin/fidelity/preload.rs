//! Check (d): preload — the axial force the nuts carry equals the statics of the rods.

#[allow(clippy::wildcard_imports)]
use super::*;

/// One axis of check (d).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PreloadAxis {
    /// Axis.
    pub axis: usize,
    /// Outward force of the carriage on the nut in the twin (N).
    pub twin: f64,
    /// The same by the statics (N).
    pub statics: f64,
    /// Within [`PRELOAD_TOLERANCE`].
    pub passed: bool,
}

/// Result of check (d).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PreloadCheck {
    /// The pose (m).
    pub at: [f64; 3],
    /// Per axis.
    pub axes: Vec<PreloadAxis>,
    /// All axes within the tolerance.
    pub passed: bool,
}

/// Check (d): at rest at each pose, with the guide friction off (it would take an indefinite
/// share of the load at rest), the twin's nut forces against the statics of the rods.
pub fn preload_check(
    mech: &Mechanism,
    cfg: TwinConfig,
    poses: &[Vector3<f64>],
) -> Result<Vec<PreloadCheck>, TwinError> {
    let vl = mech.virtual_link()?;
    let mut m = mech.without_imperfections();
    for axis in 0..3 {
        let name = m.joints[vl.guide_joint[axis]].name.clone();
        apply(&mut m, &name, Override::Friction(0.0))?;
    }
    let mass = m.mass_model(cfg.gravity)?;
    let mut twin = Twin::new(m, cfg)?;
    let mut out = Vec::new();
    for at in poses {
        twin.move_to(at, &mut ())?;
        let s = virtual_statics(&mass, &vl.params, at, &Vector3::zeros())?;
        let axes: Vec<PreloadAxis> = (0..3)
            .map(|axis| {
                let t = twin.screw_force(axis);
                let st = s.carriage_load[axis];
                PreloadAxis {
                    axis,
                    twin: t,
                    statics: st,
                    passed: (t - st).abs() <= PRELOAD_TOLERANCE * st.abs(),
                }
            })
            .collect();
        out.push(PreloadCheck {
            at: (*at).into(),
            passed: axes.iter().all(|a| a.passed),
            axes,
        });
    }
    Ok(out)
}
