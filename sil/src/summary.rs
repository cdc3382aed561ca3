//! Run summary: the figures a reviewer reads first (printed as JSON and stored in the log).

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
    /// [s] time from release to touchdown (interpolated instant h = 0).
    pub descent_time_s: Option<f64>,
    /// [m] horizontal distance from the release point to the touchdown point.
    pub range_m: Option<f64>,
    /// [m] North coordinate of the touchdown point.
    pub touchdown_north_m: Option<f64>,
    /// [m] East coordinate of the touchdown point.
    pub touchdown_east_m: Option<f64>,
    /// [m/s] vertical (down) ground velocity of C at touchdown.
    pub touchdown_vz_mps: Option<f64>,
    /// [m/s] horizontal ground speed of C at touchdown.
    pub touchdown_vh_mps: Option<f64>,
    /// [deg] canopy angle of attack at touchdown.
    pub touchdown_alpha_deg: Option<f64>,
    /// [deg] latitude of the touchdown point.
    pub touchdown_latitude_deg: Option<f64>,
    /// [deg] longitude of the touchdown point.
    pub touchdown_longitude_deg: Option<f64>,
    /// [deg] mean canopy angle of attack after the first 500 s (sampled every fsw tick).
    pub alpha_mean_deg: Option<f64>,
    /// [deg] mean payload pitch angle after the first 500 s (sampled every fsw tick).
    pub payload_pitch_mean_deg: Option<f64>,
    /// [m] largest |East| excursion of C during the flight.
    pub max_abs_east_m: f64,
    /// [deg] largest |roll| of canopy or payload during the flight.
    pub max_abs_roll_deg: f64,
    /// [deg] largest |yaw| of canopy or payload during the flight.
    pub max_abs_yaw_deg: f64,
    /// [deg] largest |sideslip| of the canopy during the flight.
    pub max_abs_sideslip_deg: f64,
    /// [m] largest |δa| commanded by the fsw.
    pub max_abs_delta_a_m: f64,
    /// [s] time during which the fsw clipped δa at ±δ_max.
    pub saturated_time_s: f64,
    /// [m] largest distance of C from the nominal ground track (the line through the
    /// release point along the initial ground velocity).
    pub max_lateral_excursion_m: f64,
    /// [m] signed distance of the touchdown point from the nominal ground track (positive
    /// to the right of the initial direction).
    pub touchdown_lateral_m: Option<f64>,
    /// [deg] largest |ψ_c − ψ_P| once settled: more than `YAW_SETTLE_S` after the last
    /// change of the heading command (null without a heading law).
    pub yaw_tracking_error_max_deg: Option<f64>,
    /// [m] diameter of the last full turn before the end of the flight (largest distance
    /// between two points of it); null if the canopy did not turn a full circle.
    pub spiral_diameter_m: Option<f64>,
    /// [deg/s] largest |r_P| (canopy body yaw rate, as thesis Fig. 10.30) above 35 km.
    pub max_turn_rate_high_dps: Option<f64>,
    /// [deg/s] largest |r_P| below 5 km.
    pub max_turn_rate_low_dps: Option<f64>,
    /// [N] largest control-line tension (11.13), either line.
    pub max_line_tension_n: f64,
    /// [W] largest |line power| f·δ̇ (11.16, exact line speed), either motor.
    pub max_motor_power_w: f64,
    /// [V] largest |supply voltage| applied, either motor.
    pub max_supply_voltage_v: f64,
    /// Sign changes of the applied supply voltage, both motors, counted while settled
    /// (no heading command, or more than `YAW_SETTLE_S` after its last change).
    pub voltage_sign_changes: u64,
    /// [s] time a supply voltage sat at its limit while settled (either motor).
    pub voltage_saturated_time_s: f64,
    /// [s] time counted as settled for the two voltage figures.
    pub settled_time_s: f64,
    /// Frames sent plant → fsw.
    pub frames_to_fsw: u64,
    /// Frames sent fsw → plant.
    pub frames_from_fsw: u64,
    /// Messages the fsw rejected (from its telemetry).
    pub fsw_messages_rejected: u32,
    /// [s] simulated time at the end of the run.
    pub sim_time_s: f64,
    /// [s] wall-clock time of the run (not stored in the log: logs are bit-identical).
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

/// [s] a heading command counts as settled this long after it last changed.
pub const YAW_SETTLE_S: f64 = 200.0;

/// Running statistics collected once per fsw tick.
#[derive(Debug, Clone, Default)]
pub struct Accumulator {
    max_abs_delta_a_m: f64,
    saturated_ticks: u64,
    ticks: u64,
    max_lateral_m: f64,
    track_direction: Option<[f64; 2]>,
    heading_cmd_deg: Option<f64>,
    heading_cmd_changed_s: f64,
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
    /// (time, continuous canopy heading [deg], North, East) at 1 Hz.
    track: Vec<(f64, f64, f64, f64)>,
    alpha_sum: f64,
    pitch_sum: f64,
    samples_after_settle: u64,
    max_abs_east_m: f64,
    max_abs_roll_deg: f64,
    max_abs_yaw_deg: f64,
    max_abs_beta_deg: f64,
}

/// [s] samples before this time are left out of the means (the release transient).
pub const SETTLE_TIME_S: f64 = 500.0;

impl Accumulator {
    /// Take the fsw telemetry of one tick, with the truth of the same tick.
    pub fn add_telemetry(&mut self, t: &interfaces::FswTelemetry, truth: &plant::Truth, max_voltage_v: f64) {
        self.ticks += 1;
        self.max_abs_delta_a_m = self.max_abs_delta_a_m.max(f64::from(t.delta_a_cmd_m).abs());
        if t.saturated {
            self.saturated_ticks += 1;
        }
        let cmd = f64::from(t.heading_cmd_rad).to_degrees();
        let settled = !cmd.is_finite()
            || (self.heading_cmd_deg == Some(cmd) && truth.time_s - self.heading_cmd_changed_s >= YAW_SETTLE_S);
        if settled {
            self.settled_ticks += 1;
        }
        for side in 0..2 {
            let v = truth.supply_voltage_v[side];
            self.max_voltage_v = self.max_voltage_v.max(v.abs());
            self.max_tension_n = self.max_tension_n.max(truth.line_tension_n[side]);
            self.max_power_w = self.max_power_w.max(truth.line_power_w[side].abs());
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
                }
                self.voltage_sign[side] = sign;
            }
            if settled && v.abs() >= VOLTAGE_LIMIT_FRACTION * max_voltage_v {
                self.voltage_saturated_ticks += 1;
            }
        }
        if cmd.is_finite() {
            if self.heading_cmd_deg != Some(cmd) {
                self.heading_cmd_deg = Some(cmd);
                self.heading_cmd_changed_s = truth.time_s;
            }
            if truth.time_s - self.heading_cmd_changed_s >= YAW_SETTLE_S {
                let e = (cmd - truth.euler_canopy_deg[2]).abs();
                self.yaw_error_max_deg = Some(self.yaw_error_max_deg.map_or(e, |m: f64| m.max(e)));
            }
        }
    }

    /// Take one truth sample.
    pub fn add(&mut self, truth: &plant::Truth) {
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
    }

    /// [deg] largest |β|.
    #[must_use]
    pub fn max_abs_beta_deg(&self) -> f64 {
        self.max_abs_beta_deg
    }

    /// [deg] mean α after settling.
    #[must_use]
    pub fn alpha_mean_deg(&self) -> Option<f64> {
        (self.samples_after_settle > 0).then(|| self.alpha_sum / self.samples_after_settle as f64)
    }

    /// [deg] mean payload pitch after settling.
    #[must_use]
    pub fn payload_pitch_mean_deg(&self) -> Option<f64> {
        (self.samples_after_settle > 0).then(|| self.pitch_sum / self.samples_after_settle as f64)
    }

    /// (max tension [N], max |power| [W], max |voltage| [V]).
    #[must_use]
    pub fn motor_extremes(&self) -> (f64, f64, f64) {
        (self.max_tension_n, self.max_power_w, self.max_voltage_v)
    }

    /// (sign changes, saturated time [s], settled time [s]) of the supply voltages while
    /// settled, for a tick period `dt_s`.
    #[must_use]
    pub fn voltage_activity(&self, dt_s: f64) -> (u64, f64, f64) {
        (
            self.voltage_sign_changes,
            self.voltage_saturated_ticks as f64 * dt_s,
            self.settled_ticks as f64 * dt_s,
        )
    }

    /// [m] largest |δa| commanded.
    #[must_use]
    pub fn max_abs_delta_a_m(&self) -> f64 {
        self.max_abs_delta_a_m
    }

    /// [s] time spent saturated, for a tick period `dt_s`.
    #[must_use]
    pub fn saturated_time_s(&self, dt_s: f64) -> f64 {
        self.saturated_ticks as f64 * dt_s
    }

    /// [m] largest distance from the nominal ground track.
    #[must_use]
    pub fn max_lateral_excursion_m(&self) -> f64 {
        self.max_lateral_m
    }

    /// [m] signed distance of `north_east` from the nominal ground track.
    #[must_use]
    pub fn lateral_of(&self, north_m: f64, east_m: f64) -> f64 {
        let dir = self.track_direction.unwrap_or([1.0, 0.0]);
        -dir[1] * north_m + dir[0] * east_m
    }

    /// [deg] settled yaw tracking error.
    #[must_use]
    pub fn yaw_tracking_error_max_deg(&self) -> Option<f64> {
        self.yaw_error_max_deg
    }

    /// [deg/s] largest |r_P| above 35 km and below 5 km.
    #[must_use]
    pub fn turn_rates_dps(&self) -> (Option<f64>, Option<f64>) {
        (self.turn_high_dps, self.turn_low_dps)
    }

    /// [m] diameter of the last full turn (see [`Summary::spiral_diameter_m`]).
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
