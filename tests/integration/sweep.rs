//! Sweeps: the analytic machine with backlash, the backlash-aware identification, and the
//! `pcmm sweep` / `pcmm merge` commands (resume after a kill, threads, shards, bad input).

use std::path::Path;

use pcmm::scenario::{Scenario, parse_scenario};
use pcmm::source::{AnalyticBacklashSource, AnalyticSource, TouchSource};
use pcmm::sweep::{GridPoint, PlanKind, SweepSpec, parse_sweep, plan_points, prepare_point, run_task};

use crate::harness::{pcmm, pcmm_env, root, shipped, text};

/// The study scenario with its `[sweep]` replaced by `sweep` and its encoder noise set.
fn study_with(sweep: &str, q_sigma_um: f64) -> String {
    let text = std::fs::read_to_string(shipped("backlash_study.toml")).unwrap();
    let head = &text[..text.find("[sweep]").unwrap()];
    head.replace("q_sigma_um = 0.5", &format!("q_sigma_um = {q_sigma_um}")) + sweep
}

fn parsed(text: &str) -> (Scenario, SweepSpec) {
    let s = parse_scenario(text, "study.toml").unwrap();
    let spec = parse_sweep(text, "study.toml", &s).unwrap().unwrap();
    (s, spec)
}

fn point(spec: &SweepSpec, plan: PlanKind, backlash_um: f64) -> GridPoint {
    let p = spec.full.points()[0];
    GridPoint {
        plan,
        backlash: [backlash_um * 1e-6; 3],
        friction: Some(2.0),
        ..p
    }
}

/// The shipped machine, built in code.
fn machine() -> pcmm::mechanism::Mechanism {
    pcmm::mechanism::standard::pcmm(&pcmm::mechanism::standard::StandardGeometry::default()).unwrap()
}

#[test]
fn without_backlash_the_analytic_machine_is_the_papers_simulation() {
    let (s, spec) = parsed(&study_with("[sweep]\n", 0.5));
    let m = machine();
    for b in [0.0, 10.0] {
        let p = point(&spec, PlanKind::Bidirectional, b);
        let ps = pcmm::sweep::point_scenario(&s, &p, &m, &spec).unwrap();
        let src = AnalyticBacklashSource::new(&ps, &m, spec.trigger).unwrap();
        assert_eq!(src.width, [b * 1e-6; 3]);
        let planned = plan_points(&ps, &ps.cases[1], p.plan, &spec);
        let paper = AnalyticSource.measure(&ps, &planned, 3).unwrap();
        let flanked = src.measure(&ps, &planned, 3).unwrap();
        assert_eq!(paper.touches.len(), flanked.touches.len());
        for ((a, f), t) in paper.touches.iter().zip(&flanked.touches).zip(&flanked.truth) {
            // The reading is the carriage's plus nut − carriage: bit for bit without backlash.
            for i in 0..3 {
                assert_eq!(f.q[i], a.q[i] + t.flank[i], "b = {b}");
                assert_eq!(t.flank[i].abs(), b * 1e-6 / 2.0);
            }
            // The flank is the one the carriage's axial force on its nut says (nut − carriage =
            // −b/2 when it presses outward).
            let force = t.screw_force.unwrap();
            if b > 0.0 {
                for (f, l) in t.flank.iter().zip(force) {
                    assert_eq!(*f < 0.0, l >= 0.0);
                }
            }
        }
        // Both flanks occur on every axis in this plan at 2 N of guide friction.
        if b > 0.0 {
            for i in 0..3 {
                assert!(flanked.truth.iter().any(|t| t.flank[i] > 0.0));
                assert!(flanked.truth.iter().any(|t| t.flank[i] < 0.0));
            }
        }
    }
}

#[test]
fn backlash_aware_identification_recovers_the_widths_and_the_rods() {
    let sweep = "[sweep]\ncases = [\"4 spheres\"]\nflank_models = [\"none\", \"load\", \"direction\"]\n";
    // The analytic machine reaches past the twin's 60° cap: the 80° cap conditions the rods
    // better (on 60° the aware rods are within 1.6 µm at σ 0.05 µm). It has no rods to meet
    // the stands either: sphere 4 stands where paper Table 3 has it, at the centre at
    // z = 120 mm, where the 2 N of guide friction beat the gravity preload on every axis (with
    // the shipped study's sphere 4, low on a short stand under shallow rods, the direction
    // model is right on 84 % of the touches only).
    // Nor the lab day: its two spheres' stands would meet sphere 4's default stand there.
    let study = study_with(sweep, 0.05);
    let (lab, cap) = (
        study.find("# The lab day's spheres").unwrap(),
        study.find("# The upper 60° cap").unwrap(),
    );
    let text = format!("{}{}", &study[..lab], &study[cap..])
        .replace("max_polar_deg = 60.0", "max_polar_deg = 80.0")
        .replace(
            "center_mm = [0.0, 0.0, 80.0]\ndiameter_mm = 25.4\nstem_length_mm = 50.0\nbase_size_mm = [40.0, 40.0, 20.0]",
            "center_mm = [0.0, 0.0, 120.0]\ndiameter_mm = 25.4",
        );
    assert!(text.contains("[0.0, 0.0, 120.0]"));
    let (s, spec) = parsed(&text);
    let p = prepare_point(&s, &spec, &machine(), point(&spec, PlanKind::Bidirectional, 10.0)).unwrap();
    let (mut worst_b, mut worst_rod, mut best_paper) = (0.0f64, 0.0f64, f64::INFINITY);
    for r in 0..5 {
        let rec = run_task(&p, &spec, r).unwrap();
        let fit = |m: &str| rec.fits.iter().find(|f| f.method.name() == m).unwrap();
        let err = |f: &pcmm::sweep::FitRecord, name: &str| {
            f.error_um[f.unknowns.iter().position(|u| u == name).unwrap()]
        };
        let (paper, aware) = (fit("none"), fit("load"));
        assert!(paper.converged && aware.converged);
        assert_eq!(aware.flank_right_share, Some(1.0));
        for i in 0..3 {
            worst_b = worst_b.max(err(aware, &format!("b{i}")).abs());
            worst_rod = worst_rod.max(err(aware, &format!("l{i}")).abs());
            best_paper = best_paper.min(
                (0..3)
                    .map(|k| err(paper, &format!("l{k}")).abs())
                    .fold(0.0, f64::max),
            );
        }
        // The direction model agrees with the load model at 2 N (friction above the preload),
        // but leaves out touches with a carriage nearly at rest.
        assert_eq!(fit("direction").flank_right_share, Some(1.0));
        assert!(fit("direction").dropped > aware.dropped);
    }
    eprintln!(
        "aware: worst |b error| {worst_b:.3} µm, worst |rod error| {worst_rod:.3} µm; paper: best largest rod error {best_paper:.1} µm"
    );
    // The issue asks 0.5 µm; measured 0.04 µm, so the bound is 0.1 µm: a bug of a tenth of a
    // micrometre shows too.
    assert!(worst_b < 0.1, "{worst_b}");
    assert!(worst_rod < 1.0, "{worst_rod}");
    assert!(best_paper > 20.0, "{best_paper}");
}

const GRID: &str = "[sweep]
backlash_um = [0, 2, 5, 10, 20, 30]
friction_n = [0.5, 2.0]
plan = [\"cap\", \"full\", \"bidirectional\"]
flank_models = [\"none\", \"direction\", \"load\", \"truth\"]
repeats = 20
";

/// The final files of a sweep folder (not the records, manifest or wall times).
fn finals(dir: &Path) -> std::collections::BTreeMap<String, Vec<u8>> {
    let mut out = std::collections::BTreeMap::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        let name = p.file_name().unwrap().to_string_lossy().into_owned();
        if !["records.jsonl", "manifest.json", "timing.json"].contains(&name.as_str()) && p.is_file() {
            out.insert(name, std::fs::read(&p).unwrap());
        }
    }
    out
}

fn assert_same(a: &Path, b: &Path) {
    let (fa, fb) = (finals(a), finals(b));
    assert_eq!(fa.keys().collect::<Vec<_>>(), fb.keys().collect::<Vec<_>>());
    assert!(fa.contains_key("sweep.csv") && fa.contains_key("rod_error_vs_backlash_friction_2_N.png"));
    for (k, v) in &fa {
        assert!(
            v == &fb[k],
            "{k} differs between {} and {}",
            a.display(),
            b.display()
        );
    }
}

fn lines(path: &Path) -> usize {
    std::fs::read_to_string(path).map_or(0, |t| t.lines().count())
}

#[test]
fn resumed_threaded_and_sharded_sweeps_write_the_same_files() {
    let tmp = tempfile::tempdir().unwrap();
    let scen = tmp.path().join("study.toml");
    std::fs::write(&scen, study_with(GRID, 0.5)).unwrap();
    let sc = scen.to_str().unwrap();
    let run = |out: &Path, extra: &[&str], env: &[(&str, &str)]| {
        let mut args = vec!["sweep", sc, "--out", out.to_str().unwrap()];
        args.extend(extra);
        let o = pcmm_env(&args, &root(), env);
        assert!(o.status.success(), "{}", text(&o.stderr));
        text(&o.stdout)
    };
    let total = 6 * 2 * 3 * 20;
    // Reference: two threads, uninterrupted.
    let a = tmp.path().join("a");
    run(&a, &["--jobs", "2"], &[]);
    assert_eq!(lines(&a.join("records.jsonl")), total);
    // csv: a provenance line, the header, one row per task × case × method.
    assert_eq!(lines(&a.join("sweep.csv")), 2 + total * 2 * 4);
    // One thread: the same bytes.
    let b = tmp.path().join("b");
    run(&b, &["--jobs", "1"], &[]);
    assert_same(&a, &b);
    // Killed (SIGKILL) after some tasks, with a torn last line, then resumed.
    let c = tmp.path().join("c");
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_pcmm"))
        .args(["sweep", sc, "--out", c.to_str().unwrap(), "--jobs", "1"])
        .current_dir(root())
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let records = c.join("records.jsonl");
    let t0 = std::time::Instant::now();
    while lines(&records) < 40 && t0.elapsed().as_secs() < 60 {
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let before = lines(&records);
    assert!(
        before >= 40 && before < total,
        "killed after {before} of {total} tasks"
    );
    assert!(!c.join("summary.json").exists());
    let mut f = std::fs::OpenOptions::new().append(true).open(&records).unwrap();
    std::io::Write::write_all(&mut f, b"{\"point\":7,\"key\":\"mode=anal").unwrap();
    drop(f);
    let done = lines(&records) - 1;
    let out = run(&c, &["--jobs", "1"], &[]);
    assert!(
        out.contains(&format!("{} tasks run now, {done} found done", total - done)),
        "{out}"
    );
    assert_same(&a, &c);
    // Three shards (by flag, by Slurm's variables, by a Kubernetes index), merged.
    let d = tmp.path().join("d");
    run(&d, &["--shard", "0/3"], &[]);
    run(
        &d,
        &[],
        &[
            ("SLURM_ARRAY_TASK_ID", "2"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
            ("SLURM_ARRAY_TASK_COUNT", "3"),
        ],
    );
    run(&d, &["--shards", "3"], &[("JOB_COMPLETION_INDEX", "2")]);
    let shard = |k: usize| d.join(format!("shard-{k}-of-3"));
    assert!(!shard(0).join("summary.json").exists());
    let e = tmp.path().join("e");
    let o = pcmm(
        &[
            "merge",
            shard(0).to_str().unwrap(),
            shard(1).to_str().unwrap(),
            shard(2).to_str().unwrap(),
            "--out",
            e.to_str().unwrap(),
        ],
        &root(),
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert_same(&a, &e);
    // A missing shard is refused, naming it.
    let o = pcmm(
        &["merge", shard(0).to_str().unwrap(), shard(2).to_str().unwrap()],
        &root(),
    );
    assert!(
        !o.status.success() && text(&o.stderr).contains("shard 1/3 is missing"),
        "{}",
        text(&o.stderr)
    );
}

/// The 1-based line of the first line of `text` starting with `prefix`.
fn line_starting(text: &str, prefix: &str) -> usize {
    text.lines().position(|l| l.starts_with(prefix)).unwrap() + 1
}

#[test]
fn a_malformed_sweep_names_the_key_and_its_line() {
    for (sweep, key_line, key, what) in [
        (
            "backlash_mm = [1, 2]",
            "backlash_mm",
            "sweep.backlash_mm",
            "unknown key `backlash_mm`",
        ),
        (
            "backlash_um = []",
            "backlash_um",
            "sweep.backlash_um",
            "empty axis",
        ),
        (
            "friction_n = [\"2 N\"]",
            "friction_n",
            "sweep.friction_n[0]",
            "the unit is in the key",
        ),
        (
            "backlash_um = [0, -3]",
            "backlash_um",
            "sweep.backlash_um[1]",
            "≥ 0",
        ),
        (
            "plan = [\"spiral\"]",
            "plan",
            "sweep.plan[0]",
            "unknown plan \"spiral\"",
        ),
        (
            "cases = [\"2 spheres\"]",
            "cases",
            "sweep.cases[0]",
            "no [[case]] named \"2 spheres\"",
        ),
        (
            "clearance_um = [0, 5]",
            "clearance_um",
            "sweep.clearance_um[1]",
            "not available in analytic mode yet",
        ),
        (
            "probe_lobing_um = [1]",
            "probe_lobing_um",
            "sweep.probe_lobing_um[0]",
            "not available in analytic mode yet",
        ),
    ] {
        let t = study_with(&format!("[sweep]\nbacklash_um = [0, 10]\n{sweep}\n"), 0.5);
        // A key given twice is a TOML error; the later line wins in these cases.
        let t = if sweep.starts_with("backlash_um") {
            t.replace("backlash_um = [0, 10]\n", "")
        } else {
            t
        };
        // The [sweep] is validated with the scenario: the first error is the grid's.
        let e = parse_scenario(&t, "study.toml").unwrap_err().to_string();
        let line = line_starting(&t, key_line);
        assert!(
            e.starts_with(&format!("study.toml:{line}: key `{key}`")) && e.contains(what),
            "{sweep}: {e}"
        );
    }
    // The load model's assumed friction: a force in N, within the forces' limit.
    for (value, what) in [
        ("-1.0", "≥ 0"),
        ("\"2 N\"", "the unit is in the key"),
        ("1e9", "at most"),
    ] {
        let t = study_with(&format!("[sweep]\nassumed_friction_n = {value}\n"), 0.5);
        let e = parse_scenario(&t, "study.toml").unwrap_err().to_string();
        let line = line_starting(&t, "assumed_friction_n");
        assert!(
            e.starts_with(&format!("study.toml:{line}: key `sweep.assumed_friction_n`")) && e.contains(what),
            "{value}: {e}"
        );
    }
    // Backlash unknowns belong to the sweep's flank models, not to a case.
    let t = study_with("", 0.5).replace("unknowns = [\"l0\", \"l1\"", "unknowns = [\"b0\", \"l1\"");
    let e = parse_scenario(&t, "study.toml").unwrap_err().to_string();
    assert!(
        e.contains("case[0].unknowns[0]") && e.contains("flank_models"),
        "{e}"
    );
}

/// `declared` with every guide's friction `f` (N).
fn declared_with(declared: &pcmm::mechanism::MassModel, f: f64) -> pcmm::mechanism::MassModel {
    pcmm::mechanism::MassModel {
        guide_friction: [f; 3],
        ..declared.clone()
    }
}

/// Issue 17.4: the load model is given what a user knows (the URDF's declared masses and
/// guide friction, or the `[sweep] assumed_friction_n`), never the machine's true friction,
/// which a grid point or `[twin.friction_n]` sets; and the data-sheet trigger force only in
/// analytic mode, whose machine decides its flanks with it (on the twin a carriage cannot cross
/// its dead band during the pre-travel).
#[test]
fn the_load_model_knows_the_declared_machine_not_the_true_one() {
    let m = machine();
    let declared = m.mass_model(pcmm::twin::TwinConfig::default().gravity).unwrap();
    assert_eq!(declared.guide_friction, [2.0; 3]);
    for (mode, assumed, expected) in [
        ("analytic", "", 2.0),
        ("analytic", "assumed_friction_n = 0.5\n", 0.5),
        ("physics", "", 2.0),
        ("physics", "assumed_friction_n = 0.5\n", 0.5),
    ] {
        let (s, spec) = parsed(&study_with(
            &format!("[sweep]\nmode = [\"{mode}\"]\nbacklash_um = [10]\nfriction_n = [5.0]\n{assumed}"),
            0.5,
        ));
        let p = prepare_point(&s, &spec, &m, spec.full.points()[0]).unwrap();
        // The true machine has the grid point's 5 N ...
        let (truth, width) = pcmm::source::machine_physics(&p.scenario, &m, spec.trigger).unwrap();
        assert_eq!(truth.mass.guide_friction, [5.0; 3]);
        assert_eq!(width, [10.0 * 1e-6; 3]);
        // ... the load model the declared or assumed friction and the declared masses.
        assert_eq!(
            p.predictor.mass,
            declared_with(&declared, expected),
            "{mode} {assumed}"
        );
        if mode == "analytic" {
            assert_eq!(p.predictor.trigger, spec.trigger);
        } else {
            assert_eq!(p.predictor.trigger.lateral, 0.0);
            assert_eq!(p.predictor.trigger.axial, 0.0);
        }
    }
}

/// Issue 17 review: a sweep without a `friction_n` axis wrote the URDF's friction over the
/// scenario's `[twin.friction_n]`; and what the load model was told appeared nowhere in the
/// outputs. Now the base scenario's friction is the grid's, and summary.md and summary.json say
/// which friction the load model assumed.
#[test]
fn a_sweep_keeps_the_scenarios_friction_and_says_what_the_load_model_assumed() {
    let tmp = tempfile::tempdir().unwrap();
    let twin = "[twin.friction_n]\naxis_0_guide = 0.5\naxis_1_guide = 0.5\naxis_2_guide = 0.5\n\n";
    let sweep = "[sweep]\nmode = [\"analytic\"]\nbacklash_um = [10]\nrepeats = 2\nplan = [\"cap\"]\ncases = [\"4 spheres\"]\nflank_models = [\"load\"]\n";
    for (assumed, line) in [
        ("", "the URDF's declared guide friction, 2 N"),
        (
            "assumed_friction_n = 0.5\n",
            "an assumed guide friction of 0.5 N (`assumed_friction_n`)",
        ),
    ] {
        let scen =
            study_with(&format!("{sweep}{assumed}"), 0.5).replace("[sweep]", &format!("{twin}[sweep]"));
        let dir = tmp
            .path()
            .join(if assumed.is_empty() { "urdf" } else { "assumed" });
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("s.toml"), &scen).unwrap();
        let out = pcmm(&["sweep", "s.toml", "--out", "out"], &dir);
        assert!(out.status.success(), "{}", text(&out.stderr));
        let md = std::fs::read_to_string(dir.join("out/summary.md")).unwrap();
        assert!(md.contains(line), "{md}");
        let json: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("out/summary.json")).unwrap()).unwrap();
        let expected = if assumed.is_empty() { 2.0 } else { 0.5 };
        assert_eq!(
            json["load_model"]["assumed_friction_n"],
            serde_json::json!(expected)
        );
        // The machine has the scenario's 0.5 N, not the URDF's 2 N.
        let key = json["points"][0]["point"]["key"]
            .as_str()
            .unwrap_or_default()
            .to_string();
        assert!(key.contains("friction_n=0.5 "), "{key}");
        // Told the truth, the load model names every flank; told the URDF's 2 N, not.
        let share = json["points"][0]["flank_right_share"].as_f64().unwrap();
        if assumed.is_empty() {
            assert!(share < 0.9, "{share}");
        } else {
            assert_eq!(share, 1.0);
        }
    }
}

/// The figures the README quotes from `scenarios/backlash_study_analytic.toml` (the whole grid,
/// ~2 s): what a wrong friction assumption costs the load model (0.5 N true, the URDF's 2 N
/// assumed) and that on the 2 N machine its aware fit gives back the backlash-free accuracy.
#[test]
fn the_analytic_study_shows_what_a_wrong_friction_assumption_costs() {
    let tmp = tempfile::tempdir().unwrap();
    let out = pcmm(
        &[
            "sweep",
            &shipped("backlash_study_analytic.toml").display().to_string(),
            "--out",
            "s",
        ],
        tmp.path(),
    );
    assert!(out.status.success(), "{}", text(&out.stderr));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(tmp.path().join("s/summary.json")).unwrap()).unwrap();
    let at = |friction: f64, backlash: f64, plan: &str, method: &str| {
        json["points"]
            .as_array()
            .unwrap()
            .iter()
            .find(|p| {
                p["point"]["friction_n"] == serde_json::json!(friction)
                    && p["point"]["backlash_um"][0] == serde_json::json!(backlash)
                    && p["point"]["plan"] == plan
                    && p["case"] == "4 spheres"
                    && p["method"] == method
            })
            .unwrap_or_else(|| panic!("{friction} N, {backlash} µm, {plan}, {method}"))
            .clone()
    };
    let rod = |p: &serde_json::Value| p["rod_error_um"]["mean"].as_f64().unwrap();
    for plan in ["cap", "full", "bidirectional"] {
        // 0.5 N true, 2 N assumed: 54-74 % of the flanks right, 53-66 µm at 10 µm,
        // 157-198 µm at 30 µm (README).
        let wrong = at(0.5, 10.0, plan, "load");
        let share = wrong["flank_right_share"].as_f64().unwrap();
        assert!((0.54..0.74).contains(&share), "{plan}: {share}");
        assert!((52.0..67.0).contains(&rod(&wrong)), "{plan}: {}", rod(&wrong));
        assert!(
            (156.0..199.0).contains(&rod(&at(0.5, 30.0, plan, "load"))),
            "{plan}"
        );
        // 2 N, as assumed: every flank right, and within 5 µm of the backlash-free paper fit
        // at 10 and 30 µm (13.2/5.8/9.3 against 9.9/3.8/8.9 µm).
        let free = rod(&at(2.0, 0.0, plan, "none"));
        for b in [10.0, 30.0] {
            let right = at(2.0, b, plan, "load");
            assert!(right["flank_right_share"].as_f64().unwrap() > 0.98, "{plan} {b}");
            assert!(
                (rod(&right) - free).abs() < 5.0,
                "{plan} {b}: {} against {free}",
                rod(&right)
            );
        }
    }
}

/// Issue 19.2: the sweep's repeats had no bound (10⁸ passed `check`, then `sweep` aborted on
/// a 4 GiB allocation), nor had the grid. The same limits as the scenario's, and one on the
/// grid and on its tasks, all named with the key and its line.
#[test]
fn sweep_sizes_are_bounded_where_written() {
    use pcmm::scenario::limits::{MAX_REPEATS, MAX_SWEEP_POINTS, MAX_SWEEP_TASKS};
    let wide: Vec<String> = (0..1000).map(|i| i.to_string()).collect();
    let wide = wide.join(", ");
    for (sweep, key_line, key, what) in [
        (
            "[sweep]\nrepeats = 100000000\n".to_string(),
            "repeats",
            "sweep.repeats".to_string(),
            format!("at most {MAX_REPEATS}"),
        ),
        (
            format!(
                "[sweep]\nbacklash_um = [0]\n[sweep.quick]\nrepeats = {}\n",
                MAX_REPEATS + 1
            ),
            "repeats",
            "sweep.quick.repeats".to_string(),
            format!("at most {MAX_REPEATS}"),
        ),
        (
            format!("[sweep]\nbacklash_um = [{wide}]\nfriction_n = [{wide}]\n"),
            "[sweep]",
            "sweep".to_string(),
            format!("at most {MAX_SWEEP_POINTS} grid points"),
        ),
        (
            format!("[sweep]\nrepeats = {MAX_REPEATS}\nbacklash_um = [{wide}]\n"),
            "[sweep]",
            "sweep".to_string(),
            format!("at most {MAX_SWEEP_TASKS} tasks"),
        ),
    ] {
        let t = study_with(&sweep, 0.5);
        let e = parse_scenario(&t, "study.toml").unwrap_err().to_string();
        // The key as written in the [sweep] tables (the top level has a `repeats` too).
        let from = line_starting(&t, "[sweep]");
        let line = from
            + t.lines()
                .skip(from)
                .position(|l| l.starts_with(key_line))
                .map_or(0, |k| k + 1);
        assert!(
            e.starts_with(&format!("study.toml:{line}: key `{key}`")) && e.contains(&what),
            "{key}: {e}"
        );
    }
    // At the bounds, accepted.
    let t = study_with(
        &format!("[sweep]\nrepeats = {MAX_REPEATS}\nbacklash_um = [0, 1]\n"),
        0.5,
    );
    assert_eq!(parsed(&t).1.full.repeats, MAX_REPEATS);
}

/// Issue 19.3: `--jobs 100000` ran past 120 s on a 0.1 s sweep and `--jobs 0` was silently
/// the default. Both refused, before anything runs, with the bound.
#[test]
fn worker_threads_are_bounded() {
    use pcmm::scenario::limits::MAX_JOBS;
    let tmp = tempfile::tempdir().unwrap();
    let scen = tmp.path().join("study.toml");
    std::fs::write(&scen, study_with("[sweep]\nrepeats = 1\n", 0.5)).unwrap();
    let sc = scen.to_str().unwrap();
    let out = tmp.path().join("o");
    for jobs in ["0".to_string(), (MAX_JOBS + 1).to_string(), "100000".into()] {
        let o = pcmm(
            &["sweep", sc, "--out", out.to_str().unwrap(), "--jobs", &jobs],
            &root(),
        );
        let e = text(&o.stderr);
        assert!(!o.status.success(), "--jobs {jobs} accepted");
        assert!(
            e.contains("--jobs") && e.contains(&format!("1..={MAX_JOBS}")),
            "{jobs}: {e}"
        );
        assert!(!out.exists(), "--jobs {jobs} wrote {}", out.display());
    }
    // The library refuses the same.
    for jobs in [0, MAX_JOBS + 1] {
        let opts = pcmm::sweep::SweepOptions {
            scenario: scen.clone(),
            out: out.clone(),
            jobs: Some(jobs),
            quick: false,
            shard: pcmm::sweep::Shard::WHOLE,
        };
        let e = pcmm::sweep::run_sweep(&opts, &()).unwrap_err().to_string();
        assert!(e.contains(&format!("1..={MAX_JOBS}")), "{jobs}: {e}");
        assert!(!out.exists());
    }
    // At the bound, it runs.
    let o = pcmm(
        &[
            "sweep",
            sc,
            "--out",
            out.to_str().unwrap(),
            "--jobs",
            &MAX_JOBS.to_string(),
        ],
        &root(),
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
}

/// Issue 19.4: with `load_margin_n = 2.0` the load model drops every touch and no fit runs;
/// summary.json said 0.0 µm for every error and summary.md "rank-deficient". A figure over
/// nothing is absent (null, "—") and the summary says why; the fits that did run keep theirs.
#[test]
fn figures_over_no_fit_are_absent_and_say_why() {
    let tmp = tempfile::tempdir().unwrap();
    let scen = tmp.path().join("study.toml");
    let sweep = "[sweep]\nbacklash_um = [10]\nfriction_n = [2.0]\nflank_models = [\"none\", \"load\"]\n\
                 load_margin_n = 2.0\nrepeats = 2\ncases = [\"4 spheres\"]\n";
    std::fs::write(&scen, study_with(sweep, 0.5)).unwrap();
    let out = tmp.path().join("o");
    let o = pcmm(
        &["sweep", scen.to_str().unwrap(), "--out", out.to_str().unwrap()],
        &root(),
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let points = j["points"].as_array().unwrap();
    assert_eq!(points.len(), 2);
    let (paper, load) = (&points[0], &points[1]);
    assert_eq!(load["method"], "load");
    assert_eq!(load["converged_share"], 0.0);
    assert!(
        load["no_fit"]
            .as_str()
            .is_some_and(|w| w.contains("too_few_touches") && w.contains("2 of 2")),
        "{load}"
    );
    for (name, p) in load["params"].as_object().unwrap() {
        for k in ["mean_error_um", "std_error_um", "max_abs_error_um"] {
            assert!(p[k].is_null(), "{name}.{k}: {p}");
        }
    }
    // The paper's fit ran on the same touches: its figures are there, and no reason.
    assert_eq!(paper["converged_share"], 1.0);
    assert!(paper.get("no_fit").is_none(), "{paper}");
    assert!(paper["params"]["l0"]["mean_error_um"].is_f64(), "{paper}");
    let md = std::fs::read_to_string(out.join("summary.md")).unwrap();
    let row = md.lines().find(|l| l.contains("| load |")).unwrap();
    assert!(
        !row.contains("rank-deficient") && row.contains("no fit: too_few_touches"),
        "{row}"
    );
    assert!(!row.contains("0.00"), "{row}");
}

/// Issue 19.5: the sweep's axes took 1e300 (printed as `inf`) and `trigger_force_n = [0, 0]`,
/// which `[twin]` and `[probe]` refuse; duplicate values made duplicate grid rows. One set of
/// limits for a value wherever it is written, and each axis value once.
#[test]
fn sweep_values_have_the_limits_of_the_same_values_elsewhere() {
    use pcmm::scenario::limits::{MAX_FORCE_N, MAX_PLAY_UM};
    for (sweep, key, what) in [
        (
            "backlash_um = [0, 1e300]",
            "sweep.backlash_um[1]",
            format!("at most {MAX_PLAY_UM}"),
        ),
        (
            "backlash_um = [[0, 1e300, 0]]",
            "sweep.backlash_um[0]",
            format!("at most {MAX_PLAY_UM}"),
        ),
        (
            "mode = [\"physics\"]\nclearance_um = [1e300]",
            "sweep.clearance_um[0]",
            format!("at most {MAX_PLAY_UM}"),
        ),
        (
            "friction_n = [1e300]",
            "sweep.friction_n[0]",
            format!("at most {MAX_FORCE_N}"),
        ),
        (
            "mode = [\"physics\"]\nprobe_lobing_um = [1e6]",
            "sweep.probe_lobing_um[0]",
            "at most 1000".into(),
        ),
        (
            "mode = [\"physics\"]\nprobe_repeatability_um = [1e6]",
            "sweep.probe_repeatability_um[0]",
            "at most 1000".into(),
        ),
        (
            "trigger_force_n = [0, 0]",
            "sweep.trigger_force_n[0]",
            "[0.01, 10] N".into(),
        ),
        (
            "trigger_force_n = [0.05, 1e300]",
            "sweep.trigger_force_n[1]",
            "[0.01, 10] N".into(),
        ),
        (
            "load_margin_n = 1e300",
            "sweep.load_margin_n",
            format!("at most {MAX_FORCE_N}"),
        ),
        (
            "backlash_um = [10, 10]",
            "sweep.backlash_um[1]",
            "listed twice".into(),
        ),
        (
            "backlash_um = [0.0, -0.0]",
            "sweep.backlash_um[1]",
            "listed twice".into(),
        ),
        (
            "backlash_um = [[1, 2, 3], [1, 2, 3]]",
            "sweep.backlash_um[1]",
            "listed twice".into(),
        ),
        (
            "backlash_um = [5, [5, 5, 5]]",
            "sweep.backlash_um[1]",
            "listed twice".into(),
        ),
        (
            "mode = [\"analytic\", \"analytic\"]",
            "sweep.mode[1]",
            "listed twice".into(),
        ),
        (
            "plan = [\"cap\", \"full\", \"cap\"]",
            "sweep.plan[2]",
            "listed twice".into(),
        ),
        (
            "friction_n = [2, 2.0]",
            "sweep.friction_n[1]",
            "listed twice".into(),
        ),
        // Apart by less than the grid point's key shows (1e-6 µm): one key for two points.
        (
            "mode = [\"physics\"]\nclearance_um = [0, 1e-7]",
            "sweep.clearance_um[1]",
            "listed twice".into(),
        ),
        (
            "backlash_um = [[1, 2, 3], [1, 2, 3.0000000001]]",
            "sweep.backlash_um[1]",
            "listed twice".into(),
        ),
    ] {
        let t = study_with(&format!("[sweep]\n{sweep}\n"), 0.5);
        let e = parse_scenario(&t, "study.toml").unwrap_err().to_string();
        let last_key = sweep.lines().last().unwrap().split(' ').next().unwrap();
        let line = line_starting(&t, last_key);
        assert!(
            e.starts_with(&format!("study.toml:{line}: key `{key}`")) && e.contains(&what),
            "{sweep}: {e}"
        );
    }
    // Each bound is a value of its own: accepted.
    let t = study_with(
        &format!(
            "[sweep]\nbacklash_um = [0, {MAX_PLAY_UM}]\nfriction_n = [0, {MAX_FORCE_N}]\ntrigger_force_n = [0.01, 10]\n"
        ),
        0.5,
    );
    assert_eq!(parsed(&t).1.full.points().len(), 4);
}
