//! `pcmm identify`: calibrate from measured touches (a `touches.csv`) with a scenario's
//! machine, spheres and unknowns; the table on the console, `results.json` in the output
//! folder.

use std::path::PathBuf;

use super::CommandError;
use crate::identify::{Identification, Problem, SolverSettings, Touch, predicted_covariance, solve};
use crate::lab::LAB_NOMINAL_MODEL;
use crate::report::{
    CaseInput, Console, FileUse, OutDir, ResultsJson, Writes, case_json, case_names, check_readings,
    identify_table, load_touch_file, to_json,
};
use crate::scenario::{Scenario, load_scenario};

/// What to identify.
#[derive(Debug, Clone, Default)]
pub struct IdentifyRequest {
    /// The touches file (CSV).
    pub touches: PathBuf,
    /// The scenario giving the machine, the spheres and the unknowns.
    pub scenario: PathBuf,
    /// The case whose unknowns to identify (default: the first).
    pub case: Option<String>,
    /// The output folder (default `out/<scenario name>-identify`).
    pub out: Option<PathBuf>,
    /// A lab day's `results.json` (`pcmm run`) whose qualified stylus to use; without, the
    /// nominal ball.
    pub qualification: Option<PathBuf>,
    /// The model of that lab day the stylus was qualified through (`lab.models[].model`):
    /// [`crate::lab::LAB_NOMINAL_MODEL`] (the default) or a case's name. Used only with
    /// `qualification`.
    pub qualified_through: Option<String>,
}

/// What an identification from measurements gives.
#[derive(Debug, Clone)]
pub struct IdentifyReport {
    /// The identification.
    pub identification: Identification,
    /// `results.json`, as written.
    pub results: ResultsJson,
    /// Where it was written.
    pub results_path: PathBuf,
}

/// Identify the case of `req` from its measured touches; the table and the file through
/// `console` and the output folder. With a qualification, the stylus as the lab day
/// qualified it through the model named ([`super::qualified`]): its effective radius, and its
/// map per touch when that model is a calibrated one.
pub fn identify_measured(
    req: &IdentifyRequest,
    console: &mut Console,
) -> Result<IdentifyReport, CommandError> {
    let s = load_scenario(&req.scenario)?;
    let case = match &req.case {
        None => &s.cases[0],
        Some(name) => s
            .cases
            .iter()
            .find(|c| &c.name == name)
            .ok_or_else(|| CommandError::NoCase {
                file: req.scenario.display().to_string(),
                name: name.clone(),
                cases: s.cases.iter().map(|c| c.name.clone()).collect(),
            })?,
    };
    // What this command writes, checked before any work.
    let writes = Writes {
        files: vec!["results.json".into()],
        inputs: [
            Some(FileUse::new("the touches", &req.touches)),
            Some(FileUse::new("the scenario", &req.scenario)),
            req.qualification
                .as_ref()
                .map(|q| FileUse::new("the qualification", q)),
        ]
        .into_iter()
        .flatten()
        .collect(),
        others: Vec::new(),
    };
    let dir = OutDir::open(req.out.as_deref(), &format!("{}-identify", s.name), &writes)?;
    let file = req.touches.display().to_string();
    let read = load_touch_file(&req.touches, Some(&case.name), s.artifacts.len())?;
    if read.blank_case_rows > 0 {
        console.note(&format!(
            "note: {file}: {} row(s) with an empty `case` are not used: they belong to no case",
            read.blank_case_rows
        ));
    }
    if !read.misses.is_empty() {
        console.note(&format!(
            "note: {file}: {} planned point(s) of case `{}` without a touch (misses), listed in results.json",
            read.misses.len(),
            case.name
        ));
    }
    for m in &read.misses {
        if !case.spheres.contains(&m.sphere) {
            return Err(CommandError::SphereNotInCase {
                file,
                line: m.line,
                sphere: m.sphere + 1,
                case: case.name.clone(),
            });
        }
    }
    let rows = read.touches;
    if let Ok(text) = std::fs::read_to_string(&req.touches) {
        for name in case_names(&text) {
            if !s.cases.iter().any(|c| c.name == name) {
                console.note(&format!(
                    "note: {}: the rows of case `{name}` are not used: the scenario has no case of that name",
                    req.touches.display()
                ));
            }
        }
    }
    for (line, t) in &rows {
        if !case.spheres.contains(&t.sphere) {
            return Err(CommandError::SphereNotInCase {
                file,
                line: *line,
                sphere: t.sphere + 1,
                case: case.name.clone(),
            });
        }
    }
    check_readings(&rows, &file, &s.nominal, &s.stroke)?;
    let touches: Vec<Touch> = rows.into_iter().map(|(_, t)| t).collect();
    let n = touches.len();
    let applied = req
        .qualification
        .as_ref()
        .map(|q| {
            let model = req.qualified_through.as_deref().unwrap_or(LAB_NOMINAL_MODEL);
            super::qualified::apply(q, model, &s, case, &touches, &read.plan_indices)
        })
        .transpose()?;
    let fit = Scenario {
        fit_probe: applied.as_ref().map(|a| a.probe.clone()),
        ..s.clone()
    };
    let stylus = match &applied {
        Some(a) => {
            for note in &a.notes {
                console.note(note);
            }
            a.line()
        }
        None => format!(
            "stylus: the nominal ball, r = {:.6} mm (no --qualification: not a qualified stylus)",
            s.ball_radius * 1e3
        ),
    };
    let mut base = fit.nominal_model();
    base.probe_offsets = applied.as_ref().map(|a| a.offsets.clone()).unwrap_or_default();
    let problem = Problem {
        touches,
        unknowns: case.unknowns.clone(),
        base,
    };
    let settings = SolverSettings::default();
    let id = solve(&problem, &settings, &mut ());
    console.print(&identify_table(&fit, &case.name, &id, &file, &stylus));
    let mut applied = applied;
    if let Some(a) = applied.as_mut() {
        let line = stylus_sensitivity(&fit, &problem, &id, &settings, a);
        console.line(&line);
    }
    let predicted = (s.sigma_q > 0.0)
        .then(|| predicted_covariance(&problem, &id.model, s.sigma_q, settings.rank_tolerance))
        .flatten();
    let mut case_json = case_json(&CaseInput {
        case,
        touches: n,
        misses: &[],
        id: &id,
        truth: None,
        predicted: predicted.as_ref(),
        verification: None,
        summary: None,
    });
    case_json.set_read_misses(&read.misses);
    let results = ResultsJson {
        scenario: s.name.clone(),
        description: s.description.clone(),
        source: format!("measured: {file}"),
        seed: s.seed,
        repeats: 1,
        q_sigma_um: s.sigma_q * 1e6,
        cases: vec![case_json],
        attribution: None,
        lab: None,
        qualification: applied.map(|a| a.record),
    };
    let results_path = dir.write("results.json", to_json(&results, "results.json")?.as_bytes())?;
    console.line(&format!("\nwrote {}", results_path.display()));
    Ok(IdentifyReport {
        identification: id,
        results,
        results_path,
    })
}

/// The stylus's share of each identified unknown's uncertainty: the fit again with the
/// effective radius one standard uncertainty larger (the map's offsets, relative to it, kept),
/// its change recorded in `a` and described in the returned console line.
fn stylus_sensitivity(
    fit: &Scenario,
    problem: &Problem,
    id: &Identification,
    settings: &SolverSettings,
    a: &mut super::qualified::Applied,
) -> String {
    let u = a.probe.u_effective_radius_m;
    if u <= 0.0 || !id.converged() {
        return format!(
            "stylus uncertainty: not propagated ({})",
            if u <= 0.0 {
                "the file gives none"
            } else {
                "the fit did not converge"
            }
        );
    }
    let mut probe = a.probe.clone();
    probe.effective_radius_m += u;
    let shifted = Scenario {
        fit_probe: Some(probe),
        ..fit.clone()
    };
    let mut base = shifted.nominal_model();
    base.probe_offsets.clone_from(&problem.base.probe_offsets);
    let again = solve(
        &Problem {
            touches: problem.touches.clone(),
            unknowns: problem.unknowns.clone(),
            base,
        },
        settings,
        &mut (),
    );
    if !again.converged() {
        return "stylus uncertainty: not propagated (the fit with r_eff + u did not converge)".into();
    }
    let mut parts = Vec::new();
    for (k, unknown) in id.unknowns.iter().enumerate() {
        let d = (again.estimate[k] - id.estimate[k]) * 1e6;
        a.record
            .stylus_sensitivity_um
            .insert(unknown.to_string(), serde_json::json!(d));
        parts.push(format!("{unknown} {d:+.3}"));
    }
    format!(
        "stylus uncertainty: r_eff + u ({:.3} µm) moves the identified values by (µm) {}; add these in quadrature to the uncertainties above, which know only the readings",
        u * 1e6,
        parts.join(", ")
    )
}
