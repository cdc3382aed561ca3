//! [`ScenarioError`]: what is wrong with a scenario, where, and how to fix it.

use std::fmt;
use std::path::Path;

use super::Violation;

/// Why a scenario could not be loaded.
#[derive(Debug)]
pub struct ScenarioError {
    /// Where: `builtin:NAME`, the file path, or the name/path given to [`load`](super::load).
    pub origin: String,
    /// 1-based (line, column) in the source, when the error is at a place in it.
    pub position: Option<(usize, usize)>,
    /// What went wrong.
    pub kind: ScenarioErrorKind,
}

/// What went wrong loading a scenario.
#[derive(Debug)]
#[non_exhaustive]
pub enum ScenarioErrorKind {
    /// Neither a built-in name nor an existing path.
    NotFound {
        /// Names of the built-in scenarios.
        builtins: Vec<String>,
    },
    /// The file exists but could not be read.
    Io(std::io::Error),
    /// Not valid TOML.
    Syntax {
        /// The TOML parser's message.
        message: String,
    },
    /// Valid TOML that does not fit the schema: unknown key, wrong type, missing key.
    Schema {
        /// Dotted key at the error position, when known.
        key: Option<String>,
        /// The deserializer's message (lists the expected keys for an unknown one).
        message: String,
    },
    /// A value outside its range (or an invalid string).
    Value {
        /// The rule broken; `key` is made concrete (e.g. `plant.aero.cd0`) when found in the file.
        violation: Box<Violation>,
        /// The key is not in the file: the offending value is its default.
        defaulted: bool,
    },
    /// A `[[dispersion]]` entry is wrong: unknown or non-numeric key, incomplete law.
    Dispersion {
        /// Which entry (0-based `index`), its key, what is wrong and how to fix it.
        error: Box<crate::dispersion::DispersionError>,
    },
    /// A `[[fault]]` entry is wrong: a kind its component cannot have, a missing or
    /// out-of-range parameter, one it does not take.
    Fault {
        /// Which entry (0-based `index`), which field, what is wrong and how to fix it.
        error: Box<plant::faults::FaultError>,
    },
}

impl fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.origin)?;
        if let Some((line, column)) = self.position {
            write!(f, ":{line}:{column}")?;
        }
        f.write_str(": ")?;
        match &self.kind {
            ScenarioErrorKind::NotFound { builtins } => {
                write!(
                    f,
                    "no built-in scenario is named `{}` and no file was found at path `{}`",
                    self.origin, self.origin
                )?;
                if let Some(best) = closest_name(&self.origin, builtins) {
                    write!(f, "\n  = help: did you mean `{best}`?")?;
                }
                write!(
                    f,
                    "\n  = help: use a built-in scenario ({}) or the path of a scenario .toml file",
                    builtins.join(", ")
                )
            }
            ScenarioErrorKind::Io(e) => write!(
                f,
                "cannot read the scenario file: {e}\n  = help: check that the path names a readable UTF-8 TOML file"
            ),
            ScenarioErrorKind::Syntax { message } => write!(
                f,
                "TOML syntax error: {message}\n  = help: fix the TOML syntax at this position (see https://toml.io)"
            ),
            ScenarioErrorKind::Schema { key, message } => {
                if let Some(key) = key {
                    write!(f, "`{key}`: ")?;
                }
                let help = if message.starts_with("unknown field") {
                    "remove the key or correct its spelling; the keys allowed here are listed above (documented in plant/src/params.rs, fsw/src/config.rs, sil/src/scenario.rs)"
                } else if message.starts_with("invalid type") {
                    "give a value of the type expected above (numbers without quotes, strings in quotes, arrays in [ ])"
                } else if message.starts_with("invalid length") {
                    "give the number of elements expected above"
                } else if message.starts_with("unknown variant") {
                    "use one of the values listed above"
                } else if message.starts_with("missing field") {
                    "add the missing key (or table)"
                } else {
                    "see the scenario schema in sil/src/scenario.rs"
                };
                write!(f, "{message}\n  = help: {help}")
            }
            ScenarioErrorKind::Value { violation, defaulted } => {
                write!(f, "{violation}")?;
                if *defaulted {
                    write!(
                        f,
                        " (`{}` is not set in this file: this is its default value)\n  = help: set `{}` explicitly, or change the keys its rule depends on",
                        violation.key, violation.key
                    )
                } else {
                    write!(f, "\n  = help: change the value to satisfy: {}", violation.expected)
                }
            }
            ScenarioErrorKind::Dispersion { error } => write!(
                f,
                "dispersion #{} (key `{}`): {}\n  = help: {}",
                error.index + 1,
                error.key,
                error.message,
                error.help
            ),
            ScenarioErrorKind::Fault { error } => write!(
                f,
                "fault #{} (`{}`): {}\n  = help: {}",
                error.index + 1,
                error.field,
                error.message,
                error.help
            ),
        }
    }
}

impl std::error::Error for ScenarioError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match &self.kind {
            ScenarioErrorKind::Io(e) => Some(e),
            _ => None,
        }
    }
}

/// The name of `names` closest to `given` (or to its file stem, for a path such as
/// `blast_of_wnd.toml`) by edit distance, when it is close enough to be a typo: at most
/// a third of its length, and at least 1, edits away.
pub(super) fn closest_name<'a>(given: &str, names: &'a [String]) -> Option<&'a str> {
    let stem = Path::new(given).file_stem().and_then(|s| s.to_str()).unwrap_or(given);
    let mut best: Option<(usize, &str)> = None;
    for name in names {
        let d = levenshtein(given, name).min(levenshtein(stem, name));
        if best.is_none_or(|(b, _)| d < b) {
            best = Some((d, name));
        }
    }
    best.filter(|&(d, name)| d <= (name.chars().count() / 3).max(1))
        .map(|(_, name)| name)
}

/// Levenshtein distance (insertions, deletions, substitutions) between `a` and `b`, in
/// characters.
pub(super) fn levenshtein(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut diagonal = row[0];
        row[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let substitution = diagonal + usize::from(ca != *cb);
            diagonal = row[j + 1];
            row[j + 1] = substitution.min(row[j] + 1).min(diagonal + 1);
        }
    }
    row[b.len()]
}
