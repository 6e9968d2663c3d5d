//! Rerun logging: a memory recording, and a real .rrd checked with the rerun CLI.

use std::collections::BTreeMap;
use std::process::Command;

use pcmm::run::run;
use pcmm::scenario::load_scenario;
use pcmm::viz::Recorder;
use rerun::log::{Chunk, LogMsg};

use crate::harness::{pcmm, root, shipped, text};

fn rows_by_entity(msgs: &[LogMsg]) -> BTreeMap<String, usize> {
    let mut rows = BTreeMap::new();
    for m in msgs {
        if let LogMsg::ArrowMsg(_, a) = m {
            let c = Chunk::from_arrow_msg(a).unwrap();
            *rows.entry(c.entity_path().to_string()).or_insert(0) += c.num_rows();
        }
    }
    rows
}

/// A run logged to a memory recording holds the machine, the artifacts, one trigger per touch
/// and one residual row per iteration.
#[test]
fn memory_recording_holds_touches_and_iterations() {
    let mut s = load_scenario(&shipped("paper_table2.toml")).unwrap();
    s.repeats = 1;
    s.verification_points = 100;
    let (mut rec, storage) = Recorder::memory("test").unwrap();
    rec.log_machine(
        &pcmm::mechanism::standard::pcmm(&pcmm::mechanism::standard::StandardGeometry::default()).unwrap(),
    )
    .unwrap();
    rec.log_artifacts(&s).unwrap();
    let r = run(&s, &mut rec);
    rec.finish().unwrap();
    let rows = rows_by_entity(&storage.take());
    for c in &r.cases {
        let slug: String = c
            .case
            .name
            .chars()
            .map(|ch| if ch.is_ascii_alphanumeric() { ch } else { '_' })
            .collect();
        assert_eq!(
            rows.get(&format!("/cases/{slug}/trigger")).copied(),
            Some(c.touches.len()),
            "{rows:?}"
        );
        assert_eq!(
            rows.get(&format!("/cases/{slug}/identify/residual_rms_mm2"))
                .copied(),
            Some(c.identification.iterations + 1)
        );
        assert!(rows.contains_key(&format!("/cases/{slug}/verification/points")));
        let max_error = c.verification.as_ref().unwrap().max_error.unwrap();
        let mag = pcmm::viz::magnification(max_error);
        assert!(
            max_error * mag <= pcmm::viz::ERROR_ARROW_MAX
                && max_error * mag * 10.0 > pcmm::viz::ERROR_ARROW_MAX
        );
        assert!(
            rows.contains_key(&format!("/cases/{slug}/verification/errors_x{}", mag as i64)),
            "{rows:?}"
        );
    }
    for e in [
        "/machine/effector",
        "/machine/carriage_0",
        "/machine/rod_2_b",
        "/artifacts/sphere1",
        "/artifacts/sphere1/stem",
        "/events",
    ] {
        assert!(
            rows.contains_key(e),
            "missing {e}: {:?}",
            rows.keys().collect::<Vec<_>>()
        );
    }
    // The machine moves: one pose per touch over both cases (plus its static home pose).
    let touches: usize = r.cases.iter().map(|c| c.touches.len()).sum();
    assert_eq!(rows["/machine/effector"], touches + 1);
}

/// `pcmm run SCENARIO [extra] --out <dir>/out --rrd <dir>/<name>`, which must succeed: the
/// recording and the output folder.
fn run_to_rrd(
    scenario: &std::path::Path,
    extra: &[&str],
    dir: &std::path::Path,
    name: &str,
) -> (std::path::PathBuf, std::path::PathBuf) {
    let rrd = dir.join(name);
    let out = dir.join("out");
    let mut args = vec!["run", scenario.to_str().unwrap()];
    args.extend_from_slice(extra);
    args.extend(["--out", out.to_str().unwrap(), "--rrd", rrd.to_str().unwrap()]);
    let o = pcmm(&args, &root());
    assert!(o.status.success(), "{}", text(&o.stderr));
    (rrd, out)
}

fn rerun_cli() -> Option<String> {
    if let Ok(p) = std::env::var("RERUN_CLI") {
        return Some(p);
    }
    Command::new("rerun")
        .arg("--version")
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|_| "rerun".to_string())
}

/// `pcmm run --rrd` writes a file that the real rerun tooling accepts, with the expected
/// entities, one trigger per touch and one residual-RMS row per iteration.
#[test]
fn rrd_file_passes_the_rerun_cli() {
    let Some(cli) = rerun_cli() else {
        assert!(
            std::env::var("PCMM_REQUIRE_RERUN_CLI").is_err(),
            "PCMM_REQUIRE_RERUN_CLI is set but no rerun CLI was found"
        );
        eprintln!(
            "rerun CLI not found (pip install rerun-sdk==0.36.3, or set RERUN_CLI): skipping the file check"
        );
        return;
    };
    let tmp = tempfile::tempdir().unwrap();
    let (rrd, out) = run_to_rrd(&shipped("paper_table2.toml"), &[], tmp.path(), "t2.rrd");
    let v = Command::new(&cli)
        .args(["rrd", "verify", rrd.to_str().unwrap()])
        .env("RERUN_ANALYTICS", "0")
        .output()
        .unwrap();
    assert!(v.status.success(), "verify: {}", text(&v.stderr));
    let p = Command::new(&cli)
        .args(["rrd", "print", rrd.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(p.status.success());
    let printed = text(&p.stdout);
    let mut rows: BTreeMap<String, usize> = BTreeMap::new();
    for line in printed.lines().filter(|l| l.starts_with("Chunk(")) {
        // Chunk(…) with N rows (…) - /entity/path - data columns: [...]
        let n: usize = line
            .split(" with ")
            .nth(1)
            .and_then(|s| s.split(' ').next())
            .and_then(|s| s.parse().ok())
            .unwrap();
        let entity = line.split(" - ").nth(1).unwrap().trim().to_string();
        *rows.entry(entity).or_insert(0) += n;
    }
    let results: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("results.json")).unwrap()).unwrap();
    for c in results["cases"].as_array().unwrap() {
        let slug: String = c["name"]
            .as_str()
            .unwrap()
            .chars()
            .map(|ch| if ch.is_ascii_alphanumeric() { ch } else { '_' })
            .collect();
        assert_eq!(
            rows.get(&format!("/cases/{slug}/trigger")).copied(),
            Some(c["touches"].as_u64().unwrap() as usize),
            "{rows:?}"
        );
        assert_eq!(
            rows.get(&format!("/cases/{slug}/identify/residual_rms_mm2"))
                .copied(),
            Some(c["iterations"].as_u64().unwrap() as usize + 1)
        );
    }
    for e in [
        "/machine/effector",
        "/machine/base",
        "/artifacts/sphere1",
        "/events",
    ] {
        assert!(rows.contains_key(e), "missing {e}");
    }
    assert!(
        printed.contains("Points3D:positions")
            && printed.contains("Transform3D:translation")
            && printed.contains("Scalars:scalars")
    );
}

/// A bad output path is an error naming it.
#[test]
fn bad_rrd_path_is_named() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("o");
    let scen = shipped("paper_table2.toml");
    let run_with = |rrd: &str| {
        pcmm(
            &[
                "run",
                scen.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
                "--rrd",
                rrd,
            ],
            &root(),
        )
    };
    let o = run_with(tmp.path().to_str().unwrap());
    assert!(!o.status.success());
    let e = text(&o.stderr);
    assert!(
        e.contains(tmp.path().to_str().unwrap()) && e.contains("directory"),
        "{e}"
    );
    let o = run_with("/proc/nope/x.rrd");
    assert!(!o.status.success());
    assert!(text(&o.stderr).contains("/proc/nope/x.rrd"));
}

/// The shipped scenario `file` with each `(from, to)` of `edits` made (each must be there),
/// written to `dir/name`.
fn edited_scenario(
    dir: &std::path::Path,
    file: &str,
    name: &str,
    edits: &[(&str, &str)],
) -> std::path::PathBuf {
    let mut text = std::fs::read_to_string(shipped(file)).unwrap();
    for (from, to) in edits {
        assert!(text.contains(from), "{file} has no `{from}`");
        text = text.replace(from, to);
    }
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// A small physics scenario: Table 1's machine and sphere, 8 touches, one repeat, no
/// attribution (a few seconds of twin).
fn small_physics_scenario(dir: &std::path::Path) -> std::path::PathBuf {
    edited_scenario(
        dir,
        "paper_table1_physics.toml",
        "viz_physics.toml",
        &[
            ("name = \"paper_table1_physics\"", "name = \"viz_physics\""),
            ("repeats = 20", "repeats = 1"),
            ("attribution = true", "attribution = false"),
            ("points_total = 36", "points_total = 8"),
        ],
    )
}

/// Rows per entity on the `sim_time` timeline (and static or on any timeline).
fn sim_time_rows(msgs: &[LogMsg]) -> BTreeMap<String, usize> {
    let mut rows = BTreeMap::new();
    for m in msgs {
        if let LogMsg::ArrowMsg(_, a) = m {
            let c = Chunk::from_arrow_msg(a).unwrap();
            if c.timelines().keys().any(|t| t.as_str() == "sim_time") {
                *rows.entry(c.entity_path().to_string()).or_insert(0) += c.num_rows();
            }
        }
    }
    rows
}

/// A physics run logged to a memory recording holds, on the twin's `sim_time`: the probe
/// body, stylus and ball moving with the effector, the stylus deflection, a contact point and
/// a trigger per touch with its event; and the artifact with its stem and base.
#[test]
fn memory_recording_of_a_physics_run_holds_the_twin() {
    use pcmm::run::run_with;
    use pcmm::source::PhysicsSource;
    let tmp = tempfile::tempdir().unwrap();
    let s = load_scenario(&small_physics_scenario(tmp.path())).unwrap();
    let urdf = s.load_machine().unwrap();
    let p = PhysicsSource::new(&s, &urdf).unwrap();
    let (mut rec, storage) = Recorder::memory("physics").unwrap();
    rec.log_machine(p.machine()).unwrap();
    rec.log_artifacts(&s).unwrap();
    p.set_observer(Box::new(rec.twin_recorder()));
    let r = run_with(&s, &p, &mut rec).unwrap();
    drop(p.take_observer());
    rec.finish().unwrap();
    let msgs = storage.take();
    let all = rows_by_entity(&msgs);
    let sim = sim_time_rows(&msgs);
    let touches = r.cases[0].touches.len();
    assert!(touches >= 6, "{touches} touches");
    for e in [
        "/artifacts/sphere1",
        "/artifacts/sphere1/stem",
        "/artifacts/sphere1/base",
        "/machine/probe_body/visual_0",
        "/machine/stylus/visual_0",
        "/machine/ball/visual_0",
    ] {
        assert!(
            all.contains_key(e),
            "missing {e}: {:?}",
            all.keys().collect::<Vec<_>>()
        );
    }
    // The probe's links move on sim_time, with the effector: as many poses.
    let effector = sim.get("/machine/effector").copied().unwrap_or(0);
    assert!(effector > 10 * touches, "{effector} effector poses");
    for link in ["probe_body", "stylus", "ball"] {
        assert_eq!(
            sim.get(&format!("/machine/{link}")).copied(),
            Some(effector),
            "{sim:?}"
        );
    }
    assert_eq!(sim.get("/probe/contact").copied(), Some(touches), "{sim:?}");
    assert_eq!(sim.get("/probe/contacts").copied(), Some(touches), "{sim:?}");
    assert_eq!(sim.get("/probe/trigger").copied(), Some(touches), "{sim:?}");
    assert!(
        sim.get("/probe/deflection_um").copied().unwrap_or(0) > 3 * touches,
        "{sim:?}"
    );
    assert!(sim.get("/events").copied().unwrap_or(0) >= 2 * touches, "{sim:?}");
}

/// `pcmm run --rrd` on a physics scenario writes, as the rerun CLI reads it: the artifact's
/// ball, stem and base, the probe body, stylus and ball, the deflection, the contact and the
/// trigger of each touch on `sim_time`, and a blueprint whose plots each hold one unit.
#[test]
fn physics_rrd_passes_the_rerun_cli() {
    let Some(cli) = rerun_cli() else {
        assert!(
            std::env::var("PCMM_REQUIRE_RERUN_CLI").is_err(),
            "PCMM_REQUIRE_RERUN_CLI is set but no rerun CLI was found"
        );
        eprintln!("rerun CLI not found (pip install rerun-sdk==0.36.3, or set RERUN_CLI): skipping");
        return;
    };
    let tmp = tempfile::tempdir().unwrap();
    let scen = small_physics_scenario(tmp.path());
    let (rrd, _) = run_to_rrd(&scen, &[], tmp.path(), "physics.rrd");
    let v = Command::new(&cli)
        .args(["rrd", "verify", rrd.to_str().unwrap()])
        .env("RERUN_ANALYTICS", "0")
        .output()
        .unwrap();
    assert!(v.status.success(), "verify: {}", text(&v.stderr));
    let p = Command::new(&cli)
        .args(["rrd", "print", rrd.to_str().unwrap()])
        .env("RERUN_ANALYTICS", "0")
        .output()
        .unwrap();
    assert!(p.status.success(), "{}", text(&p.stderr));
    let printed = text(&p.stdout);
    let entities: std::collections::BTreeSet<String> = printed
        .lines()
        .filter(|l| l.starts_with("Chunk("))
        .filter_map(|l| l.split(" - ").nth(1).map(|e| e.trim().to_string()))
        .collect();
    for e in [
        "/artifacts/sphere1",
        "/artifacts/sphere1/stem",
        "/artifacts/sphere1/base",
        "/machine/effector",
        "/machine/probe_body",
        "/machine/stylus",
        "/machine/ball",
        "/probe/deflection_um",
        "/probe/contact",
        "/probe/contacts",
        "/probe/trigger",
        "/events",
    ] {
        assert!(entities.contains(e), "missing {e}: {entities:?}");
    }
    let headers = Command::new(&cli)
        .args(["rrd", "print", "-vv", rrd.to_str().unwrap()])
        .env("RERUN_ANALYTICS", "0")
        .output()
        .unwrap();
    assert!(text(&headers.stdout).contains("sim_time"), "no sim_time timeline");
    assert!(
        printed.contains("Cylinders3D:lengths") && printed.contains("Boxes3D:half_sizes"),
        "no stem or base shapes"
    );
}

/// No plot of the default layout mixes units: each series' entity names its unit (`_um`,
/// `_mm`, `_mm2`), and every query of a view names the view's unit; the deflection (µm) has
/// its own view in a physics run, the mm values and µm errors never share one.
#[test]
fn each_plot_holds_one_unit() {
    let s = load_scenario(&shipped("paper_table1_physics.toml")).unwrap();
    let unit_of = |q: &str| -> &'static str {
        if q.contains("_mm2") {
            "mm²"
        } else if q.contains("_um") {
            "µm"
        } else if q.contains("_mm") {
            "mm"
        } else {
            panic!("query {q} names no unit")
        }
    };
    for physics in [false, true] {
        let views = pcmm::viz::plot_views(&pcmm::viz::ViewerLayout::of(&s, physics));
        let names: Vec<&str> = views.iter().map(|v| v.name.as_str()).collect();
        assert_eq!(
            views
                .iter()
                .any(|v| v.contents.iter().any(|q| q.contains("deflection_um"))),
            physics,
            "{names:?}"
        );
        for v in &views {
            assert!(!v.contents.is_empty(), "{} is empty", v.name);
            assert!(v.name.contains(v.unit), "{} does not name {}", v.name, v.unit);
            for q in &v.contents {
                assert_eq!(unit_of(q), v.unit, "{q} in {}", v.name);
            }
        }
        for c in &s.cases {
            let slug: String = c
                .name
                .chars()
                .map(|ch| if ch.is_ascii_alphanumeric() { ch } else { '_' })
                .collect();
            for leaf in ["error_um/**", "value_mm/**", "residual_rms_mm2"] {
                let q = format!("+ /cases/{slug}/identify/{leaf}");
                assert_eq!(
                    views.iter().filter(|v| v.contents.contains(&q)).count(),
                    1,
                    "{q}: {views:?}"
                );
            }
        }
    }
}

/// The chunks of a `.rrd` file of `kind`, read back with rerun's own decoder.
fn rrd_chunks(path: &std::path::Path, kind: rerun::StoreKind) -> Vec<Chunk> {
    let reader = std::io::BufReader::new(std::fs::File::open(path).unwrap());
    rerun::external::re_log_encoding::Decoder::<LogMsg>::decode_eager(reader)
        .unwrap()
        .map(Result::unwrap)
        .filter_map(|m| match m {
            LogMsg::ArrowMsg(id, a) if id.kind() == kind => Some(Chunk::from_arrow_msg(&a).unwrap()),
            _ => None,
        })
        .collect()
}

/// The f64 scalars logged on `entity` and below it.
fn scalars_under(chunks: &[Chunk], entity: &str) -> Vec<f64> {
    let id = rerun::Scalars::descriptor_scalars().component;
    chunks
        .iter()
        .filter(|c| {
            let e = c.entity_path().to_string();
            e == entity || e.starts_with(&format!("{entity}/"))
        })
        .flat_map(|c| {
            c.iter_slices::<f64>(id)
                .flat_map(<[f64]>::to_vec)
                .collect::<Vec<_>>()
        })
        .collect()
}

/// Check a `.rrd` of a run with a lab day against its results.json, as rerun's decoder reads
/// the file back: per model, r_eff and P_Form as in results.json; where results.json has the
/// ISO 10360-2 test, every gauge and ball-bar E (µm), the largest |E| its E0 and ball-bar
/// figure, and the E plots in the blueprint; where it has not, neither. Returns the models.
fn check_lab_rrd(rrd: &std::path::Path, out: &std::path::Path) -> Vec<String> {
    let results: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("results.json")).unwrap()).unwrap();
    let chunks = rrd_chunks(rrd, rerun::StoreKind::Recording);
    let models = results["lab"]["models"].as_array().unwrap();
    let max_abs = |v: &[f64]| v.iter().map(|x| x.abs()).fold(0.0, f64::max);
    // serde_json reads a float to within an ulp or two (no `float_roundtrip`): 1e-15 relative.
    let same = |got: f64, json: &serde_json::Value, what: &str| {
        let want = json.as_f64().unwrap();
        assert!(
            (got - want).abs() <= 1e-15 * want.abs(),
            "{what}: logged {got}, results.json {want}"
        );
    };
    let one = |v: Vec<f64>, what: &str| -> f64 {
        assert_eq!(v.len(), 1, "{what}: {v:?}");
        v[0]
    };
    let id = rerun::external::re_sdk_types::blueprint::archetypes::ViewBlueprint::descriptor_display_name()
        .component;
    let names: Vec<String> = rrd_chunks(rrd, rerun::StoreKind::Blueprint)
        .iter()
        .flat_map(|c| {
            c.iter_slices::<String>(id)
                .flatten()
                .map(|s| s.to_string())
                .collect::<Vec<_>>()
        })
        .collect();
    assert!(
        names.iter().any(|n| n == "Machine, sphere and touches"),
        "{names:?}"
    );
    let mut seen = Vec::new();
    for m in models {
        let model = m["model"].as_str().unwrap();
        seen.push(model.to_string());
        let root = format!("/{}", pcmm::viz::lab_root(model));
        assert!(
            names.iter().any(|n| *n == format!("Figures through {model}")),
            "{names:?}"
        );
        let e = scalars_under(&chunks, &format!("{root}/iso10360_2/E_um"));
        let bars = scalars_under(&chunks, &format!("{root}/iso10360_2/ball_bar_E_um"));
        let plots = [
            format!("ISO 10360-2 gauges, {model}: E (µm) against L (mm, timeline length_mm)"),
            format!("ISO 10360-2 ball bars, {model}: E (µm) against L (mm, timeline length_mm)"),
        ];
        let l = &m["iso10360_2"];
        if l.is_null() {
            assert!(e.is_empty() && bars.is_empty(), "{root}: E without a length test");
            assert!(plots.iter().all(|p| !names.contains(p)), "{names:?}");
        } else {
            assert_eq!(e.len(), l["measurements"].as_u64().unwrap() as usize);
            same(max_abs(&e), &l["e0_um"], &format!("{root} E0"));
            assert_eq!(bars.len(), l["ball_bars"].as_u64().unwrap() as usize);
            same(
                max_abs(&bars),
                &l["ball_bar_e_max_um"],
                &format!("{root} ball bars"),
            );
            assert!(plots.iter().all(|p| names.contains(p)), "{names:?}");
        }
        let r_eff = one(
            scalars_under(&chunks, &format!("{root}/qualification/r_eff_mm")),
            "r_eff",
        );
        same(
            r_eff,
            &m["probe"]["effective_radius_mm"],
            &format!("{root} r_eff"),
        );
        let form = one(
            scalars_under(&chunks, &format!("{root}/iso10360_5/p_form_um")),
            "P_Form",
        );
        same(form, &m["iso10360_5"]["p_form_um"], &format!("{root} P_Form"));
    }
    seen
}

/// `pcmm run scenarios/acceptance.toml --mode analytic --rrd` writes the lab day of both models
/// with the ISO 10360-2 test (105 gauge and 105 ball-bar E each), as results.json has it.
#[test]
fn lab_day_rrd_holds_the_figures_of_results_json() {
    let tmp = tempfile::tempdir().unwrap();
    let analytic = ["--mode", "analytic"];
    let (rrd, out) = run_to_rrd(
        &shipped("acceptance.toml"),
        &analytic,
        tmp.path(),
        "acceptance.rrd",
    );
    assert_eq!(check_lab_rrd(&rrd, &out), ["nominal", "4 spheres"]);
    let results = std::fs::read_to_string(out.join("results.json")).unwrap();
    assert!(
        results.contains("\"e0_um\""),
        "the analytic run has no length test"
    );
}

/// The same on the physics twin (one repeat): the qualification and ISO 10360-5 of both
/// models; the E plots exactly when results.json has a length test. With `[cycle] locate`
/// the lab day's own spheres are located too: results.json has the reference sphere's
/// location in `lab.qualification.locations` and the test sphere's in
/// `lab.probing_test.locations` (the cases' shape), and the recording has them under
/// `lab/qualification/locations/sphere5` and `lab/probing/locations/sphere6`, as results.json
/// gives them ([`check_locations_rrd`]).
#[test]
fn lab_day_rrd_of_a_physics_run_holds_the_figures_of_results_json() {
    let tmp = tempfile::tempdir().unwrap();
    let one_repeat = [("repeats = 4", "repeats = 1")];
    let scen = edited_scenario(tmp.path(), "acceptance.toml", "acceptance_1.toml", &one_repeat);
    let (rrd, out) = run_to_rrd(&scen, &[], tmp.path(), "physics.rrd");
    assert_eq!(check_lab_rrd(&rrd, &out), ["nominal", "4 spheres"]);
    let results: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("results.json")).unwrap()).unwrap();
    let chunks = rrd_chunks(&rrd, rerun::StoreKind::Recording);
    for (section, m, sphere) in [
        ("qualification", pcmm::viz::LabMeasurement::Qualification, 5),
        ("probing_test", pcmm::viz::LabMeasurement::Probing, 6),
    ] {
        let locations = results["lab"][section]["locations"]
            .as_array()
            .unwrap_or_else(|| panic!("results.json lab.{section} has no locations"));
        assert_eq!(locations.len(), 1, "lab.{section}.locations: {locations:?}");
        let l = &locations[0];
        assert_eq!(l["sphere"], sphere, "{l}");
        assert_eq!(l["located"], true, "{l}");
        assert_eq!(l["touches"].as_array().unwrap().len(), 5, "{l}");
        assert_eq!(
            check_locations_rrd(&chunks, locations, |k| pcmm::viz::lab_location_root(m, k)),
            1,
            "lab.{section}"
        );
    }
}

/// The locations `locations` (results.json's `locations` array of a case or a lab
/// measurement) against the recording `chunks`, each sphere's under `root(sphere, 0-based)`:
/// the location's touches (the ball centres read), the believed and the located centre and
/// the shift's arrow at the positions results.json gives (to f32, rerun's 3-D precision), and
/// the shift and largest residual as f64 scalars equal to results.json's. Returns how many
/// were located.
fn check_locations_rrd(
    chunks: &[Chunk],
    locations: &[serde_json::Value],
    root: impl Fn(usize) -> String,
) -> usize {
    let of = |entity: &str, id: rerun::ComponentIdentifier| -> Vec<[f32; 3]> {
        chunks
            .iter()
            .filter(|c| c.entity_path().to_string() == entity)
            .flat_map(|c| {
                c.iter_slices::<[f32; 3]>(id)
                    .flat_map(<[[f32; 3]]>::to_vec)
                    .collect::<Vec<_>>()
            })
            .collect()
    };
    let points = rerun::Points3D::descriptor_positions().component;
    let mm3 = |v: &serde_json::Value| -> [f64; 3] { std::array::from_fn(|i| v[i].as_f64().unwrap()) };
    // The logged f32 metres against results.json's f64 millimetres: to f32's rounding.
    let close = |got: &[[f32; 3]], want_mm: &[[f64; 3]], what: &str| {
        assert_eq!(got.len(), want_mm.len(), "{what}: {got:?} against {want_mm:?}");
        for (g, w) in got.iter().zip(want_mm) {
            for i in 0..3 {
                let w = w[i] * 1e-3;
                assert!(
                    (f64::from(g[i]) - w).abs() <= f64::from(f32::EPSILON) * w.abs().max(1e-3),
                    "{what}: logged {g:?} m, results.json {want_mm:?} mm"
                );
            }
        }
    };
    let mut located = 0;
    for l in locations {
        let sphere = l["sphere"].as_u64().unwrap() as usize;
        let root = format!("/{}", root(sphere - 1));
        let tips: Vec<[f64; 3]> = l["touches"]
            .as_array()
            .unwrap()
            .iter()
            .map(|t| mm3(&t["tip_mm"]))
            .collect();
        close(&of(&format!("{root}/touches"), points), &tips, "touches");
        let believed = mm3(&l["nominal_centre_mm"]);
        close(&of(&format!("{root}/believed"), points), &[believed], "believed");
        if l["located"].as_bool().unwrap() {
            located += 1;
            let centre = mm3(&l["located_centre_mm"]);
            close(&of(&format!("{root}/located"), points), &[centre], "located");
            let shift = mm3(&l["shift_mm"]);
            close(
                &of(
                    &format!("{root}/shift"),
                    rerun::Arrows3D::descriptor_vectors().component,
                ),
                &[shift],
                "shift arrow",
            );
            close(
                &of(
                    &format!("{root}/shift"),
                    rerun::Arrows3D::descriptor_origins().component,
                ),
                &[believed],
                "shift arrow's origin",
            );
            for (i, axis) in ["x", "y", "z"].iter().enumerate() {
                let v = scalars_under(chunks, &format!("{root}/shift_mm/{axis}"));
                assert_eq!(v.len(), 1, "{root}/shift_mm/{axis}: {v:?}");
                assert!(
                    (v[0] - shift[i]).abs() <= 1e-15 * shift[i].abs(),
                    "{v:?} {shift:?}"
                );
            }
            let r = scalars_under(chunks, &format!("{root}/max_residual_um"));
            let want = l["max_residual_um"].as_f64().unwrap();
            assert!(
                r.len() == 1 && (r[0] - want).abs() <= 1e-15 * want,
                "{r:?} {want}"
            );
        } else {
            assert!(of(&format!("{root}/located"), points).is_empty());
        }
    }
    located
}

/// `pcmm run --rrd` of a physics scenario with `[cycle] locate` (Table 1's, 8 points): per
/// case and located sphere, the recording read back with rerun's decoder holds the location
/// as results.json `cases[].locations` has it ([`check_locations_rrd`]).
#[test]
fn locations_rrd_holds_the_locations_of_results_json() {
    let tmp = tempfile::tempdir().unwrap();
    let scen = small_physics_scenario(tmp.path());
    let (rrd, out) = run_to_rrd(&scen, &[], tmp.path(), "locate.rrd");
    let results: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("results.json")).unwrap()).unwrap();
    let chunks = rrd_chunks(&rrd, rerun::StoreKind::Recording);
    let mut located = 0;
    for c in results["cases"].as_array().unwrap() {
        let name = c["name"].as_str().unwrap();
        let locations = c["locations"].as_array().unwrap();
        assert!(!locations.is_empty(), "case `{name}` has no locations");
        located += check_locations_rrd(&chunks, locations, |k| pcmm::viz::location_root(name, k));
    }
    assert!(located > 0, "no sphere was located");
}
