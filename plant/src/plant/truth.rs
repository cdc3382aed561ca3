//! What the plant reports: the truth record and the touchdown.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use super::Plant;
use crate::model::{Diagnostics, State};

/// The interpolated instant at which the altitude of C reaches 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Touchdown {
    /// \[s\] time of touchdown.
    pub time_s: f64,
    /// State at touchdown.
    pub state: State,
    /// Diagnostics at touchdown.
    pub diagnostics: Diagnostics,
}

/// One logged sample of the truth.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Truth {
    /// \[s\] time since release.
    pub time_s: f64,
    /// \[m\] NED position of C.
    pub position_ned_m: [f64; 3],
    /// \[m\] altitude of C.
    pub altitude_m: f64,
    /// \[deg\] latitude of C.
    pub latitude_deg: f64,
    /// \[deg\] longitude of C.
    pub longitude_deg: f64,
    /// \[m\] distance of C from the planet centre, r_pos = R + h (eq. 9.58).
    pub radius_m: f64,
    /// \[m\] position of C in the planet-centred planet-fixed frame I of §2.2 (eq. 9.62–9.64;
    /// 9.64 as printed has sin(l): the z component is r_pos·sin λ).
    pub position_planet_fixed_m: [f64; 3],
    /// [m/s] NED ground velocity of C.
    pub velocity_ned_mps: [f64; 3],
    /// \[deg\] canopy Euler angles [φ, θ, ψ].
    pub euler_canopy_deg: [f64; 3],
    /// \[deg\] payload Euler angles [φ, θ, ψ].
    pub euler_payload_deg: [f64; 3],
    /// [deg/s] canopy body rates.
    pub omega_canopy_body_dps: [f64; 3],
    /// [deg/s] payload body rates.
    pub omega_payload_body_dps: [f64; 3],
    /// \[deg\] canopy angle of attack.
    pub alpha_deg: f64,
    /// \[deg\] canopy sideslip.
    pub beta_deg: f64,
    /// [m/s] canopy airspeed.
    pub airspeed_mps: f64,
    /// [kg/m³] local density.
    pub density_kg_m3: f64,
    /// [m/s] wind at C (NED).
    pub wind_ned_mps: [f64; 3],
    /// \[N\] joint force magnitude.
    pub joint_force_n: f64,
    /// \[m\] asymmetric deflection that reached the aerodynamics (effective, 11.24).
    pub delta_a_m: f64,
    /// \[m\] asymmetric deflection commanded by the fsw (held).
    pub delta_a_cmd_m: f64,
    /// \[V\] left, right supply voltage applied.
    pub supply_voltage_v: [f64; 2],
    /// \[A\] left, right motor current.
    pub motor_current_a: [f64; 2],
    /// \[rad\] left, right pulley angle.
    pub pulley_angle_rad: [f64; 2],
    /// \[N\] left, right line tension.
    pub line_tension_n: [f64; 2],
    /// \[W\] left, right line power.
    pub line_power_w: [f64; 2],
    /// \[rad\] camera pointing angle α_x (eq. 12.32; camera.rs): the camera point's North
    /// displacement from its place at the reference attitude `camera.reference_payload_euler_rad`
    /// (default the trim φ = 0, θ = −0.0366 rad, ψ = 0), as an angle; > 0 North (pitch up).
    pub camera_alpha_x_rad: f64,
    /// \[rad\] camera pointing angle α_y (eq. 12.33), East displacement; > 0 East (roll left).
    pub camera_alpha_y_rad: f64,
    /// [N·m] control torque actually applied to the payload, payload body axes (M_c of 12.57,
    /// or the wheel motors' reaction −τ_w after the limits 12.50–12.51); zero for kind none.
    /// With wheels the gyroscopic coupling −ω_B × h_w acts in addition (not included here).
    pub payload_control_torque_nm: [f64; 3],
    /// [N·m·s] reaction-wheel momentum relative to the payload, J_w·ω_w (12.51), payload
    /// body axes x, y, z; zero without wheels.
    pub wheel_momentum_nms: [f64; 3],
    /// [rad/s] reaction-wheel speed relative to the payload, ω_w (12.36); zero without wheels.
    pub wheel_speed_radps: [f64; 3],
    /// [deg/s] largest |payload body rate| per axis over the integration steps since the
    /// previous truth record (peak hold, so a 10 Hz record still sees every step's rate);
    /// zero in logs written before it existed.
    #[serde(default)]
    pub omega_payload_body_peak_dps: [f64; 3],
    /// \[m\] [North, East] bias of the navigation fix (the sensors', issue 21: the fix
    /// reports the position plus this plus its noise); zero for the ideal fix and in logs
    /// written before it existed.
    #[serde(default)]
    pub nav_fix_bias_ne_m: [f64; 2],
    /// False detections the payload camera has delivered to the fsw so far (the sensors',
    /// issue 21: `[plant.target_camera] false_detection_probability`); zero without the
    /// camera and in logs written before it existed.
    #[serde(default)]
    pub target_camera_false_detections: u32,
    /// The landing target is in the payload camera's image now (geometry only: in front,
    /// inside the image, below the haze altitude and within the visibility range; a missed
    /// or false detection does not change it); false without the camera and in logs written
    /// before it existed.
    #[serde(default)]
    pub target_in_view: bool,
    /// Sequence number of the last false detection delivered (meaningful once
    /// `target_camera_false_detections` > 0: at 2 Hz at most one frame arrives between two
    /// truth records, so the record after a false one names it).
    #[serde(default)]
    pub target_camera_last_false_seq: u32,
}

impl Plant {
    /// Truth record at the current state.
    #[must_use]
    pub fn truth(&self) -> Truth {
        let s = &self.state;
        let d = &self.last_diag;
        let deg = |v: &Vector3<f64>| [v.x.to_degrees(), v.y.to_degrees(), v.z.to_degrees()];
        let radius_m = self.model.params().environment.planet_radius_m + s.altitude_m();
        let (slat, clat) = s.latitude_rad.sin_cos();
        let (slon, clon) = s.longitude_rad.sin_cos();
        let (alpha_x, alpha_y) = self.model.params().camera.pointing_rad(&s.euler_payload_rad);
        Truth {
            time_s: self.time_s,
            position_ned_m: s.position_ned_m.into(),
            altitude_m: s.altitude_m(),
            latitude_deg: s.latitude_rad.to_degrees(),
            longitude_deg: s.longitude_rad.to_degrees(),
            radius_m,
            position_planet_fixed_m: [radius_m * clat * clon, radius_m * clat * slon, radius_m * slat],
            velocity_ned_mps: self.ground_velocity_ned_mps().into(),
            euler_canopy_deg: deg(&s.euler_canopy_rad),
            euler_payload_deg: deg(&s.euler_payload_rad),
            omega_canopy_body_dps: deg(&s.omega_canopy_body_radps),
            omega_payload_body_dps: deg(&s.omega_payload_body_radps),
            alpha_deg: d.alpha_rad.to_degrees(),
            beta_deg: d.beta_rad.to_degrees(),
            airspeed_mps: d.airspeed_canopy_mps,
            density_kg_m3: d.density_kg_m3,
            wind_ned_mps: self.last_wind_ned_mps.into(),
            joint_force_n: d.joint_force_ned_n.norm(),
            delta_a_m: d.delta_a_effective_m,
            delta_a_cmd_m: self.held.delta_a_m,
            supply_voltage_v: d.supply_voltage_v,
            motor_current_a: s.motor_current_a,
            pulley_angle_rad: s.pulley_angle_rad,
            line_tension_n: d.line_tension_n,
            line_power_w: d.line_power_w,
            camera_alpha_x_rad: alpha_x,
            camera_alpha_y_rad: alpha_y,
            payload_control_torque_nm: self.payload_control_torque_nm.into(),
            wheel_momentum_nms: self.wheel_momentum_nms(),
            wheel_speed_radps: self.wheel_speed_radps(),
            omega_payload_body_peak_dps: deg(&self.payload_rate_peak_radps),
            // The sensors' (the runner sets it from `Sensors::fix_bias_ne_m`).
            nav_fix_bias_ne_m: [0.0; 2],
            // The sensors' (the runner sets it from `Sensors::target_camera_false_detections`).
            target_camera_false_detections: 0,
            // The sensors' (the runner sets it from `Sensors::target_in_view`).
            target_in_view: false,
            target_camera_last_false_seq: 0,
        }
    }
}
