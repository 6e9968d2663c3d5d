//! `pcmm check`: validate a scenario file (and, where a physics run would need it, against
//! its machine; with `mpe_e_um`, the ISO 10360-2 length test's plan) and say what it holds.

use std::path::Path;

use super::CommandError;
use crate::loader::spans::Seg;
use crate::metrology::iso10360_2::LengthPlan;
use crate::report::Console;
use crate::scenario::{Mode, Scenario, load_scenario};

/// A scenario that passed the check.
#[derive(Debug, Clone)]
pub struct CheckReport {
    /// The validated scenario.
    pub scenario: Scenario,
    /// Whether it was checked against its machine (physics mode, or `[twin]` overrides).
    pub machine_checked: bool,
}

/// Check the scenario file `path` as every command would (`run` and `sweep`), in `mode` when
/// given (as `run --mode`); what it holds through `console`, warnings of plans that cannot work
/// on its stderr.
pub fn check(path: &Path, mode: Option<Mode>, console: &mut Console) -> Result<CheckReport, CommandError> {
    let mut s = load_scenario(path)?;
    if let Some(m) = mode {
        s.mode = m;
    }
    let machine_checked = s.needs_machine();
    if machine_checked {
        // The twin's overrides, the probe, the stands and the cycle against the URDF, as a
        // physics run or sweep would check them (an unknown joint, a probe without
        // pre-travel, a stand through the base, a stop past the overtravel).
        let c = s.check_against(&s.load_machine()?)?;
        if let Some(e) = c.cannot_work.into_iter().next() {
            return Err(e.into());
        }
    }
    // The ISO 10360-2 length test, planned as the run plans it (planning only: no twin), so
    // that a volume it cannot be planned in fails here and not after the calibration.
    let length_plan = planned_length_test(&s)?;
    console.line(&format!(
        "{}: ok — scenario `{}`, {} artifact(s), {} case(s), {} repeat(s)",
        path.display(),
        s.name,
        s.artifacts.len(),
        s.cases.len(),
        s.repeats
    ));
    if machine_checked {
        console.line(&format!(
            "  physics: the twin's overrides and the probe are valid on {}",
            s.twin.urdf
        ));
    }
    if let Some(p) = &length_plan {
        print_length_plan(p, "  ", console);
    }
    for note in s.ignored_by_every_command() {
        console.line(&format!("  note: {note}"));
    }
    for warning in s.plan_warnings() {
        console.note(&format!("warning: {warning}"));
    }
    if let Some(sw) = &s.sweep {
        console.line(&format!(
            "  [sweep]: {} grid points × {} repeats ({} × {} with --quick), {} case(s) × {} fit method(s)",
            sw.full.points().len(),
            sw.full.repeats,
            sw.quick.points().len(),
            sw.quick.repeats,
            sw.cases.len(),
            sw.methods.len()
        ));
    }
    if let Some(sw) = &s.sweep
        && let Some(line) = physics_cost(&s, sw)?
    {
        console.line(&line);
    }
    Ok(CheckReport {
        scenario: s,
        machine_checked,
    })
}

/// The ISO 10360-2 length test of `s` planned (planning only: no twin, no touch), with
/// `[acceptance] mpe_e_um` (`None` without): a plan that cannot be made in the verification
/// volume is refused naming the file, `mpe_e_um`'s line and why. `check` and `run` (before
/// any touch) both plan it so.
pub(crate) fn planned_length_test(s: &Scenario) -> Result<Option<LengthPlan>, CommandError> {
    Ok(crate::lab::length_test_runs(s)
        .then(|| {
            crate::lab::length_plan(s).map_err(|e| {
                s.twin.invalid(
                    &[Seg::Key("acceptance"), Seg::Key("mpe_e_um")],
                    format!("{e} (the test is planned in the verification volume, [verification])"),
                )
            })
        })
        .transpose()?)
}

/// What the length test's plan `p` holds (its line indented by `indent`), and its notes (what
/// it could not do as ISO 10360-2 asks, each `  plan note: …`), on `console`.
pub(crate) fn print_length_plan(p: &LengthPlan, indent: &str, console: &mut Console) {
    console.line(&format!(
        "{indent}ISO 10360-2: {} lengths on {} lines × {} repetitions planned in the verification volume",
        p.lengths.len(),
        p.lines.len(),
        p.repetitions
    ));
    for note in &p.notes {
        console.line(&format!("  plan note: {note}"));
    }
}

/// Touches per second of one core on the physics twin, the range measured by
/// `cargo bench --bench probe -- prehit` and `examples/touch_cost.rs` on the 2-core machine
/// the README's speed figures come from (loaded / idle).
pub const TWIN_TOUCHES_PER_CORE_S: [f64; 2] = [25.0, 60.0];

/// CPU time of the ISO 10360-2 length test on the twin per grid point (min; a fresh, homed
/// twin per gauge and ball-bar set-up, the 20 reachable set-ups probed), the range measured by
/// `pcmm run scenarios/acceptance.toml` and the sweep test of it on the 2-core machine (idle /
/// loaded): its set-ups, not its touches, dominate.
pub const TWIN_LENGTH_TEST_CPU_MIN: [f64; 2] = [1.2, 2.2];

/// What the physics points of a `[sweep]` cost: the twin's planned touches over the grid (full
/// and `--quick`; an upper bound, the cycle refuses unreachable points without moving) and the
/// wall time they take at [`TWIN_TOUCHES_PER_CORE_S`] on this machine's cores; `None` without
/// physics points.
fn physics_cost(
    s: &Scenario,
    sw: &crate::scenario::sweep::SweepSpec,
) -> Result<Option<String>, CommandError> {
    use crate::scenario::Mode;
    // (grid points, planned touches, points with a length test)
    let touches = |axes: &crate::scenario::sweep::Axes, machine: &crate::mechanism::Mechanism| {
        let mut n = (0usize, 0usize, 0usize);
        for p in axes.points().into_iter().filter(|p| p.mode == Mode::Physics) {
            let prepared = crate::sweep::prepare_point(s, sw, machine, p)?;
            n.0 += 1;
            n.1 += crate::sweep::twin_touches(&prepared);
            n.2 += usize::from(crate::lab::length_test_runs(&prepared.scenario));
        }
        Ok::<_, crate::sweep::SweepError>(n)
    };
    if ![&sw.full, &sw.quick]
        .iter()
        .any(|a| a.points().iter().any(|p| p.mode == Mode::Physics))
    {
        return Ok(None);
    }
    let machine = s.load_machine()?;
    let (full, quick) = (touches(&sw.full, &machine)?, touches(&sw.quick, &machine)?);
    let cores = std::thread::available_parallelism().map_or(1, std::num::NonZero::get) as f64;
    let minutes = |(_, t, lengths): (usize, usize, usize)| {
        let [slow, fast] = TWIN_TOUCHES_PER_CORE_S.map(|r| t as f64 / (r * cores) / 60.0);
        let [fast_l, slow_l] = TWIN_LENGTH_TEST_CPU_MIN.map(|m| lengths as f64 * m / cores);
        format!("{:.1}-{:.1} min", fast + fast_l, slow + slow_l)
    };
    let lengths = if full.2 + quick.2 > 0 {
        format!(
            ", and the ISO 10360-2 length test at {} of them (about {}-{} min of CPU each)",
            full.2, TWIN_LENGTH_TEST_CPU_MIN[0], TWIN_LENGTH_TEST_CPU_MIN[1]
        )
    } else {
        String::new()
    };
    Ok(Some(format!(
        "  [sweep] physics: {} grid points, {} planned twin touches (the repeats reuse their runs; a point the cycle refuses as unreachable costs nothing){lengths}: at most about {} on {cores} core(s); --quick: {} points, {} touches, at most about {}",
        full.0,
        full.1,
        minutes(full),
        quick.0,
        quick.1,
        minutes(quick)
    )))
}
