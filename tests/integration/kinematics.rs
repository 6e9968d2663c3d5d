//! Round trips and invariants of the virtual link model.

use nalgebra::Vector3;
use pcmm::kinematics::{
    Params, SingularityLimits, forward, inverse, inverse_virtual, joint_jacobian, singularity_measures,
};
use proptest::prelude::*;

fn params() -> impl Strategy<Value = Params> {
    (
        prop::array::uniform3(285.0..295.0f64),
        prop::array::uniform3(-2.0..2.0f64),
        15.0..25.0f64,
    )
        .prop_map(|(l, dq, lp)| Params {
            rod: l.map(|v| v * 1e-3),
            dq: dq.map(|v| v * 1e-3),
            probe: lp * 1e-3,
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    /// FK(IK(p)) = p over the verification volume (cylinder r ≤ 100 mm, z 120…240 mm), for
    /// perturbed machines: ≤ 1e-9 mm.
    #[test]
    fn fk_of_ik_is_identity(p in params(), r in 0.0..100.0f64, phi in 0.0..std::f64::consts::TAU, z in 120.0..240.0f64) {
        let tip = Vector3::new(r * phi.cos(), r * phi.sin(), z) * 1e-3;
        let q = inverse(&p, &tip).unwrap();
        let back = forward(&p, &q).unwrap();
        prop_assert!((back - tip).norm() * 1e3 <= 1e-9, "error {} mm", (back - tip).norm() * 1e3);
    }

    /// IK(FK(q)) = q, with the carriage readings sampled directly (not taken from IK) over
    /// 200 … 280 mm, where the machine assembles with every carriage beyond the effector.
    #[test]
    fn ik_of_fk_is_identity(p in params(), q in prop::array::uniform3(200.0..280.0f64)) {
        let q = q.map(|v| v * 1e-3);
        let tip = forward(&p, &q);
        prop_assert!(tip.is_ok(), "{q:?} does not assemble: {tip:?}");
        let again = inverse(&p, &tip.unwrap()).unwrap();
        for i in 0..3 {
            prop_assert!((again[i] - q[i]).abs() * 1e3 <= 1e-9, "axis {i}: {} vs {} mm", again[i] * 1e3, q[i] * 1e3);
        }
    }

    /// Over a box far larger than the workspace (the effector below the carriages' plane
    /// included), IK either refuses the tip or answers carriage positions whose FK is that
    /// tip (away from singular poses, where FK loses digits): never the mirror pose.
    #[test]
    fn ik_answers_are_right_or_errors(p in params(), x in -400.0..400.0f64, y in -400.0..400.0f64, z in -400.0..400.0f64) {
        let tip = Vector3::new(x, y, z) * 1e-3;
        if let Ok(q) = inverse(&p, &tip) {
            prop_assert!(tip.z + p.probe > 0.0);
            let m = singularity_measures(&p, &q);
            if m.is_ok_and(|m| m.check(&SingularityLimits::default()).is_ok()) {
                let back = forward(&p, &q).unwrap();
                prop_assert!((back - tip).norm() * 1e3 <= 1e-9, "tip {tip:?} came back as {back:?}");
            }
        }
    }

    /// The tip moves with the joint Jacobian to first order: a 1 µm carriage step moves the
    /// tip by J·Δq within second-order terms (< 1e-4 of the move).
    #[test]
    fn joint_jacobian_predicts_small_moves(p in params(), r in 0.0..100.0f64, phi in 0.0..std::f64::consts::TAU, z in 120.0..240.0f64, axis in 0usize..3) {
        let tip = Vector3::new(r * phi.cos(), r * phi.sin(), z) * 1e-3;
        let q = inverse(&p, &tip).unwrap();
        let j = joint_jacobian(&p, &q).unwrap();
        let mut q2 = q;
        q2[axis] += 1e-6;
        let moved = forward(&p, &q2).unwrap() - tip;
        prop_assert!((moved - j.column(axis) * 1e-6).norm() < 1e-10);
    }
}

/// The carriage offset error Δq shifts what the encoders read, not where the carriage is.
#[test]
fn carriage_offset_enters_as_encoder_shift() {
    let mut p = Params::nominal();
    let tip = Vector3::new(0.03, -0.02, 0.17);
    let q0 = inverse(&p, &tip).unwrap();
    p.dq = [-0.001, 0.0008, 0.0003];
    let q1 = inverse(&p, &tip).unwrap();
    let v = inverse_virtual(&p, &tip).unwrap();
    for i in 0..3 {
        assert!((q0[i] - p.dq[i] - q1[i]).abs() < 1e-15);
        assert!((v[i] - q0[i]).abs() < 1e-15);
    }
}

/// The paper's eq. (4) as printed (signs of the rod-length terms) does not invert the IK;
/// the corrected form does. Guards against "fixing" the formula back to the print.
#[test]
fn printed_eq4_is_wrong_and_corrected_form_is_right() {
    let p = Params {
        rod: [0.291, 0.290, 0.289],
        dq: [0.0; 3],
        probe: 0.02,
    };
    let tip = Vector3::new(0.04, -0.03, 0.16);
    let [q0, q1, q2] = inverse(&p, &tip).unwrap();
    let [l0, l1, l2] = p.rod.map(|l| l * l);
    let d = q0 * q1 + q1 * q2 + q2 * q0;
    let x_printed = ((q2 - q1) * (q0 * q0 + 2.0 * q0 * q2 + 2.0 * q0 * q1 + q1 * q2) + (q2 - q1) * l0
        - (2.0 * q0 + q2) * l1
        + (2.0 * q0 + q1) * l2)
        / (2.0 * 3f64.sqrt() * d);
    assert!(
        (x_printed - tip.x).abs() > 1e-3,
        "printed eq. 4 unexpectedly right"
    );
    assert!((forward(&p, &[q0, q1, q2]).unwrap() - tip).norm() < 1e-15);
}
