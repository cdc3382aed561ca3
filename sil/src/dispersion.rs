//! Monte Carlo dispersions: the scenario's `[[dispersion]]` array of tables.
//!
//! ```toml
//! [[dispersion]]
//! key = "plant.geometry.payload_mass_kg"   # dotted path into the scenario, defaults filled in
//! distribution = "normal"                  # centred on the nominal value
//! sigma_pct = 2.0                          # or `sigma` (absolute, in the key's unit)
//! truncate_sigma = 3.0                     # optional: redraw beyond ±3σ
//!
//! [[dispersion]]
//! key = "initial.velocity_ned_mps[0]"      # one element of an array
//! distribution = "uniform"
//! min = 9.0                                # absolute bounds, or
//! max = 11.0                               # `half_width_pct = 10.0` around the nominal value
//! ```
//!
//! A key is a path into the scenario's value tree *with every default filled in* (the
//! [`Scenario`] serialised back to TOML), so any numeric parameter can be dispersed
//! whether or not the file sets it; `name[i]` picks an array element. Integer targets are
//! rounded to the nearest integer. `sil run` flies the nominal values and only checks the
//! dispersions ([`resolve_all`], called by the scenario loader, so that a misspelled key
//! or a non-numeric target is an error at its line).
//!
//! Draws: one ChaCha8 generator per run, `seed_from_u64(run_seed)` on the dedicated stream
//! [`DISPERSION_STREAM`] (the plant's noise sources use streams 1–5 of the same seed, in
//! their own generators, so dispersing never changes the noise), one draw per dispersion
//! in declaration order. Normal: Marsaglia's polar method (only `sqrt` and `libm::log`,
//! so the draws are the same on every platform), rejection beyond `truncate_sigma`.
//! Uniform: `min + (max − min)·u`, u = 53 random bits / 2⁵³.

use rand_chacha::rand_core::{RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use toml::Value;

use crate::scenario::{LoadedScenario, Scenario};

/// ChaCha8 stream of the dispersion draws ("mcdisp" + 1); the plant's noise uses 1–5.
pub const DISPERSION_STREAM: u64 = 0x6d63_6469_7370_0001;

/// Smallest allowed `truncate_sigma` (acceptance ≥ 8 % for the rejection sampler).
pub const MIN_TRUNCATE_SIGMA: f64 = 0.1;

/// Distribution of a dispersed value.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Distribution {
    /// Gaussian centred on the nominal value: `sigma` or `sigma_pct`, optional `truncate_sigma`.
    Normal,
    /// Uniform: `min` and `max`, or `half_width_pct` around the nominal value.
    Uniform,
}

/// One `[[dispersion]]` table as written in the file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Dispersion {
    /// Dotted path of the dispersed value, e.g. `plant.geometry.payload_mass_kg`,
    /// `initial.velocity_ned_mps[0]`.
    pub key: String,
    /// `normal` or `uniform`.
    pub distribution: Distribution,
    /// Normal: standard deviation in the key's unit, ≥ 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sigma: Option<f64>,
    /// Normal: standard deviation in % of |nominal|, ≥ 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sigma_pct: Option<f64>,
    /// Normal: redraw values farther than this many σ from the nominal, ≥ 0.1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub truncate_sigma: Option<f64>,
    /// Uniform: lower bound (with `max`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min: Option<f64>,
    /// Uniform: upper bound (with `min`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max: Option<f64>,
    /// Uniform: half width in % of |nominal|, ≥ 0 (instead of `min`/`max`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub half_width_pct: Option<f64>,
}

/// A sampling law in absolute units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Law {
    /// Gaussian.
    Normal {
        /// Mean (the nominal value).
        mean: f64,
        /// Standard deviation.
        sigma: f64,
        /// Redraw beyond this many σ.
        truncate_sigma: Option<f64>,
    },
    /// Uniform on [min, max].
    Uniform {
        /// Lower bound.
        min: f64,
        /// Upper bound.
        max: f64,
    },
}

/// One step of a key path.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum PathSegment {
    /// A table key.
    Key(String),
    /// An array element.
    Index(usize),
}

/// A checked dispersion: where it goes, its nominal value and its law.
#[derive(Debug, Clone, PartialEq)]
pub struct Resolved {
    /// The key as written.
    pub key: String,
    /// The parsed path.
    pub path: Vec<PathSegment>,
    /// The nominal value (the scenario's, default included).
    pub nominal: f64,
    /// The target is an integer (draws are rounded).
    pub integer: bool,
    /// The law.
    pub law: Law,
}

/// A bad `[[dispersion]]` entry.
#[derive(Debug, Clone, PartialEq)]
pub struct DispersionError {
    /// Index in the `[[dispersion]]` array.
    pub index: usize,
    /// The field of the entry at fault (`key`, `sigma`, …), to place the error.
    pub field: &'static str,
    /// The key of the entry.
    pub key: String,
    /// What is wrong.
    pub message: String,
    /// How to fix it.
    pub help: String,
}

/// One drawn value of a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DrawnValue {
    /// The dispersion's key.
    pub key: String,
    /// The nominal value.
    pub nominal: f64,
    /// The value flown (as the scenario holds it after deserialisation: an f32 parameter
    /// is rounded to f32; an integer to an integer).
    pub value: f64,
}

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
fn number_at(tree: &mut Value, path: &[PathSegment]) -> Result<(f64, bool), PathError> {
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

/// Check one entry against the nominal tree and turn it into a [`Resolved`].
fn resolve(index: usize, d: &Dispersion, tree: &mut Value) -> Result<Resolved, DispersionError> {
    let fail = |field: &'static str, message: String, help: String| DispersionError {
        index,
        field,
        key: d.key.clone(),
        message,
        help,
    };
    let path = parse_path(&d.key).map_err(|m| {
        fail(
            "key",
            format!("`{}` is not a dotted key path: {m}", d.key),
            "write the key as in the scenario file, e.g. `plant.geometry.payload_mass_kg` or `initial.velocity_ned_mps[0]`"
                .to_owned(),
        )
    })?;
    if matches!(path.first(), Some(PathSegment::Key(k)) if k == "dispersion") {
        return Err(fail(
            "key",
            "a dispersion cannot disperse the `[[dispersion]]` table".to_owned(),
            "name a key under [initial], [plant], [fsw] or [stop]".to_owned(),
        ));
    }
    let (nominal, integer) = number_at(tree, &path).map_err(|(m, h)| fail("key", m, h))?;
    let given = |name: &'static str, v: Option<f64>| -> Result<Option<f64>, DispersionError> {
        match v {
            Some(x) if !x.is_finite() => Err(fail(
                name,
                format!("`{name}` = {x} is not finite"),
                "give a finite number".to_owned(),
            )),
            other => Ok(other),
        }
    };
    let sigma = given("sigma", d.sigma)?;
    let sigma_pct = given("sigma_pct", d.sigma_pct)?;
    let truncate = given("truncate_sigma", d.truncate_sigma)?;
    let min = given("min", d.min)?;
    let max = given("max", d.max)?;
    let half_pct = given("half_width_pct", d.half_width_pct)?;
    let not_for = |field: &'static str, present: bool, dist: &str, use_: &str| {
        if present {
            Err(fail(
                field,
                format!("`{field}` does not apply to a {dist} distribution"),
                format!("remove `{field}`; a {dist} dispersion takes {use_}"),
            ))
        } else {
            Ok(())
        }
    };
    let non_negative = |field: &'static str, v: f64| {
        if v < 0.0 {
            Err(fail(
                field,
                format!("`{field}` = {v} is negative"),
                format!("give `{field}` ≥ 0"),
            ))
        } else {
            Ok(v)
        }
    };
    let law = match d.distribution {
        Distribution::Normal => {
            const USE: &str = "`sigma` or `sigma_pct`, and optionally `truncate_sigma`";
            not_for("min", min.is_some(), "normal", USE)?;
            not_for("max", max.is_some(), "normal", USE)?;
            not_for("half_width_pct", half_pct.is_some(), "normal", USE)?;
            let sigma = match (sigma, sigma_pct) {
                (Some(s), None) => non_negative("sigma", s)?,
                (None, Some(p)) => {
                    let p = non_negative("sigma_pct", p)?;
                    if nominal == 0.0 && p > 0.0 {
                        return Err(fail(
                            "sigma_pct",
                            format!("the nominal value of `{}` is 0, so `sigma_pct` would give σ = 0", d.key),
                            "give an absolute `sigma` instead".to_owned(),
                        ));
                    }
                    nominal.abs() * p / 100.0
                }
                (Some(_), Some(_)) => {
                    return Err(fail(
                        "sigma_pct",
                        "both `sigma` and `sigma_pct` are given".to_owned(),
                        "keep one of them".to_owned(),
                    ))
                }
                (None, None) => {
                    return Err(fail(
                        "distribution",
                        "a normal dispersion needs `sigma` or `sigma_pct`".to_owned(),
                        format!(
                            "add e.g. `sigma = {}` (absolute) or `sigma_pct = 1.0`",
                            (nominal.abs() * 0.01).max(1e-3)
                        ),
                    ))
                }
            };
            if let Some(t) = truncate {
                if t < MIN_TRUNCATE_SIGMA {
                    return Err(fail(
                        "truncate_sigma",
                        format!("`truncate_sigma` = {t} is below {MIN_TRUNCATE_SIGMA}"),
                        format!("give `truncate_sigma` ≥ {MIN_TRUNCATE_SIGMA} (e.g. 3.0), or remove it"),
                    ));
                }
            }
            Law::Normal {
                mean: nominal,
                sigma,
                truncate_sigma: truncate,
            }
        }
        Distribution::Uniform => {
            const USE: &str = "`min` and `max`, or `half_width_pct`";
            not_for("sigma", sigma.is_some(), "uniform", USE)?;
            not_for("sigma_pct", sigma_pct.is_some(), "uniform", USE)?;
            not_for("truncate_sigma", truncate.is_some(), "uniform", USE)?;
            match (min, max, half_pct) {
                (Some(lo), Some(hi), None) => {
                    if lo > hi {
                        return Err(fail(
                            "min",
                            format!("`min` = {lo} is above `max` = {hi}"),
                            "give min ≤ max".to_owned(),
                        ));
                    }
                    Law::Uniform { min: lo, max: hi }
                }
                (None, None, Some(p)) => {
                    let p = non_negative("half_width_pct", p)?;
                    let h = nominal.abs() * p / 100.0;
                    Law::Uniform {
                        min: nominal - h,
                        max: nominal + h,
                    }
                }
                (_, _, Some(_)) => {
                    return Err(fail(
                        "half_width_pct",
                        "`half_width_pct` and `min`/`max` are both given".to_owned(),
                        "keep either `half_width_pct` or `min` and `max`".to_owned(),
                    ))
                }
                (Some(_), None, None) | (None, Some(_), None) => {
                    return Err(fail(
                        if min.is_some() { "min" } else { "max" },
                        "a uniform dispersion needs both `min` and `max`".to_owned(),
                        "add the missing bound, or use `half_width_pct`".to_owned(),
                    ))
                }
                (None, None, None) => {
                    return Err(fail(
                        "distribution",
                        "a uniform dispersion needs `min` and `max`, or `half_width_pct`".to_owned(),
                        format!("add e.g. `min = {}` and `max = {}`", nominal * 0.9, nominal * 1.1),
                    ))
                }
            }
        }
    };
    Ok(Resolved {
        key: d.key.clone(),
        path,
        nominal,
        integer,
        law,
    })
}

/// Check every `[[dispersion]]` entry of `scenario` (keys exist and are numeric, laws are
/// complete and valid, no key twice) and resolve them, in declaration order.
pub fn resolve_all(scenario: &Scenario) -> Result<Vec<Resolved>, DispersionError> {
    if scenario.dispersion.is_empty() {
        return Ok(Vec::new());
    }
    let mut tree = nominal_tree(scenario).map_err(|message| DispersionError {
        index: 0,
        field: "key",
        key: scenario.dispersion[0].key.clone(),
        message,
        help: "this is a bug of the harness: please report it with the scenario file".to_owned(),
    })?;
    let mut out: Vec<Resolved> = Vec::with_capacity(scenario.dispersion.len());
    for (i, d) in scenario.dispersion.iter().enumerate() {
        let r = resolve(i, d, &mut tree)?;
        if let Some(j) = out.iter().position(|o| o.path == r.path) {
            return Err(DispersionError {
                index: i,
                field: "key",
                key: d.key.clone(),
                message: format!("`{}` is dispersed twice (also by dispersion #{})", d.key, j + 1),
                help: "keep one `[[dispersion]]` entry per key".to_owned(),
            });
        }
        out.push(r);
    }
    Ok(out)
}

/// The generator of run `run_seed`'s dispersion draws.
#[must_use]
pub fn rng_for_run(run_seed: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(run_seed);
    rng.set_stream(DISPERSION_STREAM);
    rng
}

/// Uniform in [0, 1): 53 random bits.
fn unit(rng: &mut ChaCha8Rng) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// A standard normal deviate: Marsaglia's polar method (first of the pair).
fn standard_normal(rng: &mut ChaCha8Rng) -> f64 {
    loop {
        let u = 2.0 * unit(rng) - 1.0;
        let v = 2.0 * unit(rng) - 1.0;
        let s = u * u + v * v;
        if s > 0.0 && s < 1.0 {
            return u * (-2.0 * libm::log(s) / s).sqrt();
        }
    }
}

/// One draw of `law`.
pub fn sample(law: &Law, rng: &mut ChaCha8Rng) -> f64 {
    match *law {
        Law::Normal {
            mean,
            sigma,
            truncate_sigma,
        } => {
            let z = loop {
                let z = standard_normal(rng);
                if truncate_sigma.is_none_or(|t| z.abs() <= t) {
                    break z;
                }
            };
            mean + sigma * z
        }
        Law::Uniform { min, max } => min + (max - min) * unit(rng),
    }
}

/// Draw run `run_seed`'s values of `resolved`, in order (integers rounded).
#[must_use]
pub fn draw(resolved: &[Resolved], run_seed: u64) -> Vec<f64> {
    let mut rng = rng_for_run(run_seed);
    resolved
        .iter()
        .map(|r| {
            let x = sample(&r.law, &mut rng);
            if r.integer {
                x.round()
            } else {
                x
            }
        })
        .collect()
}

/// The scenario of run `run_seed`: the nominal tree with the drawn values put in,
/// deserialised and validated. Returns the drawn values (flown values when it succeeds)
/// and the scenario, or the drawn values and why the dispersed scenario is invalid.
pub fn disperse(
    loaded: &LoadedScenario,
    resolved: &[Resolved],
    run_seed: u64,
) -> (Vec<DrawnValue>, Result<LoadedScenario, String>) {
    let values = draw(resolved, run_seed);
    let mut drawn: Vec<DrawnValue> = resolved
        .iter()
        .zip(&values)
        .map(|(r, &value)| DrawnValue {
            key: r.key.clone(),
            nominal: r.nominal,
            value,
        })
        .collect();
    if resolved.is_empty() {
        return (drawn, Ok(loaded.clone()));
    }
    let result = (|| {
        let mut tree = nominal_tree(&loaded.scenario)?;
        for (r, &x) in resolved.iter().zip(&values) {
            let slot = lookup_mut(&mut tree, &r.path).map_err(|(m, _)| m)?;
            *slot = if r.integer {
                Value::Integer(x as i64)
            } else {
                Value::Float(x)
            };
        }
        let mut scenario: Scenario = tree
            .try_into()
            .map_err(|e: toml::de::Error| format!("the dispersed scenario does not fit the schema: {}", e.message()))?;
        scenario.validate().map_err(|v| {
            format!("the dispersed scenario is invalid: {v} (narrow the dispersion, e.g. with `truncate_sigma`)")
        })?;
        // The values as flown (an f32 parameter is rounded to f32).
        let mut flown = nominal_tree(&scenario)?;
        for (d, r) in drawn.iter_mut().zip(resolved) {
            d.value = number_at(&mut flown, &r.path).map_err(|(m, _)| m)?.0;
        }
        scenario.dispersion.clone_from(&loaded.scenario.dispersion);
        Ok(LoadedScenario {
            scenario,
            origin: loaded.origin.clone(),
            source: loaded.source.clone(),
        })
    })();
    (drawn, result)
}

#[cfg(test)]
mod unit_tests {
    use super::*;

    #[test]
    fn paths_parse() {
        assert_eq!(
            parse_path("initial.velocity_ned_mps[2]").unwrap(),
            vec![
                PathSegment::Key("initial".into()),
                PathSegment::Key("velocity_ned_mps".into()),
                PathSegment::Index(2)
            ]
        );
        assert!(parse_path("a..b").is_err());
        assert!(parse_path("a[x]").is_err());
        assert!(parse_path("a[1").is_err());
        assert!(parse_path("").is_err());
    }

    #[test]
    fn every_builtin_round_trips_through_its_value_tree() {
        for (name, _) in crate::scenario::builtins() {
            let loaded = crate::scenario::load(name).unwrap();
            let tree = nominal_tree(&loaded.scenario).unwrap();
            let back: Scenario = tree.try_into().unwrap();
            // The tree leaves the dispersions out (it is what each run flies).
            let nominal = Scenario {
                dispersion: Vec::new(),
                ..loaded.scenario.clone()
            };
            assert_eq!(back, nominal, "{name}");
        }
    }

    #[test]
    fn standard_normal_has_unit_moments() {
        let mut rng = rng_for_run(1);
        let n = 20_000;
        let xs: Vec<f64> = (0..n).map(|_| standard_normal(&mut rng)).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
        assert!(mean.abs() < 0.03, "{mean}");
        assert!((var.sqrt() - 1.0).abs() < 0.02, "{var}");
    }
}
