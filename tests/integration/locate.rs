//! Locating each sphere before measuring it (`[cycle] locate`): the location finds a sphere
//! that stands away from where the scenario believes it, the plan then touches every point
//! with the default 0.5 mm pre-hit, a sphere too far to find is reported, and the runs stay
//! bit-identical over thread counts.

use nalgebra::{Matrix3, Vector3};
use pcmm::cycle::{CycleMissReason, LOCATE_MIN_TOUCHES, LOCATE_POINTS, location_points};
use pcmm::scenario::parse_scenario;
use pcmm::source::{MissReason, PhysicsSource};
use pcmm::twin::TwinConfig;

use crate::harness::{pcmm, root, text};
use crate::probe::{IMPERFECT, digest, physics, scenario, table1, urdf};

/// Table 1's plan with `points` points, the true rods at the nominal ones (the controller's
/// frame is then the machine's, so a located centre compares with the true one) and the
/// sphere `dx_mm` along x from where the scenario believes it (at x = −4.7 mm); `extra` after.
fn displaced(points: usize, dx_mm: f64, extra: &str) -> String {
    table1(points, extra)
        .replace(
            "rod_length_mm = [290.035, 289.970, 290.020]",
            "rod_length_mm = [290.0, 290.0, 290.0]",
        )
        .replace(
            "center_mm = [-4.7, -27.0, 114.0]\n",
            &format!(
                "center_mm = [{}, -27.0, 114.0]\nnominal_center_mm = [-4.7, -27.0, 114.0]\n",
                -4.7 + dx_mm
            ),
        )
}

const LOCATE: &str = "\n[cycle]\nlocate = true\n";

/// A sphere 1.5 mm from where it is believed: the five touches find it where the probe's
/// pre-travel puts the fit. The latched ball centre lies the pre-travel δ_i (and the latency's
/// 0.1 µm at 5 mm/s) inside the contact sphere along each normal n_i, so the fixed-radius fit
/// moves the centre by −(Σ n_i n_iᵀ)⁻¹ Σ n_i δ_i, computed here from the probe (TP20-class:
/// (−0.50, 0, −2.09) µm, the lobing's three lobes against the four points across); what is
/// left is the trigger scatter's (σ 0.175 µm per touch: σ of the centre 0.18 µm across,
/// 0.10 µm along z) and the twin's. The encoders are made fine (62.5 pm a count) for this: the
/// shipped 0.625 µm counts, read by floor, add 0.6 µm along z. Measured: (0.18, −0.16, 0.12) µm
/// left; the bound, 0.4 µm per axis, is 2.2 to 3.3 times that. The plan then runs from the
/// located centre with the default 0.5 mm pre-hit and every one of its 36 points touches (from
/// the believed centre, without the location, some of them miss).
#[test]
fn location_finds_a_displaced_sphere_and_the_plan_touches_every_point() {
    let s = scenario(&displaced(36, 1.5, LOCATE));
    assert_eq!(s.cycle.prehit, 0.5e-3, "the plan's pre-hit is the default");
    let m = crate::probe::with_encoders(urdf(), 80_000_000);
    let spec = PhysicsSource::with_machine(&s, &m, TwinConfig::default())
        .unwrap()
        .probe()
        .spec;
    let (mut nn, mut nd) = (Matrix3::zeros(), Vector3::zeros());
    for p in location_points(0, &Vector3::zeros(), 1.0, 45f64.to_radians()) {
        let delta = spec.pretravel(&p.normal) + spec.latency * s.cycle.probing_speed;
        nn += p.normal * p.normal.transpose();
        nd += p.normal * delta;
    }
    let bias = -(nn.try_inverse().unwrap() * nd);
    let r = physics(&s, &m, TwinConfig::default());
    let truth = s.artifacts[0].center;
    for c in &r.cases {
        assert_eq!(c.locations.len(), 1);
        let l = &c.locations[0];
        assert_eq!(l.touches.len(), 5, "{:?}", l.misses);
        let located = l.located.unwrap_or_else(|| panic!("{:?}", l.failure));
        let shift = l.shift().unwrap() * 1e3;
        assert!(
            (shift - Vector3::new(1.5, 0.0, 0.0)).norm() < 0.01,
            "shift {shift:?} mm"
        );
        let e = (located - truth) * 1e6;
        let left = e - bias * 1e6;
        assert!(
            left.iter().all(|v| v.abs() < 0.4),
            "location error ({:.3}, {:.3}, {:.3}) µm, of which the pre-travel's ({:.3}, {:.3}, {:.3}) µm",
            e.x,
            e.y,
            e.z,
            bias.x * 1e6,
            bias.y * 1e6,
            bias.z * 1e6
        );
        assert!(c.misses.is_empty(), "{:?}", c.misses);
        assert_eq!(c.touches.len(), 36);
    }
    let unlocated = physics(&scenario(&displaced(36, 1.5, "")), &m, TwinConfig::default());
    assert!(!unlocated.cases[0].misses.is_empty());
}

/// A sphere 10 mm from where it is believed, beyond the location's 3 mm search: the location
/// fails and says so (in the run's result, results.json and the printed report), the sphere's
/// plan runs from the believed centre with the location's pre-hit and search (its points
/// missing, each with its reason), and the run ends normally.
#[test]
fn a_sphere_too_far_to_locate_is_reported() {
    let file_text = displaced(12, 10.0, LOCATE);
    let s = scenario(&file_text);
    let r = physics(&s, &urdf(), TwinConfig::default());
    let c = &r.cases[0];
    let l = &c.locations[0];
    assert!(l.located.is_none(), "{l:?}");
    let why = l.failure.as_deref().unwrap();
    assert!(why.contains("touches made, 4 needed"), "{why}");
    assert_eq!(l.touches.len() + l.misses.len(), 5);
    assert_eq!(c.touches.len() + c.misses.len(), 12);
    // The plan's approaches searched as far as the location's.
    let searched: Vec<f64> = c
        .misses
        .iter()
        .filter_map(|m| match m.reason {
            MissReason::Cycle(CycleMissReason::NoTrigger { search, .. }) => Some(search),
            _ => None,
        })
        .collect();
    assert!(
        !searched.is_empty() && searched.iter().all(|&x| x == 3e-3),
        "{:?}",
        c.misses
    );
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("far.toml");
    std::fs::write(&file, &file_text).unwrap();
    let out = tmp.path().join("out");
    let o = pcmm(
        &["run", file.to_str().unwrap(), "--out", out.to_str().unwrap()],
        &root(),
    );
    // The case's identification fails on too few touches: the run says so, exits 1 and
    // writes its files.
    assert_eq!(o.status.code(), Some(1), "{}", text(&o.stderr));
    let printed = text(&o.stdout);
    assert!(
        printed.contains("Location of sphere 1 before the plan") && printed.contains("NOT LOCATED"),
        "{printed}"
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("results.json")).unwrap()).unwrap();
    let loc = &json["cases"][0]["locations"][0];
    assert_eq!(loc["located"], false, "{loc}");
    assert!(loc["failure"].as_str().unwrap().contains("4 needed"), "{loc}");
    assert!(loc["located_centre_mm"].is_null());
}

/// With location, the runs are bit-identical over runs and thread counts, the locations
/// included (their scatter from their own stream).
#[test]
fn located_runs_are_bit_identical_over_runs_and_threads() {
    let s =
        scenario(&displaced(10, 1.5, &format!("{IMPERFECT}{LOCATE}")).replace("repeats = 1", "repeats = 3"));
    let m = urdf();
    let digest = |threads: usize| digest(&s, &m, threads);
    let a = digest(2);
    assert!(a.contains("located: Some"), "{a}");
    assert_eq!(a, digest(2));
    assert_eq!(a, digest(1));
}

/// The location's keys: refused without `locate = true`, out of range (a polar angle
/// outside (0°, 180°), a pre-hit beyond what the cycle's re-routed moves allow), or within
/// the move margin, each naming the file, line and key; the largest pre-hit allowed parses.
#[test]
fn location_keys_are_checked_naming_their_line() {
    let cases = [
        (
            "locate_prehit_mm = 2.0\n",
            "locate_prehit_mm",
            "only with `locate = true`",
        ),
        (
            "locate = true\nlocate_polar_deg = 0.0\n",
            "locate_polar_deg",
            "(0, 180) degrees",
        ),
        (
            "locate = true\nlocate_polar_deg = 180.0\n",
            "locate_polar_deg",
            "(0, 180) degrees",
        ),
        // The location's moves keep 100 − 0.2 mm from every stand; the moves the cycle
        // re-routes pass 10 mm over the highest sphere.
        (
            "locate = true\nlocate_prehit_mm = 100.0\n",
            "locate_prehit_mm",
            "expected a location pre-hit distance in (0.2, 10.2] mm, found 100",
        ),
        (
            "locate = true\nlocate_prehit_mm = 10.3\n",
            "locate_prehit_mm",
            "in (0.2, 10.2] mm",
        ),
        // An explicit safe height 4 mm over the sphere's top (126.7 mm) and the 1 mm ball.
        (
            "locate = true\nsafe_height_mm = 131.7\nlocate_prehit_mm = 6.0\n",
            "locate_prehit_mm",
            "in (0.2, 4.2] mm",
        ),
        (
            "locate = true\nlocate_search_mm = -1.0\n",
            "locate_search_mm",
            "positive number of mm",
        ),
        (
            "locate = true\nmargin_mm = 0.4\nprehit_mm = 0.5\nlocate_prehit_mm = 0.3\n",
            "locate_prehit_mm",
            "must exceed the move margin",
        ),
    ];
    for (keys, key, says) in cases {
        let file_text = table1(4, &format!("\n[cycle]\n{keys}"));
        let line = file_text
            .lines()
            .position(|l| l.starts_with(&format!("{key} =")))
            .unwrap()
            + 1;
        let e = parse_scenario(&file_text, "locate.toml").unwrap_err().to_string();
        assert!(
            e.contains(&format!("locate.toml:{line}"))
                && e.contains(&format!("cycle.{key}"))
                && e.contains(says),
            "{keys}: {e}"
        );
    }
    let s = scenario(&table1(4, "\n[cycle]\nlocate = true\nlocate_prehit_mm = 10.2\n"));
    assert!((s.locate.unwrap().prehit - 10.2e-3).abs() < 1e-15);
}

/// The line of `key =` in `text` (1-based).
fn line_of(text: &str, key: &str) -> usize {
    text.lines()
        .position(|l| l.starts_with(&format!("{key} =")))
        .unwrap()
        + 1
}

/// `locate_polar_deg = 80` on Table 1's 25.4 mm sphere is refused against the machine (by
/// `check`, and `run` before it runs), naming the file, key and line and the largest angle
/// the cycle allows: past it the probe body's lower edge (6.6 mm in radius, 6 mm over the
/// ball's centre) is within the location's 2.8 mm move margin of the sphere with the ball at
/// a ring point's pre-hit point, 3 mm out (from that geometry 65.65°; the approach itself,
/// the body within 0.1 mm of the sphere as the ball stops 79 µm past the contact, would allow
/// 66.90°). The twin agrees: 0.5° under the limit the location makes its five touches, 1°
/// over it the cycle refuses the moves to the ring's points (the probe body would meet the
/// sphere), all but one (measured: one is reached by a re-routed move; the check's limit, the
/// probe within the move margin at the pre-hit point, is on the safe side of the routing's
/// shape casts), and the location fails.
#[test]
fn a_polar_angle_the_probe_cannot_reach_is_refused_naming_the_largest() {
    let file_text = table1(4, "\n[cycle]\nlocate = true\nlocate_polar_deg = 80.0\n");
    let s = parse_scenario(&file_text, "locate.toml").unwrap();
    let e = s.check_against(&urdf()).unwrap_err().to_string();
    let line = line_of(&file_text, "locate_polar_deg");
    assert!(
        e.contains(&format!("locate.toml:{line}")) && e.contains("cycle.locate_polar_deg"),
        "{e}"
    );
    let says = "expected locate_polar_deg in (0, ";
    let max: f64 = e[e.find(says).unwrap_or_else(|| panic!("{e}")) + says.len()..]
        .split(']')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!((max - 65.6).abs() < 0.15, "{max}: {e}");
    assert!(e.contains("probe_body"), "{e}");
    let at = |deg: f64| {
        let file_text = table1(
            4,
            &format!("\n[cycle]\nlocate = true\nlocate_polar_deg = {deg:.3}\n"),
        );
        let s = parse_scenario(&file_text, "locate.toml").unwrap();
        (
            s.check_against(&urdf()).map(|c| c.cannot_work.is_empty()),
            physics(&s, &urdf(), TwinConfig::default()),
        )
    };
    let (checked, under) = at(max - 0.5);
    assert_eq!(checked, Ok(true));
    let l = &under.cases[0].locations[0];
    assert_eq!(l.touches.len(), 5, "{:?}", l.misses);
    assert!(l.located.is_some(), "{:?}", l.failure);
    let (checked, over) = at(max + 1.0);
    assert!(checked.is_err());
    let l = &over.cases[0].locations[0];
    assert!(l.located.is_none());
    assert!(
        l.misses.len() > LOCATE_POINTS - LOCATE_MIN_TOUCHES,
        "{:?}",
        l.misses
    );
    for m in &l.misses {
        assert!(m.index > 0 && m.reason.is_refusal(), "{m:?}");
        assert!(m.reason.to_string().contains("probe_body"), "{}", m.reason);
    }
}

/// A location the cycle would refuse is reported by `check`: with a 20 mm search the
/// location's approaches would end inside the sphere, where its stem is (the moves keep the
/// location's 2.8 mm margin from it), so none of its five points would be touched, though the
/// plan's own points (1 mm search) are fine; `check` refuses the scenario naming `[cycle]
/// locate`'s line, and the twin refuses the five approaches as `check` said.
#[test]
fn a_location_the_cycle_would_refuse_is_reported_by_check() {
    let file_text = table1(4, "\n[cycle]\nlocate = true\nlocate_search_mm = 20.0\n");
    let s = parse_scenario(&file_text, "locate.toml").unwrap();
    let c = s.check_against(&urdf()).unwrap();
    assert_eq!(c.cannot_work.len(), 1, "{:?}", c.cannot_work);
    let e = c.cannot_work[0].to_string();
    let line = line_of(&file_text, "locate");
    assert!(
        e.contains(&format!("locate.toml:{line}"))
            && e.contains("cycle.locate`")
            && e.contains("sphere 1 cannot be located: 5 of its 5 location points")
            && e.contains("stem"),
        "{e}"
    );
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("locate.toml");
    std::fs::write(&file, &file_text).unwrap();
    let o = pcmm(&["check", file.to_str().unwrap()], &root());
    assert!(!o.status.success());
    assert!(
        text(&o.stderr).contains("sphere 1 cannot be located"),
        "{}",
        text(&o.stderr)
    );
    let r = physics(&s, &urdf(), TwinConfig::default());
    let l = &r.cases[0].locations[0];
    assert!(l.touches.is_empty() && l.located.is_none(), "{l:?}");
    assert_eq!(l.misses.len(), 5);
    assert!(l.misses.iter().all(|m| m.reason.is_refusal()), "{:?}", l.misses);
}

/// `locate_search_mm` is bounded by the spheres it locates: past 2 × (sphere radius + ball
/// radius), the diameter of the ball-centre sphere, a location approach (a line through the
/// believed centre) has taken the ball's centre past the far side of where the sphere is
/// believed, and a sphere met after that is not where it was believed at all. On Table 1's
/// Ø 25.4 mm sphere with the Ø 2 mm ball that is 27.4 mm: 27.5 is refused naming the file,
/// line, key and the range, 27.4 parses. The lab day's spheres count: on the shipped
/// acceptance scenario the smallest located spheres are its Ø 10 mm reference and test
/// spheres (sphere 5 first), 12 mm, though its calibration spheres allow 27.4.
#[test]
fn a_location_search_past_the_far_side_of_the_sphere_is_refused() {
    let text = table1(4, "\n[cycle]\nlocate = true\nlocate_search_mm = 27.5\n");
    let e = parse_scenario(&text, "locate.toml").unwrap_err().to_string();
    let line = line_of(&text, "locate_search_mm");
    assert!(
        e.starts_with(&format!("locate.toml:{line}: key `cycle.locate_search_mm`"))
            && e.contains("in (0, 27.4] mm, found 27.5")
            && e.contains("sphere 1 (⌀ 25.4 mm")
            && e.contains("far side"),
        "{e}"
    );
    let s = scenario(&table1(4, "\n[cycle]\nlocate = true\nlocate_search_mm = 27.4\n"));
    assert!((s.locate.unwrap().search - 27.4e-3).abs() < 1e-15);
    let acceptance = std::fs::read_to_string(root().join("scenarios/acceptance.toml")).unwrap();
    let with = |mm: &str| {
        acceptance.replacen(
            "locate = true\n",
            &format!("locate = true\nlocate_search_mm = {mm}\n"),
            1,
        )
    };
    let text = with("12.5");
    let e = parse_scenario(&text, "acceptance.toml").unwrap_err().to_string();
    let line = line_of(&text, "locate_search_mm");
    assert!(
        e.starts_with(&format!("acceptance.toml:{line}: key `cycle.locate_search_mm`"))
            && e.contains("in (0, 12] mm, found 12.5")
            && e.contains("sphere 5 (⌀ 10 mm"),
        "{e}"
    );
    let s = parse_scenario(&with("12"), "acceptance.toml").unwrap_or_else(|e| panic!("{e}"));
    assert!((s.locate.unwrap().search - 12e-3).abs() < 1e-15);
}
