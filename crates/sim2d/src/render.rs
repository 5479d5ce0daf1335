//! SVG and PNG pictures of layouts with the car, its sensor rays and a trajectory (feature
//! `render`, plotters with the DejaVu Sans font of the `assets` crate, so no system library is needed).

use std::path::Path;
use std::sync::Once;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::FontStyle;

use crate::Sim2dError;
use crate::geometry::{FIELD_SIZE, Pose, RAY_OFFSETS_DEG, World};
use crate::layout::Layout;

static REGISTER: Once = Once::new();

fn register_font() {
    REGISTER.call_once(|| {
        // The bundled font parses (checked by a test); a failure would only lose text.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, assets::DEJAVU_SANS);
    });
}

/// One picture: a layout, optionally the car at a pose with its rays, and a trajectory of centres.
#[derive(Clone, Debug)]
pub struct Scene<'a> {
    /// The layout drawn.
    pub layout: &'a Layout,
    /// The car's pose, drawn as a red rectangle, if any.
    pub car: Option<Pose>,
    /// Draw the car's five sensor rays (to the hit point or the full range).
    pub rays: bool,
    /// Sensor range for the rays, px.
    pub sensor_range: f32,
    /// Car centres along an episode, drawn as a path.
    pub trajectory: &'a [(f64, f64)],
    /// A caption above the field.
    pub title: Option<String>,
}

impl<'a> Scene<'a> {
    /// The layout with the car at the paper's start pose and its rays, no trajectory, titled by
    /// the layout's name.
    pub fn new(layout: &'a Layout) -> Self {
        Self {
            layout,
            car: Some(crate::START_POSE),
            rays: true,
            sensor_range: 60.0,
            trajectory: &[],
            title: Some(layout.name().to_string()),
        }
    }

    /// `env` as it is now: its layout, the car at its pose with rays at its sensor range, and
    /// `trajectory`, under `title`.
    pub fn of(env: &'a crate::Sim2d, trajectory: &'a [(f64, f64)], title: String) -> Self {
        Self {
            car: Some(env.pose()),
            sensor_range: env.physics().sensor_range(),
            trajectory,
            title: Some(title),
            ..Self::new(env.layout())
        }
    }
}

/// Pixel size of one field in a picture.
const CELL: u32 = 600;
const CAPTION: u32 = 36;
const PAD: u32 = 8;

fn grid_size(n: usize, cols: usize) -> (u32, u32, usize, usize) {
    let cols = cols.clamp(1, n.max(1));
    let rows = n.div_ceil(cols).max(1);
    let cw = CELL + 2 * PAD;
    let ch = CELL + CAPTION + 2 * PAD;
    (cw * cols as u32, ch * rows as u32, rows, cols)
}

/// Writes `scenes` as an SVG grid of `cols` columns.
///
/// # Errors
/// [`Sim2dError::Render`] on a drawing or I/O failure.
pub fn render_svg(path: &Path, scenes: &[Scene<'_>], cols: usize) -> Result<(), Sim2dError> {
    register_font();
    let (w, h, rows, cols) = grid_size(scenes.len(), cols);
    let root = SVGBackend::new(path, (w, h)).into_drawing_area();
    draw_grid(&root, scenes, rows, cols).map_err(|e| err(path, e))?;
    root.present().map_err(|e| err(path, e))
}

/// Writes `scenes` as a PNG grid of `cols` columns.
///
/// # Errors
/// [`Sim2dError::Render`] on a drawing or I/O failure.
pub fn render_png(path: &Path, scenes: &[Scene<'_>], cols: usize) -> Result<(), Sim2dError> {
    register_font();
    let (w, h, rows, cols) = grid_size(scenes.len(), cols);
    let root = BitMapBackend::new(path, (w, h)).into_drawing_area();
    draw_grid(&root, scenes, rows, cols).map_err(|e| err(path, e))?;
    root.present().map_err(|e| err(path, e))
}

/// An image format [`render_file`] writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ImageFormat {
    /// `.svg`.
    Svg,
    /// `.png`.
    Png,
}

/// The format of `path` by its extension (`.svg` or `.png`, any case), checking that its folder
/// exists, so that a bad path is refused before any work.
///
/// # Errors
/// [`Sim2dError::Render`] for another or no extension, or a missing folder.
pub fn image_format(path: &Path) -> Result<ImageFormat, Sim2dError> {
    let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    let format = match ext.as_deref() {
        Some("png") => ImageFormat::Png,
        Some("svg") => ImageFormat::Svg,
        Some(other) => return Err(err(path, format!("unknown image format .{other}: use .svg or .png"))),
        None => return Err(err(path, "has no extension: name a .svg or .png file")),
    };
    if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty())
        && !parent.is_dir()
    {
        return Err(err(path, format!("the folder {} does not exist", parent.display())));
    }
    Ok(format)
}

/// Writes `scenes` as a grid of `cols` columns in the format of `path`'s extension, atomically
/// (drawn into a temporary file beside it, then renamed).
///
/// # Errors
/// As [`image_format`]; a drawing or I/O failure.
pub fn render_file(path: &Path, scenes: &[Scene<'_>], cols: usize) -> Result<(), Sim2dError> {
    let format = image_format(path)?;
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let ext = if format == ImageFormat::Png { "png" } else { "svg" };
    let tmp = path.with_file_name(format!(".{name}.{}.tmp.{ext}", std::process::id()));
    let drawn = match format {
        ImageFormat::Png => render_png(&tmp, scenes, cols),
        ImageFormat::Svg => render_svg(&tmp, scenes, cols),
    };
    let r = drawn.and_then(|()| std::fs::rename(&tmp, path).map_err(|e| err(path, e)));
    if r.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    r
}

fn err(path: &Path, e: impl std::fmt::Display) -> Sim2dError {
    Sim2dError::Render { path: path.display().to_string(), detail: e.to_string() }
}

type DrawResult<DB> = Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

fn draw_grid<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    scenes: &[Scene<'_>],
    rows: usize,
    cols: usize,
) -> DrawResult<DB> {
    root.fill(&WHITE)?;
    let cells = root.split_evenly((rows, cols));
    // One title size for the whole grid: the largest at which the longest title fits one line.
    let longest =
        scenes.iter().filter_map(|s| s.title.as_ref()).map(|t| t.chars().count()).max().unwrap_or(0);
    let size = [26, 20].into_iter().find(|&z| fits(z, longest));
    for (cell, scene) in cells.iter().zip(scenes) {
        draw_scene(cell, scene, size)?;
    }
    Ok(())
}

/// Whether `chars` characters at `size` px fit one line of a cell (DejaVu Sans averages under
/// 0.5 em a character).
fn fits(size: u32, chars: usize) -> bool {
    chars as f64 * 0.5 * f64::from(size) <= f64::from(CELL - PAD)
}

/// Draws one scene; its title on one line at `title_size` px, or (`None`) on two lines at 16 px.
fn draw_scene<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    scene: &Scene<'_>,
    title_size: Option<u32>,
) -> DrawResult<DB> {
    let ox = PAD as f64;
    let oy = (PAD + CAPTION) as f64;
    let k = f64::from(CELL) / f64::from(FIELD_SIZE);
    let px = |x: f64, y: f64| ((ox + x * k).round() as i32, (oy + y * k).round() as i32);
    if let Some(t) = &scene.title {
        if let Some(size) = title_size {
            area.draw(&Text::new(t.clone(), (PAD as i32, PAD as i32), ("sans-serif", size).into_font()))?;
        } else {
            let split = t
                .char_indices()
                .filter(|&(i, c)| c == ' ' && fits(16, t[..i].chars().count()))
                .map(|(i, _)| i)
                .next_back()
                .unwrap_or(t.len());
            let (a, b) = t.split_at(split);
            for (k, line) in [a, b.trim_start()].into_iter().enumerate() {
                let y = PAD as i32 - 3 + 18 * k as i32;
                area.draw(&Text::new(line.to_string(), (PAD as i32, y), ("sans-serif", 16).into_font()))?;
            }
        }
    }
    let field = f64::from(FIELD_SIZE);
    area.draw(&Rectangle::new([px(0.0, 0.0), px(field, field)], RGBColor(250, 250, 250).filled()))?;
    let blue = RGBColor(40, 90, 200);
    for r in scene.layout.obstacles() {
        let (x0, y0) = (f64::from(r.x), f64::from(r.y));
        let corners = [px(x0, y0), px(x0 + f64::from(r.w), y0 + f64::from(r.h))];
        area.draw(&Rectangle::new(corners, blue.mix(0.85).filled()))?;
    }
    area.draw(&Rectangle::new([px(0.0, 0.0), px(field, field)], BLACK.stroke_width(3)))?;
    if scene.trajectory.len() > 1 {
        let pts: Vec<_> = scene.trajectory.iter().map(|&(x, y)| px(x, y)).collect();
        area.draw(&PathElement::new(pts, RGBColor(230, 130, 0).stroke_width(2)))?;
    }
    if let Some(pose) = scene.car {
        if scene.rays {
            let world = World::new(scene.layout.obstacles());
            let (fx, fy) = pose.front();
            for off in RAY_OFFSETS_DEG {
                let a = pose.theta + off.to_radians();
                let d = world.ray_distance(fx, fy, a, scene.sensor_range);
                let len = f64::from(d.unwrap_or(scene.sensor_range));
                let end = (fx + len * a.cos(), fy + len * a.sin());
                let colour = if d.is_some() { RGBColor(200, 0, 160) } else { RGBColor(0, 160, 60) };
                area.draw(&PathElement::new(vec![px(fx, fy), px(end.0, end.1)], colour.stroke_width(2)))?;
            }
        }
        let pts: Vec<_> = pose.corners().iter().map(|&(x, y)| px(x, y)).collect();
        area.draw(&Polygon::new(pts, RGBColor(220, 30, 30).filled()))?;
    }
    Ok(())
}
