//! The least-squares solver behind every sphere fit of this module: a sphere whose radius may
//! vary with direction by a linear combination of given functions.
//!
//! Residual of point i: `f_i = ‖p_i − c‖ − ρ − Σ_k a_k·G_ik`, unknowns `θ = (c, ρ, a)` (ρ left
//! out when fixed), `G` an N×K matrix of direction functions evaluated per point (none for a
//! plain sphere). Every unknown is a length (m) and every Jacobian entry is unit-free
//! (`∂f/∂c = −u_i`, `∂f/∂ρ = −1`, `∂f/∂a_k = −G_ik`), so the singular values and the condition
//! number of J compare like with like. Gauss-Newton with the pseudo-inverse step from the
//! capped SVD of [`crate::numerics`] (a handful of columns: an SVD per iteration costs nothing
//! here, and it gives the rank, the null directions and the covariance at once), halving a step
//! that does not lower the cost.

use nalgebra::{DMatrix, DVector, Vector3};

use crate::numerics as linalg;

/// Stopping and refusal thresholds of a fit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitSettings {
    /// Stop, not converged, after this many Gauss-Newton iterations.
    pub max_iterations: usize,
    /// Converged when a step is shorter than this fraction of the sphere's radius.
    pub step_tolerance: f64,
    /// A Gauss-Newton step that no halving (of 40) makes lower the cost still counts as
    /// converged when it is shorter than this fraction of the radius: the minimum is reached
    /// to rounding.
    pub floor_tolerance: f64,
    /// Singular values of J below this fraction of the largest count as zero: the unknowns
    /// are not all determined (rank deficiency, with the null directions reported).
    pub rank_tolerance: f64,
    /// A fit whose J has a larger condition number σ_max/σ_min is refused as ill-conditioned
    /// (J is unit-free: noise on the points is amplified by up to about this factor).
    pub max_condition_number: f64,
}

impl Default for FitSettings {
    fn default() -> Self {
        Self {
            max_iterations: 50,
            step_tolerance: 1e-13,
            floor_tolerance: 1e-8,
            rank_tolerance: 1e-10,
            max_condition_number: 1e6,
        }
    }
}

/// A converged radial fit.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct RadialFit {
    /// Centre (m).
    pub centre: Vector3<f64>,
    /// Radius (m): the fixed one, or the fitted one.
    pub radius: f64,
    /// Coefficients of the direction functions (m).
    pub coefficients: Vec<f64>,
    /// `f_i` at the solution (m).
    pub residuals: Vec<f64>,
    /// `(JᵀJ)⁻¹` (unit-free), unknowns in the order c, ρ (if free), a.
    pub cofactor: DMatrix<f64>,
    /// Singular values of J, largest first (unit-free).
    pub singular_values: Vec<f64>,
    /// Degrees of freedom N − P.
    pub dof: usize,
    /// Gauss-Newton iterations taken.
    pub iterations: usize,
}

impl RadialFit {
    /// σ̂ = sqrt(Σf²/dof) (m); `None` at zero degrees of freedom.
    pub fn sigma_hat(&self) -> Option<f64> {
        (self.dof > 0).then(|| (self.residuals.iter().map(|r| r * r).sum::<f64>() / self.dof as f64).sqrt())
    }

    /// σ_max/σ_min of J.
    pub fn condition_number(&self) -> f64 {
        self.singular_values[0] / self.singular_values[self.singular_values.len() - 1]
    }

    /// σ̂²(JᵀJ)⁻¹ (m²); `None` at zero degrees of freedom.
    pub fn covariance(&self) -> Option<DMatrix<f64>> {
        self.sigma_hat().map(|s| &self.cofactor * (s * s))
    }
}

/// Why a radial fit failed (the caller names the unknowns and turns it into its own error).
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum RadialError {
    /// J is rank-deficient: each null vector (unit, over the unknowns) is a combination the
    /// points cannot see.
    RankDeficient {
        /// The null directions, one per tiny singular value.
        null_vectors: Vec<Vec<f64>>,
    },
    /// J's condition number is above the limit.
    IllConditioned {
        /// σ_max/σ_min.
        condition_number: f64,
        /// The limit.
        limit: f64,
    },
    /// The iteration did not converge.
    NotConverged {
        /// Iterations taken.
        iterations: usize,
        /// Length of the last step (m).
        step: f64,
    },
    /// An SVD could not be taken or did not converge.
    Decomposition(String),
    /// The iteration ended on a non-finite value (points of absurd size).
    NonFinite,
}

struct Linearised {
    f: DVector<f64>,
    j: DMatrix<f64>,
}

fn linearise(points: &[Vector3<f64>], theta: &[f64], fixed: Option<f64>, g: &DMatrix<f64>) -> Linearised {
    let n = points.len();
    let k = g.ncols();
    let free = usize::from(fixed.is_none());
    let c = Vector3::new(theta[0], theta[1], theta[2]);
    let rho = fixed.unwrap_or(theta.get(3).copied().unwrap_or(0.0));
    let a = &theta[3 + free..];
    let mut f = DVector::zeros(n);
    let mut j = DMatrix::zeros(n, 3 + free + k);
    for (i, p) in points.iter().enumerate() {
        let v = p - c;
        let dist = v.norm();
        // A point at the centre has no direction: any unit vector keeps J finite.
        let u = if dist > 0.0 { v / dist } else { Vector3::x() };
        let map: f64 = (0..k).map(|m| a[m] * g[(i, m)]).sum();
        f[i] = dist - rho - map;
        for d in 0..3 {
            j[(i, d)] = -u[d];
        }
        if free == 1 {
            j[(i, 3)] = -1.0;
        }
        for m in 0..k {
            j[(i, 3 + free + m)] = -g[(i, m)];
        }
    }
    Linearised { f, j }
}

fn cost(points: &[Vector3<f64>], theta: &[f64], fixed: Option<f64>, g: &DMatrix<f64>) -> f64 {
    linearise(points, theta, fixed, g).f.norm_squared()
}

/// Fit from the start `(centre, radius)` with the coefficients at zero; `fixed` holds the
/// radius at the start's value. `scale` (m, > 0) sets the step tolerances.
pub(crate) fn fit_radial(
    points: &[Vector3<f64>],
    start_centre: Vector3<f64>,
    start_radius: f64,
    fixed: bool,
    g: &DMatrix<f64>,
    settings: &FitSettings,
) -> Result<RadialFit, RadialError> {
    let k = g.ncols();
    let fixed_radius = fixed.then_some(start_radius);
    let mut theta: Vec<f64> = start_centre.iter().copied().collect();
    if !fixed {
        theta.push(start_radius);
    }
    theta.extend(std::iter::repeat_n(0.0, k));
    let scale = start_radius.abs().max(f64::MIN_POSITIVE);
    let mut iterations = 0;
    loop {
        let lin = linearise(points, &theta, fixed_radius, g);
        let svd = decompose(&lin.j, settings)?;
        let step = step_of(&svd, &lin.f);
        let length = step.norm();
        if length <= settings.step_tolerance * scale {
            for (x, s) in theta.iter_mut().zip(step.iter()) {
                *x += s;
            }
            return finish(points, theta, fixed_radius, g, settings, iterations);
        }
        if iterations == settings.max_iterations {
            return Err(RadialError::NotConverged {
                iterations,
                step: length,
            });
        }
        iterations += 1;
        let now = lin.f.norm_squared();
        let mut t = 1.0;
        let mut accepted = false;
        for _ in 0..40 {
            let trial: Vec<f64> = theta.iter().zip(step.iter()).map(|(x, s)| x + t * s).collect();
            if cost(points, &trial, fixed_radius, g) < now {
                theta = trial;
                accepted = true;
                break;
            }
            t *= 0.5;
        }
        if !accepted {
            // No step lowers the cost: the minimum is reached to rounding if the step is
            // negligible, else the iteration is stuck.
            if length <= settings.floor_tolerance * scale {
                return finish(points, theta, fixed_radius, g, settings, iterations);
            }
            return Err(RadialError::NotConverged {
                iterations,
                step: length,
            });
        }
    }
}

struct Decomposed {
    u: DMatrix<f64>,
    s: DVector<f64>,
    vt: DMatrix<f64>,
}

/// The SVD of J, refused when J is rank-deficient or ill-conditioned.
fn decompose(j: &DMatrix<f64>, settings: &FitSettings) -> Result<Decomposed, RadialError> {
    let svd = linalg::svd(j.clone(), true, true, "the sphere fit's Jacobian")
        .map_err(|e| RadialError::Decomposition(e.to_string()))?;
    let (Some(u), Some(vt)) = (svd.u, svd.v_t) else {
        unreachable!("u and v were requested")
    };
    let s = svd.singular_values;
    let p = j.ncols();
    let smax = s.max();
    let tiny = |v: f64| v.is_nan() || v <= settings.rank_tolerance * smax;
    if s.len() < p || s.iter().any(|&v| tiny(v)) {
        let null_vectors = s
            .iter()
            .enumerate()
            .filter(|&(_, &v)| tiny(v))
            .map(|(c, _)| vt.row(c).iter().copied().collect())
            .collect();
        return Err(RadialError::RankDeficient { null_vectors });
    }
    let condition_number = smax / s.min();
    if condition_number.is_nan() || condition_number > settings.max_condition_number {
        return Err(RadialError::IllConditioned {
            condition_number,
            limit: settings.max_condition_number,
        });
    }
    Ok(Decomposed { u, s, vt })
}

/// The Gauss-Newton step `−J⁺f`.
fn step_of(svd: &Decomposed, f: &DVector<f64>) -> DVector<f64> {
    let mut y = svd.u.tr_mul(f);
    for (yi, si) in y.iter_mut().zip(svd.s.iter()) {
        *yi /= -si;
    }
    svd.vt.tr_mul(&y)
}

fn finish(
    points: &[Vector3<f64>],
    theta: Vec<f64>,
    fixed: Option<f64>,
    g: &DMatrix<f64>,
    settings: &FitSettings,
    iterations: usize,
) -> Result<RadialFit, RadialError> {
    let lin = linearise(points, &theta, fixed, g);
    let svd = decompose(&lin.j, settings)?;
    // (JᵀJ)⁻¹ = V Σ⁻² Vᵀ.
    let mut scaled = svd.vt.transpose();
    for (c, &s) in svd.s.iter().enumerate() {
        scaled.column_mut(c).scale_mut(1.0 / s);
    }
    let cofactor = &scaled * scaled.transpose();
    let free = usize::from(fixed.is_none());
    let radius = fixed.unwrap_or(theta.get(3).copied().unwrap_or(0.0));
    let fit = RadialFit {
        centre: Vector3::new(theta[0], theta[1], theta[2]),
        radius,
        coefficients: theta[3 + free..].to_vec(),
        residuals: lin.f.iter().copied().collect(),
        cofactor,
        singular_values: svd.s.iter().copied().collect(),
        dof: points.len().saturating_sub(theta.len()),
        iterations,
    };
    let finite = fit
        .centre
        .iter()
        .chain(fit.coefficients.iter())
        .chain(fit.residuals.iter())
        .all(|v| v.is_finite())
        && fit.radius.is_finite()
        && fit.cofactor.iter().all(|v| v.is_finite());
    if finite {
        Ok(fit)
    } else {
        Err(RadialError::NonFinite)
    }
}
