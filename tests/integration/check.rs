//! `pcmm check` validates everything every command would (issue 19, finding 11): the physics
//! grid of an analytic scenario's `[sweep]`, `--mode`, and plans that cannot work.

use crate::harness::{pcmm, root, shipped, text};

/// The shipped scenario `name` with each `(from, to)` replaced (each `from` must be there),
/// written to `dir/out`.
fn edited(dir: &std::path::Path, name: &str, out: &str, edit: &[(&str, &str)]) -> std::path::PathBuf {
    let mut t = std::fs::read_to_string(shipped(name)).unwrap();
    for (from, to) in edit {
        assert!(t.contains(from), "{from}");
        t = t.replacen(from, to, 1);
    }
    let p = dir.join(out);
    std::fs::write(&p, t).unwrap();
    p
}

/// The 1-based line of the first line of `path` that starts with `start`.
fn line_of(path: &std::path::Path, start: &str) -> usize {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .position(|l| l.starts_with(start))
        .unwrap()
        + 1
}

fn check(args: &[&str]) -> (Option<i32>, String, String) {
    let mut a = vec!["check"];
    a.extend(args);
    let o = pcmm(&a, &root());
    (o.status.code(), text(&o.stdout), text(&o.stderr))
}

/// `pcmm run` of `args`, its stdout and stderr to files in `dir` (no pipe to fill), killed when
/// it has not ended within `limit`: the exit code (`None` when killed), stdout, stderr and the
/// time it took.
fn run_within(
    args: &[&str],
    dir: &std::path::Path,
    limit: std::time::Duration,
) -> (Option<i32>, String, String, std::time::Duration) {
    let (out_path, err_path) = (dir.join("run.stdout"), dir.join("run.stderr"));
    let t0 = std::time::Instant::now();
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_pcmm"))
        .arg("run")
        .args(args)
        .current_dir(root())
        .stdout(std::fs::File::create(&out_path).unwrap())
        .stderr(std::fs::File::create(&err_path).unwrap())
        .spawn()
        .expect("run pcmm");
    let code = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status.code();
        }
        if t0.elapsed() > limit {
            child.kill().unwrap();
            child.wait().unwrap();
            break None;
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
    };
    let read = |p: &std::path::Path| std::fs::read_to_string(p).unwrap_or_default();
    (code, read(&out_path), read(&err_path), t0.elapsed())
}

/// The shipped backlash study is analytic at the top level and physics in its `[sweep]`: its
/// `[cycle]` is used by the sweep, so no note says it is ignored; its stands are checked
/// against the machine (a 5 m stem through the base plate passed `check`, failed the sweep).
#[test]
fn check_validates_the_physics_sweep_of_an_analytic_scenario() {
    let (code, out, err) = check(&[shipped("backlash_study.toml").to_str().unwrap()]);
    assert_eq!(code, Some(0), "{out}{err}");
    assert!(
        !out.contains("[cycle] settings act in physics mode only"),
        "{out}"
    );
    let tmp = tempfile::tempdir().unwrap();
    let p = edited(
        tmp.path(),
        "backlash_study.toml",
        "stem.toml",
        &[("diameter_mm = 25.4", "diameter_mm = 25.4\nstem_length_mm = 5000")],
    );
    let (code, out, err) = check(&[p.to_str().unwrap()]);
    assert_eq!(code, Some(2), "{out}{err}");
    let line = line_of(&p, "stem_length_mm");
    assert!(
        err.contains(&format!("stem.toml:{line}: key `artifact[0].stem_length_mm`")),
        "{err}"
    );
}

/// A sweep's probe repeatability is checked at `check`, named by its own key and line (it was
/// refused at sweep time as `[probe]`'s); out of its range it is refused at load.
#[test]
fn check_names_the_sweep_probe_key_and_line() {
    let tmp = tempfile::tempdir().unwrap();
    for (value, says) in [
        ("[100]", "three σ of the repeatability"),
        ("[1e6]", "at most 1000 µm"),
    ] {
        let p = edited(
            tmp.path(),
            "backlash_study.toml",
            "rep.toml",
            &[(
                "mode = [\"physics\"]",
                &format!("mode = [\"physics\"]\nprobe_repeatability_um = {value}"),
            )],
        );
        let line = line_of(&p, "probe_repeatability_um");
        let (code, out, err) = check(&[p.to_str().unwrap()]);
        assert_eq!(code, Some(2), "{value}: {out}{err}");
        assert!(
            err.contains(&format!("rep.toml:{line}: key `sweep.probe_repeatability_um[0]`"))
                && err.contains(says),
            "{value}: {err}"
        );
    }
}

/// `check --mode` is accepted as `run`'s: `--mode physics` checks an analytic scenario against
/// its machine, `--mode analytic` does not (and notes what the mode ignores).
#[test]
fn check_accepts_the_mode_of_run() {
    // Table 3's layout is the paper's, analytic: on the twin a carriage passes within 1 mm of
    // the central sphere's base (and rods through that sphere), so in physics mode it is
    // refused; with that sphere 60 mm towards sphere 1 it is checked and passes.
    let t3 = shipped("paper_table3.toml");
    let (code, out, err) = check(&["--mode", "physics", t3.to_str().unwrap()]);
    assert_eq!(code, Some(2), "{out}{err}");
    assert!(
        err.contains("key `artifact[3].center_mm`: the machine's link `carriage_0` would pass"),
        "{err}"
    );
    let tmp = tempfile::tempdir().unwrap();
    let moved = edited(
        tmp.path(),
        "paper_table3.toml",
        "t3.toml",
        &[
            ("center_mm = [0.0, 0.0, 120.0]", "center_mm = [0.0, -60.0, 120.0]"),
            (
                "nominal_center_mm = [0.0, 0.0, 120.0]",
                "nominal_center_mm = [0.0, -60.0, 120.0]",
            ),
        ],
    );
    let (code, out, err) = check(&["--mode", "physics", moved.to_str().unwrap()]);
    assert_eq!(code, Some(0), "{out}{err}");
    assert!(
        out.contains("physics: the twin's overrides and the probe are valid"),
        "{out}"
    );
    let (code, out, err) = check(&["--mode", "analytic", t3.to_str().unwrap()]);
    assert_eq!(code, Some(0), "{out}{err}");
    assert!(!out.contains("physics:"), "{out}");
    let t1 = shipped("paper_table1_physics.toml");
    let (code, out, err) = check(&[t1.to_str().unwrap(), "--mode", "analytic"]);
    assert_eq!(code, Some(0), "{out}{err}");
    // Its [twin] overrides are still checked against the machine (as without --mode).
    assert!(out.contains("[cycle] settings act in physics mode only"), "{out}");
}

/// A case planned with fewer touches than it has unknowns cannot be identified: `check` warns,
/// naming the case and the counts (it said "ok").
#[test]
fn check_warns_of_fewer_touches_than_unknowns() {
    let tmp = tempfile::tempdir().unwrap();
    let p = edited(
        tmp.path(),
        "paper_table2.toml",
        "few.toml",
        &[("points_total = 36", "points_total = 2")],
    );
    let (code, out, err) = check(&[p.to_str().unwrap()]);
    assert_eq!(code, Some(0), "{out}{err}");
    assert!(
        err.contains("warning:") && err.contains("2 planned touch(es) for 6 unknowns"),
        "{out}{err}"
    );
    let (_, out, err) = check(&[shipped("paper_table2.toml").to_str().unwrap()]);
    assert!(!err.contains("warning:"), "{out}{err}");
}

/// A probing motion whose stop after the trigger runs past the stylus's overtravel makes every
/// point a miss: refused at `check`, naming the key and its line and the stop distance.
#[test]
fn check_refuses_a_stop_past_the_overtravel() {
    let tmp = tempfile::tempdir().unwrap();
    for (key, value, stop) in [
        ("probing_accel_mm_s2", "0.01", "1250"),
        ("probing_speed_mm_s", "50", "2.5"),
    ] {
        let p = edited(
            tmp.path(),
            "paper_table1_physics.toml",
            "stop.toml",
            &[("locate = true", &format!("locate = true\n{key} = {value}"))],
        );
        let line = line_of(&p, key);
        let (code, out, err) = check(&[p.to_str().unwrap()]);
        assert_eq!(code, Some(2), "{key}: {out}{err}");
        assert!(
            err.contains(&format!("stop.toml:{line}: key `cycle.{key}`"))
                && err.contains(&format!("{stop} mm"))
                && err.contains("overtravel"),
            "{key}: {err}"
        );
    }
    // The stop is more than v²/(2a): the ball travels its pre-travel and the latency before
    // the stop begins. 10 mm/s at 25.0125 mm/s² stops 1.999 mm after the trigger, inside the
    // TP20's 2 mm, but a few µm more past the contact.
    for (name, accel, refused) in [("close.toml", "25.0125", true), ("fits.toml", "25.1256", false)] {
        let p = edited(
            tmp.path(),
            "paper_table1_physics.toml",
            name,
            &[(
                "locate = true",
                &format!("locate = true\nprobing_speed_mm_s = 10.0\nprobing_accel_mm_s2 = {accel}"),
            )],
        );
        let (code, out, err) = check(&[p.to_str().unwrap()]);
        if refused {
            assert_eq!(code, Some(2), "{out}{err}");
            assert!(
                err.contains("v²/(2a) = 1.999 mm")
                    && err.contains("up to 2.00")
                    && err.contains("latency 0.02 ms"),
                "{err}"
            );
        } else {
            // 10 µm less of a stop is inside the overtravel; it is still refused, by the
            // stylus: at 2 mm past the contact it would reach the sphere on every point.
            assert_eq!(code, Some(2), "{out}{err}");
            assert!(
                !err.contains("overtravel") && err.contains("every one of the 36 planned points"),
                "{err}"
            );
        }
    }
    // Inside the overtravel but not inside the stylus: at 30 mm/s and 300 mm/s² the ball stops
    // 1.5 mm past the contact, and the undeflected stylus would reach the sphere first; the
    // cycle refuses every point of the plan before it moves (the run did, while check said ok).
    // With the 3 mm pre-hit the scenario had before it located its sphere: from the default
    // 0.5 mm not every point is refused.
    let p = edited(
        tmp.path(),
        "paper_table1_physics.toml",
        "stylus.toml",
        &[(
            "locate = true",
            "locate = true\nprehit_mm = 3.0\nsearch_mm = 3.0\nprobing_speed_mm_s = 30.0\nprobing_accel_mm_s2 = 300.0",
        )],
    );
    let line = line_of(&p, "probing_speed_mm_s");
    let (code, out, err) = check(&[p.to_str().unwrap()]);
    assert_eq!(code, Some(2), "{out}{err}");
    assert!(
        err.contains(&format!("stylus.toml:{line}: key `cycle.probing_speed_mm_s`"))
            && err.contains("every one of the 36 planned points of plan 1")
            && err.contains("the stylus would come within 0.1 mm of sphere 1"),
        "{err}"
    );
}

/// `[sweep]` is read by serde with the rest of the file: an unknown key of `[sweep.quick]` and a
/// `[sweep]` that is not a table are named by key and line, with what the table takes.
#[test]
fn the_sweep_tables_are_read_with_the_file() {
    let tmp = tempfile::tempdir().unwrap();
    let p = edited(
        tmp.path(),
        "backlash_study.toml",
        "quick.toml",
        &[("plan = [\"full\"]", "plan = [\"full\"]\nbacklash_mm = [1]")],
    );
    let line = line_of(&p, "backlash_mm");
    let (code, out, err) = check(&[p.to_str().unwrap()]);
    assert_eq!(code, Some(2), "{out}{err}");
    assert_eq!(
        err.trim(),
        format!(
            "error: {}:{line}: key `sweep.quick.backlash_mm`: unknown key `backlash_mm` in [sweep.quick]: expected one of repeats, mode, plan, friction_n, clearance_um, probe_repeatability_um, probe_lobing_um, backlash_um (units in the key names)",
            p.display()
        )
    );
    let t2 = std::fs::read_to_string(shipped("paper_table2.toml")).unwrap();
    let p = tmp.path().join("three.toml");
    std::fs::write(&p, format!("sweep = 3\n{t2}")).unwrap();
    let (code, _, err) = check(&[p.to_str().unwrap()]);
    assert_eq!(code, Some(2));
    assert!(
        err.contains("three.toml:1: key `sweep`: expected a table [sweep]"),
        "{err}"
    );
}

/// `check` says what a physics grid costs: the backlash study's 36 physics grid points (4 with
/// `--quick`) each plan 36 points on each of the 4 spheres of its largest case (its 1-sphere
/// case's plan is a part of that one, so the twin runs it once) and the lab day's 25
/// qualification and 25 probing-test points, for every repeat together.
#[test]
fn check_estimates_the_cost_of_a_physics_grid() {
    let (code, out, err) = check(&[shipped("backlash_study.toml").to_str().unwrap()]);
    assert_eq!(code, Some(0), "{err}");
    let (points, per_sphere, spheres, lab) = (36, 36, 4, 25 + 25);
    let line = out
        .lines()
        .find(|l| l.contains("[sweep] physics:"))
        .unwrap_or_else(|| panic!("{out}"));
    assert!(
        line.contains(&format!(
            "physics: {points} grid points, {} planned twin touches",
            points * (per_sphere * spheres + lab)
        )),
        "{line}"
    );
    assert!(
        line.contains(&format!(
            "--quick: 4 points, {} touches",
            4 * (per_sphere * spheres + lab)
        )),
        "{line}"
    );
    assert!(line.contains(" min on "), "{line}");
    // An analytic grid costs the twin nothing and gets no such line.
    let (code, out, err) = check(&[shipped("paper_table2.toml").to_str().unwrap()]);
    assert_eq!(code, Some(0), "{err}");
    assert!(!out.contains("[sweep] physics:"), "{out}");
}

/// The layout of the backlash study before the check on moving parts (sphere 1 near
/// (0, −120, 180) mm, sphere 4 at (0, 0, 120) mm, 25.4 mm each, probed by a 25-point cap), on
/// the machine of paper Table 3 (rods and Δq off by up to 1 mm, the controller's model the
/// nominal one: the tip lands millimetres from where it is commanded).
const RODS_LAYOUT: &str = r#"
name = "rods"
seed = 1
mode = "physics"
[machine.nominal]
rod_length_mm = [290.0, 290.0, 290.0]
probe_length_mm = 20.0
[machine.true]
rod_length_mm = [290.20, 290.10, 290.05]
carriage_offset_error_mm = [-1.0, 0.8, 0.3]
probe_length_mm = 20.0
[probe]
ball_diameter_mm = 2.0
[[artifact]]
center_mm = [0.3, -119.5, 179.9]
nominal_center_mm = [0.0, -120.0, 180.0]
diameter_mm = 25.4
[[artifact]]
center_mm = [0.0, 0.0, 120.0]
diameter_mm = 25.4
[plan]
layout = "cap"
max_polar_deg = 60.0
points_per_sphere = 25
[cycle]
prehit_mm = 3.0
search_mm = 3.0
[[case]]
name = "spheres"
spheres = [1, 2]
unknowns = ["sphere1.x", "sphere1.y", "sphere1.z"]
"#;

/// Distance from `p` to the segment `a`–`b`.
fn to_segment(p: &nalgebra::Vector3<f64>, a: &nalgebra::Vector3<f64>, b: &nalgebra::Vector3<f64>) -> f64 {
    let d = b - a;
    let t = ((p - a).dot(&d) / d.norm_squared()).clamp(0.0, 1.0);
    (p - (a + d * t)).norm()
}

/// A rod that would pass through an artifact at a planned point is refused by `check`,
/// naming the link, the artifact, the point and the artifact's key; and the refusal is true
/// of the twin: with the rapier twin commanded to the point named, that rod's cylinder (its axis
/// from the twin's link pose, its radius from the URDF; no parry) is as far from the sphere as
/// the check says, less than the 1 mm a moving part keeps.
#[test]
fn a_rod_through_an_artifact_at_a_planned_point_is_refused_and_is_so_on_the_twin() {
    use nalgebra::Vector3;
    use pcmm::mechanism::ShapeKind;
    use pcmm::scenario::{parse_scenario, true_machine};
    use pcmm::twin::{Twin, TwinConfig};

    let tmp = tempfile::tempdir().unwrap();
    let p = tmp.path().join("rods.toml");
    std::fs::write(&p, RODS_LAYOUT).unwrap();
    let (code, out, err) = check(&[p.to_str().unwrap()]);
    assert_eq!(code, Some(2), "{out}{err}");
    let line = line_of(&p, "center_mm = [0.0, 0.0, 120.0]");
    assert!(
        err.contains(&format!("rods.toml:{line}: key `artifact[1].center_mm`"))
            && err.contains(" sphere 2 (a moving part keeps 1 mm from every artifact) with the probe at the"),
        "{err}"
    );
    // "would pass D mm from" (or "through": 0).
    let reported = err
        .split("would pass ")
        .nth(1)
        .unwrap()
        .split(" mm from")
        .next()
        .unwrap()
        .parse::<f64>()
        .map_or(0.0, |d| d * 1e-3);
    // The link, the point and the tip as the message gives them.
    let link = err
        .split("link `")
        .nth(1)
        .unwrap()
        .split('`')
        .next()
        .unwrap()
        .to_string();
    let tip: Vec<f64> = err
        .split("commanded tip (")
        .nth(1)
        .unwrap()
        .split(") mm")
        .next()
        .unwrap()
        .split(", ")
        .map(|v| v.parse().unwrap())
        .collect();
    let tip = Vector3::new(tip[0], tip[1], tip[2]) * 1e-3;

    let s = parse_scenario(RODS_LAYOUT, "rods.toml").unwrap();
    let urdf = s.load_machine().unwrap();
    let mech = true_machine(&s, &urdf).unwrap();
    let l = mech.links.iter().position(|k| k.name == link).unwrap();
    let ShapeKind::Cylinder { radius, length } = mech.links[l].collisions[0].kind else {
        panic!("{link} is no cylinder");
    };
    let origin = mech.links[l].collisions[0].origin;
    // The twin as a run drives it: its controller on the nominal model, homed, commanded to
    // the tip the message names; it stands where the true machine puts that command.
    let mut twin = Twin::with_controller(mech, TwinConfig::default(), s.nominal).unwrap();
    twin.home(&mut ()).unwrap();
    twin.move_to(&tip, &mut ()).unwrap();
    let expected =
        pcmm::kinematics::forward(&s.truth, &pcmm::kinematics::inverse(&s.nominal, &tip).unwrap()).unwrap();
    assert!((twin.tip() - tip).norm() > 0.5e-3, "the model error shows");
    assert!(
        (twin.tip() - expected).norm() < 5e-6,
        "{:?} vs {expected:?}",
        twin.tip()
    );
    let pose = twin.link_pose(l) * origin;
    let a = pose * nalgebra::Point3::new(0.0, 0.0, -length / 2.0);
    let b = pose * nalgebra::Point3::new(0.0, 0.0, length / 2.0);
    let centre = Vector3::new(0.0, 0.0, 0.120);
    let gap = to_segment(&centre, &a.coords, &b.coords) - radius - 0.0127;
    eprintln!(
        "{link}: {} mm from sphere 2 on the twin, {} mm by the check",
        gap * 1e3,
        reported * 1e3
    );
    assert!(
        gap < 1e-3,
        "{link} is {} mm clear of sphere 2 on the twin",
        gap * 1e3
    );
    // The check's distance is the twin's: the analytic pose puts the rod's axis where rapier
    // has it (measured 0.11 µm apart, with the servo's settling and the mm's 6 decimals).
    assert!((gap.max(0.0) - reported).abs() < 1e-6, "{gap} vs {reported}");
}

/// Review finding: `check` did not plan the ISO 10360-2 length test, so a verification volume
/// too small for it passed `check` and failed only in the run. `check` plans it as the run
/// does (planning only), refuses what cannot be planned naming `mpe_e_um` and its line, and
/// prints the plan's notes as the run does.
#[test]
fn check_plans_the_length_test_as_the_run_does() {
    let (code, out, err) = check(&[shipped("acceptance.toml").to_str().unwrap()]);
    assert_eq!(code, Some(0), "{out}{err}");
    assert!(out.contains("ISO 10360-2"), "{out}");
    assert!(out.contains("  plan note: vertical: "), "{out}");
    // Its [sweep] has 4 physics points: the cost counts their length tests, which dominate.
    assert!(
        out.contains("and the ISO 10360-2 length test at 4 of them"),
        "{out}"
    );
    let tmp = tempfile::tempdir().unwrap();
    let p = edited(
        tmp.path(),
        "acceptance.toml",
        "flat.toml",
        &[(
            "[acceptance]",
            "[verification]\npoints = 100\nradius_mm = 100.0\nz_min_mm = 120.0\nz_max_mm = 140.0\n\n[acceptance]",
        )],
    );
    let (code, out, err) = check(&[p.to_str().unwrap()]);
    assert_eq!(code, Some(2), "{out}{err}");
    let line = line_of(&p, "mpe_e_um");
    assert!(
        err.contains(&format!("flat.toml:{line}: key `acceptance.mpe_e_um`")),
        "{err}"
    );
    assert!(err.contains("vertical: it allows lengths up to"), "{err}");
}

/// Issue 16: `pcmm run` planned the ISO 10360-2 length test only after the calibration, so a
/// verification volume too small for it was found after every plan had run on the twin, and
/// the run then ended with exit code 0 and "no figures" for the test (measured before the
/// change: the three plans' 150 touches and the locations made, results written, exit 0). It
/// plans it up front, as `check` does: the acceptance lab day on the twin with a 20 mm-high
/// volume stops at once, before any touch (no physics plan started, no output folder), exit
/// code 2, naming the file, `[acceptance] mpe_e_um`'s line and why; the shipped scenario's
/// plan is said up front with its notes, once (`pcmm run --mode analytic`, seconds).
#[test]
fn run_plans_the_length_test_before_it_calibrates() {
    let tmp = tempfile::tempdir().unwrap();
    let p = edited(
        tmp.path(),
        "acceptance.toml",
        "flat.toml",
        &[(
            "[acceptance]",
            "[verification]\npoints = 100\nradius_mm = 100.0\nz_min_mm = 120.0\nz_max_mm = 140.0\n\n[acceptance]",
        )],
    );
    let out = tmp.path().join("out");
    let limit = std::time::Duration::from_secs(30);
    let (code, stdout, stderr, took) = run_within(
        &[p.to_str().unwrap(), "--out", out.to_str().unwrap()],
        tmp.path(),
        limit,
    );
    assert!(
        code.is_some(),
        "still running after {limit:?} (touching the spheres): {stdout}{stderr}"
    );
    assert_eq!(code, Some(2), "{stdout}{stderr}");
    let line = line_of(&p, "mpe_e_um");
    assert!(
        stderr.contains(&format!("flat.toml:{line}: key `acceptance.mpe_e_um`")),
        "{stderr}"
    );
    assert!(stderr.contains("vertical: it allows lengths up to"), "{stderr}");
    assert!(
        stderr.contains("the test is planned in the verification volume"),
        "{stderr}"
    );
    assert!(!stderr.contains("physics:"), "a plan was started: {stderr}");
    assert!(!out.exists(), "the run wrote {}", out.display());
    assert!(took < limit, "{took:?}");
    // The shipped lab day: the plan and its notes up front, once.
    let out = tmp.path().join("analytic");
    let (code, stdout, stderr, _) = run_within(
        &[
            shipped("acceptance.toml").to_str().unwrap(),
            "--mode",
            "analytic",
            "--out",
            out.to_str().unwrap(),
        ],
        tmp.path(),
        std::time::Duration::from_secs(300),
    );
    assert_eq!(code, Some(0), "{stdout}{stderr}");
    assert!(
        stdout.starts_with("ISO 10360-2: 35 lengths on 7 lines × 3 repetitions planned"),
        "{stdout}"
    );
    let (start, tables) = stdout.split_once("Scenario `acceptance`").expect("the tables");
    assert!(start.contains("\n  plan note: vertical: "), "{stdout}");
    assert!(!tables.contains("plan note"), "the notes again: {stdout}");
}
