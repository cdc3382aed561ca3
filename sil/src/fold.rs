//! The run summary and the 1 Hz series as a fold over exactly what a run records, in
//! the order it records it: every bus message of a tick (plant → fsw, then fsw → plant),
//! then the truth sample when one is due (`TRUTH_LOG_RATE_HZ`), and at the end the
//! [`EndRecord`]. The runner feeds the fold as it flies; `sil summary LOG` feeds it from
//! the log; both give the same summary, bit for bit, because both see the same values
//! in the same order (truth is logged as JSON with exact f64 round trip).
//!
//! Per-tick figures (δa, saturation, supply-voltage sign changes and saturation) come
//! from the fsw's messages, which are recorded every tick; figures of the truth
//! (trajectory, attitude, line tension, pointing, estimation errors) are taken at the
//! truth rate, where the nav and atmosphere telemetry of the same tick are also recorded.

use interfaces::{AtmosphereTelemetry, BusMessage, FswTelemetry, NavTelemetry};
use plant::{PlantParams, Truth};
use serde::{Deserialize, Serialize};

use crate::series::{Channel, Series, SeriesRow, SERIES_RATE_HZ};
use crate::summary::{Accumulator, CameraFold, EstimationStats, LandingFold, Summary};

/// The touchdown, as the plant found it (instant of h = 0, interpolated).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TouchdownRecord {
    /// \[s\] time of touchdown.
    pub time_s: f64,
    /// \[m\] NED position of C at touchdown.
    pub position_ned_m: [f64; 3],
    /// \[deg\] latitude of C at touchdown.
    pub latitude_deg: f64,
    /// \[deg\] longitude of C at touchdown.
    pub longitude_deg: f64,
    /// \[deg\] canopy angle of attack at touchdown.
    pub alpha_deg: f64,
}

impl TouchdownRecord {
    /// From the plant's touchdown.
    #[must_use]
    pub fn new(td: &plant::Touchdown) -> Self {
        Self {
            time_s: td.time_s,
            position_ned_m: [
                td.state.position_ned_m.x,
                td.state.position_ned_m.y,
                td.state.position_ned_m.z,
            ],
            latitude_deg: td.state.latitude_rad.to_degrees(),
            longitude_deg: td.state.longitude_rad.to_degrees(),
            alpha_deg: td.diagnostics.alpha_rad.to_degrees(),
        }
    }
}

/// How a flight ended: recorded once, last, on [`crate::log::END_TOPIC`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EndRecord {
    /// Truth at the end of the flight (after the last integration step).
    pub final_truth: Truth,
    /// The touchdown, if the payload reached the ground.
    pub touchdown: Option<TouchdownRecord>,
}

/// The fold; see the module documentation.
#[derive(Debug, Clone)]
pub struct FlightFold {
    actuators: plant::actuators::ActuatorParams,
    acc: Accumulator,
    est: EstimationStats,
    landing: LandingFold,
    camera: CameraFold,
    series: Series,
    frames_to_fsw: u64,
    frames_from_fsw: u64,
    fsw_rejected: u32,
    applied_voltage_v: [f64; 2],
    telemetry: Option<FswTelemetry>,
    nav: Option<NavTelemetry>,
    atmosphere: Option<AtmosphereTelemetry>,
    /// Injected faults that have begun (`/faults/injected` starts and instant faults).
    faults_injected: u32,
}

impl FlightFold {
    /// A fold for a flight of a plant with these parameters (the supply-voltage figures
    /// apply the plant's motor driver to the fsw's commands).
    #[must_use]
    pub fn new(params: &PlantParams) -> Self {
        Self {
            actuators: params.actuators.clone(),
            acc: Accumulator::default(),
            est: EstimationStats::default(),
            landing: LandingFold::default(),
            camera: CameraFold::default(),
            series: Series::default(),
            frames_to_fsw: 0,
            frames_from_fsw: 0,
            fsw_rejected: 0,
            applied_voltage_v: [0.0; 2],
            telemetry: None,
            nav: None,
            atmosphere: None,
            faults_injected: 0,
        }
    }

    /// Take one start or end of an injected fault (`/faults/injected`).
    pub fn fault(&mut self, event: &plant::faults::FaultEvent) {
        use plant::faults::FaultEventKind;
        if matches!(event.event, FaultEventKind::Start | FaultEventKind::Happened) {
            self.faults_injected += 1;
        }
    }

    /// Take one bus message, either direction, in bus order.
    pub fn bus(&mut self, msg: &BusMessage) {
        if msg.topic().from_fsw() {
            self.frames_from_fsw += 1;
        } else {
            self.frames_to_fsw += 1;
        }
        match msg {
            BusMessage::Actuator(c) => {
                // What the plant's driver applies over the tick (plant::Plant::apply_command:
                // an invalid or non-finite command holds zero; ideal actuators fly no motors).
                let ok = c.valid
                    && c.delta_a_m.is_finite()
                    && c.delta_s_m.is_finite()
                    && c.motor_voltage_v.iter().all(|v| v.is_finite());
                for side in 0..2 {
                    self.applied_voltage_v[side] = if ok && !self.actuators.ideal_actuators {
                        self.actuators.applied_voltage_v(f64::from(c.motor_voltage_v[side]))
                    } else {
                        0.0
                    };
                }
            }
            BusMessage::Telemetry(t) => {
                self.fsw_rejected = t.messages_rejected;
                self.acc.add_tick(
                    t,
                    self.applied_voltage_v,
                    self.actuators.max_supply_voltage_v,
                    !self.actuators.ideal_actuators,
                );
                self.telemetry = Some(*t);
            }
            BusMessage::Nav(n) => self.nav = Some(*n),
            BusMessage::Atmosphere(a) => self.atmosphere = Some(*a),
            BusMessage::Landing(l) => {
                self.landing.landing(l);
                self.camera.landing(l);
            }
            BusMessage::TargetObservation(o) => self.camera.observation(o),
            BusMessage::CameraNav(c) => self.camera.camera_nav(c),
            _ => {}
        }
    }

    /// Take one truth sample (after the bus messages of its tick).
    pub fn truth(&mut self, truth: &Truth) {
        self.acc.add(truth);
        self.landing.truth(truth);
        self.camera.truth(truth);
        let time_us = (truth.time_s * 1e6).round() as u64;
        let same_tick = |h: &interfaces::Header| h.time_us == time_us;
        let Some(t) = self.telemetry.filter(|t| same_tick(&t.header)) else {
            return;
        };
        let nav = self.nav.filter(|n| same_tick(&n.header));
        let atmosphere = self.atmosphere.filter(|a| same_tick(&a.header));
        self.est.add(&t, nav.as_ref(), atmosphere.as_ref(), truth);
        if interfaces::rates::is_due(time_us, SERIES_RATE_HZ) {
            let e = &self.est.last;
            let mut row = SeriesRow::empty(time_us as f64 * 1e-6);
            row.set(Channel::AltitudeM, truth.altitude_m);
            row.set(
                Channel::LateralOffsetM,
                self.acc.lateral_of(truth.position_ned_m[0], truth.position_ned_m[1]),
            );
            row.set(Channel::DeltaACmdM, f64::from(t.delta_a_cmd_m));
            row.set(Channel::NavPositionErrorM, e.nav_position_error_m);
            row.set(Channel::NavVelocityErrorMps, e.nav_velocity_error_mps);
            row.set(Channel::NavHeadingErrorDeg, e.nav_heading_error_deg);
            row.set(Channel::WindErrorMps, e.wind_error_mps);
            row.set(Channel::WindErrorPredictedMps, e.wind_error_predicted_mps);
            row.set(Channel::WindPredictionErrorPct, e.wind_prediction_error_pct);
            row.set(Channel::DensityErrorPct, e.density_error_pct);
            row.set(Channel::CameraAlphaXMrad, truth.camera_alpha_x_rad * 1e3);
            row.set(Channel::CameraAlphaYMrad, truth.camera_alpha_y_rad * 1e3);
            self.series.rows.push(row);
        }
    }

    /// The summary and series of the flight that ended with `end`.
    #[must_use]
    pub fn finish(self, scenario: &str, seed: u64, end: &EndRecord) -> (Summary, Series) {
        let dt = interfaces::rates::FSW_DT_S;
        let acc = &self.acc;
        let est = &self.est;
        let td = end.touchdown.as_ref();
        let fin = &end.final_truth;
        let sim_time_s = fin.time_s;
        let (max_e, max_roll, max_yaw) = acc.extremes();
        let (max_tension, max_power, max_voltage) = acc.motor_extremes();
        let (sign_changes, volt_sat, settled) = acc.voltage_activity(dt);
        let (camera, rate, torque) = acc.attitude_extremes();
        let (nav_p, nav_v, nav_h) = est.nav_error_max();
        let (nees_mean, nees_inside) = est.nees();
        let (wind_mean, wind_max, wind_pred) = est.wind();
        let (rho_early, rho_final) = est.density_errors_pct(sim_time_s);
        let summary = Summary {
            scenario: scenario.to_owned(),
            seed,
            touched_down: td.is_some(),
            descent_time_s: td.map(|t| t.time_s),
            range_m: td.map(|t| t.position_ned_m[0].hypot(t.position_ned_m[1])),
            touchdown_north_m: td.map(|t| t.position_ned_m[0]),
            touchdown_east_m: td.map(|t| t.position_ned_m[1]),
            touchdown_vz_mps: td.map(|_| fin.velocity_ned_mps[2]),
            touchdown_vh_mps: td.map(|_| fin.velocity_ned_mps[0].hypot(fin.velocity_ned_mps[1])),
            touchdown_alpha_deg: td.map(|t| t.alpha_deg),
            touchdown_latitude_deg: td.map(|t| t.latitude_deg),
            touchdown_longitude_deg: td.map(|t| t.longitude_deg),
            alpha_mean_deg: acc.alpha_mean_deg(),
            payload_pitch_mean_deg: acc.payload_pitch_mean_deg(),
            max_abs_east_m: max_e,
            max_abs_roll_deg: max_roll,
            max_abs_yaw_deg: max_yaw,
            max_abs_sideslip_deg: acc.max_abs_beta_deg(),
            max_abs_delta_a_m: acc.max_abs_delta_a_m(),
            saturated_time_s: acc.saturated_time_s(dt),
            max_lateral_excursion_m: acc.max_lateral_excursion_m(),
            touchdown_lateral_m: td.map(|t| acc.lateral_of(t.position_ned_m[0], t.position_ned_m[1])),
            yaw_tracking_error_max_deg: acc.yaw_tracking_error_max_deg(),
            spiral_diameter_m: acc.spiral_diameter_m(),
            max_turn_rate_high_dps: acc.turn_rates_dps().0,
            max_turn_rate_low_dps: acc.turn_rates_dps().1,
            max_line_tension_n: max_tension,
            max_motor_power_w: max_power,
            max_supply_voltage_v: max_voltage,
            voltage_sign_changes: sign_changes,
            voltage_sign_changes_max_per_100s: acc.voltage_activity_worst_window(dt).0,
            voltage_saturated_time_s: volt_sat,
            voltage_saturated_max_per_100s_s: acc.voltage_activity_worst_window(dt).1,
            settled_time_s: settled,
            camera_alpha_x_max_mrad: camera[0],
            camera_alpha_y_max_mrad: camera[1],
            payload_rate_max_mradps: rate,
            control_torque_max_nm: torque,
            nav_position_error_max_m: nav_p,
            fix_bias_true_m: fin.nav_fix_bias_ne_m[0].hypot(fin.nav_fix_bias_ne_m[1]),
            camera_frames: self.camera.frames(),
            camera_frames_in_view: self.camera.frames_in_view(),
            false_detections_injected: fin.target_camera_false_detections,
            false_detections_rejected: self.camera.false_detections().0,
            false_detections_accepted: self.camera.false_detections().1.to_vec(),
            target_in_view_final_fraction: self.camera.in_view_final_fraction(),
            fix_bias_estimated_m: self
                .camera
                .last_nav()
                .map(|c| f64::from(c.bias_ne_m[0]).hypot(f64::from(c.bias_ne_m[1]))),
            fix_bias_error_m: self.camera.bias_errors_m().0,
            fix_bias_error_at_final_m: self.camera.bias_errors_m().1,
            fix_bias_nees_mean: self.camera.bias_nees_mean(),
            camera_updates_accepted: self.camera.last_nav().map_or(0, |c| c.updates_accepted),
            camera_updates_rejected: self.camera.last_nav().map_or(0, |c| c.updates_rejected),
            camera_reacquisitions: self.camera.last_nav().map_or(0, |c| c.reacquisitions),
            faults_injected: self.faults_injected,
            nav_velocity_error_max_mps: nav_v,
            nav_heading_error_max_deg: nav_h,
            nav_nees_mean: nees_mean,
            nav_nees_inside_95_fraction: nees_inside,
            wind_error_mean_mps: wind_mean,
            wind_error_max_mps: wind_max,
            wind_error_predicted_mean_mps: wind_pred,
            wind_prediction_error_max_pct: est.wind_prediction_error_max_pct(),
            density_error_early_pct: rho_early,
            density_error_final_pct: rho_final,
            frames_to_fsw: self.frames_to_fsw,
            frames_from_fsw: self.frames_from_fsw,
            fsw_messages_rejected: self.fsw_rejected,
            landing: self.landing.finish(
                td.map(|t| [t.position_ned_m[0], t.position_ned_m[1]]),
                [fin.velocity_ned_mps[0], fin.velocity_ned_mps[1]],
            ),
            sim_time_s,
            wall_time_s: 0.0,
        };
        (summary, self.series)
    }
}
