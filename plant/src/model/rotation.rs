//! Cross-product matrix, G → body rotation and Euler-angle rates (eq. 9.3–9.10, 9.24,
//! 9.54–9.55).

use nalgebra::{Matrix3, Vector3};

/// Skew-symmetric matrix S(r) with S(r)·x = r × x (eq. 9.3, 9.4, 9.9, 9.10).
#[must_use]
pub fn skew(r: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -r.z, r.y, r.z, 0.0, -r.x, -r.y, r.x, 0.0)
}

/// Sines and cosines of a set of Euler angles [φ, θ, ψ], computed once and shared by the
/// rotation matrix and the Euler-angle rates of one evaluation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EulerTrig {
    sf: f64,
    cf: f64,
    st: f64,
    ct: f64,
    sp: f64,
    cp: f64,
}

impl EulerTrig {
    /// The sines and cosines of `euler` = [φ, θ, ψ] \[rad\].
    #[must_use]
    pub fn new(euler: &Vector3<f64>) -> Self {
        let (sf, cf) = euler.x.sin_cos();
        let (st, ct) = euler.y.sin_cos();
        let (sp, cp) = euler.z.sin_cos();
        Self { sf, cf, st, ct, sp, cp }
    }

    /// T(φ, θ, ψ), G → body (eq. 9.24); see [`rotation_g_to_body`].
    #[must_use]
    pub fn rotation_g_to_body(&self) -> Matrix3<f64> {
        let Self { sf, cf, st, ct, sp, cp } = *self;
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

    /// Euler-angle rates from body rates `omega` [rad/s] (eq. 9.54 / 9.55); see [`euler_rates`].
    #[must_use]
    pub fn euler_rates(&self, omega: &Vector3<f64>) -> Vector3<f64> {
        let Self { sf, cf, st, ct, .. } = *self;
        let (p, q, r) = (omega.x, omega.y, omega.z);
        let qr = q * sf + r * cf;
        Vector3::new(p + qr * st / ct, q * cf - r * sf, qr / ct)
    }
}

/// Rotation matrix T(φ, θ, ψ) from the geographical frame G to a body frame (eq. 9.24 /
/// 2.3): 3-2-1 sequence, passive (maps G components to body components).
#[must_use]
pub fn rotation_g_to_body(euler: &Vector3<f64>) -> Matrix3<f64> {
    EulerTrig::new(euler).rotation_g_to_body()
}

/// Euler-angle rates from body rates (eq. 9.54 / 9.55).
#[must_use]
pub fn euler_rates(euler: &Vector3<f64>, omega: &Vector3<f64>) -> Vector3<f64> {
    EulerTrig::new(euler).euler_rates(omega)
}
