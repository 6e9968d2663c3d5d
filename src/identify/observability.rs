//! Observability indices of an identification Jacobian: how well a set of touches determines
//! a set of unknowns, independently of the draw.
//!
//! With `J` the m×n Jacobian of the evaluating equations (m touches, n unknowns) and
//! `σ_1 ≥ … ≥ σ_n` its singular values:
//! - O1 (Borm & Menq, 1991): `(σ_1·…·σ_n)^(1/n) / √m`, the geometric mean per touch: the
//!   volume of the error ellipsoid's inverse;
//! - O3: `σ_n`, the worst direction's sensitivity;
//! - O4 (Nahvi & Hollerbach, 1996, "noise amplification index"): `σ_n² / σ_1`, small when the
//!   worst direction is both insensitive and much worse than the best;
//! - the condition number `σ_1/σ_n`.
//!
//! Every unknown is a length (m) and every equation an area (m²), so J is in m and the indices
//! in m (O4 too), without any column scaling.

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

/// The indices of one Jacobian.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Observability {
    /// Singular values of J (m), largest first.
    pub singular_values: Vec<f64>,
    /// σ_1/σ_n; `None` when σ_n = 0.
    pub condition_number: Option<f64>,
    /// O1 = (Π σ_i)^(1/n) / √m (m).
    pub o1: f64,
    /// O3 = σ_n (m).
    pub o3: f64,
    /// O4 = σ_n²/σ_1 (m).
    pub o4: f64,
}

/// The observability indices of `jac` (m×n, m ≥ 1, n ≥ 1); `None` for an empty matrix or one
/// with a non-finite entry.
#[must_use]
pub fn observability(jac: &DMatrix<f64>) -> Option<Observability> {
    let (m, n) = jac.shape();
    if m == 0 || n == 0 || jac.iter().any(|x| !x.is_finite()) {
        return None;
    }
    let mut s: Vec<f64> = jac
        .clone()
        .svd(false, false)
        .singular_values
        .iter()
        .copied()
        .collect();
    s.sort_by(|a, b| b.total_cmp(a));
    // A wide J has only m singular values; the missing n − m are zero.
    s.resize(n, 0.0);
    let (smax, smin) = (s[0], s[n - 1]);
    // Geometric mean through logarithms (the product of 18 values of ~1e-4 underflows).
    let o1 = if smin > 0.0 {
        (s.iter().map(|v| v.ln()).sum::<f64>() / n as f64).exp() / (m as f64).sqrt()
    } else {
        0.0
    };
    Some(Observability {
        condition_number: (smin > 0.0).then(|| smax / smin),
        o1,
        o3: smin,
        o4: if smax > 0.0 { smin * smin / smax } else { 0.0 },
        singular_values: s,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn indices_of_a_known_spectrum() {
        // J = U diag(4, 2, 1) Vᵀ padded to 5 rows, with orthogonal U, V built from rotations:
        // the indices depend on the singular values and m alone.
        let (c, s) = (0.6, 0.8);
        let v = DMatrix::from_row_slice(3, 3, &[c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0]);
        // Orthonormal left singular vectors in R^5: e1, e2 and c·e3 + s·e4.
        let mut u = DMatrix::zeros(5, 3);
        u[(1, 0)] = 1.0;
        u[(2, 1)] = 1.0;
        u[(3, 2)] = c;
        u[(4, 2)] = s;
        let j = u * DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![4.0, 2.0, 1.0])) * v.transpose();
        let o = observability(&j).unwrap();
        for (a, b) in o.singular_values.iter().zip([4.0, 2.0, 1.0]) {
            assert!((a - b).abs() < 1e-12, "{:?}", o.singular_values);
        }
        assert!((o.condition_number.unwrap() - 4.0).abs() < 1e-12);
        assert!((o.o1 - 2.0 / 5f64.sqrt()).abs() < 1e-12);
        assert!((o.o3 - 1.0).abs() < 1e-12);
        assert!((o.o4 - 0.25).abs() < 1e-12);
        // Rank deficient and wide matrices: σ_n = 0.
        let z = observability(&DMatrix::from_row_slice(1, 2, &[1.0, 1.0])).unwrap();
        assert_eq!(z.o3, 0.0);
        assert!(z.condition_number.is_none());
        assert!(observability(&DMatrix::from_element(2, 2, f64::NAN)).is_none());
    }
}
