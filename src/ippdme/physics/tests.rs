//! The physics machine and the cycle's per-point API it drives, on the ideal physics scenario
//! (no backlash, no clearance, the controller's model the true machine).

use std::path::Path;

use super::*;
use crate::scenario::load_scenario;

const SCENARIO: &str = "tests/data/ippdme/ideal_physics.toml";

fn machine() -> (Scenario, PhysicsMachine) {
    let s = load_scenario(Path::new(SCENARIO)).expect("scenario");
    let urdf = s.load_machine().expect("urdf");
    let drives = super::super::DriveLimits::of(&urdf).expect("drives");
    let limits = AnalyticConfig::from_scenario(&s, drives, s.nominal).expect("limits");
    let m = PhysicsMachine::new(&s, &urdf, TwinConfig::default(), s.nominal, &limits).expect("machine");
    (s, m)
}

fn homed() -> (Scenario, PhysicsMachine) {
    let (s, mut m) = machine();
    m.home(&mut |_| {}, &AtomicBool::new(false)).expect("home");
    (s, m)
}

fn motion() -> Motion {
    Motion {
        speed: 0.010,
        accel: 0.1,
    }
}

/// PtMeas parameters: approach 0.5 mm, search 1 mm, `retract`, probing at `speed` and
/// `accel`, positioning at [`motion`].
fn probing(retract: f64, speed: f64, accel: f64) -> Probing {
    Probing {
        approach: 0.5e-3,
        search: 1e-3,
        retract,
        probing: Motion { speed, accel },
        positioning: motion(),
    }
}

/// The sphere's centre and radius, and the ball's radius (m).
fn sphere(s: &Scenario) -> (Vector3<f64>, f64, f64) {
    let a = &s.artifacts[0];
    (a.center, a.stand.radius, s.ball_radius)
}

#[test]
fn a_touch_of_the_cycle_latches_within_the_pretravel_band() {
    let (s, mut m) = homed();
    let (c, big_r, r) = sphere(&s);
    let never = AtomicBool::new(false);
    let band = m.probe.spec.pretravel_band(6.0);
    for (k, n) in [
        Vector3::z(),
        Vector3::new(1.0, 0.0, 1.0).normalize(),
        Vector3::new(-0.3, 0.8, 0.5).normalize(),
    ]
    .iter()
    .enumerate()
    {
        let p = PlannedPoint {
            sphere: 0,
            normal: *n,
            tip: c + n * (big_r + r),
            direction: -n,
        };
        let prehit = p.tip + n * s.cycle.prehit;
        let mut obs = |_: &MoveSample| {};
        let mut smp = m.sampler(&mut obs, &never);
        // Out above the sphere, across, and in along the normal.
        for to in [
            c + Vector3::z() * (big_r + 0.020),
            c + n * (big_r + 0.020),
            prehit,
        ] {
            m.line(&to, motion(), &mut smp).expect("to the pre-hit point");
        }
        let (trace, l) = m
            .touch(&p, s.cycle, 0.3 * k as f64, &mut smp)
            .expect("twin")
            .expect("a touch");
        assert_eq!(trace.sphere, 0);
        assert!(
            (band.0..=band.1).contains(&l.deflection),
            "deflection {} µm outside the band {:?}",
            l.deflection * 1e6,
            band
        );
        // The true ball centre at the latch is the contact less the deflection along the
        // approach: the ball overlaps the sphere by the deflection.
        let tip = Vector3::from(l.tip);
        let gap = (tip - c).norm() - (big_r + r);
        assert!(
            (gap + l.deflection).abs() < 0.2e-6,
            "point {k}: the ball overlaps by {} µm, the probe deflects by {} µm",
            -gap * 1e6,
            l.deflection * 1e6
        );
        // The cycle retracts to the pre-hit point.
        assert!((m.twin.commanded_tip() - prehit).norm() < 1e-9);
    }
}

#[test]
fn a_blocked_move_of_the_cycle_is_refused_and_the_machine_stays() {
    let (s, mut m) = homed();
    let (c, big_r, r) = sphere(&s);
    let before = (m.twin.commanded_tip(), m.twin.tip(), m.twin.reading().counts);
    let draws = [0.0];
    let mut settings = s.cycle;
    // Routes over the safe height would go out of the stroke: the whole way is blocked.
    settings.safe_height = Some(1.0);
    let mut cycle = Cycle {
        twin: &mut m.twin,
        probe: m.probe,
        parts: &m.parts,
        obstacles: &m.obstacles,
        planned_obstacles: &m.planned,
        settings,
        draws: &draws,
    };
    // The centre of the sphere: no route reaches it.
    let inside = c + Vector3::new(0.0, 0.0, 0.5 * (big_r + r));
    let refused = cycle.move_to(&inside, &mut ()).expect("twin");
    assert!(refused.is_err(), "{refused:?}");
    let after = (m.twin.commanded_tip(), m.twin.tip(), m.twin.reading().counts);
    assert_eq!(before, after);
}

#[test]
fn a_clear_move_of_the_cycle_arrives() {
    let (s, mut m) = homed();
    let (c, big_r, r) = sphere(&s);
    let draws = [0.0];
    let mut cycle = Cycle {
        twin: &mut m.twin,
        probe: m.probe,
        parts: &m.parts,
        obstacles: &m.obstacles,
        planned_obstacles: &m.planned,
        settings: s.cycle,
        draws: &draws,
    };
    let above = c + Vector3::new(0.0, 0.0, big_r + r + 5e-3);
    cycle.move_to(&above, &mut ()).expect("twin").expect("clear");
    assert!((m.twin.commanded_tip() - above).norm() < 1e-12);
    // The ideal twin puts the tip where commanded to well within a micrometre.
    assert!(
        (m.twin.tip() - above).norm() < 1e-6,
        "{} µm",
        (m.twin.tip() - above).norm() * 1e6
    );
}

#[test]
fn goto_through_the_sphere_or_out_of_reach_is_refused_and_nothing_moves() {
    let (s, mut m) = homed();
    let (c, _, _) = sphere(&s);
    let never = AtomicBool::new(false);
    let above = c + Vector3::new(0.0, 0.0, 0.020);
    m.goto(&above, motion(), &mut |_| {}, &never)
        .expect("above the sphere");
    let at = (m.position(), m.twin.reading().counts);
    let below = c - Vector3::new(0.0, 0.0, 0.020);
    let e = m
        .goto(&below, motion(), &mut |_| {}, &never)
        .expect_err("through the sphere");
    assert!(matches!(e, MachineError::Collision { .. }), "{e}");
    let far = Vector3::new(0.0, 0.0, 0.600);
    let e = m
        .goto(&far, motion(), &mut |_| {}, &never)
        .expect_err("out of reach");
    assert!(matches!(e, MachineError::OutOfReach { .. }), "{e}");
    assert_eq!(at, (m.position(), m.twin.reading().counts));
}

#[test]
fn ptmeas_into_air_finds_no_contact_and_returns_to_the_approach_point() {
    let (s, mut m) = homed();
    let (c, big_r, _) = sphere(&s);
    let never = AtomicBool::new(false);
    let p = probing(0.5e-3, 5e-3, 0.25);
    // 5 mm above the top of the sphere: the search of 1 mm ends 4 mm above it.
    let nominal = c + Vector3::new(0.0, 0.0, big_r + 5e-3);
    let e = m
        .ptmeas(&nominal, Some(Vector3::z()), &p, &mut |_| {}, &never)
        .expect_err("air");
    assert!(matches!(e, MachineError::NoContact { .. }), "{e}");
    let approach = nominal + Vector3::z() * (p.approach + s.ball_radius);
    assert!((m.twin.commanded_tip() - approach).norm() < 1e-9);
}

#[test]
fn an_abort_stops_a_goto_short_of_its_target() {
    let (s, mut m) = homed();
    let (c, _, _) = sphere(&s);
    let abort = AtomicBool::new(false);
    let target = c + Vector3::new(0.0, 0.0, 0.020);
    let from = m.position();
    let mut n = 0;
    let e = m
        .goto(
            &target,
            motion(),
            &mut |_| {
                n += 1;
                if n == 50 {
                    abort.store(true, Ordering::SeqCst);
                }
            },
            &abort,
        )
        .expect_err("aborted");
    assert_eq!(e, MachineError::Aborted);
    // 50 samples of 10 ms at up to 10 mm/s, then the stop at 250 mm/s²: short of the target.
    let went = (m.position() - from).norm();
    assert!(went < 6e-3 && went > 0.5e-3, "{} mm", went * 1e3);
    assert!((m.position() - target).norm() > 5e-3);
}

/// A PtMeas whose stop after the trigger would run past the stylus's overtravel fails every
/// touch: refused before anything moves, the stop counted as the cycle counts it (pre-travel,
/// latency at the speed, then v²/(2a)). v²/(2a) alone 1 µm inside the overtravel is refused;
/// at the same speed with a stop of 0.2 mm the point is probed. (A stop of nearly the whole
/// overtravel is refused by the cycle anyway: the undeflected stylus would run into the
/// sphere.)
#[test]
fn a_ptmeas_that_would_stop_past_the_overtravel_is_refused_before_it_moves() {
    let (s, mut m) = homed();
    let (c, big_r, r) = sphere(&s);
    let never = AtomicBool::new(false);
    let spec = m.probe.spec;
    let v = 10e-3;
    let extra = spec.pretravel_band(6.0).1 + v * spec.latency;
    assert!(extra > 2e-6, "{extra}");
    let stopping_in = |stop: f64| probing(0.5e-3, v, v * v / (2.0 * stop));
    let nominal = c + Vector3::z() * big_r;
    let at = (m.position(), m.twin.reading().counts);
    let e = m
        .ptmeas(
            &nominal,
            Some(Vector3::z()),
            &stopping_in(spec.overtravel - 1e-6),
            &mut |_| {},
            &never,
        )
        .expect_err("past the overtravel");
    let MachineError::PastOvertravel { stop, overtravel } = e else {
        panic!("{e}");
    };
    assert_eq!(overtravel, spec.overtravel);
    assert!((stop - (spec.overtravel - 1e-6 + extra)).abs() < 1e-12, "{stop}");
    assert_eq!(at, (m.position(), m.twin.reading().counts));
    let p = m
        .ptmeas(
            &nominal,
            Some(Vector3::z()),
            &stopping_in(0.2e-3),
            &mut |_| {},
            &never,
        )
        .expect("inside the overtravel");
    assert!(
        (p.centre - (c + Vector3::z() * (big_r + r))).norm() < 10e-6,
        "{:?}",
        p.centre
    );
}

/// `Retract(0)` reports the point and ends clear of the surface (the largest pre-travel and
/// 10 µm out along the probing direction), not in a Collision of its own return move; the
/// machine then moves on.
#[test]
fn a_ptmeas_with_no_retract_reports_its_point_and_ends_clear_of_the_sphere() {
    let (s, mut m) = homed();
    let (c, big_r, r) = sphere(&s);
    let never = AtomicBool::new(false);
    let p = probing(0.0, 5e-3, 0.25);
    let nominal = c + Vector3::z() * big_r;
    let got = m
        .ptmeas(&nominal, Some(Vector3::z()), &p, &mut |_| {}, &never)
        .expect("a point");
    assert!(
        (got.centre - (c + Vector3::z() * (big_r + r))).norm() < 10e-6,
        "{:?}",
        got.centre
    );
    let clear = m.probe.spec.pretravel_band(6.0).1 + RETRACT_CLEARANCE;
    let end = m.twin.commanded_tip();
    assert!(
        (end - (got.centre + Vector3::z() * clear)).norm() < 1e-9,
        "{end:?}"
    );
    m.goto(&(end + Vector3::z() * 5e-3), motion(), &mut |_| {}, &never)
        .expect("up");
}

/// An AbortE in the stop after a trigger leaves the ball inside the sphere (the stop cut
/// short): a move out of the sphere is then allowed, and a move further into it still
/// refused. The abort is set at the first sample whose ball overlaps the sphere: at 1 mm/s
/// and 10 mm/s² the stop runs 50 µm past the trigger for 100 ms, some 10 samples.
#[test]
fn after_an_abort_in_the_stop_window_the_ball_may_leave_the_sphere() {
    let (s, mut m) = homed();
    let (c, big_r, r) = sphere(&s);
    let abort = AtomicBool::new(false);
    let p = probing(0.5e-3, 1e-3, 0.01);
    let nominal = c + Vector3::z() * big_r;
    let e = m
        .ptmeas(
            &nominal,
            Some(Vector3::z()),
            &p,
            &mut |sample| {
                if (sample.position - c).norm() < big_r + r - 5e-6 {
                    abort.store(true, Ordering::SeqCst);
                }
            },
            &abort,
        )
        .expect_err("aborted");
    assert_eq!(e, MachineError::Aborted);
    let at = m.twin.commanded_tip();
    let depth = big_r + r - (at - c).norm();
    assert!(depth > 5e-6 && depth < 60e-6, "{} µm in", depth * 1e6);
    abort.store(false, Ordering::SeqCst);
    let never = AtomicBool::new(false);
    let down = at - Vector3::z() * 0.1e-3;
    let e = m
        .goto(&down, motion(), &mut |_| {}, &never)
        .expect_err("further in");
    assert!(matches!(e, MachineError::Collision { .. }), "{e}");
    m.goto(&(at + Vector3::z() * 2e-3), motion(), &mut |_| {}, &never)
        .expect("out of the sphere");
}
