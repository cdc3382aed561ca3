//! Keys as paths into the scenario's value tree (every default filled in), and the numbers there.

use toml::Value;

use super::PathSegment;
use crate::scenario::Scenario;

/// The scenario's value tree with every default filled in (without the dispersions).
pub fn nominal_tree(scenario: &Scenario) -> Result<Value, String> {
    let mut s = scenario.clone();
    s.dispersion.clear();
    Value::try_from(&s).map_err(|e| format!("cannot turn the scenario into a value tree: {e}"))
}

/// Parse `a.b[2].c` into segments.
pub fn parse_path(key: &str) -> Result<Vec<PathSegment>, String> {
    let mut out = Vec::new();
    if key.trim().is_empty() {
        return Err("the key is empty".to_owned());
    }
    for part in key.split('.') {
        let (name, mut rest) = match part.find('[') {
            Some(i) => (&part[..i], &part[i..]),
            None => (part, ""),
        };
        if name.is_empty() || name.contains(']') || name.chars().any(char::is_whitespace) {
            return Err(format!("`{part}` is not a key name"));
        }
        out.push(PathSegment::Key(name.to_owned()));
        while !rest.is_empty() {
            let Some(close) = rest.find(']') else {
                return Err(format!("`{part}`: `[` without `]`"));
            };
            let idx: usize = rest[1..close]
                .parse()
                .map_err(|_| format!("`{part}`: `{}` is not an array index", &rest[1..close]))?;
            out.push(PathSegment::Index(idx));
            rest = &rest[close + 1..];
            if !rest.is_empty() && !rest.starts_with('[') {
                return Err(format!("`{part}`: unexpected `{rest}` after `]`"));
            }
        }
    }
    Ok(out)
}

fn path_text(path: &[PathSegment]) -> String {
    let mut s = String::new();
    for seg in path {
        match seg {
            PathSegment::Key(k) => {
                if !s.is_empty() {
                    s.push('.');
                }
                s.push_str(k);
            }
            PathSegment::Index(i) => s.push_str(&format!("[{i}]")),
        }
    }
    s
}

fn kind(v: &Value) -> &'static str {
    match v {
        Value::String(_) => "a string",
        Value::Integer(_) => "an integer",
        Value::Float(_) => "a number",
        Value::Boolean(_) => "a boolean",
        Value::Datetime(_) => "a date-time",
        Value::Array(_) => "an array",
        Value::Table(_) => "a table",
    }
}

/// Why a path does not lead to a number: (message, help).
type PathError = (String, String);

pub(crate) fn lookup_mut<'a>(tree: &'a mut Value, path: &[PathSegment]) -> Result<&'a mut Value, PathError> {
    let mut cur = tree;
    for (depth, seg) in path.iter().enumerate() {
        let here = if depth == 0 {
            "the scenario".to_owned()
        } else {
            format!("`{}`", path_text(&path[..depth]))
        };
        cur = match (seg, cur) {
            (PathSegment::Key(k), Value::Table(t)) => {
                let keys: Vec<String> = t.keys().cloned().collect();
                match t.get_mut(k) {
                    Some(v) => v,
                    None => {
                        return Err((
                            format!("{here} has no key `{k}`"),
                            format!(
                                "the keys of {here} are: {} (defaults included; see plant/src/params.rs, fsw/src/config.rs)",
                                keys.join(", ")
                            ),
                        ))
                    }
                }
            }
            (PathSegment::Index(i), Value::Array(a)) => {
                let n = a.len();
                match a.get_mut(*i) {
                    Some(v) => v,
                    None => {
                        return Err((
                            format!("{here} has {n} elements: index {i} is out of range"),
                            if n == 0 {
                                "the array is empty: give it elements in the scenario first".to_owned()
                            } else {
                                format!("use an index from 0 to {}", n - 1)
                            },
                        ))
                    }
                }
            }
            (PathSegment::Key(k), other) => {
                return Err((
                    format!("{here} is {}, it has no key `{k}`", kind(other)),
                    "give the path of a numeric value, e.g. `plant.geometry.payload_mass_kg`".to_owned(),
                ))
            }
            (PathSegment::Index(i), other) => {
                return Err((
                    format!("{here} is {}, not an array: `[{i}]` does not apply", kind(other)),
                    "remove the index".to_owned(),
                ))
            }
        };
    }
    Ok(cur)
}

/// The number at `path` of `tree`: (value, is an integer).
pub(super) fn number_at(tree: &mut Value, path: &[PathSegment]) -> Result<(f64, bool), PathError> {
    let key = path_text(path);
    match lookup_mut(tree, path)? {
        Value::Float(f) => Ok((*f, false)),
        Value::Integer(i) => Ok((*i as f64, true)),
        Value::Array(a) => Err((
            format!("`{key}` is an array of {} elements, not a number", a.len()),
            format!("disperse one element, e.g. `{key}[0]`"),
        )),
        Value::Table(t) => Err((
            format!("`{key}` is a table, not a number"),
            format!(
                "disperse one of its keys: {}",
                t.keys().map(|k| format!("`{key}.{k}`")).collect::<Vec<_>>().join(", ")
            ),
        )),
        other => Err((
            format!("`{key}` is {} ({other}), not a number", kind(other)),
            "only numeric parameters can be dispersed".to_owned(),
        )),
    }
}
