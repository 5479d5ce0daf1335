//! Colours, line styles, markers and the legend shared by the figures.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// The "tab10" palette: distinct for up to 10 arms.
pub(super) const COLOURS: [RGBColor; 10] = [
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

/// Dash patterns (on, off, on, off … in pixels; empty = solid), cycled with a period of 5 so that
/// with 10 colours every arm has its own (colour, dash) pair and neighbours differ in both.
const DASHES: [&[f64]; 5] = [&[], &[9.0, 4.0], &[2.5, 3.0], &[10.0, 3.0, 2.5, 3.0], &[16.0, 5.0]];

/// Marker shapes, cycled like the dashes (offset by one, so a solid line gets a circle).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Marker {
    Circle,
    Square,
    Triangle,
    Diamond,
    Cross,
}

const MARKERS: [Marker; 5] =
    [Marker::Circle, Marker::Square, Marker::Triangle, Marker::Diamond, Marker::Cross];

/// How arm `i` is drawn.
#[derive(Clone, Copy, Debug)]
pub(super) struct ArmStyle {
    pub colour: RGBColor,
    pub dash: &'static [f64],
    pub marker: Marker,
}

pub(super) fn arm_style(i: usize) -> ArmStyle {
    ArmStyle {
        colour: COLOURS[i % COLOURS.len()],
        dash: DASHES[i % DASHES.len()],
        marker: MARKERS[i % MARKERS.len()],
    }
}

/// The "on" pieces of a polyline under a dash pattern; lengths are measured after scaling x by
/// `sx` and y by `sy` (pixels per unit), so dashes look the same on every axis range.
pub(super) fn dashed(points: &[(f64, f64)], pattern: &[f64], sx: f64, sy: f64) -> Vec<Vec<(f64, f64)>> {
    if pattern.is_empty() || points.len() < 2 {
        return vec![points.to_vec()];
    }
    let mut out = Vec::new();
    let (mut k, mut left, mut on) = (0usize, pattern[0], true);
    let mut cur = vec![points[0]];
    for w in points.windows(2) {
        let (a, b) = (w[0], w[1]);
        let len = (((b.0 - a.0) * sx).powi(2) + ((b.1 - a.1) * sy).powi(2)).sqrt();
        let mut done = 0.0;
        while len - done > left {
            done += left;
            let t = done / len;
            let p = (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1));
            if on {
                cur.push(p);
                out.push(std::mem::take(&mut cur));
            } else {
                cur = vec![p];
            }
            on = !on;
            k = (k + 1) % pattern.len();
            left = pattern[k];
        }
        left -= len - done;
        if on {
            cur.push(b);
        }
    }
    if on && cur.len() > 1 {
        out.push(cur);
    }
    out
}

/// Draws a marker of `style` at pixel or data position `p` (size ≈ 2·`r` pixels).
pub(super) fn marker<DB: DrawingBackend, CT: plotters::coord::CoordTranslate>(
    area: &DrawingArea<DB, CT>,
    p: CT::From,
    style: ArmStyle,
    r: i32,
) -> Result<(), String>
where
    CT::From: Clone,
{
    let c = style.colour;
    let e = super::err;
    match style.marker {
        Marker::Circle => area.draw(&Circle::new(p, r, c.filled())).map_err(e),
        Marker::Square => {
            area.draw(&(EmptyElement::at(p) + Rectangle::new([(-r, -r), (r, r)], c.filled()))).map_err(e)
        }
        Marker::Triangle => area.draw(&TriangleMarker::new(p, r + 1, c.filled())).map_err(e),
        Marker::Diamond => area
            .draw(
                &(EmptyElement::at(p)
                    + Polygon::new(vec![(0, -r - 1), (r + 1, 0), (0, r + 1), (-r - 1, 0)], c.filled())),
            )
            .map_err(e),
        Marker::Cross => area.draw(&Cross::new(p, r + 1, c.stroke_width(2))).map_err(e),
    }
}

/// One entry of a legend.
pub(super) enum Entry {
    /// A line of an arm's style (with its marker).
    Line(String, ArmStyle),
    /// A filled box (a bar) of an arm's colour.
    Bar(String, RGBColor),
    /// A black horizontal tick (e.g. the scripted baseline).
    Tick(String),
}

/// Draws a legend into `area` (to the right of, or below, the plot): a title and one row per entry.
pub(super) fn legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    entries: &[Entry],
) -> Result<(), String> {
    let e = super::err;
    let font = ("sans-serif", 14).into_font();
    let left = 8;
    let mut y = 36;
    area.draw(&Text::new(
        title.to_string(),
        (left, y - 16),
        ("sans-serif", 14).into_font().color(&BLACK.mix(0.7)),
    ))
    .map_err(e)?;
    let text_style = font.color(&BLACK).pos(Pos::new(HPos::Left, VPos::Center));
    for entry in entries {
        let (name, sample_x) = match entry {
            Entry::Line(name, style) => {
                for piece in
                    dashed(&[(left as f64, y as f64), (left as f64 + 36.0, y as f64)], style.dash, 1.0, 1.0)
                {
                    let pts: Vec<(i32, i32)> =
                        piece.iter().map(|&(x, y)| (x.round() as i32, y.round() as i32)).collect();
                    area.draw(&PathElement::new(pts, style.colour.stroke_width(2))).map_err(e)?;
                }
                marker(area, (left + 18, y), *style, 4)?;
                (name, left + 46)
            }
            Entry::Bar(name, c) => {
                area.draw(&Rectangle::new([(left + 6, y - 6), (left + 30, y + 6)], c.filled())).map_err(e)?;
                (name, left + 46)
            }
            Entry::Tick(name) => {
                area.draw(&PathElement::new(vec![(left + 2, y), (left + 34, y)], BLACK.stroke_width(3)))
                    .map_err(e)?;
                (name, left + 46)
            }
        };
        area.draw(&Text::new(name.clone(), (sample_x, y), text_style.clone())).map_err(e)?;
        y += 22;
    }
    Ok(())
}

/// Draws `lines` of text (a caption) into `area`, left-aligned, wrapped at `width` characters.
pub(super) fn caption<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    text: &str,
    width: usize,
) -> Result<(), String> {
    let mut lines: Vec<String> = Vec::new();
    for word in text.split_whitespace() {
        match lines.last_mut() {
            Some(l) if l.chars().count() + 1 + word.chars().count() <= width => {
                l.push(' ');
                l.push_str(word);
            }
            _ => lines.push(word.to_string()),
        }
    }
    let style = ("sans-serif", 13).into_font().color(&BLACK.mix(0.8));
    for (i, l) in lines.iter().enumerate() {
        area.draw(&Text::new(l.clone(), (16, 4 + 18 * i as i32), style.clone())).map_err(super::err)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dashes_split_by_pixel_length() {
        // A 30-px horizontal line, pattern 10 on / 5 off: on [0,10], [15,25], then [30,30] is empty.
        let pieces = dashed(&[(0.0, 0.0), (3.0, 0.0)], &[10.0, 5.0], 10.0, 1.0);
        assert_eq!(pieces, vec![vec![(0.0, 0.0), (1.0, 0.0)], vec![(1.5, 0.0), (2.5, 0.0)]]);
        // Solid: the polyline itself.
        assert_eq!(dashed(&[(0.0, 0.0), (1.0, 1.0)], &[], 1.0, 1.0).len(), 1);
        // Across a corner: the dash continues on the next segment.
        let p = dashed(&[(0.0, 0.0), (4.0, 0.0), (4.0, 4.0)], &[6.0, 100.0], 1.0, 1.0);
        assert_eq!(p, vec![vec![(0.0, 0.0), (4.0, 0.0), (4.0, 2.0)]]);
    }

    #[test]
    fn ten_arms_have_distinct_styles() {
        let mut seen = std::collections::BTreeSet::new();
        for i in 0..10 {
            let s = arm_style(i);
            assert!(seen.insert((s.colour.0, s.colour.1, s.colour.2, s.dash.len(), s.marker as u8)));
        }
    }
}
