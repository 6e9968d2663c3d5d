//! Scenario loader: text → validated scenario, or an error naming the file. No panic, no
//! hang; an accepted scenario is within the documented limits, finite and consistent.
#![no_main]

use libfuzzer_sys::fuzz_target;
use pcmm::scenario::{ScenarioError, limits, parse_scenario};

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    match parse_scenario(text, "fuzz.toml") {
        Ok(s) => {
            assert!((1..=limits::MAX_REPEATS).contains(&s.repeats));
            assert!((1..=limits::MAX_VERIFICATION_POINTS).contains(&s.verification_points));
            assert!(!s.cases.is_empty() && s.cases.len() <= limits::MAX_CASES);
            assert!(!s.artifacts.is_empty() && s.artifacts.len() <= limits::MAX_ARTIFACTS);
            assert!(s.nominal.is_valid() && s.truth.is_valid());
            assert!(!s.name.contains('/') && !s.name.contains('\\') && !s.name.starts_with('.'));
            for c in &s.cases {
                assert!(!c.unknowns.is_empty() && !c.spheres.is_empty());
                assert!(c.spheres.iter().all(|&k| k < s.artifacts.len()));
                let planned: usize = s.point_counts(c).iter().sum();
                assert!(planned <= limits::MAX_POINTS_PER_CASE.max(25 * c.spheres.len()));
            }
            for a in &s.artifacts {
                assert!(
                    a.radius > 0.0
                        && a.center
                            .iter()
                            .chain(a.nominal_center.iter())
                            .all(|v| v.is_finite())
                );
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
