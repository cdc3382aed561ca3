//! Scenario files: what to fly, in TOML.
//!
//! A scenario is either built in (`sil/scenarios/NAME.toml`, embedded in the binary) or a
//! path to a TOML file. Schema (every table and struct rejects unknown keys):
//!
//! ```toml
//! [scenario]                 # required: ScenarioMeta
//! name = "ballistic"         # required, non-empty
//! description = "…"          # required, one line
//! thesis_reference = "§9.2"  # optional
//! [initial]                  # plant::InitialState, every key optional (thesis defaults)
//! [plant]                    # plant::PlantParams, every key optional (thesis defaults);
//!                            # `dynamics = "point_mass"` flies the 3-DOF point mass (3.9)
//! [fsw]                      # FswSection = fsw::FswConfig, every key optional
//! [stop]                     # StopRule, every key optional
//! [[dispersion]]             # optional, repeated: Monte Carlo dispersions (crate::dispersion)
//! [[fault]]                  # optional, repeated: injected faults (plant::faults::FaultSpec)
//! ```
//!
//! [`parse`] checks the syntax, the schema (unknown keys, types), then every range
//! (`PlantParams::validate`, `InitialState::validate`, `FswConfig::validate`,
//! [`StopRule::validate`]; a landing target given by latitude/longitude is checked before
//! and converted to North/East after, see [`lat_lon_to_north_east_m`]) and finally the dispersions (keys exist and are numeric, laws
//! complete: [`crate::dispersion::resolve_all`]) and the faults ([`plant::faults::validate_all`]). Each error names the file, the 1-based
//! line and column, what is wrong and how to fix it. `sil run` flies the nominal values:
//! only `sil monte-carlo` applies the dispersions.

use std::fmt;
use std::path::PathBuf;

use plant::{InitialState, ParamError, PlantParams};
use serde::{Deserialize, Serialize};

use crate::dispersion::Dispersion;

mod error;
mod landing_target;
mod loader;
mod position;
#[cfg(test)]
mod tests;
mod validation;

pub use error::{ScenarioError, ScenarioErrorKind};
pub use landing_target::{lat_lon_to_north_east_m, north_east_to_lat_lon_deg};
pub use loader::{builtin_list, builtins, load, parse};

/// A complete scenario: what is flown, with what parameters, until when.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// The `[scenario]` table: name and description.
    #[serde(rename = "scenario")]
    pub meta: ScenarioMeta,
    /// The `[initial]` table: state at release.
    #[serde(default)]
    pub initial: InitialState,
    /// The `[plant]` table: truth-model parameters.
    #[serde(default)]
    pub plant: PlantParams,
    /// The `[fsw]` table: flight-software parameters.
    #[serde(default)]
    pub fsw: FswSection,
    /// The `[stop]` table: when the run ends.
    #[serde(default)]
    pub stop: StopRule,
    /// The `[[dispersion]]` array of tables: Monte Carlo dispersions, checked on load,
    /// applied only by `sil monte-carlo` (see [`crate::dispersion`]).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub dispersion: Vec<Dispersion>,
    /// The `[[fault]]` array of tables: injected faults (issue 22, docs/faults.md),
    /// checked on load ([`plant::faults::validate_all`]), flown by `sil run` and
    /// `sil monte-carlo` alike.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub fault: Vec<plant::faults::FaultSpec>,
}

/// The `[scenario]` table.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioMeta {
    /// Short name (built-ins: the file name without `.toml`). Required, non-empty.
    pub name: String,
    /// One-line description. Required.
    pub description: String,
    /// Section of the thesis the scenario reproduces, e.g. `§9.2`. Optional.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub thesis_reference: Option<String>,
}

/// The `[fsw]` table is the flight software's own configuration, [`fsw::FswConfig`]
/// (serde works in the `no_std` crate); keys are its field names, defaults its defaults.
pub type FswSection = fsw::FswConfig;

/// \[s\] The largest simulated-time limit: the upper bound of `[stop] max_time_s` and of
/// `sil run --max-time-s`.
pub const MAX_TIME_S_LIMIT: f64 = 1e6;

/// The `[stop]` table: when the run ends (whichever comes first).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct StopRule {
    /// \[s\] Simulated-time limit. Default 20000, range (0, 1e6].
    pub max_time_s: f64,
    /// End the run when the payload touches the ground. Default true.
    pub stop_at_touchdown: bool,
}

impl Default for StopRule {
    fn default() -> Self {
        Self {
            max_time_s: 20_000.0,
            stop_at_touchdown: true,
        }
    }
}

impl StopRule {
    /// Check the stop rule's ranges.
    pub fn validate(&self) -> Result<(), ParamError> {
        let t = self.max_time_s;
        if t > 0.0 && t <= MAX_TIME_S_LIMIT {
            Ok(())
        } else {
            Err(ParamError {
                key: "stop.max_time_s",
                expected: "(0, 1e6]",
                value: t,
            })
        }
    }
}

/// One value that breaks its rule, found by [`Scenario::validate`].
#[derive(Debug, Clone, PartialEq)]
pub struct Violation {
    /// Dotted key, as the validating crate names it (may contain `*`, e.g. `plant.aero.*`).
    pub key: String,
    /// The offending value, as text.
    pub value: String,
    /// The allowed range or rule.
    pub expected: String,
    /// The offending value as a number, when it is one (used to find it in the file).
    pub numeric_value: Option<f64>,
}

impl fmt::Display for Violation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let what = if self.numeric_value.is_some() {
            "is out of range"
        } else {
            "is invalid"
        };
        write!(f, "{} = {} {what}: expected {}", self.key, self.value, self.expected)
    }
}

impl From<ParamError> for Violation {
    fn from(e: ParamError) -> Self {
        Self {
            key: e.key.to_owned(),
            value: e.value.to_string(),
            expected: e.expected.to_owned(),
            numeric_value: Some(e.value),
        }
    }
}

/// The rule of [`is_safe_name`], as error messages state it.
pub const SAFE_NAME_RULE: &str = "a name of letters, digits, `_`, `-` and `.`, not starting with `.` (it names the campaign directory out/mc/NAME: one path component, so no `/` or spaces), e.g. \"my_scenario-2\"";

/// Whether `name` is a safe scenario name: non-empty, only ASCII letters, digits, `_`,
/// `-` and `.`, and not starting with `.`. Such a name is one path component that stays
/// inside the directory it is joined to (`out/mc/NAME`): no `/`, no `..`, not absolute.
#[must_use]
pub fn is_safe_name(name: &str) -> bool {
    !name.is_empty()
        && !name.starts_with('.')
        && name
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || matches!(b, b'_' | b'-' | b'.'))
}

/// Where a scenario came from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ScenarioOrigin {
    /// A built-in scenario, by name (`sil/scenarios/NAME.toml`).
    Builtin(&'static str),
    /// A file.
    File(PathBuf),
}

impl fmt::Display for ScenarioOrigin {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ScenarioOrigin::Builtin(name) => write!(f, "builtin:{name}"),
            ScenarioOrigin::File(path) => write!(f, "{}", path.display()),
        }
    }
}

/// A parsed and validated scenario with its origin and exact source text.
#[derive(Debug, Clone, PartialEq)]
pub struct LoadedScenario {
    /// The scenario.
    pub scenario: Scenario,
    /// Where it came from.
    pub origin: ScenarioOrigin,
    /// The exact TOML text (recorded in logs, so a run can be reproduced from its log).
    pub source: String,
}
