//! Small math shared by the fsw's components, each defined once.
//!
//! **Attitude convention (everywhere in fsw).** Euler angles are `[φ, θ, ψ]` (roll, pitch,
//! yaw), sequence 3-2-1: from the local NED frame G, yaw ψ about z, then pitch θ about the
//! new y, then roll φ about the new x. The rotation [`rotation_g_to_body`] is *passive*: it
//! gives a vector's body-frame components from its G components, v_B = T·v_G (thesis
//! eq. 9.24); v_G = Tᵀ·v_B. Body rates ω = [p, q, r] map to Euler rates by
//! [`euler_rate_matrix`] (thesis eq. 9.25). Angles in radians, ψ from North, positive
//! clockwise seen from above.

use nalgebra::Matrix3;

/// |cos θ| below which the Euler kinematics are singular (gimbal lock at θ = ±90°) and
/// [`euler_rate_matrix`] gives `None`.
pub const MIN_COS_THETA: f32 = 1.0e-3;

/// Wrap an angle to (−π, π].
///
/// ```
/// use core::f32::consts::PI;
/// use fsw::math::wrap_pi;
/// assert_eq!(wrap_pi(0.5), 0.5);
/// assert!((wrap_pi(3.0 * PI / 2.0) + PI / 2.0).abs() < 1e-6);
/// assert_eq!(wrap_pi(-PI), PI); // half-open: −π maps to +π
/// assert!((wrap_pi(-7.0 * PI) - PI).abs() < 1e-5);
/// ```
#[must_use]
pub fn wrap_pi(a: f32) -> f32 {
    let two_pi = core::f32::consts::TAU;
    let mut w = a % two_pi;
    if w <= -core::f32::consts::PI {
        w += two_pi;
    } else if w > core::f32::consts::PI {
        w -= two_pi;
    }
    w
}

/// `true` when every value is finite (no NaN, no ±∞); `true` for an empty slice.
///
/// ```
/// use fsw::math::all_finite;
/// assert!(all_finite(&[0.0, -1.5e30]));
/// assert!(!all_finite(&[1.0, f32::NAN]));
/// assert!(!all_finite(&[f32::INFINITY]));
/// ```
#[must_use]
pub fn all_finite(values: &[f32]) -> bool {
    values.iter().all(|v| v.is_finite())
}

/// Euler-rate matrix E(φ, θ) of the 3-2-1 convention (thesis eq. 9.25): body rates
/// [p, q, r] → Euler rates [φ̇, θ̇, ψ̇] = E·ω,
/// E = [[1, sφ tθ, cφ tθ], [0, cφ, −sφ], [0, sφ/cθ, cφ/cθ]].
/// `None` where |cos θ| < [`MIN_COS_THETA`].
///
/// ```
/// use fsw::math::euler_rate_matrix;
/// // Level: the Euler rates are the body rates.
/// let e = euler_rate_matrix(&[0.0, 0.0, 1.0]).unwrap();
/// assert_eq!(e, nalgebra::Matrix3::identity());
/// // Banked 90° right: a body pitch rate q turns the heading (ψ̇ = q sφ / cθ).
/// let e = euler_rate_matrix(&[core::f32::consts::FRAC_PI_2, 0.0, 0.0]).unwrap();
/// assert!((e[(2, 1)] - 1.0).abs() < 1e-6);
/// assert!(euler_rate_matrix(&[0.0, core::f32::consts::FRAC_PI_2, 0.0]).is_none());
/// ```
#[must_use]
pub fn euler_rate_matrix(euler_rad: &[f32; 3]) -> Option<Matrix3<f32>> {
    let (sp, cp) = libm::sincosf(euler_rad[0]);
    let (st, ct) = libm::sincosf(euler_rad[1]);
    if ct.abs() < MIN_COS_THETA {
        return None;
    }
    let tt = st / ct;
    Some(Matrix3::new(1.0, sp * tt, cp * tt, 0.0, cp, -sp, 0.0, sp / ct, cp / ct))
}

/// Rotation T(φ, θ, ψ) from G to a body frame (thesis eq. 9.24), 3-2-1, passive:
/// v_body = T·v_G, v_G = Tᵀ·v_body.
///
/// ```
/// use fsw::math::rotation_g_to_body;
/// use nalgebra::Vector3;
/// // Heading East (ψ = 90°): North is on the body's left (−y).
/// let t = rotation_g_to_body(&[0.0, 0.0, core::f32::consts::FRAC_PI_2]);
/// let north_in_body = t * Vector3::new(1.0, 0.0, 0.0);
/// assert!((north_in_body - Vector3::new(0.0, -1.0, 0.0)).norm() < 1e-6);
/// // Pitched up 10°: the body x axis points 10° above the horizon (−z in NED).
/// let t = rotation_g_to_body(&[0.0, 10f32.to_radians(), 0.0]);
/// assert!((t.transpose() * Vector3::x()).z < -0.17);
/// ```
#[must_use]
pub fn rotation_g_to_body(euler_rad: &[f32; 3]) -> Matrix3<f32> {
    let (sf, cf) = libm::sincosf(euler_rad[0]);
    let (st, ct) = libm::sincosf(euler_rad[1]);
    let (sp, cp) = libm::sincosf(euler_rad[2]);
    Matrix3::new(
        cp * ct,
        sp * ct,
        -st,
        cp * st * sf - sp * cf,
        sp * st * sf + cp * cf,
        ct * sf,
        cp * st * cf + sp * sf,
        sp * st * cf - cp * sf,
        ct * cf,
    )
}
