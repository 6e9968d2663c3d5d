//! The `[sweep]` table of a scenario file: the grid of scenario values, validated with the key
//! and line of every mistake; and the grid points it spans.

use serde::{Deserialize, Serialize};
use toml::Value;

use crate::loader::spans::{Seg, line_of};
use crate::mechanics::{FlankModel, TriggerForce};
use crate::scenario::{Mode, Scenario, ScenarioError};

/// The measurement plan of a grid point, on every sphere of a case.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PlanKind {
    /// The upper cap (the scenario's `max_polar_deg`, else 80°), normal approaches.
    Cap,
    /// The whole sphere, normal approaches.
    Full,
    /// ISO 10360-5 style, 25 points per sphere.
    Iso10360,
    /// Half as many cap points, each touched twice: along the normal and along an approach that
    /// reverses the carriages' motions ([`crate::plan::reverse_approaches`]).
    Bidirectional,
    /// The same on the whole sphere.
    BidirectionalFull,
}

impl PlanKind {
    /// Name as written.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Cap => "cap",
            Self::Full => "full",
            Self::Iso10360 => "iso10360",
            Self::Bidirectional => "bidirectional",
            Self::BidirectionalFull => "bidirectional_full",
        }
    }

    const ALL: [Self; 5] = [
        Self::Cap,
        Self::Full,
        Self::Iso10360,
        Self::Bidirectional,
        Self::BidirectionalFull,
    ];
}

/// How a case's unknowns are fitted: as written (the paper's model), or with the backlash
/// widths `b0 b1 b2` added and the flank of every touch from a [`FlankModel`]. Written (in
/// `[sweep] flank_models`, the records and the outputs) as its [name](Self::name).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Method {
    /// The case's unknowns, no backlash term.
    Paper,
    /// The case's unknowns plus `b0 b1 b2`, flanks from the model.
    Aware(FlankModel),
}

impl Method {
    /// Name as written in `[sweep] flank_models` and in the outputs.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Paper => "none",
            Self::Aware(m) => m.name(),
        }
    }

    /// The method named `s` as written, if any.
    #[must_use]
    pub fn parse(s: &str) -> Option<Self> {
        Some(match s {
            "none" => Self::Paper,
            "direction" => Self::Aware(FlankModel::Direction),
            "load" => Self::Aware(FlankModel::Load),
            "truth" => Self::Aware(FlankModel::Truth),
            _ => return None,
        })
    }
}

impl Serialize for Method {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

impl<'de> Deserialize<'de> for Method {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let name = String::deserialize(d)?;
        Self::parse(&name).ok_or_else(|| {
            serde::de::Error::custom(format!(
                "unknown fit method \"{name}\": expected \"none\", \"direction\", \"load\" or \"truth\""
            ))
        })
    }
}

/// The axes of a grid (every combination is a grid point) and the repeats.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Axes {
    /// Monte-Carlo repeats per grid point.
    pub repeats: usize,
    /// Touch sources.
    pub mode: Vec<Mode>,
    /// Plans.
    pub plan: Vec<PlanKind>,
    /// Guide friction of the three carriages (N); empty: the URDF's.
    pub friction: Vec<Option<f64>>,
    /// Clearance of every clearance site of the URDF, radial = axial (m).
    pub clearance: Vec<f64>,
    /// Probe repeatability σ (m).
    pub probe_repeatability: Vec<f64>,
    /// Probe lobing amplitude (m).
    pub probe_lobing: Vec<f64>,
    /// Backlash width of each screw (m).
    pub backlash: Vec<[f64; 3]>,
}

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
    /// The probe's trigger force, for the flanks of the analytic machine and of the load model.
    pub trigger: TriggerForce,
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

/// One point of the grid: a value of every axis. SI units.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GridPoint {
    /// Position in the grid (its order of enumeration).
    pub index: usize,
    /// Touch source.
    pub mode: Mode,
    /// Plan.
    pub plan: PlanKind,
    /// Guide friction (N); `None`: the URDF's.
    pub friction: Option<f64>,
    /// Clearance (m).
    pub clearance: f64,
    /// Probe repeatability σ (m).
    pub probe_repeatability: f64,
    /// Probe lobing amplitude (m).
    pub probe_lobing: f64,
    /// Backlash width per screw (m).
    pub backlash: [f64; 3],
}

fn um_text(x: f64) -> String {
    format!("{}", (x * 1e6 * 1e6).round() / 1e6)
}

impl GridPoint {
    /// A stable, human-readable identity of the point (units in the names): resumed and merged
    /// sweeps match records by it.
    #[must_use]
    pub fn key(&self) -> String {
        let b = self.backlash.map(um_text);
        let b = if b[0] == b[1] && b[1] == b[2] {
            b[0].clone()
        } else {
            b.join("/")
        };
        format!(
            "mode={} plan={} friction_n={} clearance_um={} probe_repeatability_um={} probe_lobing_um={} backlash_um={}",
            self.mode.name(),
            self.plan.name(),
            self.friction
                .map_or_else(|| "urdf".to_string(), |f| format!("{f}")),
            um_text(self.clearance),
            um_text(self.probe_repeatability),
            um_text(self.probe_lobing),
            b
        )
    }
}

impl Axes {
    /// Every grid point, in a fixed order (the last axis, backlash, varies fastest).
    #[must_use]
    pub fn points(&self) -> Vec<GridPoint> {
        let mut out = Vec::new();
        for &mode in &self.mode {
            for &plan in &self.plan {
                for &friction in &self.friction {
                    for &clearance in &self.clearance {
                        for &probe_repeatability in &self.probe_repeatability {
                            for &probe_lobing in &self.probe_lobing {
                                for &backlash in &self.backlash {
                                    out.push(GridPoint {
                                        index: out.len(),
                                        mode,
                                        plan,
                                        friction,
                                        clearance,
                                        probe_repeatability,
                                        probe_lobing,
                                        backlash,
                                    });
                                }
                            }
                        }
                    }
                }
            }
        }
        out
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
const OTHER_KEYS: [&str; 6] = [
    "cases",
    "flank_models",
    "trigger_force_n",
    "load_margin_n",
    "reverse_max_angle_deg",
    "quick",
];

struct Ctx<'a> {
    file: &'a str,
    text: &'a str,
}

impl Ctx<'_> {
    fn err(&self, path: &[&str], index: Option<usize>, message: impl Into<String>) -> ScenarioError {
        let mut segs: Vec<Seg<'_>> = path.iter().map(|k| Seg::Key(k)).collect();
        let mut key = path.join(".");
        if let Some(i) = index {
            segs.push(Seg::Index(i));
            key.push_str(&format!("[{i}]"));
        }
        ScenarioError::Invalid {
            file: self.file.to_string(),
            line: line_of(self.text, &segs),
            key,
            message: message.into(),
        }
    }

    /// A non-empty array under `path`.
    fn array<'v>(&self, path: &[&str], v: &'v Value, what: &str) -> Result<&'v [Value], ScenarioError> {
        match v {
            Value::Array(a) if a.is_empty() => Err(self.err(
                path,
                None,
                format!("empty axis: give at least one value ({what})"),
            )),
            Value::Array(a) => Ok(a),
            other => Err(self.err(
                path,
                None,
                format!("expected an array of {what}, found {}", other.type_str()),
            )),
        }
    }

    fn number(
        &self,
        path: &[&str],
        index: Option<usize>,
        v: &Value,
        what: &str,
    ) -> Result<f64, ScenarioError> {
        let x = match v {
            Value::Integer(i) => *i as f64,
            Value::Float(f) => *f,
            Value::String(s) => {
                return Err(self.err(
                    path,
                    index,
                    format!("expected {what} as a number, found the string \"{s}\" (the unit is in the key's name)"),
                ));
            }
            other => {
                return Err(self.err(
                    path,
                    index,
                    format!("expected {what}, found {}", other.type_str()),
                ));
            }
        };
        if x.is_finite() && x >= 0.0 {
            Ok(x)
        } else {
            Err(self.err(path, index, format!("expected {what} ≥ 0, found {x}")))
        }
    }

    fn numbers(&self, path: &[&str], v: &Value, what: &str) -> Result<Vec<f64>, ScenarioError> {
        self.array(path, v, what)?
            .iter()
            .enumerate()
            .map(|(i, x)| self.number(path, Some(i), x, what))
            .collect()
    }

    fn strings<'v>(
        &self,
        path: &[&str],
        v: &'v Value,
        what: &str,
    ) -> Result<Vec<(usize, &'v str)>, ScenarioError> {
        self.array(path, v, what)?
            .iter()
            .enumerate()
            .map(|(i, x)| match x {
                Value::String(s) => Ok((i, s.as_str())),
                other => Err(self.err(
                    path,
                    Some(i),
                    format!("expected {what} (a string), found {}", other.type_str()),
                )),
            })
            .collect()
    }

    fn choice<T: Copy>(
        &self,
        path: &[&str],
        v: &Value,
        what: &str,
        parse: impl Fn(&str) -> Option<T>,
        names: &str,
    ) -> Result<Vec<T>, ScenarioError> {
        let mut out = Vec::new();
        for (i, s) in self.strings(path, v, what)? {
            let t = parse(s).ok_or_else(|| {
                self.err(
                    path,
                    Some(i),
                    format!("unknown {what} \"{s}\": expected one of {names}"),
                )
            })?;
            out.push(t);
        }
        Ok(out)
    }

    /// The axes of `table` (at `path`), each falling back to `base`.
    fn axes(
        &self,
        path: &[&str],
        table: &toml::Table,
        base: &Axes,
        allow_quick: bool,
    ) -> Result<Axes, ScenarioError> {
        let mut a = base.clone();
        for (key, v) in table {
            let kp: Vec<&str> = path
                .iter()
                .copied()
                .chain(std::iter::once(key.as_str()))
                .collect();
            match key.as_str() {
                "repeats" => {
                    a.repeats = match v {
                        Value::Integer(n) if *n >= 1 => *n as usize,
                        other => {
                            return Err(self.err(
                                &kp,
                                None,
                                format!("expected a whole number of repeats ≥ 1, found {other}"),
                            ));
                        }
                    }
                }
                "mode" => {
                    a.mode = self.choice(&kp, v, "mode", Mode::parse, "\"analytic\", \"physics\"")?;
                }
                "plan" => {
                    a.plan = self.choice(
                        &kp,
                        v,
                        "plan",
                        |s| PlanKind::ALL.into_iter().find(|p| p.name() == s),
                        "\"cap\", \"full\", \"iso10360\", \"bidirectional\", \"bidirectional_full\"",
                    )?;
                }
                "friction_n" => {
                    a.friction = self
                        .numbers(&kp, v, "a guide friction in N")?
                        .into_iter()
                        .map(Some)
                        .collect();
                }
                "clearance_um" => a.clearance = um(self.numbers(&kp, v, "a clearance in µm")?),
                "probe_repeatability_um" => {
                    a.probe_repeatability = um(self.numbers(&kp, v, "a repeatability σ in µm")?);
                }
                "probe_lobing_um" => a.probe_lobing = um(self.numbers(&kp, v, "a lobing amplitude in µm")?),
                "backlash_um" => {
                    let what = "a backlash width in µm (one number for the three screws, or [b0, b1, b2])";
                    let mut out = Vec::new();
                    for (i, x) in self.array(&kp, v, what)?.iter().enumerate() {
                        out.push(match x {
                            Value::Array(per) => {
                                if per.len() != 3 {
                                    return Err(self.err(
                                        &kp,
                                        Some(i),
                                        format!("expected [b0, b1, b2] in µm, found {} values", per.len()),
                                    ));
                                }
                                let mut b = [0.0; 3];
                                for (k, y) in per.iter().enumerate() {
                                    b[k] = self.number(&kp, Some(i), y, what)? * 1e-6;
                                }
                                b
                            }
                            x => [self.number(&kp, Some(i), x, what)? * 1e-6; 3],
                        });
                    }
                    a.backlash = out;
                }
                "quick" if allow_quick => {}
                k if allow_quick && OTHER_KEYS.contains(&k) => {}
                k => {
                    let mut valid: Vec<&str> = AXIS_KEYS.to_vec();
                    if allow_quick {
                        valid.extend(OTHER_KEYS);
                    }
                    return Err(self.err(
                        &kp,
                        None,
                        format!(
                            "unknown key `{k}` in [{}]: expected one of {} (units in the key names)",
                            path.join("."),
                            valid.join(", ")
                        ),
                    ));
                }
            }
        }
        Ok(a)
    }
}

fn um(v: Vec<f64>) -> Vec<f64> {
    v.into_iter().map(|x| x * 1e-6).collect()
}

/// The `--quick` grid when `[sweep.quick]` gives none of an axis: its first and last values,
/// and at most 3 repeats.
fn reduce(a: &Axes) -> Axes {
    fn ends<T: Clone + PartialEq>(v: &[T]) -> Vec<T> {
        let mut out = vec![v[0].clone()];
        if v.len() > 1 && v[v.len() - 1] != v[0] {
            out.push(v[v.len() - 1].clone());
        }
        out
    }
    Axes {
        repeats: a.repeats.min(3),
        mode: ends(&a.mode),
        plan: ends(&a.plan),
        friction: ends(&a.friction),
        clearance: ends(&a.clearance),
        probe_repeatability: ends(&a.probe_repeatability),
        probe_lobing: ends(&a.probe_lobing),
        backlash: ends(&a.backlash),
    }
}

/// The `[sweep]` table of the scenario text `text` (file name `file` for messages), validated
/// against the scenario `scenario` parsed from the same text; `None` when there is none.
pub fn parse_sweep(text: &str, file: &str, scenario: &Scenario) -> Result<Option<SweepSpec>, ScenarioError> {
    let root: toml::Table = toml::from_str(text).map_err(|e| ScenarioError::Syntax {
        file: file.to_string(),
        line: 0,
        key: None,
        message: e.message().trim().to_string(),
    })?;
    let Some(raw) = root.get("sweep") else {
        return Ok(None);
    };
    let cx = Ctx { file, text };
    let Value::Table(t) = raw else {
        return Err(cx.err(&["sweep"], None, "expected a table [sweep]"));
    };
    let defaults = Axes {
        repeats: scenario.repeats,
        mode: vec![Mode::Analytic],
        plan: vec![PlanKind::Cap],
        friction: vec![None],
        clearance: vec![0.0],
        probe_repeatability: vec![0.0],
        probe_lobing: vec![0.0],
        backlash: vec![[0.0; 3]],
    };
    let full = cx.axes(&["sweep"], t, &defaults, true)?;
    let quick = match t.get("quick") {
        None => reduce(&full),
        Some(Value::Table(q)) => cx.axes(&["sweep", "quick"], q, &reduce(&full), false)?,
        Some(_) => return Err(cx.err(&["sweep", "quick"], None, "expected a table [sweep.quick]")),
    };
    let cases = match t.get("cases") {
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
    let methods = match t.get("flank_models") {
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
    let trigger = match t.get("trigger_force_n") {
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
            TriggerForce {
                lateral: f[0],
                axial: f[1],
            }
        }
    };
    let scalar = |key: &str, default: f64, what: &str| -> Result<f64, ScenarioError> {
        t.get(key)
            .map_or(Ok(default), |v| cx.number(&["sweep", key], None, v, what))
    };
    let load_margin = scalar("load_margin_n", 0.2, "a load margin in N")?;
    let angle = scalar("reverse_max_angle_deg", 60.0, "an angle in degrees")?;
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
            let line = line_of(text, &[Seg::Key("sweep"), Seg::Key(k)]);
            (key, line)
        })
        .collect();
    let spec = SweepSpec {
        full,
        quick,
        cases,
        methods,
        trigger,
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
                let in_table = line_of(text, &kp.iter().map(|k| Seg::Key(k)).collect::<Vec<_>>()) > 0;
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
    Ok(Some(spec))
}
