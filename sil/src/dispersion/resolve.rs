//! Resolving the `[[dispersion]]` entries: each key to its nominal value, each law complete.

use toml::Value;

use crate::scenario::Scenario;

use super::path::number_at;
use super::{
    nominal_tree, parse_path, Dispersion, DispersionError, Distribution, Law, PathSegment, Resolved, MIN_TRUNCATE_SIGMA,
};

/// Check one entry against the nominal tree and turn it into a [`Resolved`].
fn resolve(index: usize, d: &Dispersion, tree: &mut Value, fault_count: usize) -> Result<Resolved, DispersionError> {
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
    let is_fault_choice = path == [PathSegment::Key("fault".to_owned())];
    if d.distribution == Distribution::OneOf || is_fault_choice {
        return resolve_fault_choice(d, &path, fault_count, fail);
    }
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
        Distribution::OneOf => return resolve_fault_choice(d, &path, fault_count, fail),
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

/// `distribution = "one_of"` on `key = "fault"`: one `[[fault]]` table per run.
fn resolve_fault_choice(
    d: &Dispersion,
    path: &[PathSegment],
    fault_count: usize,
    fail: impl Fn(&'static str, String, String) -> DispersionError,
) -> Result<Resolved, DispersionError> {
    if d.distribution != Distribution::OneOf {
        return Err(fail(
            "distribution",
            "`fault` (the list of [[fault]] tables) is not a number".to_owned(),
            "use `distribution = \"one_of\"` to fly one of the tables per run, or disperse a number of one, e.g. `fault[0].start_s`".to_owned(),
        ));
    }
    if path != [PathSegment::Key("fault".to_owned())] {
        return Err(fail(
            "key",
            format!("`one_of` chooses among the [[fault]] tables, not `{}`", d.key),
            "write `key = \"fault\"`".to_owned(),
        ));
    }
    let extra = [
        ("sigma", d.sigma.is_some()),
        ("sigma_pct", d.sigma_pct.is_some()),
        ("truncate_sigma", d.truncate_sigma.is_some()),
        ("min", d.min.is_some()),
        ("max", d.max.is_some()),
        ("half_width_pct", d.half_width_pct.is_some()),
    ];
    if let Some((field, _)) = extra.iter().find(|(_, present)| *present) {
        return Err(fail(
            field,
            format!("`{field}` does not apply to a one_of distribution"),
            format!("remove `{field}`; `one_of` takes no parameter"),
        ));
    }
    if fault_count == 0 {
        return Err(fail(
            "key",
            "the scenario has no [[fault]] table to choose from".to_owned(),
            "add the [[fault]] tables the campaign chooses among".to_owned(),
        ));
    }
    Ok(Resolved {
        key: d.key.clone(),
        path: path.to_vec(),
        nominal: fault_count as f64,
        integer: true,
        law: Law::OneOf { n: fault_count },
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
        let r = resolve(i, d, &mut tree, scenario.fault.len())?;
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
