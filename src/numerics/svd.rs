//! Iterative decompositions with a bounded number of iterations.
//!
//! nalgebra's plain `svd()` iterates until convergence, and on non-finite or extreme entries
//! it never converges: a run would hang. Every SVD in the crate goes through [`svd`], which
//! refuses non-finite input at once and stops after [`max_iterations`] sweeps, reporting
//! [`NotConverged`]. On ordinary input it gives the same bits as `svd()` (same tolerance, same
//! algorithm; the cap is far above what a converging decomposition needs).

use nalgebra::{DMatrix, Dyn, SVD};
use thiserror::Error;

/// The tolerance nalgebra's `svd()` uses (5 ε).
const SVD_EPS: f64 = 5.0 * f64::EPSILON;

/// A decomposition that did not converge, or could not be started.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("the singular value decomposition of {what} {why}")]
pub(crate) struct NotConverged {
    /// The matrix, e.g. `the Jacobian`.
    pub what: &'static str,
    /// What went wrong.
    pub why: String,
}

/// The iteration cap for an SVD of a matrix whose smaller dimension is `n`: implicit-shift
/// QR converges in about two sweeps per singular value, so this is a generous bound.
#[must_use]
pub(crate) const fn max_iterations(n: usize) -> usize {
    1000 + 100 * n
}

/// The SVD of `m` (singular values sorted, largest first), with an iteration cap; `what`
/// names the matrix in the error.
pub(crate) fn svd(
    m: DMatrix<f64>,
    compute_u: bool,
    compute_v: bool,
    what: &'static str,
) -> Result<SVD<f64, Dyn, Dyn>, NotConverged> {
    if m.is_empty() {
        return Err(NotConverged {
            what,
            why: format!(
                "cannot be taken: the matrix is empty ({}×{})",
                m.nrows(),
                m.ncols()
            ),
        });
    }
    if !m.iter().all(|v| v.is_finite()) {
        return Err(NotConverged {
            what,
            why: "cannot be taken: the matrix has non-finite entries".into(),
        });
    }
    let cap = max_iterations(m.nrows().min(m.ncols()));
    capped(m, compute_u, compute_v, cap).ok_or_else(|| NotConverged {
        what,
        why: format!("did not converge in {cap} iterations"),
    })
}

/// nalgebra's SVD stopped after `cap` sweeps (`None` then).
fn capped(m: DMatrix<f64>, compute_u: bool, compute_v: bool, cap: usize) -> Option<SVD<f64, Dyn, Dyn>> {
    m.try_svd(compute_u, compute_v, SVD_EPS, cap)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn non_finite_and_empty_matrices_are_errors_not_hangs() {
        let mut m = DMatrix::from_element(4, 3, 1.0);
        m[(2, 1)] = f64::NAN;
        let e = svd(m.clone(), true, true, "a test matrix").unwrap_err();
        assert!(e.to_string().contains("non-finite"), "{e}");
        m[(2, 1)] = f64::INFINITY;
        assert!(svd(m, false, false, "a test matrix").is_err());
        assert!(svd(DMatrix::zeros(0, 3), false, false, "a test matrix").is_err());
    }

    #[test]
    fn the_cap_stops_a_decomposition_that_never_converges() {
        // Without the finite-entry guard: nalgebra's plain `svd()` never returns on a NaN
        // (issue 10: a run hung); the cap makes it give up.
        let mut m = DMatrix::from_element(5, 4, 0.5);
        m[(1, 2)] = f64::NAN;
        assert!(capped(m, true, true, max_iterations(4)).is_none());
    }

    #[test]
    fn ordinary_input_gives_the_bits_of_plain_svd() {
        let m = DMatrix::from_fn(7, 4, |i, j| {
            ((i * 5 + j * 3) % 7) as f64 - 2.5 + 0.01 * (i * j) as f64
        });
        let a = svd(m.clone(), true, true, "a test matrix").unwrap();
        let b = m.svd(true, true);
        assert_eq!(a.singular_values, b.singular_values);
        assert_eq!(a.u, b.u);
        assert_eq!(a.v_t, b.v_t);
    }
}
