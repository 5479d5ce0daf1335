//! Parameter sweeps over a TOML document: the `[sweep]` table's grid (dotted keys → lists, whose
//! product is the grid), its extra points (tables of dotted keys → values), and point names that
//! say their values.

use std::ops::Range;

use toml::{Table, Value};

use crate::locate::{Seg, dotted, parse_path, span_of};

/// One dotted key set to one value, and where the value was written.
#[derive(Clone, Debug, PartialEq)]
pub struct Setting {
    /// The dotted key (`agent.noise.gaussian.sigma`, `arms[1].clusterer.fuzzy_art.vigilance`).
    pub key: String,
    /// The value it takes.
    pub value: Value,
    /// Where it was written, as a key path of the document (`sweep.grid."agent.warmup_steps"[1]`).
    pub origin: String,
    /// The byte span of that place in the text (`None` for a document without text).
    pub span: Option<Range<usize>>,
}

/// One point of a sweep.
#[derive(Clone, Debug, PartialEq)]
pub struct Point {
    /// A directory-safe name made of the point's keys and values (`sigma-0.1_warmup_steps-1000`).
    pub name: String,
    /// The settings, in the order they apply.
    pub settings: Vec<Setting>,
}

/// A document's `[sweep]` table.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Sweep {
    /// `[sweep.grid]`: each dotted key with its values, in document order.
    pub grid: Vec<(String, Vec<Setting>)>,
    /// `[[sweep.points]]`: single points outside the grid.
    pub points: Vec<Vec<Setting>>,
    /// `[sweep.select]` as written (the caller gives it meaning), and its span.
    pub select: Option<(Table, Option<Range<usize>>)>,
}

/// A malformed sweep, or a key that cannot be set.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("key {origin}: {message}")]
pub struct SweepError {
    /// The key path of the offending place (`sweep.grid."agent.warmup_steps"`).
    pub origin: String,
    /// Its byte span in the text, when known.
    pub span: Option<Range<usize>>,
    /// What is wrong.
    pub message: String,
}

/// The top-level tables a sweep may not replace as a whole (an unquoted dotted key in a point,
/// `agent.warmup_steps = 1`, is TOML for `agent = { warmup_steps = 1 }`).
const SECTIONS: [&str; 5] = ["agent", "env", "train", "eval", "report"];

fn quoted(key: &str) -> String {
    if key.chars().all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-') {
        key.to_string()
    } else {
        format!("{key:?}")
    }
}

impl Sweep {
    /// Removes `[sweep]` from `doc` (parsed from `text`) and reads it; `None` without one.
    ///
    /// # Errors
    /// A `[sweep]` that is not a table, an unknown key in it, a grid entry that is not a non-empty
    /// list, a point that is not a table, or a point that would replace a whole section.
    pub fn take(doc: &mut Table, text: &str) -> Result<Option<Self>, SweepError> {
        let Some(v) = doc.remove("sweep") else { return Ok(None) };
        let at = |segs: &[Seg]| span_of(text, segs);
        let err =
            |segs: &[Seg], message: String| SweepError { origin: dotted(segs), span: at(segs), message };
        let root = [Seg::Key("sweep".into())];
        let Value::Table(t) = v else {
            return Err(err(
                &root,
                "must be a table ([sweep.grid], [[sweep.points]], [sweep.select])".into(),
            ));
        };
        let mut sweep = Self::default();
        for (k, v) in t {
            let here = [root[0].clone(), Seg::Key(k.clone())];
            match (k.as_str(), v) {
                ("grid", Value::Table(g)) => {
                    let mut prefix = Vec::new();
                    flatten_grid(&g, &mut prefix, &here, text, &mut sweep.grid)?;
                }
                ("points", Value::Array(a)) => {
                    for (i, p) in a.into_iter().enumerate() {
                        let mut segs = here.to_vec();
                        segs.push(Seg::Index(i));
                        let Value::Table(p) = p else {
                            return Err(err(&segs, "a point is a table of dotted keys and values".into()));
                        };
                        if p.is_empty() {
                            return Err(err(&segs, "a point sets no key".into()));
                        }
                        let mut settings = Vec::new();
                        for (key, value) in p {
                            let mut s = segs.clone();
                            s.push(Seg::Key(key.clone()));
                            if SECTIONS.contains(&key.as_str()) && value.is_table() {
                                return Err(err(
                                    &s,
                                    format!(
                                        "would replace the whole [{key}] table: quote dotted keys in a point, e.g. \"{key}.x\" = …"
                                    ),
                                ));
                            }
                            let origin = format!("{}.{}", dotted(&segs), quoted(&key));
                            settings.push(Setting { key, value, origin, span: at(&s) });
                        }
                        sweep.points.push(settings);
                    }
                }
                ("select", Value::Table(s)) => sweep.select = Some((s, at(&here))),
                ("grid" | "points" | "select", _) => {
                    let want = match k.as_str() {
                        "grid" => "a table of dotted keys and lists ([sweep.grid])",
                        "points" => "an array of tables ([[sweep.points]])",
                        _ => "a table ([sweep.select])",
                    };
                    return Err(err(&here, format!("must be {want}")));
                }
                _ => return Err(err(&here, "unknown key: [sweep] takes grid, points and select".into())),
            }
        }
        if sweep.grid.is_empty() && sweep.points.is_empty() {
            return Err(err(&root, "the sweep has no point: give [sweep.grid] or [[sweep.points]]".into()));
        }
        Ok(Some(sweep))
    }

    /// Every point: the grid's product (the first key varies slowest), then the extra points.
    /// Names use each key's last part, or the whole key where last parts would collide.
    ///
    /// # Errors
    /// Two points with the same settings.
    pub fn points(&self) -> Result<Vec<Point>, SweepError> {
        let mut all: Vec<Vec<Setting>> = if self.grid.is_empty() { Vec::new() } else { vec![Vec::new()] };
        for (_, values) in &self.grid {
            all = all
                .into_iter()
                .flat_map(|p| {
                    values.iter().map(move |v| {
                        let mut q = p.clone();
                        q.push(v.clone());
                        q
                    })
                })
                .collect();
        }
        all.extend(self.points.iter().cloned());
        let named = |short: bool| -> Vec<Point> {
            all.iter().map(|s| Point { name: point_name(s, short), settings: s.clone() }).collect()
        };
        let mut points = named(true);
        if first_duplicate(&points).is_some() {
            points = named(false);
        }
        if let Some((a, b)) = first_duplicate(&points) {
            let p = &points[b];
            return Err(SweepError {
                origin: p.settings.first().map_or_else(|| "sweep".into(), |s| s.origin.clone()),
                span: p.settings.first().and_then(|s| s.span.clone()),
                message: format!("points {} and {} are the same point ({})", a + 1, b + 1, p.name),
            });
        }
        Ok(points)
    }
}

/// Grid entries, descending into tables that unquoted dotted keys made (`a.b = [1, 2]`).
fn flatten_grid(
    g: &Table,
    prefix: &mut Vec<String>,
    here: &[Seg],
    text: &str,
    out: &mut Vec<(String, Vec<Setting>)>,
) -> Result<(), SweepError> {
    for (k, v) in g {
        let mut segs = here.to_vec();
        segs.push(Seg::Key(k.clone()));
        prefix.push(k.clone());
        match v {
            Value::Table(t) => flatten_grid(t, prefix, &segs, text, out)?,
            Value::Array(a) if !a.is_empty() => {
                let key = prefix.join(".");
                let origin = format!("sweep.grid.{}", quoted(&key));
                let values = a
                    .iter()
                    .enumerate()
                    .map(|(i, v)| {
                        let mut s = segs.clone();
                        s.push(Seg::Index(i));
                        Setting {
                            key: key.clone(),
                            value: v.clone(),
                            origin: format!("{origin}[{i}]"),
                            span: span_of(text, &s),
                        }
                    })
                    .collect();
                out.push((key, values));
            }
            _ => {
                return Err(SweepError {
                    origin: format!("sweep.grid.{}", quoted(&prefix.join("."))),
                    span: span_of(text, &segs),
                    message: format!("must be a non-empty list of values, got {v}"),
                });
            }
        }
        prefix.pop();
    }
    Ok(())
}

fn first_duplicate(points: &[Point]) -> Option<(usize, usize)> {
    (0..points.len()).find_map(|b| (0..b).find(|&a| points[a].name == points[b].name).map(|a| (a, b)))
}

/// `last-part-VALUE` for every setting, joined by `_`, with characters outside `[A-Za-z0-9._-]`
/// replaced by `-`.
fn point_name(settings: &[Setting], short: bool) -> String {
    let parts: Vec<String> = settings
        .iter()
        .map(|s| {
            let key = if short {
                parse_path(&s.key)
                    .iter()
                    .rev()
                    .find_map(|g| match g {
                        Seg::Key(k) => Some(k.clone()),
                        Seg::Index(_) => None,
                    })
                    .unwrap_or_else(|| s.key.clone())
            } else {
                s.key.clone()
            };
            format!("{key}-{}", value_name(&s.value))
        })
        .collect();
    parts
        .join("_")
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() || matches!(c, '.' | '_' | '-') { c } else { '-' })
        .collect()
}

fn value_name(v: &Value) -> String {
    match v {
        Value::String(s) => s.clone(),
        Value::Integer(i) => i.to_string(),
        Value::Float(f) => format!("{f}"),
        Value::Boolean(b) => b.to_string(),
        Value::Datetime(d) => d.to_string(),
        Value::Array(a) => a.iter().map(value_name).collect::<Vec<_>>().join("-"),
        Value::Table(t) => {
            t.iter().map(|(k, v)| format!("{k}-{}", value_name(v))).collect::<Vec<_>>().join("-")
        }
    }
}

/// `doc` with `settings` set, in order.
fn with_settings<'a>(doc: &Table, settings: impl IntoIterator<Item = &'a Setting>) -> Result<Table, String> {
    let mut t = doc.clone();
    for s in settings {
        set(&mut t, &s.key, s.value.clone())?;
    }
    Ok(t)
}

/// Builds every point of a sweep from `doc` (the document without its `[sweep]`): the document with
/// the point's settings goes to `build(point, document, whole)`. Each setting is first built alone
/// (`whole` false, once however many points share it), so that an error names the setting that
/// causes it (`KEY = VALUE: …`, at the setting); then the whole point (`point NAME: …`, at its
/// first setting). Returns what `build` made of each whole point.
///
/// # Errors
/// The first setting or point that cannot be set or that `build` refuses.
pub fn expand<T>(
    doc: &Table,
    points: &[Point],
    mut build: impl FnMut(&Point, Table, bool) -> Result<T, String>,
) -> Result<Vec<T>, SweepError> {
    let at =
        |s: &Setting, message: String| SweepError { origin: s.origin.clone(), span: s.span.clone(), message };
    let (mut built, mut checked) = (Vec::new(), std::collections::BTreeSet::new());
    for p in points {
        for s in &p.settings {
            if checked.insert(s.origin.clone()) {
                let fail = |m: String| at(s, format!("{} = {}: {m}", s.key, s.value));
                build(p, with_settings(doc, [s]).map_err(fail)?, false).map_err(fail)?;
            }
        }
        let Some(first) = p.settings.first() else { continue };
        let fail = |m: String| at(first, format!("point {}: {m}", p.name));
        built.push(build(p, with_settings(doc, &p.settings).map_err(fail)?, true).map_err(fail)?);
    }
    Ok(built)
}

/// Sets dotted `key` (`a.b[2].c`) in `doc` to `value`, creating missing tables on the way; a value
/// already there, table or not, is replaced.
///
/// # Errors
/// A part of the key that is not a table (or, for `[i]`, not a list long enough), or a key that
/// does not start with a name.
pub fn set(doc: &mut Table, key: &str, value: Value) -> Result<(), String> {
    let segs = parse_path(key);
    let (Some(Seg::Key(first)), rest) = (segs.first(), segs.get(1..).unwrap_or(&[])) else {
        return Err(format!("{key:?}: a key starts with a name"));
    };
    if rest.is_empty() {
        doc.insert(first.clone(), value);
        return Ok(());
    }
    let mut here = doc.entry(first.clone()).or_insert_with(|| Value::Table(Table::new()));
    for (i, seg) in rest.iter().enumerate() {
        let last = i + 1 == rest.len();
        let at = dotted(&segs[..=i]);
        here = match (seg, here) {
            (Seg::Key(k), Value::Table(t)) => {
                if last {
                    t.insert(k.clone(), value);
                    return Ok(());
                }
                t.entry(k.clone()).or_insert_with(|| Value::Table(Table::new()))
            }
            (Seg::Index(n), Value::Array(a)) => {
                let len = a.len();
                let slot =
                    a.get_mut(*n).ok_or_else(|| format!("{at}: the list has {len} element(s), no [{n}]"))?;
                if last {
                    *slot = value;
                    return Ok(());
                }
                slot
            }
            (Seg::Key(_), v) => return Err(format!("{at}: is {}, not a table", kind(v))),
            (Seg::Index(_), v) => return Err(format!("{at}: is {}, not a list", kind(v))),
        };
    }
    Ok(())
}

fn kind(v: &Value) -> &'static str {
    match v {
        Value::String(_) => "a string",
        Value::Integer(_) => "an integer",
        Value::Float(_) => "a float",
        Value::Boolean(_) => "a boolean",
        Value::Datetime(_) => "a datetime",
        Value::Array(_) => "a list",
        Value::Table(_) => "a table",
    }
}

#[cfg(test)]
mod tests;
