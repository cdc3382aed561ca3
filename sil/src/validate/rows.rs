//! The rows of the table, one function per group of thesis figures, from the summaries
//! (and series) of the flights.

use super::{check, Check};
use crate::series::TurnErrorRatios;
use crate::summary::Summary;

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

/// The quantity of [`motor_checks`]' line-tension row, by which [`validate`](super::validate) finds it.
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
