//! The flights of `sil validate` and the table built from them.

use rayon::prelude::*;

use super::rows::{
    attitude_checks, ballistic_checks, maneuver_checks, motor_checks, prediction_density_checks, s_maneuver_checks,
    spiral_checks, wind_checks, wind_estimation_checks, MAX_LINE_TENSION,
};
use super::{Check, ValidateError};
use crate::run::{run, RunOptions};
use crate::scenario;
use crate::series::{turn_error_ratios, TurnErrorRatios};
use crate::summary::Summary;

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
pub(super) fn mark_deviation(rows: Vec<Check>, quantity: &str, reference: &'static str) -> Vec<Check> {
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
