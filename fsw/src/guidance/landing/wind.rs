//! The wind below: the profile fit of thesis 13.33 (from the forward prediction of
//! §13.1.4), tied to the current estimate.
//!
//! With a fit [a1, a2, a3, θ] the wind at h is w_fit(h) = a1 / (1 + e^((a2 − h)/a3))·[cos θ,
//! sin θ] ([`logistic_wind_mps`]; θ the direction it blows towards). The fit is a
//! least-squares curve over the whole descent, so at the current altitude h₀ it differs from
//! the estimate by a residual r = w_est − w_fit(h₀); the blend adds r·f(h) with
//! f = max(0, 1 − |h − h₀| / band): the wind at h₀ is the estimate, the fit alone holds
//! farther than the band below. Without a fit the current estimate is taken for every
//! altitude (persistence).

use crate::config::{check, ConfigError};
use crate::estimation::wind_prediction::logistic_wind_mps;
use crate::guidance::landing::LandingParams;

/// Parameters of [`WindBlend`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WindBlendParams {
    /// \[m\] band over which the residual fades (landing key `wind_residual_band_m`).
    /// Default 2000, range (0, 1e5].
    pub residual_band_m: f32,
}

impl WindBlendParams {
    /// The blend's share of the landing parameters.
    #[must_use]
    pub fn from_landing(p: &LandingParams) -> Self {
        Self {
            residual_band_m: p.wind_residual_band_m,
        }
    }

    /// Check every parameter.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let b = self.residual_band_m;
        check(
            "fsw.guidance.landing.wind_residual_band_m",
            b,
            b > 0.0 && b <= 1e5,
            "(0, 1e5]",
        )
    }
}

/// What the blend is given.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WindInput {
    /// \[m\] altitude of the estimate.
    pub altitude_m: f32,
    /// \[m/s\] [North, East] wind estimate at `altitude_m` (NaN: unknown, taken as calm).
    pub estimate_ne_mps: [f32; 2],
    /// [a1 \[m/s\], a2 \[km\], a3 \[km\], direction blown towards \[rad\]], as
    /// `interfaces::AtmosphereTelemetry::wind_profile_fit`; NaN (or a3 ≤ 0): no fit.
    pub profile_fit: [f32; 4],
}

/// The wind model below the vehicle for one plan ([`WindBelow::at`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WindBelow {
    /// The profile fit is used (else the estimate is held at every altitude).
    pub has_fit: bool,
    /// [a1, a2, a3, θ] when `has_fit`.
    fit: [f32; 4],
    /// (cos θ, sin θ).
    dir: (f32, f32),
    /// \[m\] altitude of the estimate.
    altitude_m: f32,
    /// \[m/s\] residual r (or, without a fit, the estimate).
    residual_ne_mps: [f32; 2],
    /// \[m\] fading band.
    band_m: f32,
}

impl WindBelow {
    /// No wind at any altitude.
    pub const CALM: Self = Self {
        has_fit: false,
        fit: [0.0; 4],
        dir: (1.0, 0.0),
        altitude_m: 0.0,
        residual_ne_mps: [0.0; 2],
        band_m: 1.0,
    };

    /// \[m/s\] [North, East] wind at `altitude_m`.
    #[must_use]
    pub fn at(&self, altitude_m: f32) -> [f32; 2] {
        if !self.has_fit {
            return self.residual_ne_mps;
        }
        let [a1, a2, a3, _] = self.fit;
        let w = logistic_wind_mps(a1, a2, a3, altitude_m);
        let f = (1.0 - (altitude_m - self.altitude_m).abs() / self.band_m).max(0.0);
        [
            w * self.dir.0 + f * self.residual_ne_mps[0],
            w * self.dir.1 + f * self.residual_ne_mps[1],
        ]
    }
}

/// The blend. Stateless (each step depends on its input alone); [`WindBlend::reset`] has
/// nothing to clear.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WindBlend {
    params: WindBlendParams,
}

impl WindBlend {
    /// The blend with its parameters, checked.
    pub fn new(params: &WindBlendParams) -> Result<Self, ConfigError> {
        params.validate()?;
        Ok(Self::from_checked(params))
    }

    /// [`WindBlend::new`] for parameters already checked.
    #[must_use]
    pub(crate) fn from_checked(params: &WindBlendParams) -> Self {
        Self { params: *params }
    }

    /// Back to the state after `new` (nothing held).
    pub fn reset(&mut self) {}

    /// The wind below for this input (two `expf` at most).
    #[must_use]
    pub fn step(&self, input: &WindInput) -> WindBelow {
        let e = input.estimate_ne_mps;
        let est = if e[0].is_finite() && e[1].is_finite() {
            e
        } else {
            [0.0; 2]
        };
        let [a1, a2, a3, th] = input.profile_fit;
        let w0 = logistic_wind_mps(a1, a2, a3, input.altitude_m);
        if !(w0.is_finite() && th.is_finite()) {
            return WindBelow {
                residual_ne_mps: est,
                ..WindBelow::CALM
            };
        }
        let (s, c) = libm::sincosf(th);
        WindBelow {
            has_fit: true,
            fit: input.profile_fit,
            dir: (c, s),
            altitude_m: input.altitude_m,
            residual_ne_mps: [est[0] - w0 * c, est[1] - w0 * s],
            band_m: self.params.residual_band_m,
        }
    }
}
