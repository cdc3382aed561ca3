//! Run summary: the figures a reviewer reads first (printed as JSON and stored in the log).

use serde::Serialize;

mod accumulator;
mod camera;
mod estimation;
#[cfg(test)]
mod estimation_tests;
mod landing;

pub use accumulator::{
    Accumulator, HEADING_CMD_BAND_DEG, SETTLE_TIME_S, VOLTAGE_LIMIT_FRACTION, VOLTAGE_WINDOW_S, YAW_SETTLE_S,
};
pub use camera::{AcceptedFalseDetection, CameraFold};
pub use estimation::{
    logistic_wind_mps, nees6, EstimationSample, EstimationStats, ATTITUDE_SETTLE_S, DENSITY_EARLY_WINDOW_S,
    DENSITY_FINAL_WINDOW_S, NEES_6_BOUNDS_95, PREDICTION_ERROR_FLOOR_MPS,
};
pub use landing::{reason_name, LandingFold, LandingSummary, PREDICTION_CHECK_ALTITUDE_M};

/// Summary of one run. Times in s, distances in m, velocities in m/s, angles in deg.
/// Fields that do not apply (no touchdown within the time limit) are `null`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// Scenario name.
    pub scenario: String,
    /// Seed of every random stream.
    pub seed: u64,
    /// The payload reached the ground (altitude of C = 0) before the time limit.
    pub touched_down: bool,
    /// \[s\] time from release to touchdown (interpolated instant h = 0).
    pub descent_time_s: Option<f64>,
    /// \[m\] horizontal distance from the release point to the touchdown point.
    pub range_m: Option<f64>,
    /// \[m\] North coordinate of the touchdown point.
    pub touchdown_north_m: Option<f64>,
    /// \[m\] East coordinate of the touchdown point.
    pub touchdown_east_m: Option<f64>,
    /// [m/s] vertical (down) ground velocity of C at touchdown.
    pub touchdown_vz_mps: Option<f64>,
    /// [m/s] horizontal ground speed of C at touchdown.
    pub touchdown_vh_mps: Option<f64>,
    /// \[deg\] canopy angle of attack at touchdown.
    pub touchdown_alpha_deg: Option<f64>,
    /// \[deg\] latitude of the touchdown point.
    pub touchdown_latitude_deg: Option<f64>,
    /// \[deg\] longitude of the touchdown point.
    pub touchdown_longitude_deg: Option<f64>,
    /// \[deg\] mean canopy angle of attack after the first 500 s (sampled at the truth log rate).
    pub alpha_mean_deg: Option<f64>,
    /// \[deg\] mean payload pitch angle after the first 500 s (sampled at the truth log rate).
    pub payload_pitch_mean_deg: Option<f64>,
    /// \[m\] largest |East| excursion of C during the flight.
    pub max_abs_east_m: f64,
    /// \[deg\] largest |roll| of canopy or payload during the flight.
    pub max_abs_roll_deg: f64,
    /// \[deg\] largest |yaw| of canopy or payload during the flight.
    pub max_abs_yaw_deg: f64,
    /// \[deg\] largest |sideslip| of the canopy during the flight.
    pub max_abs_sideslip_deg: f64,
    /// \[m\] largest |δa| commanded by the fsw.
    pub max_abs_delta_a_m: f64,
    /// \[s\] time during which the fsw clipped δa at ±δ_max.
    pub saturated_time_s: f64,
    /// \[m\] largest distance of C from the nominal ground track (the line through the
    /// release point along the initial ground velocity).
    pub max_lateral_excursion_m: f64,
    /// \[m\] signed distance of the touchdown point from the nominal ground track (positive
    /// to the right of the initial direction).
    pub touchdown_lateral_m: Option<f64>,
    /// \[deg\] largest |ψ_c − ψ_P| once settled: more than `YAW_SETTLE_S` after the last
    /// change of the heading command beyond `HEADING_CMD_BAND_DEG` (null without a heading
    /// law).
    pub yaw_tracking_error_max_deg: Option<f64>,
    /// \[m\] diameter of the last full turn before the end of the flight (largest distance
    /// between two points of it); null if the canopy did not turn a full circle.
    pub spiral_diameter_m: Option<f64>,
    /// [deg/s] largest |r_P| (canopy body yaw rate, as thesis Fig. 10.30) above 35 km.
    pub max_turn_rate_high_dps: Option<f64>,
    /// [deg/s] largest |r_P| below 5 km.
    pub max_turn_rate_low_dps: Option<f64>,
    /// \[N\] largest control-line tension (11.13), either line.
    pub max_line_tension_n: f64,
    /// \[W\] largest |line power| f·δ̇ (11.16, exact line speed), either motor.
    pub max_motor_power_w: f64,
    /// \[V\] largest |supply voltage| applied, either motor.
    pub max_supply_voltage_v: f64,
    /// Sign changes of the applied supply voltage, both motors, counted while settled
    /// (no heading command, or more than `YAW_SETTLE_S` after its last change beyond
    /// `HEADING_CMD_BAND_DEG`).
    pub voltage_sign_changes: u64,
    /// The most settled sign changes (both motors) inside any window of
    /// `VOLTAGE_WINDOW_S` = 100 s: the chatter bar (< 20) holds for every 100 s, not only
    /// on average over the flight.
    pub voltage_sign_changes_max_per_100s: u64,
    /// \[s\] time a supply voltage sat at its limit while settled (either motor).
    pub voltage_saturated_time_s: f64,
    /// \[s\] the most settled saturated time (either motor) inside any 100 s window.
    pub voltage_saturated_max_per_100s_s: f64,
    /// \[s\] time counted as settled for the two voltage figures.
    pub settled_time_s: f64,
    /// \[mrad\] largest |camera pointing angle α_x| (12.32) after the first 20 s.
    pub camera_alpha_x_max_mrad: f64,
    /// \[mrad\] largest |α_y| (12.33) after the first 20 s.
    pub camera_alpha_y_max_mrad: f64,
    /// [mrad/s] largest payload body rate |p|, |q| or |r| (as thesis 12.60) after the
    /// first 20 s.
    pub payload_rate_max_mradps: f64,
    /// [N·m] largest payload control torque on one axis after the first 20 s.
    pub control_torque_max_nm: f64,
    /// \[m\] largest |position error| of the on-board estimate of C.
    pub nav_position_error_max_m: Option<f64>,
    /// \[m\] horizontal bias of the navigation fix at the end of the flight (truth; 0 for
    /// the ideal fix, issue 21).
    pub fix_bias_true_m: f64,
    /// Frames of the payload camera received by the fsw (`[plant.target_camera]`; 0
    /// without the camera).
    pub camera_frames: u64,
    /// Of those, frames with a detection (`in_view`, false detections included).
    pub camera_frames_in_view: u64,
    /// False detections the camera delivered (truth: the final truth record's
    /// `target_camera_false_detections`).
    pub false_detections_injected: u32,
    /// Of those, the ones the fix-bias filter rejected.
    pub false_detections_rejected: u32,
    /// The ones it accepted, each with its time, sequence number, innovation and NIS.
    pub false_detections_accepted: Vec<camera::AcceptedFalseDetection>,
    /// Share of the final approach (truth records after a `/fsw/landing` message saying
    /// `Final`) with the landing target inside the camera's image (the truth's geometry);
    /// null without a final or without the camera.
    pub target_in_view_final_fraction: Option<f64>,
    /// \[m\] |b̂| of the fix-bias filter at the end (`[fsw.camera_nav]`; null with it off).
    pub fix_bias_estimated_m: Option<f64>,
    /// \[m\] |b̂ − b| at the end (null before the filter's first accepted update).
    pub fix_bias_error_m: Option<f64>,
    /// \[m\] |b̂ − b| when the final approach began.
    pub fix_bias_error_at_final_m: Option<f64>,
    /// Mean NEES of the bias estimate (2 degrees of freedom; 2 when consistent) since its
    /// first update.
    pub fix_bias_nees_mean: Option<f64>,
    /// Detections the fix-bias filter fused (0 with it off).
    pub camera_updates_accepted: u32,
    /// Detections it rejected (gate, or no navigation state at the capture time).
    pub camera_updates_rejected: u32,
    /// Times it reopened its covariance after a run of rejections.
    pub camera_reacquisitions: u32,
    /// Faults injected (`[[fault]]` tables that began before the end of the flight; the
    /// `/faults/injected` channel lists their starts and ends). Older logs: 0.
    #[serde(default)]
    pub faults_injected: u32,
    /// [m/s] largest |ground-velocity error| of the on-board estimate.
    pub nav_velocity_error_max_mps: Option<f64>,
    /// \[deg\] largest |canopy heading error| of the on-board estimate.
    pub nav_heading_error_max_deg: Option<f64>,
    /// Mean normalised estimation error squared of [position; velocity] (6 states; null
    /// when the navigation filter is not running).
    pub nav_nees_mean: Option<f64>,
    /// Share of ticks whose NEES lies inside the two-sided 95 % chi-square(6) bounds.
    pub nav_nees_inside_95_fraction: Option<f64>,
    /// [m/s] mean over time of |wind estimate (13.22–13.24) − true wind| (13.28).
    pub wind_error_mean_mps: Option<f64>,
    /// [m/s] largest |wind estimate − true wind|.
    pub wind_error_max_mps: Option<f64>,
    /// [m/s] mean over time of the predicted wind error (13.14) computed on board.
    pub wind_error_predicted_mean_mps: Option<f64>,
    /// [%] largest error of the forward-predicted horizontal wind (13.33 fit) against
    /// the true wind at the current altitude (floored at `PREDICTION_ERROR_FLOOR_MPS`), after the first fit.
    pub wind_prediction_error_max_pct: Option<f64>,
    /// [%] mean |density error| of the EKF over 100–1000 s.
    pub density_error_early_pct: Option<f64>,
    /// [%] mean |density error| over the last 1000 s of the flight.
    pub density_error_final_pct: Option<f64>,
    /// Frames sent plant → fsw.
    pub frames_to_fsw: u64,
    /// Frames sent fsw → plant.
    pub frames_from_fsw: u64,
    /// Messages the fsw rejected (from its telemetry).
    pub fsw_messages_rejected: u32,
    /// The landing figures (guidance mode `landing_site`; every key null otherwise),
    /// flattened into the summary's keys.
    #[serde(flatten)]
    pub landing: LandingSummary,
    /// \[s\] simulated time at the end of the run.
    pub sim_time_s: f64,
    /// \[s\] wall-clock time of the run (not stored in the log: logs are bit-identical).
    pub wall_time_s: f64,
}

impl Summary {
    /// Key/value pairs for the log's summary record: every field except `wall_time_s`, so
    /// that the same scenario and seed give a bit-identical log.
    #[must_use]
    pub fn log_entries(&self) -> Vec<(String, String)> {
        let value = serde_json::to_value(self).unwrap_or(serde_json::Value::Null);
        let mut out = Vec::new();
        if let serde_json::Value::Object(map) = value {
            for (k, v) in map {
                if k != "wall_time_s" {
                    out.push((k, v.to_string()));
                }
            }
        }
        out.sort();
        out
    }
}

/// Wrap an angle in degrees to (−180, 180].
#[must_use]
pub fn wrap_deg(a: f64) -> f64 {
    let mut w = a % 360.0;
    if w <= -180.0 {
        w += 360.0;
    } else if w > 180.0 {
        w -= 360.0;
    }
    w
}
