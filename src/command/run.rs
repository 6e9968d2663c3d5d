//! `pcmm run`: simulate the scenario's touches, identify every case, verify; the tables on the
//! console, `results.json` and `touches.csv` in the output folder.

use std::path::PathBuf;
use std::sync::Arc;

use super::CommandError;
use crate::report::{
    Console, FileUse, OutDir, RunReport, Writes, attribution_text, physics_touch_lines, run_table,
};
use crate::scenario::{self, Mode, Scenario};
use crate::source::{AnalyticSource, PhysicsSource, TouchProgress, TouchSource};
use crate::twin::TwinConfig;
use crate::viz::{Recorder, Target, ViewerLayout};

/// What to run.
#[derive(Debug, Clone, Default)]
pub struct RunRequest {
    /// The scenario file.
    pub scenario: PathBuf,
    /// The output folder (default `out/<scenario name>`).
    pub out: Option<PathBuf>,
    /// Override of the scenario's seed.
    pub seed: Option<u64>,
    /// Override of the scenario's mode.
    pub mode: Option<Mode>,
    /// Where to send a rerun recording (none: nothing is logged).
    pub viz: Option<Target>,
}

/// Run the scenario of `req`: notes, tables and the files through `console` and the output
/// folder; the report (its `failed_cases` give the exit status).
pub fn run_scenario(req: &RunRequest, console: &mut Console) -> Result<RunReport, CommandError> {
    run_scenario_with(req, console, &(Arc::new(()) as Arc<dyn TouchProgress>))
}

/// [`run_scenario`], telling `progress` of the physics runs' plans and points: the run's own
/// (labelled "run") and the attribution's (labelled by their rows).
pub fn run_scenario_with(
    req: &RunRequest,
    console: &mut Console,
    progress: &Arc<dyn TouchProgress>,
) -> Result<RunReport, CommandError> {
    let mut s: Scenario = scenario::load_scenario(&req.scenario)?;
    if let Some(seed) = req.seed {
        s.seed = seed;
    }
    if let Some(m) = req.mode {
        s.mode = m;
    }
    for note in s.ignored_by_mode() {
        console.note(&format!("note: {note}"));
    }
    // The ISO 10360-2 length test is measured after the calibration (minutes in on the twin):
    // planned here, before any touch, a volume it cannot be planned in stops the run at once
    // (as `check`) instead of after every plan, and the plan's notes are said once, up front.
    if let Some(p) = super::check::planned_length_test(&s)? {
        super::check::print_length_plan(&p, "", console);
    }
    // What this command writes, checked before any work: never over the scenario or the
    // machine it reads, never the recording over one of the folder's files.
    let mut others = Vec::new();
    if let Some(Target::File(p)) = &req.viz {
        others.push(FileUse::new("--rrd", p));
    }
    let writes = Writes {
        files: [
            "results.json",
            "touches.csv",
            "touches.csv.sha256",
            "lab_touches.csv",
        ]
        .map(String::from)
        .to_vec(),
        inputs: std::iter::once(FileUse::new("the scenario", &req.scenario))
            .chain(
                s.twin
                    .urdf
                    .file()
                    .map(|p| FileUse::new("the machine description", p)),
            )
            .collect(),
        others,
    };
    let dir = OutDir::open(req.out.as_deref(), &s.name, &writes)?;
    // The machine description, read once: the physics source, the viewer and the attribution
    // all use it.
    let (urdf, physics) = match s.mode {
        Mode::Physics => {
            let urdf = s.load_machine()?;
            console.line(&format!("machine: {}", s.twin.urdf));
            let checked = s.check_against(&urdf)?;
            for e in &checked.cannot_work {
                console.note(&format!("warning: {e}"));
            }
            let machine = match checked.physics {
                Some(m) => m,
                None => s.physics_machine(&urdf)?,
            };
            let p =
                PhysicsSource::checked(machine, TwinConfig::default()).with_progress(progress.clone(), "run");
            (Some(Ok(urdf)), Some(p))
        }
        Mode::Analytic => (req.viz.is_some().then(|| s.twin.urdf.load()), None),
    };
    let source: &dyn TouchSource = match &physics {
        Some(p) => p,
        None => &AnalyticSource,
    };
    let t0 = std::time::Instant::now();
    let result = match &req.viz {
        None => crate::run::run_with(&s, source, &mut ())?,
        Some(target) => {
            let layout = ViewerLayout::of(&s, physics.is_some());
            let mut rec = Recorder::open(target, &s.name, &layout)?;
            let machine = match &physics {
                Some(p) => Some(Ok(p.machine())),
                None => urdf.as_ref().map(|u| u.as_ref()),
            };
            match machine {
                Some(Ok(m)) => rec.log_machine(m)?,
                Some(Err(e)) => console.note(&format!("warning: the machine is not drawn: {e}")),
                None => {}
            }
            rec.log_artifacts(&s)?;
            if let Some(p) = &physics {
                p.set_observer(Box::new(rec.twin_recorder()));
            }
            let r = crate::run::run_with(&s, source, &mut rec);
            if let Some(twin_rec) = physics.as_ref().and_then(PhysicsSource::take_observer) {
                drop(twin_rec);
            }
            rec.finish()?;
            if let Target::File(p) = target {
                console.line(&format!("wrote {}", p.display()));
            }
            r?
        }
    };
    let wall = t0.elapsed().as_secs_f64();
    console.print(&run_table(&result));
    console.print(&crate::report::lab_table(&result));
    if physics.is_some() {
        console.print(&physics_touch_lines(&result, wall));
    }
    let attribution = match (&urdf, &physics) {
        (Some(Ok(urdf)), Some(_)) if s.attribution => {
            let t = std::time::Instant::now();
            let a = crate::run::attribution_with(&s, urdf, progress)?;
            console.print(&attribution_text(&a, &s));
            console.line(&format!(
                "  ({} runs in {:.1} s)",
                a.rows.len(),
                t.elapsed().as_secs_f64()
            ));
            Some(a)
        }
        _ => None,
    };
    let report = RunReport::new(&result, physics.is_some(), attribution)?;
    let written = report.write(&dir)?;
    if let Some(lab) = written.get(2) {
        console.line(&format!("wrote {}", lab.display()));
    }
    console.line(&format!(
        "\nwrote {} and {}",
        written[0].display(),
        written[1].display()
    ));
    // As `identify`: exit 1 when the identification a case reports (its first repeat, the one
    // in the tables) did not converge, or converged on data that cannot see every unknown (its
    // numbers are not the machine's). Monte-Carlo repeats are counted in "converged k/N".
    if !report.failed_cases.is_empty() {
        let names: Vec<String> = report.failed_cases.iter().map(|c| format!("`{c}`")).collect();
        console.note(&format!(
            "{}: the identification of case(s) {} did not converge or is not identifiable (see NOT CONVERGED / identifiable no above): exit status 1",
            req.scenario.display(),
            names.join(", ")
        ));
    }
    Ok(report)
}
