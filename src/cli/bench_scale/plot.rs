//! The scale plot: time to first image and peak memory against the patches
//! placed, one line per backend over the distinct fields, the instanced
//! field as a hollow marker.

use super::{Backend, Run, SceneSpec};
use anyhow::{anyhow, Result};
use plotters::prelude::*;

/// Log-axis range covering `vals` by whole decades.
fn decades(vals: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = vals
        .filter(|v| v.is_finite() && *v > 0.0)
        .fold((f64::INFINITY, 0.0f64), |(l, h), v| (l.min(v), h.max(v)));
    if !(lo <= hi) {
        return (1.0, 10.0);
    }
    let lo = 10f64.powf(lo.log10().floor());
    let hi = 10f64.powf((hi.log10() + 1e-9).ceil()).max(10.0 * lo);
    (lo, hi)
}

fn colour(b: Backend, k: usize) -> RGBColor {
    match b {
        Backend::Exact => RGBColor(0, 90, 200),
        Backend::Embree(_) => [
            RGBColor(210, 60, 20),
            RGBColor(150, 40, 120),
            RGBColor(90, 140, 30),
        ][k % 3],
    }
}

/// The SVG of the scale plot.
///
/// # Errors
/// If plotters fails to draw.
pub(super) fn svg(scenes: &[SceneSpec], runs: &[Run], resolution: u32) -> Result<String> {
    let err = |e: &dyn std::fmt::Display| anyhow!("drawing the scale plot: {e}");
    let done: Vec<&Run> = runs.iter().filter(|r| r.skipped.is_none()).collect();
    let mut backends: Vec<Backend> = Vec::new();
    for r in &done {
        if !backends.contains(&r.backend) {
            backends.push(r.backend);
        }
    }
    let x = |r: &Run| r.patches_placed as f64;
    let (x0, x1) = decades(done.iter().map(|r| x(r)));
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, (1200, 520)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(&e))?;
        let panels = root.split_evenly((1, 2));
        type Measure = fn(&Run) -> f64;
        let measures: [(&str, &str, Measure); 2] = [
            (
                "time to first image (load + setup + render)",
                "seconds",
                |r| r.wall_seconds,
            ),
            ("peak resident memory", "MiB", |r| {
                r.peak_rss_bytes.map_or(f64::NAN, |b| b as f64 / 1048576.0)
            }),
        ];
        for (panel, (title, unit, value)) in panels.iter().zip(measures) {
            let (y0, y1) = decades(done.iter().map(|r| value(r)));
            let mut chart = ChartBuilder::on(panel)
                .caption(format!("{title}, {resolution}² 1 spp"), ("sans-serif", 18))
                .margin(15)
                .x_label_area_size(45)
                .y_label_area_size(60)
                .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
                .map_err(|e| err(&e))?;
            chart
                .configure_mesh()
                .x_desc("Bézier patches placed")
                .y_desc(unit)
                .x_label_formatter(&|v| format!("{v:.0e}"))
                .y_label_formatter(&|v| format!("{v:.0e}"))
                .draw()
                .map_err(|e| err(&e))?;
            for (k, &b) in backends.iter().enumerate() {
                let c = colour(b, k);
                let pts = |instanced: bool| -> Vec<(f64, f64)> {
                    done.iter()
                        .filter(|r| r.backend == b && scenes[r.scene].instanced == instanced)
                        .map(|r| (x(r), value(r)))
                        .filter(|p| p.1.is_finite() && p.1 > 0.0)
                        .collect()
                };
                let distinct = pts(false);
                chart
                    .draw_series(LineSeries::new(distinct.clone(), c.stroke_width(2)))
                    .map_err(|e| err(&e))?
                    .label(b.label())
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2))
                    });
                chart
                    .draw_series(distinct.iter().map(|&p| Circle::new(p, 4, c.filled())))
                    .map_err(|e| err(&e))?;
                chart
                    .draw_series(
                        pts(true)
                            .iter()
                            .map(|&p| Circle::new(p, 7, c.stroke_width(2))),
                    )
                    .map_err(|e| err(&e))?;
            }
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperLeft)
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .draw()
                .map_err(|e| err(&e))?;
        }
        root.present().map_err(|e| err(&e))?;
    }
    Ok(out)
}
