//! The lab day in a sweep: every fit identified with the stylus qualified on the reference
//! sphere (and requalified through its own models), its ISO 10360-5 figures; against the
//! runner's lab day on the same scenario and seed, and against the unqualified sweep.

use pcmm::scenario::{Scenario, parse_scenario};
use pcmm::sweep::{PreparedPoint, SweepSpec, TaskRecord, parse_sweep, prepare_point, run_task};

use crate::harness::{pcmm, root, shipped, text};

/// `scenarios/acceptance.toml` in `mode`, its `[sweep]` being `sweep` (instead of its own).
fn lab_day(mode: &str, sweep: &str) -> String {
    let t = std::fs::read_to_string(shipped("acceptance.toml")).unwrap();
    let t = &t[..t.find("\n[sweep]").expect("the shipped [sweep]")];
    t.replace("mode = \"physics\"", &format!("mode = \"{mode}\"")) + "\n" + sweep
}

/// `text` without its `[qualification]` and `[acceptance]` sections (the spheres stay).
fn unqualified(text: &str) -> String {
    let a = text.find("[qualification]").unwrap();
    let b = text.find("[plan]").unwrap();
    format!("{}{}", &text[..a], &text[b..])
}

fn parsed(text: &str) -> (Scenario, SweepSpec) {
    let s = parse_scenario(text, "lab_sweep.toml").unwrap_or_else(|e| panic!("{e}"));
    let spec = parse_sweep(text, "lab_sweep.toml", &s).unwrap().unwrap();
    (s, spec)
}

fn machine() -> pcmm::mechanism::Mechanism {
    pcmm::mechanism::standard::pcmm(&pcmm::mechanism::standard::StandardGeometry::default()).unwrap()
}

fn prepared(text: &str) -> (Scenario, SweepSpec, PreparedPoint) {
    let (s, spec) = parsed(text);
    let p = prepare_point(&s, &spec, &machine(), spec.full.points()[0]).unwrap_or_else(|e| panic!("{e}"));
    (s, spec, p)
}

fn task(text: &str, repeat: usize) -> TaskRecord {
    let (_, spec, p) = prepared(text);
    run_task(&p, &spec, repeat).unwrap_or_else(|e| panic!("{e}"))
}

const ANALYTIC_GRID: &str = "
[sweep]
mode = [\"analytic\"]
backlash_um = [0]
plan = [\"cap\"]
flank_models = [\"none\", \"direction\"]
repeats = 2
";

#[test]
fn an_analytic_sweep_qualifies_as_pcmm_run_does() {
    let text = lab_day("analytic", ANALYTIC_GRID);
    let (s, _) = parsed(&text);
    // What `pcmm run` gives for the same scenario and seed (repeat 0, kept in full).
    let run = pcmm::run::run(&s, &mut ());
    let lab = run.lab.as_ref().expect("a lab day");
    let radii = &lab.requalified.iter().find(|(c, _)| c == "4 spheres").unwrap().1;
    assert_eq!(radii.len(), 2, "requalify = 2");
    let case = &run.cases[0];
    assert!(case.identification.converged());
    let rec = task(&text, 0);
    let paper = &rec.fits[0];
    assert_eq!(paper.method.name(), "none");
    // At zero backlash the analytic machine is the paper's simulation bit for bit, so the
    // sweep's paper fit is the run's: the radius the last identification used, the rods.
    assert_eq!(paper.r_eff_mm, Some(radii[1] * 1e3));
    for (i, rod) in ["l0", "l1", "l2"].iter().enumerate() {
        let k = paper.unknowns.iter().position(|u| u == rod).unwrap();
        let run_err = (case.identification.estimate[k] - s.truth.rod[i]) * 1e6;
        assert_eq!(paper.error_um[k], run_err, "{rod}");
    }
    // The probing test through the case's model and through the nominal one.
    let through = |name: &str| {
        let m = lab.models.iter().find(|m| m.model == name).unwrap();
        m.probing.as_ref().unwrap().as_ref().unwrap().clone()
    };
    let after = through("4 spheres");
    assert_eq!(paper.p_form_um, Some(after.form_m * 1e6));
    assert_eq!(paper.p_size_um, Some(after.size_m * 1e6));
    let before = through(pcmm::lab::LAB_NOMINAL_MODEL);
    let nominal = rec.nominal_lab.as_ref().expect("the nominal model's figures");
    assert_eq!(nominal.p_form_um, Some(before.form_m * 1e6));
    // Through the uncalibrated model the sphere is tens of µm out of round (docs/lab.md).
    assert!(nominal.p_form_um.unwrap() > 10.0, "{nominal:?}");
    assert!(paper.p_form_um.unwrap() < 0.1, "{paper:?}");
    // The aware fit requalifies through its own models: a radius of its own.
    let aware = &rec.fits[1];
    assert!(aware.r_eff_mm.is_some() && aware.p_form_um.is_some(), "{aware:?}");

    // Unqualified (the same spheres, without the two sections): the nominal ball, no lab
    // figures, and other rods.
    let plain = task(&unqualified(&text), 0);
    let p0 = &plain.fits[0];
    assert_eq!((p0.r_eff_mm, p0.p_form_um, p0.p_size_um), (None, None, None));
    assert!(plain.nominal_lab.is_none());
    assert_ne!(p0.error_um, paper.error_um);
    // Without the rounds the radius qualified through the nominal model (~1.3 µm short)
    // moves the rods by ~12x that: the rounds are what takes it out.
    let once = task(&text.replace("requalify = 2", "requalify = 0"), 0);
    let rods = |f: &pcmm::sweep::FitRecord| f.error_um[..3].to_vec();
    let moved = rods(&once.fits[0])
        .iter()
        .zip(rods(paper))
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    // The analytic touches here are exact (no [noise]): unqualified the rods come out exact,
    // qualified through the nominal model alone they are off by the radius it reads (the
    // nominal model's scale error), and the two rounds take that out again.
    assert!(rods(p0).iter().all(|e| e.abs() < 1e-6), "{:?}", rods(p0));
    assert!(moved > 1.0, "rods moved by {moved} µm");
    assert!(rods(paper).iter().all(|e| e.abs() < 0.05), "{:?}", rods(paper));
    assert!(once.fits[0].r_eff_mm.unwrap() < radii[1] * 1e3 - 1e-4);
}

/// The value of `column` in the csv row of `point`, `repeat`, `method`.
fn csv_value(csv: &str, column: &str, point: usize, repeat: usize, method: &str) -> String {
    let mut lines = csv.lines().skip(1);
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let at = |c: &str| {
        head.iter()
            .position(|h| *h == c)
            .unwrap_or_else(|| panic!("no {c}"))
    };
    for l in lines {
        let cells: Vec<&str> = l.split(',').collect();
        if cells[at("point")] == point.to_string()
            && cells[at("repeat")] == repeat.to_string()
            && cells[at("method")] == method
        {
            return cells[at(column)].to_string();
        }
    }
    panic!("no row {point}/{repeat}/{method}")
}

/// `pcmm sweep` of the scenario text `body` (written as `<name>.toml` in `dir`), its output
/// directory `dir/<name>`.
fn sweep_dir(dir: &std::path::Path, body: &str, name: &str) -> std::path::PathBuf {
    let scen = dir.join(format!("{name}.toml"));
    std::fs::write(&scen, body).unwrap();
    let out = dir.join(name);
    let (sc, o) = (scen.to_str().unwrap(), out.to_str().unwrap());
    let o = pcmm(&["sweep", sc, "--out", o, "--jobs", "2"], &root());
    assert!(o.status.success(), "{}", text(&o.stderr));
    out
}

#[test]
fn the_sweeps_files_carry_the_lab_day_and_only_with_one() {
    let tmp = tempfile::tempdir().unwrap();
    let grid = ANALYTIC_GRID.replace("backlash_um = [0]", "backlash_um = [0, 5]");
    let scen_text = lab_day("analytic", &grid);
    let run_dir = |body: &str, name: &str| sweep_dir(tmp.path(), body, name);
    let out = run_dir(&scen_text, "lab");
    let csv = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    let rec = task(&scen_text, 1);
    // The records go through JSON: the same to the last digit or two.
    let close = |a: f64, b: Option<f64>| (a - b.unwrap()).abs() <= 1e-14 * a.abs();
    let r_eff: f64 = csv_value(&csv, "r_eff_mm", 0, 1, "none").parse().unwrap();
    assert!(
        close(r_eff, rec.fits[0].r_eff_mm),
        "{r_eff} {:?}",
        rec.fits[0].r_eff_mm
    );
    let p_form: f64 = csv_value(&csv, "nominal_p_form_um", 0, 1, "direction")
        .parse()
        .unwrap();
    let nominal = rec.nominal_lab.unwrap().p_form_um;
    assert!(close(p_form, nominal), "{p_form} {nominal:?}");
    let md = std::fs::read_to_string(out.join("summary.md")).unwrap();
    assert!(md.contains("| r_eff mm | P_Form µm | P_Size µm |"), "{md}");
    assert!(
        md.contains("Through the nominal model (before calibration)"),
        "{md}"
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(json["lab_day"]["requalify"], 2);
    assert!(json["points"][0]["lab"]["p_form_um"]["mean"].is_f64());
    for ext in ["svg", "png"] {
        assert!(out.join(format!("p_form_vs_backlash.{ext}")).is_file());
    }
    // Without the sections: no lab column, key or plot.
    let plain = run_dir(&unqualified(&scen_text), "plain");
    let csv = std::fs::read_to_string(plain.join("sweep.csv")).unwrap();
    assert!(!csv.contains("r_eff") && !csv.contains("p_form"));
    let md = std::fs::read_to_string(plain.join("summary.md")).unwrap();
    assert!(!md.contains("r_eff") && !md.contains("Lab day"));
    assert!(!plain.join("p_form_vs_backlash.svg").exists());
}

/// A physics grid point of the lab day with a soft stylus: ~20 µm of pre-travel.
const PHYSICS_GRID: &str = "
[sweep]
mode = [\"physics\"]
backlash_um = [0]
plan = [\"cap\"]
flank_models = [\"none\"]
repeats = 1
";

#[test]
fn on_the_twin_the_qualified_fit_takes_the_pretravel_out_of_the_rods() {
    let soft = "[probe]\nball_diameter_mm = 2.0\nstiffness_lateral_n_per_mm = 3.0\n\
                stiffness_axial_n_per_mm = 30.0\nlobing_um = 0.0\n";
    // Without the length test (not what this checks, and ~1.5 min of the twin).
    let text = lab_day("physics", PHYSICS_GRID)
        .replace("[probe]\nball_diameter_mm = 2.0\n", soft)
        .replace("mpe_e_um = [5.0, 150.0]\n", "");
    let rod_error = |f: &pcmm::sweep::FitRecord| f.error_um[..3].iter().fold(0.0f64, |m, e| m.max(e.abs()));
    let qualified = task(&text, 0);
    let plain = task(&unqualified(&text), 0);
    let (q, p) = (&qualified.fits[0], &plain.fits[0]);
    assert!(q.converged && p.converged);
    // The soft stylus triggers ~20 µm into the sphere: r_eff is that much under the ball's
    // 1 mm, and the unqualified fit carries it into the rods.
    let r_eff = q.r_eff_mm.unwrap();
    assert!((0.970..0.995).contains(&r_eff), "r_eff {r_eff} mm");
    let (eq, ep) = (rod_error(q), rod_error(p));
    eprintln!("soft stylus: r_eff {r_eff} mm; rod error qualified {eq:.2} µm, unqualified {ep:.2} µm");
    assert!(eq < ep / 3.0, "rods: qualified {eq} µm, unqualified {ep} µm");
}

/// E0 and the largest ball-bar |E| of model `name` in a run's lab day.
fn run_lengths(lab: &pcmm::lab::LabOutcome, name: &str) -> (f64, f64, usize) {
    let m = lab.models.iter().find(|m| m.model == name).unwrap();
    let l = m.lengths.as_ref().expect("a length test").as_ref().unwrap();
    (
        l.report.e0_max_m * 1e6,
        l.ball_bar_e_max_m.unwrap() * 1e6,
        l.report.results.len(),
    )
}

#[test]
fn an_analytic_sweep_measures_e0_as_pcmm_run_does() {
    let text = lab_day("analytic", ANALYTIC_GRID);
    let (s, _) = parsed(&text);
    let run = pcmm::run::run(&s, &mut ());
    let lab = run.lab.as_ref().expect("a lab day");
    let rec = task(&text, 0);
    // Repeat 0 of the sweep is repeat 0 of the run: the same readings (the same random
    // stream) through the same models, the probe qualified through each.
    let (e0, bar, n) = run_lengths(lab, "4 spheres");
    let paper = &rec.fits[0];
    assert_eq!(paper.e0_um, Some(e0));
    assert_eq!(paper.ball_bar_e_um, Some(bar));
    let (e0_nominal, bar_nominal, _) = run_lengths(lab, pcmm::lab::LAB_NOMINAL_MODEL);
    let nominal = rec.nominal_lab.as_ref().unwrap();
    assert_eq!(nominal.e0_um, Some(e0_nominal));
    assert_eq!(nominal.ball_bar_e_um, Some(bar_nominal));
    // The analytic machine reaches every line: all 7 × 5 × 3 gauges.
    assert_eq!(nominal.gauges_measured, Some([n, 105]));
    assert_eq!(n, 105);
    // Uncalibrated, the ~1 mm of Δq shows as hundreds of µm; calibrated, within the MPE
    // (5 µm + L/150 at ≥ 30 mm: ≥ 5.2 µm).
    assert!(e0_nominal > 100.0, "E0 before {e0_nominal} µm");
    assert!(e0 < 5.2, "E0 after {e0} µm");
    // The aware fit has its own model, so its own E0.
    let aware = &rec.fits[1];
    assert!(aware.e0_um.is_some_and(|e| e < 5.2 && e != e0), "{aware:?}");
    // With encoder noise each repeat draws its own gauge readings (without, they are exact).
    let noisy = format!("{text}\n[noise]\nq_sigma_um = 0.5\n");
    let (r0, r1) = (task(&noisy, 0), task(&noisy, 1));
    let nominal_e0 = |r: &TaskRecord| r.nominal_lab.as_ref().unwrap().e0_um.unwrap();
    assert_ne!(nominal_e0(&r0), nominal_e0(&r1));
    // Without mpe_e_um: no length test, no E0.
    let none = task(&text.replace("mpe_e_um = [5.0, 150.0]\n", ""), 0);
    assert_eq!((none.fits[0].e0_um, none.fits[0].ball_bar_e_um), (None, None));
    assert_eq!(none.nominal_lab.as_ref().unwrap().gauges_measured, None);
}

#[test]
fn the_sweeps_files_carry_e0_with_a_length_test_only() {
    let tmp = tempfile::tempdir().unwrap();
    let grid = ANALYTIC_GRID.replace("backlash_um = [0]", "backlash_um = [0, 5]");
    let scen_text = lab_day("analytic", &grid);
    let run_dir = |body: &str, name: &str| sweep_dir(tmp.path(), body, name);
    let out = run_dir(&scen_text, "lengths");
    let csv = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    let rec = task(&scen_text, 1);
    let cell = |c: &str, method: &str| -> f64 { csv_value(&csv, c, 0, 1, method).parse().unwrap() };
    let close = |a: f64, b: Option<f64>| (a - b.unwrap()).abs() <= 1e-14 * a.abs();
    assert!(close(cell("e0_um", "none"), rec.fits[0].e0_um));
    assert!(close(
        cell("ball_bar_e_um", "direction"),
        rec.fits[1].ball_bar_e_um
    ));
    let nominal = rec.nominal_lab.as_ref().unwrap();
    assert!(close(cell("nominal_e0_um", "none"), nominal.e0_um));
    let md = std::fs::read_to_string(out.join("summary.md")).unwrap();
    assert!(md.contains("| P_Size µm | E0 µm | ball bar µm |"), "{md}");
    assert!(md.contains("MPE_E = 5 µm + L/150"), "{md}");
    assert!(md.contains("105.0 of 105"), "{md}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(json["lab_day"]["mpe_e_um"], serde_json::json!([5.0, 150.0]));
    let point = &json["points"][0]["lab"];
    assert!(point["e0_um"]["mean"].as_f64().unwrap() < 5.2, "{point}");
    assert!(
        point["nominal_model"]["e0_um"]["mean"].as_f64().unwrap() > 100.0,
        "{point}"
    );
    assert_eq!(point["nominal_model"]["gauges_planned"], 105);
    for ext in ["svg", "png"] {
        assert!(out.join(format!("e0_vs_backlash.{ext}")).is_file());
    }
    // The same lab day without mpe_e_um: P_Form, but no E0 column, key or plot.
    let plain = run_dir(&scen_text.replace("mpe_e_um = [5.0, 150.0]\n", ""), "plain");
    let csv = std::fs::read_to_string(plain.join("sweep.csv")).unwrap();
    assert!(csv.contains("p_form_um") && !csv.contains("e0_um") && !csv.contains("ball_bar"));
    let md = std::fs::read_to_string(plain.join("summary.md")).unwrap();
    assert!(!md.contains("E0") && !md.contains("gauges measured"), "{md}");
    assert!(!plain.join("e0_vs_backlash.svg").exists());
}

#[test]
fn on_the_twin_a_sweep_task_probes_the_length_test_through_repeat_0s_fit() {
    // Repeat 1 first, on a fresh point: its moves are planned through repeat 0's first
    // accepted fit (fitted again here), as `pcmm run` plans every repeat's; repeat 0 then finds
    // that length test in the source's cache.
    // The URDF's TP20 scatter (a grid point given straight to `prepare_point` has none unless
    // the grid says so: `pcmm sweep` fills the URDF's in).
    let grid = PHYSICS_GRID.replace("repeats = 1", "repeats = 2\nprobe_repeatability_um = [0.175]");
    let text = lab_day("physics", &grid);
    let (_, spec, p) = prepared(&text);
    let r1 = run_task(&p, &spec, 1).unwrap_or_else(|e| panic!("{e}"));
    let r0 = run_task(&p, &spec, 0).unwrap_or_else(|e| panic!("{e}"));
    for r in [&r0, &r1] {
        let nominal = r.nominal_lab.as_ref().unwrap();
        let fit = &r.fits[0];
        assert!(fit.converged, "{fit:?}");
        // The lines the hanging stylus reaches on the twin: x and y, 5 lengths × 3
        // repetitions each (docs/lab.md "ISO 10360-2").
        assert_eq!(nominal.gauges_measured, Some([30, 105]), "{nominal:?}");
        // Before: the ~1 mm of Δq; after: within MPE_E at the shortest length (5.2 µm).
        assert!(nominal.e0_um.unwrap() > 100.0, "{nominal:?}");
        assert!(nominal.ball_bar_e_um.unwrap() > 100.0, "{nominal:?}");
        assert!(fit.e0_um.unwrap() < 5.2, "{fit:?}");
        assert!(fit.ball_bar_e_um.unwrap() < 5.2, "{fit:?}");
    }
    // The same twin run, re-latched: the repeats differ by the probe's scatter (σ 0.175 µm
    // per touch) only.
    let (a, b) = (r0.fits[0].e0_um.unwrap(), r1.fits[0].e0_um.unwrap());
    assert!(a != b && (a - b).abs() < 2.0, "E0 {a} / {b} µm");
}

/// A backlash-aware fit reads the lab day's tests as a controller with backlash compensation
/// does (each reading's flanks predicted, the identified widths applied): on the analytic
/// machine with 10 µm of backlash, whose load model knows its physics, the aware fits take E0
/// and P_Form back to the backlash-free machine's (0.02 µm E0 after the paper's fit at 0 µm),
/// where the paper's fit, without widths to apply, leaves E0 at tens of µm (measured 39.8 µm,
/// P_Form 16.5 µm).
#[test]
fn an_aware_fit_compensates_the_acceptance_readings() {
    let grid = "
[sweep]
mode = [\"analytic\"]
backlash_um = [10]
friction_n = [2.0]
plan = [\"cap\"]
flank_models = [\"none\", \"load\", \"truth\"]
trigger_force_n = [0.055, 0.65]
load_margin_n = 0.2
repeats = 1
";
    let rec = task(&lab_day("analytic", grid), 0);
    let figure = |k: usize| {
        let f = &rec.fits[k];
        assert!(f.converged, "{f:?}");
        (f.e0_um.unwrap(), f.p_form_um.unwrap(), f.ball_bar_e_um.unwrap())
    };
    let (paper, load, truth) = (figure(0), figure(1), figure(2));
    eprintln!("E0, P_Form, ball bar (µm): paper {paper:?}, load {load:?}, truth {truth:?}");
    assert!(paper.0 > 10.0 && paper.1 > 5.0, "{paper:?}");
    // Measured: truth 0.0026 / 0.0002 / 0.0024 µm, load 0.046 / 0.003 / 0.043 µm (its fit
    // leaves out the touches within 0.2 N of zero load, so its geometry is a little worse).
    assert!(
        truth.0 < 0.01 && truth.1 < 0.001 && truth.2 < 0.01,
        "truth: {truth:?}"
    );
    assert!(load.0 < 0.1 && load.1 < 0.01 && load.2 < 0.1, "load: {load:?}");
}
