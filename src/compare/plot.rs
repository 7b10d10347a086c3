//! The speed-against-error plot: setup + trace time against the largest
//! primary hit error, log–log, one curve per method, points labelled with
//! their tolerance. SVG through plotters' SVG backend (text as SVG text
//! elements: no font files).

use super::report::{Entry, Report};
use plotters::prelude::*;

/// Errors below this (e.g. exactly 0) are drawn at it: a log axis has no 0.
pub const ERROR_FLOOR: f64 = 1e-16;

/// Why the plot could not be drawn.
#[derive(Debug, thiserror::Error)]
#[error("drawing the plot: {0}")]
pub struct PlotError(String);

fn points(v: &[Entry], err: fn(&Entry) -> f64) -> Vec<(f64, f64, String)> {
    v.iter()
        .map(|e| {
            let tol = e.tolerance.or(e.tess_tolerance).unwrap_or(f64::NAN);
            let label = match e.triangles {
                Some(t) if t >= 1_000_000 => format!("{tol:.0e} ({:.1}M tri)", t as f64 / 1e6),
                Some(t) => format!("{tol:.0e} ({:.0}K tri)", (t as f64 / 1e3).ceil()),
                None => format!("{tol:.0e}"),
            };
            (err(e).max(ERROR_FLOOR), e.total_seconds.max(1e-6), label)
        })
        .collect()
}

fn decade_range(vals: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in vals {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (1e-3, 1.0);
    }
    (
        10f64.powf(lo.log10().floor()),
        10f64
            .powf((hi.log10() + 1e-9).ceil())
            .max(10f64.powf(lo.log10().floor() + 1.0)),
    )
}

/// The SVG of a report's speed-against-error plot.
///
/// # Errors
/// [`PlotError`] if plotters fails to draw.
pub fn svg(report: &Report) -> Result<String, PlotError> {
    let err = |e: &dyn std::fmt::Display| PlotError(e.to_string());
    let exact = points(&report.exact, |e| e.hit_error_max);
    let embree = points(&report.embree, |e| e.hit_error_max);
    let exact99 = points(&report.exact, |e| e.hit_error_p99);
    let embree99 = points(&report.embree, |e| e.hit_error_p99);
    let all = || exact.iter().chain(&embree).chain(&exact99).chain(&embree99);
    let (x0, x1) = decade_range(all().map(|p| p.0));
    // Room on the right (two decades, about a label's width): the labels
    // of the coarsest meshes sit there and would run off the plot.
    let x1 = x1 * 100.0;
    let (y0, y1) = decade_range(all().map(|p| p.1));
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, (900, 600)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(&e))?;
        let caption = format!(
            "{}: time against hit error, {}x{} primary rays, {} threads",
            report.scene, report.width, report.height, report.threads
        );
        let mut chart = ChartBuilder::on(&root)
            .caption(caption, ("sans-serif", 20))
            .margin(20)
            .x_label_area_size(50)
            .y_label_area_size(70)
            .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
            .map_err(|e| err(&e))?;
        chart
            .configure_mesh()
            .x_desc(
                "primary hit error, max (solid) and p99 (light), relative to the scene diagonal",
            )
            .y_desc("setup + trace (s)")
            .x_label_formatter(&|x| format!("{x:.0e}"))
            .y_label_formatter(&|y| format!("{y:.0e}"))
            .draw()
            .map_err(|e| err(&e))?;
        let series: [Series; 4] = [
            (
                "exact hybrid, max error (Newton tolerance)",
                &exact,
                RGBColor(0, 90, 200),
            ),
            (
                "Embree, max error (tessellation tolerance)",
                &embree,
                RGBColor(210, 60, 20),
            ),
            ("exact hybrid, p99 error", &exact99, RGBColor(120, 170, 240)),
            ("Embree, p99 error", &embree99, RGBColor(240, 160, 120)),
        ];
        for (name, pts, colour) in series {
            if pts.is_empty() {
                continue;
            }
            let xy: Vec<(f64, f64)> = pts.iter().map(|p| (p.0, p.1)).collect();
            chart
                .draw_series(LineSeries::new(xy.clone(), colour.stroke_width(2)))
                .map_err(|e| err(&e))?
                .label(name)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
                });
            chart
                .draw_series(xy.iter().map(|&p| Circle::new(p, 4, colour.filled())))
                .map_err(|e| err(&e))?;
            chart
                .draw_series(pts.iter().map(|p| {
                    EmptyElement::at((p.0, p.1))
                        + Text::new(
                            p.2.clone(),
                            (6, -14),
                            ("sans-serif", 12).into_font().color(&colour),
                        )
                }))
                .map_err(|e| err(&e))?;
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(|e| err(&e))?;
        root.present().map_err(|e| err(&e))?;
    }
    Ok(out)
}

/// A plotted series: its legend, its points `(error, seconds, label)` and
/// its colour.
type Series<'a> = (&'a str, &'a [(f64, f64, String)], RGBColor);
