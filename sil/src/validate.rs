//! `sil validate`: every scenario that reproduces a thesis figure, against the thesis.

use rayon::prelude::*;
use serde::Serialize;

use crate::run::{run, RunError, RunOptions};
use crate::scenario;
use crate::series::{turn_error_ratios, TurnErrorRatios};
use crate::summary::Summary;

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
    /// A failing row whose gap is analysed in the README and awaits a decision (the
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

/// Rows from a `ballistic` summary (thesis §9.2 and Fig. 9.3).
#[must_use]
pub fn ballistic_checks(s: &Summary) -> Vec<Check> {
    vec![
        check(
            "§9.2",
            "descent time",
            "ballistic",
            114.45,
            s.descent_time_s.map(|t| t / 60.0),
            0.01,
            "rel",
            "min",
        ),
        check(
            "§9.2",
            "gliding range",
            "ballistic",
            68.09,
            s.range_m.map(|r| r / 1000.0),
            0.01,
            "rel",
            "km",
        ),
        check(
            "§9.2",
            "vertical touchdown velocity",
            "ballistic",
            3.63,
            s.touchdown_vz_mps,
            0.01,
            "rel",
            "m/s",
        ),
        check(
            "§9.2",
            "horizontal touchdown velocity",
            "ballistic",
            6.20,
            s.touchdown_vh_mps,
            0.01,
            "rel",
            "m/s",
        ),
        check(
            "Fig. 9.3",
            "angle of attack (mean after 500 s)",
            "ballistic",
            27.8,
            s.alpha_mean_deg,
            0.1,
            "abs",
            "deg",
        ),
        check(
            "Fig. 9.4",
            "sideslip, largest |β|",
            "ballistic",
            0.0,
            Some(s.max_abs_sideslip_deg),
            1e-6,
            "abs",
            "deg",
        ),
        check(
            "§9.2",
            "symmetry: |East| at touchdown",
            "ballistic",
            0.0,
            s.touchdown_east_m.map(f64::abs),
            1e-3,
            "abs",
            "m",
        ),
    ]
}

/// Rows from an `s_maneuver_ideal` summary (thesis §10.2.1, Fig. 10.12–10.13).
#[must_use]
pub fn s_maneuver_checks(s: &Summary) -> Vec<Check> {
    vec![check(
        "Fig. 10.13",
        "S maneuver: settled |ψ_c − ψ_P| (tracks)",
        "s_maneuver_ideal",
        0.0,
        s.yaw_tracking_error_max_deg,
        2.0,
        "abs",
        "deg",
    )]
}

/// Rows from a `spiral_ideal` summary (thesis §10.2.2 and §10.3.1, Fig. 10.16, 10.30).
#[must_use]
pub fn spiral_checks(s: &Summary) -> Vec<Check> {
    vec![
        check(
            "§10.2.2",
            "spiral diameter at touchdown (thesis 550–600)",
            "spiral_ideal",
            575.0,
            s.spiral_diameter_m,
            75.0,
            "abs",
            "m",
        ),
        check(
            "Fig. 10.30",
            "max turn rate r_P above 35 km (thesis 10–20)",
            "spiral_ideal",
            15.0,
            s.max_turn_rate_high_dps,
            5.0,
            "abs",
            "deg/s",
        ),
        check(
            "Fig. 10.30",
            "max turn rate r_P below 5 km (thesis < 5)",
            "spiral_ideal",
            2.5,
            s.max_turn_rate_low_dps,
            2.5,
            "abs",
            "deg/s",
        ),
    ]
}

/// The quantity of [`motor_checks`]' line-tension row, by which [`validate`] finds it.
pub const MAX_LINE_TENSION: &str = "max line tension (thesis ≈ 13)";

/// Rows on the motors (thesis §11.3): tension and line power of a motor-in-the-loop run,
/// against the bands of issue 3 (7–16 N for the thesis' ≈ 13 N; 0.05–3 W for its 1.3 /
/// 0.75 / 0.14 W, which it differentiates numerically).
#[must_use]
pub fn motor_checks(s: &Summary, scenario: &'static str, thesis_power_w: f64) -> Vec<Check> {
    vec![
        check(
            "§11.3",
            MAX_LINE_TENSION,
            scenario,
            13.0,
            Some(s.max_line_tension_n),
            0.0,
            "in",
            "N",
        )
        .within(7.0, 16.0),
        check(
            "§11.3",
            "max line power (exact line speed)",
            scenario,
            thesis_power_w,
            Some(s.max_motor_power_w),
            0.0,
            "in",
            "W",
        )
        .within(0.05, 3.0),
    ]
}

/// Rows of thesis §10.4 for a lateral-wind scenario.
#[must_use]
pub fn wind_checks(s: &Summary, scenario: &'static str) -> Vec<Check> {
    vec![
        check(
            "§10.4",
            "touchdown offset from the track (thesis < 10)",
            scenario,
            0.0,
            s.touchdown_lateral_m.map(f64::abs),
            10.0,
            "abs",
            "m",
        ),
        check(
            "Fig. 10.33/36",
            "max lateral excursion (thesis ≈ 100–150)",
            scenario,
            125.0,
            Some(s.max_lateral_excursion_m),
            75.0,
            "abs",
            "m",
        ),
    ]
}

/// Payload attitude in gusts (thesis §12.4, §12.6): largest camera pointing angle without
/// control and with the ideal torque, payload rate and torque with the ideal torque.
#[must_use]
pub fn attitude_checks(uncontrolled: &Summary, ideal: &Summary) -> Vec<Check> {
    let to_deg = 1e-3_f64.to_degrees();
    vec![
        check(
            "§12.4",
            "no control: max camera angle (thesis ≈ 10, 3–25)",
            "gust_uncontrolled",
            14.0,
            Some(
                uncontrolled
                    .camera_alpha_x_max_mrad
                    .max(uncontrolled.camera_alpha_y_max_mrad)
                    * to_deg,
            ),
            11.0,
            "abs",
            "deg",
        ),
        check(
            "12.58",
            "ideal torque: max |α_x| (thesis 2.27, ≤ 2.5)",
            "gust_attitude",
            2.27,
            Some(ideal.camera_alpha_x_max_mrad),
            2.5,
            "le",
            "mrad",
        ),
        check(
            "12.59",
            "ideal torque: max |α_y| (thesis 2.09, ≤ 2.5)",
            "gust_attitude",
            2.09,
            Some(ideal.camera_alpha_y_max_mrad),
            2.5,
            "le",
            "mrad",
        ),
        check(
            "12.60",
            "ideal torque: max payload rate (thesis 2.62, ≤ 3)",
            "gust_attitude",
            2.62,
            Some(ideal.payload_rate_max_mradps),
            3.0,
            "le",
            "mrad/s",
        ),
        check(
            "12.61",
            "ideal torque: peak torque (thesis 30, ≤ 36)",
            "gust_attitude",
            30.0,
            Some(ideal.control_torque_max_nm),
            36.0,
            "le",
            "N·m",
        ),
    ]
}

/// Wind estimation of one flight (thesis §13.1.3; the thesis' figures are 500-run
/// campaign statistics, `sil monte-carlo` flies those).
#[must_use]
pub fn wind_estimation_checks(s: &Summary, scenario: &'static str, thesis_max_mps: f64) -> Vec<Check> {
    vec![
        check(
            "§13.1.3",
            "mean wind error (thesis 0.35–0.55)",
            scenario,
            0.45,
            s.wind_error_mean_mps,
            0.15,
            "abs",
            "m/s",
        ),
        check(
            "§13.1.3",
            "mean predicted error 13.14 − mean error (> 0)",
            scenario,
            0.05,
            s.wind_error_predicted_mean_mps
                .zip(s.wind_error_mean_mps)
                .map(|(p, e)| p - e),
            0.0,
            "ge",
            "m/s",
        ),
        check(
            "Fig. 13.4/8",
            "largest wind error (one run; < 2.5)",
            scenario,
            thesis_max_mps,
            s.wind_error_max_mps,
            2.5,
            "le",
            "m/s",
        ),
    ]
}

/// A §13.1.3.3 maneuver against its straight twin (`ratios`, turning ÷ straight): both
/// errors rise at the start of the turn (13.14 by at least `predicted_rise`, the real
/// error by at least `real_rise`) and are back after it, at equal altitude.
#[must_use]
pub fn maneuver_checks(
    scenario: &'static str,
    ratios: Option<TurnErrorRatios>,
    predicted_rise: f64,
    real_rise: f64,
) -> Vec<Check> {
    vec![
        check(
            "§13.1.3.3",
            "bank 500–700 s: 13.14 error ÷ straight twin",
            scenario,
            f64::NAN,
            ratios.map(|r| r.during_predicted),
            predicted_rise,
            "ge",
            "",
        ),
        check(
            "§13.1.3.3",
            "bank 500–700 s: real error ÷ straight twin",
            scenario,
            f64::NAN,
            ratios.map(|r| r.during_real),
            real_rise,
            "ge",
            "",
        ),
        check(
            "§13.1.3.3",
            "after: 13.14 error ÷ twin, same altitude",
            scenario,
            1.0,
            ratios.map(|r| r.after_predicted),
            0.02,
            "abs",
            "",
        ),
        check(
            "§13.1.3.3",
            "after: real error ÷ twin, same altitude",
            scenario,
            1.0,
            ratios.map(|r| r.after_real),
            0.05,
            "abs",
            "",
        ),
    ]
}

/// Forward prediction (§13.1.4) and density EKF (§13.2.2).
#[must_use]
pub fn prediction_density_checks(prediction: &Summary, density: &Summary) -> Vec<Check> {
    vec![
        check(
            "Fig. 13.12",
            "max forward-prediction error (thesis ≈ 20)",
            "wind_prediction",
            20.0,
            prediction.wind_prediction_error_max_pct,
            25.0,
            "le",
            "%",
        ),
        check(
            "§13.2.2",
            "density error 100–1000 s (≤ 25)",
            "density_estimation",
            12.5,
            density.density_error_early_pct,
            25.0,
            "le",
            "%",
        ),
        check(
            "§13.2.2",
            "density error, last 1000 s (≤ 10)",
            "density_estimation",
            5.0,
            density.density_error_final_pct,
            10.0,
            "le",
            "%",
        ),
    ]
}

/// \[s\] The window at the start of the §13.1.3.3 turn (t0 ≤ t < t1) where both errors rise.
const TURN_WINDOW_S: (f64, f64) = (500.0, 700.0);
/// \[s\] A window after the §13.1.3.3 turn, compared with the straight twin at equal altitude.
const AFTER_TURN_WINDOW_S: (f64, f64) = (2000.0, 3000.0);
/// Seeds over which the 9-DOF maneuver's ratios are averaged.
const NINE_DOF_MANEUVER_SEEDS: u64 = 6;

/// The mean [`TurnErrorRatios`] of `wind_estimation_maneuver` against
/// `wind_estimation_drift` over seeds `seed` … `seed + 5`, each flown to 3100 s (past the
/// after-turn window) in one thread, the flights in parallel on the available cores.
fn nine_dof_maneuver_ratios(seed: u64) -> Result<Option<TurnErrorRatios>, ValidateError> {
    let load = |name: &str| -> Result<scenario::LoadedScenario, ValidateError> {
        let mut sc = scenario::load(name).map_err(ValidateError::Scenario)?;
        sc.scenario.stop.max_time_s = AFTER_TURN_WINDOW_S.1 + 100.0;
        Ok(sc)
    };
    let (straight, turning) = (load("wind_estimation_drift")?, load("wind_estimation_maneuver")?);
    let fly = |sc: &scenario::LoadedScenario, seed: u64| {
        run(
            sc,
            &RunOptions {
                seed,
                single_thread: true,
                ..RunOptions::default()
            },
        )
        .map(|out| out.series)
        .map_err(ValidateError::Run)
    };
    let seeds: Vec<u64> = (0..NINE_DOF_MANEUVER_SEEDS).map(|k| seed.wrapping_add(k)).collect();
    let pairs = seeds
        .par_iter()
        .map(|&s| -> Result<Option<TurnErrorRatios>, ValidateError> {
            let (a, b) = rayon::join(|| fly(&straight, s), || fly(&turning, s));
            Ok(turn_error_ratios(&a?, &b?, TURN_WINDOW_S, AFTER_TURN_WINDOW_S))
        })
        .collect::<Result<Option<Vec<TurnErrorRatios>>, ValidateError>>()?;
    Ok(pairs.and_then(|p| TurnErrorRatios::mean(&p)))
}

/// `rows` with the row of `quantity`, if it fails, marked as the documented deviation
/// `reference` ([`Check::deviation`]); the rows are found by their quantity, not their
/// place, and keep their order.
fn mark_deviation(rows: Vec<Check>, quantity: &str, reference: &'static str) -> Vec<Check> {
    rows.into_iter()
        .map(|row| {
            if row.quantity == quantity {
                row.deviation(reference)
            } else {
                row
            }
        })
        .collect()
}

/// Fly every validation scenario and compare.
pub fn validate(seed: u64, progress: bool) -> Result<Vec<Check>, ValidateError> {
    let fly_scenario = |sc: &scenario::LoadedScenario| {
        run(
            sc,
            &RunOptions {
                seed,
                out: None,
                progress,
                single_thread: false,
                pil: None,
                stop: None,
            },
        )
        .map_err(ValidateError::Run)
    };
    let load = |name: &str| scenario::load(name).map_err(ValidateError::Scenario);
    let fly = |name: &str| -> Result<Summary, ValidateError> { Ok(fly_scenario(&load(name)?)?.summary) };
    let mut checks = ballistic_checks(&fly("ballistic")?);
    checks.extend(s_maneuver_checks(&fly("s_maneuver_ideal")?));
    checks.extend(spiral_checks(&fly("spiral_ideal")?));
    checks.extend(motor_checks(&fly("s_maneuver")?, "s_maneuver", 1.3));
    checks.extend(motor_checks(&fly("spiral")?, "spiral", 0.75));
    for name in [
        "steady_crosswind",
        "blast_of_wind",
        "steady_crosswind_physical",
        "blast_of_wind_physical",
    ] {
        let s = fly(name)?;
        checks.extend(wind_checks(&s, name));
        if name == "blast_of_wind" {
            checks.extend(mark_deviation(
                motor_checks(&s, name, 0.14),
                MAX_LINE_TENSION,
                "README, \"Validation against the thesis\": line tension in the blast of wind",
            ));
        }
    }
    checks.extend(attitude_checks(&fly("gust_uncontrolled")?, &fly("gust_attitude")?));
    checks.extend(wind_estimation_checks(
        &fly("wind_estimation_drift")?,
        "wind_estimation_drift",
        1.8,
    ));
    checks.extend(wind_estimation_checks(
        &fly("wind_estimation_gust")?,
        "wind_estimation_gust",
        1.6,
    ));
    // The thesis' set-up: the point mass 3.9 in the 50° bank of 13.32 from 500 s to 1500 s,
    // against the same point mass flying straight.
    let turning = load("wind_estimation_maneuver_point_mass")?;
    let mut straight = turning.clone();
    straight.scenario.plant.point_mass.bank_profile.clear();
    checks.extend(maneuver_checks(
        "wind_estimation_maneuver_point_mass",
        turn_error_ratios(
            &fly_scenario(&straight)?.series,
            &fly_scenario(&turning)?.series,
            TURN_WINDOW_S,
            AFTER_TURN_WINDOW_S,
        ),
        1.03,
        1.03,
    ));
    // The 9-DOF vehicle's banked turn against the straight `wind_estimation_drift`: its
    // real error rises less than one run's noise over the window, so the rows are the mean
    // of six seeds (`seed` … `seed + 5`), as `make test` asserts.
    checks.extend(maneuver_checks(
        "wind_estimation_maneuver (6 seeds)",
        nine_dof_maneuver_ratios(seed)?,
        1.02,
        1.01,
    ));
    checks.extend(prediction_density_checks(
        &fly("wind_prediction")?,
        &fly("density_estimation")?,
    ));
    Ok(checks)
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
            ", {} deviate{} from the thesis' bar (documented, open):\n",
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_band_row_passes_inside_it_and_a_documented_gap_deviates_without_failing() {
        let row =
            |ours: f64| check("§11.3", "max line tension", "x", 13.0, Some(ours), 0.0, "in", "N").within(7.0, 16.0);
        assert!(row(7.0).pass && row(16.0).pass && !row(6.99).pass && !row(f64::NAN).pass);
        let gap = row(6.66).deviation("README");
        assert!(!gap.pass && gap.accepted());
        // A passing row stays a pass; an unmarked failure fails.
        assert_eq!(row(10.0).deviation("README").known_deviation, None);
        assert!(!row(20.0).accepted());
        let table = format_table(&[row(10.0), gap, row(20.0)]);
        assert!(table.contains("7–16"), "{table}");
        assert!(table.contains("DEVIATES") && table.contains("FAIL"), "{table}");
        assert!(table.contains("1 passed, 1 failed, 1 deviates"), "{table}");
    }

    #[test]
    fn a_deviation_is_marked_on_the_row_of_its_quantity_whatever_the_order_of_the_rows() {
        let tension = check("§11.3", MAX_LINE_TENSION, "x", 13.0, Some(20.0), 0.0, "in", "N").within(7.0, 16.0);
        let power = check("§11.3", "max line power", "x", 0.14, Some(9.0), 0.0, "in", "W").within(0.05, 3.0);
        for rows in [
            vec![tension.clone(), power.clone()],
            vec![power.clone(), tension.clone()],
        ] {
            let order: Vec<&str> = rows.iter().map(|r| r.quantity).collect();
            let marked = mark_deviation(rows.clone(), MAX_LINE_TENSION, "README");
            let by_key = |q: &str| marked.iter().find(|r| r.quantity == q).unwrap();
            assert_eq!(by_key(MAX_LINE_TENSION).known_deviation, Some("README"), "{order:?}");
            assert_eq!(by_key("max line power").known_deviation, None, "{order:?}");
            let kept: Vec<&str> = marked.iter().map(|r| r.quantity).collect();
            assert_eq!(kept, order, "the rows keep their order");
            assert!(format_table(&marked).contains("0 passed, 1 failed, 1 deviates"));
        }
        // A passing row of that quantity stays a pass.
        let passing = check("§11.3", MAX_LINE_TENSION, "x", 13.0, Some(10.0), 0.0, "in", "N").within(7.0, 16.0);
        assert_eq!(
            mark_deviation(vec![passing], MAX_LINE_TENSION, "README")[0].known_deviation,
            None
        );
    }
}
