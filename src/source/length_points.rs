//! The ISO 10360-2 length test made of a source's own touches ([`measure_length_points`]):
//! every gauge face and ball-bar point of the plan becomes a planned point (the ball centre at
//! contact, approached along the face's or ball's inward normal) and the source measures them
//! as it measures a calibration plan. The analytic machines read their gauges this way, so a
//! gauge reading carries what their calibration touches carry: the encoder noise, and on the
//! machine with backlash each carriage on the flank its statics decide.

use super::{MIN_BALL_POINTS, Measured, SourceError, TouchSource};
use crate::identify::Touch;
use crate::mechanics::true_bearing;
use crate::metrology::ProbeTouch;
use crate::metrology::iso10360_2::{
    Bearing, LengthMiss, LengthPlan, LengthReading, LengthReadings, LengthTruth,
};
use crate::plan::PlannedPoint;
use crate::scenario::Scenario;

/// Random stream of repeat 0's length readings by [`measure_length_points`]; repeat `r` uses
/// this − r (apart from the calibration plans' streams, the repeat numbers).
pub const LENGTH_STREAM: u64 = u64::MAX - 1;

/// A ball bar's points on an exact probe stay this far (rad) from the direction of the other
/// ball, where the bar meets the ball (35° keeps 20 of the 25 on a vertical bar's lower ball).
pub const BALL_BAR_STEM_CLEARANCE_RAD: f64 = 35.0 * std::f64::consts::PI / 180.0;

/// What one planned point of the length test is: (length, repetition, ball bar?, A or B).
type Role = (usize, usize, bool, usize);

fn planned_point(t: &ProbeTouch) -> PlannedPoint {
    let d = t.direction.normalize();
    PlannedPoint {
        sphere: 0,
        normal: -d,
        tip: t.centre,
        direction: d,
    }
}

/// The length test of `plan` in Monte-Carlo repeat `repeat` from `source`'s touches of its
/// faces and balls (module docs), with a ball of the scenario's radius. A point the source
/// cannot touch is a miss of its line: a gauge without both faces, a ball bar with fewer than
/// [`MIN_BALL_POINTS`] points on a ball, else a ball-bar point measured without.
pub fn measure_length_points<S: TouchSource + ?Sized>(
    source: &S,
    scenario: &Scenario,
    plan: LengthPlan,
    repeat: u64,
) -> Result<LengthReadings, SourceError> {
    let r = scenario.ball_radius;
    let mut points = Vec::new();
    let mut roles: Vec<Role> = Vec::new();
    for (k, planned) in plan.lengths.iter().enumerate() {
        let bar = planned
            .ball_bar
            .as_ref()
            .map(|b| b.planned_touches(r, BALL_BAR_STEM_CLEARANCE_RAD));
        for rep in 0..plan.repetitions {
            for (which, t) in planned.gauge.planned_touches(r).iter().enumerate() {
                points.push(planned_point(t));
                roles.push((k, rep, false, which));
            }
            for (which, ball) in bar.iter().flatten().enumerate() {
                for t in ball {
                    points.push(planned_point(t));
                    roles.push((k, rep, true, which));
                }
            }
        }
    }
    let Measured {
        touches,
        misses: missed,
        truth,
        ..
    } = source.measure(scenario, &points, LENGTH_STREAM.wrapping_sub(repeat))?;
    let (n, reps) = (plan.lengths.len(), plan.repetitions);
    let mut gauges: Vec<Vec<[Option<Read>; 2]>> = vec![vec![[None, None]; reps]; n];
    let mut balls: Vec<Vec<[Vec<Read>; 2]>> = vec![vec![[Vec::new(), Vec::new()]; reps]; n];
    for (t, tr) in touches.iter().zip(&truth) {
        let (k, rep, is_bar, which) = roles[tr.index];
        let t = (
            Touch { sphere: 0, ..*t },
            true_bearing(&tr.flank, tr.screw_force.as_ref()),
        );
        if is_bar {
            balls[k][rep][which].push(t);
        } else {
            gauges[k][rep][which] = Some(t);
        }
    }
    // Per length and repetition: the first miss of each face, every miss on the balls.
    let mut face_miss: Vec<Vec<[Option<String>; 2]>> = vec![vec![[None, None]; reps]; n];
    let mut ball_miss: Vec<Vec<Vec<String>>> = vec![vec![Vec::new(); reps]; n];
    for m in &missed {
        let (k, rep, is_bar, which) = roles[m.index];
        if is_bar {
            ball_miss[k][rep].push(format!("ball {}: {}", ['A', 'B'][which], m.reason));
        } else {
            face_miss[k][rep][which].get_or_insert_with(|| m.reason.to_string());
        }
    }
    let mut readings = Vec::with_capacity(n);
    let mut misses = Vec::new();
    for (k, planned) in plan.lengths.iter().enumerate() {
        let mut out = Vec::new();
        for rep in 0..reps {
            let miss = |what: &'static str, reason: String| LengthMiss {
                length: k,
                line: planned.line,
                repetition: rep,
                what,
                reason,
            };
            let gauge = match &gauges[k][rep] {
                [Some(a), Some(b)] => Some([*a, *b]),
                _ => {
                    let [a, b] = &face_miss[k][rep];
                    let reason = match (a, b) {
                        (Some(e), _) => format!("face A: {e}"),
                        (None, Some(e)) => format!("face B: {e}"),
                        (None, None) => "not touched".into(),
                    };
                    misses.push(miss("gauge", reason));
                    None
                }
            };
            let mut bar = std::mem::take(&mut balls[k][rep]);
            if planned.ball_bar.is_some() {
                let lacking = std::mem::take(&mut ball_miss[k][rep]);
                let first = lacking.first().cloned();
                bar = ball_bar_or_miss(bar, first.as_deref(), lacking, &miss, &mut misses);
            }
            push_reading(&mut out, rep, gauge, bar);
        }
        readings.push(out);
    }
    Ok(LengthReadings {
        plan,
        readings,
        misses,
    })
}

/// A touch of the length test and the true bearing at it.
pub(super) type Read = (Touch, Bearing);

/// A repetition's ball-bar points `bar`, kept when each ball has [`MIN_BALL_POINTS`] or more
/// (its points without a touch, `lacking`, then misses of their own); else none, and one miss
/// of the ball bar naming the first point's (`first`). `miss(what, why)` makes a miss of the
/// repetition.
pub(super) fn ball_bar_or_miss(
    bar: [Vec<Read>; 2],
    first: Option<&str>,
    lacking: Vec<String>,
    miss: &dyn Fn(&'static str, String) -> LengthMiss,
    misses: &mut Vec<LengthMiss>,
) -> [Vec<Read>; 2] {
    let few = bar.iter().map(Vec::len).min().unwrap_or(0);
    if few >= MIN_BALL_POINTS {
        misses.extend(lacking.into_iter().map(|e| miss("ball-bar point", e)));
        return bar;
    }
    let fewer = format!("{few} points on a ball, fewer than {MIN_BALL_POINTS}");
    misses.push(miss(
        "ball bar",
        match first {
            Some(w) => format!("{fewer} (first miss: {w})"),
            None => fewer,
        },
    ));
    [Vec::new(), Vec::new()]
}

/// Add repetition `rep`'s reading to `out` when it read the gauge or the ball bar.
pub(super) fn push_reading(
    out: &mut Vec<LengthReading>,
    rep: usize,
    gauge: Option<[Read; 2]>,
    bar: [Vec<Read>; 2],
) {
    if gauge.is_some() || !bar[0].is_empty() {
        let split = |ball: &[Read]| -> (Vec<Touch>, Vec<Bearing>) { ball.iter().copied().unzip() };
        let (a, ta) = split(&bar[0]);
        let (b, tb) = split(&bar[1]);
        out.push(LengthReading {
            repetition: rep,
            gauge: gauge.map(|g| [g[0].0, g[1].0]),
            bar: [a, b],
            truth: LengthTruth {
                gauge: gauge.map(|g| [g[0].1, g[1].1]),
                bar: [ta, tb],
            },
        });
    }
}
