//! Navigation: the vehicle state known on board, from a set of small filters.
//!
//! [`Navigator`] runs once per fsw tick (100 Hz) and takes time only from the samples'
//! times of validity and the tick's [`interfaces::TickSync`]. In [`NavMode::Filter`]
//! (default):
//!
//! * **position/velocity of C** ([`position`]): three per-axis Singer Kalman filters on
//!   [p, v, a], predicted to every tick, fusing the 10 Hz fix (position and ground
//!   velocity). Output at 100 Hz with its covariance; see the module for the process
//!   model and update equations. When the fix stops the filter keeps predicting (the
//!   acceleration decays with τ, the covariance grows) and stale ticks are counted as
//!   before.
//! * **canopy attitude** ([`attitude::CanopyAttitudeFilter`]): per-angle Kalman filters
//!   integrating the measured body rates through the Euler kinematics and correcting
//!   with the 1°-noisy angles; ψ continuous. Crossover ≈ 0.5 rad/s (0.08 Hz) with the
//!   defaults, σ ≈ 0.07°: no lag on what the rates report. Canopy rates go to the NDI law unfiltered by default
//!   (optional low-pass, [`NavParams::canopy_rate_cutoff_hz`]).
//! * **payload**: the gyro low-pass of thesis eq. 12.25 ([`attitude::LowPass3`],
//!   ω_c = 2π·f_cut: the thesis names f_cut = 10 Hz a cut-off frequency, so it is read in
//!   Hz and converted; time constant 15.9 ms, discretised exactly) and a 6-state EKF on
//!   payload Euler angles + gyro bias ([`attitude::PayloadAttitudeFilter`]).
//! * **air data**: airspeed, α, β low-passed at [`NavParams::air_data_cutoff_hz`] and held
//!   between the 50 Hz samples.
//!
//! In [`NavMode::PassThrough`] the outputs are the latest measurements held until the next
//! sample — bit-identical to the former `MeasuredState`, i.e. the thesis' "all states
//! known" case when the plant runs with perfect sensors. The gyro low-pass runs in both
//! modes (it is part of the thesis' payload loop, not of the state knowledge).
//!
//! Non-finite samples are ignored and counted; a filter step that would produce a
//! non-finite state keeps the previous one. No panics, no allocation.

pub mod attitude;
pub mod camera;
pub mod output;
pub mod params;
pub mod passthrough;
pub mod position;

pub use output::{NavEstimate, NavOutput, PayloadAttitudeEstimate};
pub use params::{NavMode, NavParams};

use interfaces::GyroSample;
use nalgebra::{Matrix3, Matrix6, Vector3};

use crate::config::{check, ConfigError};
use crate::math::{all_finite as finite, euler_rate_matrix, wrap_pi};
use crate::model::ModelState;
use crate::FswInputs;
use attitude::{AttitudeTuning, CanopyAttitudeFilter, LowPass3, PayloadAttitudeFilter};
use passthrough::Measured;
use position::{PosVelFilter, PosVelTuning};

/// The navigator: every on-board estimate, with the fix staleness bookkeeping.
///
/// First step: every estimate is unknown (NaN / `None`) until its first sample; the
/// position filter starts at the first fix, the attitude filters at the first attitude
/// sample.
#[derive(Debug, Clone, PartialEq)]
pub struct Navigator {
    /// Parameters in force.
    params: NavParams,
    /// \[s\] a fix older than this is stale.
    fix_timeout_s: f32,
    /// Latest measurements and staleness bookkeeping (the pass-through outputs).
    measured: Measured,
    /// Mode of the last step.
    mode: NavMode,
    /// Filter steps refused (non-finite input or result) and non-finite gyro samples.
    filter_rejected: u32,
    /// Position/velocity of C.
    pos_vel: PosVelFilter,
    /// Tuning of `pos_vel` (also the pass-through covariance), from `params`.
    pv_tuning: PosVelTuning,
    /// Tuning of the attitude filters, from `params`.
    att_tuning: AttitudeTuning,
    /// Canopy Euler angles.
    canopy: CanopyAttitudeFilter,
    /// Canopy body rates for the model (optional low-pass).
    canopy_rates: LowPass3,
    /// Payload Euler angles and gyro bias.
    payload: PayloadAttitudeFilter,
    /// Airspeed, α, β.
    air: LowPass3,
    /// Payload gyro low-pass of thesis eq. 12.25 (both modes).
    gyro_lpf: LowPass3,
    /// \[rad\] attitude-sample angle σ (pass-through σ).
    angle_sigma_rad: f32,
    /// Pass-through payload [φ, θ, ψ] and its time: the last attitude sample, carried
    /// forward by the gyro samples after it (the fast attitude loop's sub-ticks).
    payload_euler_carried: Option<([f32; 3], u64)>,
    /// [rad/s] the last payload gyro sample as measured.
    payload_gyro_last: Option<[f32; 3]>,
}

/// Element-wise square root.
fn sqrt3(v: [f32; 3]) -> [f32; 3] {
    [libm::sqrtf(v[0]), libm::sqrtf(v[1]), libm::sqrtf(v[2])]
}

/// ψ wrapped to (−π, π], φ and θ unchanged.
fn wrap_psi(e: [f32; 3]) -> [f32; 3] {
    [e[0], e[1], wrap_pi(e[2])]
}

/// [rad/s] per [deg/h].
const RADPS_PER_DPH: f32 = core::f32::consts::PI / (180.0 * 3600.0);

/// Position/velocity filter tuning from the parameters.
fn pos_vel_tuning(p: &NavParams) -> PosVelTuning {
    PosVelTuning {
        position_sigma_m: p.fix_position_sigma_m,
        velocity_sigma_mps: p.fix_velocity_sigma_mps,
        accel_sigma_mps2: [
            p.accel_sigma_horizontal_mps2,
            p.accel_sigma_horizontal_mps2,
            p.accel_sigma_vertical_mps2,
        ],
        accel_time_constant_s: p.accel_time_constant_s,
    }
}

/// `fsw.nav_fix_timeout_s` in (0, 60].
pub(crate) fn check_fix_timeout(t: f32) -> Result<(), ConfigError> {
    check("fsw.nav_fix_timeout_s", t, t > 0.0 && t <= 60.0, "(0, 60]")
}

/// Attitude filter tuning from the parameters (deg → rad).
fn attitude_tuning(p: &NavParams) -> AttitudeTuning {
    let rw = p.attitude_random_walk_deg_rts.to_radians();
    AttitudeTuning {
        angle_sigma_rad: p.attitude_sigma_deg.to_radians(),
        rate_sigma_radps: p.rate_sigma_dps.to_radians(),
        angle_random_walk_rad2ps: rw * rw,
        gyro_sigma_v: p.gyro_sigma_v,
        gyro_bias_initial_sigma_radps: p.gyro_bias_initial_sigma_dph * RADPS_PER_DPH,
        gyro_bias_random_walk: p.gyro_bias_random_walk,
    }
}

impl Navigator {
    /// Nothing known yet, with the parameters (checked) and the fix timeout
    /// (`fsw.nav_fix_timeout_s`, \[s\], range (0, 60]).
    pub fn new(params: &NavParams, fix_timeout_s: f32) -> Result<Self, ConfigError> {
        params.validate()?;
        check_fix_timeout(fix_timeout_s)?;
        Ok(Self::from_checked(params, fix_timeout_s))
    }

    /// [`Navigator::new`] for parameters already checked.
    #[must_use]
    #[inline(always)]
    pub(crate) fn from_checked(params: &NavParams, fix_timeout_s: f32) -> Self {
        let att_tuning = attitude_tuning(params);
        Self {
            params: params.clone(),
            fix_timeout_s,
            measured: Measured::new(),
            mode: params.mode,
            filter_rejected: 0,
            pos_vel: PosVelFilter::new(),
            pv_tuning: pos_vel_tuning(params),
            att_tuning,
            canopy: CanopyAttitudeFilter::new(),
            canopy_rates: LowPass3::new(),
            payload: PayloadAttitudeFilter::new(),
            air: LowPass3::new(),
            gyro_lpf: LowPass3::new(),
            angle_sigma_rad: att_tuning.angle_sigma_rad,
            payload_euler_carried: None,
            payload_gyro_last: None,
        }
    }

    /// The parameters in force.
    #[must_use]
    pub fn params(&self) -> &NavParams {
        &self.params
    }

    /// Back to the state after `new`: nothing known, counters zero, parameters kept.
    pub fn reset(&mut self) {
        let (params, fix_timeout_s) = (self.params.clone(), self.fix_timeout_s);
        *self = Self::from_checked(&params, fix_timeout_s);
    }

    fn reject(&mut self) {
        self.filter_rejected = self.filter_rejected.saturating_add(1);
    }

    /// One tick: take this tick's samples (each at its own time of validity) and, in
    /// filter mode, predict the position/velocity filter to the tick time.
    pub fn step(&mut self, inputs: &FswInputs) -> NavOutput {
        self.take_samples(inputs);
        self.output()
    }

    /// What [`Navigator::step`] hands on, for the current state.
    #[must_use]
    pub fn output(&self) -> NavOutput {
        NavOutput {
            estimate: self.estimate(),
            model_state: self.model_state(),
            has_fix: self.has_fix(),
            stale_ticks: self.stale_ticks(),
            pulley_angles_rad: self.pulley_angles_rad(),
            payload: self.payload_attitude(),
        }
    }

    /// The payload attitude estimate for the attitude law.
    #[must_use]
    pub fn payload_attitude(&self) -> PayloadAttitudeEstimate {
        PayloadAttitudeEstimate {
            euler_rad: self.payload_euler_rad(),
            gyro_filtered_radps: self.payload_gyro_filtered_radps(),
            gyro_radps: self.payload_gyro_radps(),
            gyro_bias_radps: self.gyro_bias_radps(),
        }
    }

    fn take_samples(&mut self, inputs: &FswInputs) {
        self.measured.update(inputs, self.fix_timeout_s);
        let filter = self.mode == NavMode::Filter;
        let pv = self.pv_tuning;
        let tun = self.att_tuning;

        // Gyro: the eq. 12.25 low-pass in both modes, then the payload propagation (before
        // the attitude update of the same time).
        if let Some(g) = &inputs.gyro {
            self.push_payload_gyro(g);
        }
        if let Some(att) = self.measured.attitude.filter(|_| inputs.attitude.is_some()) {
            self.payload_euler_carried = Some((att.euler_payload_rad, att.header.time_us));
        }
        if !filter {
            return;
        }

        if let Some(fix) = &inputs.nav_fix {
            if finite(&fix.position_ned_m) && finite(&fix.velocity_ned_mps) {
                let t = fix.header.time_us;
                self.pos_vel.predict_to(t, &pv);
                if !self.pos_vel.update(t, &fix.position_ned_m, &fix.velocity_ned_mps, &pv) {
                    self.reject();
                }
            }
        }
        self.pos_vel.predict_to(inputs.tick.header.time_us, &pv);

        if let Some(att) = &inputs.attitude {
            if passthrough::attitude_finite(att) {
                let t = att.header.time_us;
                if !self
                    .canopy
                    .update(t, &att.euler_canopy_rad, &att.omega_canopy_body_radps, &tun)
                {
                    self.reject();
                }
                if !self
                    .canopy_rates
                    .push(t, &att.omega_canopy_body_radps, self.params.canopy_rate_cutoff_hz)
                {
                    self.reject();
                }
                if !self.payload.push_attitude(t, &att.euler_payload_rad, &tun) {
                    self.reject();
                }
            }
        }

        if let Some(a) = &inputs.air_data {
            if passthrough::air_finite(a) {
                let u = [a.airspeed_mps, a.angle_of_attack_rad, a.sideslip_rad];
                if !self.air.push(a.header.time_us, &u, self.params.air_data_cutoff_hz) {
                    self.reject();
                }
            }
        }
    }

    /// Take one payload gyro sample: the eq. 12.25 low-pass in both modes; in filter mode
    /// the payload attitude filter propagates on it, in pass-through the last measured
    /// payload angles are carried forward by the Euler kinematics of its bias-compensated
    /// rate. A tick's step calls it for the tick's sample; an attitude sub-tick of the fast
    /// payload loop calls it alone ([`Navigator::step_gyro`]).
    fn push_payload_gyro(&mut self, g: &GyroSample) {
        let t = g.header.time_us;
        let w = &g.omega_payload_body_radps;
        let filter = self.mode == NavMode::Filter;
        let ok = self.gyro_lpf.push(t, w, self.params.gyro_cutoff_hz)
            && (!filter || self.payload.push_gyro(t, w, &self.att_tuning));
        if !ok {
            self.reject();
            return;
        }
        self.payload_gyro_last = Some(*w);
        if let Some((e, t0)) = self.payload_euler_carried {
            if t > t0 {
                let b = self.gyro_bias_radps();
                let omega = Vector3::new(w[0] - b[0], w[1] - b[1], w[2] - b[2]);
                let dt = (t - t0) as f32 * 1e-6;
                if let Some(m) = euler_rate_matrix(&e) {
                    let d = m * omega;
                    self.payload_euler_carried =
                        Some((wrap_psi([e[0] + d.x * dt, e[1] + d.y * dt, e[2] + d.z * dt]), t));
                }
            }
        }
    }

    /// An attitude sub-tick of the fast payload loop: one payload gyro sample alone (see
    /// `push_payload_gyro` above), and the payload attitude it leaves.
    pub fn step_gyro(&mut self, g: &GyroSample) -> PayloadAttitudeEstimate {
        self.push_payload_gyro(g);
        self.payload_attitude()
    }

    /// Mode in force.
    #[must_use]
    pub fn mode(&self) -> NavMode {
        self.mode
    }

    /// A (finite) navigation fix has been received at least once.
    #[must_use]
    pub fn has_fix(&self) -> bool {
        self.measured.last_fix_time_us.is_some()
    }

    /// Ticks counted stale so far (tick time more than the timeout after the last fix's
    /// time of validity, or no fix yet).
    #[must_use]
    pub fn stale_ticks(&self) -> u32 {
        self.measured.stale_ticks
    }

    /// Samples ignored since start (non-finite fields, or a filter step that would have
    /// produced a non-finite state).
    #[must_use]
    pub fn rejected_samples(&self) -> u32 {
        self.measured.rejected.saturating_add(self.filter_rejected)
    }

    /// Current estimate (NaN where nothing is known yet).
    #[must_use]
    pub fn estimate(&self) -> NavEstimate {
        if self.mode == NavMode::PassThrough {
            return self.measured.estimate;
        }
        let mut e = NavEstimate::nan();
        if let Some(axes) = self.pos_vel.axes() {
            e.position_ned_m = [axes[0].position_m(), axes[1].position_m(), axes[2].position_m()];
            e.velocity_ned_mps = [axes[0].x.y, axes[1].x.y, axes[2].x.y];
        }
        if let Some(c) = self.canopy.euler_rad() {
            e.heading_rad = wrap_pi(c[2]);
        }
        if let Some(a) = self.air.value() {
            e.airspeed_mps = a[0];
        }
        e
    }

    /// The state the on-board model needs; `None` until attitude, air data and a fix have
    /// all arrived. Filter mode: filtered canopy and payload angles, canopy rates (as
    /// measured unless a rate cut-off is set), bias-compensated payload gyro rates (the
    /// attitude sample's payload rates until the first gyro sample), filtered air data,
    /// altitude from the position filter.
    #[must_use]
    pub fn model_state(&self) -> Option<ModelState> {
        if self.mode == NavMode::PassThrough {
            return self.measured.model_state();
        }
        let canopy = self.canopy.euler_rad()?;
        let rates = self.canopy_rates.value()?;
        let payload = self.payload.euler_rad()?;
        let air = self.air.value()?;
        let axes = self.pos_vel.axes()?;
        let omega_payload = match self.payload.compensated_rate_radps() {
            Some(w) => w,
            None => self.measured.attitude?.omega_payload_body_radps,
        };
        Some(ModelState {
            altitude_m: -axes[2].position_m(),
            euler_canopy_rad: wrap_psi(canopy),
            omega_canopy_radps: rates,
            euler_payload_rad: wrap_psi(payload),
            omega_payload_radps: omega_payload,
            air_velocity_canopy_body_mps: passthrough::air_velocity_body(air[0], air[1], air[2]),
            heading_continuous_rad: canopy[2],
        })
    }

    /// \[rad\] latest measured left, right pulley angle (`None` before the first sample).
    #[must_use]
    pub fn pulley_angles_rad(&self) -> Option<[f32; 2]> {
        self.measured.pulley_angle_rad
    }

    /// Per-axis (N, E, D) covariance of [p, v, a] ([m², m²/s, …]) of the position filter;
    /// `None` before the first fix or in pass-through.
    #[must_use]
    pub fn axis_covariance(&self) -> Option<[Matrix3<f32>; 3]> {
        if self.mode == NavMode::PassThrough {
            return None;
        }
        self.pos_vel.axes().map(|a| [a[0].p, a[1].p, a[2].p])
    }

    /// Covariance of [p_N, p_E, p_D, v_N, v_E, v_D] (\[m²\], [m²/s], [m²/s²]); cross-axis
    /// blocks are exactly zero (decoupled axes). In pass-through: diag(σ_p², σ_v²) of the
    /// fix (the measurement is the estimate). `None` before the first fix.
    #[must_use]
    pub fn position_velocity_covariance(&self) -> Option<Matrix6<f32>> {
        if !self.has_fix() {
            return None;
        }
        let c = match self.axis_covariance() {
            // Row/column r of [pN, pE, pD, vN, vE, vD] is axis r % 3, component r / 3.
            Some(axes) => Matrix6::from_fn(|r, k| match (axes.get(r % 3), r % 3 == k % 3) {
                (Some(a), true) => a.get((r / 3, k / 3)).copied().unwrap_or(0.0),
                _ => 0.0,
            }),
            None => {
                let (sp, sv) = (self.pv_tuning.position_sigma_m, self.pv_tuning.velocity_sigma_mps);
                Matrix6::from_diagonal(&nalgebra::Vector6::new(
                    sp * sp,
                    sp * sp,
                    sp * sp,
                    sv * sv,
                    sv * sv,
                    sv * sv,
                ))
            }
        };
        Some(c)
    }

    /// Normalised estimation error squared of [pos; vel] against a truth
    /// (\[m\] NED position, [m/s] NED ground velocity of C, f64 as the plant has them): Σ_axes eᵢᵀ Pᵢ⁻¹ eᵢ over the
    /// per-axis 2×2 blocks (= eᵀ P⁻¹ e with the 6×6 covariance). Chi-square with 6 dof when
    /// the filter is consistent. `None` before the first fix, in pass-through or when a
    /// block is singular.
    #[must_use]
    pub fn nees_position_velocity(&self, truth_pos_ned_m: &[f64; 3], truth_vel_ned_mps: &[f64; 3]) -> Option<f32> {
        if self.mode == NavMode::PassThrough {
            return None;
        }
        let axes = self.pos_vel.axes()?;
        let mut nees = 0.0;
        for ((a, tp), tv) in axes.iter().zip(truth_pos_ned_m.iter()).zip(truth_vel_ned_mps.iter()) {
            let p = nalgebra::Matrix2::new(a.p.m11, a.p.m12, a.p.m21, a.p.m22);
            // Error in f64 (no rounding of the 40 km position), then f32.
            let e = nalgebra::Vector2::new((a.position_f64_m() - tp) as f32, (f64::from(a.x.y) - tv) as f32);
            nees += e.dot(&(p.try_inverse()? * e));
        }
        nees.is_finite().then_some(nees)
    }

    /// \[m\] NED position σ (NaN before the first fix).
    #[must_use]
    pub fn position_sigma_m(&self) -> [f32; 3] {
        self.position_velocity_covariance()
            .map_or([f32::NAN; 3], |c| sqrt3([c.m11, c.m22, c.m33]))
    }

    /// [m/s] NED velocity σ (NaN before the first fix).
    #[must_use]
    pub fn velocity_sigma_mps(&self) -> [f32; 3] {
        self.position_velocity_covariance()
            .map_or([f32::NAN; 3], |c| sqrt3([c.m44, c.m55, c.m66]))
    }

    /// [m/s²] NED acceleration estimate of C (NaN before the first fix or in pass-through).
    #[must_use]
    pub fn acceleration_ned_mps2(&self) -> [f32; 3] {
        match (self.mode, self.pos_vel.axes()) {
            (NavMode::Filter, Some(a)) => [a[0].x.z, a[1].x.z, a[2].x.z],
            _ => [f32::NAN; 3],
        }
    }

    /// Normalised innovation squared of the last fused fix (6 dof; NaN before the second fix).
    #[must_use]
    pub fn fix_nis(&self) -> f32 {
        self.pos_vel.last_nis()
    }

    /// \[rad\] canopy [φ, θ, ψ] (ψ in (−π, π]); `None` before the first attitude sample.
    #[must_use]
    pub fn canopy_euler_rad(&self) -> Option<[f32; 3]> {
        match self.mode {
            NavMode::PassThrough => self.measured.attitude.map(|a| a.euler_canopy_rad),
            NavMode::Filter => self.canopy.euler_rad().map(wrap_psi),
        }
    }

    /// \[rad\] canopy [φ, θ, ψ] σ (pass-through: the measurement σ; NaN before the first sample).
    #[must_use]
    pub fn canopy_euler_sigma_rad(&self) -> [f32; 3] {
        match self.mode {
            NavMode::PassThrough if self.measured.attitude.is_some() => [self.angle_sigma_rad; 3],
            NavMode::Filter if self.canopy.euler_rad().is_some() => sqrt3(self.canopy.variance_rad2()),
            _ => [f32::NAN; 3],
        }
    }

    /// \[rad\] payload [φ, θ, ψ] (ψ in (−π, π]); `None` before the first attitude sample.
    #[must_use]
    pub fn payload_euler_rad(&self) -> Option<[f32; 3]> {
        match self.mode {
            NavMode::PassThrough => self.payload_euler_carried.map(|(e, _)| e),
            NavMode::Filter => self.payload.euler_rad().map(wrap_psi),
        }
    }

    /// \[rad\] payload [φ, θ, ψ] σ (pass-through: the measurement σ; NaN before the first sample).
    #[must_use]
    pub fn payload_euler_sigma_rad(&self) -> [f32; 3] {
        match self.mode {
            NavMode::PassThrough if self.measured.attitude.is_some() => [self.angle_sigma_rad; 3],
            NavMode::Filter if self.payload.euler_rad().is_some() => {
                let c = self.payload.covariance();
                sqrt3([c.m11, c.m22, c.m33])
            }
            _ => [f32::NAN; 3],
        }
    }

    /// [rad/s] payload body rates ω_f out of the thesis eq. 12.25 gyro low-pass (raw gyro
    /// scale: includes (1 + χ_g) and the bias); `None` before the first gyro sample.
    #[must_use]
    pub fn payload_gyro_filtered_radps(&self) -> Option<[f32; 3]> {
        self.gyro_lpf.value()
    }

    /// [rad/s] the last payload gyro sample, unfiltered (raw gyro scale: includes
    /// (1 + χ_g) and the bias); `None` before the first.
    #[must_use]
    pub fn payload_gyro_radps(&self) -> Option<[f32; 3]> {
        self.payload_gyro_last
    }

    /// [rad/s] payload gyro-bias estimate, body axes (zero in pass-through / before the
    /// first attitude sample).
    #[must_use]
    pub fn gyro_bias_radps(&self) -> [f32; 3] {
        match self.mode {
            NavMode::Filter => self.payload.bias_radps(),
            NavMode::PassThrough => [0.0; 3],
        }
    }

    /// [rad/s] σ of the gyro-bias estimate (NaN in pass-through / before the first sample).
    #[must_use]
    pub fn gyro_bias_sigma_radps(&self) -> [f32; 3] {
        match (self.mode, self.payload.euler_rad()) {
            (NavMode::Filter, Some(_)) => {
                let c = self.payload.covariance();
                sqrt3([c.m44, c.m55, c.m66])
            }
            _ => [f32::NAN; 3],
        }
    }

    /// [m/s, rad, rad] airspeed, α, β as handed to the model (filtered in filter mode,
    /// latest sample in pass-through); `None` before the first air-data sample.
    #[must_use]
    pub fn air_data(&self) -> Option<[f32; 3]> {
        match self.mode {
            NavMode::PassThrough => self
                .measured
                .air
                .map(|a| [a.airspeed_mps, a.angle_of_attack_rad, a.sideslip_rad]),
            NavMode::Filter => self.air.value(),
        }
    }
}
