//! `pcmm identify --qualification`: the stylus a lab day qualified, read back from its
//! `results.json`, gives the run's own calibrations from its touches: through the nominal
//! model, the run's first calibration; through a case's calibrated model, the calibration a
//! run with one more requalification round reports. Bad files are refused, named.

use std::path::{Path, PathBuf};

use serde_json::Value;

use crate::harness::{pcmm, root, shipped, text};

/// The case of the shipped lab day.
const CASE: &str = "4 spheres";

/// Agreement of a run's calibration and `identify`'s of its touches.csv: not bit for bit (the
/// readings go through mm in the file, the radius through mm in results.json: 1 ulp each),
/// found 7e-13 mm (nominal) and 2e-12 mm (through the case) at condition number 430.
const AGREE_MM: f64 = 1e-9;

/// The shipped lab day in `mode`, one repeat, `requalify` rounds, with the `map` given
/// (`None`: r_eff alone), no ISO 10360-2 (not needed here); written into `dir` as `name`.
fn lab_day(dir: &Path, name: &str, mode: &str, requalify: usize, map: Option<&str>) -> PathBuf {
    let mut t = std::fs::read_to_string(shipped("acceptance.toml")).unwrap();
    let map = map.map_or_else(String::new, |m| format!("\nmap = \"{m}\""));
    for (from, to) in [
        ("mode = \"physics\"", format!("mode = \"{mode}\"")),
        ("repeats = 4", "repeats = 1".into()),
        ("requalify = 2", format!("requalify = {requalify}{map}")),
        ("mpe_e_um = [5.0, 150.0]\n", String::new()),
    ] {
        assert!(t.contains(from), "{from}");
        t = t.replace(from, &to);
    }
    let p = dir.join(name);
    std::fs::write(&p, t).unwrap();
    p
}

/// [`lab_day`] as `day<requalify>.toml`, run into `dir/day<requalify>` (which must succeed): the
/// scenario and the run's folder.
fn ran(dir: &Path, mode: &str, requalify: usize, map: Option<&str>) -> (PathBuf, PathBuf) {
    let scen = lab_day(dir, &format!("day{requalify}.toml"), mode, requalify, map);
    let day = dir.join(format!("day{requalify}"));
    let o = pcmm(
        &["run", scen.to_str().unwrap(), "--out", day.to_str().unwrap()],
        &root(),
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    (scen, day)
}

/// `pcmm identify` of the case's touches of run `run_dir` with `extra` arguments, into `out`.
fn identify(scenario: &Path, run_dir: &Path, out: &Path, extra: &[&str]) -> std::process::Output {
    identify_file(scenario, &run_dir.join("touches.csv"), out, extra)
}

/// `pcmm identify` of the case's touches in `touches`.
fn identify_file(scenario: &Path, touches: &Path, out: &Path, extra: &[&str]) -> std::process::Output {
    let mut args = vec![
        "identify",
        touches.to_str().unwrap(),
        "--scenario",
        scenario.to_str().unwrap(),
        "--case",
        CASE,
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend(extra);
    pcmm(&args, &root())
}

fn json(path: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// The case's identified values (mm) of a results.json.
fn identified(r: &Value) -> serde_json::Map<String, Value> {
    let c = r["cases"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["name"] == CASE)
        .unwrap();
    assert_eq!(c["converged"], true);
    c["identified"].as_object().unwrap().clone()
}

/// The largest difference of two identifications (mm), over the same unknowns.
fn largest_difference(a: &Value, b: &Value) -> f64 {
    let (a, b) = (identified(a), identified(b));
    assert_eq!(a.keys().collect::<Vec<_>>(), b.keys().collect::<Vec<_>>());
    a.iter()
        .map(|(k, v)| (v.as_f64().unwrap() - b[k].as_f64().unwrap()).abs())
        .fold(0.0, f64::max)
}

/// Through the nominal model (the default) the qualified stylus gives the run's calibration
/// from its touches; the nominal ball does not: the radius error δr (here 0.60 µm) comes back
/// amplified (10.2 µm on sphere 4's height, 1.2-2.1 µm on the rods; asserted > 10·δr).
#[test]
fn the_qualified_stylus_gives_the_runs_calibration() {
    let tmp = tempfile::tempdir().unwrap();
    let (scen, day) = ran(tmp.path(), "analytic", 0, None);
    let results = day.join("results.json");
    let r = json(&results);
    let nominal = &r["lab"]["models"][0];
    assert_eq!(nominal["model"], "nominal");
    let r_eff = nominal["probe"]["effective_radius_mm"].as_f64().unwrap();
    assert_eq!(r["lab"]["identification_ball_radius_mm"].as_f64(), Some(r_eff));

    let o = identify(
        &scen,
        &day,
        &tmp.path().join("q"),
        &["--qualification", results.to_str().unwrap()],
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    let q = json(&tmp.path().join("q/results.json"));
    let d = largest_difference(&q, &r);
    assert!(d < AGREE_MM, "identify differs from the run by {d:e} mm");
    // What it used, in the file and on the console.
    let used = &q["qualification"];
    assert_eq!(used["file"], results.display().to_string());
    assert_eq!(used["model"], "nominal");
    assert_eq!(used["lab_models_index"], 0);
    assert_eq!(used["map_applied"], false);
    let used_r = used["effective_radius_mm"].as_f64().unwrap();
    assert!((used_r - r_eff).abs() < 1e-15, "{used_r} vs {r_eff}");
    let u = nominal["probe"]["u_effective_radius_um"].as_f64().unwrap();
    assert_eq!(used["u_effective_radius_um"].as_f64(), Some(u));
    let stdout = text(&o.stdout);
    let line = format!(
        "stylus: r_eff = {r_eff:.6} mm ± {u:.3} µm, qualified through model \"nominal\" of {} (lab.models[0].probe); pre-travel map: none in the file",
        results.display()
    );
    assert!(stdout.contains(&line), "{line}\n{stdout}");

    // Without it: the nominal ball, said so, and a calibration off by the amplified error.
    let o = identify(&scen, &day, &tmp.path().join("n"), &[]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(text(&o.stdout).contains("stylus: the nominal ball, r = 1.000000 mm (no --qualification"));
    let n = json(&tmp.path().join("n/results.json"));
    assert!(n.get("qualification").is_none());
    let dr = (r_eff - 1.0).abs();
    assert!(dr > 0.3e-3, "δr {dr} mm: too small to test with");
    let d = largest_difference(&n, &r);
    assert!(
        d > 10.0 * dr,
        "the nominal ball moved the fit by {d} mm only (δr {dr} mm)"
    );
}

/// A run with `requalify = n` reports the calibration C_n, identified with the stylus
/// requalified through C_{n−1}; its results.json keeps, as the case's `lab.models` probe, the
/// stylus requalified through C_n. So `--qualified-through <case>` on it gives C_{n+1}: the
/// calibration a run with `requalify = n + 1` reports (its last requalified radius is the one
/// used), not this run's. With `map = "seat"`: the map applied per touch along the planned
/// normals (the analytic touches are the plan in order). Through `nominal` the map is not
/// applied: the run's first calibration, C_0.
#[test]
fn qualified_through_the_case_gives_the_next_requalification_round() {
    let tmp = tempfile::tempdir().unwrap();
    let days: Vec<(PathBuf, PathBuf)> = (0..3)
        .map(|n| ran(tmp.path(), "analytic", n, Some("seat")))
        .collect();
    let (scen, day) = &days[1];
    let results = day.join("results.json");
    let arg = results.to_str().unwrap();
    let next = json(&days[2].1.join("results.json"));
    let this = json(&results);
    let o = identify(
        scen,
        day,
        &tmp.path().join("c"),
        &["--qualification", arg, "--qualified-through", CASE],
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    let c = json(&tmp.path().join("c/results.json"));
    let d = largest_difference(&c, &next);
    assert!(
        d < AGREE_MM,
        "identify through the case differs from the next round by {d:e} mm"
    );
    // … which is another calibration than this run's.
    let moved = largest_difference(&c, &this);
    assert!(moved > 1e-3, "the next round moved the fit by {moved} mm only");
    let used = &c["qualification"];
    assert_eq!(used["model"], CASE);
    assert_eq!(used["lab_models_index"], 1);
    assert_eq!(used["map_applied"], true);
    let radii = next["lab"]["requalified_radius_mm"][0]["radius_mm"]
        .as_array()
        .unwrap();
    let last = radii.last().unwrap().as_f64().unwrap();
    assert!((used["effective_radius_mm"].as_f64().unwrap() - last).abs() < 1e-15);
    let stdout = text(&o.stdout);
    assert!(
        stdout.contains(&format!("qualified through model \"{CASE}\""))
            && stdout.contains(
                "pre-travel map: applied per touch along the planned contact normals (the touches are the scenario's plan, in order)"
            ),
        "{stdout}"
    );

    // Through the nominal model: the map not applied, said why; the first calibration.
    let first = json(&days[0].1.join("results.json"));
    let o = identify(scen, day, &tmp.path().join("n"), &["--qualification", arg]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let n = json(&tmp.path().join("n/results.json"));
    let d = largest_difference(&n, &first);
    assert!(
        d < AGREE_MM,
        "identify through nominal differs from the first calibration by {d:e} mm"
    );
    assert_eq!(n["qualification"]["map_applied"], false);
    assert!(
        text(&o.stdout).contains(
            "pre-travel map: not applied: qualified through the nominal (uncalibrated) model, it holds that model's distortion of the reference sphere"
        ),
        "{}",
        text(&o.stdout)
    );
}

/// Each file that gives no stylus for the machine is refused with exit code 2 and a message
/// naming the file and the key or model; nothing is written.
#[test]
fn a_bad_qualification_is_refused_naming_the_file_and_the_key() {
    let tmp = tempfile::tempdir().unwrap();
    let (scen, day) = ran(tmp.path(), "analytic", 0, None);
    let good = json(&day.join("results.json"));
    let edited = |name: &str, edit: &dyn Fn(&mut Value)| {
        let mut v = good.clone();
        edit(&mut v);
        let p = tmp.path().join(name);
        std::fs::write(&p, serde_json::to_string_pretty(&v).unwrap()).unwrap();
        p
    };
    let radius =
        |v: Value| move |r: &mut Value| r["lab"]["models"][0]["probe"]["effective_radius_mm"] = v.clone();
    let not_json = tmp.path().join("not.json");
    std::fs::write(&not_json, "lab: nominal\n").unwrap();
    let cases: Vec<(PathBuf, Option<&str>, String)> = vec![
        (tmp.path().join("missing.json"), None, ": cannot read: ".into()),
        (not_json, None, ": not a results.json of `pcmm run`: expected value at line 1 column 1".into()),
        (
            edited("nolab.json", &|r| {
                r.as_object_mut().unwrap().remove("lab");
            }),
            None,
            ": no `lab` section: not the results.json of a lab day".into(),
        ),
        (
            day.join("results.json"),
            Some("4 sphere"),
            format!(": lab.models has no model \"4 sphere\"; it has \"nominal\", \"{CASE}\""),
        ),
        (
            edited("noprobe.json", &|r| {
                let m = r["lab"]["models"][1].as_object_mut().unwrap();
                m.remove("probe");
                m.insert("qualification_error".into(), "qualification: too few points".into());
            }),
            Some(CASE),
            format!(
                ": lab.models[1] (model \"{CASE}\") has no `probe`: no stylus was qualified through it (its qualification_error: qualification: too few points)"
            ),
        ),
        (
            edited("ball.json", &|r| r["lab"]["qualification"]["nominal_ball_radius_mm"] = 1.5.into()),
            None,
            ": model \"nominal\": lab.qualification.nominal_ball_radius_mm = 1.5: the lab day qualified a stylus whose ball is not this machine's (1 mm)".into(),
        ),
    ]
    .into_iter()
    .chain(
        [
            (Value::Null, "null.json", ": missing or null: expected the qualified radius"),
            ("NaN".into(), "nan.json", " = \"NaN\": expected a radius of this machine's stylus"),
            (0.0.into(), "zero.json", " = 0: expected a radius of this machine's stylus, > 0 and under 2 mm"),
            ((-1.0).into(), "neg.json", " = -1: expected a radius"),
            (2.5.into(), "big.json", " = 2.5: expected a radius"),
        ]
        .map(|(v, name, want)| {
            (
                edited(name, &radius(v)),
                None,
                format!(": model \"nominal\": lab.models[0].probe.effective_radius_mm{want}"),
            )
        }),
    )
    .collect();
    for (i, (file, model, want)) in cases.iter().enumerate() {
        let out = tmp.path().join(format!("out{i}"));
        let mut args = vec!["--qualification", file.to_str().unwrap()];
        if let Some(m) = model {
            args.extend(["--qualified-through", m]);
        }
        let o = identify(&scen, &day, &out, &args);
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{}: {err}", file.display());
        let want = format!("error: {}{want}", file.display());
        assert!(
            err.starts_with(&want) && !err.contains("panicked"),
            "want {want}\ngot {err}"
        );
        assert!(!out.join("results.json").exists(), "{}", file.display());
    }
    // The model without the file it is of: refused by the command line.
    let o = identify(&scen, &day, &tmp.path().join("x"), &["--qualified-through", CASE]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o.stderr).contains("--qualification"), "{}", text(&o.stderr));
}

/// On the physics twin the touches file gives each touch's plan index, and the map goes along
/// the planned normal of that index: the touches of a `requalify = 1` run with `map = "seat"`,
/// in reverse order (so not the plan in order; no checksum), give through the case the
/// `requalify = 2` run's calibration (found 1.8e-12 mm; through the nominal model's normals
/// instead, 4e-6 mm; the two rounds differ by 1.4 µm).
#[test]
fn on_the_twin_the_map_goes_along_each_touchs_planned_normal() {
    let tmp = tempfile::tempdir().unwrap();
    let (scen, day) = ran(tmp.path(), "physics", 1, Some("seat"));
    let (_, next) = ran(tmp.path(), "physics", 2, Some("seat"));
    let file = std::fs::read_to_string(day.join("touches.csv")).unwrap();
    let mut lines: Vec<&str> = file.lines().collect();
    assert!(lines[0].contains(",index,"), "{}", lines[0]);
    lines[1..].reverse();
    let reversed = tmp.path().join("reversed.csv");
    std::fs::write(&reversed, lines.join("\n") + "\n").unwrap();
    let results = day.join("results.json");
    let o = identify_file(
        &scen,
        &reversed,
        &tmp.path().join("c"),
        &[
            "--qualification",
            results.to_str().unwrap(),
            "--qualified-through",
            CASE,
        ],
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(
        text(&o.stdout)
            .contains("applied per touch along the planned contact normals (the file's `index` column"),
        "{}",
        text(&o.stdout)
    );
    let c = json(&tmp.path().join("c/results.json"));
    let next = json(&next.join("results.json"));
    let d = largest_difference(&c, &next);
    assert!(
        d < AGREE_MM,
        "identify through the case differs from the next round by {d:e} mm"
    );
    let moved = largest_difference(&next, &json(&results));
    assert!(moved > 0.5e-3, "the next round moved the fit by {moved} mm only");
}

/// An analytic touches file in another order (no `index` column) still gets the planned
/// normals: each touch is matched by its sphere and approach direction, and the fit is the
/// in-order file's (before, the nominal model's normals moved it by 1.5 µm).
#[test]
fn touches_in_another_order_get_their_planned_normals() {
    let tmp = tempfile::tempdir().unwrap();
    let (scen, day) = ran(tmp.path(), "analytic", 1, Some("seat"));
    let file = std::fs::read_to_string(day.join("touches.csv")).unwrap();
    let mut lines: Vec<&str> = file.lines().collect();
    assert!(!lines[0].contains(",index,"), "{}", lines[0]);
    lines[1..].reverse();
    let reversed = tmp.path().join("reversed.csv");
    std::fs::write(&reversed, lines.join("\n") + "\n").unwrap();
    let results = day.join("results.json");
    let through = [
        "--qualification",
        results.to_str().unwrap(),
        "--qualified-through",
        CASE,
    ];
    let o = identify_file(&scen, &reversed, &tmp.path().join("r"), &through);
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(
        text(&o.stdout).contains("matched to the plan's point of its sphere and approach direction"),
        "{}",
        text(&o.stdout)
    );
    let o = identify(&scen, &day, &tmp.path().join("i"), &through);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let d = largest_difference(
        &json(&tmp.path().join("r/results.json")),
        &json(&tmp.path().join("i/results.json")),
    );
    assert!(d < AGREE_MM, "reversed and in-order touches differ by {d:e} mm");
}

/// Touches whose plan indices point into a plan the scenario no longer has (its cap was
/// edited from 60° to 45°) do not get that plan's normals silently (42 µm on sphere 4's height
/// on the twin): a warning names the first touch that does not match and the normals come
/// from the nominal model.
#[test]
fn plan_indices_into_an_edited_plan_are_not_trusted() {
    let tmp = tempfile::tempdir().unwrap();
    let (scen, day) = ran(tmp.path(), "physics", 1, Some("seat"));
    let edited = tmp.path().join("edited.toml");
    let t = std::fs::read_to_string(&scen).unwrap();
    assert!(t.contains("max_polar_deg = 60.0"));
    std::fs::write(&edited, t.replace("max_polar_deg = 60.0", "max_polar_deg = 45.0")).unwrap();
    let results = day.join("results.json");
    let o = identify(
        &edited,
        &day,
        &tmp.path().join("e"),
        &[
            "--qualification",
            results.to_str().unwrap(),
            "--qualified-through",
            CASE,
        ],
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    let out = text(&o.stdout) + &text(&o.stderr);
    assert!(
        out.contains("is not point") && out.contains("the plan was changed since the touches were measured"),
        "{out}"
    );
    assert!(
        out.contains("the contact normals through the nominal model"),
        "{out}"
    );
}

/// The stylus's uncertainty is carried into the identification: `stylus_sensitivity_um` is what
/// the fit does with the radius one uncertainty larger, checked here by editing the file's
/// radius by that much and identifying again (on the shipped lab day, analytic: u = 3.2 µm moves
/// sphere 4's height by 54 µm, where the readings' uncertainty is 0.9 µm). An uncertainty as
/// large as the radius is refused.
#[test]
fn the_stylus_uncertainty_moves_the_fit_as_recorded() {
    let tmp = tempfile::tempdir().unwrap();
    let (scen, day) = ran(tmp.path(), "analytic", 0, None);
    let results = day.join("results.json");
    let o = identify(
        &scen,
        &day,
        &tmp.path().join("a"),
        &["--qualification", results.to_str().unwrap()],
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(
        text(&o.stdout).contains("stylus uncertainty: r_eff + u"),
        "{}",
        text(&o.stdout)
    );
    let a = json(&tmp.path().join("a/results.json"));
    let sens = a["qualification"]["stylus_sensitivity_um"]
        .as_object()
        .unwrap()
        .clone();
    let mut r = json(&results);
    let probe = &mut r["lab"]["models"][0]["probe"];
    let u_um = probe["u_effective_radius_um"].as_f64().unwrap();
    assert!(u_um > 0.1, "{u_um}");
    let radius = probe["effective_radius_mm"].as_f64().unwrap();
    probe["effective_radius_mm"] = serde_json::json!(radius + u_um * 1e-3);
    let edited = tmp.path().join("plus_u.json");
    std::fs::write(&edited, serde_json::to_string(&r).unwrap()).unwrap();
    let o = identify(
        &scen,
        &day,
        &tmp.path().join("b"),
        &["--qualification", edited.to_str().unwrap()],
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    let (ia, ib) = (
        identified(&a),
        identified(&json(&tmp.path().join("b/results.json"))),
    );
    assert_eq!(sens.len(), ia.len());
    let mut largest = 0.0f64;
    for (k, v) in &ia {
        let moved = (ib[k].as_f64().unwrap() - v.as_f64().unwrap()) * 1e3;
        let recorded = sens[k].as_f64().unwrap();
        assert!(
            (moved - recorded).abs() < 1e-6,
            "{k}: moved {moved} µm, recorded {recorded} µm"
        );
        largest = largest.max(recorded.abs());
    }
    assert!(
        largest > 10.0 * u_um,
        "the radius's uncertainty moved no unknown much: {largest} µm"
    );
    probe_set(
        &mut r,
        "u_effective_radius_um",
        serde_json::json!(radius * 1e3 * 1.5),
    );
    std::fs::write(&edited, serde_json::to_string(&r).unwrap()).unwrap();
    let o = identify(
        &scen,
        &day,
        &tmp.path().join("c"),
        &["--qualification", edited.to_str().unwrap()],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o.stderr).contains("u_effective_radius_um")
            && text(&o.stderr).contains("smaller than the radius"),
        "{}",
        text(&o.stderr)
    );
}

fn probe_set(r: &mut Value, key: &str, v: Value) {
    r["lab"]["models"][0]["probe"][key] = v;
}

/// A stylus requalified through a case that is not identifiable (one sphere with the probe
/// length free: the lab day still requalified through it) is refused, naming the case.
#[test]
fn a_stylus_requalified_through_an_unidentifiable_case_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let scen = lab_day(tmp.path(), "two.toml", "analytic", 1, None);
    let mut t = std::fs::read_to_string(&scen).unwrap();
    t.push_str(
        "\n[[case]]\nname = \"1 sphere\"\nspheres = [4]\nunknowns = [\"l0\", \"l1\", \"l2\", \"dq0\", \"dq1\", \"dq2\", \"lp\", \"sphere4.x\", \"sphere4.y\", \"sphere4.z\"]\n",
    );
    std::fs::write(&scen, t).unwrap();
    let day = tmp.path().join("two");
    let o = pcmm(
        &["run", scen.to_str().unwrap(), "--out", day.to_str().unwrap()],
        &root(),
    );
    assert_eq!(o.status.code(), Some(1), "{}", text(&o.stderr));
    let r = json(&day.join("results.json"));
    let one = r["cases"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["name"] == "1 sphere")
        .unwrap();
    assert_eq!(one["identifiable"], false);
    let results = day.join("results.json");
    let o = identify(
        &scen,
        &day,
        &tmp.path().join("c"),
        &[
            "--qualification",
            results.to_str().unwrap(),
            "--qualified-through",
            "1 sphere",
        ],
    );
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stdout));
    let e = text(&o.stderr);
    assert!(
        e.contains("\"1 sphere\"") && e.contains("is not identifiable"),
        "{e}"
    );
}
