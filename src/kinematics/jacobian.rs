use nalgebra::{Matrix3, Vector3};

use super::params::{AXES, carriage_point};
use super::{KinematicsError, Params, forward};

/// Derivatives of the probe-ball centre with respect to the kinematic parameters, at one pose.
///
/// Obtained by implicit differentiation of `‖P − Q_i‖² = l_i²` (eq. 2): with `r_i = P − Q_i`
/// and `A` the matrix of rows `r_iᵀ`, `dP = A⁻¹ (diag(r_i·u_i) dq + diag(l_i) dl)`, and the tip
/// is `P − l_p ẑ`. Columns are dimensionless (m per m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParamJacobian {
    /// The tip position (m) at which the derivatives were taken.
    pub tip: Vector3<f64>,
    /// Column `i`: ∂tip/∂q_i, which is also ∂tip/∂Δq_i.
    pub d_q: Matrix3<f64>,
    /// Column `i`: ∂tip/∂l_i.
    pub d_rod: Matrix3<f64>,
    /// ∂tip/∂l_p = (0, 0, −1).
    pub d_probe: Vector3<f64>,
}

/// The rod vectors at a pose and the adjugate of the matrix A of rows `r_iᵀ`.
struct RodGeometry {
    tip: Vector3<f64>,
    /// `r_i = P − Q_i`.
    r: [Vector3<f64>; 3],
    /// Columns of adj(A): `r1×r2, r2×r0, r0×r1`; `A⁻¹ = adj/det`.
    adj: [Vector3<f64>; 3],
    det: f64,
}

/// FK plus the rod geometry; A⁻¹ by the adjugate (exact for 3×3, cheaper than an LU), with a
/// singular A (rods coplanar) an error.
#[inline(always)]
fn rod_geometry(params: &Params, qm: &[f64; 3]) -> Result<RodGeometry, KinematicsError> {
    let tip = forward(params, qm)?;
    // All rods end at the virtual vertex P, at height h above the carriages' plane:
    // r_i = (ρ_i, h), with ρ_i the horizontal part.
    let h = tip.z + params.probe;
    let rho: [[f64; 2]; 3] = std::array::from_fn(|i| {
        let q = qm[i] + params.dq[i];
        [tip.x - q * AXES[i][0], tip.y - q * AXES[i][1]]
    });
    // With a common z, r_a × r_b = (h(ρ_a,y − ρ_b,y), h(ρ_b,x − ρ_a,x), ρ_a × ρ_b).
    let cross = |a: [f64; 2], b: [f64; 2]| {
        Vector3::new(h * (a[1] - b[1]), h * (b[0] - a[0]), a[0] * b[1] - a[1] * b[0])
    };
    let adj = [
        cross(rho[1], rho[2]),
        cross(rho[2], rho[0]),
        cross(rho[0], rho[1]),
    ];
    let r = rho.map(|p| Vector3::new(p[0], p[1], h));
    let det = r[0].dot(&adj[0]);
    check_regular(params, det)?;
    Ok(RodGeometry { tip, r, adj, det })
}

/// A (rows `r_iᵀ`) must not be singular (rods coplanar). `|r_i| = l_i` at an assembled pose,
/// so `|det A|` is compared with `l0·l1·l2`, squared (no square root on the hot path) and
/// written so that a NaN also fails.
#[inline(always)]
fn check_regular(params: &Params, det: f64) -> Result<(), KinematicsError> {
    let [l0, l1, l2] = params.rod;
    let scale = l0 * l1 * l2;
    let regular = det * det > 1e-24 * scale * scale;
    if regular {
        Ok(())
    } else {
        Err(KinematicsError::Singular {
            what: "det of unit rod-direction matrix",
            value: det / scale,
            limit: 1e-12,
        })
    }
}

/// The tip and all its parameter derivatives at encoder reading `qm` (m).
pub fn param_jacobian(params: &Params, qm: &[f64; 3]) -> Result<ParamJacobian, KinematicsError> {
    let RodGeometry { tip, r, adj, det } = rod_geometry(params, qm)?;
    let inv = Matrix3::from_columns(&adj) / det;
    let rq = Vector3::new(
        r[0].dot(&carriage_point(0, 1.0)),
        r[1].dot(&carriage_point(1, 1.0)),
        r[2].dot(&carriage_point(2, 1.0)),
    );
    let d_q = Matrix3::from_fn(|row, col| inv[(row, col)] * rq[col]);
    let d_rod = Matrix3::from_fn(|row, col| inv[(row, col)] * params.rod[col]);
    Ok(ParamJacobian {
        tip,
        d_q,
        d_rod,
        d_probe: Vector3::new(0.0, 0.0, -1.0),
    })
}

/// One row of parameter derivatives: of `g·tip` for a vector `g` chosen at the tip.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TipGradient {
    /// The tip (m).
    pub tip: Vector3<f64>,
    /// The vector `g` evaluated at the tip.
    pub g: Vector3<f64>,
    /// `g·∂tip/∂l_i`.
    pub d_rod: [f64; 3],
    /// `g·∂tip/∂q_i` (= `g·∂tip/∂Δq_i`).
    pub d_q: [f64; 3],
}

/// The derivatives of `g·tip` with respect to the parameters at encoder reading `qm` (m),
/// where `g = g_of(tip)`. The same implicit differentiation as [`param_jacobian`], but one row
/// instead of two 3×3 blocks: `gᵀA⁻¹` by the adjugate, then scaled per rod (the identification's
/// hot path, written out in scalars).
///
/// Every rod ends at the virtual vertex P, at height h over the carriages' plane, so
/// `r_i = (ρ_i, h)` with ρ_i horizontal; then `det A = h·(ρ1 − ρ0)×(ρ2 − ρ0)` and the adjugate
/// column `r_j × r_k = (h(ρ_j,y − ρ_k,y), h(ρ_k,x − ρ_j,x), ρ_j × ρ_k)`.
#[inline]
pub fn tip_gradient_row(
    params: &Params,
    qm: &[f64; 3],
    g_of: impl Fn(&Vector3<f64>) -> Vector3<f64>,
) -> Result<TipGradient, KinematicsError> {
    let tip = forward(params, qm)?;
    tip_gradient_row_at(params, qm, tip, g_of(&tip))
}

/// [`tip_gradient_row`] when the tip of `qm` is already known (from [`super::forward_many`]),
/// with `g` the vector at that tip.
#[inline]
pub fn tip_gradient_row_at(
    params: &Params,
    qm: &[f64; 3],
    tip: Vector3<f64>,
    g: Vector3<f64>,
) -> Result<TipGradient, KinematicsError> {
    let h = tip.z + params.probe;
    let mut rx = [0.0; 3];
    let mut ry = [0.0; 3];
    for i in 0..3 {
        let q = qm[i] + params.dq[i];
        rx[i] = tip.x - q * AXES[i][0];
        ry[i] = tip.y - q * AXES[i][1];
    }
    let det = h * ((rx[1] - rx[0]) * (ry[2] - ry[0]) - (ry[1] - ry[0]) * (rx[2] - rx[0]));
    check_regular(params, det)?;
    let inv_det = 1.0 / det;
    let mut d_rod = [0.0; 3];
    let mut d_q = [0.0; 3];
    for i in 0..3 {
        let (j, k) = ((i + 1) % 3, (i + 2) % 3);
        let g_adj =
            h * (g.x * (ry[j] - ry[k]) + g.y * (rx[k] - rx[j])) + g.z * (rx[j] * ry[k] - ry[j] * rx[k]);
        let w = g_adj * inv_det;
        d_rod[i] = w * params.rod[i];
        d_q[i] = w * (rx[i] * AXES[i][0] + ry[i] * AXES[i][1]);
    }
    Ok(TipGradient { tip, g, d_rod, d_q })
}

/// ∂tip/∂q^m (m/m) at encoder reading `qm` (m): the joint Jacobian of the PCMM.
pub fn joint_jacobian(params: &Params, qm: &[f64; 3]) -> Result<Matrix3<f64>, KinematicsError> {
    Ok(param_jacobian(params, qm)?.d_q)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::inverse;

    fn params() -> Params {
        Params {
            rod: [0.2902, 0.2901, 0.29005],
            dq: [-0.001, 0.0008, 0.0003],
            probe: 0.02,
        }
    }

    /// Central finite difference of the tip w.r.t. a perturbation function of the parameters.
    fn fd(f: impl Fn(f64) -> Vector3<f64>) -> Vector3<f64> {
        let h = 1e-6;
        (f(h) - f(-h)) / (2.0 * h)
    }

    #[test]
    fn analytic_jacobians_match_finite_differences() {
        let p = params();
        for tip in [
            Vector3::new(0.0, 0.0, 0.15),
            Vector3::new(0.08, -0.05, 0.2),
            Vector3::new(-0.09, 0.03, 0.13),
            Vector3::new(0.0003, -0.1195, 0.2209),
        ] {
            let qm = inverse(&p, &tip).unwrap();
            let j = param_jacobian(&p, &qm).unwrap();
            assert!((j.tip - tip).norm() < 1e-13);
            for i in 0..3 {
                let dq = fd(|h| {
                    let mut q = qm;
                    q[i] += h;
                    forward(&p, &q).unwrap()
                });
                let ddq = fd(|h| {
                    let mut pp = p;
                    pp.dq[i] += h;
                    forward(&pp, &qm).unwrap()
                });
                let dl = fd(|h| {
                    let mut pp = p;
                    pp.rod[i] += h;
                    forward(&pp, &qm).unwrap()
                });
                assert!(
                    (j.d_q.column(i) - dq).norm() < 1e-7,
                    "dq {i}: {} vs {dq}",
                    j.d_q.column(i)
                );
                assert!((j.d_q.column(i) - ddq).norm() < 1e-7);
                assert!((j.d_rod.column(i) - dl).norm() < 1e-7, "dl {i}");
            }
            let g = Vector3::new(0.3, -1.2, 2.0);
            let row = tip_gradient_row(&p, &qm, |_| g).unwrap();
            for i in 0..3 {
                assert!((row.d_rod[i] - g.dot(&j.d_rod.column(i))).abs() < 1e-12);
                assert!((row.d_q[i] - g.dot(&j.d_q.column(i))).abs() < 1e-12);
            }
            let dp = fd(|h| {
                let mut pp = p;
                pp.probe += h;
                forward(&pp, &qm).unwrap()
            });
            assert!((j.d_probe - dp).norm() < 1e-7);
        }
    }
}
