//! The ISO 10360-2 length test on the twin ([`PhysicsSource::length_test`]): each planned
//! length's gauge block, then its ball bar, set up alone in the work volume where the plan has
//! them ([`crate::probe::gauge`]) and probed by the cycle, every repetition in turn (face A,
//! face B; ball A's points, ball B's), on a twin homed for each set-up. The controller plans the
//! moves through the model it is given (after a calibration, the calibrated one: the machine a
//! lab accepts); the readings are the latched encoder counts, evaluated afterwards through each
//! model as the analytic test's are.
//!
//! As for the calibration plans, the machine's motion is deterministic and each Monte-Carlo
//! repeat re-latches the recorded approaches with its own draws of the probe's scatter.

use std::sync::{Arc, OnceLock};

use rayon::prelude::*;

use super::SourceError;
use super::length_points::{Read, ball_bar_or_miss, push_reading};
use super::physics::PhysicsSource;
use super::progress::Counted;
use crate::cycle::{Cycle, CycleRun};
use crate::identify::Touch;
use crate::kinematics::Params;
use crate::metrology::iso10360_2::{LengthMiss, LengthReadings};
use crate::metrology::iso10360_2::{LengthPlan, PlannedLength};
use crate::plan::PlannedPoint;
use crate::probe::gauge::{ball_bar_obstacles, gauge_obstacles};
use crate::probe::scatter_draws;
use crate::scenario::Scenario;
use crate::simulate::rng_for;
use crate::twin::Twin;

/// The streams of the length test's scatter draws on the twin: set-up `s`, repeat `r` draws
/// from stream `LENGTH_TWIN_STREAM + s·2^20 + r` (apart from the plans' streams, the repeat
/// numbers).
pub const LENGTH_TWIN_STREAM: u64 = 1 << 62;

/// A ball of a ball bar is measured from at least this many of its points (a free-radius
/// sphere fit needs 4; one more checks it).
pub const MIN_BALL_POINTS: usize = 5;

/// A twin ball bar's points stay this far (rad) from the direction of the other ball: on its
/// Ø 10 mm balls the Ø 6 mm bar ([`crate::probe::gauge::BAR_DIAMETER_M`]) keeps the stylus ball
/// (centre 6 mm from the ball's) the move margin away only past ~45° from the bar's axis
/// (6 mm · sin θ > 3 + 1 + 0.2 mm); 50° leaves room for the approach's overrun.
pub const TWIN_BALL_BAR_STEM_CLEARANCE_RAD: f64 = 50.0 * std::f64::consts::PI / 180.0;

/// The label of the length test's progress.
const LABEL: &str = "ISO 10360-2";

/// What a set-up measures.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Standard {
    Gauge,
    BallBar,
}

/// One set-up: one planned length's gauge or ball bar and its points, every repetition.
#[derive(Debug, Clone)]
pub(super) struct Setup {
    length: usize,
    standard: Standard,
    /// The points in the order they are probed, and per point its repetition and which face
    /// or ball (0 = A, 1 = B).
    points: Vec<PlannedPoint>,
    roles: Vec<(usize, usize)>,
    /// Why the set-up cannot be probed at all (a step gauge), when it cannot.
    refused: Option<String>,
}

/// The set-ups of `plan` with a stylus ball of radius `r` (m): per planned length its gauge
/// (artifact `2k`) and its ball bar (artifacts `2k`, `2k + 1`).
fn setups(plan: &LengthPlan, r: f64) -> Vec<(Setup, Vec<crate::probe::Obstacle>)> {
    let mut out = Vec::new();
    for (k, planned) in plan.lengths.iter().enumerate() {
        out.push(gauge_setup(k, planned, plan.repetitions, r));
        if let Some(bar) = &planned.ball_bar {
            let [ta, tb] = bar.planned_touches(r, TWIN_BALL_BAR_STEM_CLEARANCE_RAD);
            let (mut points, mut roles) = (Vec::new(), Vec::new());
            for rep in 0..plan.repetitions {
                for (ball, touches) in [&ta, &tb].into_iter().enumerate() {
                    for t in touches {
                        points.push(PlannedPoint {
                            sphere: 2 * k + ball,
                            normal: -t.direction,
                            tip: t.centre,
                            direction: t.direction,
                        });
                        roles.push((rep, ball));
                    }
                }
            }
            let setup = Setup {
                length: k,
                standard: Standard::BallBar,
                points,
                roles,
                refused: None,
            };
            out.push((setup, ball_bar_obstacles(bar, 2 * k)));
        }
    }
    out
}

fn gauge_setup(
    k: usize,
    planned: &PlannedLength,
    repetitions: usize,
    r: f64,
) -> (Setup, Vec<crate::probe::Obstacle>) {
    let faces = [planned.gauge.face_a, planned.gauge.face_b];
    let (mut points, mut roles) = (Vec::new(), Vec::new());
    for rep in 0..repetitions {
        for (face, f) in faces.iter().enumerate() {
            points.push(PlannedPoint {
                sphere: 2 * k,
                normal: f.normal,
                tip: f.centre_m + f.normal * r,
                direction: -f.normal,
            });
            roles.push((rep, face));
        }
    }
    let obstacles = gauge_obstacles(&planned.gauge, 2 * k);
    let refused = obstacles.is_none().then(|| {
        "a step gauge (its two faces on the line look the same way, the lower one below the upper on the line): not set up on the twin, which models gauge blocks and ball bars only, so not probed; that a hanging stylus cannot reach the lower face past the upper is an argument from the plan's geometry, not checked by the cycle (nor against the effector or the columns)".to_string()
    });
    let setup = Setup {
        length: k,
        standard: Standard::Gauge,
        points,
        roles,
        refused,
    };
    (setup, obstacles.unwrap_or_default())
}

/// One set-up as run: its recorded approaches (`None` when refused).
pub(super) type SetupRun = (Setup, Option<CycleRun>);

/// The length test's runs through one controller model, made once and kept for the repeats.
pub(super) type LengthRuns = (Vec<u64>, Arc<OnceLock<Result<Vec<SetupRun>, SourceError>>>);

fn key(controller: &Params, plan: &LengthPlan) -> Vec<u64> {
    controller
        .rod
        .iter()
        .chain(&controller.dq)
        .chain(std::iter::once(&controller.probe))
        .map(|v| v.to_bits())
        .chain([plan.lengths.len() as u64, plan.repetitions as u64])
        .collect()
}

impl PhysicsSource {
    /// Run every set-up of `plan` through the controller model `controller`, in parallel.
    fn run_lengths(
        &self,
        scenario: &Scenario,
        plan: &LengthPlan,
        controller: &Params,
    ) -> Result<Vec<SetupRun>, SourceError> {
        let setups = setups(plan, self.probe().spec.ball_radius);
        let settings = length_cycle(scenario, controller);
        let total: usize = setups
            .iter()
            .filter(|(s, _)| s.refused.is_none())
            .map(|(s, _)| s.points.len())
            .sum();
        if let Some((p, label)) = self.progress_of() {
            p.plan_started(&format!("{label}, {LABEL}"), total);
        }
        let runs = setups
            .into_par_iter()
            .enumerate()
            .map(|(i, (setup, obstacles))| {
                if setup.refused.is_some() {
                    return Ok((setup, None));
                }
                let mut twin = Twin::with_controller(self.machine().clone(), self.config(), *controller)
                    .map_err(SourceError::Twin)?;
                let draws = scatter_draws(&mut rng_for(scenario.seed, stream(i, 0)), setup.points.len());
                let mut cycle = Cycle {
                    twin: &mut twin,
                    probe: *self.probe(),
                    parts: self.parts(),
                    obstacles: &obstacles,
                    planned_obstacles: &obstacles,
                    settings,
                    draws: &draws,
                };
                // Before the standard is set up, the machine is parked above its first point
                // (from home the tip could be where the post goes), at the height the cycle
                // re-routes over it.
                let first = setup.points[0].tip;
                let park = nalgebra::Vector3::new(first.x, first.y, cycle.safe_height());
                cycle.obstacles = &[];
                cycle.planned_obstacles = &[];
                if let Err(refusal) = cycle.move_to(&park, &mut ()).map_err(SourceError::Twin)? {
                    let mut setup = setup;
                    setup.refused = Some(format!(
                        "the machine cannot park above the first point: {refusal:?}"
                    ));
                    return Ok((setup, None));
                }
                cycle.obstacles = &obstacles;
                cycle.planned_obstacles = &obstacles;
                let order: Vec<usize> = (0..setup.points.len()).collect();
                let run = match self.progress_of() {
                    None => cycle.run_plan(&setup.points, &order, &mut ()),
                    Some((progress, label)) => {
                        let label = format!("{label}, {LABEL}");
                        let mut counted = Counted {
                            inner: &mut (),
                            progress: progress.as_ref(),
                            label: &label,
                            open: false,
                        };
                        cycle.run_plan(&setup.points, &order, &mut counted)
                    }
                }
                .map_err(SourceError::Twin)?;
                Ok((setup, Some(run)))
            })
            .collect::<Result<Vec<_>, SourceError>>();
        if let Some((p, label)) = self.progress_of() {
            p.plan_finished(&format!("{label}, {LABEL}"));
        }
        runs
    }

    /// The length test of `plan` on the twin in Monte-Carlo repeat `repeat`, the moves planned
    /// through `controller` (module docs). Run once per controller model; each repeat re-latches.
    pub fn length_test(
        &self,
        scenario: &Scenario,
        plan: &LengthPlan,
        controller: &Params,
        repeat: u64,
    ) -> Result<LengthReadings, SourceError> {
        let slot = self.length_slot(key(controller, plan));
        let runs = match slot.get_or_init(|| self.run_lengths(scenario, plan, controller)) {
            Ok(r) => r,
            Err(e) => return Err(e.clone()),
        };
        let n = plan.lengths.len();
        let reps = plan.repetitions;
        // Per length, per repetition: the gauge's two touches and each ball's touches.
        let mut gauges: Vec<Vec<[Option<Read>; 2]>> = vec![vec![[None, None]; reps]; n];
        let mut balls: Vec<Vec<[Vec<Read>; 2]>> = vec![vec![[Vec::new(), Vec::new()]; reps]; n];
        let mut misses = Vec::new();
        let mut why: Vec<Vec<Option<String>>> = vec![vec![None; reps]; 2 * n];
        // The ball-bar points without a touch (length, repetition, why).
        let mut point_misses: Vec<(usize, usize, String)> = Vec::new();
        for (i, (setup, run)) in runs.iter().enumerate() {
            let slot_of = |s: &Setup| 2 * s.length + usize::from(s.standard == Standard::BallBar);
            let Some(run) = run else {
                for r in why[slot_of(setup)].iter_mut() {
                    *r = setup.refused.clone();
                }
                continue;
            };
            let z = scatter_draws(&mut rng_for(scenario.seed, stream(i, repeat)), setup.points.len());
            for t in &run.traces {
                let l = t
                    .latch(self.probe(), z[t.index])
                    .map_err(|error| SourceError::Latch {
                        index: t.index,
                        error,
                    })?;
                let touch = (
                    Touch {
                        q: l.q,
                        sphere: t.sphere,
                        approach: Some(t.direction.into()),
                    },
                    crate::mechanics::true_bearing(&l.flank, Some(&l.screw_force)),
                );
                let (rep, which) = setup.roles[t.index];
                match setup.standard {
                    Standard::Gauge => gauges[setup.length][rep][which] = Some(touch),
                    Standard::BallBar => balls[setup.length][rep][which].push(touch),
                }
            }
            for m in &run.misses {
                let (rep, which) = setup.roles[m.index];
                let part = match setup.standard {
                    Standard::Gauge => ["face A", "face B"][which],
                    Standard::BallBar => ["ball A", "ball B"][which],
                };
                let reason = format!("{part}: {}", named(&m.reason.to_string(), setup));
                if setup.standard == Standard::BallBar {
                    point_misses.push((setup.length, rep, reason.clone()));
                }
                let w = &mut why[slot_of(setup)][rep];
                if w.is_none() {
                    *w = Some(reason);
                }
            }
        }
        let mut readings = Vec::with_capacity(n);
        for k in 0..n {
            let mut out = Vec::new();
            for rep in 0..reps {
                let gauge = match &gauges[k][rep] {
                    [Some(a), Some(b)] => Some([*a, *b]),
                    _ => {
                        misses.push(LengthMiss {
                            length: k,
                            line: plan.lengths[k].line,
                            repetition: rep,
                            what: "gauge",
                            reason: why[2 * k][rep].clone().unwrap_or_else(|| "not touched".into()),
                        });
                        None
                    }
                };
                let mut bar = std::mem::take(&mut balls[k][rep]);
                if plan.lengths[k].ball_bar.is_some() {
                    // Measured from the points it has: say which it lacks.
                    let lacking = point_misses
                        .iter()
                        .filter(|(l, r, _)| *l == k && *r == rep)
                        .map(|(_, _, reason)| reason.clone())
                        .collect();
                    let miss = |what: &'static str, reason: String| LengthMiss {
                        length: k,
                        line: plan.lengths[k].line,
                        repetition: rep,
                        what,
                        reason,
                    };
                    let first = why[2 * k + 1][rep].clone();
                    bar = ball_bar_or_miss(bar, first.as_deref(), lacking, &miss, &mut misses);
                }
                push_reading(&mut out, rep, gauge, bar);
            }
            readings.push(out);
        }
        Ok(LengthReadings {
            plan: plan.clone(),
            readings,
            misses,
        })
    }
}

/// `text` (a cycle's reason) with the set-up's artifacts by their names in the length test
/// (the cycle numbers them from 1): `gauge 2k+1` is the gauge and its stem the post; `sphere
/// 2k+1` and `2k+2` a ball bar's balls A and B, the stem of A the bar and its post.
fn named(text: &str, setup: &Setup) -> String {
    let (a, b) = (2 * setup.length + 1, 2 * setup.length + 2);
    let names = match setup.standard {
        Standard::Gauge => vec![
            (format!("the stem of sphere {a}"), "the gauge's post"),
            (format!("gauge {a}"), "the gauge"),
            (format!("sphere {a}"), "the gauge"),
        ],
        Standard::BallBar => vec![
            (format!("the stem of sphere {a}"), "the ball bar's bar or post"),
            (format!("sphere {a}"), "ball A"),
            (format!("sphere {b}"), "ball B"),
        ],
    };
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    'scan: while !rest.is_empty() {
        for (from, to) in &names {
            if let Some(after) = rest.strip_prefix(from.as_str())
                && !after.starts_with(|c: char| c.is_ascii_digit())
            {
                out.push_str(to);
                rest = after;
                continue 'scan;
            }
        }
        let c = rest.chars().next().expect("not empty");
        out.push(c);
        rest = &rest[c.len_utf8()..];
    }
    out
}

/// The cycle's settings for the length test through `controller`: the scenario's, but through
/// a calibrated model (not the nominal one) the tip is where the controller believes it to a
/// few µm, so the pre-hit and search distances are at most the default cycle's (0.5 and
/// 1 mm, or twice the scenario's move margin when that is wider) even where the scenario widens
/// them for its uncalibrated machine.
fn length_cycle(scenario: &Scenario, controller: &Params) -> crate::cycle::CycleSettings {
    let mut s = scenario.cycle;
    if *controller != scenario.nominal {
        let d = crate::cycle::CycleSettings::default();
        // The move margin stays below the pre-hit (as the scenario's check demands).
        s.prehit = s.prehit.min(d.prehit.max(2.0 * s.margin));
        s.search = s.search.min(d.search.max(2.0 * s.margin));
    }
    s
}

/// The stream of set-up `setup`'s draws in repeat `repeat`.
fn stream(setup: usize, repeat: u64) -> u64 {
    LENGTH_TWIN_STREAM + ((setup as u64) << 20) + repeat
}

#[cfg(test)]
mod tests {
    use super::*;

    fn setup(length: usize, standard: Standard) -> Setup {
        Setup {
            length,
            standard,
            points: Vec::new(),
            roles: Vec::new(),
            refused: None,
        }
    }

    /// Review finding: a scenario's `margin_mm = 0.6` (valid beside its 3 mm pre-hit) lost the
    /// whole length test on the twin, the pre-hit capped at 0.5 mm inside the move margin.
    #[test]
    fn through_a_calibration_the_prehit_is_capped_but_stays_above_the_move_margin() {
        // The lab day with the 3 mm pre-hit and search it had before it located its spheres.
        let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/acceptance.toml"))
            .unwrap()
            .replace("[cycle]\n", "[cycle]\nprehit_mm = 3.0\nsearch_mm = 3.0\n");
        let wide = text.replace("prehit_mm = 3.0\n", "prehit_mm = 3.0\nmargin_mm = 0.6\n");
        assert_ne!(wide, text);
        let mut calibrated = crate::scenario::parse_scenario(&text, "a.toml").unwrap().nominal;
        calibrated.rod[0] += 1e-4;
        for (t, prehit, search) in [(&text, 0.5e-3, 1.0e-3), (&wide, 1.2e-3, 1.2e-3)] {
            let s = crate::scenario::parse_scenario(t, "a.toml").unwrap();
            let c = length_cycle(&s, &calibrated);
            assert!(c.prehit > c.margin && c.search > c.margin, "{c:?}");
            assert!(
                (c.prehit - prehit).abs() < 1e-15 && (c.search - search).abs() < 1e-15,
                "{c:?}"
            );
            // Through the nominal model (no calibration to trust): the scenario's cycle.
            let n = length_cycle(&s, &s.nominal);
            assert!(n.prehit == s.cycle.prehit && n.search == s.cycle.search);
        }
    }

    #[test]
    fn a_reason_names_the_set_up_s_standards_not_the_cycle_s_numbers() {
        let bar = setup(5, Standard::BallBar);
        assert_eq!(
            named(
                "the effector would come within 0.2 mm of sphere 12, then sphere 11",
                &bar
            ),
            "the effector would come within 0.2 mm of ball B, then ball A"
        );
        assert_eq!(
            named("the ball would hit the stem of sphere 11", &bar),
            "the ball would hit the ball bar's bar or post"
        );
        // Another number is left alone: sphere 111 is not sphere 11.
        assert_eq!(named("sphere 111", &bar), "sphere 111");
        let gauge = setup(0, Standard::Gauge);
        assert_eq!(
            named(
                "the stylus would come within 0.1 mm of gauge 1; the stem of sphere 1",
                &gauge
            ),
            "the stylus would come within 0.1 mm of the gauge; the gauge's post"
        );
    }

    /// Review finding: a step gauge's refusal said the effector "would meet a column" as fixed
    /// text, a collision no check made (no step gauge is set up, no move made). The reason says
    /// what is known and that it was not checked.
    #[test]
    fn a_step_gauge_s_reason_claims_no_collision_the_cycle_did_not_check() {
        use crate::metrology::iso10360_2::{LengthGauge, LineKind};
        use nalgebra::Vector3;
        let (mid, up) = (Vector3::new(0.0, 0.0, 0.18), Vector3::z());
        let planned = |gauge| PlannedLength {
            line: LineKind::Vertical,
            length_index: 0,
            gauge,
            ball_bar: None,
        };
        let step = planned(LengthGauge::unidirectional(&mid, &up, 0.05, &up));
        let (setup, obstacles) = gauge_setup(0, &step, 3, 0.005);
        let why = setup.refused.expect("a step gauge is refused");
        assert!(obstacles.is_empty());
        assert!(why.starts_with("a step gauge"), "{why}");
        assert!(!why.contains("would meet"), "{why}");
        assert!(why.contains("not set up") && why.contains("not checked"), "{why}");
        let block = planned(LengthGauge::block(&mid, &up, 0.05));
        assert_eq!(gauge_setup(0, &block, 3, 0.005).0.refused, None);
    }
}
