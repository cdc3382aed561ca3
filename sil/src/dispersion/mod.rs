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
//! [`Scenario`](crate::scenario::Scenario) serialised back to TOML), so any numeric parameter can be dispersed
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
//!
//! Faults (issue 22, docs/faults.md): a `[[fault]]` table's numbers disperse like any key
//! (`key = "fault[0].start_s"`), and
//!
//! ```toml
//! [[dispersion]]
//! key = "fault"
//! distribution = "one_of"     # one [[fault]] table per run, uniformly: ⌊n·u⌋
//! ```
//!
//! keeps one of the scenario's `[[fault]]` tables per run (drawn after the numeric
//! dispersions of the tables, which refer to them by their index in the file); the run's
//! drawn value is the index kept, its nominal value the number of tables. `sil run` flies
//! every table.

use serde::{Deserialize, Serialize};

mod draw;
mod path;
mod resolve;
#[cfg(test)]
mod tests;

pub use draw::{disperse, draw, rng_for_run, sample};
pub(crate) use path::lookup_mut;
pub use path::{nominal_tree, parse_path};
pub use resolve::resolve_all;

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
    /// `key = "fault"` only: one of the scenario's `[[fault]]` tables flies per run, each
    /// with the same probability (the others are removed for that run).
    OneOf,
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
    /// One index of `0..n`, each with probability 1/n.
    OneOf {
        /// How many to choose from (≥ 1).
        n: usize,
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
