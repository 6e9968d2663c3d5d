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
    assert!(msg.contains("integer") || msg.contains("u64"), "{msg}");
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
