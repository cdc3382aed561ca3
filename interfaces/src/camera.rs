//! Observations of the landing target by the payload camera (plant → fsw; issue 21).
//!
//! **Projection model** (the plant's, `plant/src/target_camera.rs`; docs/camera.md): a
//! pinhole camera at r_cam = r_C + T_Bᵀ·P_cam (joint C, payload attitude T_B (3-2-1,
//! G → payload body), camera offset P_cam in payload body axes, `[plant.camera]
//! position_from_joint_m`), its boresight in the payload's x–z plane, δ below the
//! payload's forward x axis (`[plant.target_camera] depression_deg`). Camera axes:
//! - z_c (boresight) = ( cos δ, 0, sin δ) in payload body axes,
//! - x_c (image right) = ( 0, 1, 0) (payload body +y),
//! - y_c (image down) = z_c × x_c = (−sin δ, 0, cos δ).
//!
//! A ground point L (NED, down = 0: the ground is at altitude 0) is seen along
//! p = R_BC·T_B·(L − r_cam) = (x, y, z) in camera axes (R_BC: rows x_c, y_c, z_c) and
//! projects, with f = (W/2)/tan(FOV/2) pixels (W the image width, FOV the horizontal field of
//! view, square pixels), to
//!
//! u = W/2 + f·x/z,  v = H/2 + f·y/z,
//!
//! in pixels from the image's top-left corner (u right, v down; the image spans
//! [0, W) × [0, H), its centre at (W/2, H/2)), plus white noise of σ = `pixel_sigma_px`
//! on u and v. The header's time is the capture time (the geometry described); the message
//! arrives `latency_s` later.

use serde::{Deserialize, Serialize};

use crate::Header;

/// Most landmarks a [`TargetObservation`] reports (the landing target, or a small set of
/// landmarks around it on the ground map).
pub const MAX_LANDMARKS: usize = 4;

/// One landmark found in the image.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct LandmarkDetection {
    /// Index of the landmark in the ground map (`[plant.target_camera] landmarks_ne_m`), in
    /// `0..MAX_LANDMARKS`. Invalid: `valid == false`.
    pub landmark: u8,
    /// \[px\] image column from the image's left edge, positive right (see the module doc).
    pub u_px: f32,
    /// \[px\] image row from the image's top edge, positive down.
    pub v_px: f32,
    /// This entry is a detection (the first `detection_count` entries are; the others are
    /// zero and false).
    pub valid: bool,
}

/// What the payload camera saw of the landing target in one frame (plant → fsw,
/// `TARGET_CAMERA_RATE_HZ`). `in_view` false ("not in view") when nothing was detected:
/// the target outside the image or behind the camera, above the haze altitude or beyond
/// the visibility range, or a missed detection. A detection may be false (a random pixel
/// reported like a true one, usually with a lower `quality`): the receiver cannot tell.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct TargetObservation {
    /// Header; `time_us` is the capture time (the time of the geometry described), earlier
    /// than the tick it arrives in by the camera's latency.
    pub header: Header,
    /// The target was detected in this frame (`detection_count > 0`).
    pub in_view: bool,
    /// The detections, the first `detection_count` valid, at most one per landmark.
    pub detections: [LandmarkDetection; MAX_LANDMARKS],
    /// Number of valid entries of `detections`, in `0..=MAX_LANDMARKS`.
    pub detection_count: u8,
    /// Detection confidence in \[0, 1\] (0 when `in_view` is false).
    pub quality: f32,
    /// \[px\] 1-σ pixel noise on u and v claimed by the source.
    pub pixel_sigma_px: f32,
    /// The observation is usable (false: camera failed; ignore the message).
    pub valid: bool,
}

/// What the fsw made of one target observation (fsw → ground, on each tick that took
/// one; `[fsw.camera_nav] enabled`): the fix-bias filter's update (docs/camera.md).
///
/// The filter estimates the horizontal bias b of the navigation fix (fix = truth + b), so
/// that the position relative to the target is the navigation estimate less b. Each
/// detection of a landmark is one update of b through the camera projection; it is
/// rejected when its normalised innovation squared exceeds the gate.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct CameraNavTelemetry {
    /// Header (this tick).
    pub header: Header,
    /// Sequence number of the observation processed (its header's `seq`).
    pub observation_seq: u32,
    /// \[µs\] its capture time.
    pub capture_time_us: u64,
    /// Detections of this observation accepted by the gate.
    pub accepted: u8,
    /// Detections of this observation rejected (by the gate, or with no navigation state
    /// at the capture time).
    pub rejected: u8,
    /// \[px\] innovation (measured − predicted u, v) of the first detection; NaN when the
    /// observation had none or no prediction could be made.
    pub innovation_px: [f32; 2],
    /// Normalised innovation squared νᵀS⁻¹ν of the first detection (χ² with 2 degrees of
    /// freedom when the filter is consistent); NaN as above.
    pub nis: f32,
    /// \[m\] estimated fix bias, North, East, after this update.
    pub bias_ne_m: [f32; 2],
    /// \[m²\] its covariance: NN, NE, EE.
    pub bias_covariance_m2: [f32; 3],
    /// Detections accepted since start.
    pub updates_accepted: u32,
    /// Detections rejected since start.
    pub updates_rejected: u32,
    /// Times the filter re-opened its covariance after a run of rejections since start.
    pub reacquisitions: u32,
}
