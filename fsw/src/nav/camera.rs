//! The fix-bias filter: the payload camera's target observations estimate the horizontal
//! bias of the navigation fix, so that the position relative to the landing target is
//! known without satellite navigation (issue 21; docs/camera.md).
//!
//! **State.** b = (b_N, b_E) \[m\], the bias of the fix (fix = truth + b + noise: a
//! Titan probe's release state from orbit determination and dead reckoning), a random walk
//! of spectral density q = `bias_walk_m_per_sqrt_s`², prior N(0, `bias_sigma_m`²·I).
//! The navigation filter tracks the fix, so its position p̂ ≈ truth + b, and the position
//! relative to the target is p̂ − b̂ (what guidance and pointing use).
//!
//! **Measurement.** A detection of landmark i (ground point L_i = T + Δ_i, down 0) at pixel
//! z = (u, v), captured at t_c. From the navigation state *at the capture time* (p̂(t_c),
//! payload attitude Θ̂(t_c): a ring of the last [`HISTORY_LEN`] fsw ticks, so the camera's
//! latency does not turn into a pointing error), the camera is at
//! r_cam = (p̂ − [b; 0]) + T_Bᵀ·P_cam, and sees L_i along p_c = M·(L_i − r_cam) with
//! M = R_BC·T_B(Θ̂) (R_BC: the boresight δ below the payload's x axis, the plant's
//! `target_camera` axes). The predicted pixel is the pinhole projection
//! h(b) = (W/2 + f·x/z, H/2 + f·y/z), f = (W/2)/tan(FOV/2), and its Jacobian in b is
//! H = J_π·M·[I₂; 0] with J_π = (f/z)·[[1, 0, −x/z], [0, 1, −y/z]] (∂p_c/∂b = +M·[I₂; 0],
//! since r_cam moves by −b).
//!
//! **Noise.** R = r·I₂ with r = σ_px² + (f·σ_att·(1 + (x² + y²)/z²))² + (f·σ_pos/z)²: the
//! pixel noise the observation claims, the payload attitude estimate's error (a rotation
//! δθ moves the image by f·δθ at the centre, more towards the edges) and the navigation
//! position's own error at the slant range z.
//!
//! **Update.** Gate of the extended Kalman filter: ν = z − h(b̂), S = H·P·Hᵀ + R,
//! NIS = νᵀ·S⁻¹·ν; the detection is rejected when NIS > `gate_nis` (χ²₂: 13.8 is the
//! 99.9 % point). Update of the iterated EKF (at most [`IEKF_ITERATIONS`] linearisations,
//! Gauss–Newton on the projection): b_{i+1} = b̂ + K_i·(z − h(b_i) − H_i·(b̂ − b_i)),
//! K_i = P·H_iᵀ·(H_i·P·H_iᵀ + R_i)⁻¹, then P = (I − K·H)·P·(I − K·H)ᵀ + K·R·Kᵀ (Joseph
//! form) with the last K and H. A single linearisation from a prior σ of 300 m leaves
//! metres to tens of metres of error where the bias subtends 10–20°, and the collapsed
//! covariance then rejects every true detection after it. After
//! `reacquire_after_rejections` rejections in a row the covariance is opened back to the
//! prior (b̂ kept), so that one accepted false detection cannot lock the filter out of
//! the true ones.
//!
//! **Acquisition.** While the bias is uncertain (its largest 1-σ above
//! `acquisition_sigma_m`), the gate is wide enough to pass a false detection (a random
//! pixel) now and then, and one such update would pull b̂ hundreds of metres off. So a
//! detection is first held; it is fused only together with a second one, captured within
//! `confirm_window_s`, that passes the gate after it (two false detections in a row that
//! agree are improbable: 1 % each, and the second must fall in the first's gate). A held
//! detection not confirmed counts as rejected. Work per observation: at most
//! `MAX_LANDMARKS` + 1 2×2 updates.

use interfaces::{CameraNavTelemetry, Header, TargetObservation, MAX_LANDMARKS};
use nalgebra::{Matrix2, Matrix3, Vector2, Vector3};
use serde::{Deserialize, Serialize};

use crate::config::{check, ConfigError};
use crate::math::rotation_g_to_body;

/// Most linearisations of one detection's iterated-EKF update ([`FixBiasFilter`]'s
/// `detection`): bounded work per observation.
pub const IEKF_ITERATIONS: usize = 5;

/// \[m\] The iterated update stops when a linearisation moves b by less than this.
pub const IEKF_TOLERANCE_M: f32 = 0.05;

/// A landmark's line of sight from one navigation state: M = R_BC·T_B and
/// p_c(0) = M·(L − r_cam(b = 0)).
#[derive(Debug, Clone, Copy)]
struct Sight {
    m: Matrix3<f32>,
    pc0: Vector3<f32>,
}

/// A predicted detection: pixel, Jacobian in b, measurement variance.
#[derive(Debug, Clone, Copy)]
struct Prediction {
    pixel: Vector2<f32>,
    h: Matrix2<f32>,
    r: f32,
}

/// Navigation states kept for the camera's latency: one per fsw tick, 0.63 s at 100 Hz.
/// An observation captured earlier than that is rejected.
pub const HISTORY_LEN: usize = 64;

/// The on-board model of the payload camera: its calibration and the landmark map. The
/// SIL fills it from `[plant.target_camera]` and `[plant.camera] position_from_joint_m`
/// when the scenario does not give `[fsw.camera_nav.camera]` (an on-board calibration that
/// differs from the truth is given there).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraModelParams {
    /// \[deg\] depression δ of the boresight below the payload's x axis, range [−90, 90].
    pub depression_deg: f32,
    /// \[px\] image width W, range [2, 65536].
    pub image_width_px: u32,
    /// \[px\] image height H, range [2, 65536].
    pub image_height_px: u32,
    /// \[deg\] horizontal field of view across the width, range (0, 170].
    pub horizontal_fov_deg: f32,
    /// \[m\] camera position from joint C, payload body axes (P_cam), each |·| ≤ 100.
    pub position_from_joint_m: [f32; 3],
    /// \[m\] landmark offsets [North, East] from the landing target on the ground, the first
    /// `landmark_count` used; each |·| ≤ 1e4.
    pub landmarks_ne_m: [[f32; 2]; MAX_LANDMARKS],
    /// Landmarks in the map, 1 to `MAX_LANDMARKS`.
    pub landmark_count: u8,
}

/// Parameters of the fix-bias filter, `[fsw.camera_nav]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CameraNavParams {
    /// Fuse the payload camera's target observations (estimate the fix bias; guidance
    /// and pointing then use the position relative to the target). Default false.
    pub enabled: bool,
    /// \[m\] prior 1-σ of the bias per horizontal axis. Default 300, range (0, 1e5].
    pub bias_sigma_m: f32,
    /// \[m/√s\] random walk of the bias. Default 0.5, range [0, 100].
    pub bias_walk_m_per_sqrt_s: f32,
    /// \[rad\] 1-σ error of the payload attitude estimate per axis (measured: ≈ 1 mrad on
    /// the Table 13.1 attitude sensor with the gyro). Default 0.0015, range [0, 1].
    pub attitude_sigma_rad: f32,
    /// \[m\] 1-σ error of the navigation position relative to the biased fix. Default 3,
    /// range [0, 1e4].
    pub position_sigma_m: f32,
    /// Gate on the normalised innovation squared (χ², 2 degrees of freedom). Default
    /// 13.8 (99.9 %), range (0, 1e6].
    pub gate_nis: f32,
    /// Rejections in a row after which the covariance reopens to the prior. Default 20
    /// (10 s of frames at 2 Hz), range [1, 1e6].
    pub reacquire_after_rejections: u32,
    /// \[m\] above this largest 1-σ of the bias a detection is fused only when a second
    /// one confirms it (module doc). Default 50, range [0, 1e5].
    pub acquisition_sigma_m: f32,
    /// \[s\] longest time between a held detection and the one that confirms it. Default
    /// 2 (4 frames at 2 Hz), range (0, 60].
    pub confirm_window_s: f32,
    /// The camera (None: the SIL fills it from the plant's; needed when `enabled`).
    pub camera: Option<CameraModelParams>,
}

impl Default for CameraNavParams {
    fn default() -> Self {
        Self {
            enabled: false,
            bias_sigma_m: 300.0,
            bias_walk_m_per_sqrt_s: 0.5,
            attitude_sigma_rad: 0.0015,
            position_sigma_m: 3.0,
            gate_nis: 13.8,
            reacquire_after_rejections: 20,
            acquisition_sigma_m: 50.0,
            confirm_window_s: 2.0,
            camera: None,
        }
    }
}

impl CameraNavParams {
    /// Check every parameter.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let v = self.bias_sigma_m;
        check("fsw.camera_nav.bias_sigma_m", v, v > 0.0 && v <= 1e5, "(0, 1e5]")?;
        let v = self.bias_walk_m_per_sqrt_s;
        check(
            "fsw.camera_nav.bias_walk_m_per_sqrt_s",
            v,
            (0.0..=100.0).contains(&v),
            "[0, 100]",
        )?;
        let v = self.attitude_sigma_rad;
        check(
            "fsw.camera_nav.attitude_sigma_rad",
            v,
            (0.0..=1.0).contains(&v),
            "[0, 1]",
        )?;
        let v = self.position_sigma_m;
        check(
            "fsw.camera_nav.position_sigma_m",
            v,
            (0.0..=1e4).contains(&v),
            "[0, 1e4]",
        )?;
        let v = self.gate_nis;
        check("fsw.camera_nav.gate_nis", v, v > 0.0 && v <= 1e6, "(0, 1e6]")?;
        let v = self.reacquire_after_rejections;
        check(
            "fsw.camera_nav.reacquire_after_rejections",
            v as f32,
            (1..=1_000_000).contains(&v),
            "[1, 1e6]",
        )?;
        let v = self.acquisition_sigma_m;
        check(
            "fsw.camera_nav.acquisition_sigma_m",
            v,
            (0.0..=1e5).contains(&v),
            "[0, 1e5]",
        )?;
        let v = self.confirm_window_s;
        check("fsw.camera_nav.confirm_window_s", v, v > 0.0 && v <= 60.0, "(0, 60]")?;
        match &self.camera {
            Some(c) => c.validate(),
            None => check(
                "fsw.camera_nav.camera",
                f32::from(u8::from(self.enabled)),
                !self.enabled,
                "a camera model when enabled ([fsw.camera_nav.camera], or [plant.target_camera] in the SIL)",
            ),
        }
    }
}

impl CameraModelParams {
    fn validate(&self) -> Result<(), ConfigError> {
        let v = self.depression_deg;
        check(
            "fsw.camera_nav.camera.depression_deg",
            v,
            (-90.0..=90.0).contains(&v),
            "[-90, 90]",
        )?;
        for (k, v) in [
            ("fsw.camera_nav.camera.image_width_px", self.image_width_px),
            ("fsw.camera_nav.camera.image_height_px", self.image_height_px),
        ] {
            check(k, v as f32, (2..=65_536).contains(&v), "[2, 65536]")?;
        }
        let v = self.horizontal_fov_deg;
        check(
            "fsw.camera_nav.camera.horizontal_fov_deg",
            v,
            v > 0.0 && v <= 170.0,
            "(0, 170]",
        )?;
        for v in self.position_from_joint_m {
            check(
                "fsw.camera_nav.camera.position_from_joint_m",
                v,
                v.abs() <= 100.0,
                "[-100, 100]",
            )?;
        }
        let n = self.landmark_count;
        check(
            "fsw.camera_nav.camera.landmark_count",
            f32::from(n),
            (1..=MAX_LANDMARKS as u8).contains(&n),
            "1 to 4 (interfaces::MAX_LANDMARKS)",
        )?;
        for v in self.landmarks_ne_m.iter().flatten() {
            check(
                "fsw.camera_nav.camera.landmarks_ne_m",
                *v,
                v.abs() <= 1e4,
                "[-1e4, 1e4]",
            )?;
        }
        Ok(())
    }
}

/// The navigation state of one fsw tick, kept for the camera's latency.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Snapshot {
    time_us: u64,
    /// \[m\] NED position of joint C (the fix's frame, biased).
    position_ned_m: [f32; 3],
    /// \[rad\] payload 3-2-1 Euler angles.
    euler_payload_rad: [f32; 3],
}

/// A detection held for confirmation while acquiring.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Held {
    snapshot: Snapshot,
    landmark: u8,
    pixel: [f32; 2],
    pixel_sigma_px: f32,
}

/// What one detection did.
#[derive(Debug, Clone, Copy, PartialEq)]
struct DetectionUpdate {
    innovation_px: [f32; 2],
    nis: f32,
    accepted: bool,
}

/// The fix-bias filter (module doc).
#[derive(Debug, Clone)]
pub struct FixBiasFilter {
    params: CameraNavParams,
    /// Pinhole model: focal length \[px\], image centre \[px\], R_BC.
    focal_px: f32,
    centre_px: [f32; 2],
    rotation_body_to_camera: Matrix3<f32>,
    p_cam_body_m: Vector3<f32>,
    /// \[m\] landmarks NED (down 0), the first `landmark_count`.
    landmarks_ned_m: [Vector3<f32>; MAX_LANDMARKS],
    landmark_count: usize,
    bias_ne_m: Vector2<f32>,
    covariance_m2: Matrix2<f32>,
    /// \[µs\] capture time of the last observation processed (the covariance is propagated
    /// from it).
    last_time_us: Option<u64>,
    history: [Option<Snapshot>; HISTORY_LEN],
    next_slot: usize,
    consecutive_rejections: u32,
    updates_accepted: u32,
    updates_rejected: u32,
    reacquisitions: u32,
    /// The detection held for confirmation (acquisition).
    held: Option<Held>,
}

impl FixBiasFilter {
    /// The filter of `params` for the landing target at `target_ne_m` (\[m\] North, East of
    /// the release point's surface projection). `params` are checked; when not `enabled`
    /// (or without a camera) the filter estimates nothing and its bias stays zero.
    pub fn new(params: &CameraNavParams, target_ne_m: [f32; 2]) -> Result<Self, ConfigError> {
        params.validate()?;
        Ok(Self::from_checked(params, target_ne_m))
    }

    /// [`FixBiasFilter::new`] for parameters already checked.
    #[must_use]
    pub(crate) fn from_checked(params: &CameraNavParams, target_ne_m: [f32; 2]) -> Self {
        let mut landmarks_ned_m = [Vector3::zeros(); MAX_LANDMARKS];
        let mut landmark_count = 0;
        let (mut focal_px, mut centre_px) = (1.0, [0.0; 2]);
        let mut rotation_body_to_camera = Matrix3::identity();
        let mut p_cam_body_m = Vector3::zeros();
        if let Some(c) = &params.camera {
            landmark_count = usize::from(c.landmark_count).min(MAX_LANDMARKS);
            for (l, d) in landmarks_ned_m.iter_mut().zip(c.landmarks_ne_m.iter()) {
                *l = Vector3::new(target_ne_m[0] + d[0], target_ne_m[1] + d[1], 0.0);
            }
            let w = c.image_width_px as f32;
            focal_px = 0.5 * w / libm::tanf(0.5 * c.horizontal_fov_deg.to_radians());
            centre_px = [0.5 * w, 0.5 * c.image_height_px as f32];
            let (s, co) = libm::sincosf(c.depression_deg.to_radians());
            rotation_body_to_camera = Matrix3::new(0.0, 1.0, 0.0, -s, 0.0, co, co, 0.0, s);
            p_cam_body_m = Vector3::from(c.position_from_joint_m);
        }
        let mut f = Self {
            params: params.clone(),
            focal_px,
            centre_px,
            rotation_body_to_camera,
            p_cam_body_m,
            landmarks_ned_m,
            landmark_count,
            bias_ne_m: Vector2::zeros(),
            covariance_m2: Matrix2::zeros(),
            last_time_us: None,
            history: [None; HISTORY_LEN],
            next_slot: 0,
            consecutive_rejections: 0,
            updates_accepted: 0,
            updates_rejected: 0,
            reacquisitions: 0,
            held: None,
        };
        f.reset();
        f
    }

    /// Back to the prior (the history emptied, the counters zeroed).
    pub fn reset(&mut self) {
        let s2 = self.params.bias_sigma_m * self.params.bias_sigma_m;
        self.bias_ne_m = Vector2::zeros();
        self.covariance_m2 = Matrix2::from_diagonal_element(s2);
        self.last_time_us = None;
        self.history = [None; HISTORY_LEN];
        self.next_slot = 0;
        self.consecutive_rejections = 0;
        self.updates_accepted = 0;
        self.updates_rejected = 0;
        self.reacquisitions = 0;
        self.held = None;
    }

    /// Whether the bias is still being acquired: its largest 1-σ above
    /// `acquisition_sigma_m` (detections then need a confirmation).
    #[must_use]
    pub fn acquiring(&self) -> bool {
        let p = &self.covariance_m2;
        let a = self.params.acquisition_sigma_m;
        p.m11.max(p.m22) > a * a
    }

    /// Whether the filter fuses observations.
    #[must_use]
    pub fn enabled(&self) -> bool {
        self.params.enabled && self.landmark_count > 0
    }

    /// \[m\] the bias estimate b̂ (North, East); zero when not enabled.
    #[must_use]
    pub fn bias_ne_m(&self) -> [f32; 2] {
        [self.bias_ne_m.x, self.bias_ne_m.y]
    }

    /// Keep this fsw tick's navigation state for observations captured now (nothing when
    /// not enabled or not finite).
    pub fn record(&mut self, time_us: u64, position_ned_m: [f32; 3], euler_payload_rad: Option<[f32; 3]>) {
        let Some(euler_payload_rad) = euler_payload_rad else {
            return;
        };
        if !self.enabled() || !crate::math::all_finite(&position_ned_m) || !crate::math::all_finite(&euler_payload_rad)
        {
            return;
        }
        if let Some(slot) = self.history.get_mut(self.next_slot) {
            *slot = Some(Snapshot {
                time_us,
                position_ned_m,
                euler_payload_rad,
            });
        }
        self.next_slot = (self.next_slot + 1) % HISTORY_LEN;
    }

    /// Fuse one observation (taken by ingest this tick); the telemetry of what it did.
    /// `None` when not enabled.
    pub fn update(&mut self, header: Header, obs: &TargetObservation) -> Option<CameraNavTelemetry> {
        if !self.enabled() {
            return None;
        }
        let count = usize::from(obs.detection_count).min(MAX_LANDMARKS);
        let mut out = CameraNavTelemetry {
            header,
            observation_seq: obs.header.seq,
            capture_time_us: obs.header.time_us,
            innovation_px: [f32::NAN; 2],
            nis: f32::NAN,
            ..CameraNavTelemetry::default()
        };
        let capture = obs.header.time_us;
        // The tick of the capture (the camera captures on fsw ticks; the latest state not
        // after it, within one tick).
        let snapshot = self
            .history
            .iter()
            .flatten()
            .filter(|s| s.time_us <= capture && capture - s.time_us < interfaces::rates::FSW_DT_US)
            .max_by_key(|s| s.time_us)
            .copied();
        if snapshot.is_some() {
            // Propagate the random walk to the capture time.
            let dt_s = self
                .last_time_us
                .map_or(0.0, |t| capture.saturating_sub(t) as f32 * 1e-6);
            let q = self.params.bias_walk_m_per_sqrt_s * self.params.bias_walk_m_per_sqrt_s;
            self.covariance_m2 += Matrix2::from_diagonal_element(q * dt_s);
            self.last_time_us = Some(capture);
        }
        for (i, d) in obs.detections.iter().take(count).enumerate() {
            let pixel = [d.u_px, d.v_px];
            let (r, confirmed, held) = match snapshot {
                None => (None, 0, false),
                Some(s) if self.acquiring() => self.acquire(&s, d.landmark, pixel, obs.pixel_sigma_px, &mut out),
                Some(s) => {
                    let r = self.detection(&s, d.landmark, pixel, obs.pixel_sigma_px);
                    (r, u8::from(r.is_some_and(|r| r.accepted)), false)
                }
            };
            if i == 0 {
                if let Some(r) = r {
                    out.innovation_px = r.innovation_px;
                    out.nis = r.nis;
                }
            }
            if confirmed > 0 {
                out.accepted = out.accepted.saturating_add(confirmed);
                self.updates_accepted = self.updates_accepted.wrapping_add(u32::from(confirmed));
                self.consecutive_rejections = 0;
            } else if !held {
                self.reject(&mut out);
            }
        }
        out.bias_ne_m = self.bias_ne_m();
        let p = &self.covariance_m2;
        out.bias_covariance_m2 = [p.m11, p.m12, p.m22];
        out.updates_accepted = self.updates_accepted;
        out.updates_rejected = self.updates_rejected;
        out.reacquisitions = self.reacquisitions;
        Some(out)
    }

    /// Count one rejected detection; after a run of them, reopen the covariance.
    fn reject(&mut self, out: &mut CameraNavTelemetry) {
        out.rejected = out.rejected.saturating_add(1);
        self.updates_rejected = self.updates_rejected.wrapping_add(1);
        self.consecutive_rejections = self.consecutive_rejections.saturating_add(1);
        if self.consecutive_rejections >= self.params.reacquire_after_rejections {
            let s2 = self.params.bias_sigma_m * self.params.bias_sigma_m;
            self.covariance_m2 = Matrix2::from_diagonal_element(s2);
            self.consecutive_rejections = 0;
            self.reacquisitions = self.reacquisitions.wrapping_add(1);
        }
    }

    /// A detection while acquiring: fused together with the held one when both pass the
    /// gate in turn (the held one first) within the confirmation window; otherwise this one
    /// is held instead (the one it replaces counted as rejected). Returns this detection's
    /// update, if one was computed, how many detections were fused (0 or 2) and whether
    /// this one is now held (counted later).
    fn acquire(
        &mut self,
        s: &Snapshot,
        landmark: u8,
        pixel: [f32; 2],
        pixel_sigma_px: f32,
        out: &mut CameraNavTelemetry,
    ) -> (Option<DetectionUpdate>, u8, bool) {
        let window_us = (self.params.confirm_window_s * 1e6) as u64;
        let now = Held {
            snapshot: *s,
            landmark,
            pixel,
            pixel_sigma_px,
        };
        let previous = self.held.replace(now);
        let Some(held) =
            previous.filter(|h| s.time_us > h.snapshot.time_us && s.time_us - h.snapshot.time_us <= window_us)
        else {
            if previous.is_some() {
                // Expired unconfirmed.
                self.reject(out);
            }
            return (None, 0, true);
        };
        let (b, p) = (self.bias_ne_m, self.covariance_m2);
        let first = self.detection(&held.snapshot, held.landmark, held.pixel, held.pixel_sigma_px);
        let second = first
            .filter(|r| r.accepted)
            .and_then(|_| self.detection(s, landmark, pixel, pixel_sigma_px));
        if second.is_some_and(|r| r.accepted) {
            self.held = None;
            return (second, 2, false);
        }
        // Not confirmed: undo the held one's update, count it rejected; this one is held.
        self.bias_ne_m = b;
        self.covariance_m2 = p;
        self.reject(out);
        (second, 0, true)
    }

    /// The predicted pixel of a landmark along `sight` with the bias `b`, the Jacobian H = ∂h/∂b there and the measurement variance r (module doc);
    /// `None` when the landmark is behind the camera or predicted more than an image's
    /// size outside it.
    fn predict(&self, sight: &Sight, b: Vector2<f32>, pixel_sigma_px: f32) -> Option<Prediction> {
        // r_cam moves by −[b; 0]: p_c = M·(L − r_cam) = p_c(0) + M·[b; 0].
        let m = &sight.m;
        let pc = sight.pc0 + m.column(0) * b.x + m.column(1) * b.y;
        if pc.z.is_nan() || pc.z <= 1.0 {
            return None;
        }
        let (x, y, z) = (pc.x, pc.y, pc.z);
        let f = self.focal_px;
        let pixel = Vector2::new(self.centre_px[0] + f * x / z, self.centre_px[1] + f * y / z);
        // A landmark predicted more than an image's width or height outside the image (near
        // the ground, where a few metres of bias turn the line of sight by tens of degrees)
        // cannot be linearised about: no prediction.
        let (cu, cv) = (self.centre_px[0], self.centre_px[1]);
        if (pixel.x - cu).abs() > 3.0 * cu || (pixel.y - cv).abs() > 3.0 * cv {
            return None;
        }
        // H = J_π · M[:, 0..2].
        let j = nalgebra::Matrix2x3::new(f / z, 0.0, -f * x / (z * z), 0.0, f / z, -f * y / (z * z));
        let h: Matrix2<f32> = j * m.fixed_view::<3, 2>(0, 0);
        let edge = 1.0 + (x * x + y * y) / (z * z);
        let att_px = f * self.params.attitude_sigma_rad * edge;
        let pos_px = f * self.params.position_sigma_m / z;
        let r = pixel_sigma_px * pixel_sigma_px + att_px * att_px + pos_px * pos_px;
        Some(Prediction { pixel, h, r })
    }

    /// One detection of `landmark` at `pixel` from the navigation state `s`: the
    /// innovation, its NIS and whether the update was made. `None` when no prediction can
    /// be made (an unknown landmark, the landmark behind the camera, a singular S).
    ///
    /// The gate is the EKF's (the innovation and S linearised at the prior b̂). The update
    /// is the iterated EKF's (Gauss–Newton on the pinhole projection, at most
    /// [`IEKF_ITERATIONS`] linearisations): b_{i+1} = b̂ + K_i·(z − h(b_i) − H_i·(b̂ − b_i)),
    /// K_i = P·H_iᵀ·(H_i·P·H_iᵀ + R_i)⁻¹, then the Joseph form with the last K and H.
    /// From a prior σ of 300 m at a few km of slant range, one linearisation leaves an
    /// error of tens of metres (the projection bends over the 10–20° a bias of several
    /// hundred metres subtends), which the next detection, now gated by the collapsed
    /// covariance, rejects: the filter never acquires (session 20: 10 of the 90 dispersed
    /// campaign runs flown to the target).
    fn detection(
        &mut self,
        s: &Snapshot,
        landmark: u8,
        pixel: [f32; 2],
        pixel_sigma_px: f32,
    ) -> Option<DetectionUpdate> {
        let l = *self
            .landmarks_ned_m
            .get(usize::from(landmark))
            .filter(|_| usize::from(landmark) < self.landmark_count)?;
        let b = self.bias_ne_m;
        let z_px = Vector2::new(pixel[0], pixel[1]);
        // The line of sight without bias, once per detection (the iterations move b only).
        let t_b = rotation_g_to_body(&s.euler_payload_rad);
        let m = self.rotation_body_to_camera * t_b;
        let r0 = Vector3::from(s.position_ned_m) + t_b.transpose() * self.p_cam_body_m;
        let sight = Sight { m, pc0: m * (l - r0) };
        let first = self.predict(&sight, b, pixel_sigma_px)?;
        let nu = z_px - first.pixel;
        let pk = self.covariance_m2;
        let s_inv = (first.h * pk * first.h.transpose() + Matrix2::from_diagonal_element(first.r)).try_inverse()?;
        let nis = (nu.transpose() * s_inv * nu).x;
        if !nis.is_finite() {
            return None;
        }
        let accepted = nis <= self.params.gate_nis;
        if accepted {
            let mut k = pk * first.h.transpose() * s_inv;
            let (mut h, mut r) = (first.h, first.r);
            let mut b_i = b + k * nu;
            for _ in 1..IEKF_ITERATIONS {
                let Some(at) = self.predict(&sight, b_i, pixel_sigma_px) else {
                    break;
                };
                let Some(s_inv) = (at.h * pk * at.h.transpose() + Matrix2::from_diagonal_element(at.r)).try_inverse()
                else {
                    break;
                };
                let k_i = pk * at.h.transpose() * s_inv;
                let next = b + k_i * (z_px - at.pixel - at.h * (b - b_i));
                (k, h, r) = (k_i, at.h, at.r);
                let step = (next - b_i).norm();
                b_i = next;
                if step.is_nan() || step <= IEKF_TOLERANCE_M {
                    break;
                }
            }
            let r_m = Matrix2::from_diagonal_element(r);
            let i_kh = Matrix2::identity() - k * h;
            let new_p = i_kh * pk * i_kh.transpose() + k * r_m * k.transpose();
            let new_p = 0.5 * (new_p + new_p.transpose());
            if b_i.iter().chain(new_p.iter()).all(|v| v.is_finite()) {
                self.bias_ne_m = b_i;
                self.covariance_m2 = new_p;
            } else {
                return None;
            }
        }
        Some(DetectionUpdate {
            innovation_px: [nu.x, nu.y],
            nis,
            accepted,
        })
    }
}
