//! Fidelity of the physics twin against the analytic model (issue 3, (a)-(d)).

use nalgebra::Vector3;
use pcmm::kinematics::forward;
use pcmm::simulate::VerificationVolume;
use pcmm::twin::{Twin, TwinConfig, backlash_check, clearance_check, fidelity_poses, zero_check};
use pcmm::urdf::{Mechanism, Override, load_urdf};

use crate::harness::root;

fn machine() -> Mechanism {
    load_urdf(&root().join("urdf/pcmm.urdf")).unwrap()
}

const AT: Vector3<f64> = Vector3::new(0.02, -0.01, 0.17);

/// (a) Every imperfection zero: at 50 poses spread over the verification volume, after
/// settling, the world's tip agrees with FK of the encoder readings to ≤ 50 nm.
#[test]
fn zero_imperfections_agree_with_the_analytic_model() {
    let poses = fidelity_poses(&VerificationVolume::default(), 50);
    assert_eq!(poses.len(), 50);
    let v = VerificationVolume::default();
    assert!(
        poses
            .iter()
            .all(|p| p.xy().norm() <= v.radius + 1e-12 && p.z >= v.z_min && p.z <= v.z_max)
    );
    let z = zero_check(&machine(), TwinConfig::default(), &poses, &mut ()).unwrap();
    assert_eq!(z.poses, 50);
    assert!(z.max_error <= 50e-9, "max {} nm", z.max_error * 1e9);
    assert!(z.errors.iter().all(|e| e.is_finite()));
}

/// (b) Backlash b on axis 0 with the machine's guide friction (above the gravity preload):
/// reversing shifts the carriage against the encoder by b (±5 %), and the tip by the analytic
/// effect of a q error of b (±5 %). Without guide friction the preload holds one flank.
#[test]
fn backlash_shows_when_friction_beats_the_preload() {
    let m = machine();
    let b = 10e-6;
    let r = backlash_check(&m, TwinConfig::default(), 0, b, None, AT).unwrap();
    assert!((0.95..=1.05).contains(&r.shift_ratio), "{r:?}");
    assert!(r.flank_changed);
    let tip_ratio = r.tip_shift / r.tip_shift_for_b;
    assert!(
        (0.95..=1.05).contains(&tip_ratio),
        "tip {} µm vs {} µm",
        r.tip_shift * 1e6,
        r.tip_shift_for_b * 1e6
    );
    // The analytic effect of the measured shift matches the measured tip shift closely.
    assert!((r.tip_shift - r.tip_shift_expected).abs() < 0.01 * r.tip_shift_for_b);
    let r0 = backlash_check(&m, TwinConfig::default(), 0, b, Some(0.0), AT).unwrap();
    assert!(r0.shift_ratio < 0.05 && !r0.flank_changed, "{r0:?}");
    assert!(r0.tip_shift < 0.05 * r0.tip_shift_for_b);
}

/// (c) Clearance c in the effector joints: the tip error is non-zero (far above the
/// clearance-free error) and within the geometric bound of c over the probe lever.
#[test]
fn clearance_moves_the_tip_within_its_bound() {
    let c = clearance_check(&machine(), TwinConfig::default(), 10e-6, AT).unwrap();
    assert!(c.tip_error > 100.0 * c.tip_error_without.max(1e-9), "{c:?}");
    assert!(c.tip_error > 1e-6 && c.tip_error <= c.bound, "{c:?}");
}

/// (d) The same run twice is bit-identical.
#[test]
fn the_same_run_twice_is_bit_identical() {
    let run = || {
        let mut m = machine();
        m.apply("axis_1_screw", Override::Backlash(5e-6)).unwrap();
        let mut t = Twin::new(m, TwinConfig::default()).unwrap();
        let a = t.move_to(&Vector3::new(0.03, 0.02, 0.2), &mut ()).unwrap();
        let b = t.move_to(&Vector3::new(-0.04, 0.0, 0.15), &mut ()).unwrap();
        (a, b, t.steps())
    };
    assert_eq!(run(), run());
}

/// Homing with a zero-offset error Δq: the carriage sits at q^m + Δq, as the paper's
/// virtual-link model says, and the encoder cannot see it.
#[test]
fn homing_error_is_the_papers_delta_q() {
    let mut m = machine();
    m.apply("axis_2_screw", Override::ZeroOffsetError(0.3e-3))
        .unwrap();
    let mut t = Twin::new(m, TwinConfig::default()).unwrap();
    let r = t.move_to(&Vector3::new(0.0, 0.05, 0.18), &mut ()).unwrap();
    assert!((r.q_true[2] - r.q[2] - 0.3e-3).abs() < 50e-9, "{:?}", r);
    assert!((r.q_true[0] - r.q[0]).abs() < 50e-9);
    let mut p = t.virtual_link().params;
    p.dq = [0.0, 0.0, 0.3e-3];
    let fk = forward(&p, &r.q).unwrap();
    assert!((Vector3::from(r.tip) - fk).norm() < 50e-9);
}

/// A target the machine cannot reach is an error, not a NaN or a panic.
#[test]
fn unreachable_targets_are_errors() {
    let mut t = Twin::new(machine(), TwinConfig::default()).unwrap();
    assert!(t.move_to(&Vector3::new(0.0, 0.0, 0.5), &mut ()).is_err());
    let r = t.reading();
    assert!(r.tip.iter().all(|v| v.is_finite()));
}

/// Scenario overrides: applied by name; an unknown name names the key and its line.
#[test]
fn scenario_overrides_name_key_and_line() {
    let base = std::fs::read_to_string(root().join("scenarios/paper_table2.toml")).unwrap();
    let text = format!(
        "{base}\n[twin]\nurdf = \"urdf/pcmm.urdf\"\n[twin.backlash_um]\naxis_0_screw = 12.0\naxis_9_screw = 1.0\n"
    );
    let s = pcmm::scenario::parse_scenario(&text, "s.toml").unwrap();
    let mut m = machine();
    let e = s.twin.apply(&mut m).unwrap_err().to_string();
    let line = text.lines().position(|l| l.starts_with("axis_9_screw")).unwrap() + 1;
    assert!(
        e.starts_with(&format!("s.toml:{line}:"))
            && e.contains("twin.backlash_um.axis_9_screw")
            && e.contains("no joint"),
        "{e}"
    );
    let text = format!(
        "{base}\n[twin.backlash_um]\naxis_0_screw = 12.0\n[twin.clearance_um]\nrod_1_a_effector = {{ radial = 4.0, axial = 2.0 }}\n"
    );
    let s = pcmm::scenario::parse_scenario(&text, "s.toml").unwrap();
    let mut m = machine();
    s.twin.apply(&mut m).unwrap();
    assert_eq!(
        m.joints
            .iter()
            .find(|j| j.name == "axis_0_screw")
            .unwrap()
            .drive
            .as_ref()
            .unwrap()
            .backlash,
        12e-6
    );
    let c = m
        .closures
        .iter()
        .find(|c| c.name == "rod_1_a_effector")
        .unwrap()
        .clearance
        .unwrap();
    assert_eq!((c.radial, c.axial), (4e-6, 2e-6));
    let bad = format!("{base}\n[twin.backlash_um]\naxis_0_screw = -1.0\n");
    let e = pcmm::scenario::parse_scenario(&bad, "s.toml")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("twin.backlash_um.axis_0_screw") && e.contains("non-negative"),
        "{e}"
    );
}
