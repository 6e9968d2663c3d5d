//! `check`, then a reduced `run`, on every accepted scenario (the path where the hangs were):
//! no panic, no hang, and no non-finite number in the result, its table or results.json.
#![no_main]

use libfuzzer_sys::fuzz_target;
use pcmm::report::{results_json, run_table};
use pcmm::run::run;
use pcmm::scenario::parse_scenario;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(mut s) = parse_scenario(text, "fuzz.toml") else {
        return;
    };
    // Reduced: two repeats, few points, few cases (the check above was on the full file).
    s.repeats = s.repeats.min(2);
    s.verification_points = s.verification_points.min(40);
    s.points_total = s.points_total.map(|n| n.min(60));
    s.points_per_sphere = s.points_per_sphere.map(|n| n.min(30));
    s.cases.truncate(3);
    // The texts the user wrote are echoed in the table; keep them out of the number check.
    s.name = "fuzz".into();
    s.description = String::new();
    for (i, c) in s.cases.iter_mut().enumerate() {
        c.name = format!("case{i}");
    }
    let r = run(&s, &mut ());
    for c in &r.cases {
        let id = &c.identification;
        assert!(id.estimate.iter().all(|v| v.is_finite()), "{:?}", id.estimate);
        assert!(id.residual_rms.is_none_or(f64::is_finite));
        if let Some(v) = &c.verification {
            assert_eq!(v.points + v.unreachable + v.model_failures, v.requested);
            assert!(v.max_error.is_none_or(f64::is_finite));
            assert_eq!(v.max_error.is_some(), v.points > 0);
        }
    }
    let table = run_table(&r);
    for bad in ["NaN", "inf"] {
        assert!(!table.contains(bad), "`{bad}` in the table:\n{table}");
    }
    let json = serde_json::to_string(&results_json(&r)).expect("results.json serialises");
    assert!(!json.contains("NaN") && !json.contains("inf"), "{json}");
});
