//! The calibration read back from a results file: models, qualified styli, their checks.

use super::*;

const RESULTS: &str = r#"{"scenario": "s", "cases": [
    {"name": "rods", "converged": true, "identified": {"l0": 290.01, "l1": 289.99, "l2": 290.0, "sphere1.x": 1.0}},
    {"name": "all", "converged": true, "identified": {"l0": 290.0, "dq1": 0.7, "lp": 20.002, "R": 13.7}},
    {"name": "bad", "converged": false, "identified": {"l0": 291.0}}
]}"#;

/// The qualified radius is the lab day's for the case named, through its model; none
/// without a lab day or for a case it did not qualify through.
#[test]
fn the_qualified_radius_is_the_lab_days_through_the_case() {
    let with_lab = r#"{"cases": [{"name": "rods", "converged": true, "identified": {}}],
        "lab": {"models": [
            {"model": "nominal", "probe": {"effective_radius_mm": 0.9986}},
            {"model": "rods", "probe": {"effective_radius_mm": 0.99981}},
            {"model": "other", "probe": null}]}}"#;
    let q = |text: &str, case: &str| qualified_radius(text, "r.json", case, 1e-3);
    assert_eq!(q(with_lab, "rods").unwrap(), Some(0.99981e-3));
    assert_eq!(q(with_lab, "other").unwrap(), None);
    assert_eq!(q(RESULTS, "rods").unwrap(), None);
    // Not a radius of this stylus (its ball 1 mm): named in mm, with the file and case.
    for bad in ["-1", "50", "1e308"] {
        let e = q(&with_lab.replace("0.99981", bad), "rods")
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("r.json: case \"rods\": lab.models[1].probe.effective_radius_mm = ")
                && e.contains("under 2 mm")
                && e.len() < 200,
            "{e}"
        );
    }
}

/// A results file whose lab day qualified a seat map through case "rods" (r0 0.9985 mm,
/// a 1.5 µm lobing), as the report module writes it.
fn with_map() -> (String, crate::metrology::pretravel_map::PretravelMap) {
    use crate::metrology::map_record::MapRecord;
    use crate::metrology::pretravel_map::{PretravelBasis, PretravelMap};
    let map = PretravelMap {
        basis: PretravelBasis::default(),
        radius_m: 0.9985e-3,
        centre_m: nalgebra::Vector3::new(0.04, -0.02, 0.09),
        coefficients_m: vec![-2e-6, 0.5e-6, 1.5e-6, -0.4e-6],
        covariance_m2: None,
        cofactor: nalgebra::DMatrix::zeros(0, 0),
        condition_number: 40.0,
        residuals_m: Vec::new(),
        dof: 17,
        polar_range_rad: [0.0, 1.0],
    };
    let probe = serde_json::json!({"effective_radius_mm": 0.99852, "u_effective_radius_um": 0.1,
        "map_radius_range_mm": [0.9979, 0.9991], "map": MapRecord::of(&map)});
    let text = serde_json::json!({"cases": [{"name": "rods", "converged": true, "identified": {}}],
        "lab": {"models": [{"model": "nominal", "probe": {"effective_radius_mm": 0.9986}},
                           {"model": "rods", "probe": probe}]}});
    (serde_json::to_string_pretty(&text).unwrap(), map)
}

/// The lab day's map through the case comes back whole: ER() along a normal is the map's.
#[test]
fn the_qualified_probe_has_the_lab_days_map() {
    let (text, map) = with_map();
    let q = qualified_probe(&text, "r.json", "rods", 1e-3).unwrap().unwrap();
    assert_eq!(q.effective_radius_m, 0.99852e-3);
    assert!((q.u_effective_radius_m - 0.1e-6).abs() < 1e-20);
    assert_eq!(q.nominal_radius_m, 1e-3);
    let rebuilt = q.map.as_ref().unwrap();
    assert_eq!(rebuilt.basis, map.basis);
    for n in [
        nalgebra::Vector3::z(),
        nalgebra::Vector3::new(0.3, -0.5, 0.8).normalize(),
    ] {
        assert!((q.radius_along(&n) - map.radius_along(&n)).abs() < 1e-18);
    }
    // Through the nominal model: no map, the radius alone.
    let nominal = qualified_probe(&text, "r.json", "nominal", 1e-3)
        .unwrap()
        .unwrap();
    assert!(nominal.map.is_none());
    assert_eq!(nominal.radius_along(&nalgebra::Vector3::z()), 0.9986e-3);
}

/// A map entry that is no map of this stylus is refused, naming the file, the case and
/// the key; never a panic.
#[test]
fn a_bad_map_names_the_file_the_case_and_the_key() {
    let (text, _) = with_map();
    let good: serde_json::Value = serde_json::from_str(&text).unwrap();
    let map = "/lab/models/1/probe/map";
    let cases: [(&str, serde_json::Value, &str); 8] = [
        (
            "/terms/2/coefficient_um",
            serde_json::Value::Null,
            "lab.models[1].probe.map.terms[2].coefficient_um: null is not a finite number",
        ),
        (
            "/terms/2/coefficient_um",
            "NaN".into(),
            "lab.models[1].probe.map.terms[2].coefficient_um: \"NaN\" is not a finite number",
        ),
        (
            "/terms/1/term",
            "cone".into(),
            "lab.models[1].probe.map.terms[1]: unknown variant `cone`",
        ),
        (
            "/terms/0/force_ratio",
            0.0.into(),
            "lab.models[1].probe.map.terms: seat 1/(0.000·sinφ + cosφ): the force ratio F_ax/F_lat must be a positive finite number",
        ),
        // An absurd coefficient: the radius leaves the stylus's range somewhere.
        (
            "/terms/2/coefficient_um",
            1e300.into(),
            "lab.models[1].probe.map.terms: the map's radius ranges -8.41",
        ),
        (
            "/terms/3/coefficient_um",
            1500.0.into(),
            "lab.models[1].probe.map.terms: the map's radius ranges -0.26",
        ),
        (
            "/r0_mm",
            2.5.into(),
            "lab.models[1].probe.map.r0_mm = 2.5: expected a radius of this machine's stylus, > 0 and under 2 mm",
        ),
        (
            "/frame",
            "stylus".into(),
            "lab.models[1].probe.map.frame: \"stylus\": expected \"machine\"",
        ),
    ];
    for (key, value, want) in cases {
        let mut v = good.clone();
        *v.pointer_mut(&format!("{map}{key}")).unwrap() = value;
        let e = qualified_probe(&v.to_string(), "r.json", "rods", 1e-3)
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with(&format!("r.json: case \"rods\": {want}"))
                && e.len() < 300
                && (!e.contains("ranges") || e.ends_with("> 0 and under 2 mm (twice its ball's)")),
            "{key}: {e}"
        );
    }
    // A bad map of another model does not matter to this case.
    let mut v = good.clone();
    v.pointer_mut("/lab/models/0/probe").unwrap()["map"] = serde_json::json!({"frame": 1});
    assert!(qualified_probe(&v.to_string(), "r.json", "rods", 1e-3).is_ok());
    let mut v = good;
    v.pointer_mut(map)
        .unwrap()
        .as_object_mut()
        .unwrap()
        .remove("terms");
    let e = qualified_probe(&v.to_string(), "r.json", "rods", 1e-3)
        .unwrap_err()
        .to_string();
    assert_eq!(e, "r.json: case \"rods\": lab.models[1].probe.map.terms: missing");
}

#[test]
fn identified_parameters_replace_the_nominal_ones() {
    let n = Params::nominal();
    let (p, name) = calibrated_model(RESULTS, "r.json", None, n).unwrap();
    assert_eq!(name, "rods");
    assert_eq!(p.rod, [0.29001, 0.28999, 0.29]);
    assert_eq!(p.probe, n.probe);
    let (p, _) = calibrated_model(RESULTS, "r.json", Some("all"), n).unwrap();
    assert!((p.dq[1] - 0.7e-3).abs() < 1e-15 && (p.probe - 0.020002).abs() < 1e-15);
    let e = calibrated_model(RESULTS, "r.json", Some("x"), n)
        .unwrap_err()
        .to_string();
    assert_eq!(e, r#"r.json: no case "x"; the cases are "rods", "all", "bad""#);
    let e = calibrated_model(RESULTS, "r.json", Some("bad"), n)
        .unwrap_err()
        .to_string();
    assert!(e.contains("did not converge"), "{e}");
    assert!(
        calibrated_model("{}", "r.json", None, n)
            .unwrap_err()
            .to_string()
            .starts_with("r.json: not a results.json")
    );
    let null = r#"{"cases": [{"name": "c", "converged": true, "identified": {"l0": null}}]}"#;
    assert!(
        calibrated_model(null, "r.json", None, n)
            .unwrap_err()
            .to_string()
            .contains("`l0` = null")
    );
}
