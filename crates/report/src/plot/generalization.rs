//! The generalization figures: per layout grouped bars per arm with CI whiskers and the scripted
//! baseline as a marker (Table 3/4 as a figure), and a per-arm summary (a point per seed, the
//! mean and its CI).

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::style::{Entry, arm_style, caption, dashed, legend};
use super::{both, bounds, err, tick};
use crate::ReportError;

/// One arm's bars in one panel.
#[derive(Clone, Debug, PartialEq)]
pub struct Bars {
    /// The arm.
    pub name: String,
    /// Per layout: the bar's height (NaN = none).
    pub per_layout: Vec<f64>,
    /// Per layout: the whisker (low, high), if any.
    pub ci: Vec<Option<(f64, f64)>>,
}

/// One arm's row in a summary panel.
#[derive(Clone, Debug, PartialEq)]
pub struct Dots {
    /// The arm.
    pub name: String,
    /// One value per seed.
    pub per_seed: Vec<f64>,
    /// The mean.
    pub mean: f64,
    /// Its CI (low, high), if any.
    pub ci: Option<(f64, f64)>,
}

const LEGEND_WIDTH: u32 = 280;

/// Writes `<stem>.svg` and `<stem>.png`: one panel per (panel title, bars) stacked vertically,
/// x = "Index" 1..=L (`layouts` = (L, axis label)), one bar per arm, the baseline (name, per layout) as a black tick
/// per layout; the legend on the right and `note` under the panels. Returns the paths.
///
/// # Errors
/// Drawing or I/O failures.
pub fn generalization_bars(
    stem: &Path,
    title: &str,
    panels: &[(String, Vec<Bars>)],
    baseline: Option<(&str, &[f64])>,
    layouts: (usize, &str),
    note: &str,
) -> Result<Vec<PathBuf>, ReportError> {
    let size = (1100, 90 + 330 * panels.len() as u32 + 50);
    both(
        stem,
        size,
        |a| draw_bars(a, title, panels, baseline, layouts, note),
        |a| draw_bars(a, title, panels, baseline, layouts, note),
    )
}

fn draw_bars<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    title: &str,
    panels: &[(String, Vec<Bars>)],
    baseline: Option<(&str, &[f64])>,
    (layouts, x_desc): (usize, &str),
    note: &str,
) -> Result<(), String> {
    root.fill(&WHITE).map_err(err)?;
    let root = root.titled(title, ("sans-serif", 22)).map_err(err)?;
    let (w, h) = root.dim_in_pixel();
    let (upper, bottom) = root.split_vertically(h.saturating_sub(50));
    let (left, side) = upper.split_horizontally(w.saturating_sub(LEGEND_WIDTH));
    // One value range for every panel, so final and best compare by eye; bars start at 0.
    let values = panels.iter().flat_map(|(_, bars)| {
        bars.iter().flat_map(|b| {
            b.per_layout.iter().copied().chain(b.ci.iter().flatten().flat_map(|&(l, h)| [l, h]))
        })
    });
    let base = baseline.map(|(_, v)| v.to_vec()).unwrap_or_default();
    let (y0, y1) = bounds(values.chain(base.iter().copied()).chain([0.0]), 0.05);
    let areas = left.split_evenly((panels.len().max(1), 1));
    for ((name, bars), area) in panels.iter().zip(&areas) {
        let mut chart = ChartBuilder::on(area)
            .caption(name, ("sans-serif", 16))
            .margin(10)
            .margin_right(20)
            .x_label_area_size(40)
            .y_label_area_size(76)
            .build_cartesian_2d(0.5..layouts as f64 + 0.5, y0..y1)
            .map_err(err)?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(layouts.min(20))
            .x_label_formatter(&|x| {
                if (x - x.round()).abs() < 1e-9 { format!("{x:.0}") } else { String::new() }
            })
            .x_desc(x_desc)
            .y_desc("mean return over seeds")
            .y_label_formatter(&|y| tick(*y, y1 - y0))
            .label_style(("sans-serif", 14))
            .light_line_style(BLACK.mix(0.04))
            .bold_line_style(BLACK.mix(0.12))
            .draw()
            .map_err(err)?;
        let n = bars.len().max(1) as f64;
        let slot = 0.8 / n;
        for (i, b) in bars.iter().enumerate() {
            let c = arm_style(i).colour;
            for (k, &v) in b.per_layout.iter().enumerate() {
                let left_x = (k + 1) as f64 - 0.4 + slot * i as f64;
                let (xa, xb) = (left_x + 0.08 * slot, left_x + 0.92 * slot);
                if v.is_finite() {
                    chart
                        .draw_series(std::iter::once(Rectangle::new([(xa, 0.0), (xb, v)], c.filled())))
                        .map_err(err)?;
                }
                if let Some(Some((lo, hi))) = b.ci.get(k) {
                    let mid = 0.5 * (xa + xb);
                    let cap = 0.3 * (xb - xa);
                    let s = BLACK.stroke_width(1);
                    for seg in [
                        vec![(mid, *lo), (mid, *hi)],
                        vec![(mid - cap, *lo), (mid + cap, *lo)],
                        vec![(mid - cap, *hi), (mid + cap, *hi)],
                    ] {
                        chart.draw_series(std::iter::once(PathElement::new(seg, s))).map_err(err)?;
                    }
                }
            }
        }
        if let Some((_, v)) = baseline {
            for (k, &b) in v.iter().enumerate() {
                if b.is_finite() {
                    let x = (k + 1) as f64;
                    chart
                        .draw_series(std::iter::once(PathElement::new(
                            vec![(x - 0.44, b), (x + 0.44, b)],
                            BLACK.stroke_width(3),
                        )))
                        .map_err(err)?;
                }
            }
        }
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(0.5, 0.0), (layouts as f64 + 0.5, 0.0)],
                BLACK.mix(0.5),
            )))
            .map_err(err)?;
    }
    let mut entries: Vec<Entry> = panels
        .first()
        .map(|(_, bars)| {
            bars.iter().enumerate().map(|(i, b)| Entry::Bar(b.name.clone(), arm_style(i).colour)).collect()
        })
        .unwrap_or_default();
    if let Some((name, _)) = baseline {
        entries.push(Entry::Tick(format!("{name} (scripted baseline)")));
    }
    legend(&side, "arm", &entries)?;
    caption(&bottom, note, 150)?;
    root.present().map_err(err)?;
    Ok(())
}

/// Writes `<stem>.svg` and `<stem>.png`: one panel per (panel title, rows) stacked vertically;
/// per arm a row with one point per seed, the mean as a black tick and its CI as a black bar; the
/// baseline's mean as a dashed vertical line; `note` under the panels. Returns the paths.
///
/// # Errors
/// Drawing or I/O failures.
pub fn generalization_summary(
    stem: &Path,
    title: &str,
    panels: &[(String, Vec<Dots>)],
    baseline: Option<(&str, f64)>,
    note: &str,
) -> Result<Vec<PathBuf>, ReportError> {
    let rows = panels.iter().map(|(_, d)| d.len()).max().unwrap_or(1) as u32;
    let size = (1100, 80 + (90 + 34 * rows) * panels.len() as u32 + 50);
    both(
        stem,
        size,
        |a| draw_dots(a, title, panels, baseline, note),
        |a| draw_dots(a, title, panels, baseline, note),
    )
}

fn draw_dots<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    title: &str,
    panels: &[(String, Vec<Dots>)],
    baseline: Option<(&str, f64)>,
    note: &str,
) -> Result<(), String> {
    root.fill(&WHITE).map_err(err)?;
    let root = root.titled(title, ("sans-serif", 22)).map_err(err)?;
    let h = root.dim_in_pixel().1;
    let (upper, bottom) = root.split_vertically(h.saturating_sub(50));
    let values = panels.iter().flat_map(|(_, rows)| {
        rows.iter().flat_map(|d| d.per_seed.iter().copied().chain(d.ci.into_iter().flat_map(|(l, h)| [l, h])))
    });
    let (x0, x1) = bounds(values.chain(baseline.map(|b| b.1)), 0.05);
    let areas = upper.split_evenly((panels.len().max(1), 1));
    for ((name, rows), area) in panels.iter().zip(&areas) {
        let n = rows.len().max(1);
        let names: Vec<String> = rows.iter().map(|d| d.name.clone()).collect();
        let label = move |y: &f64| -> String {
            let r = y.round();
            if (y - r).abs() > 1e-9 || r < 0.0 || r as usize >= n {
                return String::new();
            }
            names.get(n - 1 - r as usize).cloned().unwrap_or_default()
        };
        let mut chart = ChartBuilder::on(area)
            .caption(name, ("sans-serif", 16))
            .margin(10)
            .margin_right(30)
            .x_label_area_size(40)
            .y_label_area_size(240)
            .build_cartesian_2d(x0..x1, -0.6..n as f64 - 0.4)
            .map_err(err)?;
        chart
            .configure_mesh()
            .disable_y_mesh()
            .y_labels(n)
            .y_label_formatter(&label)
            .x_desc("per-seed mean return (every layout and episode)")
            .x_label_formatter(&|x| tick(*x, x1 - x0))
            .label_style(("sans-serif", 14))
            .light_line_style(BLACK.mix(0.04))
            .bold_line_style(BLACK.mix(0.12))
            .draw()
            .map_err(err)?;
        if let Some((base_name, b)) = baseline {
            let py = chart.plotting_area().get_pixel_range().1;
            let sy = f64::from(py.end - py.start) / (n as f64 + 0.2);
            for piece in dashed(&[(b, -0.6), (b, n as f64 - 0.4)], &[6.0, 4.0], 1.0, sy) {
                chart
                    .draw_series(std::iter::once(PathElement::new(piece, BLACK.mix(0.7).stroke_width(2))))
                    .map_err(err)?;
            }
            let style =
                ("sans-serif", 13).into_font().color(&BLACK.mix(0.8)).pos(Pos::new(HPos::Right, VPos::Top));
            chart
                .draw_series(std::iter::once(
                    EmptyElement::at((b, n as f64 - 0.4))
                        + Text::new(format!("{base_name} {} ", tick(b, x1 - x0)), (-4, 2), style),
                ))
                .map_err(err)?;
        }
        for (i, d) in rows.iter().enumerate() {
            let y = (n - 1 - i) as f64;
            let c = arm_style(i).colour;
            let k = d.per_seed.len().max(2) - 1;
            for (j, &v) in d.per_seed.iter().enumerate() {
                // Spread the seeds vertically within the row (by seed index), so equal values stay visible.
                let dy = 0.36 * (j as f64 / k as f64 - 0.5);
                chart
                    .draw_series(std::iter::once(Circle::new((v, y + dy), 4, c.mix(0.75).filled())))
                    .map_err(err)?;
            }
            if let Some((lo, hi)) = d.ci {
                for seg in [
                    vec![(lo, y), (hi, y)],
                    vec![(lo, y - 0.12), (lo, y + 0.12)],
                    vec![(hi, y - 0.12), (hi, y + 0.12)],
                ] {
                    chart
                        .draw_series(std::iter::once(PathElement::new(seg, BLACK.stroke_width(2))))
                        .map_err(err)?;
                }
            }
            if d.mean.is_finite() {
                chart
                    .draw_series(std::iter::once(PathElement::new(
                        vec![(d.mean, y - 0.3), (d.mean, y + 0.3)],
                        BLACK.stroke_width(3),
                    )))
                    .map_err(err)?;
            }
        }
    }
    caption(&bottom, note, 150)?;
    root.present().map_err(err)?;
    Ok(())
}
