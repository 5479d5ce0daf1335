//! Maps byte offsets of a TOML document to lines, columns and dotted key paths, and back.

use std::ops::Range;

use toml::de::{DeTable, DeValue};

/// One step of a key path.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Seg {
    /// A table key.
    Key(String),
    /// An array index.
    Index(usize),
}

/// Formats a path as `a.b[2].c`.
pub fn dotted(path: &[Seg]) -> String {
    let mut s = String::new();
    for seg in path {
        match seg {
            Seg::Key(k) => {
                if !s.is_empty() {
                    s.push('.');
                }
                s.push_str(k);
            }
            Seg::Index(i) => s.push_str(&format!("[{i}]")),
        }
    }
    s
}

/// Builds a path from a dotted string with `[i]` indices (`arms[1].clusterer`).
pub fn parse_path(s: &str) -> Vec<Seg> {
    let mut out = Vec::new();
    for part in s.split('.') {
        let mut rest = part;
        if let Some(b) = rest.find('[') {
            if b > 0 {
                out.push(Seg::Key(rest[..b].to_string()));
            }
            rest = &rest[b..];
            while let Some(stripped) = rest.strip_prefix('[') {
                let end = stripped.find(']').unwrap_or(stripped.len());
                if let Ok(i) = stripped[..end].parse() {
                    out.push(Seg::Index(i));
                }
                rest = stripped.get(end + 1..).unwrap_or("");
            }
        } else if !rest.is_empty() {
            out.push(Seg::Key(rest.to_string()));
        }
    }
    out
}

/// 1-based line and column (in characters) of byte `offset`.
pub fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = &text[..floor_char(text, offset)];
    let line = before.matches('\n').count() + 1;
    let start = before.rfind('\n').map_or(0, |i| i + 1);
    (line, before[start..].chars().count() + 1)
}

fn floor_char(text: &str, mut i: usize) -> usize {
    while i > 0 && !text.is_char_boundary(i) {
        i -= 1;
    }
    i
}

/// The line containing `offset` with a caret under it, prefixed by a newline.
pub fn snippet(text: &str, span: Range<usize>) -> String {
    let (line, col) = line_col(text, span.start);
    let Some(src) = text.lines().nth(line - 1) else { return String::new() };
    let width = text[floor_char(text, span.start)..floor_char(text, span.end.min(text.len()))]
        .chars()
        .take_while(|&c| c != '\n')
        .count()
        .max(1);
    format!("\n  {line:>4} | {src}\n       | {}{}", " ".repeat(col - 1), "^".repeat(width))
}

/// The dotted key path of the deepest key or value that contains (or, for tables defined by
/// headers, precedes) `offset`.
pub fn path_at(text: &str, offset: usize) -> Vec<Seg> {
    let Ok(doc) = DeTable::parse(text) else { return Vec::new() };
    let mut path = Vec::new();
    walk_table(doc.get_ref(), offset, &mut path);
    path
}

fn walk_table(t: &DeTable<'_>, offset: usize, path: &mut Vec<Seg>) {
    // A key or value that contains the offset.
    for (k, v) in t.iter() {
        if k.span().contains(&offset) || (v.span().contains(&offset) && !is_header(v.get_ref())) {
            path.push(Seg::Key(k.get_ref().to_string()));
            walk_value(v.get_ref(), offset, path);
            return;
        }
    }
    // Otherwise the table (or array of tables) whose header is the last one before the offset.
    let mut best: Option<(usize, &str, &DeValue<'_>)> = None;
    for (k, v) in t.iter() {
        if let Some(start) = header_start(v.get_ref(), v.span().start, offset)
            && start <= offset
            && best.is_none_or(|(s, _, _)| start > s)
        {
            best = Some((start, k.get_ref(), v.get_ref()));
        }
    }
    if let Some((_, k, v)) = best {
        path.push(Seg::Key(k.to_string()));
        walk_value(v, offset, path);
    }
}

fn is_header(v: &DeValue<'_>) -> bool {
    matches!(v, DeValue::Table(_))
        || matches!(v, DeValue::Array(a) if a.iter().all(|e| matches!(e.get_ref(), DeValue::Table(_))) && !a.is_empty())
}

/// The latest start position ≤ offset of a table or of an element of an array of tables.
fn header_start(v: &DeValue<'_>, own: usize, offset: usize) -> Option<usize> {
    match v {
        DeValue::Table(t) => {
            // A table's own span may be a header or, for dotted tables, empty: use its first key too.
            let first = t.iter().map(|(k, _)| k.span().start).min().unwrap_or(own);
            Some(own.min(first))
        }
        DeValue::Array(a) => a.iter().map(|e| e.span().start).filter(|&s| s <= offset).max(),
        _ => None,
    }
}

fn walk_value(v: &DeValue<'_>, offset: usize, path: &mut Vec<Seg>) {
    match v {
        DeValue::Table(t) => walk_table(t, offset, path),
        DeValue::Array(a) => {
            let mut pick = None;
            for (i, e) in a.iter().enumerate() {
                if e.span().contains(&offset) && !matches!(e.get_ref(), DeValue::Table(_)) {
                    pick = Some(i);
                    break;
                }
                if e.span().start <= offset {
                    pick = Some(i);
                }
            }
            if let Some(i) = pick {
                path.push(Seg::Index(i));
                walk_value(a[i].get_ref(), offset, path);
            }
        }
        _ => {}
    }
}

/// The span of the key at `path` (of the array element for a trailing index); `None` if absent.
pub fn span_of(text: &str, path: &[Seg]) -> Option<Range<usize>> {
    let doc = DeTable::parse(text).ok()?;
    let table: &DeTable<'_> = doc.get_ref();
    let mut span = None;
    let mut value: Option<&DeValue<'_>> = None;
    for seg in path {
        match seg {
            Seg::Key(k) => {
                let t = match value {
                    None => table,
                    Some(DeValue::Table(t)) => t,
                    _ => return span,
                };
                let Some((key, v)) = t.iter().find(|(key, _)| key.get_ref() == k) else { return span };
                span = Some(key.span());
                value = Some(v.get_ref());
            }
            Seg::Index(i) => {
                let Some(DeValue::Array(a)) = value else { return span };
                let Some(e) = a.get(*i) else { return span };
                span = Some(e.span());
                value = Some(e.get_ref());
            }
        }
    }
    span
}
