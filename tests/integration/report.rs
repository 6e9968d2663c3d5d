//! The printed tables and results.json never give a figure over zero items, and say what a
//! verification could not evaluate.

use pcmm::report::{results_json, run_table};
use pcmm::run::run;
use pcmm::scenario::load_scenario;
use pcmm::simulate::{Verification, verify};

use crate::harness::shipped;

fn table2(repeats: usize) -> pcmm::scenario::Scenario {
    let mut s = load_scenario(&shipped("paper_table2.toml")).unwrap();
    s.repeats = repeats;
    s.verification_points = 200;
    s
}

fn row<'a>(table: &'a str, label: &str) -> &'a str {
    table
        .lines()
        .find(|l| l.starts_with(label))
        .unwrap_or_else(|| panic!("no row `{label}` in\n{table}"))
}

/// Regression (issue 10): an identified model without a forward solution anywhere in the
/// volume gave "verification max error 0.000 µm". Every point is counted, and no maximum is
/// given over none (or over a part).
#[test]
fn verification_counts_what_it_could_not_evaluate() {
    let s = table2(1);
    let pts = pcmm::plan::sample_volume(&s.volume, 100, &mut pcmm::simulate::rng_for(5, 0));
    let mut broken = s.truth;
    broken.rod = [0.115; 3]; // what the unreachable-sphere run reported: no pose assembles
    let v = verify(&s.truth, &broken, &pts);
    assert_eq!(v.requested, 100);
    assert_eq!(v.points + v.unreachable + v.model_failures, 100);
    assert_eq!(v.points, 0);
    assert!(v.model_failures > 90, "{v:?}");
    assert_eq!((v.max_error, v.rms_error), (None, None));
    assert!(!v.complete());

    // In the table and the JSON: a count, no figure.
    let mut r = run(&s, &mut ());
    let partial = Verification {
        requested: 10,
        points: 7,
        unreachable: 1,
        model_failures: 2,
        max_error: Some(1.5e-6),
        rms_error: Some(0.5e-6),
        errors: Vec::new(),
    };
    r.cases[0].verification = Some(v);
    r.cases[1].verification = Some(partial);
    let t = run_table(&r);
    assert_eq!(
        row(&t, "verification points evaluated")
            .split_whitespace()
            .collect::<Vec<_>>(),
        ["verification", "points", "evaluated", "0/100", "7/10"]
    );
    for label in ["verification max error [µm]", "verification RMS error [µm]"] {
        let cells: Vec<&str> = row(&t, label).split_whitespace().skip(4).collect();
        assert_eq!(cells, ["—", "—"], "{label}: {t}");
    }
    assert!(
        t.contains("VERIFICATION INCOMPLETE: at 2 of 9 reachable points"),
        "{t}"
    );
    assert!(t.contains("1.500 µm: a lower bound"), "{t}");
    assert!(
        t.contains("1 of 10 points are out of the true machine's reach"),
        "{t}"
    );
    let j = serde_json::to_value(results_json(&r)).unwrap();
    for c in 0..2 {
        let v = &j["cases"][c]["verification"];
        assert_eq!(v["complete"], false);
        assert!(v["max_error_um"].is_null() && v["rms_error_um"].is_null(), "{v}");
    }
}

/// Regression (issue 10): when no repeat converged, the Monte-Carlo summary printed
/// "median 0.000, worst 0.000" and zero spreads.
#[test]
fn no_summary_figure_over_no_converged_repeat() {
    let mut s = table2(4);
    s.nominal.rod = [0.05; 3]; // no touch assembles at the start: every repeat fails
    let r = run(&s, &mut ());
    let sm = &r.summaries.as_ref().unwrap()[0];
    assert_eq!((sm.repeats, sm.converged, sm.verified), (4, 0, 0));
    assert!(sm.params.iter().all(|p| p.mean.is_none() && p.std.is_none()));
    assert_eq!(sm.verification_max_median, None);
    let t = run_table(&r);
    let line = t
        .lines()
        .find(|l| l.starts_with("[3 parameters] converged"))
        .unwrap();
    assert_eq!(
        line,
        "[3 parameters] converged 0/4; no repeat has a complete verification"
    );
    let l0 = t
        .lines()
        .find(|l| l.trim_start().starts_with("l0 ") && l.contains("mean − set"))
        .unwrap();
    assert_eq!(l0.matches('—').count(), 3, "{l0}");
    assert!(!t.contains("NaN") && !t.contains("inf"), "{t}");
}
