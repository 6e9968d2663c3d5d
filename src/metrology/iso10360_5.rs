//! ISO 10360-5 probing test: form and size of a least-squares sphere through probe-corrected
//! points on a reference sphere.
//!
//! Correction, per touch: the contact normal is taken radial from the centre of a free-radius
//! fit of the ball centres, `n_i = (m_i − c0)/‖m_i − c0‖`, and the surface point is
//! `p_i = m_i − r_eff(n_i)·n_i` with the qualified probe's effective radius along n_i (one
//! number, or the map's value when the probe has a map: [`QualifiedProbe::radius_along`]).
//! The points p_i are fitted by a free-radius least-squares sphere (with a map, the normals are
//! taken again from that fit's centre until it stays put);
//! - `P_Form.Sph.1x25::SS:Tact` = max − min of its radial residuals,
//! - `P_Size.Sph.1x25::SS:Tact` = |2ρ − D|, D the certified diameter.
//!
//! With a constant r_eff the correction moves every point radially by the same amount: the
//! residuals are those of the ball centres and the diameter is theirs less 2·r_eff. The
//! pattern is ISO 10360-5's 25 points ([`iso10360_5_normals`]); other counts are evaluated the
//! same way and labelled with their count (`1xN`).

use nalgebra::Vector3;
use thiserror::Error;

use super::qualification::{QualifiedProbe, ReferenceSphere};
use super::sphere_fit::{SphereFit, SphereFitError, SphereFitSettings, fit_sphere};
use super::touch::{ProbeTouch, TouchError, check_into_surface, checked};
use crate::plan::{Layout, normals};

/// The 25 outward normals of the ISO 10360-5 pattern (stylus along −z): the pole, 4 at 22.5°
/// from it, 8 at 45°, 4 at 67.5° and 8 on the equator, rings turned against each other
/// ([`crate::plan::Layout::Iso10360`]).
#[must_use]
pub fn iso10360_5_normals() -> Vec<Vector3<f64>> {
    normals(Layout::Iso10360, 25)
}

/// The planned ball centres at contact and approach directions of the ISO 10360-5 pattern on a
/// sphere of centre `centre` (m) and diameter `diameter_m` (m), probed with a ball of radius
/// `ball_radius_m` (m): `centre + (D/2 + r)·n`, approached along `−n`.
#[must_use]
pub fn iso10360_5_plan(centre: &Vector3<f64>, diameter_m: f64, ball_radius_m: f64) -> Vec<ProbeTouch> {
    let r = diameter_m / 2.0 + ball_radius_m;
    iso10360_5_normals()
        .into_iter()
        .map(|n| ProbeTouch::new(centre + n * r, -n))
        .collect()
}

/// What the evaluation corrected the ball centres by.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ProbeCorrection {
    /// One effective radius for every direction (m).
    EffectiveRadius(f64),
    /// The qualified map's effective radius along each touch's normal.
    Map,
}

/// The ISO 10360-5 figures of one test.
#[derive(Debug, Clone, PartialEq)]
pub struct ProbingTest {
    /// `P_Form.Sph.1x25::SS:Tact`: range of the radial residuals (m).
    pub form_m: f64,
    /// `P_Size.Sph.1x25::SS:Tact`: |fitted − certified diameter| (m).
    pub size_m: f64,
    /// Fitted − certified diameter, signed (m).
    pub size_error_m: f64,
    /// Diameter of the fit through the corrected points (m).
    pub fitted_diameter_m: f64,
    /// The certified diameter (m).
    pub certified_diameter_m: f64,
    /// How the ball centres were corrected.
    pub correction: ProbeCorrection,
    /// The corrected surface points (m), in the touches' order.
    pub points: Vec<Vector3<f64>>,
    /// The contact normals used for the correction.
    pub normals: Vec<Vector3<f64>>,
    /// The fit through the corrected points.
    pub fit: SphereFit,
}

impl ProbingTest {
    /// The form figure's name for this test's point count, e.g. `P_Form.Sph.1x25::SS:Tact`.
    #[must_use]
    pub fn form_label(&self) -> String {
        format!("P_Form.Sph.1x{}::SS:Tact", self.points.len())
    }

    /// The size figure's name, e.g. `P_Size.Sph.1x25::SS:Tact`.
    #[must_use]
    pub fn size_label(&self) -> String {
        format!("P_Size.Sph.1x{}::SS:Tact", self.points.len())
    }
}

/// Why a probing test could not be evaluated.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum ProbingTestError {
    /// A touch is unusable.
    #[error(transparent)]
    Touch(#[from] TouchError),
    /// A sphere fit failed.
    #[error("probing test sphere fit: {0}")]
    Fit(#[from] SphereFitError),
    /// The certified diameter is not a positive finite length.
    #[error("the test sphere's diameter {diameter_m} m is not a positive finite length")]
    InvalidSphere {
        /// Diameter (m).
        diameter_m: f64,
    },
}

/// Evaluate ISO 10360-5 on `touches` on the test sphere `sphere` with the qualified `probe`.
pub fn evaluate_iso10360_5(
    touches: &[ProbeTouch],
    sphere: &ReferenceSphere,
    probe: &QualifiedProbe,
    settings: &SphereFitSettings,
) -> Result<ProbingTest, ProbingTestError> {
    let d = sphere.diameter_m;
    if !(d.is_finite() && d > 0.0) {
        return Err(ProbingTestError::InvalidSphere { diameter_m: d });
    }
    let (centres, directions) = checked(touches)?;
    let first = fit_sphere(&centres, settings)?;
    let normals: Vec<Vector3<f64>> = centres.iter().map(|m| (m - first.centre).normalize()).collect();
    check_into_surface(&directions, &normals)?;
    let correct = |normals: &[Vector3<f64>]| -> Vec<Vector3<f64>> {
        centres
            .iter()
            .zip(normals)
            .map(|(m, n)| probe.surface_point(m, n))
            .collect()
    };
    let (mut normals, mut points) = (normals.clone(), correct(&normals));
    let mut fit = fit_sphere(&points, settings)?;
    // With a map the correction depends on the normals: take them again from the corrected
    // points' centre until it stays put (each pass shrinks the move by ~a/ρ).
    let mut centre = first.centre;
    for _ in 0..5 {
        if probe.map.is_none() || (fit.centre - centre).norm() <= 1e-12 * fit.radius {
            break;
        }
        centre = fit.centre;
        normals = centres.iter().map(|m| (m - centre).normalize()).collect();
        points = correct(&normals);
        fit = fit_sphere(&points, settings)?;
    }
    let size_error_m = fit.diameter() - d;
    Ok(ProbingTest {
        form_m: fit.form_range(),
        size_m: size_error_m.abs(),
        size_error_m,
        fitted_diameter_m: fit.diameter(),
        certified_diameter_m: d,
        correction: if probe.map.is_some() {
            ProbeCorrection::Map
        } else {
            ProbeCorrection::EffectiveRadius(probe.effective_radius_m)
        },
        points,
        normals,
        fit,
    })
}
