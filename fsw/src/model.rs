//! On-board model of the canopy + payload dynamics (thesis eq. 9.48 in the form 10.2,
//! A·x = B0 + B_δa·δa), held by the flight software with its own parameters, in f32.
//!
//! It follows the readings of the truth model (docs/model.md, model notes) so that with equal
//! parameters the inversion is exact; the truth can be dispersed away from it.

use interfaces::thesis;
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

use crate::config::{check, ConfigError};

/// Vehicle parameters known on board (defaults: thesis Table 9.1, §5.1, §2.1, from
/// [`interfaces::thesis`] rounded to f32; a test checks them against the f32 literals
/// they replaced, bit for bit).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct VehicleParams {
    /// \[m²\] canopy area S. Default 3.14, range (0, 1000].
    pub canopy_area_m2: f32,
    /// \[m\] span b. Default 3.07, range (0, 100].
    pub span_m: f32,
    /// \[m\] chord c. Default 1.02, range (0, 100].
    pub chord_m: f32,
    /// \[m\] thickness t. Default 0.075, range (0, chord).
    pub thickness_m: f32,
    /// \[m\] arc height a. Default 0.164, range [0, span).
    pub arc_height_m: f32,
    /// \[m\] line length R. Default 1.84, range (0, 100].
    pub line_length_m: f32,
    /// \[deg\] rigging angle μ. Default −12, range [−45, 45].
    pub rigging_angle_deg: f32,
    /// [kg/m²] canopy areal density. Default 0.45, range (0, 10].
    pub areal_density_kg_m2: f32,
    /// R_P / R_B (eq. 9.67). Default 4, range (0, 100].
    pub payload_distance_ratio: f32,
    /// x_pa / c, aerodynamic centre aft of P (eq. 9.68). Default 0.25, range [0, 1].
    pub aero_centre_chord_fraction: f32,
    /// \[kg\] payload mass. Default 200, range (0, 10000].
    pub payload_mass_kg: f32,
    /// \[m\] payload box [W, D, H]. Default [0.5, 0.5, 0.5].
    pub payload_box_m: [f32; 3],
    /// Payload drag coefficient. Default 0.4, range [0, 10].
    pub payload_drag_coefficient: f32,
    /// \[m²\] payload reference area. Default 0.25, range [0, 100].
    pub payload_reference_area_m2: f32,
    /// [m/s²] gravity. Default 1.352, range (0, 30].
    pub gravity_mps2: f32,
    /// [kg/m³] surface density ρ0 of ρ0·e^(−k·h\[km\]). Default 5.43, range (0, 100].
    pub surface_density_kg_m3: f32,
    /// [1/km] density decay k. Default 0.0512, range [0, 10].
    pub density_decay_per_km: f32,
    /// Aerodynamic coefficients [CD0, CDα², CY_β, CL0, CLα, Cm0, Cmα, Cmq, Clβ, Clp, Clr,
    /// Clδa, Cnβ, Cnp, Cnr, Cnδa] (§5.1; δs is not used by guidance).
    pub aero: [f32; 16],
}

impl Default for VehicleParams {
    fn default() -> Self {
        Self {
            canopy_area_m2: thesis::CANOPY_AREA_M2 as f32,
            span_m: thesis::CANOPY_SPAN_M as f32,
            chord_m: thesis::CANOPY_CHORD_M as f32,
            thickness_m: thesis::CANOPY_THICKNESS_M as f32,
            arc_height_m: thesis::CANOPY_ARC_HEIGHT_M as f32,
            line_length_m: thesis::LINE_LENGTH_M as f32,
            rigging_angle_deg: thesis::RIGGING_ANGLE_DEG as f32,
            areal_density_kg_m2: thesis::CANOPY_AREAL_DENSITY_KG_M2 as f32,
            payload_distance_ratio: thesis::PAYLOAD_DISTANCE_RATIO as f32,
            aero_centre_chord_fraction: thesis::AERO_CENTRE_CHORD_FRACTION as f32,
            payload_mass_kg: thesis::PAYLOAD_MASS_KG as f32,
            payload_box_m: thesis::PAYLOAD_BOX_M.map(|d| d as f32),
            payload_drag_coefficient: thesis::PAYLOAD_DRAG_COEFFICIENT as f32,
            payload_reference_area_m2: thesis::PAYLOAD_REFERENCE_AREA_M2 as f32,
            gravity_mps2: thesis::TITAN_GRAVITY_MPS2 as f32,
            surface_density_kg_m3: thesis::TITAN_SURFACE_DENSITY_KG_M3 as f32,
            density_decay_per_km: thesis::TITAN_DENSITY_DECAY_PER_KM as f32,
            aero: [
                thesis::AERO_CD0,
                thesis::AERO_CD_ALPHA2_PER_RAD2,
                thesis::AERO_CY_BETA_PER_RAD,
                thesis::AERO_CL0,
                thesis::AERO_CL_ALPHA_PER_RAD,
                thesis::AERO_CM0,
                thesis::AERO_CM_ALPHA_PER_RAD,
                thesis::AERO_CM_Q,
                thesis::AERO_CL_ROLL_BETA_PER_RAD,
                thesis::AERO_CL_ROLL_P,
                thesis::AERO_CL_ROLL_R,
                thesis::AERO_CL_ROLL_DELTA_A_PER_M,
                thesis::AERO_CN_BETA_PER_RAD,
                thesis::AERO_CN_P,
                thesis::AERO_CN_R,
                thesis::AERO_CN_DELTA_A_PER_M,
            ]
            .map(|k| k as f32),
        }
    }
}

impl VehicleParams {
    /// Check every parameter.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let oc = |v: f32, hi: f32| v > 0.0 && v <= hi;
        check(
            "fsw.vehicle.canopy_area_m2",
            self.canopy_area_m2,
            oc(self.canopy_area_m2, 1000.0),
            "(0, 1000]",
        )?;
        check("fsw.vehicle.span_m", self.span_m, oc(self.span_m, 100.0), "(0, 100]")?;
        check("fsw.vehicle.chord_m", self.chord_m, oc(self.chord_m, 100.0), "(0, 100]")?;
        check(
            "fsw.vehicle.thickness_m",
            self.thickness_m,
            self.thickness_m > 0.0 && self.thickness_m < self.chord_m,
            "(0, chord_m)",
        )?;
        check(
            "fsw.vehicle.arc_height_m",
            self.arc_height_m,
            self.arc_height_m >= 0.0 && self.arc_height_m < self.span_m,
            "[0, span_m)",
        )?;
        check(
            "fsw.vehicle.line_length_m",
            self.line_length_m,
            oc(self.line_length_m, 100.0) && self.span_m / (2.0 * self.line_length_m) < core::f32::consts::FRAC_PI_2,
            "(0, 100] and span_m / (2 line_length_m) < π/2",
        )?;
        check(
            "fsw.vehicle.rigging_angle_deg",
            self.rigging_angle_deg,
            self.rigging_angle_deg.abs() <= 45.0,
            "[-45, 45]",
        )?;
        check(
            "fsw.vehicle.areal_density_kg_m2",
            self.areal_density_kg_m2,
            oc(self.areal_density_kg_m2, 10.0),
            "(0, 10]",
        )?;
        check(
            "fsw.vehicle.payload_distance_ratio",
            self.payload_distance_ratio,
            oc(self.payload_distance_ratio, 100.0),
            "(0, 100]",
        )?;
        check(
            "fsw.vehicle.aero_centre_chord_fraction",
            self.aero_centre_chord_fraction,
            (0.0..=1.0).contains(&self.aero_centre_chord_fraction),
            "[0, 1]",
        )?;
        check(
            "fsw.vehicle.payload_mass_kg",
            self.payload_mass_kg,
            oc(self.payload_mass_kg, 10_000.0),
            "(0, 10000]",
        )?;
        for d in self.payload_box_m {
            check("fsw.vehicle.payload_box_m", d, oc(d, 10.0), "each in (0, 10]")?;
        }
        check(
            "fsw.vehicle.payload_drag_coefficient",
            self.payload_drag_coefficient,
            (0.0..=10.0).contains(&self.payload_drag_coefficient),
            "[0, 10]",
        )?;
        check(
            "fsw.vehicle.payload_reference_area_m2",
            self.payload_reference_area_m2,
            (0.0..=100.0).contains(&self.payload_reference_area_m2),
            "[0, 100]",
        )?;
        check(
            "fsw.vehicle.gravity_mps2",
            self.gravity_mps2,
            oc(self.gravity_mps2, 30.0),
            "(0, 30]",
        )?;
        check(
            "fsw.vehicle.surface_density_kg_m3",
            self.surface_density_kg_m3,
            oc(self.surface_density_kg_m3, 100.0),
            "(0, 100]",
        )?;
        check(
            "fsw.vehicle.density_decay_per_km",
            self.density_decay_per_km,
            (0.0..=10.0).contains(&self.density_decay_per_km),
            "[0, 10]",
        )?;
        for c in self.aero {
            check(
                "fsw.vehicle.aero",
                c,
                c.is_finite() && c.abs() <= 100.0,
                "each finite, |value| <= 100",
            )?;
        }
        check(
            "fsw.vehicle.aero[Cnδa]",
            self.aero[15],
            self.aero[15] != 0.0,
            "non-zero (the NDI law divides by it)",
        )?;
        Ok(())
    }
}

/// The vehicle state the model is evaluated at (as known on board).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModelState {
    /// \[m\] altitude of C.
    pub altitude_m: f32,
    /// \[rad\] canopy Euler angles [φ, θ, ψ].
    pub euler_canopy_rad: [f32; 3],
    /// [rad/s] canopy body rates.
    pub omega_canopy_radps: [f32; 3],
    /// \[rad\] payload Euler angles.
    pub euler_payload_rad: [f32; 3],
    /// [rad/s] payload body rates.
    pub omega_payload_radps: [f32; 3],
    /// [m/s] air-relative velocity of P in canopy body axes (from airspeed, α, β).
    pub air_velocity_canopy_body_mps: [f32; 3],
    /// \[rad\] canopy heading ψ_P unwrapped (continuous across ±π since the first sample);
    /// the heading law compares it with the (continuous) heading command.
    pub heading_continuous_rad: f32,
}

/// ṙ_P as an affine function of δa: ṙ_P = `r_dot_free` + `r_dot_per_delta_a`·δa
/// (thesis 10.13: a(9)·B0 and a(9)·B_δa).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct YawAccelAffine {
    /// [rad/s²] a(9)·B0.
    pub r_dot_free: f32,
    /// [rad/s²/m] a(9)·B_δa.
    pub r_dot_per_delta_a: f32,
}

fn skew(r: &Vector3<f32>) -> Matrix3<f32> {
    Matrix3::new(0.0, -r.z, r.y, r.z, 0.0, -r.x, -r.y, r.x, 0.0)
}

use crate::math::rotation_g_to_body;

/// Derived once from [`VehicleParams`].
#[derive(Debug, Clone, PartialEq)]
pub struct OnboardModel {
    p: VehicleParams,
    r_cp: Vector3<f32>,
    r_cb: Vector3<f32>,
    x_pa: f32,
    canopy_mass: f32,
    enclosed_volume: f32,
    payload_volume: f32,
    inv_inertia_b: Matrix3<f32>,
    canopy_inertia_per_kg: Matrix3<f32>,
    apparent_mass_per_rho: Vector3<f32>,
    apparent_inertia_per_rho: Vector3<f32>,
}

impl OnboardModel {
    /// \[m\] r_CP, joint C → canopy mass centre P, canopy body axes (eq. 9.1).
    #[must_use]
    pub fn r_cp_m(&self) -> [f32; 3] {
        [self.r_cp.x, self.r_cp.y, self.r_cp.z]
    }

    /// Build from validated parameters.
    #[must_use]
    pub fn new(p: &VehicleParams) -> Self {
        let (b, c, t, a) = (p.span_m, p.chord_m, p.thickness_m, p.arc_height_m);
        let mu = p.rigging_angle_deg.to_radians();
        let eps = b / (2.0 * p.line_length_m);
        let r_p = p.line_length_m * libm::cosf(eps);
        let (smu, cmu) = libm::sincosf(mu);
        let r_cp = Vector3::new(-r_p * smu, 0.0, -r_p * cmu); // eq. 9.1
        let r_cb = Vector3::new(0.0, 0.0, r_p / p.payload_distance_ratio); // eq. 9.2
        let [w, d, h] = p.payload_box_m;
        let m_b = p.payload_mass_kg;
        let ib = Vector3::new(
            m_b / 12.0 * (w * w + h * h),
            m_b / 12.0 * (d * d + h * h),
            m_b / 12.0 * (d * d + w * w),
        );
        let inv_inertia_b = Matrix3::from_diagonal(&Vector3::new(1.0 / ib.x, 1.0 / ib.y, 1.0 / ib.z)); // eq. 9.12
        let b_p = 2.0 * p.line_length_m * libm::sinf(eps);
        let (jxx0, jyy0, jzz0) = (
            (b_p * b_p + t * t) / 12.0,
            (c * c + t * t) / 12.0,
            (b_p * b_p + c * c) / 12.0,
        );
        let jxx = cmu * cmu * jxx0 + smu * smu * jzz0;
        let jzz = smu * smu * jxx0 + cmu * cmu * jzz0;
        let jxz = -smu * cmu * (jzz0 - jxx0);
        let canopy_inertia_per_kg = Matrix3::new(jxx, 0.0, jxz, 0.0, jyy0, 0.0, jxz, 0.0, jzz); // eq. 9.13
        let ar = b / c;
        let (a2, t2) = ((a / b) * (a / b), (t / c) * (t / c));
        let apparent_mass_per_rho = Vector3::new(
            0.666 * (1.0 + 8.0 / 3.0 * a2) * t * t * b,
            0.267 * (1.0 + 2.0 * a2 / t2 * ar * ar * (1.0 - t2)) * t * t * c,
            0.785 * libm::sqrtf(1.0 + 2.0 * a2 * (1.0 - t2)) * ar / (1.0 + ar) * c * c * b,
        ); // eq. 9.18–9.20
        let apparent_inertia_per_rho = Vector3::new(
            0.055 * ar / (1.0 + ar) * c * c * b * b * b,
            0.0308 * ar / (1.0 + ar)
                * (1.0 + core::f32::consts::PI / 6.0 * (1.0 + ar) * ar * a2 * t2)
                * c
                * c
                * c
                * c
                * b,
            0.0555 * (1.0 + 8.0 * a2) * t * t * b * b * b,
        ); // eq. 9.21–9.23
        Self {
            p: p.clone(),
            r_cp,
            r_cb,
            x_pa: p.aero_centre_chord_fraction * c,
            canopy_mass: p.areal_density_kg_m2 * p.canopy_area_m2,
            enclosed_volume: 0.09 * b * c * c,
            payload_volume: w * d * h,
            inv_inertia_b,
            canopy_inertia_per_kg,
            apparent_mass_per_rho,
            apparent_inertia_per_rho,
        }
    }

    /// [kg/m³] density at altitude (thesis §2.1).
    #[must_use]
    pub fn density(&self, altitude_m: f32) -> f32 {
        self.p.surface_density_kg_m3 * libm::expf(-self.p.density_decay_per_km * altitude_m * 1e-3)
    }

    /// ṙ_P as an affine function of δa at state `x` (thesis 10.2–10.9, 10.13), solving
    /// eq. 9.48 for the two right-hand sides B0 and B_δa by block elimination.
    /// `None` when the state is degenerate (no airspeed, singular system, non-finite).
    #[must_use]
    pub fn yaw_accel_affine(&self, x: &ModelState) -> Option<YawAccelAffine> {
        let p = &self.p;
        let k = &p.aero;
        let g = p.gravity_mps2;
        let rho = self.density(x.altitude_m);
        let t_p = rotation_g_to_body(&x.euler_canopy_rad);
        let t_b = rotation_g_to_body(&x.euler_payload_rad);
        let w_p = Vector3::from(x.omega_canopy_radps);
        let w_b = Vector3::from(x.omega_payload_radps);
        let om_p = skew(&w_p);
        let om_b = skew(&w_b);
        let m_b = p.payload_mass_kg;
        let m_p = self.canopy_mass + rho * self.enclosed_volume;
        let m_f = Matrix3::from_diagonal(&(self.apparent_mass_per_rho * rho));
        let mass_p = Matrix3::from_diagonal_element(m_p) + m_f;
        let inertia_p =
            self.canopy_inertia_per_kg * m_p + Matrix3::from_diagonal(&(self.apparent_inertia_per_rho * rho));
        let inertia_b_inv = self.inv_inertia_b;
        let inertia_b = inertia_b_inv.try_inverse()?;

        // Air-relative velocities (eq. 9.34, 9.36): v_P from air data, v_B through C.
        let v_p = Vector3::from(x.air_velocity_canopy_body_mps);
        let v_c_rel_ned = t_p.transpose() * (v_p - om_p * self.r_cp);
        let v_b = t_b * v_c_rel_ned + om_b * self.r_cb;
        let speed_p = v_p.norm();
        if speed_p < 0.1 {
            return None;
        }
        let speed_b = v_b.norm();
        let alpha = libm::atan2f(v_p.z, v_p.x);
        let beta = libm::asinf((v_p.y / speed_p).clamp(-1.0, 1.0));
        let q_s = 0.5 * rho * speed_p * speed_p * p.canopy_area_m2;
        let (b, c) = (p.span_m, p.chord_m);
        let cd = k[0] + k[1] * alpha * alpha;
        let cl = k[3] + k[4] * alpha;
        let cx = (-cd * v_p.x + cl * v_p.z) / speed_p;
        let cz = (-cd * v_p.z - cl * v_p.x) / speed_p;
        let cy = k[2] * beta;
        let hb = b / (2.0 * speed_p);
        let hc = c / (2.0 * speed_p);
        let c_roll = k[8] * beta + hb * k[9] * w_p.x + hb * k[10] * w_p.z;
        let c_pitch = k[5] + k[6] * alpha + hc * k[7] * w_p.y;
        let c_yaw = k[12] * beta + hb * k[13] * w_p.x + hb * k[14] * w_p.z;
        let f_ap = Vector3::new(cx, cy, cz) * q_s;
        let m_a0 = Vector3::new(b * c_roll, c * c_pitch + self.x_pa * cz, b * c_yaw) * q_s; // eq. 10.8
        let f_ab = v_b * (-0.5 * rho * speed_b * p.payload_reference_area_m2 * p.payload_drag_coefficient);
        let down_p = Vector3::new(t_p[(0, 2)], t_p[(1, 2)], t_p[(2, 2)]);
        let down_b = Vector3::new(t_b[(0, 2)], t_b[(1, 2)], t_b[(2, 2)]);
        let f_gp = down_p * ((m_p - rho * self.enclosed_volume) * g);
        let f_gb = down_b * ((m_b - rho * self.payload_volume) * g);

        // B0 (eq. 10.4–10.7, with the readings of the truth model) and B_δa (eq. 10.9).
        let b1 = f_ab + f_gb - (om_b * (om_b * self.r_cb)) * m_b;
        let b2 = f_ap + f_gp - mass_p * (om_p * (om_p * self.r_cp)) + m_f * (om_p * v_p) - om_p * (m_f * v_p);
        let b3 = -om_b * (inertia_b * w_b);
        let b4 = m_a0 - om_p * (inertia_p * w_p);
        let b4_delta = Vector3::new(b * k[11], 0.0, b * k[15]) * q_s;

        // Block elimination of eq. 9.48 (see the truth model), for both right-hand sides.
        let s_cb = skew(&self.r_cb);
        let s_cp = skew(&self.r_cp);
        let inv_ip = inertia_p.try_inverse()?;
        let id = Matrix3::identity();
        let k_b = (id - (s_cb * inertia_b_inv * s_cb) * m_b) * t_b;
        let l_p = (mass_p * (s_cp * inv_ip * s_cp) - id) * t_p;
        let gm = mass_p * t_p * t_b.transpose() / m_b;
        let schur_inv = (l_p - gm * k_b).try_inverse()?;
        let r_dot = |b1: Vector3<f32>, b2: Vector3<f32>, b3: Vector3<f32>, b4: Vector3<f32>| -> f32 {
            let c1 = b1 + s_cb * (inertia_b_inv * b3) * m_b;
            let c2 = b2 + mass_p * (s_cp * (inv_ip * b4));
            let f_c = schur_inv * (c2 - gm * c1);
            (inv_ip * (b4 - s_cp * (t_p * f_c))).z
        };
        let z = Vector3::zeros();
        let free = r_dot(b1, b2, b3, b4);
        let per = r_dot(z, z, z, b4_delta);
        (free.is_finite() && per.is_finite()).then_some(YawAccelAffine {
            r_dot_free: free,
            r_dot_per_delta_a: per,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The defaults taken from `interfaces::thesis` (f64, `as f32`) are bit for bit the f32
    /// literals this file held before (a decimal rounded to f64 then to f32 can differ from
    /// the decimal rounded to f32 directly; none of these does).
    #[test]
    #[allow(clippy::approx_constant)] // S = 3.14 m² (Table 9.1), not π
    fn defaults_are_the_former_f32_literals_bit_for_bit() {
        let p = VehicleParams::default();
        let scalars: [(&str, f32, f32); 16] = [
            ("canopy_area_m2", p.canopy_area_m2, 3.14),
            ("span_m", p.span_m, 3.07),
            ("chord_m", p.chord_m, 1.02),
            ("thickness_m", p.thickness_m, 0.075),
            ("arc_height_m", p.arc_height_m, 0.164),
            ("line_length_m", p.line_length_m, 1.84),
            ("rigging_angle_deg", p.rigging_angle_deg, -12.0),
            ("areal_density_kg_m2", p.areal_density_kg_m2, 0.45),
            ("payload_distance_ratio", p.payload_distance_ratio, 4.0),
            ("aero_centre_chord_fraction", p.aero_centre_chord_fraction, 0.25),
            ("payload_mass_kg", p.payload_mass_kg, 200.0),
            ("payload_drag_coefficient", p.payload_drag_coefficient, 0.4),
            ("payload_reference_area_m2", p.payload_reference_area_m2, 0.25),
            ("gravity_mps2", p.gravity_mps2, 1.352),
            ("surface_density_kg_m3", p.surface_density_kg_m3, 5.43),
            ("density_decay_per_km", p.density_decay_per_km, 0.0512),
        ];
        for (name, ours, literal) in scalars {
            assert_eq!(ours.to_bits(), literal.to_bits(), "{name}: {ours:e} vs {literal:e}");
        }
        let payload_box: [f32; 3] = [0.5, 0.5, 0.5];
        for (i, (ours, literal)) in p.payload_box_m.iter().zip(payload_box).enumerate() {
            assert_eq!(ours.to_bits(), literal.to_bits(), "payload_box_m[{i}]");
        }
        let aero: [f32; 16] = [
            0.25, 0.12, -0.23, 0.091, 0.90, 0.35, -0.72, -1.49, -0.0036, -0.84, -0.082, -0.0035, -0.0015, -0.082,
            -0.27, 0.0115,
        ];
        for (i, (ours, literal)) in p.aero.iter().zip(aero).enumerate() {
            assert_eq!(ours.to_bits(), literal.to_bits(), "aero[{i}]: {ours:e} vs {literal:e}");
        }
    }
}
