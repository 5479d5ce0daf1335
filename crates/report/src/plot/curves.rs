//! Training curves: a metric against training steps, one line per arm (the mean over seeds)
//! with a band (the report uses the percentile bootstrap CI of the mean).

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use super::style::{Entry, arm_style, caption, dashed, legend, marker};
use super::{both, bounds, err, tick};
use crate::ReportError;

/// One line of a figure.
#[derive(Clone, Debug, PartialEq)]
pub struct Series {
    /// Legend label (the arm).
    pub name: String,
    /// Steps.
    pub steps: Vec<f64>,
    /// Mean over seeds (NaN = no value at that step).
    pub mean: Vec<f64>,
    /// Band low.
    pub low: Vec<f64>,
    /// Band high.
    pub high: Vec<f64>,
}

const SIZE: (u32, u32) = (1100, 620);
const LEGEND_WIDTH: u32 = 280;

/// Writes `<stem>.svg` and `<stem>.png`: the curves of `series` with their bands, the legend on
/// the right, `note` (what the line and band are) under the plot. Returns the paths.
///
/// # Errors
/// Drawing or I/O failures.
pub fn curves(
    stem: &Path,
    title: &str,
    y_label: &str,
    note: &str,
    series: &[Series],
) -> Result<Vec<PathBuf>, ReportError> {
    curves_over(stem, title, ("training step", None), y_label, note, series)
}

/// [`curves`] against another x axis: `x` is its label and, for an axis of whole numbers
/// `1..=n` (sweep points), `Some(n)` (the series' `steps` are the x values).
///
/// # Errors
/// Drawing or I/O failures.
pub fn curves_over(
    stem: &Path,
    title: &str,
    x: (&str, Option<usize>),
    y_label: &str,
    note: &str,
    series: &[Series],
) -> Result<Vec<PathBuf>, ReportError> {
    let labels = (x, y_label);
    both(stem, SIZE, |a| draw(a, title, labels, note, series), |a| draw(a, title, labels, note, series))
}

fn points(s: &Series, v: &[f64]) -> Vec<(f64, f64)> {
    s.steps.iter().zip(v).filter(|(_, y)| y.is_finite()).map(|(&x, &y)| (x, y)).collect()
}

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    title: &str,
    ((x_label, whole), y_label): ((&str, Option<usize>), &str),
    note: &str,
    series: &[Series],
) -> Result<(), String> {
    root.fill(&WHITE).map_err(err)?;
    let root = root.titled(title, ("sans-serif", 22)).map_err(err)?;
    let (w, h) = root.dim_in_pixel();
    let (upper, bottom) = root.split_vertically(h.saturating_sub(44));
    let (plot, side) = upper.split_horizontally(w.saturating_sub(LEGEND_WIDTH));
    let xs = series.iter().flat_map(|s| s.steps.iter().copied());
    let ys = series.iter().flat_map(|s| s.low.iter().chain(&s.high).chain(&s.mean).copied());
    let (x0, x1) = match whole {
        Some(n) => (0.5, n as f64 + 0.5),
        None => bounds(xs, 0.0),
    };
    let (y0, y1) = bounds(ys, 0.05);
    let mut chart = ChartBuilder::on(&plot)
        .margin(12)
        .margin_right(24)
        .x_label_area_size(44)
        .y_label_area_size(76)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(err)?;
    let mut mesh = chart.configure_mesh();
    if let Some(n) = whole {
        mesh.x_labels(n + 1);
    }
    mesh.x_desc(x_label)
        .y_desc(y_label)
        .label_style(("sans-serif", 14))
        .light_line_style(BLACK.mix(0.04))
        .bold_line_style(BLACK.mix(0.12))
        .x_label_formatter(&|x| format!("{x:.0}"))
        .y_label_formatter(&|y| tick(*y, y1 - y0))
        .draw()
        .map_err(err)?;
    let (px, py) = chart.plotting_area().get_pixel_range();
    let sx = f64::from(px.end - px.start) / (x1 - x0);
    let sy = f64::from(py.end - py.start) / (y1 - y0);
    // Bands first (all arms), lighter with many arms; then every line on top of every band.
    let alpha = if series.len() > 4 { 0.06 } else { 0.16 };
    for (i, s) in series.iter().enumerate() {
        let (lo, hi) = (points(s, &s.low), points(s, &s.high));
        if lo.len() > 1 && hi.len() == lo.len() {
            let mut poly = hi.clone();
            poly.extend(lo.iter().rev());
            let c = arm_style(i).colour;
            chart.draw_series(std::iter::once(Polygon::new(poly, c.mix(alpha)))).map_err(err)?;
            for edge in [&lo, &hi] {
                chart
                    .draw_series(std::iter::once(PathElement::new(
                        edge.clone(),
                        c.mix(if series.len() > 4 { 0.2 } else { 0.35 }).stroke_width(1),
                    )))
                    .map_err(err)?;
            }
        }
    }
    for (i, s) in series.iter().enumerate() {
        let st = arm_style(i);
        let pts = points(s, &s.mean);
        for piece in dashed(&pts, st.dash, sx, sy) {
            chart
                .draw_series(std::iter::once(PathElement::new(piece, st.colour.stroke_width(2))))
                .map_err(err)?;
        }
        for p in &pts {
            marker(chart.plotting_area(), *p, st, 3)?;
        }
    }
    let entries: Vec<Entry> =
        series.iter().enumerate().map(|(i, s)| Entry::Line(s.name.clone(), arm_style(i))).collect();
    legend(&side, "arm", &entries)?;
    caption(&bottom, note, 150)?;
    root.present().map_err(err)?;
    Ok(())
}
