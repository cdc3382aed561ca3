//! The what-if overrides of a replay (`--set`, `--config`) applied to the recorded scenario.

use crate::scenario::{self, LoadedScenario};

use super::replayer::ReplayOptions;
use super::ReviewError;

/// The scenario with the what-if overrides applied.
pub(super) fn apply_overrides(
    loaded: &LoadedScenario,
    options: &ReplayOptions,
) -> Result<(LoadedScenario, Vec<String>), ReviewError> {
    use crate::dispersion::{lookup_mut, nominal_tree, parse_path};
    use toml::Value;
    let mut changes = Vec::new();
    let fail = |which: &str, message: String, help: String| ReviewError::Override {
        which: which.to_owned(),
        message,
        help,
    };
    let mut tree = nominal_tree(&loaded.scenario).map_err(|m| fail("scenario", m, String::new()))?;
    let mut set_one = |which: &str, key: &str, value: Value| -> Result<(), ReviewError> {
        if !key.starts_with("fsw.") {
            return Err(fail(
                which,
                format!("`{key}` is not a flight-software parameter"),
                "a replay re-runs the flight software against the recorded plant; change `fsw.*` keys only (a plant change needs a new `sil run`)".to_owned(),
            ));
        }
        let path = parse_path(key).map_err(|m| {
            fail(
                which,
                m,
                "keys look like `fsw.guidance.yaw_rate_bandwidth_radps`".to_owned(),
            )
        })?;
        let slot = lookup_mut(&mut tree, &path).map_err(|(m, h)| fail(which, m, h))?;
        let value = match (&*slot, value) {
            (Value::Float(_), Value::Integer(i)) => Value::Float(i as f64),
            (old, new) if std::mem::discriminant(old) == std::mem::discriminant(&new) => new,
            (old, new) => {
                return Err(fail(
                    which,
                    format!("`{key}` is {}, not {}", old.type_str(), new.type_str()),
                    format!("give a value of the same type as the current one ({old})"),
                ))
            }
        };
        changes.push(format!("{key} = {value} (was {slot})"));
        *slot = value;
        Ok(())
    };
    for set in &options.sets {
        let which = format!("--set {set}");
        let Some((key, text)) = set.split_once('=') else {
            return Err(fail(
                &which,
                "no `=`".to_owned(),
                "write `--set KEY=VALUE`, e.g. `--set fsw.guidance.yaw_rate_bandwidth_radps=50`".to_owned(),
            ));
        };
        let key = key.trim();
        let text = text.trim();
        let value: Value = format!("v = {text}")
            .parse::<toml::Table>()
            .ok()
            .and_then(|mut t| t.remove("v"))
            .unwrap_or_else(|| Value::String(text.to_owned()));
        set_one(&which, key, value)?;
    }
    if let Some(file) = &options.config {
        let which = format!("--config {}", file.display());
        let text = std::fs::read_to_string(file).map_err(|e| {
            fail(
                &which,
                format!("cannot read the file: {e}"),
                "check the path".to_owned(),
            )
        })?;
        let table: toml::Table = text.parse().map_err(|e: toml::de::Error| {
            fail(
                &which,
                e.message().to_owned(),
                "the file must be TOML, e.g. `[fsw.guidance]` then `yaw_rate_bandwidth_radps = 50`".to_owned(),
            )
        })?;
        let mut leaves = Vec::new();
        flatten_toml(&Value::Table(table), String::new(), &mut leaves);
        for (key, value) in leaves {
            set_one(&which, &key, value)?;
        }
    }
    let mut scenario: scenario::Scenario = tree.try_into().map_err(|e: toml::de::Error| {
        fail(
            "what-if",
            format!("the changed scenario does not fit the schema: {}", e.message()),
            "check the key's spelling and type against the scenario reference (sil/scenarios/ballistic.toml documents every key)"
                .to_owned(),
        )
    })?;
    scenario.validate().map_err(|v| {
        fail(
            "what-if",
            format!("the changed scenario is invalid: {v}"),
            "choose a value inside the range".to_owned(),
        )
    })?;
    scenario.dispersion.clone_from(&loaded.scenario.dispersion);
    Ok((
        LoadedScenario {
            scenario,
            origin: loaded.origin.clone(),
            source: loaded.source.clone(),
        },
        changes,
    ))
}

/// Leaves of a TOML tree as (`a.b[2].c`, value); arrays of numbers are leaves.
pub(super) fn flatten_toml(v: &toml::Value, prefix: String, out: &mut Vec<(String, toml::Value)>) {
    match v {
        toml::Value::Table(t) => {
            for (k, v) in t {
                let key = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                flatten_toml(v, key, out);
            }
        }
        other => out.push((prefix, other.clone())),
    }
}
