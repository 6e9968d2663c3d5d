//! Least-squares geometric sphere fit: free radius, or a fixed one.
//!
//! Minimises `Σ (‖p_i − c‖ − ρ)²` (the geometric, orthogonal distance of each point from the
//! sphere), starting from the algebraic fit `‖p‖² = 2p·c + (ρ² − ‖c‖²)` (linear in c and
//! ρ² − ‖c‖²) and refining by Gauss-Newton (thresholds: [`FitSettings`]). Points are taken
//! relative to their centroid, so that machine coordinates of ~0.2 m cost no digits on a 10 mm
//! sphere.
//!
//! Refused, with a typed error: fewer than 4 points (or fewer than the unknowns), non-finite
//! coordinates, points on (or within `flatness_tolerance` of) a line or a plane (a plane holds
//! a circle, through which every sphere of a one-parameter family passes; with a fixed radius
//! the two mirror spheres fit equally well), a Jacobian whose condition number exceeds the limit,
//! and an iteration that does not converge. Never a NaN.
//!
//! Uncertainties are the standard ones of least squares, `σ̂²(JᵀJ)⁻¹` with
//! `σ̂² = Σr²/(N − P)`, P = 4 unknowns (3 with a fixed radius): they assume independent,
//! equal scatter of the points along the radius and no systematic form error.

use nalgebra::{DMatrix, DVector, Vector3};
use thiserror::Error;

use super::radial::{FitSettings, RadialError, RadialFit, fit_radial};
use crate::numerics as linalg;

/// A fitted sphere.
#[derive(Debug, Clone, PartialEq)]
pub struct SphereFit {
    /// Centre (m).
    pub centre: Vector3<f64>,
    /// Radius (m): fitted, or the fixed one when [`SphereFit::radius_fixed`].
    pub radius: f64,
    /// Whether the radius was held fixed.
    pub radius_fixed: bool,
    /// Radial residual of each point, `‖p_i − c‖ − ρ`, in the input's order (m, > 0 outside).
    pub residuals: Vec<f64>,
    /// Degrees of freedom N − P (P = 4 unknowns, 3 with a fixed radius).
    pub dof: usize,
    /// Residual standard deviation σ̂ = sqrt(Σr²/dof) (m); `None` when dof = 0.
    pub sigma_hat: Option<f64>,
    /// Standard uncertainty of each centre coordinate, from σ̂²(JᵀJ)⁻¹ (m); `None` when dof = 0.
    pub u_centre: Option<Vector3<f64>>,
    /// Standard uncertainty of the radius (m); `None` when dof = 0 or the radius is fixed.
    pub u_radius: Option<f64>,
    /// Covariance σ̂²(JᵀJ)⁻¹ of (c_x, c_y, c_z[, ρ]) (m²); `None` when dof = 0.
    pub covariance: Option<DMatrix<f64>>,
    /// Condition number σ_max/σ_min of the unit-free Jacobian (how much the fit amplifies
    /// scatter: ~2 for a full sphere, growing as the points shrink to a cap).
    pub condition_number: f64,
    /// Gauss-Newton iterations taken.
    pub iterations: usize,
}

impl SphereFit {
    /// Range of the residuals, max − min (m): the form error of the points about the sphere.
    #[must_use]
    pub fn form_range(&self) -> f64 {
        let (lo, hi) = self
            .residuals
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &r| {
                (lo.min(r), hi.max(r))
            });
        if self.residuals.is_empty() { 0.0 } else { hi - lo }
    }

    /// Diameter 2ρ (m).
    #[must_use]
    pub fn diameter(&self) -> f64 {
        2.0 * self.radius
    }
}

/// Settings of a sphere fit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SphereFitSettings {
    /// The solver's thresholds.
    pub solver: FitSettings,
    /// Points whose thinnest extent (the smallest singular value of the centred points) is
    /// below this fraction of their largest are taken as lying in a plane (or, for the second
    /// singular value, on a line): unit-free.
    pub flatness_tolerance: f64,
}

impl Default for SphereFitSettings {
    fn default() -> Self {
        Self {
            solver: FitSettings::default(),
            flatness_tolerance: 1e-6,
        }
    }
}

/// Why a sphere could not be fitted.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum SphereFitError {
    /// Fewer points than the fit needs.
    #[error("{given} points cannot determine a sphere: at least {needed} are needed (not all in one plane)")]
    TooFewPoints {
        /// Points given.
        given: usize,
        /// Points needed.
        needed: usize,
    },
    /// A coordinate is NaN or infinite.
    #[error("point {index} has a non-finite coordinate")]
    NonFinite {
        /// Index of the point (0-based).
        index: usize,
    },
    /// The fixed radius is not a positive finite length.
    #[error("the fixed radius {radius_m} m is not a positive finite length")]
    InvalidRadius {
        /// The radius given (m).
        radius_m: f64,
    },
    /// The points lie on a line (or all coincide).
    #[error(
        "the points lie on a line (their second extent is {ratio:.1e} of the first; limit {limit:.1e}): no sphere is determined"
    )]
    Collinear {
        /// Second singular value of the centred points over the first.
        ratio: f64,
        /// The flatness tolerance.
        limit: f64,
    },
    /// The points lie in a plane.
    #[error(
        "the points lie in a plane (their thickness is {ratio:.1e} of their extent; limit {limit:.1e}): a circle, through which a whole family of spheres passes (with a fixed radius, two mirror spheres)"
    )]
    Coplanar {
        /// Third singular value of the centred points over the first.
        ratio: f64,
        /// The flatness tolerance.
        limit: f64,
    },
    /// The fit is too ill-conditioned to trust (a very small cap).
    #[error(
        "the sphere fit is ill-conditioned: condition number {condition_number:.3e} above the limit {limit:.1e} (the points cover too small a cap)"
    )]
    IllConditioned {
        /// σ_max/σ_min of the Jacobian.
        condition_number: f64,
        /// The limit.
        limit: f64,
    },
    /// The points do not determine the sphere (its Jacobian is rank-deficient).
    #[error("the points do not determine the sphere: its Jacobian is rank-deficient")]
    RankDeficient,
    /// Gauss-Newton did not converge.
    #[error("the sphere fit did not converge in {iterations} iterations (last step {step_m:.3e} m)")]
    NotConverged {
        /// Iterations taken.
        iterations: usize,
        /// Length of the last step (m).
        step_m: f64,
    },
    /// A decomposition failed.
    #[error("the sphere fit failed: {0}")]
    Decomposition(String),
}

/// Fit a sphere with free radius to `points` (m).
pub fn fit_sphere(
    points: &[Vector3<f64>],
    settings: &SphereFitSettings,
) -> Result<SphereFit, SphereFitError> {
    fit(points, None, settings)
}

/// Fit a sphere of the given `radius` (m) to `points` (m): only the centre is fitted.
pub fn fit_sphere_with_radius(
    points: &[Vector3<f64>],
    radius: f64,
    settings: &SphereFitSettings,
) -> Result<SphereFit, SphereFitError> {
    if !(radius.is_finite() && radius > 0.0) {
        return Err(SphereFitError::InvalidRadius { radius_m: radius });
    }
    fit(points, Some(radius), settings)
}

fn fit(
    points: &[Vector3<f64>],
    radius: Option<f64>,
    settings: &SphereFitSettings,
) -> Result<SphereFit, SphereFitError> {
    let Prepared {
        origin,
        local,
        start_centre,
        start_radius,
    } = prepare(points, settings)?;
    let start_radius = radius.unwrap_or(start_radius);
    let g = DMatrix::zeros(points.len(), 0);
    let raw = fit_radial(
        &local,
        start_centre,
        start_radius,
        radius.is_some(),
        &g,
        &settings.solver,
    )
    .map_err(from_radial)?;
    Ok(sphere_from(raw, origin, radius.is_some()))
}

/// Points ready for a fit.
pub(crate) struct Prepared {
    /// Their centroid (m).
    pub origin: Vector3<f64>,
    /// The points relative to it (m).
    pub local: Vec<Vector3<f64>>,
    /// The algebraic sphere's centre, relative to the centroid (m).
    pub start_centre: Vector3<f64>,
    /// Its radius (m).
    pub start_radius: f64,
}

/// The centroid, the points relative to it and the algebraic start, after the checks every
/// fit of this module shares.
pub(crate) fn prepare(
    points: &[Vector3<f64>],
    settings: &SphereFitSettings,
) -> Result<Prepared, SphereFitError> {
    if points.len() < 4 {
        return Err(SphereFitError::TooFewPoints {
            given: points.len(),
            needed: 4,
        });
    }
    if let Some(index) = points.iter().position(|p| !p.iter().all(|v| v.is_finite())) {
        return Err(SphereFitError::NonFinite { index });
    }
    let origin = points.iter().sum::<Vector3<f64>>() / points.len() as f64;
    let local: Vec<Vector3<f64>> = points.iter().map(|p| p - origin).collect();
    let spread = DMatrix::from_fn(local.len(), 3, |i, j| local[i][j]);
    let s = linalg::svd(spread, false, false, "the centred points")
        .map_err(|e| SphereFitError::Decomposition(e.to_string()))?
        .singular_values;
    let limit = settings.flatness_tolerance;
    let ratio = |k: usize| if s[0] > 0.0 { s[k] / s[0] } else { 0.0 };
    if ratio(1) <= limit {
        return Err(SphereFitError::Collinear {
            ratio: ratio(1),
            limit,
        });
    }
    if ratio(2) <= limit {
        return Err(SphereFitError::Coplanar {
            ratio: ratio(2),
            limit,
        });
    }
    let (start_centre, start_radius) = algebraic(&local)?;
    Ok(Prepared {
        origin,
        local,
        start_centre,
        start_radius,
    })
}

/// The algebraic sphere through centred points: `2p·c + k = ‖p‖²`, k = ρ² − ‖c‖².
fn algebraic(local: &[Vector3<f64>]) -> Result<(Vector3<f64>, f64), SphereFitError> {
    let a = DMatrix::from_fn(local.len(), 4, |i, j| if j < 3 { 2.0 * local[i][j] } else { 1.0 });
    let b = DVector::from_fn(local.len(), |i, _| local[i].norm_squared());
    let svd = linalg::svd(a, true, true, "the algebraic sphere fit")
        .map_err(|e| SphereFitError::Decomposition(e.to_string()))?;
    let x = svd
        .solve(&b, 1e-14 * svd.singular_values.max())
        .map_err(|e| SphereFitError::Decomposition(e.to_string()))?;
    let c = Vector3::new(x[0], x[1], x[2]);
    // ρ² = k + ‖c‖² equals the mean of ‖p − c‖² (the k column is the constant one), so it is
    // positive whenever the points do not all coincide with c.
    let rho2 = x[3] + c.norm_squared();
    let rho = if rho2 > 0.0 {
        rho2.sqrt()
    } else {
        (local.iter().map(|p| (p - c).norm()).sum::<f64>() / local.len() as f64).max(f64::MIN_POSITIVE)
    };
    Ok((c, rho))
}

pub(crate) fn from_radial(e: RadialError) -> SphereFitError {
    match e {
        RadialError::RankDeficient { .. } => SphereFitError::RankDeficient,
        RadialError::IllConditioned {
            condition_number,
            limit,
        } => SphereFitError::IllConditioned {
            condition_number,
            limit,
        },
        RadialError::NotConverged { iterations, step } => SphereFitError::NotConverged {
            iterations,
            step_m: step,
        },
        RadialError::Decomposition(s) => SphereFitError::Decomposition(s),
        RadialError::NonFinite => SphereFitError::Decomposition("the solution is not finite".into()),
    }
}

fn sphere_from(raw: RadialFit, origin: Vector3<f64>, fixed: bool) -> SphereFit {
    let covariance = raw.covariance();
    let u = |i: usize| covariance.as_ref().map(|c| c[(i, i)].sqrt());
    SphereFit {
        centre: raw.centre + origin,
        radius: raw.radius,
        radius_fixed: fixed,
        dof: raw.dof,
        sigma_hat: raw.sigma_hat(),
        u_centre: covariance
            .as_ref()
            .map(|c| Vector3::new(c[(0, 0)].sqrt(), c[(1, 1)].sqrt(), c[(2, 2)].sqrt())),
        u_radius: if fixed { None } else { u(3) },
        condition_number: raw.condition_number(),
        iterations: raw.iterations,
        residuals: raw.residuals,
        covariance,
    }
}
