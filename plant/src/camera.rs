//! Payload camera pointing (thesis §12.3, eq. 12.26–12.33).
//!
//! Readings of the printed equations:
//! 1. 12.26: P_cam is the vector from the joint C to the camera in payload body axes.
//! 2. 12.27 as printed, v_cam = v_C + ω_B × (r_C − r_cam), has the lever arm reversed and
//!    mixes frames (ω_B in payload axes, r in the G frame). Rigid-body kinematics give
//!    ṙ_cam = V_C + T_Bᵀ·(ω_B × P_cam), and with r_cam(0) = r_C(0) + T_B(0)ᵀ·P_cam the
//!    integral of 12.27–12.28 is exactly r_cam − r_C = T_Bᵀ·P_cam at all times. We use this
//!    closed form (no extra states, no drift); plant/tests/camera.rs checks it against the
//!    integrated form over seconds of swinging flight.
//! 3. 12.29–12.31 subtract P_cam from the G-frame offset r_cam − r_C: P_cam there stands for
//!    the camera's nominal offset, which is P_cam itself only if the nominal attitude is
//!    φ = θ = ψ = 0. The thesis' nominal attitude is the trim the controllers of §12.5.2 and
//!    §12.6 hold, φ_d = 0, θ_d = −0.0366 rad, ψ_d = 0: only with that reference can its
//!    ideal-control results (12.58–12.59, |α| ≤ 2.3 mrad while θ_B ≈ θ_d) hold, since a
//!    level reference would put α_x at −36 mrad there. So
//!    Δ = T_Bᵀ·P_cam − T_refᵀ·P_cam (G frame: North, East, Down), with the reference Euler
//!    angles a parameter (default the trim).
//! 4. 12.32–12.33: α_x = 2·asin(Δ_N / (2·√(P_x² + P_z²))), α_y = 2·asin(Δ_E / (2·√(P_y² +
//!    P_z²))): the chord of the camera point's arc about C in the North–Down and East–Down
//!    planes, read as an angle (Δ_N is the North component of that chord, so for a camera
//!    straight below C pitched by δ, α_x = 2·asin(sin δ / 2) = δ − δ³/8 + …). α_x > 0 when the camera point has moved North of its nominal
//!    place (payload pitched up from the reference), α_y > 0 when it has moved East (payload
//!    rolled left). Small angles about a level reference: α_x ≈ δθ·P_z/√(P_x²+P_z²),
//!    α_y ≈ −δφ·P_z/√(P_y²+P_z²), and a yaw δψ gives α_x ≈ −δψ·P_y/√(P_x²+P_z²),
//!    α_y ≈ δψ·P_x/√(P_y²+P_z²). The asin argument is clamped to [−1, 1] (it can pass 1
//!    by a few per cent for rotations near 180°).

use interfaces::thesis;
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::model::rotation_g_to_body;

/// Camera geometry and pointing reference (`[plant.camera]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CameraParams {
    /// \[m\] camera position from joint C, payload body axes, P_cam (eq. 12.26). Default [0.125, 0.125, 0.75], each in [−10, 10], with √(P_x²+P_z²) > 0 and √(P_y²+P_z²) > 0.
    pub position_from_joint_m: [f64; 3],
    /// \[rad\] payload Euler angles [φ, θ, ψ] (3-2-1) at which α_x = α_y = 0: the trim of §12.5.2 (φ_d, θ_d, ψ_d). Default [0, −0.0366, 0], each finite, |θ| < π/2.
    pub reference_payload_euler_rad: [f64; 3],
}

impl Default for CameraParams {
    fn default() -> Self {
        Self {
            position_from_joint_m: thesis::CAMERA_POSITION_FROM_JOINT_M,
            reference_payload_euler_rad: [0.0, thesis::PAYLOAD_TRIM_PITCH_RAD, 0.0],
        }
    }
}

/// \[m\] camera offset from C in the G frame (NED), r_cam − r_C = T_Bᵀ·P_cam (closed form of
/// eq. 12.27–12.28, reading 2), for payload Euler angles `euler_payload_rad` (3-2-1).
#[must_use]
pub fn camera_offset_ned_m(p_cam_body_m: &Vector3<f64>, euler_payload_rad: &Vector3<f64>) -> Vector3<f64> {
    rotation_g_to_body(euler_payload_rad).transpose() * p_cam_body_m
}

/// \[rad\] camera pointing angles (α_x, α_y) of eq. 12.32–12.33 from the G-frame camera
/// displacement Δ (eq. 12.29–12.31) of a camera at `p_cam_body_m`.
#[must_use]
pub fn pointing_from_displacement_rad(p_cam_body_m: &Vector3<f64>, delta_ned_m: &Vector3<f64>) -> (f64, f64) {
    let p = p_cam_body_m;
    let rx = (p.x * p.x + p.z * p.z).sqrt();
    let ry = (p.y * p.y + p.z * p.z).sqrt();
    let chord = |d: f64, r: f64| 2.0 * (d / (2.0 * r)).clamp(-1.0, 1.0).asin();
    (chord(delta_ned_m.x, rx), chord(delta_ned_m.y, ry))
}

/// \[rad\] camera pointing angles (α_x, α_y) (eq. 12.29–12.33, readings 3–4) at payload
/// Euler angles `euler_payload_rad`, relative to the reference attitude `euler_ref_rad`.
#[must_use]
pub fn camera_pointing_rad(
    p_cam_body_m: &Vector3<f64>,
    euler_payload_rad: &Vector3<f64>,
    euler_ref_rad: &Vector3<f64>,
) -> (f64, f64) {
    let delta = camera_offset_ned_m(p_cam_body_m, euler_payload_rad) - camera_offset_ned_m(p_cam_body_m, euler_ref_rad);
    pointing_from_displacement_rad(p_cam_body_m, &delta)
}

impl CameraParams {
    /// \[rad\] (α_x, α_y) at payload Euler angles `euler_payload_rad`.
    #[must_use]
    pub fn pointing_rad(&self, euler_payload_rad: &Vector3<f64>) -> (f64, f64) {
        camera_pointing_rad(
            &Vector3::from(self.position_from_joint_m),
            euler_payload_rad,
            &Vector3::from(self.reference_payload_euler_rad),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pointing_is_zero_at_the_trim_reference_and_not_at_level() {
        let c = CameraParams::default();
        let (ax, ay) = c.pointing_rad(&Vector3::new(0.0, -0.0366, 0.0));
        assert_eq!((ax, ay), (0.0, 0.0));
        // Level payload: pitched up by 0.0366 from the trim, α_x ≈ +0.0366·0.75/0.7603.
        let (ax, _) = c.pointing_rad(&Vector3::zeros());
        assert!((ax - 0.0366 * 0.75 / 0.760_345).abs() < 2e-4, "{ax}");
    }

    #[test]
    fn pitch_up_moves_the_camera_point_north() {
        let p = Vector3::new(0.0, 0.0, 0.75);
        let off = camera_offset_ned_m(&p, &Vector3::new(0.0, 0.1, 0.0));
        assert!((off.x - 0.75 * 0.1f64.sin()).abs() < 1e-15 && (off.z - 0.75 * 0.1f64.cos()).abs() < 1e-15);
        // Straight below C: Δ_N = P_z·sin δ, so α_x = 2·asin(sin δ / 2) = δ − δ³/8 + …
        let (ax, ay) = camera_pointing_rad(&p, &Vector3::new(0.0, 0.1, 0.0), &Vector3::zeros());
        assert!((ax - 2.0 * (0.1f64.sin() / 2.0).asin()).abs() < 1e-15 && ay == 0.0);
        assert!((ax - 0.1).abs() < 1.3e-4);
    }
}
