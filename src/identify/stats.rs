use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use super::lsq::{Factor, back_substitute};
use super::{Model, Problem, Unknown};
use crate::numerics::{self, NotConverged};

/// What the data can tell about the unknowns, at the estimate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Statistics {
    /// Singular values of J (m), largest first.
    pub singular_values: Vec<f64>,
    /// σ_max/σ_min of J; `None` when J is rank-deficient. Unit-free (all unknowns are lengths).
    pub condition_number: Option<f64>,
    /// Numerical rank of J (relative tolerance of [`super::SolverSettings::rank_tolerance`]).
    pub rank: usize,
    /// Full column rank: every unknown is determined by the data.
    pub identifiable: bool,
    /// One entry per null direction: the combination of unknowns the data cannot see, as
    /// `(name, coefficient)` with the largest |coefficient| scaled to 1; tiny terms omitted.
    pub null_space: Vec<Vec<(String, f64)>>,
    /// Degrees of freedom `m − n`.
    pub dof: isize,
    /// σ̂ = sqrt(SSR / (m − n)), the residual standard deviation (m²); `None` when m ≤ n.
    pub sigma_hat: Option<f64>,
    /// Standard uncertainties sqrt(diag(σ̂²(JᵀJ)⁻¹)) (m), when identifiable and m > n.
    pub std_uncertainty: Option<Vec<f64>>,
    /// Correlation matrix of the unknowns, when identifiable.
    pub correlation: Option<Vec<Vec<f64>>>,
}

/// `V diag(w) Vᵀ` from the SVD of a full-rank J: with w = 1/σ², this is (JᵀJ)⁻¹.
fn inv_normal(vt: &DMatrix<f64>, s: &DVector<f64>) -> DMatrix<f64> {
    let mut scaled = vt.transpose();
    for (c, &sc) in s.iter().enumerate() {
        scaled.column_mut(c).scale_mut(1.0 / sc);
    }
    &scaled * scaled.transpose()
}

/// `(RᵀR)⁻¹ = R⁻¹R⁻ᵀ` for a non-singular upper-triangular n×n R: with the square J = QR,
/// this is `(JᵀJ)⁻¹`. R⁻¹ column by column by back-substitution (it is upper triangular too).
fn inverse_normal(r: &DMatrix<f64>) -> DMatrix<f64> {
    let n = r.ncols();
    let mut r_inv = DMatrix::identity(n, n);
    for (j, col) in r_inv.as_mut_slice().chunks_exact_mut(n).enumerate() {
        back_substitute(r, &mut col[..=j]);
    }
    // (R⁻¹R⁻ᵀ)_ab = Σ_k (R⁻¹)_ak (R⁻¹)_bk over k ≥ max(a, b).
    DMatrix::from_fn(n, n, |a, b| {
        (a.max(b)..n).map(|k| r_inv[(a, k)] * r_inv[(b, k)]).sum()
    })
}

fn correlation(cov: &DMatrix<f64>) -> Vec<Vec<f64>> {
    let n = cov.nrows();
    (0..n)
        .map(|i| {
            (0..n)
                .map(|j| cov[(i, j)] / (cov[(i, i)] * cov[(j, j)]).sqrt())
                .collect()
        })
        .collect()
}

impl Statistics {
    /// Statistics of the linearised problem with Jacobian `jac` (m) and residuals `f` (m²).
    ///
    /// An error when the SVD cannot be taken or does not converge (non-finite entries).
    pub fn new(
        jac: &DMatrix<f64>,
        f: &DVector<f64>,
        unknowns: &[Unknown],
        rank_tolerance: f64,
    ) -> Result<Self, String> {
        let factor = Factor::new(jac, &DVector::zeros(jac.nrows()));
        Self::from_factor(&factor.r, jac.nrows(), f.norm_squared(), unknowns, rank_tolerance)
            .map_err(|e| e.to_string())
    }

    /// The same from the n×n triangular factor R of `J = QR` (J m×n, padded with zero rows
    /// when m < n): R has J's singular values and right singular vectors, and `RᵀR = JᵀJ`.
    /// `ssr` is the sum of squared residuals (m⁴).
    pub(crate) fn from_factor(
        r: &DMatrix<f64>,
        m: usize,
        ssr: f64,
        unknowns: &[Unknown],
        rank_tolerance: f64,
    ) -> Result<Self, NotConverged> {
        let n = r.ncols();
        // Sorted, largest first (the capped SVD keeps nalgebra's order). The right singular
        // vectors are only needed to name null directions.
        let s: Vec<f64> = numerics::svd(r.clone(), false, false, "the triangular factor R")?
            .singular_values
            .iter()
            .copied()
            .collect();
        let smax = s.first().copied().unwrap_or(0.0);
        let small = |v: f64| v <= rank_tolerance * smax || v == 0.0;
        let rank = s.iter().filter(|&&v| !small(v)).count();
        let identifiable = rank == n;
        // Null directions: the right singular vectors of the tiny singular values.
        let mut null_space = Vec::new();
        if !identifiable {
            let svd = numerics::svd(r.clone(), false, true, "the triangular factor R")?;
            let Some(vt) = svd.v_t else {
                unreachable!("v was requested")
            };
            for (c, &sv) in svd.singular_values.iter().enumerate() {
                if !small(sv) {
                    continue;
                }
                let v = vt.row(c).transpose();
                let vmax = v.amax();
                let lead = v.iter().copied().find(|x| x.abs() == vmax).unwrap_or(1.0);
                let sign = if lead < 0.0 { -1.0 } else { 1.0 };
                null_space.push(
                    v.iter()
                        .zip(unknowns)
                        .filter(|(x, _)| x.abs() >= 0.05 * vmax)
                        .map(|(x, u)| (u.to_string(), sign * x / vmax))
                        .collect(),
                );
            }
        }
        let dof = m as isize - n as isize;
        let sigma_hat = (dof > 0).then(|| (ssr / dof as f64).sqrt());
        let (std_uncertainty, correlation) = if identifiable {
            let inv = inverse_normal(r);
            let std = sigma_hat.map(|sh| (0..n).map(|i| sh * inv[(i, i)].sqrt()).collect());
            (std, Some(correlation(&inv)))
        } else {
            (None, None)
        };
        Ok(Self {
            condition_number: identifiable.then(|| smax / s[n - 1]),
            singular_values: s,
            rank,
            identifiable,
            null_space,
            dof,
            sigma_hat,
            std_uncertainty,
            correlation,
        })
    }

    /// Human-readable null combinations, e.g. `lp − sphere1.z`.
    #[must_use]
    pub fn null_space_text(&self) -> Vec<String> {
        self.null_space
            .iter()
            .map(|combo| {
                let mut s = String::new();
                for (i, (name, c)) in combo.iter().enumerate() {
                    let sign = if *c < 0.0 { "−" } else { "+" };
                    let mag = c.abs();
                    if i == 0 {
                        if *c < 0.0 {
                            s.push('−');
                        }
                    } else {
                        s.push_str(&format!(" {sign} "));
                    }
                    if (mag - 1.0).abs() > 5e-3 {
                        s.push_str(&format!("{mag:.3}·"));
                    }
                    s.push_str(name);
                }
                s
            })
            .collect()
    }
}

/// Covariance of the estimate predicted from a known encoder noise σ_q, not from the residuals.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NoiseModelCovariance {
    /// Standard deviations of the unweighted least-squares estimate, from the sandwich
    /// `(JᵀJ)⁻¹ JᵀΣJ (JᵀJ)⁻¹` with `Σ_jj = σ_q²‖∂f_j/∂q‖²` (m).
    pub std_least_squares: Vec<f64>,
    /// Cramér–Rao bound `sqrt(diag((JᵀΣ⁻¹J)⁻¹))` (m): no unbiased estimator from these touches
    /// does better.
    pub std_cramer_rao: Vec<f64>,
}

/// The noise on the readings of a touch, as independent parts (each 0 when absent).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ReadingNoise {
    /// Gaussian noise σ on every carriage reading (m): the analytic simulation's `[noise]`.
    pub sigma_q: f64,
    /// Length of one encoder count per axis (m): the reading is quantised to it, an error
    /// taken as uniform over one count (variance c²/12).
    pub count: [f64; 3],
    /// Scatter σ of the tip's trigger point along the contact normal (m): the probe's
    /// repeatability. Mapped into the readings it is `dq = J⁻¹·n·δ`, and through the
    /// evaluating equation `∂f/∂q·J⁻¹·n = ∂f/∂x·n = 2‖x − c‖` (the inverse kinematics' Jacobian
    /// undoes the forward one), so it enters each equation as `2‖x − c‖·δ`.
    pub sigma_normal: f64,
}

impl ReadingNoise {
    /// Gaussian encoder noise σ_q (m) only.
    #[must_use]
    pub fn encoder(sigma_q: f64) -> Self {
        Self {
            sigma_q,
            ..Self::default()
        }
    }
}

/// Predicted uncertainty of the unknowns for i.i.d. Gaussian encoder noise σ_q (m) on every
/// carriage reading; `None` when J is rank-deficient, the model cannot be evaluated or a
/// decomposition does not converge.
#[must_use]
pub fn predicted_covariance(
    problem: &Problem,
    model: &Model,
    sigma_q: f64,
    rank_tolerance: f64,
) -> Option<NoiseModelCovariance> {
    predicted_covariance_for(problem, model, &ReadingNoise::encoder(sigma_q), rank_tolerance)
}

/// Predicted uncertainty of the unknowns for the independent reading noise `noise` of every
/// touch (its variance in evaluating equation j: `σ_q²‖g‖² + Σ_i (c_i²/12)·g_i² +
/// (2‖x − c‖·σ_n)²` with `g = ∂f_j/∂q`); the Cramér–Rao bound treats that variance as
/// Gaussian (for the uniform quantisation it is the bound of the best linear estimator).
/// `None` as for [`predicted_covariance`].
#[must_use]
pub fn predicted_covariance_for(
    problem: &Problem,
    model: &Model,
    noise: &ReadingNoise,
    rank_tolerance: f64,
) -> Option<NoiseModelCovariance> {
    problem.check_start(model).ok()?;
    let (f, jac) = problem.linearize(model).ok()?;
    let grads = problem.noise_gradients(model).ok()?;
    let sigma_q = noise.sigma_q;
    let quant = noise.count.map(|c| c * c / 12.0);
    let sn2 = noise.sigma_normal * noise.sigma_normal;
    let var: Vec<f64> = grads
        .iter()
        .zip(&problem.touches)
        .zip(f.iter())
        .map(|((g, t), fj)| {
            // ‖x − c‖² = f_j + R², from the evaluating equation itself.
            let r2 = (fj + model.radii[t.sphere].powi(2)).max(0.0);
            sigma_q * sigma_q * g.norm_squared()
                + (quant[0] * g[0] * g[0] + quant[1] * g[1] * g[1] + quant[2] * g[2] * g[2])
                + 4.0 * r2 * sn2
        })
        .collect();
    if var.iter().any(|v| !(v.is_finite() && *v > 0.0)) {
        return None;
    }
    let n = jac.ncols();
    let svd = numerics::svd(jac.clone(), true, true, "the Jacobian").ok()?;
    let smax = svd.singular_values.max();
    if svd.singular_values.len() < n || svd.singular_values.iter().any(|&s| s <= rank_tolerance * smax) {
        return None;
    }
    // Sandwich: B = J (JᵀJ)⁻¹ = U Σ⁻¹ Vᵀ, cov = Bᵀ diag(var) B.
    let pinv_t = {
        let u = svd.u.as_ref()?;
        let mut us = u.clone();
        for (c, &s) in svd.singular_values.iter().enumerate() {
            us.column_mut(c).scale_mut(1.0 / s);
        }
        us * svd.v_t.as_ref()?
    };
    let mut weighted = pinv_t.clone();
    for (r, &v) in var.iter().enumerate() {
        weighted.row_mut(r).scale_mut(v);
    }
    let cov_ls = pinv_t.transpose() * weighted;
    // CRLB: (Jᵀ W J)⁻¹ with W = Σ⁻¹, via the SVD of W^{1/2} J.
    let mut jw = jac.clone();
    for (r, &v) in var.iter().enumerate() {
        jw.row_mut(r).scale_mut(1.0 / v.sqrt().max(f64::MIN_POSITIVE));
    }
    let svdw = numerics::svd(jw, false, true, "the weighted Jacobian").ok()?;
    let crlb = inv_normal(svdw.v_t.as_ref()?, &svdw.singular_values);
    Some(NoiseModelCovariance {
        std_least_squares: (0..n).map(|i| cov_ls[(i, i)].sqrt()).collect(),
        std_cramer_rao: (0..n).map(|i| crlb[(i, i)].sqrt()).collect(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::identify::{Backlash, Touch, Unknown};
    use crate::kinematics::{Params, inverse};
    use nalgebra::{Matrix3, Vector3};

    /// Touches exactly on a sphere of radius `r` about `c` at the unit normals `normals`.
    fn sphere_problem(normals: &[Vector3<f64>], unknowns: &str) -> (Problem, Model) {
        let params = Params {
            rod: [0.2902, 0.2901, 0.29005],
            dq: [-0.001, 0.0008, 0.0003],
            probe: 0.02,
        };
        let (c, r) = (Vector3::new(0.01, -0.02, 0.16), 0.0137);
        let touches = normals
            .iter()
            .map(|n| Touch {
                q: inverse(&params, &(c + n * r)).unwrap(),
                sphere: 0,
                approach: None,
            })
            .collect();
        let base = Model {
            params,
            centers: vec![c],
            radii: vec![r],
            backlash: Backlash::default(),
            probe_offsets: Vec::new(),
        };
        let problem = Problem {
            touches,
            unknowns: unknowns
                .split(' ')
                .map(|u| u.parse::<Unknown>().unwrap())
                .collect(),
            base: base.clone(),
        };
        (problem, base)
    }

    fn cap_normals() -> Vec<Vector3<f64>> {
        (0..12)
            .map(|k| {
                let (polar, az) = (0.3 + 0.08 * f64::from(k % 4), 0.7 * f64::from(k));
                Vector3::new(polar.sin() * az.cos(), polar.sin() * az.sin(), polar.cos())
            })
            .collect()
    }

    #[test]
    fn normal_scatter_bound_of_a_sphere_centre_is_sigma_over_the_normals() {
        // A centre fitted to touches scattered by δ ~ N(0, σ²) along their normals: the
        // equations f_j = ‖x − c‖² − R² have ∂f/∂c = −2R·n_j and noise 2R·δ_j, so the bound is
        // σ²·(Σ n_j n_jᵀ)⁻¹, whatever the machine that carried the probe.
        let normals = cap_normals();
        let (problem, model) = sphere_problem(&normals, "sphere1.x sphere1.y sphere1.z");
        let sigma = 0.175e-6;
        let noise = ReadingNoise {
            sigma_normal: sigma,
            ..ReadingNoise::default()
        };
        let got = predicted_covariance_for(&problem, &model, &noise, 1e-12).unwrap();
        let info: Matrix3<f64> = normals.iter().map(|n| n * n.transpose()).sum();
        let cov = info.try_inverse().unwrap() * sigma * sigma;
        for i in 0..3 {
            let want = cov[(i, i)].sqrt();
            let rel = (got.std_cramer_rao[i] / want - 1.0).abs();
            assert!(
                rel < 1e-6,
                "axis {i}: {} vs {want} ({rel:e})",
                got.std_cramer_rao[i]
            );
        }
    }

    #[test]
    fn one_count_of_quantisation_is_gaussian_noise_of_a_count_over_root_12() {
        let (problem, model) = sphere_problem(&cap_normals(), "l0 l1 l2 sphere1.x sphere1.y sphere1.z");
        let c = 0.625e-6;
        let noise = ReadingNoise {
            count: [c; 3],
            ..ReadingNoise::default()
        };
        let got = predicted_covariance_for(&problem, &model, &noise, 1e-12).unwrap();
        let want = predicted_covariance(&problem, &model, c / 12f64.sqrt(), 1e-12).unwrap();
        for (g, w) in got.std_cramer_rao.iter().zip(&want.std_cramer_rao) {
            assert!((g / w - 1.0).abs() < 1e-9, "{g} vs {w}");
        }
        // Quantisation on one axis only is less noise than on all three.
        let one = ReadingNoise {
            count: [c, 0.0, 0.0],
            ..ReadingNoise::default()
        };
        let less = predicted_covariance_for(&problem, &model, &one, 1e-12).unwrap();
        assert!(
            less.std_cramer_rao
                .iter()
                .zip(&got.std_cramer_rao)
                .all(|(a, b)| a < b)
        );
        // No noise at all: no bound (rather than a division by zero).
        assert!(predicted_covariance_for(&problem, &model, &ReadingNoise::default(), 1e-12).is_none());
    }

    #[test]
    fn statistics_name_the_null_combination() {
        let a = DMatrix::from_row_slice(3, 3, &[1.0, 2.0, -2.0, 0.0, 1.0, -1.0, 3.0, 0.5, -0.5]);
        let f = DVector::from_vec(vec![0.1, -0.2, 0.05]);
        let u = [Unknown::Rod(0), Unknown::Probe, Unknown::SphereZ(0)];
        let s = Statistics::new(&a, &f, &u, 1e-9).unwrap();
        assert!(!s.identifiable);
        assert_eq!(s.rank, 2);
        assert_eq!(s.null_space_text(), vec!["lp + sphere1.z".to_string()]);
        assert!(s.std_uncertainty.is_none() && s.condition_number.is_none());
    }
}
