//! Plots of a sweep (I/O edge): identified rod-length error, verification error and (with
//! `[acceptance]`) the ISO 10360-5 P_Form and (with `mpe_e_um`) the ISO 10360-2 E0 through
//! each fit's model against
//! every swept quantity with two or more values (backlash, clearance, guide friction): one
//! figure per value of the other swept quantities, one panel per case × plan, one curve per fit
//! method, error bars ± one standard deviation over the repeats. Each as SVG (text left to the viewer's fonts) and PNG (text drawn from the
//! embedded DejaVu Sans, so no system font is needed).

use std::path::{Path, PathBuf};
use std::sync::Once;

use plotters::coord::Shift;
use plotters::prelude::*;

use super::SweepError;
use super::store::Manifest;
use super::summary::{PointSummary, Stat};
use crate::mechanics::FlankModel;
use crate::scenario::sweep::{GridPoint, Method};

/// A quantity swept along the x axis.
struct XAxis {
    name: &'static str,
    unit: &'static str,
    label: &'static str,
    value: fn(&GridPoint) -> f64,
}

const X_AXES: [XAxis; 3] = [
    XAxis {
        name: "backlash",
        unit: "µm",
        label: "backlash b of each screw (µm)",
        value: |p| (p.backlash[0] * 1e12).round() / 1e6,
    },
    XAxis {
        name: "clearance",
        unit: "µm",
        label: "bearing clearance (µm)",
        value: |p| (p.clearance * 1e12).round() / 1e6,
    },
    XAxis {
        name: "friction",
        unit: "N",
        label: "guide friction (N)",
        value: |p| p.friction.unwrap_or(0.0),
    },
];

/// A plotted quantity: one series per summary (a magnitude, on a log axis) or one per rod
/// (`signed`: l0 l1 l2 with their signs, on a linear axis through zero).
struct Quantity {
    name: &'static str,
    title: &'static str,
    label: &'static str,
    signed: bool,
    series: fn(&PointSummary) -> Vec<Series>,
}

/// One series of a summary: the rod (for a signed quantity) and its statistics.
type Series = (Option<usize>, Stat);

const QUANTITIES: [Quantity; 5] = [
    Quantity {
        name: "rod_error",
        title: "identified rod-length error",
        label: "largest |rod length error| (µm)",
        signed: false,
        series: |s| s.rod_error_um.map(|st| (None, st)).into_iter().collect(),
    },
    Quantity {
        name: "verification",
        title: "verification error",
        label: "verification: largest tip error (µm)",
        signed: false,
        series: |s| s.verification_max_um.map(|st| (None, st)).into_iter().collect(),
    },
    // With `[acceptance]` only (no summary has the series otherwise, so no figure is drawn).
    Quantity {
        name: "p_form",
        title: "ISO 10360-5 P_Form through the calibrated model",
        label: "P_Form (µm)",
        signed: false,
        series: |s| s.p_form_um.map(|st| (None, st)).into_iter().collect(),
    },
    // With `[acceptance] mpe_e_um` only.
    Quantity {
        name: "e0",
        title: "ISO 10360-2 E0 through the calibrated model",
        label: "E0: largest |gauge length error| (µm)",
        signed: false,
        series: |s| s.e0_um.map(|st| (None, st)).into_iter().collect(),
    },
    Quantity {
        name: "rod_signed_error",
        title: "signed rod-length errors",
        label: "rod length: identified − true (µm)",
        signed: true,
        series: |s| {
            s.rod_signed_um
                .iter()
                .filter_map(|(n, st)| Some((Some(rod_index(n)?), *st)))
                .collect()
        },
    },
];

/// 0, 1, 2 for l0, l1, l2.
fn rod_index(name: &str) -> Option<usize> {
    ["l0", "l1", "l2"].iter().position(|r| *r == name)
}

/// One curve: a fit method's mean ± std against x (of one rod, for a signed quantity).
struct Curve {
    method: Method,
    rod: Option<usize>,
    /// (x, mean, std)
    points: Vec<(f64, f64, f64)>,
}

/// One panel: a case on a plan.
struct Panel {
    title: String,
    curves: Vec<Curve>,
}

/// One figure: every case × plan for one value of the other swept quantities.
struct Figure {
    /// The other quantities' values ("" when nothing else varies), for the title and file name.
    others: String,
    rows: usize,
    cols: usize,
    panels: Vec<Panel>,
    methods: Vec<Method>,
}

fn method_color(m: Method) -> RGBColor {
    match m {
        Method::Paper => RGBColor(200, 30, 30),
        Method::Aware(FlankModel::Direction) => RGBColor(230, 140, 0),
        Method::Aware(FlankModel::Load) => RGBColor(30, 80, 200),
        Method::Aware(FlankModel::Truth) => RGBColor(20, 150, 60),
    }
}

fn method_label(m: Method) -> &'static str {
    match m {
        Method::Paper => "paper's unknowns (no backlash)",
        Method::Aware(FlankModel::Direction) => "aware, flanks from the motion",
        Method::Aware(FlankModel::Load) => "aware, flanks from the nut load",
        Method::Aware(FlankModel::Truth) => "aware, true flanks (oracle)",
    }
}

/// The values of a point, other than `x` and the plan, that vary over the grid.
fn others(p: &GridPoint, x: &XAxis, points: &[GridPoint]) -> String {
    let varies = |f: &dyn Fn(&GridPoint) -> String| points.iter().any(|q| f(q) != f(&points[0]));
    let mut parts = Vec::new();
    if varies(&|q| q.mode.name().into()) {
        parts.push(format!("{} mode", p.mode.name()));
    }
    for ax in &X_AXES {
        if ax.name != x.name && varies(&|q| format!("{}", (ax.value)(q))) {
            parts.push(format!("{} {} {}", ax.name, (ax.value)(p), ax.unit));
        }
    }
    parts.join(", ")
}

fn figures(manifest: &Manifest, summaries: &[PointSummary], x: &XAxis, q: &Quantity) -> Vec<Figure> {
    let mut plans: Vec<&str> = Vec::new();
    for p in &manifest.points {
        if !plans.contains(&p.plan.name()) {
            plans.push(p.plan.name());
        }
    }
    let mut figs: Vec<Figure> = Vec::new();
    for s in summaries {
        let series = (q.series)(s);
        if series.is_empty() {
            continue;
        }
        let rest = others(&s.point, x, &manifest.points);
        let fig = match figs.iter().position(|f| f.others == rest) {
            Some(i) => &mut figs[i],
            None => {
                figs.push(Figure {
                    others: rest,
                    rows: manifest.cases.len(),
                    cols: plans.len(),
                    panels: manifest
                        .cases
                        .iter()
                        .flat_map(|c| {
                            plans.iter().map(move |p| Panel {
                                title: format!("{c}, {p} plan"),
                                curves: Vec::new(),
                            })
                        })
                        .collect(),
                    methods: manifest.methods.clone(),
                });
                figs.last_mut().expect("just pushed")
            }
        };
        let row = manifest.cases.iter().position(|c| *c == s.case).unwrap_or(0);
        let col = plans.iter().position(|p| *p == s.point.plan.name()).unwrap_or(0);
        let panel = &mut fig.panels[row * fig.cols + col];
        for (rod, st) in series {
            let pt = ((x.value)(&s.point), st.mean, st.std);
            match panel
                .curves
                .iter_mut()
                .find(|c| c.method == s.method && c.rod == rod)
            {
                Some(c) => c.points.push(pt),
                None => panel.curves.push(Curve {
                    method: s.method,
                    rod,
                    points: vec![pt],
                }),
            }
        }
    }
    for f in &mut figs {
        for p in &mut f.panels {
            for c in &mut p.curves {
                c.points.sort_by(|a, b| a.0.total_cmp(&b.0));
            }
        }
    }
    figs
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    fig: &Figure,
    title: &str,
    x: &XAxis,
    q: &Quantity,
) -> Result<(), String> {
    // Both backends measure text with the embedded font (the SVG's text is still drawn by the
    // viewer).
    register_font();
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(e)?;
    let root = root.titled(title, ("sans-serif", 22)).map_err(e)?;
    // A legend strip under the title: one sample line per fit method.
    let (legend, body) = root.split_vertically(if q.signed { 30 + ROD_KEY } else { 30 });
    let mut lx = 20;
    for m in &fig.methods {
        let c = method_color(*m);
        legend
            .draw(&PathElement::new(
                vec![(lx, 15), (lx + 30, 15)],
                c.stroke_width(3),
            ))
            .map_err(e)?;
        legend
            .draw(&Circle::new((lx + 15, 15), 4, c.filled()))
            .map_err(e)?;
        let label = method_label(*m);
        legend
            .draw(&Text::new(label, (lx + 38, 7), ("sans-serif", 15)))
            .map_err(e)?;
        lx += 60 + 8 * label.chars().count() as i32;
    }
    if q.signed {
        // A second row: the marker of each rod.
        let mut lx = 20;
        for rod in 0..3 {
            rod_marker(&legend, rod, (lx + 6, 42), &BLACK).map_err(e)?;
            legend
                .draw(&Text::new(format!("l{rod}"), (lx + 16, 34), ("sans-serif", 15)))
                .map_err(e)?;
            lx += 60;
        }
        signed_panels(&body, fig, x, q).map_err(e)?;
        return root.present().map_err(e);
    }
    let all: Vec<(f64, f64, f64)> = fig
        .panels
        .iter()
        .flat_map(|p| p.curves.iter().flat_map(|c| c.points.iter().copied()))
        .collect();
    let (mut x0, mut x1) = all.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
        (a.min(p.0), b.max(p.0))
    });
    if !(x0.is_finite() && x1 > x0) {
        x0 = 0.0;
        x1 = 1.0;
    }
    let pad = 0.04 * (x1 - x0);
    let floor = all
        .iter()
        .map(|p| p.1)
        .filter(|v| *v > 0.0)
        .fold(f64::INFINITY, f64::min)
        .min(1.0)
        / 2.0;
    let floor = if floor.is_finite() { floor } else { 1e-3 };
    let top = all.iter().map(|p| p.1 + p.2).fold(floor * 10.0, f64::max) * 2.0;
    let areas = body.split_evenly((fig.rows.max(1), fig.cols.max(1)));
    for (area, panel) in areas.iter().zip(&fig.panels) {
        let mut chart = ChartBuilder::on(area)
            .caption(&panel.title, ("sans-serif", 17))
            .margin(10)
            .x_label_area_size(44)
            .y_label_area_size(64)
            .build_cartesian_2d((x0 - pad)..(x1 + pad), (floor..top).log_scale())
            .map_err(e)?;
        chart
            .configure_mesh()
            .x_desc(x.label)
            .y_desc(q.label)
            .label_style(("sans-serif", 13))
            .axis_desc_style(("sans-serif", 14))
            .y_label_formatter(&|v| format!("{v}"))
            .draw()
            .map_err(e)?;
        for c in &panel.curves {
            let color = method_color(c.method);
            let pts: Vec<(f64, f64)> = c.points.iter().map(|p| (p.0, p.1.max(floor))).collect();
            chart
                .draw_series(LineSeries::new(pts.clone(), color.stroke_width(2)))
                .map_err(e)?;
            chart
                .draw_series(pts.iter().map(|&p| Circle::new(p, 4, color.filled())))
                .map_err(e)?;
            // Error bars: ± one standard deviation over the repeats, with caps.
            chart
                .draw_series(c.points.iter().map(|&(px, m, s)| {
                    ErrorBar::new_vertical(
                        px,
                        (m - s).max(floor),
                        m.max(floor),
                        (m + s).max(floor),
                        color.stroke_width(1),
                        8,
                    )
                }))
                .map_err(e)?;
        }
    }
    root.present().map_err(e)
}

/// Extra height of the legend strip of a signed plot (the rods' markers), px.
const ROD_KEY: u32 = 25;

/// The marker of rod `rod` (circle, triangle, square) at pixel `at` of `area`.
fn rod_marker<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    rod: usize,
    at: (i32, i32),
    color: &RGBColor,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    match rod {
        0 => area.draw(&Circle::new(at, 4, color.filled())),
        1 => area.draw(&TriangleMarker::new(at, 6, color.filled())),
        _ => area.draw(&Rectangle::new(
            [(at.0 - 4, at.1 - 4), (at.0 + 4, at.1 + 4)],
            color.filled(),
        )),
    }
}

/// The panels of a signed quantity: linear axis through zero, one curve per method and rod
/// (colour: method, marker: rod), error bars ± one standard deviation.
fn signed_panels<DB: DrawingBackend>(
    body: &DrawingArea<DB, Shift>,
    fig: &Figure,
    x: &XAxis,
    q: &Quantity,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let all: Vec<(f64, f64, f64)> = fig
        .panels
        .iter()
        .flat_map(|p| p.curves.iter().flat_map(|c| c.points.iter().copied()))
        .collect();
    let (mut x0, mut x1) = all.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
        (a.min(p.0), b.max(p.0))
    });
    if !(x0.is_finite() && x1 > x0) {
        x0 = 0.0;
        x1 = 1.0;
    }
    let pad = 0.04 * (x1 - x0);
    let areas = body.split_evenly((fig.rows.max(1), fig.cols.max(1)));
    for (area, panel) in areas.iter().zip(&fig.panels) {
        // Each panel its own y range through zero: the cases' errors differ by orders of
        // magnitude, and a shared range would flatten the small ones onto the axis.
        let (lo, hi) = panel
            .curves
            .iter()
            .flat_map(|c| c.points.iter())
            .fold((0.0f64, 0.0f64), |(a, b), p| (a.min(p.1 - p.2), b.max(p.1 + p.2)));
        let span = (hi - lo).max(1.0);
        let (lo, hi) = (lo - 0.08 * span, hi + 0.08 * span);
        let mut chart = ChartBuilder::on(area)
            .caption(&panel.title, ("sans-serif", 17))
            .margin(10)
            .x_label_area_size(44)
            .y_label_area_size(64)
            .build_cartesian_2d((x0 - pad)..(x1 + pad), lo..hi)?;
        chart
            .configure_mesh()
            .x_desc(x.label)
            .y_desc(q.label)
            .label_style(("sans-serif", 13))
            .axis_desc_style(("sans-serif", 14))
            .draw()?;
        chart.draw_series(LineSeries::new(
            vec![(x0 - pad, 0.0), (x1 + pad, 0.0)],
            BLACK.stroke_width(1),
        ))?;
        for c in &panel.curves {
            let color = method_color(c.method);
            let pts: Vec<(f64, f64)> = c.points.iter().map(|p| (p.0, p.1)).collect();
            chart.draw_series(LineSeries::new(pts.clone(), color.stroke_width(2)))?;
            let style = color.filled();
            match c.rod.unwrap_or(0) {
                0 => chart.draw_series(pts.iter().map(|&p| Circle::new(p, 4, style)))?,
                1 => chart.draw_series(
                    pts.iter()
                        .map(|&p| EmptyElement::at(p) + TriangleMarker::new((0, 0), 6, style)),
                )?,
                _ => chart.draw_series(
                    pts.iter()
                        .map(|&p| EmptyElement::at(p) + Rectangle::new([(-4, -4), (4, 4)], style)),
                )?,
            };
            chart.draw_series(
                c.points
                    .iter()
                    .map(|&(px, m, s)| ErrorBar::new_vertical(px, m - s, m, m + s, color.stroke_width(1), 8)),
            )?;
        }
    }
    Ok(())
}

static FONT: Once = Once::new();

fn register_font() {
    FONT.call_once(|| {
        // The embedded font is valid TrueType; a failure would only leave PNG text blank.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, dejavu::sans::regular());
    });
}

/// Pixel size of a figure: 460 × 330 per panel plus the title and legend (and the rods'
/// key of a signed quantity).
fn size(fig: &Figure, q: &Quantity) -> (u32, u32) {
    (
        460 * fig.cols.max(1) as u32 + 20,
        330 * fig.rows.max(1) as u32 + 70 + if q.signed { ROD_KEY } else { 0 },
    )
}

/// One figure to render, with its title, axes and provenance.
struct Job<'a> {
    fig: &'a Figure,
    title: &'a str,
    x: &'a XAxis,
    q: &'a Quantity,
    provenance: &'a str,
}

fn svg(job: &Job<'_>) -> Result<String, String> {
    let mut s = String::new();
    {
        let root = SVGBackend::with_string(&mut s, size(job.fig, job.q)).into_drawing_area();
        draw(&root, job.fig, job.title, job.x, job.q)?;
    }
    let provenance = job.provenance;
    // Provenance as a comment right after the root element's start tag.
    let at = s.find('>').map_or(0, |i| i + 1);
    s.insert_str(at, &format!("\n<!-- {} -->", provenance.replace("--", "- -")));
    Ok(s)
}

fn png(job: &Job<'_>) -> Result<Vec<u8>, String> {
    let (w, h) = size(job.fig, job.q);
    let mut buf = vec![0u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        draw(&root, job.fig, job.title, job.x, job.q)?;
    }
    let provenance = job.provenance;
    let mut out = Vec::new();
    let mut enc = png::Encoder::new(&mut out, w, h);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    enc.add_text_chunk("Software".into(), provenance.into())
        .map_err(|e| e.to_string())?;
    let mut wr = enc.write_header().map_err(|e| e.to_string())?;
    wr.write_image_data(&buf).map_err(|e| e.to_string())?;
    wr.finish().map_err(|e| e.to_string())?;
    Ok(out)
}

/// Write the plots of `summaries` into `dir`; returns the files written.
pub fn write_plots(
    dir: &Path,
    manifest: &Manifest,
    summaries: &[PointSummary],
) -> Result<Vec<PathBuf>, SweepError> {
    let mut out = Vec::new();
    let provenance = manifest.provenance.line();
    for x in &X_AXES {
        let mut values: Vec<f64> = manifest.points.iter().map(|p| (x.value)(p)).collect();
        values.sort_by(f64::total_cmp);
        values.dedup();
        if values.len() < 2 {
            continue;
        }
        for q in &QUANTITIES {
            for fig in figures(manifest, summaries, x, q) {
                let title = format!(
                    "{}: {} against {}{} — mean ± 1 std over {} repeats",
                    manifest.scenario,
                    q.title,
                    x.name,
                    if fig.others.is_empty() {
                        String::new()
                    } else {
                        format!(" ({})", fig.others)
                    },
                    manifest.repeats
                );
                let suffix: String = fig
                    .others
                    .replace("µm", "um")
                    .chars()
                    .map(|c| {
                        if c.is_ascii_alphanumeric() || c == '.' {
                            c
                        } else {
                            '_'
                        }
                    })
                    .collect();
                let name = if suffix.is_empty() {
                    format!("{}_vs_{}", q.name, x.name)
                } else {
                    format!("{}_vs_{}_{suffix}", q.name, x.name)
                };
                let fail = |e: String| SweepError::io(&dir.join(&name), format!("cannot draw: {e}"));
                let job = Job {
                    fig: &fig,
                    title: &title,
                    x,
                    q,
                    provenance: &provenance,
                };
                let s = svg(&job).map_err(fail)?;
                let path = dir.join(format!("{name}.svg"));
                crate::loader::write_atomic(&path, s.as_bytes()).map_err(|e| SweepError::io(&path, e))?;
                out.push(path);
                let p = png(&job).map_err(fail)?;
                let path = dir.join(format!("{name}.png"));
                crate::loader::write_atomic(&path, &p).map_err(|e| SweepError::io(&path, e))?;
                out.push(path);
            }
        }
    }
    Ok(out)
}
