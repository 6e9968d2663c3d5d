//! Validation of a [`ScenarioFile`] into an SI [`Scenario`].

use std::collections::BTreeSet;
use std::path::Path;

use nalgebra::Vector3;

use super::Mode;
use super::ScenarioError;
use super::file::{LayoutName, ParamsFile, ScenarioFile};
use super::limits::{
    MAX_ARTIFACTS, MAX_CASES, MAX_FORCE_N, MAX_LENGTH_MM, MAX_NAME_CHARS, MAX_PLAY_UM, MAX_POINTS_PER_CASE,
    MAX_Q_SIGMA_UM, MAX_REPEATS, MAX_TOUCHES_PER_RUN, MAX_VERIFICATION_EVALUATIONS, MAX_VERIFICATION_POINTS,
    MAX_ZERO_OFFSET_UM,
};
use crate::identify::{Model, Unknown};
use crate::kinematics::{Params, SingularityLimits, Stroke, inverse, singularity_measures};
use crate::loader::spans::{Seg, line_of, line_of_offset, path_at};
use crate::loader::text::{ReadError, shown};
use crate::mechanism::{
    Clearance, Mechanism, Override, ProbeSpec, STIFFNESS_RANGE_N_PER_MM, TRIGGER_FORCE_RANGE_N,
};
use crate::plan::{Layout, PlannedPoint, VerificationVolume, plan, sample_volume, split_evenly};
use crate::probe::{ArtifactStand, CycleSettings, PROBING_SPEED_RANGE_MM_S};
use crate::simulate::rng_for;

const MM: f64 = 1e-3;

/// One sphere artifact, SI.
#[derive(Debug, Clone, PartialEq)]
pub struct Artifact {
    /// True centre (m).
    pub center: Vector3<f64>,
    /// Centre as known before calibration (m).
    pub nominal_center: Vector3<f64>,
    /// Sphere radius (m), without the probe ball.
    pub radius: f64,
    /// The sphere on its stem and base, where it really is.
    pub stand: ArtifactStand,
}

/// Overrides of the URDF's probe from the scenario's `[probe]` (SI; `None`: the URDF's).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ProbeOverrides {
    /// Lateral trigger force (N).
    pub trigger_force_lateral: Option<f64>,
    /// Axial trigger force (N).
    pub trigger_force_axial: Option<f64>,
    /// Lateral stiffness (N/m).
    pub stiffness_lateral: Option<f64>,
    /// Axial stiffness (N/m).
    pub stiffness_axial: Option<f64>,
    /// Lobing amplitude (m).
    pub lobing: Option<f64>,
    /// Lobing phase (rad).
    pub lobing_phase: Option<f64>,
    /// Repeatability σ (m).
    pub repeatability: Option<f64>,
    /// Latency (s).
    pub latency: Option<f64>,
    /// Overtravel allowance (m).
    pub overtravel: Option<f64>,
}

impl ProbeOverrides {
    /// `base` with the overrides applied.
    #[must_use]
    pub fn apply(&self, base: ProbeSpec) -> ProbeSpec {
        ProbeSpec {
            trigger_force_lateral: self.trigger_force_lateral.unwrap_or(base.trigger_force_lateral),
            trigger_force_axial: self.trigger_force_axial.unwrap_or(base.trigger_force_axial),
            stiffness_lateral: self.stiffness_lateral.unwrap_or(base.stiffness_lateral),
            stiffness_axial: self.stiffness_axial.unwrap_or(base.stiffness_axial),
            lobing: self.lobing.unwrap_or(base.lobing),
            lobing_phase: self.lobing_phase.unwrap_or(base.lobing_phase),
            repeatability: self.repeatability.unwrap_or(base.repeatability),
            latency: self.latency.unwrap_or(base.latency),
            overtravel: self.overtravel.unwrap_or(base.overtravel),
            ..base
        }
    }
}

/// One identification case.
#[derive(Debug, Clone, PartialEq)]
pub struct Case {
    /// Column title.
    pub name: String,
    /// The unknowns, in the order given.
    pub unknowns: Vec<Unknown>,
    /// Spheres touched (0-based).
    pub spheres: Vec<usize>,
    /// The rod lengths a publication identified for this case (m), to compare with.
    pub paper_rods: Option<[f64; 3]>,
}

/// A validated scenario, all values SI.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// Name.
    pub name: String,
    /// Description.
    pub description: String,
    /// Seed of every random draw.
    pub seed: u64,
    /// Monte-Carlo repeats (≥ 1).
    pub repeats: usize,
    /// Parameters believed before calibration.
    pub nominal: Params,
    /// True parameters.
    pub truth: Params,
    /// Virtual carriage stroke.
    pub stroke: Stroke,
    /// Singularity limits for planned touches.
    pub limits: SingularityLimits,
    /// Probe-ball radius (m).
    pub ball_radius: f64,
    /// Sphere artifacts.
    pub artifacts: Vec<Artifact>,
    /// Point layout.
    pub layout: Layout,
    /// Points per case (split over its spheres), or
    pub points_total: Option<usize>,
    /// points per sphere.
    pub points_per_sphere: Option<usize>,
    /// Encoder noise σ (m).
    pub sigma_q: f64,
    /// Verification volume.
    pub volume: VerificationVolume,
    /// Verification points.
    pub verification_points: usize,
    /// Identification cases.
    pub cases: Vec<Case>,
    /// The physics twin's description and overrides.
    pub twin: TwinSettings,
    /// Where the touches come from.
    pub mode: Mode,
    /// The scenario's changes to the URDF's probe.
    pub probe: ProbeOverrides,
    /// The probing cycle (physics mode).
    pub cycle: CycleSettings,
    /// Run the attribution of the physics errors to each imperfection too.
    pub attribution: bool,
}

/// One override of the twin's machine description, with where it was written.
#[derive(Debug, Clone, PartialEq)]
pub struct TwinOverride {
    /// Joint or closure name.
    pub name: String,
    /// What to set.
    pub what: Override,
    /// Dotted key in the scenario file.
    pub key: String,
    /// Its line.
    pub line: usize,
}

/// The twin section, resolved.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TwinSettings {
    /// URDF path, as written (default `urdf/pcmm.urdf`).
    pub urdf: String,
    /// Overrides, applied in order.
    pub overrides: Vec<TwinOverride>,
    /// The scenario file (for messages).
    pub file: String,
    /// Its text, for the lines of keys in messages.
    pub(crate) text: std::sync::Arc<str>,
}

impl TwinSettings {
    /// Line of the scenario's key at `path` (or of its table, when the key is not in the
    /// file; 0 when neither is).
    pub(crate) fn line(&self, path: &[Seg<'_>]) -> usize {
        line_of(&self.text, path)
    }

    /// An error of the scenario's key at `path`, with its [line](Self::line).
    pub(crate) fn invalid(&self, path: &[Seg<'_>], message: impl Into<String>) -> ScenarioError {
        ScenarioError::Invalid {
            file: self.file.clone(),
            line: self.line(path),
            key: path_name(path),
            message: message.into(),
        }
    }

    /// Apply the overrides to `mech`; an unknown joint or a wrong kind names the key and line.
    pub fn apply(&self, mech: &mut Mechanism) -> Result<(), ScenarioError> {
        for o in &self.overrides {
            mech.apply(&o.name, o.what)
                .map_err(|message| ScenarioError::Invalid {
                    file: self.file.clone(),
                    line: o.line,
                    key: o.key.clone(),
                    message,
                })?;
        }
        Ok(())
    }
}

impl Scenario {
    /// Number of points on each of the case's spheres.
    #[must_use]
    pub fn point_counts(&self, case: &Case) -> Vec<usize> {
        match (self.points_total, self.points_per_sphere) {
            (_, Some(n)) => vec![n; case.spheres.len()],
            (Some(t), None) => split_evenly(t, case.spheres.len()),
            (None, None) => vec![25; case.spheres.len()],
        }
    }

    /// Planned touches of `case`, on the true sphere positions.
    #[must_use]
    pub fn plan_for(&self, case: &Case) -> Vec<PlannedPoint> {
        let centers: Vec<_> = case.spheres.iter().map(|&k| self.artifacts[k].center).collect();
        let radii: Vec<_> = case
            .spheres
            .iter()
            .map(|&k| self.artifacts[k].radius + self.ball_radius)
            .collect();
        let mut points = plan(self.layout, &centers, &radii, &self.point_counts(case));
        for p in &mut points {
            p.sphere = case.spheres[p.sphere];
        }
        points
    }

    /// The model as known before calibration: nominal parameters and nominal sphere centres.
    #[must_use]
    pub fn nominal_model(&self) -> Model {
        Model {
            params: self.nominal,
            centers: self.artifacts.iter().map(|a| a.nominal_center).collect(),
            radii: self
                .artifacts
                .iter()
                .map(|a| a.radius + self.ball_radius)
                .collect(),
            backlash: crate::identify::Backlash::default(),
        }
    }

    /// The true model.
    #[must_use]
    pub fn true_model(&self) -> Model {
        Model {
            params: self.truth,
            centers: self.artifacts.iter().map(|a| a.center).collect(),
            radii: self
                .artifacts
                .iter()
                .map(|a| a.radius + self.ball_radius)
                .collect(),
            backlash: crate::identify::Backlash::default(),
        }
    }
}

fn syntax(file: &str, text: &str, e: &toml::de::Error) -> ScenarioError {
    ScenarioError::Syntax {
        file: file.to_string(),
        line: e.span().map_or(0, |s| line_of_offset(text, s.start)),
        key: e.span().and_then(|s| path_at(text, s.start)),
        message: e.message().trim().to_string(),
    }
}

/// Read a text file: its contents, or why not (I/O error, or not UTF-8, with the line).
fn read_text(path: &Path) -> Result<String, ScenarioError> {
    let file = path.display().to_string();
    crate::loader::text::read_utf8(path).map_err(|e| match e {
        ReadError::Io(message) => ScenarioError::Io { file, message },
        ReadError::NotUtf8 { line, offset } => ScenarioError::NotUtf8 { file, line, offset },
    })
}

/// Read and validate a scenario file.
pub fn load_scenario(path: &Path) -> Result<Scenario, ScenarioError> {
    let text = read_text(path)?;
    parse_scenario(&text, &path.display().to_string())
}

/// Read and validate a parameter file ([`parse_params_file`]).
pub fn load_params_file(path: &Path) -> Result<Params, ScenarioError> {
    let text = read_text(path)?;
    parse_params_file(&text, &path.display().to_string())
}

/// Parse a parameter file (`rod_length_mm`, `carriage_offset_error_mm`, `probe_length_mm`).
pub fn parse_params_file(text: &str, file: &str) -> Result<Params, ScenarioError> {
    let raw: ParamsFile = toml::from_str(text).map_err(|e| syntax(file, text, &e))?;
    let v = Validator { file, text };
    v.params(&raw, &[])
}

fn nonneg_um(v: &Validator<'_>, table: &str, name: &str, x: f64) -> Result<f64, ScenarioError> {
    if x.is_finite() && (0.0..=MAX_PLAY_UM).contains(&x) {
        Ok(x * 1e-6)
    } else {
        Err(v.err(
            &[Seg::Key("twin"), Seg::Key(table), Seg::Key(name)],
            format!(
                "expected a non-negative number of µm, at most {MAX_PLAY_UM}, found {}",
                shown(x)
            ),
        ))
    }
}

struct Validator<'a> {
    file: &'a str,
    text: &'a str,
}

fn path_name(path: &[Seg<'_>]) -> String {
    let mut s = String::new();
    for seg in path {
        match seg {
            Seg::Key(k) => {
                if !s.is_empty() {
                    s.push('.');
                }
                s.push_str(k);
            }
            Seg::Index(i) => s.push_str(&format!("[{i}]")),
        }
    }
    s
}

impl Validator<'_> {
    fn err(&self, path: &[Seg<'_>], message: impl Into<String>) -> ScenarioError {
        ScenarioError::Invalid {
            file: self.file.to_string(),
            line: line_of(self.text, path),
            key: path_name(path),
            message: message.into(),
        }
    }

    /// A positive length in mm, at most [`MAX_LENGTH_MM`]; returned in m.
    fn positive_mm(&self, path: &[Seg<'_>], v: f64) -> Result<f64, ScenarioError> {
        if v.is_finite() && v > 0.0 && v <= MAX_LENGTH_MM {
            Ok(v * MM)
        } else {
            Err(self.err(
                path,
                format!(
                    "expected a positive length in mm, at most {MAX_LENGTH_MM}, found {}",
                    shown(v)
                ),
            ))
        }
    }

    /// A coordinate or signed length in mm, |v| ≤ [`MAX_LENGTH_MM`]; returned in m.
    fn coordinate_mm(&self, path: &[Seg<'_>], v: f64) -> Result<f64, ScenarioError> {
        if v.is_finite() && v.abs() <= MAX_LENGTH_MM {
            Ok(v * MM)
        } else {
            Err(self.err(
                path,
                format!(
                    "expected a value in mm within ±{MAX_LENGTH_MM}, found {}",
                    shown(v)
                ),
            ))
        }
    }

    /// A positive number in `unit`, at most `max`; returned as given.
    fn positive_upto(&self, path: &[Seg<'_>], v: f64, max: f64, unit: &str) -> Result<f64, ScenarioError> {
        if v.is_finite() && v > 0.0 && v <= max {
            Ok(v)
        } else {
            Err(self.err(
                path,
                format!(
                    "expected a positive number of {unit}, at most {max}, found {}",
                    shown(v)
                ),
            ))
        }
    }

    /// A number in `unit` in `[min, max]` (a physical range); returned as given.
    fn within(
        &self,
        path: &[Seg<'_>],
        v: f64,
        (min, max): (f64, f64),
        unit: &str,
    ) -> Result<f64, ScenarioError> {
        if v.is_finite() && (min..=max).contains(&v) {
            Ok(v)
        } else {
            Err(self.err(
                path,
                format!("expected a value in [{min}, {max}] {unit}, found {}", shown(v)),
            ))
        }
    }

    /// A number in `unit` in `[0, max]`; returned as given.
    fn non_negative_upto(
        &self,
        path: &[Seg<'_>],
        v: f64,
        max: f64,
        unit: &str,
    ) -> Result<f64, ScenarioError> {
        if v.is_finite() && (0.0..=max).contains(&v) {
            Ok(v)
        } else {
            Err(self.err(path, format!("expected {unit} in [0, {max}], found {}", shown(v))))
        }
    }

    /// A count in `1..=max`.
    fn count(&self, path: &[Seg<'_>], v: usize, max: usize, what: &str) -> Result<usize, ScenarioError> {
        if (1..=max).contains(&v) {
            Ok(v)
        } else {
            Err(self.err(path, format!("expected 1 … {max} {what}, found {v}")))
        }
    }

    /// A name that is also a folder name: letters, digits, `_`, `-`, `.`, not starting with
    /// `.` (no path separator, no `..`, no absolute path), at most [`MAX_NAME_CHARS`].
    fn identifier(&self, path: &[Seg<'_>], name: &str, used_for: &str) -> Result<(), ScenarioError> {
        let ok = !name.is_empty()
            && name.chars().count() <= MAX_NAME_CHARS
            && !name.starts_with('.')
            && name
                .chars()
                .all(|c| c.is_alphanumeric() || matches!(c, '_' | '-' | '.'));
        if ok {
            Ok(())
        } else {
            Err(self.err(
                path,
                format!(
                    "expected an identifier of 1 … {MAX_NAME_CHARS} letters, digits, `_`, `-` or `.`, not starting with `.` ({used_for}), found {name:?}"
                ),
            ))
        }
    }

    fn params(&self, p: &ParamsFile, base: &[Seg<'_>]) -> Result<Params, ScenarioError> {
        let mut rod = [0.0; 3];
        let mut dq = [0.0; 3];
        for i in 0..3 {
            let path = [base, &[Seg::Key("rod_length_mm"), Seg::Index(i)]].concat();
            rod[i] = self.positive_mm(&path, p.rod_length_mm[i])?;
            let path = [base, &[Seg::Key("carriage_offset_error_mm"), Seg::Index(i)]].concat();
            dq[i] = self.coordinate_mm(&path, p.carriage_offset_error_mm[i])?;
        }
        let path = [base, &[Seg::Key("probe_length_mm")]].concat();
        let probe = self.positive_mm(&path, p.probe_length_mm)?;
        Ok(Params { rod, dq, probe })
    }
}

/// Parse and validate a scenario from its text; `file` names it in messages.
pub fn parse_scenario(text: &str, file: &str) -> Result<Scenario, ScenarioError> {
    let raw: ScenarioFile = toml::from_str(text).map_err(|e| syntax(file, text, &e))?;
    let v = Validator { file, text };
    let k = Seg::Key;
    v.identifier(&[k("name")], &raw.name, "it names the output folder out/<name>")?;
    let repeats = v.count(&[k("repeats")], raw.repeats, MAX_REPEATS, "repeats")?;
    let nominal = v.params(&raw.machine.nominal, &[k("machine"), k("nominal")])?;
    let truth = v.params(&raw.machine.truth, &[k("machine"), k("true")])?;
    let stroke_path = [k("machine"), k("stroke_mm")];
    let [smin, smax] = raw.machine.stroke_mm;
    let stroke = Stroke {
        min: v.coordinate_mm(&[k("machine"), k("stroke_mm"), Seg::Index(0)], smin)?,
        max: v.coordinate_mm(&[k("machine"), k("stroke_mm"), Seg::Index(1)], smax)?,
    };
    if stroke.min >= stroke.max {
        return Err(v.err(
            &stroke_path,
            format!("expected [min, max] with min < max, found [{smin}, {smax}]"),
        ));
    }
    // A touch-trigger probe has a stylus ball: 0 passed here and refused every point of a
    // physics run (no ball to touch with).
    let ball_radius = v.positive_mm(&[k("probe"), k("ball_diameter_mm")], raw.probe.ball_diameter_mm)? / 2.0;
    if raw.artifacts.is_empty() {
        return Err(v.err(&[k("artifact")], "expected at least one [[artifact]]"));
    }
    if raw.artifacts.len() > MAX_ARTIFACTS {
        return Err(v.err(
            &[k("artifact"), Seg::Index(MAX_ARTIFACTS)],
            format!(
                "expected at most {MAX_ARTIFACTS} artifacts, found {}",
                raw.artifacts.len()
            ),
        ));
    }
    let mut artifacts = Vec::new();
    for (i, a) in raw.artifacts.iter().enumerate() {
        let at = |key| [k("artifact"), Seg::Index(i), k(key)];
        let radius = v.positive_mm(&at("diameter_mm"), a.diameter_mm)? / 2.0;
        let mut center = Vector3::zeros();
        let mut nominal_center = Vector3::zeros();
        for c in 0..3 {
            center[c] =
                v.coordinate_mm(&[&at("center_mm")[..], &[Seg::Index(c)]].concat(), a.center_mm[c])?;
            let nc = a.nominal_center_mm.map_or(a.center_mm[c], |n| n[c]);
            nominal_center[c] =
                v.coordinate_mm(&[&at("nominal_center_mm")[..], &[Seg::Index(c)]].concat(), nc)?;
        }
        let mut stand = ArtifactStand::new(center, radius);
        if let Some(d) = a.stem_diameter_mm {
            stand.stem_diameter = v.positive_mm(&at("stem_diameter_mm"), d)?;
        }
        if let Some(l) = a.stem_length_mm {
            stand.stem_length = v.positive_mm(&at("stem_length_mm"), l)?;
        }
        if let Some(d) = a.stem_direction {
            let dir = Vector3::from(d);
            if !(dir.iter().all(|x| x.is_finite()) && dir.norm() > 1e-9) {
                return Err(v.err(
                    &at("stem_direction"),
                    format!("expected a non-zero direction, found {d:?}"),
                ));
            }
            stand.stem_direction = dir.normalize();
        }
        if let Some(b) = a.base_size_mm {
            for (c, x) in b.iter().enumerate() {
                v.positive_mm(&[&at("base_size_mm")[..], &[Seg::Index(c)]].concat(), *x)?;
            }
            stand.base_size = b.map(|x| x * MM);
        }
        if stand.stem_diameter >= 2.0 * radius {
            return Err(v.err(
                &at("stem_diameter_mm"),
                format!(
                    "expected a stem thinner than its sphere ({} mm), found {} mm",
                    2.0 * radius / MM,
                    stand.stem_diameter / MM
                ),
            ));
        }
        // A sphere may not stand inside another one or its stem (where they really are).
        for (j, b) in artifacts.iter().enumerate() {
            let b: &Artifact = b;
            let gap = (center - b.center).norm() - radius - b.radius;
            let near_stem = |from: &ArtifactStand, c: &Vector3<f64>, r: f64| {
                let d = from.stem_direction;
                let t = (c - from.center).dot(&d).clamp(0.0, from.stem_length);
                (c - (from.center + d * t)).norm() - r - from.stem_diameter / 2.0
            };
            let what = if gap < 0.0 {
                Some(format!("sphere {}", j + 1))
            } else if near_stem(&b.stand, &center, radius) < 0.0 {
                Some(format!("the stem of sphere {}", j + 1))
            } else if near_stem(&stand, &b.center, b.radius) < 0.0 {
                Some(format!("sphere {}, which its stem passes through", j + 1))
            } else {
                None
            };
            if let Some(w) = what {
                return Err(v.err(
                    &at("center_mm"),
                    format!("sphere {} would intersect {w}: expected artifacts apart", i + 1),
                ));
            }
        }
        artifacts.push(Artifact {
            center,
            nominal_center,
            radius,
            stand,
        });
    }
    let pf = &raw.probe;
    let probe_key = |key: &'static str| [k("probe"), k(key)];
    // Forces and stiffnesses in the physical ranges of a TP20-class probe (as in the URDF),
    // lengths and times as stated.
    let opt_in = |key: &'static str, x: Option<f64>, range: (f64, f64), unit: &str, scale: f64| {
        x.map(|x| v.within(&probe_key(key), x, range, unit).map(|x| x * scale))
            .transpose()
    };
    let opt_pos = |key: &'static str, x: Option<f64>, max: f64, unit: &str, scale: f64| {
        x.map(|x| v.positive_upto(&probe_key(key), x, max, unit).map(|x| x * scale))
            .transpose()
    };
    let opt_nonneg = |key: &'static str, x: Option<f64>, max: f64, unit: &str, scale: f64| {
        x.map(|x| {
            v.non_negative_upto(&probe_key(key), x, max, unit)
                .map(|x| x * scale)
        })
        .transpose()
    };
    let probe = ProbeOverrides {
        trigger_force_lateral: opt_in(
            "trigger_force_lateral_n",
            pf.trigger_force_lateral_n,
            TRIGGER_FORCE_RANGE_N,
            "N",
            1.0,
        )?,
        trigger_force_axial: opt_in(
            "trigger_force_axial_n",
            pf.trigger_force_axial_n,
            TRIGGER_FORCE_RANGE_N,
            "N",
            1.0,
        )?,
        stiffness_lateral: opt_in(
            "stiffness_lateral_n_per_mm",
            pf.stiffness_lateral_n_per_mm,
            STIFFNESS_RANGE_N_PER_MM,
            "N/mm",
            1e3,
        )?,
        stiffness_axial: opt_in(
            "stiffness_axial_n_per_mm",
            pf.stiffness_axial_n_per_mm,
            STIFFNESS_RANGE_N_PER_MM,
            "N/mm",
            1e3,
        )?,
        lobing: opt_nonneg("lobing_um", pf.lobing_um, 1000.0, "µm", 1e-6)?,
        lobing_phase: opt_nonneg(
            "lobing_phase_deg",
            pf.lobing_phase_deg.map(f64::abs),
            360.0,
            "degrees (magnitude)",
            1.0,
        )?
        .and(pf.lobing_phase_deg.map(f64::to_radians)),
        repeatability: opt_nonneg(
            "repeatability_sigma_um",
            pf.repeatability_sigma_um,
            1000.0,
            "µm",
            1e-6,
        )?,
        latency: opt_nonneg("latency_us", pf.latency_us, 1e6, "µs", 1e-6)?,
        overtravel: opt_pos("overtravel_mm", pf.overtravel_mm, 100.0, "mm", MM)?,
    };
    let cf = &raw.cycle;
    let cycle_key = |key: &'static str| [k("cycle"), k(key)];
    let get = |key: &'static str, x: Option<f64>, max: f64, unit: &str, scale: f64, default: f64| {
        x.map_or(Ok(default), |x| {
            v.positive_upto(&cycle_key(key), x, max, unit).map(|x| x * scale)
        })
    };
    let d = CycleSettings::default();
    let cycle = CycleSettings {
        probing_speed: cf.probing_speed_mm_s.map_or(Ok(d.probing_speed), |x| {
            v.within(
                &cycle_key("probing_speed_mm_s"),
                x,
                PROBING_SPEED_RANGE_MM_S,
                "mm/s",
            )
            .map(|x| x * MM)
        })?,
        probing_accel: get(
            "probing_accel_mm_s2",
            cf.probing_accel_mm_s2,
            1e6,
            "mm/s²",
            MM,
            d.probing_accel,
        )?,
        prehit: get("prehit_mm", cf.prehit_mm, 100.0, "mm", MM, d.prehit)?,
        search: get("search_mm", cf.search_mm, 100.0, "mm", MM, d.search)?,
        margin: get("margin_mm", cf.margin_mm, 100.0, "mm", MM, d.margin)?,
        approach_margin: get(
            "approach_margin_mm",
            cf.approach_margin_mm,
            100.0,
            "mm",
            MM,
            d.approach_margin,
        )?,
        safe_height: cf
            .safe_height_mm
            .map(|x| v.coordinate_mm(&cycle_key("safe_height_mm"), x))
            .transpose()?,
        fine_distance: get(
            "fine_distance_um",
            cf.fine_distance_um,
            10_000.0,
            "µm",
            1e-6,
            d.fine_distance,
        )?,
    };
    if cycle.margin >= cycle.prehit {
        return Err(v.err(
            &cycle_key("margin_mm"),
            format!(
                "the move margin {:.3} mm must be less than the pre-hit distance {:.3} mm (the moves start and end at pre-hit points)",
                cycle.margin / MM,
                cycle.prehit / MM
            ),
        ));
    }
    let layout = match raw.plan.layout {
        LayoutName::Full => Layout::Full,
        LayoutName::Iso10360 => Layout::Iso10360,
        LayoutName::Cap => {
            let path = [k("plan"), k("max_polar_deg")];
            let deg = raw.plan.max_polar_deg.ok_or_else(|| {
                v.err(
                    &path,
                    "layout \"cap\" needs max_polar_deg (degrees from the pole)",
                )
            })?;
            if !(deg.is_finite() && deg > 0.0 && deg <= 180.0) {
                return Err(v.err(
                    &path,
                    format!("expected an angle in (0, 180] degrees, found {deg}"),
                ));
            }
            Layout::Cap {
                max_polar: deg.to_radians(),
            }
        }
    };
    if raw.plan.points_total.is_some() && raw.plan.points_per_sphere.is_some() {
        return Err(v.err(
            &[k("plan"), k("points_per_sphere")],
            "give either points_total or points_per_sphere, not both",
        ));
    }
    let sigma_um = raw.noise.q_sigma_um;
    if !(sigma_um.is_finite() && (0.0..=MAX_Q_SIGMA_UM).contains(&sigma_um)) {
        return Err(v.err(
            &[k("noise"), k("q_sigma_um")],
            format!(
                "expected a standard deviation in µm in [0, {MAX_Q_SIGMA_UM}], found {}",
                shown(sigma_um)
            ),
        ));
    }
    let vf = raw.verification;
    let verification_points = v.count(
        &[k("verification"), k("points")],
        vf.points,
        MAX_VERIFICATION_POINTS,
        "points",
    )?;
    let volume = VerificationVolume {
        radius: v.positive_mm(&[k("verification"), k("radius_mm")], vf.radius_mm)?,
        z_min: v.coordinate_mm(&[k("verification"), k("z_min_mm")], vf.z_min_mm)?,
        z_max: v.coordinate_mm(&[k("verification"), k("z_max_mm")], vf.z_max_mm)?,
    };
    if volume.z_min >= volume.z_max {
        return Err(v.err(
            &[k("verification"), k("z_max_mm")],
            "expected z_max_mm > z_min_mm",
        ));
    }
    if raw.cases.is_empty() {
        return Err(v.err(&[k("case")], "expected at least one [[case]]"));
    }
    if raw.cases.len() > MAX_CASES {
        return Err(v.err(
            &[k("case"), Seg::Index(MAX_CASES)],
            format!("expected at most {MAX_CASES} cases, found {}", raw.cases.len()),
        ));
    }
    let mut names = BTreeSet::new();
    let mut cases = Vec::new();
    for (ci, c) in raw.cases.iter().enumerate() {
        let at = |key| [k("case"), Seg::Index(ci), k(key)];
        if c.name.trim().is_empty()
            || c.name.chars().count() > MAX_NAME_CHARS
            || c.name.chars().any(char::is_control)
        {
            return Err(v.err(
                &at("name"),
                format!(
                    "expected a case name of 1 … {MAX_NAME_CHARS} printable characters, found {:?}",
                    c.name
                ),
            ));
        }
        if !names.insert(c.name.clone()) {
            return Err(v.err(&at("name"), format!("duplicate case name `{}`", c.name)));
        }
        let spheres: Vec<usize> = match &c.spheres {
            None => (0..artifacts.len()).collect(),
            Some(list) => {
                let mut seen = BTreeSet::new();
                let mut out = Vec::new();
                for (j, &s) in list.iter().enumerate() {
                    let p = [&at("spheres")[..], &[Seg::Index(j)]].concat();
                    if s == 0 || s > artifacts.len() {
                        return Err(v.err(
                            &p,
                            format!("sphere {s} does not exist: expected 1 … {}", artifacts.len()),
                        ));
                    }
                    if !seen.insert(s) {
                        return Err(v.err(&p, format!("sphere {s} listed twice")));
                    }
                    out.push(s - 1);
                }
                if out.is_empty() {
                    return Err(v.err(&at("spheres"), "expected at least one sphere"));
                }
                out
            }
        };
        let mut unknowns = Vec::new();
        for (j, name) in c.unknowns.iter().enumerate() {
            let p = [&at("unknowns")[..], &[Seg::Index(j)]].concat();
            let mut u: Unknown = name
                .parse()
                .map_err(|e: crate::identify::ParseUnknownError| v.err(&p, e.to_string()))?;
            if let Unknown::Radius(_) = u {
                // One R shared by the case's spheres: it is the radius of each of them.
                u = Unknown::Radius(spheres[0]);
            }
            if unknowns.contains(&u) {
                return Err(v.err(&p, format!("`{name}` listed twice")));
            }
            if matches!(u, Unknown::Backlash(_)) {
                return Err(v.err(
                    &p,
                    format!(
                        "`{name}` (ball-screw backlash) needs a flank model for every touch: `pcmm sweep` adds b0 b1 b2 to a case through `[sweep] flank_models`"
                    ),
                ));
            }
            if let Some(s) = u.sphere()
                && !spheres.contains(&s)
            {
                return Err(v.err(
                    &p,
                    format!(
                        "`{name}` refers to sphere {} which this case does not touch",
                        s + 1
                    ),
                ));
            }
            if let Unknown::Radius(first) = u {
                let r0 = artifacts[first].radius;
                if let Some(&other) = spheres.iter().find(|&&s| artifacts[s].radius != r0) {
                    return Err(v.err(
                        &p,
                        format!(
                            "unknown `R` is one radius shared by the case's spheres, but sphere {} is {} mm across and sphere {} {} mm: give the spheres one diameter or leave R known",
                            first + 1,
                            artifacts[first].radius * 2e3,
                            other + 1,
                            artifacts[other].radius * 2e3
                        ),
                    ));
                }
            }
            unknowns.push(u);
        }
        if unknowns.is_empty() {
            return Err(v.err(&at("unknowns"), "expected at least one unknown"));
        }
        let paper_rods = match c.paper_rod_length_mm {
            None => None,
            Some(l) => {
                let mut out = [0.0; 3];
                for (i, x) in l.iter().enumerate() {
                    out[i] =
                        v.positive_mm(&[&at("paper_rod_length_mm")[..], &[Seg::Index(i)]].concat(), *x)?;
                }
                Some(out)
            }
        };
        cases.push(Case {
            name: c.name.clone(),
            unknowns,
            spheres,
            paper_rods,
        });
    }
    let mut twin = TwinSettings {
        urdf: "urdf/pcmm.urdf".into(),
        overrides: Vec::new(),
        file: file.to_string(),
        text: text.into(),
    };
    if let Some(t) = &raw.twin {
        if let Some(u) = &t.urdf {
            twin.urdf = u.clone();
        }
        let mut push = |table: &'static str, name: &str, what: Override| {
            let path = [Seg::Key("twin"), Seg::Key(table), Seg::Key(name)];
            twin.overrides.push(TwinOverride {
                name: name.to_string(),
                what,
                key: path_name(&path),
                line: line_of(text, &path),
            });
        };
        for (name, &b) in &t.backlash_um {
            let val = nonneg_um(&v, "backlash_um", name, b)?;
            push("backlash_um", name, Override::Backlash(val));
        }
        for (name, c) in &t.clearance_um {
            let radial = nonneg_um(&v, "clearance_um", name, c.radial)?;
            let axial = nonneg_um(&v, "clearance_um", name, c.axial)?;
            push(
                "clearance_um",
                name,
                Override::Clearance(Clearance { radial, axial }),
            );
        }
        for (name, &f) in &t.friction_n {
            if !(f.is_finite() && (0.0..=MAX_FORCE_N).contains(&f)) {
                return Err(v.err(
                    &[k("twin"), k("friction_n"), k(name)],
                    format!("expected a force in N in [0, {MAX_FORCE_N}], found {}", shown(f)),
                ));
            }
            push("friction_n", name, Override::Friction(f));
        }
        for (name, &e) in &t.zero_offset_error_um {
            if !(e.is_finite() && e.abs() <= MAX_ZERO_OFFSET_UM) {
                return Err(v.err(
                    &[k("twin"), k("zero_offset_error_um"), k(name)],
                    format!(
                        "expected a number of µm within ±{MAX_ZERO_OFFSET_UM}, found {}",
                        shown(e)
                    ),
                ));
            }
            push("zero_offset_error_um", name, Override::ZeroOffsetError(e * 1e-6));
        }
    }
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
        attribution: raw.attribution,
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
        &mut rng_for(scenario.seed, super::runner::VERIFICATION_STREAM),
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
    Ok(scenario)
}
