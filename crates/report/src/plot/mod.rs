//! The figures: training curves (Figs. 4–6, or 7–9 for TORCS) and the generalization test
//! (Table 3/4 as grouped bars, and a per-arm summary), each as SVG and PNG. Text uses DejaVu
//! Sans from the `assets` crate (no system fonts needed). Legends sit outside the plot area;
//! arms differ by colour (tab10) and by line style or marker, so up to 10 arms stay apart.

mod curves;
mod generalization;
mod style;

use std::path::{Path, PathBuf};
use std::sync::Once;

use plotters::prelude::*;
use plotters::style::FontStyle;

pub use curves::{Series, curves, curves_over};
pub use generalization::{Bars, Dots, generalization_bars, generalization_summary};

use crate::ReportError;

static REGISTER: Once = Once::new();

fn register_font() {
    REGISTER.call_once(|| {
        // The bundled file is a valid TrueType font (tested); a failure would only lose the text.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, assets::DEJAVU_SANS);
    });
}

/// A drawing error as text.
fn err<E: std::error::Error + Send + Sync>(e: DrawingAreaErrorKind<E>) -> String {
    e.to_string()
}

/// Draws `draw` into `<stem>.svg` and `<stem>.png` of `size` pixels; returns both paths.
fn both(
    stem: &Path,
    size: (u32, u32),
    draw_svg: impl FnOnce(DrawingArea<SVGBackend<'_>, plotters::coord::Shift>) -> Result<(), String>,
    draw_png: impl FnOnce(DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>) -> Result<(), String>,
) -> Result<Vec<PathBuf>, ReportError> {
    register_font();
    let svg = stem.with_extension("svg");
    let png = stem.with_extension("png");
    draw_svg(SVGBackend::new(&svg, size).into_drawing_area())
        .map_err(|message| ReportError::Plot { path: svg.clone(), message })?;
    draw_png(BitMapBackend::new(&png, size).into_drawing_area())
        .map_err(|message| ReportError::Plot { path: png.clone(), message })?;
    Ok(vec![svg, png])
}

/// The finite range of `v` padded by `pad` of its width (a unit range around a constant; 0..1
/// when nothing is finite).
fn bounds(v: impl IntoIterator<Item = f64>, pad: f64) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for x in v.into_iter().filter(|x| x.is_finite()) {
        lo = lo.min(x);
        hi = hi.max(x);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo < 1e-12 {
        return (lo - 1.0, hi + 1.0);
    }
    let p = (hi - lo) * pad;
    (lo - p, hi + p)
}

/// An axis tick label for `v` on an axis spanning `span`: the decimals a tick step of about a
/// tenth of the span needs (none from a span of 10 up).
fn tick(v: f64, span: f64) -> String {
    let decimals = if span > 0.0 && span.is_finite() {
        (-(span / 10.0).log10().floor()).clamp(0.0, 8.0) as usize
    } else {
        2
    };
    let s = format!("{v:.decimals$}");
    if s.starts_with('-') && s.trim_start_matches(['-', '0', '.']).is_empty() {
        s[1..].to_string()
    } else {
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_have_the_decimals_their_span_needs() {
        assert_eq!(tick(1000.0, 1100.0), "1000");
        assert_eq!(tick(250.0, 500.0), "250");
        assert_eq!(tick(-70.0, 75.0), "-70");
        assert_eq!(tick(2.5, 4.0), "2.5");
        assert_eq!(tick(0.05, 0.4), "0.05");
        assert_eq!(tick(-0.0, 10.0), "0");
    }

    #[test]
    fn bounds_pad_and_degenerate_cases() {
        assert_eq!(bounds([1.0, 3.0, f64::NAN], 0.5), (0.0, 4.0));
        assert_eq!(bounds([2.0], 0.1), (1.0, 3.0));
        assert_eq!(bounds([f64::NAN], 0.1), (0.0, 1.0));
    }
}
