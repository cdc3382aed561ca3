//! The lateral laws that hold the nominal ground track through the release point against
//! a cross wind: the thesis' PD law on the cross-track position and velocity (§10.2.3,
//! eq. 10.16), and our crab law, a heading command for the NDI loop.
//!
//! Cross-track coordinates: for a track of direction χ from North, a point [N, E] lies at
//! y = −sin χ·N + cos χ·E, positive to the right of the track (looking along it).

use crate::config::{check, ConfigError};
use crate::guidance::GuidanceParams;
use crate::math::rotation_g_to_body;
use crate::model::ModelState;

/// Horizontal position and ground velocity of the joint C, as navigation knows them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackState {
    /// \[m\] [North, East] position of C from the release point.
    pub position_ne_m: [f32; 2],
    /// [m/s] [North, East] ground velocity of C.
    pub velocity_ne_mps: [f32; 2],
}

/// [y, ẏ] across a track of direction (sin χ, cos χ) = `sc`: [m, m/s], positive right.
fn cross_track(sc: (f32, f32), t: &TrackState) -> (f32, f32) {
    let (s, c) = sc;
    let y = -s * t.position_ne_m[0] + c * t.position_ne_m[1];
    let v = -s * t.velocity_ne_mps[0] + c * t.velocity_ne_mps[1];
    (y, v)
}

/// Parameters of the PD law 10.16 (the `[fsw.guidance]` keys named in each field).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LateralPdParams {
    /// [m/m] k1, δa per metre off track (`lateral_position_gain`). Range [0, 1].
    pub position_gain: f32,
    /// [m/(m/s)] k2, δa per m/s of cross-track velocity (`lateral_velocity_gain`). Range [0, 10].
    pub velocity_gain: f32,
    /// \[deg\] track direction χ from North (`track_heading_deg`). Range [−360, 360].
    pub track_heading_deg: f32,
    /// \[m\] saturation |δa| ≤ δ_max (`max_delta_a_m`). Range (0, 1].
    pub max_delta_a_m: f32,
}

impl LateralPdParams {
    /// The PD law's share of the guidance parameters.
    #[must_use]
    pub fn from_guidance(p: &GuidanceParams) -> Self {
        Self {
            position_gain: p.lateral_position_gain,
            velocity_gain: p.lateral_velocity_gain,
            track_heading_deg: p.track_heading_deg,
            max_delta_a_m: p.max_delta_a_m,
        }
    }

    /// Check every parameter (the keys and ranges of [`GuidanceParams::validate`]).
    pub fn validate(&self) -> Result<(), ConfigError> {
        let k = self.position_gain;
        check(
            "fsw.guidance.lateral_position_gain",
            k,
            (0.0..=1.0).contains(&k),
            "[0, 1]",
        )?;
        let k = self.velocity_gain;
        check(
            "fsw.guidance.lateral_velocity_gain",
            k,
            (0.0..=10.0).contains(&k),
            "[0, 10]",
        )?;
        check_track_heading(self.track_heading_deg)?;
        let d = self.max_delta_a_m;
        check("fsw.guidance.max_delta_a_m", d, d > 0.0 && d <= 1.0, "(0, 1]")
    }
}

fn check_track_heading(h: f32) -> Result<(), ConfigError> {
    check("fsw.guidance.track_heading_deg", h, h.abs() <= 360.0, "[-360, 360]")
}

/// Output of the PD law for one tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LateralPdOutput {
    /// \[m\] δa the law asks for, before saturation.
    pub delta_a_desired_m: f32,
    /// \[m\] δa clipped to ±δ_max.
    pub delta_a_m: f32,
    /// |δa_d| > δ_max.
    pub saturated: bool,
}

/// Lateral PD law, thesis 10.16: δa = −k1·(y − y_d) − k2·(ẏ − ẏ_d), y_d = ẏ_d = 0. Off
/// track to the right (y > 0) it pulls the left line (δa < 0), turning back left.
/// Stateless: [`LateralPd::reset`] has nothing to clear.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LateralPd {
    params: LateralPdParams,
    /// (sin χ, cos χ) of the track direction.
    track_sc: (f32, f32),
}

impl LateralPd {
    /// The law with its parameters, checked.
    pub fn new(params: &LateralPdParams) -> Result<Self, ConfigError> {
        params.validate()?;
        Ok(Self::from_checked(params))
    }

    /// [`LateralPd::new`] for parameters already checked.
    #[must_use]
    pub(crate) fn from_checked(params: &LateralPdParams) -> Self {
        Self {
            params: *params,
            track_sc: libm::sincosf(params.track_heading_deg.to_radians()),
        }
    }

    /// Back to the state after `new` (the law holds no state).
    pub fn reset(&mut self) {}

    /// One tick on the navigation's track state.
    #[must_use]
    pub fn step(&self, track: &TrackState) -> LateralPdOutput {
        let (y, v) = cross_track(self.track_sc, track);
        let d = -self.params.position_gain * y - self.params.velocity_gain * v;
        let max = self.params.max_delta_a_m;
        LateralPdOutput {
            delta_a_desired_m: d,
            delta_a_m: d.clamp(-max, max),
            saturated: d.abs() > max,
        }
    }
}

/// Parameters of the crab law (the `[fsw.guidance]` keys named in each field).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CrabParams {
    /// \[deg\] track direction χ from North (`track_heading_deg`). Range [−360, 360].
    pub track_heading_deg: f32,
    /// \[m\] look-ahead L of the intercept angle −atan(y / L) (`crab_lookahead_m`). Range (0, 1e6].
    pub lookahead_m: f32,
    /// \[deg\] largest intercept angle (`crab_max_intercept_deg`). Range [0, 90].
    pub max_intercept_deg: f32,
}

impl CrabParams {
    /// The crab law's share of the guidance parameters.
    #[must_use]
    pub fn from_guidance(p: &GuidanceParams) -> Self {
        Self {
            track_heading_deg: p.track_heading_deg,
            lookahead_m: p.crab_lookahead_m,
            max_intercept_deg: p.crab_max_intercept_deg,
        }
    }

    /// Check every parameter (the keys and ranges of [`GuidanceParams::validate`]).
    pub fn validate(&self) -> Result<(), ConfigError> {
        let l = self.lookahead_m;
        check("fsw.guidance.crab_lookahead_m", l, l > 0.0 && l <= 1e6, "(0, 1e6]")?;
        let a = self.max_intercept_deg;
        check(
            "fsw.guidance.crab_max_intercept_deg",
            a,
            (0.0..=90.0).contains(&a),
            "[0, 90]",
        )?;
        check_track_heading(self.track_heading_deg)
    }
}

/// Input of one crab-law step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CrabInput<'a> {
    /// The vehicle state as known on board (canopy attitude and air velocity).
    pub state: &'a ModelState,
    /// Position and ground velocity of C.
    pub track: TrackState,
}

/// Crab law (ours): the heading command \[rad, from North\] that holds the track: the track
/// direction, plus the crab angle that cancels the estimated cross wind, plus an intercept
/// angle towards the track. The wind is the ground velocity of C minus the canopy's
/// horizontal air velocity (the body air velocity turned to NED: the α, β and attitude
/// terms are kept, the lever arm C–P is second order here). Stateless.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CrabLaw {
    /// \[rad\] track direction χ.
    track_rad: f32,
    /// (sin χ, cos χ).
    track_sc: (f32, f32),
    /// \[m\] look-ahead L.
    lookahead_m: f32,
    /// \[rad\] intercept-angle bound.
    max_intercept_rad: f32,
}

impl CrabLaw {
    /// The law with its parameters, checked.
    pub fn new(params: &CrabParams) -> Result<Self, ConfigError> {
        params.validate()?;
        Ok(Self::from_checked(params))
    }

    /// [`CrabLaw::new`] for parameters already checked.
    #[must_use]
    pub(crate) fn from_checked(params: &CrabParams) -> Self {
        let track_rad = params.track_heading_deg.to_radians();
        Self {
            track_rad,
            track_sc: libm::sincosf(track_rad),
            lookahead_m: params.lookahead_m,
            max_intercept_rad: params.max_intercept_deg.to_radians(),
        }
    }

    /// Back to the state after `new` (the law holds no state).
    pub fn reset(&mut self) {}

    /// \[rad\] the heading command of this tick (not wrapped: χ + crab + intercept).
    #[must_use]
    pub fn step(&self, input: &CrabInput<'_>) -> f32 {
        let x = input.state;
        let (s, c) = self.track_sc;
        // Horizontal air velocity of P in NED from the body-axis air velocity.
        let r = rotation_g_to_body(&x.euler_canopy_rad);
        let v_b = x.air_velocity_canopy_body_mps;
        let v_air_n = r[(0, 0)] * v_b[0] + r[(1, 0)] * v_b[1] + r[(2, 0)] * v_b[2];
        let v_air_e = r[(0, 1)] * v_b[0] + r[(1, 1)] * v_b[1] + r[(2, 1)] * v_b[2];
        let air_h = libm::sqrtf(v_air_n * v_air_n + v_air_e * v_air_e).max(0.1);
        let vel = input.track.velocity_ne_mps;
        let wind_n = vel[0] - v_air_n;
        let wind_e = vel[1] - v_air_e;
        let cross_wind = -s * wind_n + c * wind_e;
        let crab = -libm::asinf((cross_wind / air_h).clamp(-0.95, 0.95));
        let (y, _) = cross_track(self.track_sc, &input.track);
        let max = self.max_intercept_rad;
        let intercept = (-libm::atanf(y / self.lookahead_m)).clamp(-max, max);
        self.track_rad + crab + intercept
    }
}
