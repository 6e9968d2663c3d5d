use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use super::{Model, Problem, Unknown};

/// Least-squares solution of `a·x ≈ b` (the pseudo-inverse step `x = a# b`); on numerical
/// rank deficiency, by SVD with singular values below `rtol·σ_max` treated as zero
/// (minimum-norm step).
#[must_use]
pub(crate) fn pinv_solve(a: &DMatrix<f64>, b: &DVector<f64>, rtol: f64) -> DVector<f64> {
    let (m, n) = a.shape();
    if m >= n {
        // Householder QR, A = QR. With every |R_ii| above rtol·max|R_jj| (A not numerically
        // rank-deficient), the least-squares solution is R⁻¹Qᵀb by back-substitution: backward
        // stable, and the same as the pseudo-inverse of eq. (10). Otherwise the SVD of the small
        // n×n R (A = (QU)ΣVᵀ) gives the truncated, minimum-norm pseudo-inverse solution.
        let (r, qtb) = householder_r(a, b);
        let dmax = r.diagonal().amax();
        if r.diagonal().iter().all(|d| d.abs() > rtol * dmax)
            && let Some(x) = r.solve_upper_triangular(&qtb)
            && x.iter().all(|v| v.is_finite())
        {
            return x;
        }
        return pinv_solve_square(&r, &qtb, rtol);
    }
    pinv_solve_square(a, b, rtol)
}

/// Householder QR of a tall m×n matrix `a` (m ≥ n): the n×n upper-triangular R of `a = QR`
/// and the first n entries of Qᵀb. Written out (rather than nalgebra's `QR`) because it runs in
/// every Gauss-Newton iteration on small tall matrices, where the generic code's overhead
/// dominated; columns are contiguous in nalgebra's column-major storage.
pub(crate) fn householder_r(a: &DMatrix<f64>, b: &DVector<f64>) -> (DMatrix<f64>, DVector<f64>) {
    let (m, n) = a.shape();
    let mut w = a.clone();
    let mut bb = b.clone();
    let data = w.as_mut_slice();
    let rhs = bb.as_mut_slice();
    let mut v = vec![0.0; m];
    for k in 0..n.min(m) {
        let col = &data[k * m..(k + 1) * m];
        let norm = col[k..].iter().map(|x| x * x).sum::<f64>().sqrt();
        if norm == 0.0 {
            continue;
        }
        let alpha = if col[k] > 0.0 { -norm } else { norm };
        v[k..].copy_from_slice(&col[k..]);
        v[k] -= alpha;
        let vn2: f64 = v[k..].iter().map(|x| x * x).sum();
        if vn2 == 0.0 {
            continue;
        }
        let vk = &v[k..];
        let reflect = |c: &mut [f64]| {
            let s: f64 = vk.iter().zip(c.iter()).map(|(a, b)| a * b).sum();
            let f = 2.0 * s / vn2;
            for (ci, vi) in c.iter_mut().zip(vk) {
                *ci -= f * vi;
            }
        };
        for j in k..n {
            reflect(&mut data[j * m + k..(j + 1) * m]);
        }
        reflect(&mut rhs[k..]);
    }
    let r = DMatrix::from_fn(n, n, |i, j| if i <= j && i < m { w[(i, j)] } else { 0.0 });
    (r, bb.rows(0, n.min(m)).into_owned())
}

fn pinv_solve_square(a: &DMatrix<f64>, b: &DVector<f64>, rtol: f64) -> DVector<f64> {
    let svd = a.clone().svd(true, true);
    let (u, vt) = (
        svd.u.as_ref().expect("u requested"),
        svd.v_t.as_ref().expect("v requested"),
    );
    let smax = svd.singular_values.max();
    let utb = u.transpose() * b;
    let mut y = DVector::zeros(svd.singular_values.len());
    for (i, &s) in svd.singular_values.iter().enumerate() {
        if s > rtol * smax && s > 0.0 {
            y[i] = utb[i] / s;
        }
    }
    vt.transpose() * y
}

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
    #[must_use]
    pub fn new(jac: &DMatrix<f64>, f: &DVector<f64>, unknowns: &[Unknown], rank_tolerance: f64) -> Self {
        let (m, n) = (jac.nrows(), jac.ncols());
        // For a tall J, J = QR and R (n×n) has the same singular values and right vectors.
        let svd = if m > n {
            householder_r(jac, &DVector::zeros(m)).0.svd(false, true)
        } else {
            jac.clone().svd(false, true)
        };
        let vt = svd.v_t.expect("v requested");
        // Sort singular values with their vectors, largest first.
        let mut order: Vec<usize> = (0..svd.singular_values.len()).collect();
        order.sort_by(|&a, &b| svd.singular_values[b].total_cmp(&svd.singular_values[a]));
        let s: Vec<f64> = order.iter().map(|&i| svd.singular_values[i]).collect();
        let smax = s.first().copied().unwrap_or(0.0);
        let rank = s
            .iter()
            .filter(|&&v| v > rank_tolerance * smax && v > 0.0)
            .count();
        let identifiable = rank == n;
        // Null directions: right singular vectors of the tiny singular values, plus, when
        // m < n, those that the thin SVD does not return (found as the complement).
        let mut null_space = Vec::new();
        if !identifiable {
            // SVD of J padded with zero rows to at least n×n, so that every right singular
            // vector is returned (also those that m < n leaves out).
            let padded = DMatrix::from_fn(m.max(n), n, |r, c| if r < m { jac[(r, c)] } else { 0.0 });
            let full = padded.svd(false, true);
            let vt_full = full.v_t.expect("v requested");
            for (c, &sv) in full.singular_values.iter().enumerate() {
                if sv <= rank_tolerance * smax || sv == 0.0 {
                    let v = vt_full.row(c).transpose();
                    let vmax = v.amax();
                    let lead = v.iter().copied().find(|x| x.abs() == vmax).unwrap_or(1.0);
                    let sign = if lead < 0.0 { -1.0 } else { 1.0 };
                    let combo: Vec<(String, f64)> = v
                        .iter()
                        .zip(unknowns)
                        .filter(|(x, _)| x.abs() >= 0.05 * vmax)
                        .map(|(x, u)| (u.to_string(), sign * x / vmax))
                        .collect();
                    null_space.push(combo);
                }
            }
        }
        let dof = m as isize - n as isize;
        let sigma_hat = (dof > 0).then(|| (f.norm_squared() / dof as f64).sqrt());
        let (std_uncertainty, correlation) = if identifiable {
            let sv = DVector::from_iterator(s.len(), order.iter().map(|&i| svd.singular_values[i]));
            let vt_sorted = DMatrix::from_fn(n, n, |r, c| vt[(order[r], c)]);
            let inv = inv_normal(&vt_sorted, &sv);
            let std = sigma_hat.map(|sh| (0..n).map(|i| sh * inv[(i, i)].sqrt()).collect());
            (std, Some(correlation(&inv)))
        } else {
            (None, None)
        };
        Self {
            condition_number: identifiable.then(|| smax / s[n - 1]),
            singular_values: s,
            rank,
            identifiable,
            null_space,
            dof,
            sigma_hat,
            std_uncertainty,
            correlation,
        }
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

/// Predicted uncertainty of the unknowns for i.i.d. Gaussian encoder noise σ_q (m) on every
/// carriage reading; `None` when J is rank-deficient or the model cannot be evaluated.
#[must_use]
pub fn predicted_covariance(
    problem: &Problem,
    model: &Model,
    sigma_q: f64,
    rank_tolerance: f64,
) -> Option<NoiseModelCovariance> {
    let (_, jac) = problem.linearize(model).ok()?;
    let grads = problem.noise_gradients(model).ok()?;
    let var: Vec<f64> = grads
        .iter()
        .map(|g| sigma_q * sigma_q * g.norm_squared())
        .collect();
    let n = jac.ncols();
    let svd = jac.clone().svd(true, true);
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
    let svdw = jw.svd(false, true);
    let crlb = inv_normal(svdw.v_t.as_ref()?, &svdw.singular_values);
    Some(NoiseModelCovariance {
        std_least_squares: (0..n).map(|i| cov_ls[(i, i)].sqrt()).collect(),
        std_cramer_rao: (0..n).map(|i| crlb[(i, i)].sqrt()).collect(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pinv_solve_is_least_squares_and_truncates() {
        // Overdetermined, full rank: matches the normal equations.
        let a = DMatrix::from_row_slice(4, 2, &[1.0, 0.0, 1.0, 1.0, 1.0, 2.0, 1.0, 3.0]);
        let b = DVector::from_vec(vec![1.0, 2.0, 2.9, 4.2]);
        let x = pinv_solve(&a, &b, 1e-12);
        let normal = (a.transpose() * &a).try_inverse().unwrap() * a.transpose() * &b;
        assert!((x - normal).norm() < 1e-12);
        // Two identical columns: the minimum-norm solution splits the coefficient equally.
        let a = DMatrix::from_row_slice(3, 2, &[1.0, 1.0, 2.0, 2.0, 3.0, 3.0]);
        let b = DVector::from_vec(vec![2.0, 4.0, 6.0]);
        let x = pinv_solve(&a, &b, 1e-12);
        assert!((x[0] - 1.0).abs() < 1e-12 && (x[1] - 1.0).abs() < 1e-12);
    }

    #[test]
    fn householder_r_matches_nalgebra_qr() {
        let a = DMatrix::from_fn(12, 4, |i, j| {
            ((i * 7 + j * 3) % 11) as f64 - 5.0 + 0.1 * (i * j) as f64
        });
        let b = DVector::from_fn(12, |i, _| (i as f64).sin());
        let (r, qtb) = householder_r(&a, &b);
        // RᵀR = AᵀA (R unique up to row signs) and the least-squares solutions agree.
        assert!((r.transpose() * &r - a.transpose() * &a).amax() < 1e-10);
        let x = r.solve_upper_triangular(&qtb).unwrap();
        let x_ref = (a.transpose() * &a)
            .cholesky()
            .unwrap()
            .solve(&(a.transpose() * &b));
        assert!((x - x_ref).amax() < 1e-10);
        assert!((0..4).all(|i| (0..i).all(|j| r[(i, j)] == 0.0)));
    }

    #[test]
    fn statistics_name_the_null_combination() {
        let a = DMatrix::from_row_slice(3, 3, &[1.0, 2.0, -2.0, 0.0, 1.0, -1.0, 3.0, 0.5, -0.5]);
        let f = DVector::from_vec(vec![0.1, -0.2, 0.05]);
        let u = [Unknown::Rod(0), Unknown::Probe, Unknown::SphereZ(0)];
        let s = Statistics::new(&a, &f, &u, 1e-9);
        assert!(!s.identifiable);
        assert_eq!(s.rank, 2);
        assert_eq!(s.null_space_text(), vec!["lp + sphere1.z".to_string()]);
        assert!(s.std_uncertainty.is_none() && s.condition_number.is_none());
    }
}
