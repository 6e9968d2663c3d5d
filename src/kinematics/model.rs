use nalgebra::Vector3;

use super::params::AXES;
use super::{KinematicsError, Params};

/// Inverse kinematics (eq. 3 solved for `q_i`): the *virtual* carriage positions (m) that put
/// the probe-ball centre at `tip` (m).
///
/// With `a_i = P_xy·u_i` and `ρ_i² = |P_xy|² − a_i²`,
/// `q_i = a_i + sqrt(l_i² − (z + l_p)² − ρ_i²)`: the outer root, carriage beyond the effector.
pub fn inverse_virtual(params: &Params, tip: &Vector3<f64>) -> Result<[f64; 3], KinematicsError> {
    if !tip.iter().all(|v| v.is_finite()) {
        return Err(KinematicsError::NonFinite);
    }
    let w = tip.z + params.probe;
    let r2 = tip.x * tip.x + tip.y * tip.y;
    let mut q = [0.0; 3];
    for (i, qi) in q.iter_mut().enumerate() {
        let a = tip.x * AXES[i][0] + tip.y * AXES[i][1];
        let rho2 = r2 - a * a;
        let radicand = params.rod[i] * params.rod[i] - w * w - rho2;
        if radicand < 0.0 {
            return Err(KinematicsError::Unreachable {
                axis: i,
                x: tip.x,
                y: tip.y,
                z: tip.z,
                radicand,
            });
        }
        *qi = a + radicand.sqrt();
    }
    Ok(q)
}

/// Inverse kinematics returning what the encoders read: `q^m_i = q_i − Δq_i` (m).
pub fn inverse(params: &Params, tip: &Vector3<f64>) -> Result<[f64; 3], KinematicsError> {
    let q = inverse_virtual(params, tip)?;
    Ok([q[0] - params.dq[0], q[1] - params.dq[1], q[2] - params.dq[2]])
}

/// Forward kinematics from *virtual* carriage positions `q` (m): the probe-ball centre (m).
///
/// Corrected eq. (4), with `D = q0q1 + q1q2 + q2q0`:
/// - `2√3·D·x = (q2−q1)(q0² + 2q0q1 + 2q0q2 + q1q2) − (q2−q1)·l0² + (2q0+q2)·l1² − (2q0+q1)·l2²`
/// - `2·D·y = (q1+q2)(q0² − q1q2) − (q1+q2)·l0² + q2·l1² + q1·l2²`
/// - `z = sqrt(l0² − x² − (y − q0)²) − l_p` (upper root: effector above the base).
///
/// Evaluated as `z = sqrt((2D)²·l0² − X²/3 − (Y − 2D·q0)²) / |2D| − l_p`, with `X = 2√3·D·x`
/// and `Y = 2D·y` the numerators above: the square root does not wait for the division, which
/// halves the latency of the critical path (the same value to rounding).
#[inline]
pub fn forward_virtual(params: &Params, q: &[f64; 3]) -> Result<Vector3<f64>, KinematicsError> {
    let [q0, q1, q2] = *q;
    let [l0, l1, l2] = params.rod;
    let (l0s, l1s, l2s) = (l0 * l0, l1 * l1, l2 * l2);
    let (s, t, p) = (q1 + q2, q2 - q1, q1 * q2);
    let q0s = q0 * s;
    let d = q0s + p;
    // Relative to the size of the terms of D; below this the closed form loses all digits.
    // Written so that a NaN (non-finite input) also takes the error path.
    let well_posed = d.abs() > 1e-12 * (q0s.abs() + p.abs());
    if !well_posed {
        return Err(if q.iter().all(|v| v.is_finite()) {
            KinematicsError::IllPosed { d }
        } else {
            KinematicsError::NonFinite
        });
    }
    let two_d = d + d;
    let inv_2d = 1.0 / two_d;
    // X = t·(q0² − l0² + 2q0·s + p) + 2q0·(l1² − l2²) + q2·l1² − q1·l2²,
    // Y = s·(q0² − l0² − p) + q2·l1² + q1·l2², with s = q1 + q2, t = q2 − q1, p = q1·q2.
    let a = q0 * q0 - l0s;
    let (b, c) = (q2 * l1s, q1 * l2s);
    let xn = t * (a + (q0s + q0s) + p) + (q0 + q0) * (l1s - l2s) + (b - c);
    let yn = s * (a - p) + (b + c);
    let yq = yn - two_d * q0;
    let scaled = two_d * two_d * l0s - xn * xn * (1.0 / 3.0) - yq * yq;
    let assembles = scaled >= 0.0;
    if !assembles {
        let radicand = scaled * inv_2d * inv_2d;
        return Err(if radicand.is_finite() && params.is_valid() {
            KinematicsError::NoAssembly { q0, q1, q2, radicand }
        } else {
            KinematicsError::NonFinite
        });
    }
    // The constant is 1/√3.
    let x = xn * (inv_2d * 0.577_350_269_189_625_8);
    let y = yn * inv_2d;
    Ok(Vector3::new(x, y, scaled.sqrt() * inv_2d.abs() - params.probe))
}

/// Forward kinematics from encoder-derived carriage positions `q^m` (m): adds `Δq` first.
#[inline]
pub fn forward(params: &Params, qm: &[f64; 3]) -> Result<Vector3<f64>, KinematicsError> {
    forward_virtual(
        params,
        &[qm[0] + params.dq[0], qm[1] + params.dq[1], qm[2] + params.dq[2]],
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn centre_pose_matches_hand_computation() {
        // On the axis, every carriage is at sqrt(l² − (z+lp)²).
        let p = Params::nominal();
        let tip = Vector3::new(0.0, 0.0, 0.150);
        let q = inverse(&p, &tip).unwrap();
        let expect = (0.290f64.powi(2) - 0.170f64.powi(2)).sqrt();
        for qi in q {
            assert_relative_eq!(qi, expect, epsilon = 1e-15);
        }
        let back = forward(&p, &q).unwrap();
        assert!((back - tip).norm() < 1e-15);
    }

    #[test]
    fn forward_satisfies_eq3_with_unequal_rods() {
        // Independent check: the FK answer must satisfy ‖P − Q_i‖ = l_i for each rod (eq. 2).
        let p = Params {
            rod: [0.291, 0.290, 0.289],
            dq: [0.0; 3],
            probe: 0.02,
        };
        let q = [0.25, 0.21, 0.27];
        let tip = forward_virtual(&p, &q).unwrap();
        let top = tip + Vector3::new(0.0, 0.0, p.probe);
        for (i, &q) in q.iter().enumerate() {
            let qi = super::super::params::carriage_point(i, q);
            assert_relative_eq!((top - qi).norm(), p.rod[i], epsilon = 1e-14);
        }
    }

    #[test]
    fn unreachable_is_an_error_not_nan() {
        let p = Params::nominal();
        let e = inverse(&p, &Vector3::new(0.0, 0.0, 0.5)).unwrap_err();
        assert!(matches!(e, KinematicsError::Unreachable { axis: 0, .. }));
        let e = forward(&p, &[0.0, 0.0, 0.0]).unwrap_err();
        assert!(matches!(e, KinematicsError::IllPosed { .. }));
        let e = forward(&p, &[0.9, 0.9, 0.9]).unwrap_err();
        assert!(matches!(e, KinematicsError::NoAssembly { .. }));
        assert_eq!(
            forward(&p, &[f64::NAN, 0.2, 0.2]).unwrap_err(),
            KinematicsError::NonFinite
        );
    }
}
