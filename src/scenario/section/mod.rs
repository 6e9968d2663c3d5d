//! Validation of a [`ScenarioFile`] into an SI [`Scenario`], one validator per section of the
//! file (each in its own file here), then the checks across sections: the sizes of the run
//! and that the true machine reaches the spheres and the verification volume.

mod artifacts;
mod cases;
mod cycle;
mod machine;
mod noise;
mod plan;
mod probe;
mod twin;
mod validator;
mod verification;

use nalgebra::Vector3;

pub(crate) use validator::{Validator, path_name};

use super::file::{ARRAY_ELEMENTS, ParamsFile, ScenarioFile};
use super::limits::{MAX_POINTS_PER_CASE, MAX_REPEATS, MAX_TOUCHES_PER_RUN, MAX_VERIFICATION_EVALUATIONS};
use super::{LAB_NOMINAL_MODEL, Scenario, ScenarioError};
use crate::kinematics::{Params, SingularityLimits, inverse, singularity_measures};
use crate::loader::arrays::dropped_items;
use crate::loader::key_lines::KeyLines;
use crate::loader::spans::{Seg, line_of_offset, path_at};
use crate::plan::{Layout, sample_volume};
use crate::simulate::rng_for;

fn syntax(file: &str, text: &str, e: &toml::de::Error) -> ScenarioError {
    let key = e.span().and_then(|s| path_at(text, s.start));
    let message = e.message().trim();
    // `[sweep]`'s refusals in its own words (the keys its table takes), a fixed-size array
    // too short in the words of one too long.
    let message = key
        .as_deref()
        .and_then(|k| super::sweep::sweep_message(k, message).or_else(|| short_array(k, message)))
        .unwrap_or_else(|| message.to_string());
    ScenarioError::Syntax {
        file: file.to_string(),
        line: e.span().map_or(0, |s| line_of_offset(text, s.start)),
        key,
        message,
    }
}

/// What an array of `found` numbers at `key` (dotted) is, where the file takes `expected`.
fn array_length(key: &str, expected: usize, found: usize) -> String {
    let leaf = key.rsplit('.').next().unwrap_or(key);
    let elements = ARRAY_ELEMENTS
        .iter()
        .find(|(k, _)| *k == leaf)
        .map_or_else(String::new, |(_, e)| format!(" {e}"));
    format!("expected {expected} numbers{elements}, found {found}")
}

/// serde's refusal `message` of a fixed-size array too short at `key`, as [`array_length`].
fn short_array(key: &str, message: &str) -> Option<String> {
    let rest = message.strip_prefix("invalid length ")?;
    let (found, expected) = rest.split_once(", expected an array of length ")?;
    Some(array_length(key, expected.parse().ok()?, found.parse().ok()?))
}

/// `raw` read from `text`, or the first fixed-size array it read shorter than written (serde
/// keeps the first elements of a longer array and drops the rest).
fn whole_arrays<T: serde::Serialize>(file: &str, text: &str, raw: T) -> Result<T, ScenarioError> {
    match dropped_items(text, &raw) {
        None => Ok(raw),
        Some(d) => Err(ScenarioError::Syntax {
            file: file.to_string(),
            line: d.line,
            message: array_length(&d.key, d.expected, d.found),
            key: Some(d.key),
        }),
    }
}

/// Parse a parameter file (`rod_length_mm`, `carriage_offset_error_mm`, `probe_length_mm`).
pub fn parse_params_file(text: &str, file: &str) -> Result<Params, ScenarioError> {
    let raw: ParamsFile = toml::from_str(text).map_err(|e| syntax(file, text, &e))?;
    let raw = whole_arrays(file, text, raw)?;
    let lines = KeyLines::of(text);
    let v = Validator { file, lines: &lines };
    v.params(&raw, &[])
}

/// Parse and validate a scenario from its text; `file` names it in messages.
pub fn parse_scenario(text: &str, file: &str) -> Result<Scenario, ScenarioError> {
    let raw: ScenarioFile = toml::from_str(text).map_err(|e| syntax(file, text, &e))?;
    let raw = whole_arrays(file, text, raw)?;
    let lines = KeyLines::of(text);
    let v = Validator { file, lines: &lines };
    let k = Seg::Key;
    v.identifier(&[k("name")], &raw.name, "it names the output folder out/<name>")?;
    let repeats = v.count(&[k("repeats")], raw.repeats, MAX_REPEATS, "repeats")?;
    let (nominal, truth, stroke) = v.machine(&raw.machine)?;
    let ball_radius = v.ball_radius(&raw.probe)?;
    let artifacts = v.artifacts(&raw.artifacts)?;
    let probe = v.probe(&raw.probe)?;
    let cycle = v.cycle(&raw.cycle)?;
    let locate = v.locate(&raw.cycle, &cycle, &artifacts, ball_radius)?;
    let layout = v.plan(&raw.plan)?;
    let sigma_um = v.noise(&raw.noise)?;
    let vf = raw.verification;
    let (verification_points, volume) = v.verification(&vf)?;
    let cases = v.cases(&raw.cases, &artifacts)?;
    let twin = v.twin(raw.twin.as_ref(), &lines)?;
    // Sizes before anything is planned: no allocation may depend on an unchecked count.
    let per_sphere = raw.plan.points_per_sphere;
    let total = raw.plan.points_total;
    let mut touches_per_repeat = 0usize;
    for (ci, case) in cases.iter().enumerate() {
        let n = case.spheres.len();
        let (points, path) = match (layout, per_sphere, total) {
            (Layout::Iso10360, _, _) | (_, None, None) => {
                (25 * n, vec![k("case"), Seg::Index(ci), k("spheres")])
            }
            (_, Some(p), _) => (p.saturating_mul(n), vec![k("plan"), k("points_per_sphere")]),
            (_, None, Some(t)) => (t, vec![k("plan"), k("points_total")]),
        };
        if points > MAX_POINTS_PER_CASE {
            return Err(v.err(
                &path,
                format!(
                    "case `{}` would plan {points} touches: expected at most {MAX_POINTS_PER_CASE} per case",
                    case.name
                ),
            ));
        }
        touches_per_repeat += points;
    }
    let touches = touches_per_repeat.saturating_mul(repeats);
    if touches > MAX_TOUCHES_PER_RUN {
        return Err(v.err(
            &[k("repeats")],
            format!(
                "{repeats} repeats × {touches_per_repeat} planned touches = {touches} touches to simulate and identify: expected at most {MAX_TOUCHES_PER_RUN} in one run"
            ),
        ));
    }
    let evaluations = verification_points
        .saturating_mul(cases.len())
        .saturating_mul(repeats);
    if evaluations > MAX_VERIFICATION_EVALUATIONS {
        return Err(v.err(
            &[k("verification"), k("points")],
            format!(
                "{repeats} repeats × {} cases × {verification_points} points = {evaluations} verification evaluations: expected at most {MAX_VERIFICATION_EVALUATIONS} in one run",
                cases.len()
            ),
        ));
    }
    let diameters: Vec<f64> = artifacts
        .iter()
        .map(|a: &super::Artifact| 2.0 * a.radius)
        .collect();
    let lab_err = |path: &[Seg<'_>], m: String| v.err(path, m);
    let qualification = raw
        .qualification
        .as_ref()
        .map(|q| super::lab_sections::qualification(q, &diameters, &lab_err))
        .transpose()?;
    let acceptance = raw
        .acceptance
        .as_ref()
        .map(|a| super::lab_sections::acceptance(a, &diameters, qualification.as_ref(), &lab_err))
        .transpose()?;
    // A lab day reports its figures per model, the uncalibrated one named "nominal" beside the
    // cases (results.json `lab.models[].model`, and `pcmm serve --calibration --case`): a case
    // of that name could not be told from it.
    if (qualification.is_some() || acceptance.is_some())
        && let Some(ci) = cases.iter().position(|c| c.name == LAB_NOMINAL_MODEL)
    {
        return Err(v.err(
            &[k("case"), Seg::Index(ci), k("name")],
            format!(
                "the case name `{LAB_NOMINAL_MODEL}` is the lab day's name for the uncalibrated model: choose another"
            ),
        ));
    }
    let scenario = Scenario {
        name: raw.name,
        description: raw.description,
        seed: raw.seed,
        repeats,
        nominal,
        truth,
        stroke,
        limits: SingularityLimits::default(),
        ball_radius,
        artifacts,
        layout,
        points_total: raw.plan.points_total,
        points_per_sphere: raw.plan.points_per_sphere,
        sigma_q: sigma_um * 1e-6,
        volume,
        verification_points,
        cases,
        twin,
        mode: raw.mode,
        probe,
        cycle,
        locate,
        attribution: raw.attribution,
        sweep: None,
        qualification,
        acceptance,
        fit_probe: None,
    };
    for case in &scenario.cases {
        if scenario.point_counts(case).contains(&0) && scenario.layout != Layout::Iso10360 {
            return Err(v.err(
                &[k("plan")],
                format!(
                    "case `{}` would get no points on a sphere: raise the point count",
                    case.name
                ),
            ));
        }
    }
    // The location's search against the spheres it locates (those of the plans).
    if let Some(loc) = &scenario.locate {
        v.locate_search(
            &raw.cycle,
            loc.search,
            &scenario.artifacts,
            &scenario.located_spheres(),
            ball_radius,
        )?;
    }
    // An artifact is unreachable when the true machine cannot touch its pole, or no planned
    // point on it at all. (Single unreachable points become misses at run time.)
    let check = |tip: &Vector3<f64>| {
        let qm = inverse(&truth, tip)?;
        stroke.check(&[qm[0] + truth.dq[0], qm[1] + truth.dq[1], qm[2] + truth.dq[2]])?;
        singularity_measures(&truth, &qm)?.check(&scenario.limits)
    };
    for (ai, a) in scenario.artifacts.iter().enumerate() {
        let pole = a.center + Vector3::new(0.0, 0.0, a.radius + ball_radius);
        if let Err(e) = check(&pole) {
            return Err(v.err(
                &[k("artifact"), Seg::Index(ai), k("center_mm")],
                format!("sphere {} cannot be touched at its pole: {e}", ai + 1),
            ));
        }
    }
    for case in &scenario.cases {
        let planned = scenario.plan_for(case);
        for &ai in &case.spheres {
            let mut on_sphere = planned.iter().filter(|p| p.sphere == ai).peekable();
            if on_sphere.peek().is_some() && on_sphere.all(|p| check(&p.tip).is_err()) {
                return Err(v.err(
                    &[k("artifact"), Seg::Index(ai), k("center_mm")],
                    format!(
                        "no planned point on sphere {} is reachable (case `{}`)",
                        ai + 1,
                        case.name
                    ),
                ));
            }
        }
    }
    // The verification needs points the true machine reaches: its volume must meet the
    // workspace (a volume mostly outside it is reported point by point at run time).
    let sample = sample_volume(
        &scenario.volume,
        scenario.verification_points.min(1000),
        &mut rng_for(scenario.seed, crate::simulate::VERIFICATION_STREAM),
    );
    if !sample.iter().any(|p| inverse(&truth, p).is_ok()) {
        return Err(v.err(
            &[k("verification"), k("radius_mm")],
            format!(
                "no verification point is within the true machine's reach (of {} drawn in r ≤ {} mm, z ∈ [{}, {}] mm): move the volume into the workspace",
                sample.len(),
                vf.radius_mm,
                vf.z_min_mm,
                vf.z_max_mm
            ),
        ));
    }
    // The grid last, as `pcmm sweep` always validated it: against the validated scenario.
    let sweep = raw
        .sweep
        .as_ref()
        .map(|t| super::sweep::validate(t, file, &lines, &scenario))
        .transpose()?;
    Ok(Scenario { sweep, ..scenario })
}
