use nalgebra::Vector3;

use super::synth::sphere_touches;
use crate::mechanism::ProbeSpec;
use crate::metrology::iso10360_2::{
    BallBar, LengthError, LengthGauge, LengthPlan, LengthPlanError, LengthPlanSettings, LengthRecord,
    LineKind, Mpe, VerdictError, judge_lengths, longest_space_diagonal_m, measure_ball_bar, measure_gauge,
    measuring_lines, plan_length_test, volume_contains,
};
use crate::metrology::pretravel_map::PretravelBasis;
use crate::metrology::qualification::{QualificationSettings, QualifiedProbe, ReferenceSphere, qualify};
use crate::metrology::sphere_fit::SphereFitSettings;
use crate::metrology::{ProbeTouch, TouchError};
use crate::plan::VerificationVolume;
use crate::plan::{Layout, normals};

const BALL: f64 = 1e-3;

fn volume() -> VerificationVolume {
    VerificationVolume::default()
}

#[test]
fn the_seven_lines_span_the_cylinder() {
    let v = volume();
    assert_eq!((v.radius, v.z_min, v.z_max), (0.100, 0.120, 0.240));
    let lines = measuring_lines(&v);
    assert_eq!(
        lines.iter().map(|l| l.kind).collect::<Vec<_>>(),
        LineKind::ALL.to_vec()
    );
    // The longest segment of a cylinder: a diameter of one end circle to the opposite point
    // of the other, sqrt(200² + 120²) mm.
    let diagonal = (0.2f64.powi(2) + 0.12f64.powi(2)).sqrt();
    assert!((longest_space_diagonal_m(&v) - diagonal).abs() < 1e-15);
    let centre = Vector3::new(0.0, 0.0, 0.18);
    for l in &lines {
        // Endpoints inside (on the boundary), and so every point between (the cylinder is convex).
        for k in 0..=100 {
            let p = l.start_m + (l.end_m - l.start_m) * (f64::from(k) / 100.0);
            assert!(volume_contains(&v, &p, 1e-12), "{}: {p:?}", l.kind);
        }
        let expected = match l.kind {
            LineKind::SpaceDiagonal { .. } => {
                // From the bottom rim to the top rim, through the centre.
                assert!(
                    (l.start_m.xy().norm() - 0.1).abs() < 1e-15 && (l.end_m.xy().norm() - 0.1).abs() < 1e-15
                );
                assert!(l.start_m.z == 0.12 && l.end_m.z == 0.24);
                assert!((l.midpoint_m() - centre).amax() < 1e-15);
                diagonal
            }
            LineKind::AlongX | LineKind::AlongY => {
                assert!(l.start_m.z == 0.18 && (l.midpoint_m() - centre).amax() < 1e-15);
                0.2
            }
            LineKind::Vertical => 0.12,
        };
        assert!((l.length_m() - expected).abs() < 1e-15, "{}", l.kind);
    }
    // Four different diagonals: no two parallel; their bottom ends 90° apart.
    for i in 0..4 {
        for j in 0..i {
            assert!(lines[i].direction().cross(&lines[j].direction()).norm() > 0.5);
        }
        let a = lines[i]
            .start_m
            .y
            .atan2(lines[i].start_m.x)
            .to_degrees()
            .rem_euclid(360.0);
        assert!((a - (45.0 + 90.0 * i as f64)).abs() < 1e-12, "{a}");
    }
    assert_eq!(
        LineKind::SpaceDiagonal { index: 2 }.to_string(),
        "space diagonal 2 (bottom 135° to top 315°)"
    );
}

#[test]
fn the_plan_has_five_lengths_per_line_up_to_what_the_line_allows() {
    let plan = plan_length_test(&volume(), &LengthPlanSettings::default()).unwrap();
    assert_eq!(plan.lengths.len(), 35);
    assert_eq!(plan.repetitions, 3);
    let required = 0.66 * longest_space_diagonal_m(&volume());
    for lp in &plan.lines {
        // The line less the probe ball at both ends, rounded down to a millimetre.
        let longest_mm = ((lp.line.length_m() - 2.0 * BALL) * 1e3).floor();
        let lengths_mm: Vec<f64> = lp.lengths_m.iter().map(|l| l * 1e3).collect();
        assert!(
            (lengths_mm[4] - longest_mm).abs() < 1e-9,
            "{}: {lengths_mm:?}",
            lp.line.kind
        );
        assert!((lengths_mm[0] - 30.0).abs() < 1e-9);
        for k in 1..4 {
            let even = 30.0 + (lp.longest_allowed_m * 1e3 - 30.0) * k as f64 / 4.0;
            assert!(
                lengths_mm[k] <= even && lengths_mm[k] > even - 1.0,
                "{lengths_mm:?}"
            );
        }
        assert_eq!(
            lp.reaches_longest_share,
            lp.lengths_m[4] >= required,
            "{}",
            lp.line.kind
        );
    }
    let longest: Vec<f64> = plan
        .lines
        .iter()
        .map(|l| (l.lengths_m[4] * 1e3).round())
        .collect();
    assert_eq!(longest, vec![231.0, 231.0, 231.0, 231.0, 198.0, 198.0, 118.0]);
    // Only the vertical line cannot reach 66 % of the diagonal (153.9 mm), and only its
    // lower face cannot be probed (it looks straight down): both said.
    assert_eq!(plan.notes.len(), 2);
    assert!(
        plan.notes[0].starts_with("vertical") && plan.notes[0].contains("118.0 mm"),
        "{}",
        plan.notes[0]
    );
    assert!(
        plan.notes[1].starts_with("vertical") && plan.notes[1].contains("unidirectional"),
        "{}",
        plan.notes[1]
    );
    let bidirectional: Vec<bool> = plan.lines.iter().map(|l| l.bidirectional).collect();
    assert_eq!(bidirectional, vec![true, true, true, true, true, true, false]);
    // The gauges: centred on their lines; blocks probed from outside in opposite directions,
    // the vertical step gauge from above on both faces; every touch inside the volume, every
    // face normal within 135° of the stylus axis (the diagonals' lower faces at 121°).
    for pl in &plan.lengths {
        let g = &pl.gauge;
        let [a, b] = g.planned_touches(BALL);
        assert_eq!(g.is_bidirectional(), pl.line != LineKind::Vertical);
        for t in [a, b] {
            assert!(
                volume_contains(&volume(), &t.centre, 1e-12),
                "{:?} {}",
                pl.line,
                pl.length_index
            );
            assert!((-t.direction.z).acos().to_degrees() <= 121.1, "{:?}", pl.line);
        }
        let span = (b.centre - a.centre).dot(&g.axis());
        if g.is_bidirectional() {
            assert!((a.direction + b.direction).norm() < 1e-15);
            assert!(
                (a.direction - g.axis()).norm() < 1e-15,
                "face A is approached along +u"
            );
            assert!((span - (g.calibrated_length_m + 2.0 * BALL)).abs() < 1e-15);
        } else {
            assert!(a.direction == -Vector3::z() && b.direction == -Vector3::z());
            assert!((span - g.calibrated_length_m).abs() < 1e-15);
        }
    }
}

#[test]
fn a_volume_taller_than_wide_is_short_across() {
    // r 80 mm, z 100…300 mm: diagonal sqrt(160² + 200²) = 256.1 mm, 66 % = 169.0 mm; x and y
    // allow 158 mm, the vertical 198 mm. The diagonals rise at 51°: a block's lower face would
    // look 141° from the stylus axis, beyond 135°, so they get step gauges too.
    let v = VerificationVolume {
        radius: 0.08,
        z_min: 0.1,
        z_max: 0.3,
    };
    let plan = plan_length_test(&v, &LengthPlanSettings::default()).unwrap();
    let short: Vec<LineKind> = plan
        .lines
        .iter()
        .filter(|l| !l.reaches_longest_share)
        .map(|l| l.line.kind)
        .collect();
    assert_eq!(short, vec![LineKind::AlongX, LineKind::AlongY]);
    let bidirectional: Vec<bool> = plan.lines.iter().map(|l| l.bidirectional).collect();
    assert_eq!(bidirectional, vec![false, false, false, false, true, true, false]);
    assert_eq!(plan.notes.len(), 7);
}

#[test]
fn plans_refuse_what_they_cannot_do() {
    let bad = VerificationVolume {
        radius: 0.1,
        z_min: 0.2,
        z_max: 0.2,
    };
    assert!(matches!(
        plan_length_test(&bad, &LengthPlanSettings::default()),
        Err(LengthPlanError::InvalidVolume { .. })
    ));
    let s = LengthPlanSettings {
        shortest_m: 0.15,
        ..LengthPlanSettings::default()
    };
    let e = plan_length_test(&volume(), &s).unwrap_err();
    assert!(
        matches!(
            e,
            LengthPlanError::LineTooShort {
                line: LineKind::Vertical,
                ..
            }
        ),
        "{e}"
    );
    for s in [
        LengthPlanSettings {
            lengths_per_line: 1,
            ..Default::default()
        },
        LengthPlanSettings {
            repetitions: 0,
            ..Default::default()
        },
        LengthPlanSettings {
            ball_radius_m: f64::NAN,
            ..Default::default()
        },
        LengthPlanSettings {
            ball_bar_diameter_m: Some(-1.0),
            ..Default::default()
        },
        LengthPlanSettings {
            max_face_polar_rad: 4.0,
            ..Default::default()
        },
    ] {
        assert!(matches!(
            plan_length_test(&volume(), &s),
            Err(LengthPlanError::InvalidSetting(_))
        ));
    }
}

/// Ball-bar touches: on each ball, the ISO directions more than 35° from the stem.
fn ball_bar_touches(
    bar: &BallBar,
    transform: impl Fn(&Vector3<f64>) -> Vector3<f64>,
) -> [Vec<ProbeTouch>; 2] {
    bar.planned_touches(BALL, 35f64.to_radians()).map(|ts| {
        ts.iter()
            .map(|t| ProbeTouch::new(transform(&t.centre), t.direction))
            .collect()
    })
}

fn gauge_touches(g: &LengthGauge, transform: impl Fn(&Vector3<f64>) -> Vector3<f64>) -> [ProbeTouch; 2] {
    g.planned_touches(BALL)
        .map(|t| ProbeTouch::new(transform(&t.centre), t.direction))
}

fn plan_with_bars() -> LengthPlan {
    let s = LengthPlanSettings {
        ball_bar_diameter_m: Some(0.0254),
        ..LengthPlanSettings::default()
    };
    plan_length_test(&volume(), &s).unwrap()
}

#[test]
fn an_ideal_machine_measures_every_length_exactly() {
    let plan = plan_with_bars();
    let probe = QualifiedProbe::nominal(BALL);
    for pl in &plan.lengths {
        let [a, b] = gauge_touches(&pl.gauge, |x| *x);
        let l = measure_gauge(&pl.gauge, &a, &b, &probe).unwrap();
        assert!((l - pl.gauge.calibrated_length_m).abs() < 1e-15);
        let bar = pl.ball_bar.unwrap();
        let [ta, tb] = ball_bar_touches(&bar, |x| *x);
        assert!(ta.len() >= 15 && tb.len() >= 15, "{} {}", ta.len(), tb.len());
        if pl.line == LineKind::Vertical {
            assert_eq!((ta.len(), tb.len()), (20, 25));
        }
        let m = measure_ball_bar(&ta, &tb, &SphereFitSettings::default()).unwrap();
        assert!((m.length_m - bar.calibrated_length_m).abs() < 1e-15);
    }
    // Unusable input is named: the face, the ball and the touch.
    let pl = &plan.lengths[0];
    let [a, b] = gauge_touches(&pl.gauge, |x| *x);
    let e = measure_gauge(&pl.gauge, &a, &ProbeTouch::new(b.centre, -b.direction), &probe).unwrap_err();
    assert!(
        matches!(
            e,
            LengthError::Touch(TouchError::AwayFromSurface { index: 1, .. })
        ),
        "{e}"
    );
    let [ta, mut tb] = ball_bar_touches(&pl.ball_bar.unwrap(), |x| *x);
    tb[4].centre.x = f64::NAN;
    let e = measure_ball_bar(&ta, &tb, &SphereFitSettings::default()).unwrap_err();
    assert!(
        matches!(
            e,
            LengthError::BallTouch {
                ball: 'B',
                source: TouchError::NonFinite { index: 4, .. }
            }
        ),
        "{e}"
    );
    assert!(e.to_string().starts_with("ball B: touch 4"), "{e}");
    let e = measure_ball_bar(&ta[..3], &ta, &SphereFitSettings::default()).unwrap_err();
    assert!(matches!(e, LengthError::Fit { ball: 'A', .. }), "{e}");
}

/// A probe radius error Δr puts each face's surface point Δr too far in: E = −2Δr on every
/// bidirectional length, 0 on the unidirectional (vertical) ones. The ball bar's fits take
/// their own radius: E = 0.
#[test]
fn a_probe_radius_error_shows_on_the_gauge_not_on_the_ball_bar() {
    let plan = plan_with_bars();
    let dr = 0.4e-6;
    let wrong = QualifiedProbe::nominal(BALL + dr);
    for pl in &plan.lengths {
        let [a, b] = gauge_touches(&pl.gauge, |x| *x);
        let e = measure_gauge(&pl.gauge, &a, &b, &wrong).unwrap() - pl.gauge.calibrated_length_m;
        let expected = if pl.gauge.is_bidirectional() {
            -2.0 * dr
        } else {
            0.0
        };
        assert!((e - expected).abs() < 1e-15, "{e}");
        let [ta, tb] = ball_bar_touches(&pl.ball_bar.unwrap(), |x| *x);
        let m = measure_ball_bar(&ta, &tb, &SphereFitSettings::default()).unwrap();
        assert!((m.length_m - pl.ball_bar.unwrap().calibrated_length_m).abs() < 1e-15);
    }
}

/// A reading that lags the motion by β (x' = x − β·d) is a reversal error: the gauge's faces
/// are approached in opposite directions, E = +2β (0 on the unidirectional vertical line);
/// every touch on a ball moves outward along its normal, which a free radius absorbs: E = 0
/// on the ball bar.
#[test]
fn a_reversal_error_shows_on_the_gauge_not_on_the_ball_bar() {
    let plan = plan_with_bars();
    let beta = 1.5e-6;
    let probe = QualifiedProbe::nominal(BALL);
    for pl in &plan.lengths {
        let [a, b] = gauge_touches(&pl.gauge, |x| *x)
            .map(|t| ProbeTouch::new(t.centre - t.direction * beta, t.direction));
        let e = measure_gauge(&pl.gauge, &a, &b, &probe).unwrap() - pl.gauge.calibrated_length_m;
        let expected = if pl.gauge.is_bidirectional() {
            2.0 * beta
        } else {
            0.0
        };
        assert!((e - expected).abs() < 1e-15, "{e}");
        let [ta, tb] = ball_bar_touches(&pl.ball_bar.unwrap(), |x| *x).map(|ts| {
            ts.iter()
                .map(|t| ProbeTouch::new(t.centre - t.direction * beta, t.direction))
                .collect::<Vec<_>>()
        });
        let m = measure_ball_bar(&ta, &tb, &SphereFitSettings::default()).unwrap();
        assert!((m.length_m - pl.ball_bar.unwrap().calibrated_length_m).abs() < 1e-15);
    }
}

/// A machine that scales positions by (1 + ε) about a point o: x' = o + (1 + ε)(x − o).
/// - ball bar: the centres scale, E = ε·L;
/// - block with the nominal probe: the ball centres are L + 2r apart, E = ε·(L + 2r);
/// - block with the probe qualified on the same machine: the reference sphere's ball centres
///   scale too, r_eff = (D/2 + r)(1 + ε) − D/2, so E = ε(L + 2r) − 2ε(D/2 + r) = ε·(L − D);
/// - step gauge probed one way (the vertical line): the probe cancels, E = ε·L.
#[test]
fn a_scale_error_is_eps_times_the_length_on_the_ball_bar() {
    let plan = plan_with_bars();
    let eps = 1e-5;
    let o = Vector3::new(0.03, -0.02, 0.15);
    let scale = |x: &Vector3<f64>| o + (x - o) * (1.0 + eps);
    let d = 0.025;
    let sphere = ReferenceSphere {
        diameter_m: d,
        u_diameter_m: 0.0,
    };
    let qt: Vec<ProbeTouch> = sphere_touches(
        &Vector3::new(0.05, 0.04, 0.17),
        d / 2.0,
        BALL,
        &normals(Layout::Iso10360, 25),
        |_| 0.0,
    )
    .iter()
    .map(|t| ProbeTouch::new(scale(&t.centre), t.direction))
    .collect();
    let qualified = qualify(&qt, &sphere, BALL, &QualificationSettings::default()).unwrap();
    assert!((qualified.effective_radius_m - ((d / 2.0 + BALL) * (1.0 + eps) - d / 2.0)).abs() < 1e-16);
    let nominal = QualifiedProbe::nominal(BALL);
    for pl in &plan.lengths {
        let l = pl.gauge.calibrated_length_m;
        let [a, b] = gauge_touches(&pl.gauge, scale);
        let bi = pl.gauge.is_bidirectional();
        let e = measure_gauge(&pl.gauge, &a, &b, &nominal).unwrap() - l;
        let expected = if bi { eps * (l + 2.0 * BALL) } else { eps * l };
        assert!((e - expected).abs() < 1e-15, "{e} vs {expected}");
        let e = measure_gauge(&pl.gauge, &a, &b, &qualified).unwrap() - l;
        let expected = if bi { eps * (l - d) } else { eps * l };
        assert!((e - expected).abs() < 1e-15, "{e} vs {expected}");
        let [ta, tb] = ball_bar_touches(&pl.ball_bar.unwrap(), scale);
        let m = measure_ball_bar(&ta, &tb, &SphereFitSettings::default()).unwrap();
        assert!(
            (m.length_m - l - eps * l).abs() < 1e-15,
            "{}",
            m.length_m - l - eps * l
        );
    }
}

#[test]
fn the_verdict_holds_at_the_boundary() {
    let mpe = Mpe::new(1.5, 333.0);
    let l = 0.1;
    let at = mpe.value_m(l);
    assert!((at - (1.5 + 100.0 / 333.0) * 1e-6).abs() < 1e-21);
    assert!(mpe.conforms(at, l) && mpe.conforms(-at, l));
    assert!(!mpe.conforms(at.next_up(), l) && !mpe.conforms((-at).next_down(), l));
    // A cap B.
    let capped = Mpe {
        a_um: 2.0,
        k: 100.0,
        b_um: Some(3.0),
    };
    assert!((capped.value_m(0.05) - 2.5e-6).abs() < 1e-21 && (capped.value_m(0.2) - 3e-6).abs() < 1e-21);
    // A record exactly at the MPE conforms, the next float above does not.
    let record = |e: f64| LengthRecord {
        line: LineKind::AlongX,
        length_index: 0,
        repetition: 0,
        calibrated_length_m: l,
        measured_length_m: l + e,
    };
    let e_at = (l + at) - l;
    assert!(judge_lengths(&[record(e_at)], &mpe).unwrap().conforms);
    let over = ((l + at).next_up()) - l;
    assert!(!judge_lengths(&[record(over)], &mpe).unwrap().conforms);
}

#[test]
fn the_report_names_the_worst_case() {
    let plan = plan_length_test(&volume(), &LengthPlanSettings::default()).unwrap();
    let mpe = Mpe::new(1.5, 333.0);
    let mut records = Vec::new();
    for pl in &plan.lengths {
        for repetition in 0..plan.repetitions {
            let l = pl.gauge.calibrated_length_m;
            // 1 µm/m with a sign by repetition; one planted outlier.
            let mut e = 1e-6 * l * if repetition == 1 { -1.0 } else { 1.0 };
            if pl.line == (LineKind::SpaceDiagonal { index: 2 }) && pl.length_index == 3 && repetition == 2 {
                e = -2.5e-6;
            }
            records.push(LengthRecord {
                line: pl.line,
                length_index: pl.length_index,
                repetition,
                calibrated_length_m: l,
                measured_length_m: l + e,
            });
        }
    }
    let report = judge_lengths(&records, &mpe).unwrap();
    assert_eq!(report.results.len(), 105);
    assert!((report.e0_max_m - 2.5e-6).abs() < 1e-15);
    // The longest lengths: 231 mm on the diagonals, 1 µm/m.
    assert!(
        (report.e0_longest_m - 0.231e-6).abs() < 1e-15,
        "{}",
        report.e0_longest_m
    );
    let worst = &report.results[report.worst];
    assert_eq!(
        (
            worst.record.line,
            worst.record.length_index,
            worst.record.repetition
        ),
        (LineKind::SpaceDiagonal { index: 2 }, 3, 2)
    );
    assert_eq!(report.worst_relative, report.worst);
    assert!(!report.conforms && !worst.conforms);
    assert_eq!(report.results.iter().filter(|r| !r.conforms).count(), 1);
    let text = report.worst_case_text();
    assert!(
        text.starts_with("space diagonal 2") && text.contains("length 4") && text.contains("repetition 3"),
        "{text}"
    );
    assert!(text.contains("E = -2.500 µm"), "{text}");
    // Bad input.
    assert_eq!(judge_lengths(&[], &mpe), Err(VerdictError::Empty));
    assert!(matches!(
        judge_lengths(&records, &Mpe::new(1.0, 0.0)),
        Err(VerdictError::InvalidMpe { .. })
    ));
    let mut bad = records.clone();
    bad[7].measured_length_m = f64::NAN;
    assert!(matches!(
        judge_lengths(&bad, &mpe),
        Err(VerdictError::InvalidRecord { index: 7, .. })
    ));
}

/// The lab day on synthetic data: the twin's TP20 law on every touch, a machine with a scale
/// error; the probe qualified with the default map on the same machine (100 touches on a
/// 25 mm sphere down to 100° from the axis); then the 105 gauge lengths. Whatever the
/// pre-travel, E = ε(L − D) on the blocks and ε·L on the vertical step gauge
/// (`a_scale_error_is_eps_times_the_length_on_the_ball_bar`): the map
/// carries the law to every face, also to the diagonals' lower faces 121° from the axis,
/// outside the qualified directions (the seat law extrapolates the twin's law exactly; a real
/// probe's need not: docs/metrology.md).
#[test]
fn the_lab_day_flow_on_synthetic_touches() {
    let p = ProbeSpec::tp20(0, BALL);
    let eps = 1.2e-5;
    let scale = |x: &Vector3<f64>| x * (1.0 + eps);
    let d = 0.025;
    let sphere = ReferenceSphere {
        diameter_m: d,
        u_diameter_m: 0.0,
    };
    let qn = normals(
        Layout::Cap {
            max_polar: 100f64.to_radians(),
        },
        100,
    );
    let qt: Vec<ProbeTouch> = sphere_touches(&Vector3::new(0.05, 0.04, 0.17), d / 2.0, BALL, &qn, |n| {
        p.pretravel(n)
    })
    .iter()
    .map(|t| ProbeTouch::new(scale(&t.centre), t.direction))
    .collect();
    let probe = qualify(
        &qt,
        &sphere,
        BALL,
        &QualificationSettings::with_map(PretravelBasis::default()),
    )
    .unwrap();
    let plan = plan_length_test(&volume(), &LengthPlanSettings::default()).unwrap();
    let mut records = Vec::new();
    let mut outside = 0;
    for pl in &plan.lengths {
        let g = &pl.gauge;
        // The face's touch: the ball centre short of contact by the pre-travel along its normal.
        let touch = |f: &crate::metrology::iso10360_2::GaugeFace| {
            ProbeTouch::new(
                scale(&(f.centre_m + f.normal * (BALL - p.pretravel(&f.normal)))),
                -f.normal,
            )
        };
        outside += usize::from(!probe.map.as_ref().unwrap().covers(&g.face_a.normal, 0.0));
        for repetition in 0..plan.repetitions {
            records.push(LengthRecord {
                line: pl.line,
                length_index: pl.length_index,
                repetition,
                calibrated_length_m: g.calibrated_length_m,
                measured_length_m: measure_gauge(g, &touch(&g.face_a), &touch(&g.face_b), &probe).unwrap(),
            });
        }
    }
    // The diagonals' lower faces (121°) and the vertical step gauge's (0°: the Fibonacci cap's
    // first touch is 6.2° from the axis).
    assert_eq!(outside, 25);
    let report = judge_lengths(&records, &Mpe::new(1.5, 333.0)).unwrap();
    for r in &report.results {
        let l = r.record.calibrated_length_m;
        let expected = if r.record.line == LineKind::Vertical {
            eps * l
        } else {
            eps * (l - d)
        };
        assert!(
            (r.error_m - expected).abs() < 1e-12,
            "{} vs {expected}",
            r.error_m
        );
    }
    // ε(L − D) at 231 mm is 2.47 µm against MPE 2.19 µm: the diagonals' longest fail.
    let worst = &report.results[report.worst];
    assert!(matches!(worst.record.line, LineKind::SpaceDiagonal { .. }) && worst.record.length_index == 4);
    assert!((report.e0_max_m - eps * (0.231 - d)).abs() < 1e-12);
    assert_eq!(report.results.iter().filter(|r| !r.conforms).count(), 12);
}
