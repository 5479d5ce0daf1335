//! Figures 4–6: a metric against training steps, one line per arm (mean over seeds) with a band
//! (the report uses the 95% CI of the mean), as SVG and PNG. Text uses DejaVu Sans from the `assets` crate (no system fonts needed).

use std::path::Path;
use std::sync::Once;

use plotters::prelude::*;
use plotters::style::FontStyle;

use crate::ReportError;

static REGISTER: Once = Once::new();

fn register_font() {
    REGISTER.call_once(|| {
        // The bundled file is a valid TrueType font; a failure would only lose the text.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, assets::DEJAVU_SANS);
    });
}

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

/// The "tab10" palette: distinct for up to 10 arms.
const COLOURS: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// Writes `<stem>.svg` and `<stem>.png`.
///
/// # Errors
/// Drawing or I/O failures.
pub fn figure(stem: &Path, title: &str, y_label: &str, series: &[Series]) -> Result<(), ReportError> {
    register_font();
    let svg = stem.with_extension("svg");
    let png = stem.with_extension("png");
    {
        let root = SVGBackend::new(&svg, (900, 560)).into_drawing_area();
        draw(root, title, y_label, series)
            .map_err(|message| ReportError::Plot { path: svg.clone(), message })?;
    }
    {
        let root = BitMapBackend::new(&png, (900, 560)).into_drawing_area();
        draw(root, title, y_label, series)
            .map_err(|message| ReportError::Plot { path: png.clone(), message })?;
    }
    Ok(())
}

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    y_label: &str,
    series: &[Series],
) -> Result<(), String> {
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(e)?;
    let finite = |v: &Vec<f64>| v.iter().copied().filter(|x| x.is_finite()).collect::<Vec<_>>();
    let xs: Vec<f64> = series.iter().flat_map(|s| s.steps.clone()).collect();
    let ys: Vec<f64> =
        series.iter().flat_map(|s| finite(&s.low).into_iter().chain(finite(&s.high))).collect();
    let (x0, x1) = bounds(&xs, 0.0);
    let (y0, y1) = bounds(&ys, 0.05);
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 24))
        .margin(16)
        .margin_right(48)
        .x_label_area_size(44)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc("training step")
        .y_desc(y_label)
        .label_style(("sans-serif", 14))
        .x_label_formatter(&|x| format!("{x:.0}"))
        .draw()
        .map_err(e)?;
    for (i, s) in series.iter().enumerate() {
        let c = COLOURS[i % COLOURS.len()];
        let pts = |v: &[f64]| -> Vec<(f64, f64)> {
            s.steps.iter().zip(v).filter(|(_, y)| y.is_finite()).map(|(&x, &y)| (x, y)).collect()
        };
        let (lo, hi) = (pts(&s.low), pts(&s.high));
        if lo.len() > 1 {
            let mut poly = hi.clone();
            poly.extend(lo.iter().rev());
            let alpha = if series.len() > 4 { 0.07 } else { 0.18 };
            chart.draw_series(std::iter::once(Polygon::new(poly, c.mix(alpha)))).map_err(e)?;
        }
        chart
            .draw_series(LineSeries::new(pts(&s.mean), c.stroke_width(2)))
            .map_err(e)?
            .label(s.name.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
        if pts(&s.mean).len() == 1 {
            chart.draw_series(pts(&s.mean).into_iter().map(|p| Circle::new(p, 3, c.filled()))).map_err(e)?;
        }
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .draw()
        .map_err(e)?;
    root.present().map_err(e)?;
    Ok(())
}

fn bounds(v: &[f64], pad: f64) -> (f64, f64) {
    let lo = v.iter().copied().filter(|x| x.is_finite()).fold(f64::INFINITY, f64::min);
    let hi = v.iter().copied().filter(|x| x.is_finite()).fold(f64::NEG_INFINITY, f64::max);
    if !lo.is_finite() || !hi.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo < 1e-12 {
        return (lo - 1.0, hi + 1.0);
    }
    let p = (hi - lo) * pad;
    (lo - p, hi + p)
}
