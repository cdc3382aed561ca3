//! Placing an error in the TOML source: the line and column of a key or a dispersion's field.

use std::ops::Range;

use toml::de::{DeTable, DeValue};
use toml::Spanned;

/// Span of field `field` of entry `index` of the `[[dispersion]]` array (its value), else
/// of the entry, else of the array.
pub(super) fn dispersion_span(doc: &DeTable<'_>, index: usize, field: &str) -> Option<Range<usize>> {
    array_entry_span(doc, "dispersion", index, field)
}

/// Span of field `field` of entry `index` of the array of tables `array` (its value), else
/// of the entry, else of the array.
pub(super) fn array_entry_span(doc: &DeTable<'_>, array: &str, index: usize, field: &str) -> Option<Range<usize>> {
    let array = doc.get(array)?;
    let DeValue::Array(a) = array.get_ref() else {
        return Some(array.span());
    };
    let Some(entry) = a.get(index) else {
        return Some(array.span());
    };
    match entry.get_ref() {
        DeValue::Table(t) => Some(t.get(field).map_or(entry.span(), |v| v.span())),
        _ => Some(entry.span()),
    }
}

/// 1-based (line, column in characters) of byte `offset` in `source`.
pub(super) fn line_column(source: &str, offset: usize) -> (usize, usize) {
    let mut offset = offset.min(source.len());
    while !source.is_char_boundary(offset) {
        offset -= 1;
    }
    let before = &source[..offset];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let column = before[line_start..].chars().count() + 1;
    (line, column)
}

/// Dotted path of the innermost key whose key or value contains `offset`.
pub(super) fn key_path_at(doc: &DeTable<'_>, offset: usize) -> Option<String> {
    fn walk(table: &DeTable<'_>, offset: usize, prefix: &str, best: &mut Option<(usize, String)>, depth: usize) {
        for (k, v) in table.iter() {
            let path = if prefix.is_empty() {
                k.get_ref().to_string()
            } else {
                format!("{prefix}.{}", k.get_ref())
            };
            visit(v, &path, k.span().contains(&offset), offset, best, depth);
        }
    }
    fn visit(
        v: &Spanned<DeValue<'_>>,
        path: &str,
        key_hit: bool,
        offset: usize,
        best: &mut Option<(usize, String)>,
        depth: usize,
    ) {
        if (key_hit || v.span().contains(&offset)) && best.as_ref().is_none_or(|(d, _)| depth >= *d) {
            *best = Some((depth, path.to_owned()));
        }
        match v.get_ref() {
            DeValue::Table(t) => walk(t, offset, path, best, depth + 1),
            DeValue::Array(a) => {
                for (i, el) in a.iter().enumerate() {
                    visit(el, &format!("{path}[{i}]"), false, offset, best, depth + 1);
                }
            }
            _ => {}
        }
    }
    let mut best = None;
    walk(doc, offset, "", &mut best, 0);
    best.map(|(_, p)| p)
}

/// Where a validated key is in the document.
pub(super) enum Located {
    /// Set in the file: concrete dotted path and span to point at.
    Value { path: String, span: Range<usize> },
    /// Not in the file: the span of the deepest enclosing table present, if any.
    Default { table_span: Option<Range<usize>> },
}

/// Find `key` (dotted, segments may contain `*`, a trailing `[...]` hint is ignored) in the
/// document; among several matches prefer one whose value equals `value`.
pub(super) fn locate(doc: &DeTable<'_>, key: &str, value: Option<f64>) -> Located {
    let segments: Vec<&str> = key.split('.').map(|s| s.split('[').next().unwrap_or(s)).collect();
    let mut found: Vec<(String, Range<usize>, bool)> = Vec::new();
    collect_table(doc, &segments, "", value, &mut found);
    found.sort_by_key(|(_, span, _)| span.start);
    if let Some((path, span, _)) = found.iter().find(|(_, _, exact)| *exact).or(found.first()).cloned() {
        return Located::Value { path, span };
    }
    // Default value: point at the deepest table of the key's literal prefix present.
    let mut table = doc;
    let mut table_span = None;
    for seg in &segments[..segments.len().saturating_sub(1)] {
        match table.get(*seg).map(|v| (v.span(), v.get_ref())) {
            Some((span, DeValue::Table(t))) => {
                table_span = Some(span);
                table = t;
            }
            _ => break,
        }
    }
    Located::Default { table_span }
}

fn collect_table(
    table: &DeTable<'_>,
    segments: &[&str],
    prefix: &str,
    value: Option<f64>,
    out: &mut Vec<(String, Range<usize>, bool)>,
) {
    let Some((first, rest)) = segments.split_first() else {
        return;
    };
    for (k, v) in table.iter() {
        if glob(first, k.get_ref()) {
            let path = if prefix.is_empty() {
                k.get_ref().to_string()
            } else {
                format!("{prefix}.{}", k.get_ref())
            };
            collect_value(v, k.span(), rest, &path, value, out);
        }
    }
}

fn collect_value(
    v: &Spanned<DeValue<'_>>,
    key_span: Range<usize>,
    rest: &[&str],
    path: &str,
    value: Option<f64>,
    out: &mut Vec<(String, Range<usize>, bool)>,
) {
    let same = |x: &DeValue<'_>| match (number(x), value) {
        (Some(a), Some(b)) => a == b || (a.is_nan() && b.is_nan()) || (a as f32 == b as f32),
        _ => false,
    };
    match (v.get_ref(), rest.is_empty()) {
        (DeValue::Table(t), false) => collect_table(t, rest, path, value, out),
        (DeValue::Array(a), false) => {
            // Array of tables: the remaining key applies to every element.
            for (i, el) in a.iter().enumerate() {
                if let DeValue::Table(t) = el.get_ref() {
                    collect_table(t, rest, &format!("{path}[{i}]"), value, out);
                }
            }
        }
        (DeValue::Array(a), true) if a.iter().any(|el| number(el.get_ref()).is_some()) => {
            for (i, el) in a.iter().enumerate() {
                out.push((format!("{path}[{i}]"), el.span(), same(el.get_ref())));
            }
        }
        (x, true) => out.push((path.to_owned(), key_span, same(x))),
        _ => {}
    }
}

/// A TOML number as f64.
fn number(v: &DeValue<'_>) -> Option<f64> {
    match v {
        DeValue::Integer(i) => i64::from_str_radix(i.as_str(), i.radix()).ok().map(|i| i as f64),
        DeValue::Float(f) => f.as_str().parse().ok(),
        _ => None,
    }
}

/// `pattern` matches `text`, where `*` matches any run of characters.
pub(super) fn glob(pattern: &str, text: &str) -> bool {
    match pattern.split_once('*') {
        None => pattern == text,
        Some((head, tail)) => {
            let Some(after) = text.strip_prefix(head) else {
                return false;
            };
            (0..=after.len())
                .filter(|&i| after.is_char_boundary(i))
                .any(|i| glob(tail, &after[i..]))
        }
    }
}
