//! The thesis' 3-DOF point mass in wind axes (3.9–3.10) that `dynamics = "point_mass"`
//! flies: its wind axes, acceleration and the attitude it reports.

use nalgebra::{SVector, Vector3};

use crate::model::{State, STATE_LEN};
use crate::params::PlantParams;

/// Wind axes of an air-relative velocity: x_w along it, y_w horizontal to its right,
/// z_w = x_w × y_w (down for level flight), with γ_a and χ_a (thesis §2.2, 13.1).
pub(super) struct WindAxes {
    pub(super) speed_mps: f64,
    /// cos γ_a, sin γ_a.
    pub(super) cos_gamma: f64,
    pub(super) sin_gamma: f64,
    pub(super) horizontal_mps: f64,
    pub(super) v: Vector3<f64>,
    pub(super) x_w: Vector3<f64>,
    pub(super) y_w: Vector3<f64>,
    pub(super) z_w: Vector3<f64>,
}

impl WindAxes {
    /// The axes of `v`, their angles' sines and cosines taken straight from its
    /// components (the RK4 stages need no angle, only the attitude does).
    pub(super) fn new(v: &Vector3<f64>) -> Self {
        let speed_mps = v.norm();
        let horizontal = v.x.hypot(v.y);
        let (sc, cc) = if horizontal > 0.0 {
            (v.y / horizontal, v.x / horizontal)
        } else {
            (0.0, 1.0)
        };
        let (sg, cg) = if speed_mps > 0.0 {
            (-v.z / speed_mps, horizontal / speed_mps)
        } else {
            (0.0, 1.0)
        };
        Self {
            speed_mps,
            cos_gamma: cg,
            sin_gamma: sg,
            horizontal_mps: horizontal,
            v: *v,
            x_w: Vector3::new(cg * cc, cg * sc, -sg),
            y_w: Vector3::new(-sc, cc, 0.0),
            z_w: Vector3::new(sg * cc, sg * sc, cg),
        }
    }

    /// \[rad\] γ_a, the flight-path angle (positive climbing); 0 at rest.
    pub(super) fn gamma_rad(&self) -> f64 {
        if self.speed_mps > 0.0 {
            (-self.v.z).atan2(self.horizontal_mps)
        } else {
            0.0
        }
    }

    /// \[rad\] χ_a, the heading of the air-relative velocity; 0 when it is vertical.
    pub(super) fn chi_rad(&self) -> f64 {
        if self.horizontal_mps > 0.0 {
            self.v.y.atan2(self.v.x)
        } else {
            0.0
        }
    }
}

/// The wind carries the position (eq. 3.10): ṙ = V_C + W for the position rows of `dx`,
/// and latitude/longitude follow that ground velocity (9.56–9.57).
pub(super) fn advect_position(p: &PlantParams, x: &State, wind: Vector3<f64>, dx: &mut SVector<f64, STATE_LEN>) {
    let r_pos = p.environment.planet_radius_m + x.altitude_m();
    let v = x.velocity_ned_mps + wind;
    dx[0] = v.x;
    dx[1] = v.y;
    dx[2] = v.z;
    dx[3] = v.x / r_pos;
    dx[4] = v.y / (r_pos * x.latitude_rad.cos());
}

/// Mass of the point mass: payload plus canopy fabric ("the mass of the system", 3.9).
pub(super) fn point_mass_kg(p: &PlantParams) -> f64 {
    p.geometry.payload_mass_kg + p.geometry.canopy_fabric_mass_kg()
}

/// [m/s²] NED acceleration of the point mass's air-relative velocity at bank `bank_rad`,
/// and the density: 3.9 in vector form, a = −(D/m)·x_w + (L/m)(sin φ_a·y_w −
/// cos φ_a·z_w) + g·down, whose components along x_w, −z_w and y_w are 3.9's V̇_a,
/// V_a·γ̇_a and V_a·cos γ_a·χ̇_a (checked in the tests).
pub(super) fn point_mass_acceleration(
    p: &PlantParams,
    bank_rad: f64,
    x: &State,
    axes: &WindAxes,
) -> (Vector3<f64>, f64) {
    let rho = crate::environment::density_kg_m3(&p.environment, x.altitude_m());
    let gravity = Vector3::new(0.0, 0.0, p.environment.gravity_mps2);
    if axes.speed_mps <= 0.0 {
        return (gravity, rho);
    }
    let m = point_mass_kg(p);
    let q_s = 0.5 * rho * axes.speed_mps * axes.speed_mps * p.geometry.canopy_area_m2;
    let lift = q_s * p.point_mass.lift_coefficient;
    let drag = q_s * p.point_mass.drag_coefficient;
    let (s_phi, c_phi) = bank_rad.sin_cos();
    let a = axes.x_w * (-drag / m) + (axes.y_w * s_phi - axes.z_w * c_phi) * (lift / m) + gravity;
    (a, rho)
}

/// The attitude a point-mass state reports at bank `phi`: body = wind axes (R_BW = I,
/// §3.2.2), so the Euler angles are [φ_a, γ_a, χ_a] and the body rates follow from γ̇_a,
/// χ̇_a (φ_a is held between the profile's steps) by the Euler kinematics, for canopy and
/// payload alike.
pub(super) fn with_point_mass_attitude(p: &PlantParams, phi: f64, mut x: State) -> State {
    let axes = WindAxes::new(&x.velocity_ned_mps);
    let (a, _) = point_mass_acceleration(p, phi, &x, &axes);
    let (gamma_dot, chi_dot) = if axes.speed_mps > 0.0 {
        let c_gamma = axes.cos_gamma;
        let chi_dot = if c_gamma.abs() > 1e-9 {
            a.dot(&axes.y_w) / (axes.speed_mps * c_gamma)
        } else {
            0.0
        };
        (-a.dot(&axes.z_w) / axes.speed_mps, chi_dot)
    } else {
        (0.0, 0.0)
    };
    let (s_phi, c_phi) = phi.sin_cos();
    let (s_th, c_th) = (axes.sin_gamma, axes.cos_gamma);
    let euler = Vector3::new(phi, axes.gamma_rad(), axes.chi_rad());
    let omega = Vector3::new(
        -chi_dot * s_th,
        gamma_dot * c_phi + chi_dot * c_th * s_phi,
        -gamma_dot * s_phi + chi_dot * c_th * c_phi,
    );
    x.euler_canopy_rad = euler;
    x.euler_payload_rad = euler;
    x.omega_canopy_body_radps = omega;
    x.omega_payload_body_radps = omega;
    x
}
