//! The payload camera as a sensor of the landing target (issue 21, part 2; docs/camera.md).
//!
//! **Geometry.** The camera sits at r_cam = r_C + T_Bᵀ·P_cam (`crate::camera`, the closed
//! form of eq. 12.27–12.28; P_cam = `[plant.camera] position_from_joint_m`) and points with
//! the *true* payload attitude T_B (3-2-1, G → payload body, [`rotation_g_to_body`]), so
//! that the pointing errors of the attitude law show in the image. Its boresight lies in the
//! payload's x–z plane, δ (`depression_deg`) below the forward x axis. Camera axes, in
//! payload body axes (right-handed, x_c × y_c = z_c):
//! - z_c (boresight) = ( cos δ, 0, sin δ),
//! - x_c (image right) = ( 0, 1, 0),
//! - y_c (image down) = (−sin δ, 0, cos δ).
//!
//! **Projection** (pinhole, no distortion). A ground point L (NED, down 0: the ground is at
//! altitude 0) is at p = R_BC·T_B·(L − r_cam) = (x, y, z) in camera axes, R_BC the matrix of
//! rows x_c, y_c, z_c. With f = (W/2)/tan(FOV/2) \[px\] (W × H pixels, FOV across the width,
//! square pixels) it projects to u = W/2 + f·x/z, v = H/2 + f·y/z, pixels from the image's
//! top-left corner (u right, v down; the image is [0, W) × [0, H)).
//!
//! **Detection**, per landmark: seen when z > 0, (u, v) inside the image, the camera's
//! altitude at most `haze_altitude_m` and the slant range |L − r_cam| at most
//! `max_range_m`; reported at (u, v) plus white noise σ = `pixel_sigma_px` on each axis,
//! if that noisy pixel is still inside the image. Per frame: with probability
//! `missed_detection_probability` nothing seen is reported; with probability
//! `false_detection_probability` the frame instead reports one landmark (uniformly drawn)
//! at a uniformly random pixel. Quality: 1 − ½·min(1, R/`max_range_m`) for a true
//! detection (R the slant range to the target), uniform in [0.25, 0.75) for a false one.
//!
//! **Timing.** A frame is captured on each tick due at `TARGET_CAMERA_RATE_HZ` from the
//! state of that tick, stamped with that time, and delivered at the first tick at or after
//! capture + `latency_s` (rounded to the tick): the frames wait in a queue in between.
//!
//! **Random draws.** Every frame draws the same numbers in the same order (miss, false,
//! false pixel u and v, false quality, false landmark, then 2 × `MAX_LANDMARKS` normals),
//! whatever it sees, from the camera's own stream (`RngStream::TargetCamera`): the other
//! sensors' noise is the same with the camera on or off.

use std::collections::VecDeque;

use interfaces::rates::{ticks_per_sample, FSW_RATE_HZ, TARGET_CAMERA_RATE_HZ};
use interfaces::{BusMessage, Header, LandmarkDetection, TargetObservation, MAX_LANDMARKS};
use nalgebra::{Matrix3, Vector3};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

use crate::camera::camera_offset_ned_m;
use crate::model::rotation_g_to_body;
use crate::params::TargetCameraParams;
use crate::Plant;

/// Lowest quality of a false detection (uniform in [MIN, MIN + SPAN), [0.25, 0.75)).
pub const FALSE_QUALITY_MIN: f64 = 0.25;
/// Width of the quality range of a false detection.
pub const FALSE_QUALITY_SPAN: f64 = 0.5;

/// The camera's geometry: boresight, pinhole intrinsics, mounting and visibility limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraGeometry {
    /// \[rad\] depression δ of the boresight below the payload's x axis.
    pub depression_rad: f64,
    /// \[px\] image width W.
    pub width_px: f64,
    /// \[px\] image height H.
    pub height_px: f64,
    /// \[px\] focal length f = (W/2)/tan(FOV/2).
    pub focal_px: f64,
    /// \[m\] camera position from joint C, payload body axes (P_cam).
    pub p_cam_body_m: Vector3<f64>,
    /// \[m\] highest altitude of the camera at which anything is detectable.
    pub haze_altitude_m: f64,
    /// \[m\] largest slant range at which a landmark is detectable.
    pub max_range_m: f64,
}

/// What the camera makes of one ground point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Sight {
    /// Detectable, at this noiseless pixel (u, v) \[px\].
    Visible([f64; 2]),
    /// Behind the image plane (z ≤ 0 in camera axes).
    Behind,
    /// In front, but projecting outside the image.
    OutsideImage,
    /// The camera is above the haze altitude.
    AboveHaze,
    /// Beyond the visibility range.
    BeyondRange,
}

impl CameraGeometry {
    /// The geometry of `params` with the camera at `p_cam_body_m` (P_cam).
    #[must_use]
    pub fn new(params: &TargetCameraParams, p_cam_body_m: [f64; 3]) -> Self {
        let width_px = f64::from(params.image_width_px);
        Self {
            depression_rad: params.depression_deg.to_radians(),
            width_px,
            height_px: f64::from(params.image_height_px),
            focal_px: 0.5 * width_px / (0.5 * params.horizontal_fov_deg.to_radians()).tan(),
            p_cam_body_m: Vector3::from(p_cam_body_m),
            haze_altitude_m: params.haze_altitude_m,
            max_range_m: params.max_range_m,
        }
    }

    /// R_BC, payload body → camera axes (passive: p_cam = R_BC·p_body); rows x_c, y_c, z_c.
    #[must_use]
    pub fn rotation_body_to_camera(&self) -> Matrix3<f64> {
        let (s, c) = self.depression_rad.sin_cos();
        Matrix3::new(0.0, 1.0, 0.0, -s, 0.0, c, c, 0.0, s)
    }

    /// \[m\] NED position of the camera, r_C + T_Bᵀ·P_cam, for joint C at `joint_ned_m` and
    /// payload Euler angles `euler_payload_rad` (3-2-1, G → body).
    #[must_use]
    pub fn camera_position_ned_m(&self, joint_ned_m: &Vector3<f64>, euler_payload_rad: &Vector3<f64>) -> Vector3<f64> {
        joint_ned_m + camera_offset_ned_m(&self.p_cam_body_m, euler_payload_rad)
    }

    /// \[m\] `point_ned_m` in camera axes, p = R_BC·T_B·(L − r_cam), seen from a camera at
    /// `camera_ned_m` on a payload at `euler_payload_rad`.
    #[must_use]
    pub fn camera_axes_m(
        &self,
        point_ned_m: &Vector3<f64>,
        camera_ned_m: &Vector3<f64>,
        euler_payload_rad: &Vector3<f64>,
    ) -> Vector3<f64> {
        self.rotation_body_to_camera() * rotation_g_to_body(euler_payload_rad) * (point_ned_m - camera_ned_m)
    }

    /// \[px\] pixel (u, v) of a point at `p` in camera axes, u = W/2 + f·x/z,
    /// v = H/2 + f·y/z; `None` when it is not in front of the camera (z ≤ 0).
    #[must_use]
    pub fn project(&self, p: &Vector3<f64>) -> Option<[f64; 2]> {
        (p.z > 0.0).then(|| {
            [
                0.5 * self.width_px + self.focal_px * p.x / p.z,
                0.5 * self.height_px + self.focal_px * p.y / p.z,
            ]
        })
    }

    /// The ray (camera axes, z = 1) through pixel (u, v): the inverse of [`Self::project`].
    #[must_use]
    pub fn ray_camera_axes(&self, pixel: [f64; 2]) -> Vector3<f64> {
        Vector3::new(
            (pixel[0] - 0.5 * self.width_px) / self.focal_px,
            (pixel[1] - 0.5 * self.height_px) / self.focal_px,
            1.0,
        )
    }

    /// Whether `pixel` lies in the image, [0, W) × [0, H).
    #[must_use]
    pub fn inside(&self, pixel: [f64; 2]) -> bool {
        (0.0..self.width_px).contains(&pixel[0]) && (0.0..self.height_px).contains(&pixel[1])
    }

    /// What a camera at `camera_ned_m` on a payload at `euler_payload_rad` makes of the
    /// ground point `point_ned_m` (haze first, then range, then the image).
    #[must_use]
    pub fn sight(
        &self,
        point_ned_m: &Vector3<f64>,
        camera_ned_m: &Vector3<f64>,
        euler_payload_rad: &Vector3<f64>,
    ) -> Sight {
        if -camera_ned_m.z > self.haze_altitude_m {
            return Sight::AboveHaze;
        }
        if (point_ned_m - camera_ned_m).norm() > self.max_range_m {
            return Sight::BeyondRange;
        }
        let p = self.camera_axes_m(point_ned_m, camera_ned_m, euler_payload_rad);
        match self.project(&p) {
            None => Sight::Behind,
            Some(px) if self.inside(px) => Sight::Visible(px),
            Some(_) => Sight::OutsideImage,
        }
    }
}

/// A frame captured and not yet delivered.
#[derive(Debug, Clone, Copy)]
struct Pending {
    /// fsw tick at which it is delivered.
    due_tick: u64,
    observation: TargetObservation,
    /// It carries a false detection.
    false_detection: bool,
}

/// The payload camera looking for the landing target: captures, the delivery queue and
/// the count of false detections delivered.
#[derive(Debug, Clone)]
pub struct TargetCamera {
    geometry: CameraGeometry,
    /// \[m\] NED of each landmark (the target plus its offset, on the ground).
    landmarks_ned_m: Vec<Vector3<f64>>,
    /// \[m\] NED of the target.
    target_ned_m: Vector3<f64>,
    pixel_sigma_px: f64,
    missed_probability: f64,
    false_probability: f64,
    latency_ticks: u64,
    rng: ChaCha8Rng,
    seq: u32,
    pending: VecDeque<Pending>,
    frames_delivered: u64,
    false_detections_delivered: u32,
    last_false_seq: u32,
}

impl TargetCamera {
    /// The camera of `params` at `p_cam_body_m` looking for the target at `target_ne_m`
    /// (\[m\] North, East of the release point's surface projection, on the ground), drawing
    /// from `rng`. With `perfect` (`perfect_sensors`) it reports the noiseless pixels and
    /// never misses nor invents a detection.
    #[must_use]
    pub fn new(
        params: &TargetCameraParams,
        p_cam_body_m: [f64; 3],
        target_ne_m: [f64; 2],
        perfect: bool,
        rng: ChaCha8Rng,
    ) -> Self {
        let target_ned_m = Vector3::new(target_ne_m[0], target_ne_m[1], 0.0);
        let noise = if perfect { 0.0 } else { 1.0 };
        Self {
            geometry: CameraGeometry::new(params, p_cam_body_m),
            landmarks_ned_m: params
                .landmarks_ne_m
                .iter()
                .take(MAX_LANDMARKS)
                .map(|d| target_ned_m + Vector3::new(d[0], d[1], 0.0))
                .collect(),
            target_ned_m,
            pixel_sigma_px: noise * params.pixel_sigma_px,
            missed_probability: noise * params.missed_detection_probability,
            false_probability: noise * params.false_detection_probability,
            latency_ticks: (params.latency_s * f64::from(FSW_RATE_HZ)).round() as u64,
            rng,
            seq: 0,
            pending: VecDeque::new(),
            frames_delivered: 0,
            false_detections_delivered: 0,
            last_false_seq: 0,
        }
    }

    /// The camera's geometry.
    #[must_use]
    pub fn geometry(&self) -> &CameraGeometry {
        &self.geometry
    }

    /// False detections delivered so far (truth: the fsw cannot tell them).
    #[must_use]
    pub fn false_detections(&self) -> u32 {
        self.false_detections_delivered
    }

    /// Whether the target is in the image now, from the plant's state (geometry only: no
    /// miss, no false detection drawn).
    #[must_use]
    pub fn target_in_view(&self, plant: &Plant) -> bool {
        let s = plant.state();
        let g = &self.geometry;
        let camera_ned_m = g.camera_position_ned_m(&s.position_ned_m, &s.euler_payload_rad);
        matches!(
            g.sight(&self.target_ned_m, &camera_ned_m, &s.euler_payload_rad),
            Sight::Visible(_)
        )
    }

    /// Sequence number of the last false detection delivered (0 before the first).
    #[must_use]
    pub fn last_false_seq(&self) -> u32 {
        self.last_false_seq
    }

    /// Frames delivered so far.
    #[must_use]
    pub fn frames(&self) -> u64 {
        self.frames_delivered
    }

    /// One frame of joint C at `joint_ned_m` and payload attitude `euler_payload_rad`,
    /// stamped `time_us`; and whether it carries a false detection. Draws the frame's
    /// random numbers (always the same count).
    pub fn capture(
        &mut self,
        time_us: u64,
        joint_ned_m: &Vector3<f64>,
        euler_payload_rad: &Vector3<f64>,
    ) -> (TargetObservation, bool) {
        let rng = &mut self.rng;
        let miss = rng.random::<f64>() < self.missed_probability;
        let false_detection = rng.random::<f64>() < self.false_probability;
        let g = &self.geometry;
        let false_pixel = [rng.random::<f64>() * g.width_px, rng.random::<f64>() * g.height_px];
        let false_quality = FALSE_QUALITY_MIN + FALSE_QUALITY_SPAN * rng.random::<f64>();
        let n = self.landmarks_ned_m.len().max(1);
        let false_landmark = ((rng.random::<f64>() * n as f64) as usize).min(n - 1);
        let mut noise = [[0.0f64; 2]; MAX_LANDMARKS];
        for px in &mut noise {
            *px = [rng.sample(StandardNormal), rng.sample(StandardNormal)];
        }

        let mut obs = TargetObservation {
            header: Header { seq: self.seq, time_us },
            pixel_sigma_px: self.pixel_sigma_px as f32,
            valid: true,
            ..TargetObservation::default()
        };
        self.seq = self.seq.wrapping_add(1);
        let push = |obs: &mut TargetObservation, landmark: usize, pixel: [f64; 2]| {
            if let Some(d) = obs.detections.get_mut(usize::from(obs.detection_count)) {
                *d = LandmarkDetection {
                    landmark: landmark as u8,
                    u_px: pixel[0] as f32,
                    v_px: pixel[1] as f32,
                    valid: true,
                };
                obs.detection_count += 1;
            }
        };
        let camera_ned_m = g.camera_position_ned_m(joint_ned_m, euler_payload_rad);
        if false_detection {
            push(&mut obs, false_landmark, false_pixel);
            obs.quality = false_quality as f32;
        } else if !miss {
            for (i, (landmark, n)) in self.landmarks_ned_m.iter().zip(noise).enumerate() {
                if let Sight::Visible([u, v]) = g.sight(landmark, &camera_ned_m, euler_payload_rad) {
                    let noisy = [u + self.pixel_sigma_px * n[0], v + self.pixel_sigma_px * n[1]];
                    if g.inside(noisy) {
                        push(&mut obs, i, noisy);
                    }
                }
            }
            if obs.detection_count > 0 {
                let range_m = (self.target_ned_m - camera_ned_m).norm();
                obs.quality = (1.0 - 0.5 * (range_m / g.max_range_m).min(1.0)) as f32;
            }
        }
        obs.in_view = obs.detection_count > 0;
        (obs, false_detection)
    }

    /// At fsw tick `tick` (time `time_us`): capture a frame from the plant's current state
    /// when one is due (`TARGET_CAMERA_RATE_HZ`), then append to `out` every frame whose
    /// delivery is due, oldest first.
    pub fn sample(&mut self, tick: u64, time_us: u64, plant: &Plant, out: &mut Vec<BusMessage>) {
        if tick.is_multiple_of(u64::from(ticks_per_sample(TARGET_CAMERA_RATE_HZ))) {
            let s = plant.state();
            let (observation, false_detection) = self.capture(time_us, &s.position_ned_m, &s.euler_payload_rad);
            self.pending.push_back(Pending {
                due_tick: tick + self.latency_ticks,
                observation,
                false_detection,
            });
        }
        while let Some(p) = self.pending.front().filter(|p| p.due_tick <= tick).copied() {
            self.pending.pop_front();
            out.push(BusMessage::TargetObservation(p.observation));
            self.frames_delivered += 1;
            if p.false_detection {
                self.false_detections_delivered = self.false_detections_delivered.wrapping_add(1);
                self.last_false_seq = p.observation.header.seq;
            }
        }
    }
}

#[cfg(test)]
mod tests;
