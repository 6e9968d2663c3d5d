//! Plots of a sweep (I/O edge): identified rod-length error and verification error against
//! every swept quantity with two or more values (backlash, clearance, guide friction), one
//! panel per case, one curve per plan × fit method, error bars ± one standard deviation over
//! the repeats. Each as SVG (text left to the viewer's fonts) and PNG (text drawn from the
//! embedded DejaVu Sans, so no system font is needed).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Once;

use plotters::coord::Shift;
use plotters::prelude::*;

use super::SweepError;
use super::spec::GridPoint;
use super::store::Manifest;
use super::summary::{PointSummary, Stat};

const SIZE: (u32, u32) = (1200, 560);

/// A quantity swept along the x axis.
struct XAxis {
    name: &'static str,
    label: &'static str,
    value: fn(&GridPoint) -> f64,
}

const X_AXES: [XAxis; 3] = [
    XAxis {
        name: "backlash",
        label: "backlash b of each screw (µm)",
        value: |p| p.backlash[0] * 1e6,
    },
    XAxis {
        name: "clearance",
        label: "bearing clearance (µm)",
        value: |p| p.clearance * 1e6,
    },
    XAxis {
        name: "friction",
        label: "guide friction (N)",
        value: |p| p.friction.unwrap_or(0.0),
    },
];

/// A plotted quantity.
struct Quantity {
    name: &'static str,
    label: &'static str,
    stat: fn(&PointSummary) -> Option<Stat>,
}

const QUANTITIES: [Quantity; 2] = [
    Quantity {
        name: "rod_error",
        label: "largest |rod length error| (µm)",
        stat: |s| s.rod_error_um,
    },
    Quantity {
        name: "verification",
        label: "verification: largest tip error (µm)",
        stat: |s| s.verification_max_um,
    },
];

struct Curve {
    label: String,
    method: String,
    plan: usize,
    /// (x, mean, std)
    points: Vec<(f64, f64, f64)>,
}

struct Panel {
    title: String,
    curves: Vec<Curve>,
}

fn method_color(m: &str) -> RGBColor {
    match m {
        "none" => RGBColor(200, 30, 30),
        "direction" => RGBColor(230, 140, 0),
        "load" => RGBColor(30, 80, 200),
        "truth" => RGBColor(20, 150, 60),
        _ => RGBColor(90, 90, 90),
    }
}

fn method_label(m: &str) -> &str {
    match m {
        "none" => "paper (no backlash)",
        "direction" => "aware, direction flanks",
        "load" => "aware, load flanks",
        "truth" => "aware, true flanks",
        other => other,
    }
}

/// The values of a point other than `x` that vary over the grid, as a label.
fn others(p: &GridPoint, x: &XAxis, points: &[GridPoint]) -> String {
    let mut parts = Vec::new();
    let varies = |f: &dyn Fn(&GridPoint) -> String| points.iter().any(|q| f(q) != f(&points[0]));
    if varies(&|q| q.mode.name().into()) {
        parts.push(q_mode(p));
    }
    for ax in &X_AXES {
        if ax.name != x.name && varies(&|q| format!("{}", (ax.value)(q))) {
            parts.push(format!("{} {}", ax.name, (ax.value)(p)));
        }
    }
    parts.join(", ")
}

fn q_mode(p: &GridPoint) -> String {
    p.mode.name().to_string()
}

fn panels(manifest: &Manifest, summaries: &[PointSummary], x: &XAxis, q: &Quantity) -> Vec<Panel> {
    let plans: Vec<&str> = {
        let mut v: Vec<&str> = Vec::new();
        for p in &manifest.points {
            if !v.contains(&p.plan.name()) {
                v.push(p.plan.name());
            }
        }
        v
    };
    manifest
        .cases
        .iter()
        .map(|case| {
            let mut groups: BTreeMap<(usize, usize, String), Curve> = BTreeMap::new();
            for s in summaries.iter().filter(|s| &s.case == case) {
                let Some(st) = (q.stat)(s) else { continue };
                let plan = plans.iter().position(|p| *p == s.point.plan.name()).unwrap_or(0);
                let method = manifest.methods.iter().position(|m| *m == s.method).unwrap_or(0);
                let rest = others(&s.point, x, &manifest.points);
                let label = format!(
                    "{} · {}{}",
                    s.point.plan.name(),
                    method_label(&s.method),
                    if rest.is_empty() {
                        String::new()
                    } else {
                        format!(" · {rest}")
                    }
                );
                groups
                    .entry((method, plan, rest))
                    .or_insert_with(|| Curve {
                        label,
                        method: s.method.clone(),
                        plan,
                        points: Vec::new(),
                    })
                    .points
                    .push(((x.value)(&s.point), st.mean, st.std));
            }
            let mut curves: Vec<Curve> = groups.into_values().collect();
            for c in &mut curves {
                c.points.sort_by(|a, b| a.0.total_cmp(&b.0));
            }
            Panel {
                title: format!("case \"{case}\""),
                curves,
            }
        })
        .collect()
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    panels: &[Panel],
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
    let areas = root.split_evenly((1, panels.len().max(1)));
    let all: Vec<(f64, f64, f64)> = panels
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
    let positive = all.iter().map(|p| p.1).filter(|v| *v > 0.0);
    let floor = positive.clone().fold(f64::INFINITY, f64::min).min(1.0) / 2.0;
    let floor = if floor.is_finite() { floor } else { 1e-3 };
    let top = all.iter().map(|p| p.1 + p.2).fold(floor * 10.0, f64::max) * 2.0;
    for (area, panel) in areas.iter().zip(panels) {
        let mut chart = ChartBuilder::on(area)
            .caption(&panel.title, ("sans-serif", 18))
            .margin(12)
            .x_label_area_size(48)
            .y_label_area_size(70)
            .build_cartesian_2d((x0 - pad)..(x1 + pad), (floor..top).log_scale())
            .map_err(e)?;
        chart
            .configure_mesh()
            .x_desc(x.label)
            .y_desc(q.label)
            .label_style(("sans-serif", 14))
            .axis_desc_style(("sans-serif", 15))
            .y_label_formatter(&|v| format!("{v}"))
            .draw()
            .map_err(e)?;
        for c in &panel.curves {
            let color = method_color(&c.method);
            let style = color.stroke_width(2);
            let pts: Vec<(f64, f64)> = c.points.iter().map(|p| (p.0, p.1.max(floor))).collect();
            let series = match c.plan % 3 {
                0 => chart
                    .draw_series(LineSeries::new(pts.clone(), style))
                    .map_err(e)?,
                1 => chart
                    .draw_series(DashedLineSeries::new(pts.clone(), 10, 5, style))
                    .map_err(e)?,
                _ => chart
                    .draw_series(DashedLineSeries::new(pts.clone(), 3, 4, style))
                    .map_err(e)?,
            };
            let plan = c.plan;
            series.label(&c.label).legend(move |(lx, ly)| {
                let s = color.stroke_width(2);
                match plan % 3 {
                    0 => PathElement::new(vec![(lx, ly), (lx + 24, ly)], s),
                    1 => PathElement::new(vec![(lx, ly), (lx + 10, ly)], s),
                    _ => PathElement::new(vec![(lx, ly), (lx + 4, ly)], s),
                }
            });
            chart
                .draw_series(pts.iter().map(|&p| Circle::new(p, 4, color.filled())))
                .map_err(e)?;
            // Error bars: ± one standard deviation over the repeats.
            chart
                .draw_series(c.points.iter().map(|&(px, m, s)| {
                    PathElement::new(
                        vec![(px, (m - s).max(floor)), (px, (m + s).max(floor))],
                        color.stroke_width(1),
                    )
                }))
                .map_err(e)?;
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .label_font(("sans-serif", 12))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(e)?;
    }
    root.present().map_err(e)
}

static FONT: Once = Once::new();

fn register_font() {
    FONT.call_once(|| {
        // The embedded font is valid TrueType; a failure would only leave PNG text blank.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, dejavu::sans::regular());
    });
}

fn svg(panels: &[Panel], title: &str, x: &XAxis, q: &Quantity, provenance: &str) -> Result<String, String> {
    let mut s = String::new();
    {
        let root = SVGBackend::with_string(&mut s, SIZE).into_drawing_area();
        draw(&root, panels, title, x, q)?;
    }
    // Provenance as a comment right after the root element's start tag.
    let at = s.find('>').map_or(0, |i| i + 1);
    s.insert_str(at, &format!("\n<!-- {} -->", provenance.replace("--", "- -")));
    Ok(s)
}

fn png(panels: &[Panel], title: &str, x: &XAxis, q: &Quantity, provenance: &str) -> Result<Vec<u8>, String> {
    let (w, h) = SIZE;
    let mut buf = vec![0u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, SIZE).into_drawing_area();
        draw(&root, panels, title, x, q)?;
    }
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
            let panels = panels(manifest, summaries, x, q);
            let title = format!(
                "{}: {} against {} ({} repeats, ± 1 std)",
                manifest.scenario,
                q.name.replace('_', " "),
                x.name,
                manifest.repeats
            );
            let stem = dir.join(format!("{}_vs_{}", q.name, x.name));
            let fail = |e: String| SweepError::io(&stem, format!("cannot draw: {e}"));
            let s = svg(&panels, &title, x, q, &provenance).map_err(fail)?;
            let path = stem.with_extension("svg");
            std::fs::write(&path, s).map_err(|e| SweepError::io(&path, e))?;
            out.push(path);
            let p = png(&panels, &title, x, q, &provenance).map_err(fail)?;
            let path = stem.with_extension("png");
            std::fs::write(&path, p).map_err(|e| SweepError::io(&path, e))?;
            out.push(path);
        }
    }
    Ok(out)
}
