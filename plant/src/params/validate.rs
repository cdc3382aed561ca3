//! Every parameter's range, checked once by [`PlantParams::validate`]; the first one out of
//! range is reported with its dotted key.

use super::{InitialState, PlantParams, PointMassParams, TargetCameraParams, MAX_BANK_STEPS};

/// A parameter outside its range: the dotted key and what is allowed.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamError {
    /// Dotted key, e.g. `plant.geometry.span_m`.
    pub key: &'static str,
    /// The allowed range or rule.
    pub expected: &'static str,
    /// The value given.
    pub value: f64,
}

impl core::fmt::Display for ParamError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(
            f,
            "{} = {} is out of range: expected {}",
            self.key, self.value, self.expected
        )
    }
}

impl std::error::Error for ParamError {}

fn check(key: &'static str, value: f64, ok: bool, expected: &'static str) -> Result<(), ParamError> {
    if ok && !value.is_nan() {
        Ok(())
    } else {
        Err(ParamError { key, expected, value })
    }
}

fn in_open_closed(v: f64, lo: f64, hi: f64) -> bool {
    v > lo && v <= hi
}

impl PlantParams {
    /// Check every parameter against its range.
    pub fn validate(&self) -> Result<(), ParamError> {
        let g = &self.geometry;
        check(
            "plant.geometry.canopy_area_m2",
            g.canopy_area_m2,
            in_open_closed(g.canopy_area_m2, 0.0, 1000.0),
            "(0, 1000]",
        )?;
        check(
            "plant.geometry.span_m",
            g.span_m,
            in_open_closed(g.span_m, 0.0, 100.0),
            "(0, 100]",
        )?;
        check(
            "plant.geometry.chord_m",
            g.chord_m,
            in_open_closed(g.chord_m, 0.0, 100.0),
            "(0, 100]",
        )?;
        check(
            "plant.geometry.thickness_m",
            g.thickness_m,
            g.thickness_m > 0.0 && g.thickness_m < g.chord_m,
            "(0, chord_m)",
        )?;
        check(
            "plant.geometry.arc_height_m",
            g.arc_height_m,
            g.arc_height_m >= 0.0 && g.arc_height_m < g.span_m,
            "[0, span_m)",
        )?;
        check(
            "plant.geometry.line_length_m",
            g.line_length_m,
            in_open_closed(g.line_length_m, 0.0, 100.0)
                && g.span_m / (2.0 * g.line_length_m) < core::f64::consts::FRAC_PI_2,
            "(0, 100] and span_m / (2 line_length_m) < π/2",
        )?;
        check(
            "plant.geometry.rigging_angle_deg",
            g.rigging_angle_deg,
            (-45.0..=45.0).contains(&g.rigging_angle_deg),
            "[-45, 45]",
        )?;
        check(
            "plant.geometry.areal_density_kg_m2",
            g.areal_density_kg_m2,
            in_open_closed(g.areal_density_kg_m2, 0.0, 10.0),
            "(0, 10]",
        )?;
        check(
            "plant.geometry.payload_distance_ratio",
            g.payload_distance_ratio,
            in_open_closed(g.payload_distance_ratio, 0.0, 100.0),
            "(0, 100]",
        )?;
        check(
            "plant.geometry.aero_centre_chord_fraction",
            g.aero_centre_chord_fraction,
            (0.0..=1.0).contains(&g.aero_centre_chord_fraction),
            "[0, 1]",
        )?;
        check(
            "plant.geometry.payload_mass_kg",
            g.payload_mass_kg,
            in_open_closed(g.payload_mass_kg, 0.0, 10_000.0),
            "(0, 10000]",
        )?;
        for d in g.payload_box_m {
            check(
                "plant.geometry.payload_box_m",
                d,
                in_open_closed(d, 0.0, 10.0),
                "each in (0, 10]",
            )?;
        }
        check(
            "plant.geometry.payload_drag_coefficient",
            g.payload_drag_coefficient,
            (0.0..=10.0).contains(&g.payload_drag_coefficient),
            "[0, 10]",
        )?;
        check(
            "plant.geometry.payload_reference_area_m2",
            g.payload_reference_area_m2,
            (0.0..=100.0).contains(&g.payload_reference_area_m2),
            "[0, 100]",
        )?;
        let a = &self.aero;
        for (k, v) in [
            ("plant.aero.*", a.cd0),
            ("plant.aero.*", a.cd_alpha2),
            ("plant.aero.*", a.cd_delta_s),
            ("plant.aero.*", a.cy_beta),
            ("plant.aero.*", a.cl0),
            ("plant.aero.*", a.cl_alpha),
            ("plant.aero.*", a.cl_delta_s),
            ("plant.aero.*", a.cm0),
            ("plant.aero.*", a.cm_alpha),
            ("plant.aero.*", a.cm_q),
            ("plant.aero.*", a.cl_roll_beta),
            ("plant.aero.*", a.cl_roll_p),
            ("plant.aero.*", a.cl_roll_r),
            ("plant.aero.*", a.cl_roll_delta_a),
            ("plant.aero.*", a.cn_beta),
            ("plant.aero.*", a.cn_p),
            ("plant.aero.*", a.cn_r),
            ("plant.aero.*", a.cn_delta_a),
        ] {
            check(k, v, v.is_finite() && v.abs() <= 100.0, "finite, |value| <= 100")?;
        }
        let e = &self.environment;
        check(
            "plant.environment.gravity_mps2",
            e.gravity_mps2,
            in_open_closed(e.gravity_mps2, 0.0, 30.0),
            "(0, 30]",
        )?;
        check(
            "plant.environment.planet_radius_m",
            e.planet_radius_m,
            in_open_closed(e.planet_radius_m, 0.0, 1e8),
            "(0, 1e8]",
        )?;
        check(
            "plant.environment.surface_density_kg_m3",
            e.surface_density_kg_m3,
            in_open_closed(e.surface_density_kg_m3, 0.0, 100.0),
            "(0, 100]",
        )?;
        check(
            "plant.environment.density_decay_per_km",
            e.density_decay_per_km,
            (0.0..=10.0).contains(&e.density_decay_per_km),
            "[0, 10]",
        )?;
        let w = &self.drift_wind;
        check(
            "plant.drift_wind.a1_mps",
            w.a1_mps,
            (0.0..=200.0).contains(&w.a1_mps),
            "[0, 200]",
        )?;
        check(
            "plant.drift_wind.a2_km",
            w.a2_km,
            (-100.0..=200.0).contains(&w.a2_km),
            "[-100, 200]",
        )?;
        check(
            "plant.drift_wind.a3_km",
            w.a3_km,
            in_open_closed(w.a3_km, 0.0, 200.0),
            "(0, 200]",
        )?;
        check(
            "plant.drift_wind.towards_deg",
            w.towards_deg,
            w.towards_deg.is_finite(),
            "finite",
        )?;
        check(
            "plant.drift_wind.vertical_a1_mps",
            w.vertical_a1_mps,
            w.vertical_a1_mps.abs() <= 50.0,
            "[-50, 50]",
        )?;
        check(
            "plant.drift_wind.vertical_sine_amplitude_mps",
            w.vertical_sine_amplitude_mps,
            (0.0..=50.0).contains(&w.vertical_sine_amplitude_mps),
            "[0, 50]",
        )?;
        check(
            "plant.drift_wind.vertical_sine_wavelength_m",
            w.vertical_sine_wavelength_m,
            w.vertical_sine_wavelength_m > 0.0 && w.vertical_sine_wavelength_m <= 1e6,
            "(0, 1e6]",
        )?;
        check(
            "plant.drift_wind.on_time_s",
            w.on_time_s,
            w.on_time_s >= 0.0 && w.on_time_s.is_finite(),
            "[0, ∞)",
        )?;
        check(
            "plant.drift_wind.off_time_s",
            w.off_time_s,
            w.off_time_s >= w.on_time_s,
            ">= on_time_s",
        )?;
        check(
            "plant.drift_wind.ramp_s",
            w.ramp_s,
            (0.0..=3600.0).contains(&w.ramp_s),
            "[0, 3600]",
        )?;
        let gw = &self.gust_wind;
        check(
            "plant.gust_wind.update_step_s",
            gw.update_step_s,
            in_open_closed(gw.update_step_s, 0.0, 10.0),
            "(0, 10]",
        )?;
        check(
            "plant.gust_wind.bands",
            gw.bands.len() as f64,
            !gw.bands.is_empty(),
            "at least one band",
        )?;
        for pair in gw.bands.windows(2) {
            check(
                "plant.gust_wind.bands.reference_height_m",
                pair[1].reference_height_m,
                pair[1].reference_height_m < pair[0].reference_height_m,
                "strictly decreasing from band to band",
            )?;
        }
        for b in &gw.bands {
            check(
                "plant.gust_wind.bands.sigma_mps",
                b.sigma_mps,
                (0.0..=50.0).contains(&b.sigma_mps),
                "[0, 50]",
            )?;
            check(
                "plant.gust_wind.bands.horizontal_correlation_time_s",
                b.horizontal_correlation_time_s,
                in_open_closed(b.horizontal_correlation_time_s, 0.0, 1e4),
                "(0, 1e4]",
            )?;
            check(
                "plant.gust_wind.bands.vertical_correlation_time_s",
                b.vertical_correlation_time_s,
                in_open_closed(b.vertical_correlation_time_s, 0.0, 1e4),
                "(0, 1e4]",
            )?;
        }
        let ac = &self.actuators;
        for (k, v, hi) in [
            ("plant.actuators.pulley_radius_m", ac.pulley_radius_m, 1.0),
            ("plant.actuators.inertia_kg_m2", ac.inertia_kg_m2, 10.0),
            ("plant.actuators.motor_constant", ac.motor_constant, 10.0),
            ("plant.actuators.resistance_ohm", ac.resistance_ohm, 100.0),
            ("plant.actuators.inductance_h", ac.inductance_h, 1.0),
            ("plant.actuators.max_supply_voltage_v", ac.max_supply_voltage_v, 100.0),
            ("plant.actuators.max_line_travel_m", ac.max_line_travel_m, 1.0),
        ] {
            check(
                k,
                v,
                in_open_closed(v, 0.0, hi),
                "(0, upper bound] (see the parameter's doc)",
            )?;
        }
        check(
            "plant.actuators.damping_nms_per_rad",
            ac.damping_nms_per_rad,
            (0.0..=100.0).contains(&ac.damping_nms_per_rad),
            "[0, 100]",
        )?;
        let s = &self.sensors;
        for (k, v) in [
            ("plant.sensors.nav_position_sigma_m", s.nav_position_sigma_m),
            ("plant.sensors.nav_velocity_sigma_mps", s.nav_velocity_sigma_mps),
            ("plant.sensors.airspeed_sigma_mps", s.airspeed_sigma_mps),
            ("plant.sensors.air_angle_sigma_deg", s.air_angle_sigma_deg),
            ("plant.sensors.attitude_sigma_deg", s.attitude_sigma_deg),
            ("plant.sensors.rate_sigma_dps", s.rate_sigma_dps),
            ("plant.sensors.gyro_sigma_v", s.gyro_sigma_v),
            ("plant.sensors.gyro_sigma_u", s.gyro_sigma_u),
            ("plant.sensors.gyro_scale_factor", s.gyro_scale_factor),
            ("plant.sensors.gyro_initial_bias_dph", s.gyro_initial_bias_dph),
        ] {
            check(k, v, (0.0..=1000.0).contains(&v), "[0, 1000]")?;
        }
        check(
            "plant.sensors.nav_fix_bias_sigma_m",
            s.nav_fix_bias_sigma_m,
            (0.0..=1e5).contains(&s.nav_fix_bias_sigma_m),
            "[0, 1e5]",
        )?;
        check(
            "plant.sensors.nav_fix_bias_walk_m_per_sqrt_s",
            s.nav_fix_bias_walk_m_per_sqrt_s,
            (0.0..=100.0).contains(&s.nav_fix_bias_walk_m_per_sqrt_s),
            "[0, 100]",
        )?;
        let aa = &self.attitude_actuator;
        check(
            "plant.attitude_actuator.wheel_inertia_kg_m2",
            aa.wheel_inertia_kg_m2,
            in_open_closed(aa.wheel_inertia_kg_m2, 0.0, 100.0),
            "(0, 100]",
        )?;
        check(
            "plant.attitude_actuator.wheel_max_torque_nm",
            aa.wheel_max_torque_nm,
            in_open_closed(aa.wheel_max_torque_nm, 0.0, 1000.0),
            "(0, 1000]",
        )?;
        check(
            "plant.attitude_actuator.wheel_max_momentum_nms",
            aa.wheel_max_momentum_nms,
            in_open_closed(aa.wheel_max_momentum_nms, 0.0, 1e5),
            "(0, 1e5]",
        )?;
        let cam = &self.camera;
        for v in cam.position_from_joint_m {
            check(
                "plant.camera.position_from_joint_m",
                v,
                (-10.0..=10.0).contains(&v),
                "each in [-10, 10]",
            )?;
        }
        let [px, py, pz] = cam.position_from_joint_m;
        check(
            "plant.camera.position_from_joint_m",
            (px * px + pz * pz).min(py * py + pz * pz),
            px * px + pz * pz > 0.0 && py * py + pz * pz > 0.0,
            "x²+z² > 0 and y²+z² > 0 (the radii of eq. 12.32-12.33)",
        )?;
        for v in cam.reference_payload_euler_rad {
            check(
                "plant.camera.reference_payload_euler_rad",
                v,
                v.is_finite() && v.abs() <= core::f64::consts::PI,
                "each in [-π, π]",
            )?;
        }
        let pitch = cam.reference_payload_euler_rad[1];
        check(
            "plant.camera.reference_payload_euler_rad[pitch]",
            pitch,
            pitch.abs() < core::f64::consts::FRAC_PI_2,
            "(-π/2, π/2)",
        )?;
        self.target_camera.validate()?;
        self.point_mass.validate()
    }
}

impl TargetCameraParams {
    fn validate(&self) -> Result<(), ParamError> {
        check(
            "plant.target_camera.depression_deg",
            self.depression_deg,
            (-90.0..=90.0).contains(&self.depression_deg),
            "[-90, 90]",
        )?;
        for (k, v) in [
            ("plant.target_camera.image_width_px", self.image_width_px),
            ("plant.target_camera.image_height_px", self.image_height_px),
        ] {
            check(k, f64::from(v), (2..=65_536).contains(&v), "[2, 65536]")?;
        }
        check(
            "plant.target_camera.horizontal_fov_deg",
            self.horizontal_fov_deg,
            in_open_closed(self.horizontal_fov_deg, 0.0, 170.0),
            "(0, 170]",
        )?;
        check(
            "plant.target_camera.latency_s",
            self.latency_s,
            (0.0..=10.0).contains(&self.latency_s),
            "[0, 10]",
        )?;
        check(
            "plant.target_camera.pixel_sigma_px",
            self.pixel_sigma_px,
            (0.0..=100.0).contains(&self.pixel_sigma_px),
            "[0, 100]",
        )?;
        check(
            "plant.target_camera.haze_altitude_m",
            self.haze_altitude_m,
            in_open_closed(self.haze_altitude_m, 0.0, 1e6),
            "(0, 1e6]",
        )?;
        check(
            "plant.target_camera.max_range_m",
            self.max_range_m,
            in_open_closed(self.max_range_m, 0.0, 1e7),
            "(0, 1e7]",
        )?;
        for (k, v) in [
            (
                "plant.target_camera.missed_detection_probability",
                self.missed_detection_probability,
            ),
            (
                "plant.target_camera.false_detection_probability",
                self.false_detection_probability,
            ),
        ] {
            check(k, v, (0.0..=1.0).contains(&v), "[0, 1]")?;
        }
        let n = self.landmarks_ne_m.len();
        check(
            "plant.target_camera.landmarks_ne_m",
            n as f64,
            (1..=interfaces::MAX_LANDMARKS).contains(&n),
            "1 to 4 landmarks (interfaces::MAX_LANDMARKS)",
        )?;
        for v in self.landmarks_ne_m.iter().flatten() {
            check(
                "plant.target_camera.landmarks_ne_m",
                *v,
                v.abs() <= 1e4,
                "each offset in [-1e4, 1e4]",
            )?;
        }
        Ok(())
    }
}

impl PointMassParams {
    fn validate(&self) -> Result<(), ParamError> {
        check(
            "plant.point_mass.lift_coefficient",
            self.lift_coefficient,
            in_open_closed(self.lift_coefficient, 0.0, 10.0),
            "(0, 10]",
        )?;
        check(
            "plant.point_mass.drag_coefficient",
            self.drag_coefficient,
            in_open_closed(self.drag_coefficient, 0.0, 10.0),
            "(0, 10]",
        )?;
        check(
            "plant.point_mass.bank_profile",
            self.bank_profile.len() as f64,
            self.bank_profile.len() <= MAX_BANK_STEPS,
            "at most 16 steps",
        )?;
        let mut previous = f64::NEG_INFINITY;
        for step in &self.bank_profile {
            check(
                "plant.point_mass.bank_profile.start_time_s",
                step.start_time_s,
                step.start_time_s >= 0.0 && step.start_time_s.is_finite() && step.start_time_s > previous,
                "finite, ≥ 0 and increasing from step to step",
            )?;
            check(
                "plant.point_mass.bank_profile.bank_deg",
                step.bank_deg,
                step.bank_deg.abs() < 90.0,
                "(-90, 90)",
            )?;
            previous = step.start_time_s;
        }
        Ok(())
    }
}

impl InitialState {
    /// Check the initial state.
    pub fn validate(&self) -> Result<(), ParamError> {
        check(
            "initial.altitude_m",
            self.altitude_m,
            in_open_closed(self.altitude_m, 0.0, 500_000.0),
            "(0, 500000]",
        )?;
        for v in self.velocity_ned_mps {
            check(
                "initial.velocity_ned_mps",
                v,
                v.abs() <= 1000.0,
                "each in [-1000, 1000]",
            )?;
        }
        for v in self.canopy_euler_deg.iter().chain(self.payload_euler_deg.iter()) {
            check(
                "initial.*_euler_deg",
                *v,
                v.abs() <= 180.0,
                "each in [-180, 180]; pitch within ±89",
            )?;
        }
        for v in [self.canopy_euler_deg[1], self.payload_euler_deg[1]] {
            check("initial.*_euler_deg[pitch]", v, v.abs() < 89.0, "(-89, 89)")?;
        }
        for v in self.canopy_rates_dps.iter().chain(self.payload_rates_dps.iter()) {
            check("initial.*_rates_dps", *v, v.abs() <= 3600.0, "each in [-3600, 3600]")?;
        }
        check(
            "initial.latitude_deg",
            self.latitude_deg,
            self.latitude_deg.abs() < 89.0,
            "(-89, 89)",
        )?;
        check(
            "initial.longitude_deg",
            self.longitude_deg,
            self.longitude_deg.abs() <= 180.0,
            "[-180, 180]",
        )?;
        Ok(())
    }
}
