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
//!
//! The residual holds the gust of the moment (Table 12.1: σ ≈ 0.87 m/s, correlated over
//! T_vh ≈ 35 s), which does not persist down the band: it is split into its slow part,
//! the residual low-passed over `wind_residual_time_constant_s` (the fit's own error,
//! faded over the band as above), and the rest, the gust, which decays in time as the
//! first-order Gauss–Markov process of eq. 12.22: g·e^(−Δt/T_vh), Δt = (h₀ − h)/V_z the
//! time to descend to h. Its drift over the glide is then g·T_vh instead of g times the
//! band's descent time (≈ 250 s), which moved the predicted touchdown by 100–300 m with
//! every gust.

use crate::config::{check, ConfigError};
use crate::estimation::wind_prediction::logistic_wind_mps;
use crate::guidance::landing::LandingParams;

/// Parameters of [`WindBlend`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WindBlendParams {
    /// \[m\] band over which the residual fades (landing key `wind_residual_band_m`).
    /// Default 2000, range (0, 1e5].
    pub residual_band_m: f32,
    /// \[s\] time constant of the residual's slow part (`wind_residual_time_constant_s`).
    /// Default 3000, range [0, 1e4] (0: no split, the whole residual is slow).
    pub residual_time_constant_s: f32,
    /// \[s\] correlation time of the gust (`wind_gust_time_constant_s`). Default 35.261,
    /// T_vh of Table 12.1's lowest band, range (0, 1e4].
    pub gust_time_constant_s: f32,
    /// \[s\] correlation time of the vertical gust (`wind_vertical_gust_time_constant_s`).
    /// Default 22.651, T_vz of Table 12.1's lowest band, range [0, 1e4] (0: not predicted).
    pub vertical_gust_time_constant_s: f32,
    /// \[s\] period of the steps (the replanning period).
    pub period_s: f32,
}

impl WindBlendParams {
    /// The blend's share of the landing parameters.
    #[must_use]
    pub fn from_landing(p: &LandingParams) -> Self {
        Self {
            residual_band_m: p.wind_residual_band_m,
            residual_time_constant_s: p.wind_residual_time_constant_s,
            gust_time_constant_s: p.wind_gust_time_constant_s,
            vertical_gust_time_constant_s: p.wind_vertical_gust_time_constant_s,
            period_s: p.replan_period_s,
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
        )?;
        let v = self.residual_time_constant_s;
        check(
            "fsw.guidance.landing.wind_residual_time_constant_s",
            v,
            (0.0..=1e4).contains(&v),
            "[0, 1e4]",
        )?;
        let v = self.gust_time_constant_s;
        check(
            "fsw.guidance.landing.wind_gust_time_constant_s",
            v,
            v > 0.0 && v <= 1e4,
            "(0, 1e4]",
        )?;
        let v = self.vertical_gust_time_constant_s;
        check(
            "fsw.guidance.landing.wind_vertical_gust_time_constant_s",
            v,
            (0.0..=1e4).contains(&v),
            "[0, 1e4]",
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
    /// \[m/s\] vertical wind estimate at `altitude_m`, positive down (NaN: unknown, taken
    /// as none).
    pub estimate_down_mps: f32,
    /// [a1 \[m/s\], a2 \[km\], a3 \[km\], direction blown towards \[rad\]], as
    /// `interfaces::AtmosphereTelemetry::wind_profile_fit`; NaN (or a3 ≤ 0): no fit.
    pub profile_fit: [f32; 4],
    /// \[m/s\] sink rate, positive down (the gust's time to altitude; NaN or ≤ 0: the
    /// gust is not split off).
    pub sink_rate_mps: f32,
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
    /// \[m/s\] residual r, its slow part (or, without a fit, the estimate).
    residual_ne_mps: [f32; 2],
    /// \[m/s\] the gust g = r − slow part.
    gust_ne_mps: [f32; 2],
    /// \[1/m\] the gust's decay per metre of descent, 1/(V_z·T_vh).
    gust_decay_per_m: f32,
    /// \[m\] fading band.
    band_m: f32,
    /// \[m/s\] vertical wind at `altitude_m`, positive down (the gust: Titan's mean
    /// vertical wind is taken as none).
    down_mps: f32,
    /// \[1/m\] its decay per metre of descent, 1/(V_z·T_vz) (0: not predicted).
    down_decay_per_m: f32,
}

impl WindBelow {
    /// No wind at any altitude.
    pub const CALM: Self = Self {
        has_fit: false,
        fit: [0.0; 4],
        dir: (1.0, 0.0),
        altitude_m: 0.0,
        residual_ne_mps: [0.0; 2],
        gust_ne_mps: [0.0; 2],
        gust_decay_per_m: 0.0,
        band_m: 1.0,
        down_mps: 0.0,
        down_decay_per_m: 0.0,
    };

    /// \[m/s\] vertical wind at `altitude_m` (positive down): the estimate at the plan's
    /// altitude decaying with the time to descend, g_z·e^(−Δt/T_vz).
    #[must_use]
    pub fn down_at(&self, altitude_m: f32) -> f32 {
        if self.down_decay_per_m > 0.0 {
            self.down_mps * libm::expf(-(self.altitude_m - altitude_m).abs() * self.down_decay_per_m)
        } else {
            0.0
        }
    }

    /// \[m/s\] [North, East] wind at `altitude_m`.
    #[must_use]
    pub fn at(&self, altitude_m: f32) -> [f32; 2] {
        if !self.has_fit {
            return self.residual_ne_mps;
        }
        let [a1, a2, a3, _] = self.fit;
        let w = logistic_wind_mps(a1, a2, a3, altitude_m);
        let f = (1.0 - (altitude_m - self.altitude_m).abs() / self.band_m).max(0.0);
        let g = if self.gust_decay_per_m > 0.0 {
            libm::expf(-(self.altitude_m - altitude_m).abs() * self.gust_decay_per_m)
        } else {
            0.0
        };
        [
            w * self.dir.0 + f * self.residual_ne_mps[0] + g * self.gust_ne_mps[0],
            w * self.dir.1 + f * self.residual_ne_mps[1] + g * self.gust_ne_mps[1],
        ]
    }
}

/// The blend; its state is the residual's slow part.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WindBlend {
    params: WindBlendParams,
    /// \[m/s\] the residual's slow part (NaN: none yet).
    slow_ne_mps: [f32; 2],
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
        Self {
            params: *params,
            slow_ne_mps: [f32::NAN; 2],
        }
    }

    /// Back to the state after `new`.
    pub fn reset(&mut self) {
        self.slow_ne_mps = [f32::NAN; 2];
    }

    /// The wind below for this input (two `expf` at most), one step of the residual's
    /// low-pass.
    pub fn step(&mut self, input: &WindInput) -> WindBelow {
        let e = input.estimate_ne_mps;
        let est = if e[0].is_finite() && e[1].is_finite() {
            e
        } else {
            [0.0; 2]
        };
        let p = &self.params;
        let v_z = input.sink_rate_mps;
        let (down_mps, down_decay_per_m) = if input.estimate_down_mps.is_finite()
            && v_z.is_finite()
            && v_z > 0.0
            && p.vertical_gust_time_constant_s > 0.0
        {
            (input.estimate_down_mps, 1.0 / (v_z * p.vertical_gust_time_constant_s))
        } else {
            (0.0, 0.0)
        };
        let [a1, a2, a3, th] = input.profile_fit;
        let w0 = logistic_wind_mps(a1, a2, a3, input.altitude_m);
        if !(w0.is_finite() && th.is_finite()) {
            return WindBelow {
                residual_ne_mps: est,
                altitude_m: input.altitude_m,
                down_mps,
                down_decay_per_m,
                ..WindBelow::CALM
            };
        }
        let (s, c) = libm::sincosf(th);
        let r = [est[0] - w0 * c, est[1] - w0 * s];
        let split = p.residual_time_constant_s > 0.0 && v_z.is_finite() && v_z > 0.0;
        if !split || !self.slow_ne_mps.iter().all(|v| v.is_finite()) {
            self.slow_ne_mps = r;
        } else {
            let k = (p.period_s / p.residual_time_constant_s).min(1.0);
            self.slow_ne_mps = [
                self.slow_ne_mps[0] + k * (r[0] - self.slow_ne_mps[0]),
                self.slow_ne_mps[1] + k * (r[1] - self.slow_ne_mps[1]),
            ];
        }
        let slow = if split { self.slow_ne_mps } else { r };
        WindBelow {
            has_fit: true,
            fit: input.profile_fit,
            dir: (c, s),
            altitude_m: input.altitude_m,
            residual_ne_mps: slow,
            gust_ne_mps: [r[0] - slow[0], r[1] - slow[1]],
            gust_decay_per_m: if split {
                1.0 / (v_z * p.gust_time_constant_s)
            } else {
                0.0
            },
            band_m: p.residual_band_m,
            down_mps,
            down_decay_per_m,
        }
    }
}
