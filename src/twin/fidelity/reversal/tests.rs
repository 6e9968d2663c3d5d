//! Tests of check (g).

use super::*;

fn shipped(friction: f64) -> Mechanism {
    shipped_with_play(10e-6, 10e-6, Some(friction))
}

/// The shipped machine with `radial`/`axial` play (m) on every rod end and the default
/// friction.
fn with_play(radial: f64, axial: f64) -> Mechanism {
    shipped_with_play(radial, axial, None)
}

fn mu() -> f64 {
    crate::mechanism::DEFAULT_SOCKET_FRICTION
}

/// On a sphere of radius 5 µm with μ = 0.1 (cone 5.71°): a load 3° from the normal holds
/// the ball, one 30° from it slides it toward the load's tangential part (and not one the
/// other way, nor past the edge), one pulling off the wall carries it along the load.
#[test]
fn the_referee_knows_coulombs_cases_in_a_step() {
    let region = PlayRegion::Ellipsoid {
        axis: Vector3::x(),
        a: 5e-6,
        r: 5e-6,
    };
    let x0 = Vector3::new(0.0, 0.0, 5e-6);
    let at = |deg: f64| Vector3::new(deg.to_radians().sin(), 0.0, deg.to_radians().cos());
    let on_wall = |deg: f64| at(deg) * 5e-6;
    let (case, _, _, _, ok) = judge_step(&region, 0.1, &(0.5 * at(3.0)), 0.0, &x0, &x0).unwrap();
    assert_eq!(case, MotionCase::Stick);
    assert!(ok);
    let (_, _, _, _, ok) = judge_step(&region, 0.1, &(0.5 * at(3.0)), 0.0, &x0, &on_wall(0.01)).unwrap();
    assert!(!ok, "a stuck ball that moved passed");
    let f = 0.5 * at(30.0);
    let (case, _, _, _, ok) = judge_step(&region, 0.1, &f, 0.0, &x0, &on_wall(1.0)).unwrap();
    assert_eq!(case, MotionCase::Slide);
    assert!(ok);
    let (_, _, _, _, ok) = judge_step(&region, 0.1, &f, 0.0, &x0, &on_wall(-1.0)).unwrap();
    assert!(!ok, "a slide against the load passed");
    let (_, _, _, _, ok) = judge_step(&region, 0.1, &f, 0.0, &x0, &x0).unwrap();
    assert!(!ok, "a ball that stayed outside the cone passed");
    let (_, _, _, _, ok) = judge_step(&region, 0.1, &f, 0.0, &x0, &on_wall(28.0)).unwrap();
    assert!(!ok, "a slide past the cone's edge passed");
    let f = -0.5 * at(10.0);
    let x1 = x0 + f.normalize() * 1e-7;
    let (case, _, _, _, ok) = judge_step(&region, 0.1, &f, 0.0, &x0, &x1).unwrap();
    assert_eq!(case, MotionCase::Cross);
    assert!(ok);
    let (_, _, _, _, ok) = judge_step(&region, 0.1, &f, 0.0, &x0, &(x0 - Vector3::z() * 1e-7)).unwrap();
    assert!(!ok, "a crossing 10° off the load passed");
}

/// The loads the referee writes from the equations of motion agree with the loads the twin
/// drives the balls with (`rod_end_forces_accelerating` at the commanded acceleration, used
/// here only to bound the referee's resolution) to [`REVERSAL_LOAD_ABSOLUTE`] plus the
/// moving mass times the jump of the acceleration at the step, as the check assumes.
#[test]
fn the_referees_loads_resolve_the_load_that_drives_the_balls() {
    let cfg = TwinConfig::default();
    let (mut steady, mut cruise, mut beyond) = (0.0f64, 0.0f64, 0.0f64);
    for (radial, axial, (from, to)) in [(10e-6, 10e-6), (8e-6, 4e-6)]
        .into_iter()
        .flat_map(|(r, a)| REVERSAL_MOVES.into_iter().map(move |m| (r, a, m)))
    {
        let mut twin = Twin::new(with_play(radial, axial), cfg).unwrap();
        let mass = twin.mechanism().mass_model(cfg.gravity).unwrap();
        twin.move_to(&Vector3::from(from), &mut ()).unwrap();
        let mut rec = Recorder::default();
        rec.samples.push(sample(&twin));
        twin.start_line(&Vector3::from(to), None, None).unwrap();
        twin.run_motion(cfg.transit, &mut rec).unwrap();
        for _ in 0..REVERSAL_TAIL_STEPS {
            twin.step(cfg.transit, &mut rec).unwrap();
        }
        let s = &rec.samples;
        let mm = s[0].effector.mass + s[0].rods.iter().map(|r| r.0.mass).sum::<f64>();
        let acc: Vec<_> = s
            .windows(2)
            .map(|w| (w[1].effector.v - w[0].effector.v) / (w[1].t - w[0].t))
            .collect();
        // From the second step: the first sample was read before the motion began, so its
        // commanded acceleration is not the one the twin used over the first step.
        let w = REVERSAL_JERK_WINDOW;
        for n in w..acc.len() - w {
            let (loads, _) = loads_in_motion(&s[n], &s[n + 1], cfg.gravity).unwrap();
            let twins = crate::mechanics::rod_end_forces_accelerating(
                &mass,
                &twin.vl.params,
                &s[n].tip,
                &s[n].tip_force,
                &s[n].cmd_accel,
            )
            .unwrap();
            let gap = loads
                .iter()
                .zip(&twins)
                .map(|(a, b)| (a - b).norm())
                .fold(0.0, f64::max);
            let jump = (n - w..=n + w)
                .map(|i| (acc[i] - acc[n]).norm())
                .fold(0.0, f64::max);
            if jump < 0.01 && acc[n].norm() > 0.5 {
                steady = steady.max(gap);
            }
            if jump < 0.01 && acc[n].norm() < 0.01 {
                cruise = cruise.max(gap);
            }
            beyond = beyond.max(gap - REVERSAL_JERK_SHARE * mm * jump);
        }
    }
    println!(
        "gap: steady acceleration {steady:.4} N, constant speed {cruise:.5} N, beyond the jump's share {beyond:.4} N"
    );
    assert!(beyond <= REVERSAL_LOAD_ABSOLUTE, "{beyond} N");
    // The lumped rods of the twin's load do differ from the referee's while it accelerates.
    assert!(steady > 0.01, "{steady} N");
}

/// On the shipped machine with 10 µm of play and the default friction, along the moves of
/// [`REVERSAL_MOVES`], every ball sticks, slides or crosses as Coulomb's law says of the
/// loads of the equations of motion, and rests after each move as it says at rest; the
/// moves turned some rods' loads by far more than their cones.
#[test]
fn the_shipped_machines_balls_obey_coulombs_law_in_motion() {
    let c = reversal_check(&shipped(mu()), TwinConfig::default()).unwrap();
    for mv in &c.moves {
        let turn: Vec<String> = mv.load_turn_deg.iter().map(|t| format!("{t:.1}")).collect();
        let travel: Vec<String> = mv.travel.iter().map(|t| format!("{:.2}", t * 1e6)).collect();
        println!(
            "{:?} -> {:?}: {} steps, a ≤ {:.3} m/s², load turns {turn:?}°, ball travel {travel:?} µm",
            mv.from, mv.to, mv.steps, mv.max_accel
        );
        for r in &mv.rest {
            println!(
                "  rest rod {}: {:?} {:.3} N, {:?}° -> {:.4}°, moved {:.3e} m, error {:.2e} (band {:.2e})",
                r.rod, r.case, r.load, r.angle_before_deg, r.angle_deg, r.moved, r.error, r.band
            );
        }
    }
    for cs in &c.cases {
        println!("{:?}: {} judgements, worst {:?}", cs.case, cs.count, cs.worst);
    }
    println!("joint error in motion {:.3e} m", c.joint_error);
    assert!(c.failures.is_empty(), "{} failed: {:#?}", c.failed, c.failures);
    let rest_failed: Vec<_> = c
        .moves
        .iter()
        .flat_map(|m| &m.rest)
        .filter(|j| !j.passed)
        .collect();
    assert!(rest_failed.is_empty(), "{rest_failed:#?}");
    let count = |case| c.cases.iter().find(|s| s.case == case).map_or(0, |s| s.count);
    assert!(count(MotionCase::Stick) > 100 && count(MotionCase::Slide) > 100);
    assert!(
        c.moves
            .iter()
            .flat_map(|m| &m.rest)
            .any(|j| j.case == FrictionCase::Slide),
        "no ball slid after a move"
    );
    let turn = c
        .moves
        .iter()
        .flat_map(|m| &m.load_turn_deg)
        .fold(0.0f64, |a, b| a.max(*b));
    assert!(turn > 90.0, "largest load turn {turn:.1}°");
    assert!(c.passed);
}

/// One rod end with 6 µm of play, the others rigid (as `pcmm twin check --scenario` of a
/// scenario that gives one site a clearance): the same.
#[test]
fn one_rod_end_with_play_obeys_coulombs_law_in_motion() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("urdf/pcmm.urdf");
    let mut m = crate::urdf::load_urdf(&path).unwrap();
    apply(
        &mut m,
        "rod_0_a_effector",
        Override::Clearance(ClearanceOverride::play(6e-6, 6e-6)),
    )
    .unwrap();
    let c = reversal_check(&m, TwinConfig::default()).unwrap();
    {
        // Diagnostic: the twin's statics at the last rest against the referee's.
        let mut mm = m.without_imperfections();
        for (name, cl) in clearances(&m) {
            apply(&mut mm, &name, Override::Clearance(cl.into())).unwrap();
        }
        let mut twin = Twin::new(mm, TwinConfig::default()).unwrap();
        twin.move_to(&Vector3::from(REVERSAL_MOVES[3].0), &mut ())
            .unwrap();
        twin.move_to(&Vector3::from(REVERSAL_MOVES[3].1), &mut ())
            .unwrap();
        settle_balls(&mut twin).unwrap();
        let b = sample(&twin);
        let still = Sample {
            t: b.t + 1.0,
            ..b.clone()
        };
        let (loads, _) = loads_in_motion(&b, &still, 9.81).unwrap();
        let mass = twin.mechanism().mass_model(9.81).unwrap();
        let tw =
            crate::mechanics::rod_end_forces(&mass, &twin.vl.params, &twin.tip(), &Vector3::zeros()).unwrap();
        let (ball, rot, x) = b.balls[0].unwrap();
        let q = quadric(&ball.region).unwrap();
        let n = (q * x).normalize();
        let fr = rot.inverse() * loads[0];
        let ft = rot.inverse() * tw[0];
        println!(
            "diag: referee {:.5}°, twin statics {:.5}°, |gap| {:.2e} N, bodies' place {:.5}°",
            angle(&fr, &n).to_degrees(),
            angle(&ft, &n).to_degrees(),
            (loads[0] - tw[0]).norm(),
            angle(&fr, &(q * ball.place)).to_degrees()
        );
    }
    for r in c.moves.iter().flat_map(|m| &m.rest) {
        println!(
            "rest rod {}: {:?} {:.3} N, {:?}° -> {:.4}°, error {:.2e} (band {:.2e})",
            r.rod, r.case, r.load, r.angle_before_deg, r.angle_deg, r.error, r.band
        );
    }
    for cs in &c.cases {
        println!("{:?}: {} judgements, worst {:?}", cs.case, cs.count, cs.worst);
    }
    assert!(c.failures.is_empty(), "{:#?}", c.failures);
    assert!(c.passed, "{:#?}", c.moves);
}

/// The 8/4 µm ellipsoids of `scenarios/paper_table1_physics.toml` on every rod end: the
/// same.
#[test]
fn ellipsoidal_play_obeys_coulombs_law_in_motion() {
    let c = reversal_check(&with_play(8e-6, 4e-6), TwinConfig::default()).unwrap();
    for cs in &c.cases {
        println!("{:?}: {} judgements, worst {:?}", cs.case, cs.count, cs.worst);
    }
    assert!(c.failures.is_empty(), "{} failed: {:#?}", c.failed, c.failures);
    assert!(c.passed, "{:#?}", c.moves);
}

/// The twin's balls driven without the inertia of the commanded acceleration (only the
/// statics of the pose): the referee, which sees the inertial loads, finds balls that stay
/// put where their loads left the cone.
#[test]
fn balls_driven_without_the_inertial_load_fail_in_motion() {
    let c = reversal_check_with(&shipped(mu()), TwinConfig::default(), None, false).unwrap();
    println!("{} failed, e.g. {:?}", c.failed, c.failures.first());
    assert!(!c.passed);
    assert!(c.failed > 50, "{} failed", c.failed);
}

/// A referee told another μ than the physics': 0.2 finds stuck balls that moved, 0.05
/// finds sliding balls that stayed.
#[test]
fn a_friction_other_than_the_declared_one_fails_in_motion() {
    for mu in [0.2, 0.05] {
        let c = reversal_check_with(&shipped(self::mu()), TwinConfig::default(), Some(mu), true).unwrap();
        println!(
            "referee μ {mu}: {} failed, e.g. {:?}",
            c.failed,
            c.failures.first()
        );
        assert!(!c.passed, "referee μ {mu} passed");
        assert!(c.failed > 50, "referee μ {mu}: {} failed", c.failed);
    }
}
