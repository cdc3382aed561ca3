//! The fix-bias filter (fsw::nav::camera, docs/camera.md) on synthetic detections: a
//! pinhole camera written here independently (f64), a payload 2.5 km short of the target
//! at 2 km height looking at it, a fix biased by several hundred metres.
#![allow(clippy::unwrap_used)]

use fsw::nav::camera::{CameraModelParams, CameraNavParams, FixBiasFilter};
use interfaces::{Header, LandmarkDetection, TargetObservation, MAX_LANDMARKS};

const W: f64 = 1024.0;
const FOV_DEG: f64 = 50.0;

/// True camera position NED (the payload at C, camera at C) and its depression.
fn geometry(d_m: f64, h_m: f64) -> ([f64; 3], f64) {
    ([-d_m, 0.0, -h_m], (h_m / d_m).atan().to_degrees())
}

/// The pixel of ground point (0, 0, 0) from `pos` with the payload level, facing North
/// and the boresight `depression_deg` below its x axis: camera x = body y (u right),
/// camera y = body z turned by δ (v down), camera z = the boresight.
fn pixel(pos: [f64; 3], depression_deg: f64, target: [f64; 2]) -> [f32; 2] {
    let (s, c) = depression_deg.to_radians().sin_cos();
    let l = [target[0] - pos[0], target[1] - pos[1], -pos[2]];
    let (x, y, z) = (l[1], -s * l[0] + c * l[2], c * l[0] + s * l[2]);
    let f = 0.5 * W / (0.5 * FOV_DEG).to_radians().tan();
    [(0.5 * W + f * x / z) as f32, (0.5 * W + f * y / z) as f32]
}

fn filter(depression_deg: f64) -> FixBiasFilter {
    let mut landmarks = [[0.0f32; 2]; MAX_LANDMARKS];
    landmarks[0] = [0.0, 0.0];
    let params = CameraNavParams {
        enabled: true,
        camera: Some(CameraModelParams {
            depression_deg: depression_deg as f32,
            image_width_px: W as u32,
            image_height_px: W as u32,
            horizontal_fov_deg: FOV_DEG as f32,
            position_from_joint_m: [0.0; 3],
            landmarks_ne_m: landmarks,
            landmark_count: 1,
        }),
        ..CameraNavParams::default()
    };
    FixBiasFilter::new(&params, [0.0, 0.0]).unwrap()
}

fn observation(seq: u32, time_us: u64, px: [f32; 2]) -> TargetObservation {
    let mut detections = [LandmarkDetection::default(); MAX_LANDMARKS];
    detections[0] = LandmarkDetection {
        landmark: 0,
        u_px: px[0],
        v_px: px[1],
        valid: true,
    };
    TargetObservation {
        header: Header { seq, time_us },
        in_view: true,
        detections,
        detection_count: 1,
        quality: 1.0,
        pixel_sigma_px: 1.0,
        valid: true,
    }
}

/// Feed the detection of the target seen from the truth, with the navigation state the
/// biased fix gives, at tick `k` (10 ms).
fn feed(f: &mut FixBiasFilter, k: u64, truth: [f64; 3], bias: [f64; 2], px: [f32; 2]) -> (u8, u8, f32) {
    let t = k * 10_000;
    let nav = [
        (truth[0] + bias[0]) as f32,
        (truth[1] + bias[1]) as f32,
        truth[2] as f32,
    ];
    f.record(t, nav, Some([0.0; 3]));
    let out = f
        .update(
            Header {
                seq: k as u32,
                time_us: t,
            },
            &observation(k as u32, t, px),
        )
        .unwrap();
    (out.accepted, out.rejected, out.nis)
}

#[test]
fn one_confirmed_pair_acquires_a_bias_of_hundreds_of_metres() {
    let (truth, dep) = geometry(2500.0, 2000.0);
    let bias = [150.0, 660.0];
    let px = pixel(truth, dep, [0.0, 0.0]);
    let mut f = filter(dep);
    assert!(f.acquiring());
    // The first detection is held, the second (0.5 s later) confirms it: both fused.
    let (a, r, _) = feed(&mut f, 0, truth, bias, px);
    assert_eq!((a, r), (0, 0));
    let (a, r, nis) = feed(&mut f, 50, truth, bias, px);
    assert_eq!((a, r), (2, 0), "NIS {nis}");
    let b = f.bias_ne_m();
    let err = (f64::from(b[0]) - bias[0]).hypot(f64::from(b[1]) - bias[1]);
    // The iterated update lands on the bias to within a metre; one linearisation at b̂ = 0
    // (IEKF_ITERATIONS = 1) leaves 13 m (the 680 m subtend 15° at this range), which the
    // tightened gate then holds against every later detection.
    assert!(err < 1.0, "b̂ = {b:?}, error {err} m");
    assert!(!f.acquiring());
    // Tracking: the next true detection passes the tightened gate.
    let (a, r, nis) = feed(&mut f, 100, truth, bias, px);
    assert_eq!((a, r), (1, 0), "NIS {nis}");
}

#[test]
fn a_false_detection_is_rejected_once_the_bias_is_known() {
    let (truth, dep) = geometry(2500.0, 2000.0);
    let bias = [-400.0, 250.0];
    let px = pixel(truth, dep, [0.0, 0.0]);
    let mut f = filter(dep);
    for k in [0, 50, 100, 150] {
        feed(&mut f, k, truth, bias, px);
    }
    let before = f.bias_ne_m();
    // 60 px off: about 150 m on the ground at this range.
    let (a, r, nis) = feed(&mut f, 200, truth, bias, [px[0] + 60.0, px[1]]);
    assert_eq!((a, r), (0, 1));
    assert!(nis > 13.8, "{nis}");
    assert_eq!(f.bias_ne_m(), before);
    // A landmark predicted far outside the image (here: behind the payload's nadir) gives
    // no prediction and no update.
    let (a, r, _) = feed(&mut f, 250, [-100.0, 0.0, -50.0], bias, [10.0, 10.0]);
    assert_eq!((a, r), (0, 1));
}
