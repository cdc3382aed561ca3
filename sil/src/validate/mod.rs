//! `sil validate`: every scenario that reproduces a thesis figure, against the thesis.

use serde::Serialize;

use crate::run::RunError;
use crate::scenario;

mod flights;
mod rows;
#[cfg(test)]
mod tests;

pub use flights::validate;
pub use rows::{
    attitude_checks, ballistic_checks, maneuver_checks, motor_checks, prediction_density_checks, s_maneuver_checks,
    spiral_checks, wind_checks, wind_estimation_checks, MAX_LINE_TENSION,
};

/// One line of the validation table.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Check {
    /// Figure, table or section of the thesis.
    pub figure: &'static str,
    /// What is compared.
    pub quantity: &'static str,
    /// Scenario flown.
    pub scenario: &'static str,
    /// Thesis value (NaN where the thesis gives a direction, not a number: the quantity
    /// and the bar say which).
    pub thesis: f64,
    /// Our value (NaN when the run did not produce it).
    pub ours: f64,
    /// Allowed deviation, in `unit`s of `tolerance_kind`.
    pub tolerance: f64,
    /// `"rel"` (fraction of the thesis value), `"abs"` (same unit as the value), a
    /// one-sided bar: `"le"` (ours ≤ `tolerance`) or `"ge"` (ours ≥ `tolerance`), or a
    /// band `"in"` (`tolerance` ≤ ours ≤ `tolerance_high`).
    pub tolerance_kind: &'static str,
    /// Upper end of an `"in"` band (NaN for the other kinds).
    pub tolerance_high: f64,
    /// Unit of the values.
    pub unit: &'static str,
    /// Within tolerance.
    pub pass: bool,
    /// A failing row whose gap is analysed in the README and accepted by the owner as a documented deviation (the
    /// reference to read); it is reported as `DEVIATES` and does not fail the exit status.
    pub known_deviation: Option<&'static str>,
}

impl Check {
    /// A band row: `lo` ≤ ours ≤ `hi`.
    #[must_use]
    fn within(mut self, lo: f64, hi: f64) -> Self {
        self.tolerance_kind = "in";
        self.tolerance = lo;
        self.tolerance_high = hi;
        self.pass = (lo..=hi).contains(&self.ours);
        self
    }

    /// Mark a failing row as the documented deviation `reference`.
    #[must_use]
    fn deviation(mut self, reference: &'static str) -> Self {
        if !self.pass {
            self.known_deviation = Some(reference);
        }
        self
    }

    /// Passes, or is a documented deviation.
    #[must_use]
    pub fn accepted(&self) -> bool {
        self.pass || self.known_deviation.is_some()
    }
}

#[allow(clippy::too_many_arguments)] // one row of the table, named at each call
fn check(
    figure: &'static str,
    quantity: &'static str,
    scenario: &'static str,
    thesis: f64,
    ours: Option<f64>,
    tolerance: f64,
    tolerance_kind: &'static str,
    unit: &'static str,
) -> Check {
    let ours = ours.unwrap_or(f64::NAN);
    let dev = (ours - thesis).abs();
    let pass = match tolerance_kind {
        "rel" => dev <= tolerance * thesis.abs(),
        "le" => ours <= tolerance,
        "ge" => ours >= tolerance,
        _ => dev <= tolerance,
    };
    Check {
        figure,
        quantity,
        scenario,
        thesis,
        ours,
        tolerance,
        tolerance_kind,
        tolerance_high: f64::NAN,
        unit,
        pass,
        known_deviation: None,
    }
}

/// Why validation could not run.
#[derive(Debug)]
pub enum ValidateError {
    /// A built-in scenario failed to load (a packaging bug).
    Scenario(scenario::ScenarioError),
    /// A run failed.
    Run(RunError),
}

impl core::fmt::Display for ValidateError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            ValidateError::Scenario(e) => write!(f, "{e}"),
            ValidateError::Run(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for ValidateError {}

/// The table as text.
#[must_use]
pub fn format_table(checks: &[Check]) -> String {
    let mut s = String::new();
    s.push_str(&format!(
        "{:<13} {:<46} {:<35} {:>9} {:>11} {:>10} {:<5} {}\n",
        "figure", "quantity", "scenario", "thesis", "ours", "tolerance", "unit", "result"
    ));
    for c in checks {
        let tol = match c.tolerance_kind {
            "rel" => format!("±{:.1} %", c.tolerance * 100.0),
            "in" => format!("{}–{}", c.tolerance, c.tolerance_high),
            "le" => format!("≤ {}", c.tolerance),
            "ge" => format!("≥ {}", c.tolerance),
            _ => format!("±{}", c.tolerance),
        };
        // A row whose thesis reference is a direction, not a number (the quantity says it).
        let thesis = if c.thesis.is_nan() {
            "—".to_owned()
        } else {
            format!("{:.3}", c.thesis)
        };
        s.push_str(&format!(
            "{:<13} {:<46} {:<35} {:>9} {:>11.4} {:>10} {:<5} {}\n",
            c.figure,
            c.quantity,
            c.scenario,
            thesis,
            c.ours,
            tol,
            c.unit,
            match (c.pass, c.known_deviation) {
                (true, _) => "PASS",
                (false, Some(_)) => "DEVIATES",
                (false, None) => "FAIL",
            }
        ));
    }
    let passed = checks.iter().filter(|c| c.pass).count();
    let deviations: Vec<&Check> = checks
        .iter()
        .filter(|c| !c.pass && c.known_deviation.is_some())
        .collect();
    let failed = checks.len() - passed - deviations.len();
    s.push_str(&format!("{passed} passed, {failed} failed"));
    if deviations.is_empty() {
        s.push('\n');
    } else {
        s.push_str(&format!(
            ", {} deviate{} from the thesis' bar (documented, accepted):\n",
            deviations.len(),
            if deviations.len() == 1 { "s" } else { "" }
        ));
        for c in deviations {
            s.push_str(&format!(
                "  {} {} in {}: see {}\n",
                c.figure,
                c.quantity,
                c.scenario,
                c.known_deviation.unwrap_or_default()
            ));
        }
    }
    s
}
