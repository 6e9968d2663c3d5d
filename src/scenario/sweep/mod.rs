//! The `[sweep]` table of a scenario file, validated with the scenario: the grid of scenario
//! values ([`grid`]), the fit methods ([`methods`]), the axis keys, with the key and line of
//! every mistake.

mod axes;
mod file;
pub mod grid;
pub mod methods;
mod values;

use serde::{Deserialize, Serialize};
use toml::Value;

pub(crate) use file::sweep_message;
pub use file::{QuickFile, SweepFile};
pub use grid::{Axes, GridPoint, PlanKind};
pub use methods::Method;

use self::grid::reduce;
use self::values::Ctx;
use crate::loader::key_lines::KeyLines;
use crate::loader::spans::Seg;
use crate::mechanics::TriggerForce;
use crate::mechanism::TRIGGER_FORCE_RANGE_N;
use crate::scenario::limits::MAX_FORCE_N;
use crate::scenario::{Mode, Scenario, ScenarioError};

/// A validated `[sweep]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepSpec {
    /// The full grid.
    pub full: Axes,
    /// The reduced grid of `--quick`.
    pub quick: Axes,
    /// Cases (unknown sets) evaluated at every grid point, by index into the scenario's cases.
    pub cases: Vec<usize>,
    /// Fit methods evaluated for every case, on the same touches.
    pub methods: Vec<Method>,
    /// The probe's trigger force, for the flanks of the analytic machine (the load model is
    /// given it on analytic grid points only: on the twin a carriage cannot cross its dead band
    /// during the trigger's pre-travel).
    pub trigger: TriggerForce,
    /// The guide friction the load model assumes on every axis (N); `None`: the URDF's declared
    /// friction of each guide (the machine as read, before any override).
    pub assumed_friction: Option<f64>,
    /// Touches whose predicted nut load is within this margin of zero are left out of the
    /// load model's fit (N).
    pub load_margin: f64,
    /// Largest angle between a reversing approach and the normal (rad).
    pub reverse_max_angle: f64,
    /// Where each axis was written (key, line), for messages raised when the grid runs.
    pub lines: Vec<(String, usize)>,
}

impl SweepSpec {
    /// The line of `key` (e.g. `sweep.mode`) in the scenario file (0 when absent).
    #[must_use]
    pub fn line(&self, key: &str) -> usize {
        self.lines.iter().find(|(k, _)| k == key).map_or(0, |(_, l)| *l)
    }
}

const AXIS_KEYS: [&str; 8] = [
    "repeats",
    "mode",
    "plan",
    "friction_n",
    "clearance_um",
    "probe_repeatability_um",
    "probe_lobing_um",
    "backlash_um",
];
const OTHER_KEYS: [&str; 7] = [
    "assumed_friction_n",
    "cases",
    "flank_models",
    "trigger_force_n",
    "load_margin_n",
    "reverse_max_angle_deg",
    "quick",
];

/// The `[sweep]` table of the scenario text `text` (file name `file` for messages), validated
/// against the scenario `scenario` parsed from the same text; `None` when there is none.
pub fn parse_sweep(text: &str, file: &str, scenario: &Scenario) -> Result<Option<SweepSpec>, ScenarioError> {
    /// The file's `[sweep]` alone (the rest is the scenario's).
    #[derive(Deserialize)]
    struct Root {
        sweep: Option<SweepFile>,
    }
    let root: Root = toml::from_str(text).map_err(|e| ScenarioError::Syntax {
        file: file.to_string(),
        line: 0,
        key: None,
        message: e.message().trim().to_string(),
    })?;
    let Some(raw) = root.sweep else {
        return Ok(None);
    };
    let lines = KeyLines::of(text);
    validate(&raw, file, &lines, scenario).map(Some)
}

/// The `[sweep]` table `t` of the file `file` (its key lines `lines`), validated against the
/// scenario `scenario` of the same file.
pub(crate) fn validate(
    t: &SweepFile,
    file: &str,
    lines: &KeyLines,
    scenario: &Scenario,
) -> Result<SweepSpec, ScenarioError> {
    let cx = Ctx { file, lines };
    let defaults = Axes {
        repeats: scenario.repeats,
        mode: vec![Mode::Analytic],
        plan: vec![PlanKind::Cap],
        friction: vec![None],
        clearance: vec![0.0],
        probe_repeatability: vec![0.0],
        probe_lobing: vec![0.0],
        backlash: vec![[0.0; 3]],
        physics_probe: [None; 2],
    };
    let full = cx.axes(&["sweep"], t.axes(), &defaults)?;
    let quick = match &t.quick {
        None => reduce(&full),
        Some(q) => cx.axes(&["sweep", "quick"], q.axes(), &reduce(&full))?,
    };
    let cases = match &t.cases {
        None => (0..scenario.cases.len()).collect(),
        Some(v) => {
            let mut out = Vec::new();
            for (i, name) in cx.strings(&["sweep", "cases"], v, "a case name")? {
                let k = scenario
                    .cases
                    .iter()
                    .position(|c| c.name == name)
                    .ok_or_else(|| {
                        let names: Vec<&str> = scenario.cases.iter().map(|c| c.name.as_str()).collect();
                        cx.err(
                            &["sweep", "cases"],
                            Some(i),
                            format!("no [[case]] named \"{name}\" (cases: {})", names.join(", ")),
                        )
                    })?;
                if out.contains(&k) {
                    return Err(cx.err(&["sweep", "cases"], Some(i), format!("\"{name}\" listed twice")));
                }
                out.push(k);
            }
            out
        }
    };
    let methods = match &t.flank_models {
        None => vec![Method::Paper],
        Some(v) => {
            let m = cx.choice(
                &["sweep", "flank_models"],
                v,
                "flank model",
                Method::parse,
                "\"none\" (the case as written), \"direction\", \"load\", \"truth\"",
            )?;
            let mut dedup = m.clone();
            dedup.sort();
            dedup.dedup();
            if dedup.len() != m.len() {
                return Err(cx.err(&["sweep", "flank_models"], None, "a flank model is listed twice"));
            }
            m
        }
    };
    let trigger = match &t.trigger_force_n {
        None => TriggerForce {
            lateral: 0.08,
            axial: 0.75,
        },
        Some(v) => {
            let what = "[lateral, axial] trigger force in N";
            let f = cx.numbers(&["sweep", "trigger_force_n"], v, what)?;
            if f.len() != 2 {
                return Err(cx.err(
                    &["sweep", "trigger_force_n"],
                    None,
                    format!("expected {what}, found {} values", f.len()),
                ));
            }
            // The range of the same forces under [probe].
            let (lo, hi) = TRIGGER_FORCE_RANGE_N;
            if let Some(i) = f.iter().position(|x| !(lo..=hi).contains(x)) {
                return Err(cx.err(
                    &["sweep", "trigger_force_n"],
                    Some(i),
                    format!("expected {what}, each in [{lo}, {hi}] N, found {}", f[i]),
                ));
            }
            TriggerForce {
                lateral: f[0],
                axial: f[1],
            }
        }
    };
    let scalar = |key: &str, v: &Option<Value>, default: f64, what: &str| -> Result<f64, ScenarioError> {
        v.as_ref()
            .map_or(Ok(default), |v| cx.number(&["sweep", key], None, v, what))
    };
    let load_margin = scalar("load_margin_n", &t.load_margin_n, 0.2, "a load margin in N")?;
    cx.at_most(
        &["sweep", "load_margin_n"],
        None,
        load_margin,
        MAX_FORCE_N,
        "a load margin in N",
        "N",
    )?;
    let assumed_friction = match &t.assumed_friction_n {
        None => None,
        Some(v) => {
            let what = "a guide friction in N";
            let f = cx.number(&["sweep", "assumed_friction_n"], None, v, what)?;
            Some(cx.at_most(&["sweep", "assumed_friction_n"], None, f, MAX_FORCE_N, what, "N")?)
        }
    };
    let angle = scalar(
        "reverse_max_angle_deg",
        &t.reverse_max_angle_deg,
        60.0,
        "an angle in degrees",
    )?;
    if !(angle > 0.0 && angle < 90.0) {
        return Err(cx.err(
            &["sweep", "reverse_max_angle_deg"],
            None,
            format!("expected an angle in (0, 90) degrees, found {angle}"),
        ));
    }
    let lines = AXIS_KEYS
        .iter()
        .chain(OTHER_KEYS.iter())
        .map(|k| {
            let key = format!("sweep.{k}");
            let line = cx.lines.line(&[Seg::Key("sweep"), Seg::Key(k)]);
            (key, line)
        })
        .collect();
    let spec = SweepSpec {
        full,
        quick,
        cases,
        methods,
        trigger,
        assumed_friction,
        load_margin,
        reverse_max_angle: angle.to_radians(),
        lines,
    };
    // What analytic mode cannot realise is refused here, where the key and line are known.
    for (axes, path) in [(&spec.full, vec!["sweep"]), (&spec.quick, vec!["sweep", "quick"])] {
        if !axes.mode.contains(&Mode::Analytic) {
            continue;
        }
        for (key, values, what) in [
            ("clearance_um", &axes.clearance, "bearing clearance"),
            (
                "probe_repeatability_um",
                &axes.probe_repeatability,
                "probe repeatability",
            ),
            ("probe_lobing_um", &axes.probe_lobing, "probe lobing"),
        ] {
            if let Some(i) = values.iter().position(|&x| x != 0.0) {
                let kp: Vec<&str> = path.iter().copied().chain(std::iter::once(key)).collect();
                let in_table = cx.lines.line(&kp.iter().map(|k| Seg::Key(k)).collect::<Vec<_>>()) > 0;
                let kp = if in_table { kp } else { vec!["sweep", key] };
                return Err(cx.err(
                    &kp,
                    Some(i),
                    format!(
                        "{what} is not available in analytic mode yet (the physics twin's probing cycle realises it): use 0 with mode \"analytic\""
                    ),
                ));
            }
        }
    }
    Ok(spec)
}
