//! The lab day in the outputs: the qualification and the ISO 10360-5 figures per machine
//! model, as a text table and as the `lab` block of `results.json` (lengths in the units the
//! keys name).

use std::fmt::Write as _;

use serde::Serialize;

use crate::lab::{LabTouches, ModelFigures, ModelSummary, Spread};
use crate::metrology::iso10360_5::ProbingTest;
use crate::metrology::map_record::MapRecord;
use crate::metrology::qualification::QualifiedProbe;
use crate::report::json::{LocationJson, locations_json};
use crate::run::RunResult;
use crate::scenario::Scenario;

/// The `lab` block of `results.json`.
#[derive(Debug, Clone, Serialize)]
pub struct LabJson {
    /// The qualification as set up (absent without `[qualification]`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub qualification: Option<QualificationJson>,
    /// The ISO 10360-5 test as set up (absent without `[acceptance]`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub probing_test: Option<ProbingSetupJson>,
    /// The stylus radius every identification of the first repeat used (mm): the effective
    /// radius qualified through the nominal model, or the nominal ball's.
    pub identification_ball_radius_mm: f64,
    /// Per machine model (the nominal one, then each converged case's), the first repeat.
    pub models: Vec<ModelJson>,
    /// Per case, the effective radius after each requalify-and-recalibrate round (mm; the
    /// last is the one its reported calibration used).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub requalified_radius_mm: Vec<RequalifiedJson>,
    /// Per model, the figures over the repeats (absent for one repeat).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub repeats: Option<Vec<ModelSummaryJson>>,
}

/// One case's requalification rounds.
#[derive(Debug, Clone, Serialize)]
pub struct RequalifiedJson {
    /// The case.
    pub case: String,
    /// Effective radius after each round (mm).
    pub radius_mm: Vec<f64>,
}

/// The qualification's setup and touches.
#[derive(Debug, Clone, Serialize)]
pub struct QualificationJson {
    /// The reference sphere (artifact number, from 1).
    pub artifact: usize,
    /// Its certified diameter (mm).
    pub calibrated_diameter_mm: f64,
    /// The certificate's standard uncertainty (µm).
    pub u_diameter_um: f64,
    /// The stylus ball's nominal radius (mm).
    pub nominal_ball_radius_mm: f64,
    /// The pre-travel map qualified ("none", "seat", "harmonics<degree>").
    pub map: String,
    /// Points planned.
    pub planned: usize,
    /// Touches made (first repeat).
    pub touches: usize,
    /// Planned points without a touch, with why.
    pub misses: Vec<MissJson>,
    /// The sphere located before the points (physics mode with `[cycle] locate`, first
    /// repeat; absent otherwise), as `cases[].locations`.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub locations: Vec<LocationJson>,
}

/// The ISO 10360-5 test's setup and touches.
#[derive(Debug, Clone, Serialize)]
pub struct ProbingSetupJson {
    /// The test sphere (artifact number, from 1).
    pub artifact: usize,
    /// Its certified diameter (mm).
    pub calibrated_diameter_mm: f64,
    /// MPE of P_Form (µm), if given.
    pub mpe_p_form_um: Option<f64>,
    /// MPE of P_Size (µm), if given.
    pub mpe_p_size_um: Option<f64>,
    /// Points planned.
    pub planned: usize,
    /// Touches made (first repeat).
    pub touches: usize,
    /// Planned points without a touch, with why.
    pub misses: Vec<MissJson>,
    /// The sphere located before the points (physics mode with `[cycle] locate`, first
    /// repeat; absent otherwise), as `cases[].locations`.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub locations: Vec<LocationJson>,
}

/// A lab point without a touch.
#[derive(Debug, Clone, Serialize)]
pub struct MissJson {
    /// Index in its plan.
    pub index: usize,
    /// Why.
    pub reason: String,
}

/// One model's figures.
#[derive(Debug, Clone, Serialize)]
pub struct ModelJson {
    /// "nominal" (before calibration) or the case name.
    pub model: String,
    /// The stylus qualified through this model.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub probe: Option<ProbeJson>,
    /// Why the qualification through this model failed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub qualification_error: Option<String>,
    /// The ISO 10360-5 figures through this model.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub iso10360_5: Option<ProbingJson>,
    /// Why the probing test through this model has no figures.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub iso10360_5_error: Option<String>,
    /// The ISO 10360-2 length test (adapted) through this model.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub iso10360_2: Option<LengthJson>,
    /// Why the length test through this model has no figures.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub iso10360_2_error: Option<String>,
}

/// ISO 10360-2 figures (adapted to the cylindrical verification volume).
#[derive(Debug, Clone, Serialize)]
pub struct LengthJson {
    /// Gauge measurements judged.
    pub measurements: usize,
    /// E0: the largest |E| of the gauges (µm).
    pub e0_um: f64,
    /// The largest |E| at the longest length of each line (µm).
    pub e0_longest_um: f64,
    /// Whether every |E| ≤ MPE_E (of the measurements made: see `complete`).
    pub conforms: bool,
    /// Whether every planned gauge measurement was made.
    pub complete: bool,
    /// The worst case, named.
    pub worst: String,
    /// Ball bars measured (centre to centre, beside each gauge).
    pub ball_bars: usize,
    /// The largest |E| of the ball bars (µm), which hides the probe's size.
    pub ball_bar_e_max_um: Option<f64>,
    /// Gauge measurements planned (lengths × repetitions; as many ball bars when planned).
    pub planned: usize,
    /// What was planned and not measured, per line and standard.
    pub not_measured: Vec<NotMeasuredJson>,
    /// What the plan could not do as ISO 10360-2 asks, in words.
    pub notes: Vec<String>,
}

/// Planned length measurements of one line and standard without a reading.
#[derive(Debug, Clone, Serialize)]
pub struct NotMeasuredJson {
    /// The line.
    pub line: String,
    /// "gauge" or "ball bar".
    pub standard: &'static str,
    /// How many measurements.
    pub count: usize,
    /// The first one's reason.
    pub reason: String,
}

/// A qualified stylus.
#[derive(Debug, Clone, Serialize)]
pub struct ProbeJson {
    /// Effective radius (mm).
    pub effective_radius_mm: f64,
    /// Its standard uncertainty (µm).
    pub u_effective_radius_um: f64,
    /// Mean pre-travel: nominal − effective radius (µm).
    pub mean_pretravel_um: f64,
    /// Range of the radial residuals of the reference-sphere fit (µm).
    pub fit_form_um: Option<f64>,
    /// Largest and smallest effective radius of the map over the reference sphere's points
    /// (mm), when a map was qualified.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub map_radius_range_mm: Option<[f64; 2]>,
    /// The pre-travel map itself, when one was qualified: its convention, r0, each term with
    /// its coefficient, its coverage ([`MapRecord`]; `pcmm serve --calibration` rebuilds it
    /// and reports its radius along each point's IJK as ER()).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub map: Option<MapRecord>,
}

/// ISO 10360-5 figures.
#[derive(Debug, Clone, Serialize)]
pub struct ProbingJson {
    /// Points evaluated.
    pub points: usize,
    /// `P_Form.Sph.1x25::SS:Tact` (µm).
    pub p_form_um: f64,
    /// `P_Size.Sph.1x25::SS:Tact` (µm).
    pub p_size_um: f64,
    /// Fitted − certified diameter (µm).
    pub size_error_um: f64,
    /// Whether P_Form ≤ its MPE (absent without an MPE).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub p_form_conforms: Option<bool>,
    /// Whether P_Size ≤ its MPE (absent without an MPE).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub p_size_conforms: Option<bool>,
}

/// A model's figures over the repeats (µm, the radius in mm).
#[derive(Debug, Clone, Serialize)]
pub struct ModelSummaryJson {
    /// The model.
    pub model: String,
    /// Repeats that have it.
    pub repeats: usize,
    /// Effective radius (mm).
    pub effective_radius_mm: SpreadJson,
    /// P_Form (µm).
    pub p_form_um: SpreadJson,
    /// Signed size error (µm).
    pub size_error_um: SpreadJson,
    /// P_Size (µm).
    pub p_size_um: SpreadJson,
    /// ISO 10360-2 E0 (µm).
    pub e0_um: SpreadJson,
    /// The ball bars' largest |E| (µm).
    pub ball_bar_e_max_um: SpreadJson,
}

/// Statistics of one figure, in the unit of its key.
#[derive(Debug, Clone, Serialize)]
pub struct SpreadJson {
    /// Values counted (absent figures are not counted, never zero).
    pub count: usize,
    /// Mean.
    pub mean: Option<f64>,
    /// Sample standard deviation.
    pub std: Option<f64>,
    /// Largest value.
    pub max: Option<f64>,
}

fn spread(s: &Spread, scale: f64) -> SpreadJson {
    SpreadJson {
        count: s.count,
        mean: s.mean.map(|v| v * scale),
        std: s.std.map(|v| v * scale),
        max: s.max.map(|v| v * scale),
    }
}

fn misses(t: Option<&LabTouches>) -> (usize, Vec<MissJson>) {
    t.map_or((0, Vec::new()), |t| {
        (
            t.touches.len(),
            t.misses
                .iter()
                .map(|(index, reason)| MissJson {
                    index: *index,
                    reason: reason.clone(),
                })
                .collect(),
        )
    })
}

fn locations(t: Option<&LabTouches>) -> Vec<LocationJson> {
    t.map_or_else(Vec::new, |t| locations_json(&t.locations))
}

fn probe_json(p: &QualifiedProbe, s: &Scenario) -> ProbeJson {
    let range = p.map.as_ref().and_then(|_| {
        let spec = s.qualification.as_ref()?;
        let plan = crate::lab::qualification_plan(s)?;
        let r: Vec<f64> = plan.iter().map(|x| p.radius_along(&x.normal)).collect();
        let _ = spec;
        Some([
            r.iter().copied().fold(f64::MAX, f64::min) * 1e3,
            r.iter().copied().fold(f64::MIN, f64::max) * 1e3,
        ])
    });
    ProbeJson {
        effective_radius_mm: p.effective_radius_m * 1e3,
        u_effective_radius_um: p.u_effective_radius_m * 1e6,
        mean_pretravel_um: p.mean_pretravel_m() * 1e6,
        fit_form_um: p.sphere_fit.as_ref().map(|f| f.form_range() * 1e6),
        map_radius_range_mm: range,
        map: p.map.as_ref().map(MapRecord::of),
    }
}

fn probing_json(t: &ProbingTest, s: &Scenario) -> ProbingJson {
    let a = s.acceptance.as_ref();
    ProbingJson {
        points: t.points.len(),
        p_form_um: t.form_m * 1e6,
        p_size_um: t.size_m * 1e6,
        size_error_um: t.size_error_m * 1e6,
        p_form_conforms: a.and_then(|a| a.mpe_p_form).map(|m| t.form_m <= m),
        p_size_conforms: a.and_then(|a| a.mpe_p_size).map(|m| t.size_m <= m),
    }
}

fn model_json(m: &ModelFigures, s: &Scenario) -> ModelJson {
    let (probe, qualification_error) = match &m.probe {
        None => (None, None),
        Some(Ok(p)) => (Some(probe_json(p, s)), None),
        Some(Err(e)) => (None, Some(e.to_string())),
    };
    let (iso10360_5, iso10360_5_error) = match &m.probing {
        None => (None, None),
        Some(Ok(t)) => (Some(probing_json(t, s)), None),
        Some(Err(e)) => (None, Some(e.to_string())),
    };
    let (iso10360_2, iso10360_2_error) = match &m.lengths {
        None => (None, None),
        Some(Ok(l)) => (
            Some(LengthJson {
                measurements: l.report.results.len(),
                e0_um: l.report.e0_max_m * 1e6,
                e0_longest_um: l.report.e0_longest_m * 1e6,
                conforms: l.report.conforms,
                complete: l.is_complete(),
                worst: l.report.worst_case_text(),
                ball_bars: l.ball_bars,
                ball_bar_e_max_um: l.ball_bar_e_max_m.map(|v| v * 1e6),
                planned: l.planned,
                not_measured: crate::lab::misses_by_line(&l.misses)
                    .into_iter()
                    .map(|(line, standard, count, reason)| NotMeasuredJson {
                        line: line.to_string(),
                        standard,
                        count,
                        reason,
                    })
                    .collect(),
                notes: l.notes.clone(),
            }),
            None,
        ),
        Some(Err(e)) => (None, Some(e.to_string())),
    };
    ModelJson {
        model: m.model.clone(),
        probe,
        qualification_error,
        iso10360_5,
        iso10360_5_error,
        iso10360_2,
        iso10360_2_error,
    }
}

/// The stylus radius the identifications of the first repeat used (m).
fn identification_radius(result: &RunResult) -> f64 {
    result
        .lab
        .as_ref()
        .and_then(|l| l.models.first())
        .and_then(|m| m.probe.as_ref()?.as_ref().ok())
        .map_or(result.scenario.ball_radius, |p| p.effective_radius_m)
}

/// The `lab` block (`None` without `[qualification]` and `[acceptance]`).
#[must_use]
pub fn lab_json(result: &RunResult) -> Option<LabJson> {
    let lab = result.lab.as_ref()?;
    let s = &result.scenario;
    let qualification = s.qualification.as_ref().map(|q| {
        let (touches, misses) = misses(lab.qualification.as_ref());
        QualificationJson {
            artifact: q.artifact + 1,
            calibrated_diameter_mm: q.reference.diameter_m * 1e3,
            u_diameter_um: q.reference.u_diameter_m * 1e6,
            nominal_ball_radius_mm: s.ball_radius * 1e3,
            map: q.map_name.clone(),
            planned: q.points,
            touches,
            misses,
            locations: locations(lab.qualification.as_ref()),
        }
    });
    let probing_test = s.acceptance.as_ref().map(|a| {
        let (touches, misses) = misses(lab.probing.as_ref());
        ProbingSetupJson {
            artifact: a.probing_sphere + 1,
            calibrated_diameter_mm: a.probing_diameter * 1e3,
            mpe_p_form_um: a.mpe_p_form.map(|m| m * 1e6),
            mpe_p_size_um: a.mpe_p_size.map(|m| m * 1e6),
            planned: 25,
            touches,
            misses,
            locations: locations(lab.probing.as_ref()),
        }
    });
    Some(LabJson {
        qualification,
        probing_test,
        identification_ball_radius_mm: identification_radius(result) * 1e3,
        models: lab.models.iter().map(|m| model_json(m, s)).collect(),
        requalified_radius_mm: lab
            .requalified
            .iter()
            .filter(|(_, r)| !r.is_empty())
            .map(|(case, r)| RequalifiedJson {
                case: case.clone(),
                radius_mm: r.iter().map(|x| x * 1e3).collect(),
            })
            .collect(),
        repeats: result
            .lab_summary
            .as_ref()
            .map(|v| v.iter().map(summary_json).collect()),
    })
}

fn summary_json(m: &ModelSummary) -> ModelSummaryJson {
    ModelSummaryJson {
        model: m.model.clone(),
        repeats: m.repeats,
        effective_radius_mm: spread(&m.effective_radius, 1e3),
        p_form_um: spread(&m.form, 1e6),
        size_error_um: spread(&m.size_error, 1e6),
        p_size_um: spread(&m.size, 1e6),
        e0_um: spread(&m.e0, 1e6),
        ball_bar_e_max_um: spread(&m.ball_bar, 1e6),
    }
}

fn verdict(value: f64, mpe: Option<f64>) -> &'static str {
    match mpe {
        None => "",
        Some(m) if value <= m => " pass",
        Some(_) => " FAIL",
    }
}

/// The lab day as text: the qualification, then per model the stylus radius qualified
/// through it and its ISO 10360-5 figures with verdicts (empty without a lab day).
#[must_use]
pub fn lab_table(result: &RunResult) -> String {
    let Some(lab) = result.lab.as_ref() else {
        return String::new();
    };
    let s = &result.scenario;
    let mut out = String::new();
    let _ = writeln!(out, "\nLab day");
    if let Some(q) = &s.qualification {
        let (n, m) = misses(lab.qualification.as_ref());
        let _ = writeln!(
            out,
            "  qualification: sphere {} (certified Ø {:.4} mm ± {:.2} µm), {} of {} points touched, map: {}; nominal ball r = {:.4} mm",
            q.artifact + 1,
            q.reference.diameter_m * 1e3,
            q.reference.u_diameter_m * 1e6,
            n,
            q.points,
            q.map_name,
            s.ball_radius * 1e3
        );
        for miss in m.iter().take(3) {
            let _ = writeln!(out, "    point {}: {}", miss.index, miss.reason);
        }
        let _ = writeln!(
            out,
            "  first calibration with r = {:.5} mm (qualified through the nominal model: the machine as it is before calibration)",
            identification_radius(result) * 1e3
        );
        for (case, r) in lab.requalified.iter().filter(|(_, r)| !r.is_empty()) {
            let v: Vec<String> = r.iter().map(|x| format!("{:.5}", x * 1e3)).collect();
            let _ = writeln!(
                out,
                "  [{case}] requalified through its calibration and calibrated again, {} round(s): r = {} mm (the last is the reported calibration's)",
                r.len(),
                v.join(" → ")
            );
        }
    }
    if let Some(a) = &s.acceptance {
        let (n, _) = misses(lab.probing.as_ref());
        let mpe = |m: Option<f64>| m.map_or_else(|| "—".to_string(), |v| format!("{:.2} µm", v * 1e6));
        let _ = writeln!(
            out,
            "  ISO 10360-5: sphere {} (Ø {:.4} mm), {n} of 25 points; MPE P_Form {}, P_Size {}",
            a.probing_sphere + 1,
            a.probing_diameter * 1e3,
            mpe(a.mpe_p_form),
            mpe(a.mpe_p_size)
        );
    }
    let _ = writeln!(
        out,
        "\n  {:<24} {:>14} {:>10} {:>12} {:>12} {:>12}",
        "model", "r_eff (mm)", "u (µm)", "P_Form (µm)", "P_Size (µm)", "size err (µm)"
    );
    let acc = s.acceptance.as_ref();
    for m in &lab.models {
        let (r, u) = match &m.probe {
            Some(Ok(p)) => (
                format!("{:.5}", p.effective_radius_m * 1e3),
                format!("{:.3}", p.u_effective_radius_m * 1e6),
            ),
            Some(Err(_)) => ("failed".into(), "—".into()),
            None => (format!("{:.5}*", s.ball_radius * 1e3), "—".into()),
        };
        let (f, z, e) = match &m.probing {
            Some(Ok(t)) => (
                format!(
                    "{:.3}{}",
                    t.form_m * 1e6,
                    verdict(t.form_m, acc.and_then(|a| a.mpe_p_form))
                ),
                format!(
                    "{:.3}{}",
                    t.size_m * 1e6,
                    verdict(t.size_m, acc.and_then(|a| a.mpe_p_size))
                ),
                format!("{:+.3}", t.size_error_m * 1e6),
            ),
            Some(Err(_)) => ("failed".into(), "failed".into(), "—".into()),
            None => ("—".into(), "—".into(), "—".into()),
        };
        let name = if m.model == crate::lab::LAB_NOMINAL_MODEL {
            "nominal (before)".to_string()
        } else {
            format!("{} (after)", m.model)
        };
        let _ = writeln!(out, "  {name:<24} {r:>14} {u:>10} {f:>12} {z:>12} {e:>12}");
        for err in [
            m.probe.as_ref().and_then(|p| p.as_ref().err()),
            m.probing.as_ref().and_then(|p| p.as_ref().err()),
        ]
        .into_iter()
        .flatten()
        {
            let _ = writeln!(out, "    {}: {err}", m.model);
        }
    }
    if s.qualification.is_none() {
        let _ = writeln!(out, "  * the nominal ball: no [qualification]");
    }
    if let Some(mpe) = acc.and_then(|a| a.mpe_e) {
        let _ = writeln!(
            out,
            "\n  ISO 10360-2 (adapted: 7 lines of the verification cylinder × 5 lengths × 3, gauges probed from opposite sides where the hanging stylus can; ball bars beside), MPE_E = {} + L/{} µm:",
            mpe.a_um, mpe.k
        );
        // The plan's notes are printed once, when `pcmm run` plans the test before any touch
        // (and kept in results.json).
        let first = lab.models.iter().find_map(|m| m.lengths.as_ref()?.as_ref().ok());
        if let Some(l) = first
            && (s.mode == crate::scenario::Mode::Physics || !l.misses.is_empty())
        {
            let how = if s.mode == crate::scenario::Mode::Physics {
                "on the twin, one gauge (then its ball bar) at a time, the moves planned through the first identifiable calibration (else the nominal model)"
            } else {
                "read by the true machine's inverse kinematics"
            };
            let _ = writeln!(
                out,
                "  {how}: {} of {} gauge and {} ball-bar measurements made{}",
                l.report.results.len(),
                l.planned,
                l.ball_bars,
                if l.is_complete() {
                    ""
                } else {
                    " (incomplete: a verdict on what was measured only)"
                }
            );
            for (line, what, count, reason) in crate::lab::misses_by_line(&l.misses) {
                let _ = writeln!(
                    out,
                    "    not measured, {line}: {count} {what} measurement(s): {reason}"
                );
            }
        }
        for m in &lab.models {
            match &m.lengths {
                Some(Ok(l)) => {
                    let _ = writeln!(
                        out,
                        "  {:<24} E0 {:.3} µm{} (longest lengths {:.3} µm); ball bars max |E| {} µm; worst: {}",
                        m.model,
                        l.report.e0_max_m * 1e6,
                        if l.report.conforms { " pass" } else { " FAIL" },
                        l.report.e0_longest_m * 1e6,
                        l.ball_bar_e_max_m
                            .map_or("—".into(), |v| format!("{:.3}", v * 1e6)),
                        l.report.worst_case_text()
                    );
                }
                Some(Err(e)) => {
                    let _ = writeln!(out, "  {:<24} no figures: {e}", m.model);
                }
                None => {}
            }
        }
    }
    if let Some(sum) = &result.lab_summary {
        let _ = writeln!(out, "\n  over {} repeats (mean ± std, max):", s.repeats);
        for m in sum {
            let f = |x: &Spread, scale: f64, digits: usize| match (x.mean, x.std, x.max) {
                (Some(mean), std, Some(max)) => format!(
                    "{:.digits$} ± {} (max {:.digits$})",
                    mean * scale,
                    std.map_or("—".into(), |v| format!("{:.digits$}", v * scale)),
                    max * scale
                ),
                _ => "—".into(),
            };
            let _ = writeln!(
                out,
                "  {:<24} r_eff {} mm; P_Form {} µm; P_Size {} µm",
                m.model,
                f(&m.effective_radius, 1e3, 5),
                f(&m.form, 1e6, 3),
                f(&m.size, 1e6, 3)
            );
            if m.e0.count > 0 {
                let _ = writeln!(
                    out,
                    "  {:<24} E0 {} µm; ball bars {} µm",
                    "",
                    f(&m.e0, 1e6, 3),
                    f(&m.ball_bar, 1e6, 3)
                );
            }
        }
    }
    out
}
