//! Run summary: the figures a reviewer reads first (printed as JSON and stored in the log).

use std::collections::VecDeque;

use serde::Serialize;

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

/// A supply voltage counts as saturated at this fraction of the driver's limit.
pub const VOLTAGE_LIMIT_FRACTION: f64 = 0.999;

/// \[s\] a heading command counts as settled this long after it last changed.
pub const YAW_SETTLE_S: f64 = 200.0;

/// \[deg\] a heading command counts as changed when it leaves this band around its value at
/// its last change: a step of a heading profile always does, while the slowly varying
/// command of the crab law (which follows the estimated wind) settles inside it.
pub const HEADING_CMD_BAND_DEG: f64 = 1.0;

/// Running statistics: [`Accumulator::add_tick`] once per fsw tick,
/// [`Accumulator::add`] once per recorded truth sample.
#[derive(Debug, Clone, Default)]
pub struct Accumulator {
    max_abs_delta_a_m: f64,
    saturated_ticks: u64,
    ticks: u64,
    max_lateral_m: f64,
    track_direction: Option<[f64; 2]>,
    heading_cmd_deg: Option<f64>,
    heading_cmd_changed_s: f64,
    /// \[deg\] heading command of the latest tick (`None` without a heading law).
    heading_cmd_now_deg: Option<f64>,
    yaw_error_max_deg: Option<f64>,
    turn_high_dps: Option<f64>,
    turn_low_dps: Option<f64>,
    max_tension_n: f64,
    max_power_w: f64,
    max_voltage_v: f64,
    voltage_sign: [i8; 2],
    voltage_sign_changes: u64,
    voltage_saturated_ticks: u64,
    settled_ticks: u64,
    /// \[s\] times of the settled sign changes and saturated ticks of the last 100 s.
    sign_change_window: VecDeque<f64>,
    saturated_window: VecDeque<f64>,
    sign_changes_max_window: u64,
    saturated_ticks_max_window: u64,
    /// (time, continuous canopy heading \[deg\], North, East) at 1 Hz.
    track: Vec<(f64, f64, f64, f64)>,
    alpha_sum: f64,
    pitch_sum: f64,
    samples_after_settle: u64,
    max_abs_east_m: f64,
    max_abs_roll_deg: f64,
    max_abs_yaw_deg: f64,
    max_abs_beta_deg: f64,
    camera_alpha_max_mrad: [f64; 2],
    payload_rate_max_mradps: f64,
    control_torque_max_nm: f64,
}

/// \[s\] length of the sliding window of the chatter figures.
pub const VOLTAGE_WINDOW_S: f64 = 100.0;

/// Push `time_s` into a sliding window of events, drop those older than
/// [`VOLTAGE_WINDOW_S`], and return how many the window holds.
fn window_count(window: &mut VecDeque<f64>, time_s: f64) -> u64 {
    window.push_back(time_s);
    while window.front().is_some_and(|&t| t <= time_s - VOLTAGE_WINDOW_S) {
        window.pop_front();
    }
    window.len() as u64
}

/// \[s\] samples before this time are left out of the means (the release transient).
pub const SETTLE_TIME_S: f64 = 500.0;

impl Accumulator {
    /// Take the fsw telemetry of one tick and the supply voltages the motor driver applies
    /// over it (`motors`: whether the plant flies motors at all).
    pub fn add_tick(&mut self, t: &interfaces::FswTelemetry, applied_v: [f64; 2], max_voltage_v: f64, motors: bool) {
        let time_s = t.header.time_s();
        self.ticks += 1;
        self.max_abs_delta_a_m = self.max_abs_delta_a_m.max(f64::from(t.delta_a_cmd_m).abs());
        if t.saturated {
            self.saturated_ticks += 1;
        }
        let cmd = f64::from(t.heading_cmd_rad).to_degrees();
        let within_band = |reference: Option<f64>| reference.is_some_and(|r| (cmd - r).abs() <= HEADING_CMD_BAND_DEG);
        let settled = !cmd.is_finite()
            || (within_band(self.heading_cmd_deg) && time_s - self.heading_cmd_changed_s >= YAW_SETTLE_S);
        if settled {
            self.settled_ticks += 1;
        }
        for (side, &v) in applied_v.iter().enumerate() {
            self.max_voltage_v = self.max_voltage_v.max(v.abs());
            let sign = if v > 0.0 {
                1
            } else if v < 0.0 {
                -1
            } else {
                0
            };
            if sign != 0 {
                if settled && self.voltage_sign[side] != 0 && sign != self.voltage_sign[side] {
                    self.voltage_sign_changes += 1;
                    let n = window_count(&mut self.sign_change_window, time_s);
                    self.sign_changes_max_window = self.sign_changes_max_window.max(n);
                }
                self.voltage_sign[side] = sign;
            }
            if motors && settled && v.abs() >= VOLTAGE_LIMIT_FRACTION * max_voltage_v {
                self.voltage_saturated_ticks += 1;
                let n = window_count(&mut self.saturated_window, time_s);
                self.saturated_ticks_max_window = self.saturated_ticks_max_window.max(n);
            }
        }
        if cmd.is_finite() && !within_band(self.heading_cmd_deg) {
            self.heading_cmd_deg = Some(cmd);
            self.heading_cmd_changed_s = time_s;
        }
        self.heading_cmd_now_deg = cmd.is_finite().then_some(cmd);
    }

    /// Take one truth sample (after the telemetry of its tick).
    pub fn add(&mut self, truth: &plant::Truth) {
        for side in 0..2 {
            self.max_tension_n = self.max_tension_n.max(truth.line_tension_n[side]);
            self.max_power_w = self.max_power_w.max(truth.line_power_w[side].abs());
        }
        if let Some(cmd) = self
            .heading_cmd_now_deg
            .filter(|_| truth.time_s - self.heading_cmd_changed_s >= YAW_SETTLE_S)
        {
            let e = (cmd - truth.euler_canopy_deg[2]).abs();
            self.yaw_error_max_deg = Some(self.yaw_error_max_deg.map_or(e, |m: f64| m.max(e)));
        }
        let v = truth.velocity_ned_mps;
        let dir = *self.track_direction.get_or_insert_with(|| {
            let n = v[0].hypot(v[1]);
            if n > 0.0 {
                [v[0] / n, v[1] / n]
            } else {
                [1.0, 0.0]
            }
        });
        let p = truth.position_ned_m;
        let lateral = -dir[1] * p[0] + dir[0] * p[1];
        self.max_lateral_m = self.max_lateral_m.max(lateral.abs());
        let r = truth.omega_canopy_body_dps[2].abs();
        if truth.altitude_m > 35_000.0 {
            self.turn_high_dps = Some(self.turn_high_dps.map_or(r, |m: f64| m.max(r)));
        } else if truth.altitude_m < 5_000.0 {
            self.turn_low_dps = Some(self.turn_low_dps.map_or(r, |m: f64| m.max(r)));
        }
        if self.track.last().is_none_or(|last| truth.time_s - last.0 >= 1.0) {
            self.track.push((truth.time_s, truth.euler_canopy_deg[2], p[0], p[1]));
        }
        if truth.time_s >= SETTLE_TIME_S {
            self.alpha_sum += truth.alpha_deg;
            self.pitch_sum += truth.euler_payload_deg[1];
            self.samples_after_settle += 1;
        }
        self.max_abs_east_m = self.max_abs_east_m.max(truth.position_ned_m[1].abs());
        let roll = truth.euler_canopy_deg[0].abs().max(truth.euler_payload_deg[0].abs());
        let yaw = truth.euler_canopy_deg[2].abs().max(truth.euler_payload_deg[2].abs());
        self.max_abs_roll_deg = self.max_abs_roll_deg.max(roll);
        self.max_abs_yaw_deg = self.max_abs_yaw_deg.max(yaw);
        self.max_abs_beta_deg = self.max_abs_beta_deg.max(truth.beta_deg.abs());
        if truth.time_s >= ATTITUDE_SETTLE_S {
            self.camera_alpha_max_mrad[0] = self.camera_alpha_max_mrad[0].max(truth.camera_alpha_x_rad.abs() * 1e3);
            self.camera_alpha_max_mrad[1] = self.camera_alpha_max_mrad[1].max(truth.camera_alpha_y_rad.abs() * 1e3);
            // The sample and the plant's peak hold since the previous record (every step).
            let (w, p) = (truth.omega_payload_body_dps, truth.omega_payload_body_peak_dps);
            let rate = w
                .iter()
                .chain(p.iter())
                .fold(0.0_f64, |m, v| m.max(v.abs()))
                .to_radians()
                * 1e3;
            self.payload_rate_max_mradps = self.payload_rate_max_mradps.max(rate);
            let t = truth.payload_control_torque_nm;
            let torque = t[0].abs().max(t[1].abs()).max(t[2].abs());
            self.control_torque_max_nm = self.control_torque_max_nm.max(torque);
        }
    }

    /// Camera pointing, payload rate and control torque maxima after
    /// [`ATTITUDE_SETTLE_S`]: ([|α_x|, |α_y|] \[mrad\], |ω_B| [mrad/s], largest |τ| on one
    /// axis [N·m]).
    #[must_use]
    pub fn attitude_extremes(&self) -> ([f64; 2], f64, f64) {
        (
            self.camera_alpha_max_mrad,
            self.payload_rate_max_mradps,
            self.control_torque_max_nm,
        )
    }

    /// \[deg\] largest |β|.
    #[must_use]
    pub fn max_abs_beta_deg(&self) -> f64 {
        self.max_abs_beta_deg
    }

    /// \[deg\] mean α after settling.
    #[must_use]
    pub fn alpha_mean_deg(&self) -> Option<f64> {
        (self.samples_after_settle > 0).then(|| self.alpha_sum / self.samples_after_settle as f64)
    }

    /// \[deg\] mean payload pitch after settling.
    #[must_use]
    pub fn payload_pitch_mean_deg(&self) -> Option<f64> {
        (self.samples_after_settle > 0).then(|| self.pitch_sum / self.samples_after_settle as f64)
    }

    /// (max tension \[N\], max |power| \[W\], max |voltage| \[V\]).
    #[must_use]
    pub fn motor_extremes(&self) -> (f64, f64, f64) {
        (self.max_tension_n, self.max_power_w, self.max_voltage_v)
    }

    /// (sign changes, saturated time \[s\], settled time \[s\]) of the supply voltages while
    /// settled, for a tick period `dt_s`.
    #[must_use]
    pub fn voltage_activity(&self, dt_s: f64) -> (u64, f64, f64) {
        (
            self.voltage_sign_changes,
            self.voltage_saturated_ticks as f64 * dt_s,
            self.settled_ticks as f64 * dt_s,
        )
    }

    /// (sign changes, saturated time \[s\]) of the worst 100 s window, for a tick period `dt_s`.
    #[must_use]
    pub fn voltage_activity_worst_window(&self, dt_s: f64) -> (u64, f64) {
        (
            self.sign_changes_max_window,
            self.saturated_ticks_max_window as f64 * dt_s,
        )
    }

    /// \[m\] largest |δa| commanded.
    #[must_use]
    pub fn max_abs_delta_a_m(&self) -> f64 {
        self.max_abs_delta_a_m
    }

    /// \[s\] time spent saturated, for a tick period `dt_s`.
    #[must_use]
    pub fn saturated_time_s(&self, dt_s: f64) -> f64 {
        self.saturated_ticks as f64 * dt_s
    }

    /// \[m\] largest distance from the nominal ground track.
    #[must_use]
    pub fn max_lateral_excursion_m(&self) -> f64 {
        self.max_lateral_m
    }

    /// \[m\] signed distance of `north_east` from the nominal ground track.
    #[must_use]
    pub fn lateral_of(&self, north_m: f64, east_m: f64) -> f64 {
        let dir = self.track_direction.unwrap_or([1.0, 0.0]);
        -dir[1] * north_m + dir[0] * east_m
    }

    /// \[deg\] settled yaw tracking error.
    #[must_use]
    pub fn yaw_tracking_error_max_deg(&self) -> Option<f64> {
        self.yaw_error_max_deg
    }

    /// [deg/s] largest |r_P| above 35 km and below 5 km.
    #[must_use]
    pub fn turn_rates_dps(&self) -> (Option<f64>, Option<f64>) {
        (self.turn_high_dps, self.turn_low_dps)
    }

    /// \[m\] diameter of the last full turn (see [`Summary::spiral_diameter_m`]).
    #[must_use]
    pub fn spiral_diameter_m(&self) -> Option<f64> {
        let last = self.track.last()?;
        let start = self.track.iter().rposition(|s| (last.1 - s.1).abs() >= 360.0)?;
        let turn = &self.track[start..];
        let mut d2: f64 = 0.0;
        for (i, a) in turn.iter().enumerate() {
            for b in &turn[i + 1..] {
                d2 = d2.max((a.2 - b.2).powi(2) + (a.3 - b.3).powi(2));
            }
        }
        Some(d2.sqrt())
    }

    /// Largest |East|, |roll|, |yaw|.
    #[must_use]
    pub fn extremes(&self) -> (f64, f64, f64) {
        (self.max_abs_east_m, self.max_abs_roll_deg, self.max_abs_yaw_deg)
    }
}

/// Chi-square(6) two-sided 95 % bounds of the NEES of a 6-state estimate, one sample.
pub const NEES_6_BOUNDS_95: (f64, f64) = (1.237_344, 14.449_375);

/// \[s\] attitude figures (camera pointing, payload rates, control torque) are counted
/// from this time on: the first seconds acquire θ_d from the level release attitude.
pub const ATTITUDE_SETTLE_S: f64 = 20.0;

/// [m/s] floor of the true wind speed in the forward-prediction percentage error.
pub const PREDICTION_ERROR_FLOOR_MPS: f64 = 1.0;

/// Density-error windows (issue 4): early = mean |error| over [100, 1000] s; final =
/// mean over the last 1000 s of the flight.
pub const DENSITY_EARLY_WINDOW_S: (f64, f64) = (100.0, 1000.0);
/// \[s\] length of the final density-error window.
pub const DENSITY_FINAL_WINDOW_S: f64 = 1000.0;

/// Running statistics of the on-board estimation, against the truth, once per tick.
#[derive(Debug, Clone, Default)]
pub struct EstimationStats {
    nav_position_error_max_m: Option<f64>,
    nav_velocity_error_max_mps: Option<f64>,
    nav_heading_error_max_deg: Option<f64>,
    nees_sum: f64,
    nees_samples: u64,
    nees_inside: u64,
    wind_error_sum: f64,
    wind_error_predicted_sum: f64,
    wind_samples: u64,
    wind_error_max_mps: Option<f64>,
    wind_prediction_error_max_pct: Option<f64>,
    /// (time \[s\], |density error| [%]) at every tick with an estimate.
    density_errors: Vec<(f64, f64)>,
    /// The last tick's values (NaN where not available), for the run's series.
    pub last: EstimationSample,
}

/// One tick's estimation errors (NaN where not available).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EstimationSample {
    /// \[m\] |position error|.
    pub nav_position_error_m: f64,
    /// [m/s] |velocity error|.
    pub nav_velocity_error_mps: f64,
    /// \[deg\] |heading error|.
    pub nav_heading_error_deg: f64,
    /// [m/s] |wind error| (raw estimate).
    pub wind_error_mps: f64,
    /// [m/s] predicted wind error (13.14).
    pub wind_error_predicted_mps: f64,
    /// [%] forward-prediction error of the horizontal wind.
    pub wind_prediction_error_pct: f64,
    /// [%] |density error|.
    pub density_error_pct: f64,
}

impl Default for EstimationSample {
    fn default() -> Self {
        Self {
            nav_position_error_m: f64::NAN,
            nav_velocity_error_mps: f64::NAN,
            nav_heading_error_deg: f64::NAN,
            wind_error_mps: f64::NAN,
            wind_error_predicted_mps: f64::NAN,
            wind_prediction_error_pct: f64::NAN,
            density_error_pct: f64::NAN,
        }
    }
}

fn max_opt(m: &mut Option<f64>, v: f64) {
    if v.is_finite() {
        *m = Some(m.map_or(v, |x| x.max(v)));
    }
}

/// Logistic wind profile 13.33 with a2, a3 in km and h in m: a1 / (1 + e^((a2 − h)/a3)).
#[must_use]
pub fn logistic_wind_mps(a1_mps: f64, a2_km: f64, a3_km: f64, altitude_m: f64) -> f64 {
    a1_mps / (1.0 + ((a2_km - altitude_m * 1e-3) / a3_km).exp())
}

/// NEES eᵀP⁻¹e of a 6-vector against a covariance given as its upper triangle (row by
/// row); `None` when P is not positive definite or holds NaN.
#[must_use]
#[allow(clippy::needless_range_loop)] // the index form mirrors the matrix algebra
pub fn nees6(error: &[f64; 6], upper: &[f32; 21]) -> Option<f64> {
    let mut p = [[0.0f64; 6]; 6];
    let mut k = 0;
    for i in 0..6 {
        for j in i..6 {
            let v = f64::from(upper[k]);
            p[i][j] = v;
            p[j][i] = v;
            k += 1;
        }
    }
    // Cholesky P = L·Lᵀ, then NEES = |L⁻¹e|².
    let mut l = [[0.0f64; 6]; 6];
    for i in 0..6 {
        for j in 0..=i {
            let s: f64 = (0..j).map(|m| l[i][m] * l[j][m]).sum();
            if i == j {
                let d = p[i][i] - s;
                #[allow(clippy::neg_cmp_op_on_partial_ord)] // NaN must fail too
                if !(d > 0.0) {
                    return None;
                }
                l[i][i] = d.sqrt();
            } else {
                l[i][j] = (p[i][j] - s) / l[j][j];
            }
        }
    }
    let mut y = [0.0f64; 6];
    for i in 0..6 {
        let s: f64 = (0..i).map(|m| l[i][m] * y[m]).sum();
        y[i] = (error[i] - s) / l[i][i];
    }
    let v: f64 = y.iter().map(|x| x * x).sum();
    v.is_finite().then_some(v)
}

impl EstimationStats {
    /// Take one tick: the fsw telemetry, nav and atmosphere telemetry of the tick and the
    /// truth at the same instant.
    pub fn add(
        &mut self,
        t: &interfaces::FswTelemetry,
        nav: Option<&interfaces::NavTelemetry>,
        atm: Option<&interfaces::AtmosphereTelemetry>,
        truth: &plant::Truth,
    ) {
        let mut e = [0.0f64; 6];
        for i in 0..3 {
            e[i] = f64::from(t.position_ned_m[i]) - truth.position_ned_m[i];
            e[i + 3] = f64::from(t.velocity_ned_mps[i]) - truth.velocity_ned_mps[i];
        }
        let pos_err = (e[0] * e[0] + e[1] * e[1] + e[2] * e[2]).sqrt();
        let vel_err = (e[3] * e[3] + e[4] * e[4] + e[5] * e[5]).sqrt();
        max_opt(&mut self.nav_position_error_max_m, pos_err);
        max_opt(&mut self.nav_velocity_error_max_mps, vel_err);
        let heading_err = crate::summary::wrap_deg(f64::from(t.heading_rad).to_degrees() - truth.euler_canopy_deg[2]);
        max_opt(&mut self.nav_heading_error_max_deg, heading_err.abs());
        self.last = EstimationSample {
            nav_position_error_m: pos_err,
            nav_velocity_error_mps: vel_err,
            nav_heading_error_deg: heading_err.abs(),
            ..EstimationSample::default()
        };
        if let Some(n) = nav.filter(|n| n.filtering) {
            if let Some(v) = nees6(&e, &n.position_velocity_covariance) {
                self.nees_sum += v;
                self.nees_samples += 1;
                if v >= NEES_6_BOUNDS_95.0 && v <= NEES_6_BOUNDS_95.1 {
                    self.nees_inside += 1;
                }
            }
        }
        let Some(a) = atm else { return };
        let w = truth.wind_ned_mps;
        let raw = a.wind_raw_ned_mps.map(f64::from);
        let err = ((raw[0] - w[0]).powi(2) + (raw[1] - w[1]).powi(2) + (raw[2] - w[2]).powi(2)).sqrt();
        let predicted = f64::from(a.wind_predicted_error_mps);
        if err.is_finite() && predicted.is_finite() {
            self.wind_error_sum += err;
            self.wind_error_predicted_sum += predicted;
            self.wind_samples += 1;
            max_opt(&mut self.wind_error_max_mps, err);
            self.last.wind_error_mps = err;
            self.last.wind_error_predicted_mps = predicted;
        }
        if a.wind_profile_updates > 0 {
            let f = a.wind_profile_fit.map(f64::from);
            let h = truth.altitude_m;
            let speed = logistic_wind_mps(f[0], f[1], f[2], h);
            let pred = [speed * f[3].cos(), speed * f[3].sin()];
            // Relative to the true horizontal wind, floored at 1 m/s so that the calm
            // layers near the ground (0.77 m/s at h = 0 for 13.34) do not turn a few
            // cm/s into hundreds of per cent.
            let true_h = w[0].hypot(w[1]).max(PREDICTION_ERROR_FLOOR_MPS);
            let pct = 100.0 * (pred[0] - w[0]).hypot(pred[1] - w[1]) / true_h;
            max_opt(&mut self.wind_prediction_error_max_pct, pct);
            self.last.wind_prediction_error_pct = pct;
        }
        let rho = f64::from(a.density_est_kg_m3);
        if rho.is_finite() && truth.density_kg_m3 > 0.0 {
            let pct = 100.0 * (rho - truth.density_kg_m3).abs() / truth.density_kg_m3;
            self.density_errors.push((truth.time_s, pct));
            self.last.density_error_pct = pct;
        }
    }

    /// [m, m/s, deg] largest position, velocity and heading estimate errors.
    #[must_use]
    pub fn nav_error_max(&self) -> (Option<f64>, Option<f64>, Option<f64>) {
        (
            self.nav_position_error_max_m,
            self.nav_velocity_error_max_mps,
            self.nav_heading_error_max_deg,
        )
    }

    /// (mean NEES, share of samples inside [`NEES_6_BOUNDS_95`]); `None` without a filter.
    #[must_use]
    pub fn nees(&self) -> (Option<f64>, Option<f64>) {
        if self.nees_samples == 0 {
            return (None, None);
        }
        let n = self.nees_samples as f64;
        (Some(self.nees_sum / n), Some(self.nees_inside as f64 / n))
    }

    /// [m/s] (mean error, max error, mean predicted error) of the raw wind estimate.
    #[must_use]
    pub fn wind(&self) -> (Option<f64>, Option<f64>, Option<f64>) {
        if self.wind_samples == 0 {
            return (None, None, None);
        }
        let n = self.wind_samples as f64;
        (
            Some(self.wind_error_sum / n),
            self.wind_error_max_mps,
            Some(self.wind_error_predicted_sum / n),
        )
    }

    /// [%] largest error of the forward-predicted wind after the first profile fit.
    #[must_use]
    pub fn wind_prediction_error_max_pct(&self) -> Option<f64> {
        self.wind_prediction_error_max_pct
    }

    /// [%] (early, final) mean |density error| (see [`DENSITY_EARLY_WINDOW_S`]), for a
    /// flight ending at `end_time_s`.
    #[must_use]
    pub fn density_errors_pct(&self, end_time_s: f64) -> (Option<f64>, Option<f64>) {
        let mean = |lo: f64, hi: f64| {
            let (sum, n) = self
                .density_errors
                .iter()
                .filter(|(t, _)| *t >= lo && *t <= hi)
                .fold((0.0, 0u64), |(s, n), (_, e)| (s + e, n + 1));
            (n > 0).then(|| sum / n as f64)
        };
        (
            mean(DENSITY_EARLY_WINDOW_S.0, DENSITY_EARLY_WINDOW_S.1),
            mean(end_time_s - DENSITY_FINAL_WINDOW_S, end_time_s),
        )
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

#[cfg(test)]
mod estimation_tests {
    use super::*;

    #[test]
    fn the_chatter_window_counts_the_events_of_the_last_100_s() {
        let mut w = VecDeque::new();
        let counts: Vec<u64> = [0.0, 10.0, 50.0, 99.9, 100.0, 150.5, 260.0]
            .iter()
            .map(|&t| window_count(&mut w, t))
            .collect();
        // At 100 s the event at 0 s has left the window (it covers (t − 100, t]).
        assert_eq!(counts, [1, 2, 3, 4, 4, 3, 1]);
    }

    /// Settled seconds and settled voltage sign changes of 1000 s of ticks at 10 Hz with
    /// the heading command `cmd_deg(t)` and a supply voltage that reverses every second.
    fn settled_under(cmd_deg: impl Fn(f64) -> f64) -> (f64, u64) {
        let mut acc = Accumulator::default();
        for k in 0..10_000u64 {
            let t = k as f64 * 0.1;
            let telemetry = interfaces::FswTelemetry {
                header: interfaces::Header {
                    seq: k as u32,
                    time_us: k * 100_000,
                },
                heading_cmd_rad: cmd_deg(t).to_radians() as f32,
                ..Default::default()
            };
            let v = if k % 20 < 10 { 0.05 } else { -0.05 };
            acc.add_tick(&telemetry, [v, v], 0.1, true);
        }
        let (changes, _, settled) = acc.voltage_activity(0.1);
        (settled, changes)
    }

    #[test]
    fn a_heading_command_settles_200_s_after_it_last_left_its_band() {
        // A step at 300 s: settled from 200 to 300 s and from 500 s on.
        let (settled, changes) = settled_under(|t| if t < 300.0 { 0.0 } else { 180.0 });
        assert!((settled - 600.0).abs() < 0.2, "{settled}");
        // Two motors, one reversal a second each, over the settled time.
        assert!(changes.abs_diff(1200) <= 4, "{changes}");
        // A command drifting by 0.002 °/s (the crab law following a slowly varying wind)
        // stays in its ±1° band for 500 s at a time: settled 300 s of every 500 s.
        let (settled, _) = settled_under(|t| 0.002 * t);
        assert!((settled - 600.0).abs() < 0.2, "{settled}");
        // A command that keeps turning (1 °/s) never settles.
        assert_eq!(settled_under(|t| t).0, 0.0);
        // No heading command (NaN): every tick counts as settled.
        assert!((settled_under(|_| f64::NAN).0 - 1000.0).abs() < 0.2);
    }

    #[test]
    #[allow(clippy::needless_range_loop)] // the index form mirrors the matrix algebra
    fn nees_of_a_diagonal_covariance_is_the_sum_of_squared_normalised_errors() {
        // P = diag(4, 4, 9, 0.01, 0.01, 0.04) as an upper triangle.
        let mut upper = [0.0f32; 21];
        let diag = [4.0, 4.0, 9.0, 0.01, 0.01, 0.04];
        let mut k = 0;
        for i in 0..6 {
            for j in i..6 {
                if i == j {
                    upper[k] = diag[i];
                }
                k += 1;
            }
        }
        let e = [2.0, -2.0, 3.0, 0.1, 0.0, -0.2];
        let v = nees6(&e, &upper).unwrap();
        assert!((v - 5.0).abs() < 1e-5, "{v}");
        // Not positive definite → no value.
        upper[0] = -1.0;
        assert!(nees6(&e, &upper).is_none());
    }

    #[test]
    #[allow(clippy::needless_range_loop)] // the index form mirrors the matrix algebra
    fn nees_with_correlation_matches_the_inverse() {
        // 2×2 block [[1, 0.5], [0.5, 1]] on (x, vx), identity elsewhere.
        let mut p = [[0.0f64; 6]; 6];
        for (i, row) in p.iter_mut().enumerate() {
            row[i] = 1.0;
        }
        p[0][3] = 0.5;
        p[3][0] = 0.5;
        let mut upper = [0.0f32; 21];
        let mut k = 0;
        for i in 0..6 {
            for j in i..6 {
                upper[k] = p[i][j] as f32;
                k += 1;
            }
        }
        let e = [1.0, 0.0, 0.0, 1.0, 0.0, 0.0];
        // [1 1] · inv([[1, .5], [.5, 1]]) · [1 1]ᵀ = 2 / 1.5.
        assert!((nees6(&e, &upper).unwrap() - 2.0 / 1.5).abs() < 1e-9);
    }

    #[test]
    fn logistic_profile_of_the_thesis() {
        // 13.29 at h = 38 km is half of a1.
        assert!((logistic_wind_mps(25.0, 38.0, 11.0, 38_000.0) - 12.5).abs() < 1e-12);
        assert!(logistic_wind_mps(25.0, 38.0, 11.0, 0.0) < 1.0);
        assert!((wrap_deg(190.0) + 170.0).abs() < 1e-12);
    }
}
