//! The lab day in a memory recording: the logged values against the lab's figures, and the
//! default layout's lab tabs.

use rerun::log::{Chunk, LogMsg};

use super::*;
use crate::metrology::iso10360_2::LineKind;
use crate::scenario::{Mode, load_scenario};
use crate::viz::blueprint::{ViewerLayout, lab_tabs, send_blueprint};

fn scenario(file: &str, mode: Mode) -> Scenario {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios")
        .join(file);
    let mut s = load_scenario(&path).unwrap();
    s.mode = mode;
    s.repeats = 1;
    s.verification_points = 50;
    s
}

fn chunks(msgs: Vec<LogMsg>, kind: rerun::StoreKind) -> Vec<Chunk> {
    msgs.into_iter()
        .filter_map(|m| match m {
            LogMsg::ArrowMsg(id, a) if id.kind() == kind => Some(Chunk::from_arrow_msg(&a).unwrap()),
            _ => None,
        })
        .collect()
}

/// The f64 scalars of `entity`, each with its `length_mm` (None when static).
fn scalars(chunks: &[Chunk], entity: &str) -> Vec<(Option<i64>, f64)> {
    let id = rerun::Scalars::descriptor_scalars().component;
    let mut out = Vec::new();
    for c in chunks.iter().filter(|c| c.entity_path().to_string() == entity) {
        let times = c
            .timelines()
            .iter()
            .find(|(k, _)| k.as_str() == LENGTH_TIMELINE)
            .map(|(_, t)| t.times_raw().to_vec());
        // Only on `length_mm` (besides the SDK's own log_time and log_tick): not on a run's
        // `touch`, `iteration` or `sim_time`, whose time the stream would otherwise carry.
        let others: Vec<&str> = c
            .timelines()
            .keys()
            .map(|k| k.as_str())
            .filter(|k| ![LENGTH_TIMELINE, "log_time", "log_tick"].contains(k))
            .collect();
        assert!(
            c.is_static() || (times.is_some() && others.is_empty()),
            "{entity} is on {others:?}"
        );
        for (row, vals) in c.iter_slices::<f64>(id).enumerate() {
            out.extend(vals.iter().map(|v| (times.as_ref().map(|t| t[row]), *v)));
        }
    }
    out
}

fn f32s(chunks: &[Chunk], entity: &str, id: rerun::ComponentIdentifier) -> Vec<f32> {
    chunks
        .iter()
        .filter(|c| c.entity_path().to_string() == entity)
        .flat_map(|c| {
            c.iter_slices::<[f32; 3]>(id)
                .flat_map(|v| v.iter().map(|x| x[0]).collect::<Vec<_>>())
        })
        .collect()
}

fn instances(chunks: &[Chunk], entity: &str, id: rerun::ComponentIdentifier) -> usize {
    chunks
        .iter()
        .filter(|c| c.entity_path().to_string() == entity)
        .flat_map(|c| c.iter_slices::<[f32; 3]>(id).map(<[_]>::len).collect::<Vec<_>>())
        .sum()
}

fn sorted(mut v: Vec<(Option<i64>, f64)>) -> Vec<(Option<i64>, f64)> {
    v.sort_by(|a, b| a.0.cmp(&b.0).then(a.1.total_cmp(&b.1)));
    v
}

/// The acceptance scenario on the analytic machine, one repeat, logged to memory.
fn logged_acceptance() -> (Scenario, crate::run::RunResult, Vec<Chunk>) {
    let s = scenario("acceptance.toml", Mode::Analytic);
    let (mut rec, storage) = Recorder::memory("lab").unwrap();
    let r = crate::run::run(&s, &mut rec);
    rec.finish().unwrap();
    (s, r, chunks(storage.take(), rerun::StoreKind::Recording))
}

/// Every E of the gauges and of the ball bars is logged, to the float, at its length, one
/// series per line; ±MPE_E is A + L/K at L = 0 and at every plotted length; the qualification
/// fit's radius is D/2 + r_eff; the probing test's figures and points; the gauges and ball bars
/// of the plan in 3-D.
#[test]
fn lab_day_is_logged_with_the_lab_figures() {
    let (s, r, chunks) = logged_acceptance();
    let lab = r.lab.as_ref().unwrap();
    assert_eq!(lab.models.len(), 2, "nominal and the case");
    let mpe = s.acceptance.as_ref().unwrap().mpe_e.unwrap();
    let plan = crate::lab::length_plan(&s).unwrap();
    for m in &lab.models {
        let root = format!("/{}", lab_root(&m.model));
        let base = format!("{root}/iso10360_2");
        let l = m.lengths.as_ref().unwrap().as_ref().unwrap();
        assert_eq!(l.report.results.len(), 105);
        let mut xs = vec![0];
        for line in LineKind::ALL {
            let want: Vec<_> = l
                .report
                .results
                .iter()
                .filter(|x| x.record.line == line)
                .map(|x| {
                    (
                        Some(plotted_length_mm(x.record.calibrated_length_m)),
                        x.error_m * 1e6,
                    )
                })
                .collect();
            assert_eq!(want.len(), 15, "{line}");
            xs.extend(want.iter().filter_map(|w| w.0));
            let got = scalars(&chunks, &format!("{base}/E_um/{}", line_slug(line)));
            assert_eq!(sorted(got), sorted(want), "{}: {line}", m.model);
            let bars: Vec<_> = l
                .ball_bar_records
                .iter()
                .filter(|b| b.line == line)
                .map(|b| {
                    (
                        Some(plotted_length_mm(b.calibrated_length_m)),
                        (b.measured_length_m - b.calibrated_length_m) * 1e6,
                    )
                })
                .collect();
            assert_eq!(bars.len(), 15);
            let got = scalars(&chunks, &format!("{base}/ball_bar_E_um/{}", line_slug(line)));
            assert_eq!(sorted(got), sorted(bars), "{}: ball bars {line}", m.model);
        }
        // The plan's lengths are whole millimetres: plotted where they are.
        for x in &l.report.results {
            let mm = x.record.calibrated_length_m * 1e3;
            assert!((mm - plotted_length_mm(x.record.calibrated_length_m) as f64).abs() < 1e-9);
        }
        xs.sort_unstable();
        xs.dedup();
        for (leaf, sign) in [("plus", 1.0), ("minus", -1.0)] {
            let got = scalars(&chunks, &format!("{base}/mpe_um/{leaf}"));
            assert_eq!(got.iter().map(|g| g.0.unwrap()).collect::<Vec<_>>(), xs, "{leaf}");
            for (x, v) in got {
                let l_mm = x.unwrap() as f64;
                let a_plus_l_over_k = mpe.a_um + l_mm / mpe.k;
                assert!(
                    (v - sign * a_plus_l_over_k).abs() < 1e-12,
                    "{leaf} at {l_mm} mm: {v}"
                );
                assert_eq!(v, sign * mpe.value_m(l_mm * 1e-3) * 1e6);
            }
        }
        // 3-D: every planned gauge (two faces) and ball bar (two balls).
        let strips = rerun::LineStrips3D::descriptor_strips().component;
        let centres = rerun::Boxes3D::descriptor_centers().component;
        let balls = rerun::Ellipsoids3D::descriptor_centers().component;
        let n: usize = chunks
            .iter()
            .filter(|c| c.entity_path().to_string() == format!("{base}/gauges"))
            .map(|c| {
                c.iter_slices::<&[[f32; 3]]>(strips)
                    .map(|s| s.len())
                    .sum::<usize>()
            })
            .sum();
        assert_eq!(n, plan.lengths.len());
        assert_eq!(
            instances(&chunks, &format!("{base}/gauge_faces"), centres),
            2 * plan.lengths.len()
        );
        assert_eq!(
            instances(&chunks, &format!("{base}/ball_bars"), balls),
            2 * plan.lengths.len()
        );

        // The qualification: the ball centres through the model, the fit ρ = D/2 + r_eff.
        let p = m.probe.as_ref().unwrap().as_ref().unwrap();
        let fit = p.sphere_fit.as_ref().unwrap();
        let d = s.qualification.as_ref().unwrap().reference.diameter_m;
        let q = format!("{root}/qualification");
        let radius = scalars(&chunks, &format!("{q}/fit_radius_mm"));
        assert_eq!(radius, vec![(None, fit.radius * 1e3)]);
        assert!((radius[0].1 - (d / 2.0 + p.effective_radius_m) * 1e3).abs() < 1e-12);
        assert_eq!(
            scalars(&chunks, &format!("{q}/r_eff_mm")),
            vec![(None, p.effective_radius_m * 1e3)]
        );
        let half = rerun::Ellipsoids3D::descriptor_half_sizes().component;
        assert_eq!(f32s(&chunks, &format!("{q}/fit"), half), vec![fit.radius as f32]);
        let points = rerun::Points3D::descriptor_positions().component;
        assert_eq!(
            instances(&chunks, &format!("{q}/ball_centres"), points),
            lab.qualification.as_ref().unwrap().touches.len()
        );
        // ISO 10360-5.
        let t = m.probing.as_ref().unwrap().as_ref().unwrap();
        let b = format!("{root}/iso10360_5");
        assert_eq!(
            scalars(&chunks, &format!("{b}/p_form_um")),
            vec![(None, t.form_m * 1e6)]
        );
        assert_eq!(
            scalars(&chunks, &format!("{b}/p_size_um")),
            vec![(None, t.size_m * 1e6)]
        );
        assert_eq!(instances(&chunks, &format!("{b}/points"), points), t.points.len());
        assert_eq!(
            f32s(&chunks, &format!("{b}/fit"), half),
            vec![(t.fitted_diameter_m / 2.0) as f32]
        );
    }
}

/// The view names of the blueprint `send_blueprint` sends for `layout`.
fn view_names(layout: &ViewerLayout) -> Vec<String> {
    let (rec, storage) = rerun::RecordingStreamBuilder::new("t").memory().unwrap();
    send_blueprint(&rec, layout).unwrap();
    rec.flush_blocking().unwrap();
    let id = rerun::external::re_sdk_types::blueprint::archetypes::ViewBlueprint::descriptor_display_name()
        .component;
    chunks(storage.take(), rerun::StoreKind::Blueprint)
        .iter()
        .flat_map(|c| {
            c.iter_slices::<String>(id)
                .flatten()
                .map(|s| s.to_string())
                .collect::<Vec<_>>()
        })
        .collect()
}

/// The default layout has a lab tab per model, with the E plots when the length test runs, only
/// when the scenario has a lab day; the run's views stay.
#[test]
fn the_default_layout_has_the_lab_tabs_only_with_a_lab_day() {
    let analytic = ViewerLayout::of(&scenario("acceptance.toml", Mode::Analytic), false);
    let physics = ViewerLayout::of(&scenario("acceptance.toml", Mode::Physics), true);
    let none = ViewerLayout::of(&scenario("paper_table2.toml", Mode::Analytic), false);
    assert!(none.lab.is_none() && lab_tabs(&none).is_empty());
    let tabs = lab_tabs(&analytic);
    assert_eq!(
        tabs.iter().map(|t| t.model.as_str()).collect::<Vec<_>>(),
        ["nominal", "4 spheres"]
    );
    for t in &tabs {
        assert_eq!(t.plots.len(), 2, "{t:?}");
        for p in &t.plots {
            assert!(
                p.name.contains("E (µm)") && p.name.contains("L (mm"),
                "{}",
                p.name
            );
            assert!(p.contents.iter().any(|q| q.ends_with("/mpe_um/**")), "{p:?}");
            assert!(p.contents.iter().all(|q| q.contains("_um")), "{p:?}");
        }
    }
    // The twin measures the length test too; without `mpe_e_um` there is none to plot.
    assert!(lab_tabs(&physics).iter().all(|t| t.plots.len() == 2));
    let mut no_e = scenario("acceptance.toml", Mode::Physics);
    if let Some(a) = no_e.acceptance.as_mut() {
        a.mpe_e = None;
    }
    let no_e = ViewerLayout::of(&no_e, true);
    assert!(!lab_tabs(&no_e).is_empty() && lab_tabs(&no_e).iter().all(|t| t.plots.is_empty()));
    let names = view_names(&analytic);
    for t in &tabs {
        assert!(names.contains(&t.spatial.0), "{names:?}");
        for p in &t.plots {
            assert!(names.contains(&p.name), "{names:?}");
        }
        assert!(
            names.contains(&format!("Figures through {}", t.model)),
            "{names:?}"
        );
    }
    let names_none = view_names(&none);
    assert!(
        names_none.contains(&"Machine, sphere and touches".to_string()),
        "{names_none:?}"
    );
    assert!(
        names_none
            .iter()
            .all(|n| !n.contains("ISO 10360") && !n.contains("Figures through")),
        "{names_none:?}"
    );
    let names_physics = view_names(&physics);
    assert!(names_physics.iter().any(|n| n.contains("ISO 10360-5")));
    assert!(
        names_physics.iter().filter(|n| n.contains("E (µm)")).count() == 4,
        "{names_physics:?}"
    );
    // The run's 3-D view leaves the models' lab figures to their tabs but shows the lab
    // spheres' locations (in the controller's frame, beside the cases'); without a lab day
    // there are none.
    let run = crate::viz::blueprint::run_view_contents(&physics);
    for q in [
        "+ /**",
        "- /lab/**",
        "+ /lab/qualification/locations/**",
        "+ /lab/probing/locations/**",
    ] {
        assert!(run.iter().any(|x| x == q), "{run:?}");
    }
    assert_eq!(
        crate::viz::blueprint::run_view_contents(&none),
        ["+ /**", "- /lab/**"]
    );
}
