//! The lab day on the twin: probe qualification and the ISO 10360-5 test, against answers
//! derived independently of the twin (the probe's own pre-travel law at the planned normals,
//! through a sphere fit).

use nalgebra::Vector3;
use pcmm::lab::{probing_test_plan, qualification_plan};
use pcmm::mechanism::standard::{self, StandardGeometry};
use pcmm::mechanism::{Mechanism, ProbeSpec};
use pcmm::metrology::sphere_fit::{SphereFitSettings, fit_sphere};
use pcmm::run::{RunResult, run_with};
use pcmm::scenario::{Scenario, parse_scenario};
use pcmm::source::PhysicsSource;
use pcmm::twin::TwinConfig;

use crate::harness::{pcmm, root, text};

/// The ideal machine (true = nominal) with a 10 mm reference sphere, a 10 mm test sphere and
/// one small case; `probe` is the `[probe]` section's extra lines.
pub fn lab_scenario(probe: &str) -> Scenario {
    let text = format!(
        r#"
name = "lab_test"
seed = 2
mode = "physics"
[machine.nominal]
rod_length_mm = [290.0, 290.0, 290.0]
probe_length_mm = 20.0
[machine.true]
rod_length_mm = [290.0, 290.0, 290.0]
probe_length_mm = 20.0
[probe]
ball_diameter_mm = 2.0
{probe}
[[artifact]]
center_mm = [0.0, 0.0, 80.0]
diameter_mm = 25.4
stem_length_mm = 50.0
base_size_mm = [40.0, 40.0, 20.0]
[[artifact]]
center_mm = [40.0, -20.0, 90.0]
diameter_mm = 10.0
stem_length_mm = 50.0
base_size_mm = [30.0, 30.0, 20.0]
[[artifact]]
center_mm = [-40.0, -20.0, 90.0]
diameter_mm = 10.0
stem_length_mm = 50.0
base_size_mm = [30.0, 30.0, 20.0]
[plan]
layout = "cap"
max_polar_deg = 60.0
points_per_sphere = 6
[[case]]
name = "sphere"
spheres = [1]
unknowns = ["sphere1.x", "sphere1.y", "sphere1.z"]
[qualification]
artifact = 2
[acceptance]
probing_sphere = 3
"#
    );
    parse_scenario(&text, "lab_test.toml").unwrap_or_else(|e| panic!("{e}"))
}

/// The shipped machine with encoders fine enough not to matter (62.5 pm per count).
pub fn machine() -> Mechanism {
    let mut m = standard::pcmm(&StandardGeometry::default()).unwrap();
    for j in &mut m.joints {
        if let Some(d) = j.drive.as_mut() {
            d.counts_per_rev = 80_000_000;
        }
    }
    m
}

fn physics(s: &Scenario) -> (RunResult, ProbeSpec) {
    let source =
        PhysicsSource::with_machine(s, &machine(), TwinConfig::default()).unwrap_or_else(|e| panic!("{e}"));
    let spec = source.probe().spec;
    (
        run_with(s, &source, &mut ()).unwrap_or_else(|e| panic!("{e}")),
        spec,
    )
}

/// What a free-radius fit makes of ball centres at `R + r − δ(n)` along each planned normal of
/// `plan` (δ the probe's mean pre-travel law): the fitted radius less R (m) and the range of
/// the radial residuals (m).
fn expected(s: &Scenario, plan: &[pcmm::plan::PlannedPoint], probe: &ProbeSpec) -> (f64, f64) {
    let a = &s.artifacts[plan[0].sphere];
    let points: Vec<Vector3<f64>> = plan
        .iter()
        .map(|p| a.center + p.normal * (a.radius + s.ball_radius - probe.pretravel(&p.normal)))
        .collect();
    let fit = fit_sphere(&points, &SphereFitSettings::default()).unwrap();
    (fit.radius - a.radius, fit.form_range())
}

/// The `[probe]` lines of a near-ideal probe: pre-travel 0.3-3.3 nm, the axial force 10× the
/// lateral so that the equator points are sensed, no lobing, scatter or latency.
pub const IDEAL_PROBE: &str = "trigger_force_lateral_n = 0.01\ntrigger_force_axial_n = 0.1\n\
    stiffness_lateral_n_per_mm = 30000.0\nstiffness_axial_n_per_mm = 30000.0\nlobing_um = 0.0\n\
    repeatability_sigma_um = 0.0\nlatency_us = 0.0";

/// A near-ideal probe (pre-travel 0.3-3.3 nm; the axial force 10× the lateral so that the
/// equator points are sensed) on the ideal twin: the qualified radius is the ball's and ISO 10360-5 reads
/// no form or size error (P_Form, P_Size < 0.1 µm).
#[test]
fn the_ideal_twin_with_an_ideal_probe_passes_iso_10360_5_to_a_tenth_of_a_micrometre() {
    let s = lab_scenario(IDEAL_PROBE);
    let (r, _) = physics(&s);
    let lab = r.lab.as_ref().expect("a lab day");
    let q = lab.qualification.as_ref().unwrap();
    assert_eq!(q.touches.len(), 25, "{:?}", q.misses);
    assert_eq!(lab.probing.as_ref().unwrap().touches.len(), 25);
    let nominal = &lab.models[0];
    let probe = nominal.probe.as_ref().unwrap().as_ref().unwrap();
    assert!(
        (probe.effective_radius_m - 1e-3).abs() < 0.1e-6,
        "{}",
        probe.effective_radius_m
    );
    let t = nominal.probing.as_ref().unwrap().as_ref().unwrap();
    assert!(
        t.form_m < 0.1e-6 && t.size_m < 0.1e-6,
        "P_Form {} P_Size {}",
        t.form_m,
        t.size_m
    );
}

/// The URDF's TP20 (without its repeatability scatter, so the figure is deterministic): the
/// qualified radius and P_Form are what the probe's pre-travel law gives at the planned
/// normals, within 0.1 µm; its lobing and seat law show as form error of ~1 µm.
#[test]
fn the_tp20s_qualified_radius_and_form_error_follow_its_pretravel_law() {
    let s = lab_scenario("repeatability_sigma_um = 0.0");
    let (r, spec) = physics(&s);
    let lab = r.lab.as_ref().expect("a lab day");
    let nominal = &lab.models[0];
    let probe = nominal.probe.as_ref().unwrap().as_ref().unwrap();
    let (r_eff, _) = expected(&s, &qualification_plan(&s).unwrap(), &spec);
    assert!(
        (probe.effective_radius_m - r_eff).abs() < 0.1e-6,
        "qualified {} mm, the law gives {} mm",
        probe.effective_radius_m * 1e3,
        r_eff * 1e3
    );
    // A few µm of mean pre-travel: the ball is not its nominal size.
    assert!(1e-3 - r_eff > 1e-6, "{r_eff}");
    let test = nominal.probing.as_ref().unwrap().as_ref().unwrap();
    let (_, form) = expected(&s, &probing_test_plan(&s).unwrap(), &spec);
    assert!(form > 0.5e-6, "the law's form error {form}");
    assert!(
        (test.form_m - form).abs() < 0.1e-6,
        "P_Form {} µm, the law gives {} µm",
        test.form_m * 1e6,
        form * 1e6
    );
}

/// The shipped lab day, analytic: it qualifies, calibrates, requalifies and prints the
/// before/after table; results.json carries the lab block.
#[test]
fn the_acceptance_scenario_runs_its_lab_day_from_the_cli() {
    let out = root().join("target/test-out/lab-acceptance");
    let _ = std::fs::remove_dir_all(&out);
    let o = pcmm(
        &[
            "run",
            "scenarios/acceptance.toml",
            "--mode",
            "analytic",
            "--out",
            out.to_str().unwrap(),
        ],
        &root(),
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    let stdout = text(&o.stdout);
    assert!(stdout.contains("Lab day"), "{stdout}");
    assert!(
        stdout.contains("nominal (before)") && stdout.contains("4 spheres (after)"),
        "{stdout}"
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("results.json")).unwrap()).unwrap();
    let lab = &json["lab"];
    assert_eq!(lab["qualification"]["touches"], 25);
    let models = lab["models"].as_array().unwrap();
    assert_eq!(models[0]["model"], "nominal");
    // Analytic touches are exact: after two requalification rounds the calibrated machine
    // reads the test sphere within a few nm (the rounds converge by ~10× each).
    let after = &models[1]["iso10360_5"];
    assert!(after["p_form_um"].as_f64().unwrap() < 0.05, "{after}");
    assert!(after["p_size_um"].as_f64().unwrap() < 0.05, "{after}");
    // ISO 10360-2 (analytic mode): the uncalibrated machine is hundreds of µm off over 172 mm,
    // the calibrated one within a tenth of a µm.
    let before = &models[0]["iso10360_2"];
    let after = &models[1]["iso10360_2"];
    assert_eq!(before["measurements"], 105);
    assert!(
        before["e0_um"].as_f64().unwrap() > 100.0 && before["conforms"] == false,
        "{before}"
    );
    assert!(
        after["e0_um"].as_f64().unwrap() < 0.1 && after["conforms"] == true,
        "{after}"
    );
    assert!(out.join("lab_touches.csv").exists());
}

/// Issue 18 review: a case named "nominal" was accepted beside a lab day, whose uncalibrated
/// model has that name: results.json then held two models "nominal", and `serve --case
/// nominal` took the uncalibrated stylus (7.4 µm off at the pole). Refused at its key and line.
#[test]
fn a_case_may_not_take_the_lab_days_name_for_the_uncalibrated_model() {
    let text = std::fs::read_to_string(root().join("scenarios/acceptance.toml")).unwrap();
    let line = text.lines().position(|l| l == "name = \"4 spheres\"").unwrap() + 1;
    let bad = text.replace("name = \"4 spheres\"", "name = \"nominal\"");
    let e = parse_scenario(&bad, "acceptance.toml").unwrap_err().to_string();
    assert!(
        e.starts_with(&format!("acceptance.toml:{line}: key `case[0].name`"))
            && e.contains("the lab day's name for the uncalibrated model"),
        "{e}"
    );
    // Without a lab day the name is free.
    let start = bad.find("[qualification]").unwrap();
    let end = bad.find("[plan]").unwrap();
    assert!(start < end, "the lab sections come before the plan");
    let no_lab = format!("{}{}", &bad[..start], &bad[end..]);
    parse_scenario(&no_lab, "acceptance.toml").unwrap_or_else(|e| panic!("{e}"));
}
