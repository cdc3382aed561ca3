//! Glide and turn performance at any altitude from what the fsw measures now.
//!
//! Steady gliding (thesis §3.1.1): at a fixed trim (C_L, C_D, hence the flight-path angle γ
//! of eq. 3.3) lift balances weight, ½ρV²S·C_L = m·g, so the airspeed is
//! V = √(2mg / (ρ S C_L)) (eq. 3.5) and its horizontal and vertical parts V·cos γ and
//! V·sin γ (eq. 3.6–3.7) both scale as ρ^−½; the glide ratio V_h/V_z = cot γ stays constant.
//! So from the horizontal airspeed and sink rate measured at the current altitude h₀,
//! V(h) = V(h₀)·√(ρ(h₀)/ρ(h)), with the on-board density ρ(h) = ρ₀·e^(−k·h) (thesis §2.1,
//! [`crate::model::OnboardModel::density`]): the ratio is e^(−k·(h₀ − h)/2), in which the
//! surface density ρ₀ and any constant scale of it cancel.
//!
//! Turns (our assumption; the thesis measures the rate, Fig. 10.30, without a law): at
//! full deflection the trim is fixed too, so the turn rate scales like the speed,
//! ψ̇(h) = ψ̇_ref·√(ρ(h_ref)/ρ(h)), and the turn radius R = V_h/ψ̇ is the same at every
//! altitude. The reference rate is a number measured in the model atmosphere; when the
//! density EKF finds the true density s times the model's (`density_scale`), the true rate
//! is ψ̇_ref/√s (the speeds measured now already carry the scale).

use crate::config::{check, ConfigError};
use crate::guidance::landing::LandingParams;
use crate::model::VehicleParams;

/// Check the turn-performance keys of [`LandingParams`].
pub(crate) fn check_turn(rate_dps: f32, altitude_m: f32) -> Result<(), ConfigError> {
    check(
        "fsw.guidance.landing.turn_rate_ref_dps",
        rate_dps,
        rate_dps > 0.0 && rate_dps <= 90.0,
        "(0, 90]",
    )?;
    check(
        "fsw.guidance.landing.turn_rate_ref_altitude_m",
        altitude_m,
        (0.0..=1e5).contains(&altitude_m),
        "[0, 1e5]",
    )
}

/// Parameters of [`Glide`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GlideParams {
    /// \[deg/s\] full-deflection turn rate at `turn_rate_ref_altitude_m` (landing key
    /// `turn_rate_ref_dps`). Default 1.5, range (0, 90].
    pub turn_rate_ref_dps: f32,
    /// \[m\] altitude of that rate (`turn_rate_ref_altitude_m`). Default 0, range [0, 1e5].
    pub turn_rate_ref_altitude_m: f32,
    /// \[1/km\] density decay k of the on-board model (`fsw.vehicle.density_decay_per_km`).
    /// Default 0.0512, range [0, 10].
    pub density_decay_per_km: f32,
}

impl GlideParams {
    /// The glide model's share of the landing and vehicle parameters.
    #[must_use]
    pub fn from_landing(p: &LandingParams, vehicle: &VehicleParams) -> Self {
        Self {
            turn_rate_ref_dps: p.turn_rate_ref_dps,
            turn_rate_ref_altitude_m: p.turn_rate_ref_altitude_m,
            density_decay_per_km: vehicle.density_decay_per_km,
        }
    }

    /// Check every parameter.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check_turn(self.turn_rate_ref_dps, self.turn_rate_ref_altitude_m)?;
        let k = self.density_decay_per_km;
        check(
            "fsw.vehicle.density_decay_per_km",
            k,
            (0.0..=10.0).contains(&k),
            "[0, 10]",
        )
    }
}

/// What the glide model is given: the measurements of this tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GlideInput {
    /// \[m\] altitude above the ground of the measurement.
    pub altitude_m: f32,
    /// \[m/s\] horizontal airspeed V_h (straight flight at trim).
    pub airspeed_horizontal_mps: f32,
    /// \[m/s\] sink rate through the air V_z, positive down.
    pub sink_rate_mps: f32,
    /// \[1\] density estimate / on-board model density at `altitude_m`; 1 (or NaN, taken as
    /// 1) without an estimate.
    pub density_scale: f32,
}

/// Performance at one altitude.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GlidePoint {
    /// \[m/s\] horizontal airspeed.
    pub airspeed_horizontal_mps: f32,
    /// \[m/s\] sink rate, positive down.
    pub sink_rate_mps: f32,
    /// \[rad/s\] full-deflection turn rate.
    pub turn_rate_radps: f32,
    /// \[m\] turn radius at full deflection, V_h/ψ̇.
    pub turn_radius_m: f32,
}

/// The performance measured now, scalable to any altitude ([`GlidePerformance::at`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GlidePerformance {
    /// The measurement was usable (speeds finite and > 0); otherwise every query is NaN.
    pub valid: bool,
    /// \[m\] altitude of the measurement.
    pub altitude_m: f32,
    /// \[m/s\] V_h at `altitude_m`.
    pub airspeed_horizontal_mps: f32,
    /// \[m/s\] V_z at `altitude_m`.
    pub sink_rate_mps: f32,
    /// \[m\] turn radius R, the same at every altitude.
    pub turn_radius_m: f32,
    /// \[1/m\] k/1000, the density decay per metre.
    decay_per_m: f32,
}

impl GlidePerformance {
    /// Nothing usable measured.
    pub const INVALID: Self = Self {
        valid: false,
        altitude_m: f32::NAN,
        airspeed_horizontal_mps: f32::NAN,
        sink_rate_mps: f32::NAN,
        turn_radius_m: f32::NAN,
        decay_per_m: 0.0,
    };

    /// \[1\] √(ρ(h₀)/ρ(h)) = e^(−k·(h₀ − h)/2): the speed factor from the measurement
    /// altitude h₀ to `altitude_m`.
    #[must_use]
    pub fn speed_factor(&self, altitude_m: f32) -> f32 {
        libm::expf(-0.5 * self.decay_per_m * (self.altitude_m - altitude_m))
    }

    /// The performance at `altitude_m` (NaN fields when not valid).
    #[must_use]
    pub fn at(&self, altitude_m: f32) -> GlidePoint {
        let f = self.speed_factor(altitude_m);
        let v_h = self.airspeed_horizontal_mps * f;
        GlidePoint {
            airspeed_horizontal_mps: v_h,
            sink_rate_mps: self.sink_rate_mps * f,
            turn_rate_radps: v_h / self.turn_radius_m,
            turn_radius_m: self.turn_radius_m,
        }
    }

    /// \[1\] glide ratio V_h/V_z through the air (the same at every altitude).
    #[must_use]
    pub fn glide_ratio(&self) -> f32 {
        self.airspeed_horizontal_mps / self.sink_rate_mps
    }
}

/// The glide model. Stateless: each step depends on its input alone (the first is like
/// any other); [`Glide::reset`] has nothing to clear.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Glide {
    params: GlideParams,
}

impl Glide {
    /// The model with its parameters, checked.
    pub fn new(params: &GlideParams) -> Result<Self, ConfigError> {
        params.validate()?;
        Ok(Self::from_checked(params))
    }

    /// [`Glide::new`] for parameters already checked.
    #[must_use]
    pub(crate) fn from_checked(params: &GlideParams) -> Self {
        Self { params: *params }
    }

    /// Back to the state after `new` (nothing held).
    pub fn reset(&mut self) {}

    /// The performance from this tick's measurement; [`GlidePerformance::INVALID`] when a
    /// speed is not finite and positive or the altitude is not finite.
    #[must_use]
    pub fn step(&self, input: &GlideInput) -> GlidePerformance {
        let (h, v_h, v_z) = (input.altitude_m, input.airspeed_horizontal_mps, input.sink_rate_mps);
        if !(h.is_finite() && v_h.is_finite() && v_z.is_finite() && v_h > 0.0 && v_z > 0.0) {
            return GlidePerformance::INVALID;
        }
        let s = input.density_scale;
        let scale = if s.is_finite() && s > 0.0 { s } else { 1.0 };
        let mut g = GlidePerformance {
            valid: true,
            altitude_m: h,
            airspeed_horizontal_mps: v_h,
            sink_rate_mps: v_z,
            turn_radius_m: 1.0,
            decay_per_m: self.params.density_decay_per_km * 1e-3,
        };
        // R = V_h(h_ref)/ψ̇(h_ref), the true rate at h_ref being ψ̇_ref/√s.
        let p = &self.params;
        let rate_ref = p.turn_rate_ref_dps.to_radians() / libm::sqrtf(scale);
        g.turn_radius_m = v_h * g.speed_factor(p.turn_rate_ref_altitude_m) / rate_ref;
        g
    }
}

/// \[s\] time constant of [`GlideTrim`]'s low-pass.
pub const TRIM_TIME_CONSTANT_S: f32 = 30.0;
/// [rad/s] largest |yaw rate| at which [`GlideTrim`] takes a sample as straight flight
/// (0.5°/s, a third of the full-deflection rate low down).
pub const TRIM_MAX_TURN_RATE_RADPS: f32 = 0.5 * core::f32::consts::PI / 180.0;

/// One sample for [`GlideTrim`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrimInput {
    /// \[m\] altitude of the sample.
    pub altitude_m: f32,
    /// \[m/s\] horizontal airspeed measured now.
    pub airspeed_horizontal_mps: f32,
    /// \[m/s\] sink rate through the air measured now, positive down.
    pub sink_rate_mps: f32,
    /// [rad/s] canopy yaw rate now.
    pub yaw_rate_radps: f32,
    /// \[s\] time since the last sample.
    pub dt_s: f32,
}

/// The straight-flight (trim) airspeed and sink rate, which the prediction of a straight
/// glide needs: a turn raises the sink rate, a gust moves both. Each sample is referred
/// to the surface by the speed factor of the on-board density (V₀ = V(h)·e^(−k·h/2)), so
/// samples from any altitude average, and low-passed with [`TRIM_TIME_CONSTANT_S`] while
/// the canopy flies straight (|r| ≤ [`TRIM_MAX_TURN_RATE_RADPS`]); in a turn the value
/// is held. First step: the first usable sample, turning or not, is taken as it is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GlideTrim {
    decay_per_m: f32,
    /// \[m/s\] V_h, V_z at the surface; NaN before the first usable sample.
    surface_mps: [f32; 2],
}

impl GlideTrim {
    /// The tracker for the on-board density decay of `params`.
    #[must_use]
    pub fn new(params: &GlideParams) -> Self {
        Self {
            decay_per_m: params.density_decay_per_km * 1e-3,
            surface_mps: [f32::NAN; 2],
        }
    }

    /// Back to the state after `new` (nothing known).
    pub fn reset(&mut self) {
        self.surface_mps = [f32::NAN; 2];
    }

    /// Take a sample (unusable ones are ignored) and give (V_h, V_z) of straight flight at
    /// the sample's altitude; NaN before any usable sample.
    pub fn step(&mut self, x: &TrimInput) -> (f32, f32) {
        let usable = x.altitude_m.is_finite()
            && x.airspeed_horizontal_mps.is_finite()
            && x.sink_rate_mps.is_finite()
            && x.airspeed_horizontal_mps > 0.0
            && x.sink_rate_mps > 0.0;
        let to_surface = libm::expf(-0.5 * self.decay_per_m * x.altitude_m);
        if usable {
            let v = [x.airspeed_horizontal_mps * to_surface, x.sink_rate_mps * to_surface];
            if self.surface_mps[0].is_nan() {
                self.surface_mps = v;
            } else if x.yaw_rate_radps.abs() <= TRIM_MAX_TURN_RATE_RADPS && x.dt_s > 0.0 {
                let a = (x.dt_s / TRIM_TIME_CONSTANT_S).min(1.0);
                self.surface_mps[0] += a * (v[0] - self.surface_mps[0]);
                self.surface_mps[1] += a * (v[1] - self.surface_mps[1]);
            }
        }
        (self.surface_mps[0] / to_surface, self.surface_mps[1] / to_surface)
    }
}
