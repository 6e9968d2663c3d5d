//! Dense linear least squares for the identification: one Householder QR of the Jacobian per
//! Gauss-Newton iteration, and everything else (step, gradient, predicted reduction, damped
//! steps, statistics) from its small triangular factor.
//!
//! Written out rather than taken from nalgebra's `QR` because it runs in every iteration on
//! small tall matrices (36×9 in the paper's Table 3), where the generic code's bookkeeping and
//! allocations dominated; nalgebra's SVD is still used on the n×n factor. The kernels sum in
//! four interleaved partial sums, a fixed order: results are the same on every run.

use nalgebra::{DMatrix, DVector};

/// `Σ a_i·b_i` over the common length, in four partial sums (vectorises to packed SIMD).
#[inline(always)]
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [0.0; 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let tail: f64 = ca
        .remainder()
        .iter()
        .zip(cb.remainder())
        .map(|(x, y)| x * y)
        .sum();
    for (x, y) in ca.zip(cb) {
        for l in 0..4 {
            acc[l] += x[l] * y[l];
        }
    }
    (acc[0] + acc[2]) + (acc[1] + acc[3]) + tail
}

/// `y ← y + alpha·x` over the common length.
#[inline(always)]
fn axpy(alpha: f64, x: &[f64], y: &mut [f64]) {
    for (yi, xi) in y.iter_mut().zip(x) {
        *yi += alpha * xi;
    }
}

/// The Householder QR `A = QR` of an m×n matrix together with `Qᵀb` for one right-hand side.
/// A wide matrix (m < n) is treated as padded with zero rows, which changes neither the
/// least-squares problem nor its singular values and right singular vectors.
#[derive(Debug, Clone)]
pub(crate) struct Factor {
    /// The n×n upper-triangular factor R.
    pub r: DMatrix<f64>,
    /// The first n entries of `Qᵀb`.
    pub qtb: DVector<f64>,
}

impl Factor {
    /// Factor `a` (m×n) with right-hand side `b` (m).
    #[must_use]
    pub fn new(a: &DMatrix<f64>, b: &DVector<f64>) -> Self {
        let (m, n) = a.shape();
        let rows = m.max(n);
        // Column-major working copy, padded with zero rows when wide.
        let (mut w, mut rhs) = if m >= n {
            (a.as_slice().to_vec(), b.as_slice().to_vec())
        } else {
            let mut w = vec![0.0; rows * n];
            for c in 0..n {
                w[c * rows..c * rows + m].copy_from_slice(a.column(c).as_slice());
            }
            let mut rhs = vec![0.0; rows];
            rhs[..m].copy_from_slice(b.as_slice());
            (w, rhs)
        };
        let mut diag = vec![0.0; n];
        for k in 0..n {
            let (done, rest) = w.split_at_mut((k + 1) * rows);
            let v = &mut done[k * rows + k..];
            let norm2 = dot(v, v);
            if norm2 == 0.0 {
                continue;
            }
            let norm = norm2.sqrt();
            // Reflect x onto alpha·e1 with alpha of the opposite sign to x0 (no cancellation):
            // v = x − alpha·e1, ‖v‖² = 2‖x‖(‖x‖ + |x0|).
            let alpha = if v[0] > 0.0 { -norm } else { norm };
            let vn2 = 2.0 * norm * (norm + v[0].abs());
            v[0] -= alpha;
            diag[k] = alpha;
            let beta = 2.0 / vn2;
            for j in k + 1..n {
                let c = &mut rest[(j - k - 1) * rows + k..(j - k) * rows];
                axpy(-beta * dot(v, c), v, c);
            }
            let c = &mut rhs[k..];
            axpy(-beta * dot(v, c), v, c);
        }
        // Compact R (the top n×n, stride `rows`) to stride n in place: every element moves to
        // an index no greater than its own, in increasing order, so none is overwritten early.
        for j in 0..n {
            for i in 0..n {
                w[j * n + i] = if i < j {
                    w[j * rows + i]
                } else if i == j {
                    diag[j]
                } else {
                    0.0
                };
            }
        }
        w.truncate(n * n);
        rhs.truncate(n);
        Self {
            r: DMatrix::from_vec(n, n, w),
            qtb: DVector::from_vec(rhs),
        }
    }

    /// Whether every |R_ii| exceeds `rtol·max|R_jj|`: A has full column rank to that tolerance
    /// (and back-substitution is safe).
    #[must_use]
    pub fn well_conditioned(&self, rtol: f64) -> bool {
        let dmax = self.r.diagonal().amax();
        dmax > 0.0 && self.r.diagonal().iter().all(|d| d.abs() > rtol * dmax)
    }

    /// The least-squares solution of `A·x ≈ b` (the pseudo-inverse step `x = A# b`):
    /// `R⁻¹Qᵀb` by back-substitution when R is well conditioned, otherwise the SVD of R with
    /// singular values below `rtol·σ_max` treated as zero (the minimum-norm solution).
    #[must_use]
    pub fn solve(&self, rtol: f64) -> DVector<f64> {
        if self.well_conditioned(rtol)
            && let Some(x) = self.r.solve_upper_triangular(&self.qtb)
            && x.iter().all(|v| v.is_finite())
        {
            return x;
        }
        pinv_solve_svd(&self.r, &self.qtb, rtol)
    }

    /// `Aᵀb = RᵀQᵀb`.
    #[must_use]
    pub fn at_b(&self) -> DVector<f64> {
        self.r.tr_mul(&self.qtb)
    }

    /// `‖A·x‖²` = `‖R·x‖²`.
    #[must_use]
    pub fn image_norm2(&self, x: &DVector<f64>) -> f64 {
        (&self.r * x).norm_squared()
    }

    /// The damped least-squares step: `[A; diag(sqrt(d))]·x ≈ [b; 0]`, solved as the
    /// equivalent `[R; diag(sqrt(d))]·x ≈ [Qᵀb; 0]` (2n rows instead of m + n).
    #[must_use]
    pub fn solve_damped(&self, d: &[f64], rtol: f64) -> DVector<f64> {
        let n = self.r.ncols();
        let a = DMatrix::from_fn(2 * n, n, |i, j| {
            if i < n {
                self.r[(i, j)]
            } else if i - n == j {
                d[j].sqrt()
            } else {
                0.0
            }
        });
        let b = DVector::from_fn(2 * n, |i, _| if i < n { self.qtb[i] } else { 0.0 });
        Factor::new(&a, &b).solve(rtol)
    }
}

/// Truncated pseudo-inverse solution of `a·x ≈ b` by SVD (singular values below `rtol·σ_max`
/// treated as zero): the minimum-norm least-squares solution.
fn pinv_solve_svd(a: &DMatrix<f64>, b: &DVector<f64>, rtol: f64) -> DVector<f64> {
    let svd = a.clone().svd(true, true);
    let (u, vt) = (
        svd.u.as_ref().expect("u requested"),
        svd.v_t.as_ref().expect("v requested"),
    );
    let smax = svd.singular_values.max();
    let utb = u.tr_mul(b);
    let y = DVector::from_fn(svd.singular_values.len(), |i, _| {
        let s = svd.singular_values[i];
        if s > rtol * smax && s > 0.0 {
            utb[i] / s
        } else {
            0.0
        }
    });
    vt.tr_mul(&y)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pinv_solve(a: &DMatrix<f64>, b: &DVector<f64>, rtol: f64) -> DVector<f64> {
        Factor::new(a, b).solve(rtol)
    }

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
        // Wide (m < n): the minimum-norm solution of an exactly solvable system.
        let a = DMatrix::from_row_slice(1, 2, &[3.0, 4.0]);
        let b = DVector::from_vec(vec![5.0]);
        let x = pinv_solve(&a, &b, 1e-12);
        assert!((x[0] - 0.6).abs() < 1e-14 && (x[1] - 0.8).abs() < 1e-14);
    }

    #[test]
    fn factor_matches_normal_equations() {
        let a = DMatrix::from_fn(13, 5, |i, j| {
            ((i * 7 + j * 3) % 11) as f64 - 5.0 + 0.1 * (i * j) as f64
        });
        let b = DVector::from_fn(13, |i, _| (i as f64).sin());
        let fac = Factor::new(&a, &b);
        let r = &fac.r;
        // RᵀR = AᵀA (R unique up to row signs), strictly upper triangular below the diagonal,
        // and the least-squares solutions agree.
        assert!((r.transpose() * r - a.transpose() * &a).amax() < 1e-10);
        assert!((0..5).all(|i| (0..i).all(|j| r[(i, j)] == 0.0)));
        let x_ref = (a.transpose() * &a)
            .cholesky()
            .unwrap()
            .solve(&(a.transpose() * &b));
        assert!((fac.solve(1e-12) - &x_ref).amax() < 1e-10);
        // Aᵀb, ‖Ax‖² and the residual norm from the factor.
        assert!((fac.at_b() - a.transpose() * &b).amax() < 1e-12);
        assert!((fac.image_norm2(&x_ref) - (&a * &x_ref).norm_squared()).abs() < 1e-10);
        // The damped step equals the stacked system's least-squares solution.
        let d: [f64; 5] = [0.5, 0.1, 2.0, 0.0, 1e-3];
        let mut stacked = DMatrix::zeros(18, 5);
        stacked.view_mut((0, 0), (13, 5)).copy_from(&a);
        for (c, dc) in d.iter().enumerate() {
            stacked[(13 + c, c)] = dc.sqrt();
        }
        let mut sb = DVector::zeros(18);
        sb.rows_mut(0, 13).copy_from(&b);
        let damped_ref = (stacked.transpose() * &stacked)
            .cholesky()
            .unwrap()
            .solve(&(stacked.transpose() * &sb));
        assert!((fac.solve_damped(&d, 1e-12) - damped_ref).amax() < 1e-10);
    }

    #[test]
    fn dot_matches_naive_sum_for_every_length() {
        for n in 0..11 {
            let a: Vec<f64> = (0..n).map(|i| 1.0 + i as f64).collect();
            let b: Vec<f64> = (0..n).map(|i| 0.5 * i as f64 - 2.0).collect();
            let naive: f64 = a.iter().zip(&b).map(|(x, y)| x * y).sum();
            assert_eq!(dot(&a, &b), naive, "n = {n}");
        }
    }
}
