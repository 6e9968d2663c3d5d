//! Scenario files: every shipped one is valid; malformed ones give errors naming key and line.

use pcmm::scenario::{ScenarioError, parse_scenario};

use crate::harness::{shipped, shipped_scenarios};

fn base() -> String {
    std::fs::read_to_string(shipped("paper_table2.toml")).unwrap()
}

fn line_of(text: &str, needle: &str) -> usize {
    text.lines()
        .position(|l| l.contains(needle))
        .expect("needle in text")
        + 1
}

fn expect_err(text: &str) -> (usize, String) {
    match parse_scenario(text, "bad.toml") {
        Ok(_) => panic!("accepted a malformed scenario"),
        Err(e) => {
            let msg = e.to_string();
            assert!(msg.starts_with("bad.toml:"), "{msg}");
            let line = match e {
                ScenarioError::Syntax { line, .. } | ScenarioError::Invalid { line, .. } => line,
                other => panic!("unexpected {other:?}"),
            };
            (line, msg)
        }
    }
}

#[test]
fn shipped_scenarios_are_valid_and_paper_values_are_set() {
    let all = shipped_scenarios();
    assert!(all.len() >= 3);
    let t2 = &all.iter().find(|(_, s)| s.name == "paper_table2").unwrap().1;
    assert_eq!(t2.truth.rod, [0.291, 0.290, 0.289]);
    assert_eq!(
        t2.cases.iter().map(|c| c.unknowns.len()).collect::<Vec<_>>(),
        vec![3, 6]
    );
    let t3 = &all.iter().find(|(_, s)| s.name == "paper_table3").unwrap().1;
    assert_eq!(t3.truth.dq, [-0.001, 0.0008, 0.0003]);
    assert_eq!(
        t3.cases.iter().map(|c| c.unknowns.len()).collect::<Vec<_>>(),
        vec![9, 12, 15, 18]
    );
    for c in &t3.cases {
        assert_eq!(t3.point_counts(c).iter().sum::<usize>(), 36);
    }
}

#[test]
fn wrong_type_names_key_and_line() {
    let t = base().replace("seed = 2", "seed = \"two\"");
    let (line, msg) = expect_err(&t);
    assert_eq!(line, line_of(&t, "seed = \"two\""));
    assert!(msg.contains("key `seed`") && msg.contains("u64"), "{msg}");
}

#[test]
fn unknown_key_is_rejected() {
    let t = base().replace(
        "ball_diameter_mm = 2.0",
        "ball_diameter_mm = 2.0\nball_colour = \"red\"",
    );
    let (line, msg) = expect_err(&t);
    assert_eq!(line, line_of(&t, "ball_colour"));
    assert!(msg.contains("ball_colour"), "{msg}");
}

#[test]
fn missing_field_is_named() {
    let t = base().replace("diameter_mm = 25.4\n", "");
    let (line, msg) = expect_err(&t);
    assert!(msg.contains("diameter_mm"), "{msg}");
    assert_eq!(line, line_of(&t, "[[artifact]]"));
}

#[test]
fn negative_radius_is_rejected() {
    let t = base().replace("diameter_mm = 25.4", "diameter_mm = -25.4");
    let (line, msg) = expect_err(&t);
    assert_eq!(line, line_of(&t, "diameter_mm = -25.4"));
    assert!(
        msg.contains("artifact[0].diameter_mm") && msg.contains("positive"),
        "{msg}"
    );
}

#[test]
fn unreachable_sphere_is_rejected() {
    let t = base().replace("center_mm = [0.0, 0.0, 114.0]", "center_mm = [0.0, 0.0, 400.0]");
    let (line, msg) = expect_err(&t);
    assert_eq!(line, line_of(&t, "center_mm = [0.0, 0.0, 400.0]"));
    assert!(
        msg.contains("artifact[0].center_mm") && msg.contains("reach"),
        "{msg}"
    );
}

#[test]
fn bad_unknown_name_is_rejected() {
    let t = base().replace(
        "unknowns = [\"l0\", \"l1\", \"l2\"]",
        "unknowns = [\"l0\", \"l9\", \"l2\"]",
    );
    let (line, msg) = expect_err(&t);
    assert_eq!(line, line_of(&t, "\"l9\""));
    assert!(msg.contains("case[0].unknowns[1]") && msg.contains("l9"), "{msg}");
    let t = base().replace(
        "unknowns = [\"l0\", \"l1\", \"l2\"]",
        "unknowns = [\"l0\", \"sphere2.x\"]",
    );
    let (_, msg) = expect_err(&t);
    assert!(msg.contains("sphere 2"), "{msg}");
}

#[test]
fn cap_without_angle_and_bad_volume_are_rejected() {
    let t = base().replace("max_polar_deg = 80.0\n", "");
    let (_, msg) = expect_err(&t);
    assert!(msg.contains("plan.max_polar_deg"), "{msg}");
    let t = base().replace("z_max_mm = 240.0", "z_max_mm = 100.0");
    let (line, msg) = expect_err(&t);
    assert_eq!(line, line_of(&t, "z_max_mm = 100.0"));
    assert!(msg.contains("verification.z_max_mm"), "{msg}");
}

#[test]
fn invalid_toml_gives_a_line() {
    let t = base().replace("[probe]", "[probe");
    let (line, _) = expect_err(&t);
    assert_eq!(line, line_of(&t, "[probe"));
}

fn expect_key_err(text: &str, key: &str) -> String {
    let (line, msg) = expect_err(text);
    assert!(line > 0, "no line: {msg}");
    assert!(
        msg.contains(&format!("key `{key}`")),
        "expected key `{key}` named: {msg}"
    );
    msg
}

/// Regression (issue 10): sizes of 2⁶³ panicked (capacity overflow), 10⁹ repeats ran out of
/// memory. Every size has a documented limit, checked on loading (so by `pcmm check`).
#[test]
fn sizes_beyond_the_documented_limits_are_rejected() {
    let huge = "9223372036854775808";
    for (from, to, key) in [
        ("points = 1000", format!("points = {huge}"), "verification.points"),
        (
            "points_total = 36",
            format!("points_total = {huge}"),
            "plan.points_total",
        ),
        ("repeats = 30", format!("repeats = {huge}"), "repeats"),
        ("repeats = 30", "repeats = 1000000000".to_string(), "repeats"),
        (
            "points_total = 36",
            "points_total = 1000000000".to_string(),
            "plan.points_total",
        ),
    ] {
        let t = base().replace(from, &to);
        assert_ne!(t, base());
        let msg = expect_key_err(&t, key);
        assert!(msg.contains("expected"), "{msg}");
    }
    // Each limit alone is not enough: 10 000 repeats × 2 cases × 10 000 touches is too much work.
    let t = base()
        .replace(
            "repeats = 30",
            &format!("repeats = {}", pcmm::scenario::limits::MAX_REPEATS),
        )
        .replace("points_total = 36", "points_total = 10000");
    let msg = expect_key_err(&t, "repeats");
    assert!(msg.contains("touches to simulate"), "{msg}");
    let t = base().replace("repeats = 30", "repeats = 10001");
    let msg = expect_key_err(&t, "repeats");
    assert!(msg.contains("expected 1 … 10000 repeats"), "{msg}");
    let t = base()
        .replace("repeats = 30", "repeats = 1000")
        .replace("points = 1000", "points = 1000000");
    let msg = expect_key_err(&t, "verification.points");
    assert!(msg.contains("verification evaluations"), "{msg}");
    // At the limits themselves a scenario is accepted.
    let t = base().replace(
        "repeats = 30",
        &format!("repeats = {}", pcmm::scenario::limits::MAX_REPEATS),
    );
    parse_scenario(&t, "ok.toml").unwrap();
}

/// Regression (issue 10): a nominal centre at −1e308 mm made `run` loop for ever in the SVD.
/// The file is refused (lengths are bounded), and the solver itself stops on such a start.
#[test]
fn absurd_nominal_centre_is_rejected() {
    let t = base().replace(
        "center_mm = [0.0, 0.0, 114.0]",
        "center_mm = [0.0, 0.0, 114.0]\nnominal_center_mm = [0.0, 0.0, -1e308]",
    );
    let msg = expect_key_err(&t, "artifact[0].nominal_center_mm[2]");
    assert!(msg.contains("-1e308"), "{msg}");
}

/// Regression (issue 10): a sphere below the carriages' plane passed `check` (its pole had the
/// mirror pose's carriage positions) and `run` printed "converged yes" over hidden failures.
#[test]
fn sphere_below_the_base_is_unreachable() {
    let t = base().replace("center_mm = [0.0, 0.0, 114.0]", "center_mm = [0, 0, -300]");
    let msg = expect_key_err(&t, "artifact[0].center_mm");
    assert!(msg.contains("pole") && msg.contains("z + l_p > 0"), "{msg}");
}

/// Regression (issue 10): no verification points, or a volume out of the machine's reach,
/// gave figures over zero items.
#[test]
fn verification_needs_points_in_reach() {
    let t = base().replace("points = 1000", "points = 0");
    expect_key_err(&t, "verification.points");
    let t = base().replace("radius_mm = 100.0", "radius_mm = 1e6");
    expect_key_err(&t, "verification.radius_mm");
    // Within the length limit, but entirely above the machine.
    let t = base()
        .replace("z_min_mm = 120.0", "z_min_mm = 5000.0")
        .replace("z_max_mm = 240.0", "z_max_mm = 6000.0");
    let msg = expect_key_err(&t, "verification.radius_mm");
    assert!(msg.contains("reach"), "{msg}");
}

/// Regression (issue 10): `name = "../../escape"` wrote results outside `out/`.
#[test]
fn scenario_name_is_an_identifier() {
    for bad in ["../../escape", "/tmp/abs", "a/b", "a\\\\b", "..", ".hidden", ""] {
        let t = base().replace("name = \"paper_table2\"", &format!("name = \"{bad}\""));
        let msg = expect_key_err(&t, "name");
        assert!(msg.contains("identifier"), "{bad}: {msg}");
    }
    let t = base().replace("name = \"paper_table2\"", "name = \"table-2_v1.0\"");
    assert_eq!(parse_scenario(&t, "ok.toml").unwrap().name, "table-2_v1.0");
}

/// Regression (issue 10): serde type errors named the line but not the key.
#[test]
fn type_errors_name_the_key() {
    for (from, to, key) in [
        (
            "unknowns = [\"l0\", \"l1\", \"l2\"]",
            "unknowns = [\"l0\", 5, \"l2\"]",
            "case[0].unknowns[1]",
        ),
        ("points_total = 36", "points_total = -3", "plan.points_total"),
        (
            "ball_diameter_mm = 2.0",
            "ball_diameter_mm = 2.0\nball_colour = \"red\"",
            "probe.ball_colour",
        ),
        ("diameter_mm = 25.4\n", "", "artifact[0]"),
    ] {
        let t = base().replace(from, to);
        assert_ne!(t, base());
        expect_key_err(&t, key);
    }
}

/// Regression (issue 10): a file that is not UTF-8 is named as such, with the line.
#[test]
fn non_utf8_file_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("latin1.toml");
    let mut bytes = base().into_bytes();
    let at = bytes.windows(4).position(|w| w == b"seed").unwrap();
    bytes.insert(at, 0xE9); // 'é' in Latin-1
    std::fs::write(&p, bytes).unwrap();
    let e = pcmm::scenario::load_scenario(&p).unwrap_err();
    assert!(matches!(e, ScenarioError::NotUtf8 { line: 6, .. }), "{e:?}");
    let msg = e.to_string();
    assert!(msg.contains("latin1.toml:6") && msg.contains("UTF-8"), "{msg}");
}

/// Regression (issue 10): with `R` unknown on a case touching sphere 2 only, its set value and
/// start came from sphere 1. The shared R is its case's, and spheres of different sizes
/// cannot share one.
#[test]
fn shared_radius_belongs_to_the_case_spheres() {
    let t = base()
        .replace(
            "diameter_mm = 25.4",
            "diameter_mm = 25.4\n\n[[artifact]]\ncenter_mm = [90.0, 20.0, 150.0]\ndiameter_mm = 30.0",
        )
        .replace(
            "unknowns = [\"l0\", \"l1\", \"l2\"]",
            "spheres = [2]\nunknowns = [\"l0\", \"l1\", \"l2\", \"R\"]",
        );
    let s = parse_scenario(&t, "r.toml").unwrap();
    let case = &s.cases[0];
    assert_eq!(case.unknowns[3], pcmm::identify::Unknown::Radius(1));
    // Set value and start: sphere 2's 15 mm + the 1 mm ball, not sphere 1's 12.7 + 1 mm.
    assert!((s.true_model().get(case.unknowns[3]) - 0.016).abs() < 1e-15);
    let mut s0 = s.clone();
    s0.sigma_q = 0.0;
    let touches = pcmm::simulate::simulate_touches(
        &s0.truth,
        &s0.stroke,
        &s0.limits,
        &s0.plan_for(case),
        0.0,
        &mut pcmm::simulate::rng_for(1, 0),
    )
    .0;
    let id = pcmm::run::identify_case(&s0, case, touches, &mut ());
    assert!(id.converged(), "{:?}", id.termination);
    assert!((id.initial[3] - 0.016).abs() < 1e-15, "start {}", id.initial[3]);
    assert!((id.estimate[3] - 0.016).abs() < 1e-12, "R {}", id.estimate[3]);
    // One R over spheres of 25.4 and 30 mm: refused, naming both.
    let t = t.replace("spheres = [2]", "spheres = [1, 2]");
    let msg = expect_key_err(&t, "case[0].unknowns[3]");
    assert!(msg.contains("sphere 1") && msg.contains("sphere 2"), "{msg}");
}

/// A stylus without a ball (`ball_diameter_mm = 0`) passed `check` and then refused every
/// point of a physics run: refused where it is written.
#[test]
fn a_probe_without_a_ball_is_rejected() {
    let text = base().replace("ball_diameter_mm = 2.0", "ball_diameter_mm = 0.0");
    assert!(text.contains("ball_diameter_mm = 0.0"));
    let (line, msg) = expect_err(&text);
    assert_eq!(line, line_of(&text, "ball_diameter_mm = 0.0"), "{msg}");
    assert!(msg.contains("probe.ball_diameter_mm"), "{msg}");
}

/// Issue 19.1: a direction of huge or tiny components is still a direction. Its length
/// overflowed (1e155² = inf) and normalising gave a zero stem, on which parry's cylinder
/// panicked; tiny ones were refused as "non-zero direction expected".
#[test]
fn extreme_stem_directions_read_as_unit_vectors() {
    let h = 0.5f64.sqrt();
    for (dir, expect) in [
        ("[0, 0, -1e155]", [0.0, 0.0, -1.0]),
        ("[1e300, 1e300, 0]", [h, h, 0.0]),
        ("[0, 1e-200, -1e-200]", [0.0, h, -h]),
        ("[3e-320, 0, -4e-320]", [0.6, 0.0, -0.8]),
    ] {
        let text = base().replace(
            "diameter_mm = 25.4\n",
            &format!("diameter_mm = 25.4\nstem_direction = {dir}\n"),
        );
        let s = parse_scenario(&text, "d.toml").unwrap_or_else(|e| panic!("{dir}: {e}"));
        let d = s.artifacts[0].stand.stem_direction;
        for i in 0..3 {
            assert!((d[i] - expect[i]).abs() < 1e-15, "{dir}: {d:?}");
        }
        // The stands' shapes build (parry panicked on a zero-length stem).
        let stands: Vec<_> = s.artifacts.iter().map(|a| a.stand).collect();
        assert_eq!(pcmm::probe::obstacles(&stands).len(), 3, "{dir}");
    }
    for dir in ["[0, 0, 0]", "[0, -0.0, 0]"] {
        let text = base().replace(
            "diameter_mm = 25.4\n",
            &format!("diameter_mm = 25.4\nstem_direction = {dir}\n"),
        );
        let (line, msg) = expect_err(&text);
        assert_eq!(line, line_of(&text, "stem_direction"), "{msg}");
        assert!(msg.contains("non-zero direction"), "{msg}");
    }
}

/// Review finding: a fixed-size array read only as many elements as it holds and dropped the
/// rest (`mpe_e_um = [5, 150, -1]` ran as `[5, 150]`); one too short was refused in serde's
/// words. Either is refused naming the file, the key, its line and what was expected.
#[test]
fn arrays_of_the_wrong_length_are_refused() {
    let acceptance = std::fs::read_to_string(shipped("acceptance.toml")).unwrap();
    for (text, from, to, key, says) in [
        (
            &acceptance,
            "mpe_e_um = [5.0, 150.0]",
            "mpe_e_um = [5, 150, -1]",
            "acceptance.mpe_e_um",
            "expected 2 numbers [A_um, K], found 3",
        ),
        (
            &acceptance,
            "mpe_e_um = [5.0, 150.0]",
            "mpe_e_um = [5]",
            "acceptance.mpe_e_um",
            "expected 2 numbers [A_um, K], found 1",
        ),
        (
            &acceptance,
            "base_size_mm = [40.0, 40.0, 20.0]",
            "base_size_mm = [40.0, 40.0, 20.0, 1.0]",
            "artifact[",
            "expected 3 numbers",
        ),
        (
            &acceptance,
            "nominal_center_mm = [0.0, -120.0, 180.0]",
            "nominal_center_mm = [0.0, -120.0]",
            "artifact[",
            "expected 3 numbers [x, y, z], found 2",
        ),
        (
            &base(),
            "stroke_mm = [0.0, 360.0]",
            "stroke_mm = [0.0, 360.0, 720.0]",
            "machine.stroke_mm",
            "expected 2 numbers [min, max], found 3",
        ),
        (
            &base(),
            "rod_length_mm = [291.0, 290.0, 289.0]",
            "rod_length_mm = [291.0, 290.0, 289.0, 288.0]",
            "machine.true.rod_length_mm",
            "expected 3 numbers [l0, l1, l2], found 4",
        ),
        (
            &base(),
            "center_mm = [0.0, 0.0, 114.0]",
            "center_mm = [0.0, 0.0, 114.0, 1.0]",
            "artifact[0].center_mm",
            "expected 3 numbers [x, y, z], found 4",
        ),
        (
            &base(),
            "center_mm = [0.0, 0.0, 114.0]",
            "center_mm = []",
            "artifact[0].center_mm",
            "expected 3 numbers [x, y, z], found 0",
        ),
    ] {
        let t = text.replacen(from, to, 1);
        assert_ne!(&t, text, "{from}");
        let (line, msg) = expect_err(&t);
        assert_eq!(line, line_of(&t, to), "{msg}");
        assert!(msg.contains(&format!("key `{key}")), "{msg}");
        assert!(msg.contains(says), "{to}: {msg}");
    }
}
