//! The `[sweep]` section: the shipped backlash study's scenario with a `[sweep]` table made of
//! the fuzz bytes, through the loader and the expansion of both grids (full and quick). No
//! panic, no hang, no allocation past the limits; an accepted grid is within them, its points
//! numbered in order, finite, in range and each a different grid point (resumed and merged
//! sweeps match records by the point's key).
#![no_main]

use libfuzzer_sys::fuzz_target;
use pcmm::scenario::{ScenarioError, limits, parse_scenario};

/// The study's scenario without its `[sweep]` (the fuzz bytes give one).
const STUDY: &str = include_str!("../../scenarios/backlash_study.toml");

fuzz_target!(|data: &[u8]| {
    let Ok(table) = std::str::from_utf8(data) else {
        return;
    };
    let base = STUDY.split("\n[sweep]\n").next().expect("the study has text");
    let text = format!("{base}\n[sweep]\n{table}");
    match parse_scenario(&text, "fuzz.toml") {
        Ok(s) => {
            let Some(sw) = &s.sweep else {
                return;
            };
            assert!(!sw.cases.is_empty() && sw.cases.iter().all(|&c| c < s.cases.len()));
            assert!(!sw.methods.is_empty());
            assert!(sw.load_margin.is_finite() && (0.0..=limits::MAX_FORCE_N).contains(&sw.load_margin));
            assert!(sw.reverse_max_angle.is_finite() && sw.reverse_max_angle >= 0.0);
            for f in [sw.trigger.lateral, sw.trigger.axial] {
                assert!(f.is_finite() && f > 0.0, "{:?}", sw.trigger);
            }
            for (key, line) in &sw.lines {
                assert!(*line > 0 && *line <= text.lines().count(), "{key}: line {line}");
            }
            for axes in [&sw.full, &sw.quick] {
                assert!((1..=limits::MAX_REPEATS).contains(&axes.repeats));
                let points = axes.points();
                assert!(!points.is_empty() && points.len() <= limits::MAX_SWEEP_POINTS);
                assert!(points.len() * axes.repeats <= limits::MAX_SWEEP_TASKS);
                let mut keys = Vec::with_capacity(points.len());
                for (i, p) in points.iter().enumerate() {
                    assert_eq!(p.index, i);
                    let play = 0.0..=limits::MAX_PLAY_UM * 1e-6;
                    assert!(play.contains(&p.clearance), "{p:?}");
                    assert!(p.backlash.iter().all(|b| play.contains(b)), "{p:?}");
                    let scatter = 0.0..=limits::MAX_PROBE_SCATTER_UM * 1e-6;
                    assert!(
                        scatter.contains(&p.probe_repeatability) && scatter.contains(&p.probe_lobing),
                        "{p:?}"
                    );
                    assert!(
                        p.friction
                            .is_none_or(|f| (0.0..=limits::MAX_FORCE_N).contains(&f)),
                        "{p:?}"
                    );
                    keys.push(p.key());
                }
                keys.sort();
                let n = keys.len();
                keys.dedup();
                assert_eq!(keys.len(), n, "two grid points with one key");
            }
        }
        Err(e) => {
            let msg = e.to_string();
            assert!(msg.starts_with("fuzz.toml"), "{msg}");
            if let ScenarioError::Invalid { key, .. } = &e {
                assert!(!key.is_empty(), "{msg}");
            }
        }
    }
});
