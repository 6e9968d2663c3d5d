//! Dense linear least squares for the identification: one Householder QR of the Jacobian per
//! Gauss-Newton iteration, and everything else (step, gradient, predicted reduction, damped
//! steps, statistics) from its small triangular factor.
//!
//! Written out rather than taken from nalgebra's `QR` because it runs in every iteration on
//! small tall matrices (36×9 in the paper's Table 3), where the generic code's bookkeeping and
//! allocations dominated; nalgebra's SVD is still used on the n×n factor. The kernels sum in
//! four interleaved partial sums, a fixed order: results are the same on every run. On x86-64
//! CPUs with AVX2 the Householder kernel runs as a 4-wide build of the same code, chosen at
//! run time ([`crate::numerics::simd`]; the same bits, tested).

use nalgebra::{DMatrix, DVector};

use crate::numerics::{self, NotConverged};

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
        Self::with_workspace(a, b, &mut Vec::new())
    }

    /// [`Factor::new`] with a reusable working copy of `a` (its contents on entry do not
    /// matter): the Gauss-Newton loop factors a matrix of the same size every iteration.
    #[must_use]
    pub fn with_workspace(a: &DMatrix<f64>, b: &DVector<f64>, w: &mut Vec<f64>) -> Self {
        let (m, n) = a.shape();
        let rows = m.max(n);
        // Column-major working copy, padded with zero rows when wide.
        w.clear();
        let mut rhs = vec![0.0; rows];
        rhs[..m].copy_from_slice(b.as_slice());
        if m >= n {
            w.extend_from_slice(a.as_slice());
        } else {
            w.resize(rows * n, 0.0);
            for c in 0..n {
                w[c * rows..c * rows + m].copy_from_slice(a.column(c).as_slice());
            }
        }
        let mut diag = vec![0.0; n];
        householder(w, &mut rhs, rows, &mut diag);
        let r = DMatrix::from_fn(n, n, |i, j| {
            if i < j {
                w[j * rows + i]
            } else if i == j {
                diag[j]
            } else {
                0.0
            }
        });
        rhs.truncate(n);
        Self {
            r,
            qtb: DVector::from_vec(rhs),
        }
    }

    /// Whether every |R_ii| exceeds `rtol·max|R_jj|`: A has full column rank to that tolerance
    /// (and back-substitution is safe).
    #[must_use]
    pub fn well_conditioned(&self, rtol: f64) -> bool {
        let n = self.r.ncols();
        let dmax = (0..n).map(|i| self.r[(i, i)].abs()).fold(0.0, f64::max);
        dmax > 0.0 && (0..n).all(|i| self.r[(i, i)].abs() > rtol * dmax)
    }

    /// The least-squares solution of `A·x ≈ b` (the pseudo-inverse step `x = A# b`):
    /// `R⁻¹Qᵀb` by back-substitution when R is well conditioned, otherwise the SVD of R with
    /// singular values below `rtol·σ_max` treated as zero (the minimum-norm solution).
    /// The SVD is capped ([`crate::numerics`]): non-finite entries or a decomposition that does
    /// not converge are an error, never a hang.
    pub fn solve(&self, rtol: f64) -> Result<DVector<f64>, NotConverged> {
        if self.well_conditioned(rtol) {
            let mut x = self.qtb.clone();
            back_substitute(&self.r, x.as_mut_slice());
            if x.iter().all(|v| v.is_finite()) {
                return Ok(x);
            }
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
    pub fn solve_damped(&self, d: &[f64], rtol: f64) -> Result<DVector<f64>, NotConverged> {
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

/// Solve `R·x = b` in place (`b` becomes x), with R the leading `b.len()`-square block of the
/// upper-triangular, column-major `r`, column by column (contiguous in storage). A zero
/// diagonal gives non-finite entries, for the caller to check.
pub(crate) fn back_substitute(r: &DMatrix<f64>, b: &mut [f64]) {
    let stride = r.nrows();
    let data = r.as_slice();
    for j in (0..b.len()).rev() {
        let col = &data[j * stride..j * stride + j + 1];
        let xj = b[j] / col[j];
        b[j] = xj;
        axpy(-xj, &col[..j], &mut b[..j]);
    }
}

crate::numerics::simd::avx2_dispatch! {
    /// Householder triangularisation in place of the column-major `w` (`rows` per column) and
    /// of `rhs`: afterwards the strict upper triangle of w's top n rows is R's, `diag` holds R's
    /// diagonal and the top n entries of `rhs` are Qᵀb.
    fn householder / householder_avx2 (w: &mut [f64], rhs: &mut [f64], rows: usize, diag: &mut [f64])
        => householder_body
}

#[inline(always)]
fn householder_body(w: &mut [f64], rhs: &mut [f64], rows: usize, diag: &mut [f64]) {
    let n = diag.len();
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
        for c in rest.chunks_exact_mut(rows) {
            let c = &mut c[k..];
            axpy(-beta * dot(v, c), v, c);
        }
        let c = &mut rhs[k..];
        axpy(-beta * dot(v, c), v, c);
    }
}

/// Truncated pseudo-inverse solution of `a·x ≈ b` by SVD (singular values below `rtol·σ_max`
/// treated as zero): the minimum-norm least-squares solution.
fn pinv_solve_svd(a: &DMatrix<f64>, b: &DVector<f64>, rtol: f64) -> Result<DVector<f64>, NotConverged> {
    let svd = numerics::svd(a.clone(), true, true, "the triangular factor R")?;
    let (Some(u), Some(vt)) = (svd.u.as_ref(), svd.v_t.as_ref()) else {
        unreachable!("u and v were requested")
    };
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
    Ok(vt.tr_mul(&y))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pinv_solve(a: &DMatrix<f64>, b: &DVector<f64>, rtol: f64) -> DVector<f64> {
        Factor::new(a, b).solve(rtol).unwrap()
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
        assert!((fac.solve(1e-12).unwrap() - &x_ref).amax() < 1e-10);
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
        assert!((fac.solve_damped(&d, 1e-12).unwrap() - damped_ref).amax() < 1e-10);
    }

    #[test]
    fn dot_sums_in_its_documented_order_for_every_length() {
        // Products of very different sizes, where the order of the additions changes the
        // result: the kernel must sum in four lanes (lane l takes the products l, l+4, …),
        // combine them as (0 + 2) + (1 + 3), and add the tail last, whatever the length.
        let big = 2f64.powi(60);
        for n in 0..14 {
            let a: Vec<f64> = (0..n)
                .map(|i| match i % 4 {
                    0 => big,
                    2 => -big,
                    _ => 1.0 + i as f64,
                })
                .collect();
            let b: Vec<f64> = (0..n)
                .map(|i| if i % 4 == 2 { 1.0 } else { 1.0 + (i / 4) as f64 })
                .collect();
            let p: Vec<f64> = a.iter().zip(&b).map(|(x, y)| x * y).collect();
            let body = n - n % 4;
            let mut lane = [0.0; 4];
            for (i, v) in p[..body].iter().enumerate() {
                lane[i % 4] += v;
            }
            let tail: f64 = p[body..].iter().sum();
            let expected = (lane[0] + lane[2]) + (lane[1] + lane[3]) + tail;
            assert_eq!(dot(&a, &b).to_bits(), expected.to_bits(), "n = {n}");
        }
        // Lanes first, then the tail: (2⁶⁰ − 2⁶⁰) + 1 = 1, where (1 + 2⁶⁰) − 2⁶⁰ = 0.
        assert_eq!(dot(&[big, -big, 0.0, 0.0, 1.0], &[1.0; 5]), 1.0);
        // The values do tell orders apart: the plain left-to-right sum differs here.
        let (a, b): (Vec<f64>, Vec<f64>) = (vec![big, 1.0, -big, 1.0, 1.0], vec![1.0; 5]);
        let naive: f64 = a.iter().zip(&b).map(|(x, y)| x * y).sum();
        assert_ne!(dot(&a, &b), naive);
    }
    type Kernel = dyn Fn(&mut [f64], &mut [f64], usize, &mut [f64]);

    #[test]
    fn householder_is_bit_identical_on_every_code_path() {
        // The AVX2 build of the kernel must give the same bits as the baseline (determinism
        // across machines), on shapes that exercise every remainder of the 4-wide loops.
        // Without AVX2 the dispatcher runs the baseline: nothing to compare, said so.
        if !crate::numerics::simd::avx2_available_or_report_skip(
            "householder_is_bit_identical_on_every_code_path",
        ) {
            return;
        }
        for (m, n) in [(36, 9), (13, 5), (7, 7), (146, 18), (3, 2)] {
            let a: Vec<f64> = (0..m * n)
                .map(|i| ((i * 7919 + 13) % 101) as f64 / 50.0 - 1.0 + 1e-3 * (i as f64).sin())
                .collect();
            let b: Vec<f64> = (0..m).map(|i| (i as f64 * 0.7).cos()).collect();
            let run = |kernel: &Kernel| {
                let (mut w, mut rhs, mut diag) = (a.clone(), b.clone(), vec![0.0; n]);
                kernel(&mut w, &mut rhs, m, &mut diag);
                let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                (bits(&w), bits(&rhs), bits(&diag))
            };
            let baseline = run(&|w, r, rows, d| householder_body(w, r, rows, d));
            assert_eq!(
                run(&|w, r, rows, d| householder(w, r, rows, d)),
                baseline,
                "{m}×{n}"
            );
            #[cfg(target_arch = "x86_64")]
            if std::arch::is_x86_feature_detected!("avx2") {
                // SAFETY: AVX2 is available (checked just above).
                let avx2 = run(&|w, r, rows, d| unsafe { householder_avx2(w, r, rows, d) });
                assert_eq!(avx2, baseline, "{m}×{n}");
            }
        }
    }
}
