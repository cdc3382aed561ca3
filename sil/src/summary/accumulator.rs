//! The [`Accumulator`]: the run summary folded tick by tick from the truth and the fsw's outputs.

use std::collections::VecDeque;

use super::estimation::ATTITUDE_SETTLE_S;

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
pub(super) fn window_count(window: &mut VecDeque<f64>, time_s: f64) -> u64 {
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

    /// \[m\] diameter of the last full turn (see [`Summary::spiral_diameter_m`](super::Summary::spiral_diameter_m)).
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
