use nalgebra::Vector3;

use super::params::AXES;
use super::{KinematicsError, Params};

/// Inverse kinematics (eq. 3 solved for `q_i`): the *virtual* carriage positions (m) that put
/// the probe-ball centre at `tip` (m).
///
/// With `a_i = P_xy·u_i` and `ρ_i² = |P_xy|² − a_i²`,
/// `q_i = a_i + sqrt(l_i² − (z + l_p)² − ρ_i²)`: the outer root, carriage beyond the effector.
///
/// The rod equations only see `(z + l_p)²`: a tip with the effector vertex at or below the
/// carriages' plane (`z + l_p ≤ 0`) has the same carriage positions as its mirror image above
/// it, which is where [`forward`] puts it. Such a tip is refused ([`KinematicsError::BelowBase`]),
/// as is any input or result that is not finite.
pub fn inverse_virtual(params: &Params, tip: &Vector3<f64>) -> Result<[f64; 3], KinematicsError> {
    let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
    if !(finite(tip.as_slice()) && finite(&params.rod) && finite(&params.dq) && params.probe.is_finite()) {
        return Err(KinematicsError::NonFinite);
    }
    // Finite: the inputs are (an overflow to ∞ is out of reach below).
    let w = tip.z + params.probe;
    if w <= 0.0 {
        return Err(KinematicsError::BelowBase {
            x: tip.x,
            y: tip.y,
            z: tip.z,
            height: w,
        });
    }
    let r2 = tip.x * tip.x + tip.y * tip.y;
    let mut q = [0.0; 3];
    for (i, qi) in q.iter_mut().enumerate() {
        let a = tip.x * AXES[i][0] + tip.y * AXES[i][1];
        let rho2 = r2 - a * a;
        let radicand = params.rod[i] * params.rod[i] - w * w - rho2;
        // Huge coordinates overflow to ∞ − ∞ = NaN: out of reach as well.
        if !(radicand >= 0.0 && radicand.is_finite()) {
            return Err(KinematicsError::Unreachable {
                axis: i,
                x: tip.x,
                y: tip.y,
                z: tip.z,
                radicand,
            });
        }
        *qi = a + radicand.sqrt();
        if !qi.is_finite() {
            return Err(KinematicsError::NonFinite);
        }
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
/// See [`forward_core`] for how it is evaluated.
#[inline(always)]
pub fn forward_virtual(params: &Params, q: &[f64; 3]) -> Result<Vector3<f64>, KinematicsError> {
    let (tip, ok) = forward_core(params, *q);
    if ok {
        Ok(tip)
    } else {
        Err(forward_error(params, *q))
    }
}

/// Forward kinematics from encoder-derived carriage positions `q^m` (m): adds `Δq` first.
/// Always inlined: it is the innermost call of the identification and the verification.
#[inline(always)]
pub fn forward(params: &Params, qm: &[f64; 3]) -> Result<Vector3<f64>, KinematicsError> {
    let (tip, ok) = forward_core(params, virtual_q(params, qm));
    if ok {
        Ok(tip)
    } else {
        // By reference to the reading, so that the hot path keeps the carriages in registers.
        Err(forward_error_encoder(params, qm))
    }
}

#[cold]
#[inline(never)]
fn forward_error_encoder(params: &Params, qm: &[f64; 3]) -> KinematicsError {
    forward_error(params, virtual_q(params, qm))
}

#[inline(always)]
fn virtual_q(params: &Params, qm: &[f64; 3]) -> [f64; 3] {
    [qm[0] + params.dq[0], qm[1] + params.dq[1], qm[2] + params.dq[2]]
}

/// The closed form without branches, for one pose and for the vectorised loop of
/// [`forward_many`] alike (so both give the same bits): the tip, and whether it is valid.
///
/// Subtracting the rod equations `|P − q_i·u_i|² = l_i²` pairwise gives a 2×2 linear system
/// for (x, y); by Cramer's rule, with `a_i = l_i² − q_i²`, `b_1 = a_1 − a_0`, `b_2 = a_2 − a_0`:
/// `X = b_1(2q0 + q2) − b_2(2q0 + q1) = 2√3·D·x` and `Y = q1·b_2 + q2·b_1 = 2D·y` (the numerators
/// of the corrected eq. 4). Then `z = sqrt((2D)²·l0² − X²/3 − (Y − 2D·q0)²) / |2D| − l_p`: the
/// square root does not wait for the division, which shortens the critical path.
#[inline(always)]
fn forward_core(params: &Params, q: [f64; 3]) -> (Vector3<f64>, bool) {
    let [q0, q1, q2] = q;
    let [l0, l1, l2] = params.rod;
    let (s, p) = (q1 + q2, q1 * q2);
    let q0s = q0 * s;
    let d = q0s + p;
    // Relative to the size of the terms of D; below this the closed form loses all digits.
    // Written so that a NaN (non-finite input) fails too.
    let well_posed = d.abs() > 1e-12 * (q0s.abs() + p.abs());
    let l0s = l0 * l0;
    let a0 = l0s - q0 * q0;
    let b1 = (l1 * l1 - q1 * q1) - a0;
    let b2 = (l2 * l2 - q2 * q2) - a0;
    let two_q0 = q0 + q0;
    let xn = b1 * (two_q0 + q2) - b2 * (two_q0 + q1);
    let yn = q1 * b2 + q2 * b1;
    let two_d = d + d;
    let inv_2d = 1.0 / two_d;
    let yq = yn - two_d * q0;
    let scaled = two_d * two_d * l0s - xn * xn * (1.0 / 3.0) - yq * yq;
    let assembles = scaled >= 0.0;
    // The constant is 1/√3. With `!assembles` the root is NaN, and the tip is not used.
    let x = xn * (inv_2d * 0.577_350_269_189_625_8);
    let y = yn * inv_2d;
    let z = scaled.sqrt() * inv_2d.abs() - params.probe;
    (Vector3::new(x, y, z), well_posed & assembles)
}

/// Why [`forward_core`] failed for virtual carriage positions `q` (the cold path).
#[cold]
#[inline(never)]
fn forward_error(params: &Params, q: [f64; 3]) -> KinematicsError {
    let [q0, q1, q2] = q;
    let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
    if !(finite(&q) && finite(&params.rod) && finite(&params.dq) && params.probe.is_finite()) {
        return KinematicsError::NonFinite;
    }
    let (s, p) = (q1 + q2, q1 * q2);
    let d = q0 * s + p;
    let well_posed = d.abs() > 1e-12 * ((q0 * s).abs() + p.abs());
    if !well_posed {
        return KinematicsError::IllPosed { d };
    }
    let [l0, l1, l2] = params.rod;
    let a0 = l0 * l0 - q0 * q0;
    let (b1, b2) = ((l1 * l1 - q1 * q1) - a0, (l2 * l2 - q2 * q2) - a0);
    let (x, y) = (
        (b1 * (2.0 * q0 + q2) - b2 * (2.0 * q0 + q1)) / (2.0 * 3f64.sqrt() * d),
        (q1 * b2 + q2 * b1) / (2.0 * d),
    );
    let radicand = l0 * l0 - x * x - (y - q0) * (y - q0);
    if radicand.is_finite() {
        KinematicsError::NoAssembly { q0, q1, q2, radicand }
    } else {
        KinematicsError::NonFinite
    }
}

/// Forward kinematics for many encoder readings `qm` (m) at once: the throughput form of
/// [`forward`] for the identification and the verification, vectorised (and on x86-64 with
/// AVX2, 4-wide). `tips[j]` gets the tip of `qm[j]`, bit for bit what [`forward`] returns.
/// Returns the poses without an answer, `(index, error)` in order; their tips are set to zero.
///
/// # Panics
/// If `tips` is shorter than `qm`.
pub fn forward_many(
    params: &Params,
    qm: &[[f64; 3]],
    tips: &mut [Vector3<f64>],
) -> Vec<(usize, KinematicsError)> {
    assert!(
        tips.len() >= qm.len(),
        "forward_many: {} tips for {} poses",
        tips.len(),
        qm.len()
    );
    // Blocks with a small stack buffer of validity flags, checked after each block.
    const BLOCK: usize = 64;
    let mut failures = Vec::new();
    let mut ok = [false; BLOCK];
    for (b, (qs, ts)) in qm.chunks(BLOCK).zip(tips.chunks_mut(BLOCK)).enumerate() {
        let flags = &mut ok[..qs.len()];
        forward_block(params, qs, ts, flags);
        for (i, _) in flags.iter().enumerate().filter(|(_, f)| !**f) {
            failures.push((b * BLOCK + i, forward_error(params, virtual_q(params, &qs[i]))));
            ts[i] = Vector3::zeros();
        }
    }
    failures
}

crate::numerics::simd::avx2_dispatch! {
    /// The tips of a block of poses and their validity (the AVX2 build when available).
    fn forward_block / forward_block_avx2 (
        params: &Params,
        qm: &[[f64; 3]],
        tips: &mut [Vector3<f64>],
        ok: &mut [bool],
    ) => forward_block_body
}

#[inline(always)]
fn forward_block_body(params: &Params, qm: &[[f64; 3]], tips: &mut [Vector3<f64>], ok: &mut [bool]) {
    for ((q, t), k) in qm.iter().zip(tips.iter_mut()).zip(ok.iter_mut()) {
        (*t, *k) = forward_core(params, virtual_q(params, q));
    }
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
        // Regression (issue 10): huge coordinates overflowed to a NaN carriage position.
        let e = inverse(&p, &Vector3::new(0.0, 1e197, 0.15)).unwrap_err();
        assert!(matches!(e, KinematicsError::Unreachable { .. }), "{e:?}");
        let e = forward(&p, &[0.0, 0.0, 0.0]).unwrap_err();
        assert!(matches!(e, KinematicsError::IllPosed { .. }));
        let e = forward(&p, &[0.9, 0.9, 0.9]).unwrap_err();
        assert!(matches!(e, KinematicsError::NoAssembly { .. }));
        assert_eq!(
            forward(&p, &[f64::NAN, 0.2, 0.2]).unwrap_err(),
            KinematicsError::NonFinite
        );
    }
    /// Regression (issue 10): a tip with the effector vertex below the carriages' plane gave
    /// the carriage positions of its mirror image (z = 150 mm for z = −190 mm).
    #[test]
    fn mirror_root_below_the_base_is_refused() {
        let p = Params::nominal();
        for z in [-0.190, -0.020, -0.5] {
            let e = inverse(&p, &Vector3::new(0.0, 0.0, z)).unwrap_err();
            assert!(
                matches!(e, KinematicsError::BelowBase { height, .. } if height <= 0.0),
                "z = {z}: {e:?}"
            );
        }
        // Just above the plane is a pose (far from the workspace, but a root of the model).
        assert!(inverse(&p, &Vector3::new(0.0, 0.0, -0.0199)).is_ok());
    }

    #[test]
    fn forward_many_is_forward_bit_for_bit() {
        // Poses over and beyond the workspace, with failures of every kind mixed in, in more
        // than one block of the batch.
        let p = Params {
            rod: [0.2902, 0.2901, 0.29005],
            dq: [-0.001, 0.0008, 0.0003],
            probe: 0.02,
        };
        let mut qm: Vec<[f64; 3]> = (0..150)
            .map(|i| {
                let t = i as f64;
                [
                    0.2 + 0.03 * (0.37 * t).sin(),
                    0.2 + 0.03 * (0.23 * t).cos(),
                    0.2 + 0.0002 * t,
                ]
            })
            .collect();
        qm[3] = [f64::NAN, 0.2, 0.2];
        qm[70] = [0.9, 0.9, 0.9];
        qm[71] = [0.001, -0.0008, -0.0003]; // virtual carriages at the origin
        qm[149] = [f64::INFINITY, 0.2, 0.2];
        let mut tips = vec![Vector3::new(1.0, 1.0, 1.0); qm.len()];
        let failures = forward_many(&p, &qm, &mut tips);
        let mut expected = Vec::new();
        for (j, q) in qm.iter().enumerate() {
            match forward(&p, q) {
                Ok(t) => {
                    let bits = |v: &Vector3<f64>| v.map(f64::to_bits);
                    assert_eq!(bits(&tips[j]), bits(&t), "pose {j}");
                }
                Err(e) => {
                    expected.push((j, e));
                    assert_eq!(tips[j], Vector3::zeros());
                }
            }
        }
        assert_eq!(failures, expected);
        assert_eq!(
            failures.iter().map(|f| f.0).collect::<Vec<_>>(),
            vec![3, 70, 71, 149]
        );
        assert!(matches!(failures[1].1, KinematicsError::NoAssembly { .. }));
        assert!(matches!(failures[2].1, KinematicsError::IllPosed { .. }));
        // The baseline (SSE2) build of the block gives the same bits as the AVX2 one used above
        // (which, without AVX2, is the baseline itself: then there is nothing to compare).
        if !crate::numerics::simd::avx2_available_or_report_skip(
            "forward_many_is_forward_bit_for_bit (AVX2 vs baseline)",
        ) {
            return;
        }
        for (qs, ts) in qm.chunks(64).zip(tips.chunks(64)) {
            let mut base = vec![Vector3::zeros(); qs.len()];
            let mut ok = vec![false; qs.len()];
            forward_block_body(&p, qs, &mut base, &mut ok);
            for ((b, t), k) in base.iter().zip(ts).zip(&ok) {
                if *k {
                    assert_eq!(b.map(f64::to_bits), t.map(f64::to_bits));
                }
            }
        }
    }
}
