//! The payload camera as a sensor of the landing target (`[plant.target_camera]`, issue 21;
//! model and equations in docs/camera.md and `crate::target_camera`).

use serde::{Deserialize, Serialize};

/// Payload camera looking for the landing target. Off by default: a scenario without this
/// table flies exactly as before (the camera draws on its own random stream).
///
/// The target itself is the fsw's (`[fsw.guidance.landing] target_north_m` /
/// `target_east_m`, or its latitude/longitude resolved by the loader): the SIL hands it to
/// the camera, so that one key places it. The camera's position on the payload is
/// `[plant.camera] position_from_joint_m`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TargetCameraParams {
    /// Fly the camera (emit `TargetObservation`s at `TARGET_CAMERA_RATE_HZ`). Default false.
    pub enabled: bool,
    /// \[deg\] depression δ of the boresight below the payload's forward x axis, in the
    /// payload's x–z plane (positive looking down). Default 30 (on a straight glide of
    /// ratio ≈ 1.7 towards the target, the target is ≈ 30° below the horizon), range [−90, 90].
    pub depression_deg: f64,
    /// \[px\] image width W. Default 1024, range [2, 65536].
    pub image_width_px: u32,
    /// \[px\] image height H. Default 1024, range [2, 65536].
    pub image_height_px: u32,
    /// \[deg\] horizontal field of view across the image width; pixels are square, so the
    /// vertical one is 2·atan(H/W·tan(FOV/2)). Default 40 (40° square at 1024 × 1024),
    /// range (0, 170].
    pub horizontal_fov_deg: f64,
    /// \[s\] delay from capture to delivery: a frame captured at t arrives at the first
    /// tick at or after t + latency (rounded to the 10 ms fsw tick), stamped t. Default 0.2,
    /// range [0, 10].
    pub latency_s: f64,
    /// \[px\] 1-σ white noise on u and v of a true detection. Default 1, range [0, 100].
    pub pixel_sigma_px: f64,
    /// \[m\] haze: nothing is detectable with the camera above this altitude. Default 5000,
    /// range (0, 1e6].
    pub haze_altitude_m: f64,
    /// \[m\] visibility: a landmark farther than this slant range from the camera is not
    /// detectable. Default 8000, range (0, 1e7].
    pub max_range_m: f64,
    /// Probability per frame that a target in view is not detected. Default 0.05, range [0, 1].
    pub missed_detection_probability: f64,
    /// Probability per frame of a false detection: one landmark reported at a uniformly
    /// random pixel (instead of whatever the frame holds) with a quality uniform in
    /// [0.25, 0.75). Default 0.01, range [0, 1].
    pub false_detection_probability: f64,
    /// \[m\] the landmarks, as [North, East] offsets from the target on the ground (altitude
    /// 0); their indices are the `landmark` of the detections. Default one landmark at
    /// [0, 0] (the target itself); 1 to `MAX_LANDMARKS` (4) entries, each |offset| ≤ 1e4.
    pub landmarks_ne_m: Vec<[f64; 2]>,
}

impl Default for TargetCameraParams {
    fn default() -> Self {
        Self {
            enabled: false,
            depression_deg: 30.0,
            image_width_px: 1024,
            image_height_px: 1024,
            horizontal_fov_deg: 40.0,
            latency_s: 0.2,
            pixel_sigma_px: 1.0,
            haze_altitude_m: 5000.0,
            max_range_m: 8000.0,
            missed_detection_probability: 0.05,
            false_detection_probability: 0.01,
            landmarks_ne_m: vec![[0.0, 0.0]],
        }
    }
}
