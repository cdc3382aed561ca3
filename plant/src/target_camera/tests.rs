use super::*;
use crate::params::{InitialState, PlantParams};
use crate::plant::{rng_for, RngStream};

const W: f64 = 1024.0;

fn params() -> TargetCameraParams {
    TargetCameraParams {
        enabled: true,
        ..TargetCameraParams::default()
    }
}

/// A camera at joint C itself (P_cam = 0), so that the geometry below is exact.
fn camera(p: &TargetCameraParams, target_ne_m: [f64; 2], seed: u64) -> TargetCamera {
    TargetCamera::new(p, [0.0; 3], target_ne_m, false, rng_for(seed, RngStream::TargetCamera))
}

fn focal() -> f64 {
    0.5 * W / 20f64.to_radians().tan()
}

/// A landmark on the boresight ray projects to the image centre, whatever the attitude,
/// the mounting and the depression; and every pixel's ray projects back to that pixel.
#[test]
fn boresight_ray_projects_to_the_image_centre() {
    for (depression_deg, euler, p_cam) in [
        (30.0, [0.0, 0.0, 0.0], [0.125, 0.125, 0.75]),
        (30.0, [0.1, -0.2, 1.0], [0.125, 0.125, 0.75]),
        (-10.0, [-0.3, 0.4, -2.5], [0.5, -0.2, 1.0]),
        (90.0, [0.05, -0.0366, 3.0], [0.0, 0.0, 0.75]),
    ] {
        let p = TargetCameraParams {
            depression_deg,
            ..params()
        };
        let g = CameraGeometry::new(&p, p_cam);
        let euler = Vector3::from(euler);
        let joint = Vector3::new(100.0, -50.0, -1500.0);
        let cam = g.camera_position_ned_m(&joint, &euler);
        assert!((cam - joint - rotation_g_to_body(&euler).transpose() * Vector3::from(p_cam)).norm() < 1e-12);
        // The boresight in NED: T_Bᵀ·R_BCᵀ·(0, 0, 1).
        let dir = rotation_g_to_body(&euler).transpose() * g.rotation_body_to_camera().transpose() * Vector3::z();
        let point = cam + 700.0 * dir;
        let [u, v] = g.project(&g.camera_axes_m(&point, &cam, &euler)).unwrap();
        assert!(
            (u - 512.0).abs() < 1e-6 && (v - 512.0).abs() < 1e-6,
            "δ {depression_deg}: ({u}, {v})"
        );
        for pixel in [[0.0, 0.0], [1023.5, 17.25], [300.0, 900.0]] {
            let ray = g.ray_camera_axes(pixel);
            let back = g.project(&(3.7 * ray)).unwrap();
            assert!((back[0] - pixel[0]).abs() < 1e-9 && (back[1] - pixel[1]).abs() < 1e-9);
        }
    }
}

/// Level payload heading North, δ = 30°, camera 1000 m up: a ground point straight ahead
/// at depression ε is at v = H/2 + f·tan(ε − δ); one East of the boresight's ground point
/// at u = W/2 + f·Δe/slant; pitching the payload up by θ moves the image down by θ; a
/// yaw of 90° looks East.
#[test]
fn off_axis_points_project_to_the_analytic_pixels() {
    let p = params();
    let g = CameraGeometry::new(&p, [0.0; 3]);
    let f = focal();
    assert!((g.focal_px - 1406.7084).abs() < 1e-3, "f {}", g.focal_px);
    let h = 1000.0;
    let cam = Vector3::new(0.0, 0.0, -h);
    let level = Vector3::zeros();
    let ahead = |eps_deg: f64| Vector3::new(h / eps_deg.to_radians().tan(), 0.0, 0.0);
    for eps in [20.0, 30.0, 35.0, 45.0] {
        let [u, v] = g.project(&g.camera_axes_m(&ahead(eps), &cam, &level)).unwrap();
        let expected = 512.0 + f * (eps - 30.0f64).to_radians().tan();
        assert!(
            (u - 512.0).abs() < 1e-9 && (v - expected).abs() < 1e-9,
            "ε {eps}: v {v} vs {expected}"
        );
    }
    // 100 m East of the boresight's ground point (slant range h / sin δ = 2000 m).
    let n = h / 30f64.to_radians().tan();
    let [u, v] = g
        .project(&g.camera_axes_m(&Vector3::new(n, 100.0, 0.0), &cam, &level))
        .unwrap();
    assert!(
        (u - (512.0 + f * 100.0 / 2000.0)).abs() < 1e-9 && (v - 512.0).abs() < 1e-9,
        "({u}, {v})"
    );
    // Pitch up 0.05 rad: the boresight rises, the point at ε = 30° falls in the image.
    let pitched = Vector3::new(0.0, 0.05, 0.0);
    let [_, v] = g.project(&g.camera_axes_m(&ahead(30.0), &cam, &pitched)).unwrap();
    assert!((v - (512.0 + f * 0.05f64.tan())).abs() < 1e-9, "v {v}");
    // Heading East: the point ahead is East.
    let east = Vector3::new(0.0, 0.0, core::f64::consts::FRAC_PI_2);
    let point = Vector3::new(0.0, h / 35f64.to_radians().tan(), 0.0);
    let [u, v] = g.project(&g.camera_axes_m(&point, &cam, &east)).unwrap();
    assert!((u - 512.0).abs() < 1e-9 && (v - (512.0 + f * 5f64.to_radians().tan())).abs() < 1e-9);
    // Rolled right by φ = 0.1 rad: the ground ahead is now partly below the payload's right
    // side, so it moves right in the image: body (n, h·sin φ, h·cos φ), u = W/2 + f·y/z.
    let phi = 0.1f64;
    let rolled = Vector3::new(phi, 0.0, 0.0);
    let (x_b, y_b, z_b) = (n, h * phi.sin(), h * phi.cos());
    let (s, c) = 30f64.to_radians().sin_cos();
    let [u, _] = g.project(&g.camera_axes_m(&ahead(30.0), &cam, &rolled)).unwrap();
    assert!(
        (u - (512.0 + f * y_b / (c * x_b + s * z_b))).abs() < 1e-9 && u > 580.0,
        "u {u}"
    );
}

#[test]
fn points_out_of_view_are_not_seen() {
    let g = CameraGeometry::new(&params(), [0.0; 3]);
    let level = Vector3::zeros();
    let cam = Vector3::new(0.0, 0.0, -1000.0);
    // Behind: 1 km South (z = −cos δ·1000 + sin δ·1000 < 0).
    assert_eq!(g.sight(&Vector3::new(-1000.0, 0.0, 0.0), &cam, &level), Sight::Behind);
    // In front but 36° off to the East (the half field is 20°).
    assert_eq!(
        g.sight(&Vector3::new(1732.0, 1453.0, 0.0), &cam, &level),
        Sight::OutsideImage
    );
    // Straight below: 60° below the boresight, past the image's bottom edge.
    assert_eq!(g.sight(&Vector3::new(0.0, 0.0, 0.0), &cam, &level), Sight::OutsideImage);
    let on_axis = Vector3::new(1732.05, 0.0, 0.0);
    assert!(matches!(g.sight(&on_axis, &cam, &level), Sight::Visible(_)));
    // Above the haze (5000 m), with the point on the boresight and within range.
    let high = Vector3::new(0.0, 0.0, -5001.0);
    let point = Vector3::new(5001.0 / 30f64.to_radians().tan(), 0.0, 0.0);
    assert_eq!(g.sight(&point, &high, &level), Sight::AboveHaze);
    // Below the haze, on the boresight, but 9 km away (range 8 km).
    let cam = Vector3::new(0.0, 0.0, -4500.0);
    let point = Vector3::new(4500.0 / 30f64.to_radians().tan(), 0.0, 0.0);
    assert!((point - cam).norm() > 8000.0);
    assert_eq!(g.sight(&point, &cam, &level), Sight::BeyondRange);
    // The frames say so: nothing in view, without misses or false detections.
    let p = TargetCameraParams {
        missed_detection_probability: 0.0,
        false_detection_probability: 0.0,
        ..params()
    };
    for (target, joint) in [
        ([-1000.0, 0.0], Vector3::new(0.0, 0.0, -1000.0)),
        ([1732.0, 1453.0], Vector3::new(0.0, 0.0, -1000.0)),
        ([8661.0, 0.0], Vector3::new(0.0, 0.0, -5001.0)),
        ([7794.0, 0.0], Vector3::new(0.0, 0.0, -4500.0)),
    ] {
        let (obs, false_detection) = camera(&p, target, 1).capture(0, &joint, &level);
        assert!(!obs.in_view && obs.detection_count == 0 && obs.quality == 0.0 && obs.valid && !false_detection);
        assert!(obs.detections.iter().all(|d| !d.valid));
    }
    let (obs, _) = camera(&p, [1732.05, 0.0], 1).capture(0, &Vector3::new(0.0, 0.0, -1000.0), &level);
    assert!(obs.in_view && obs.detection_count == 1 && obs.detections[0].valid);
    // Quality of a true detection: 1 − ½·2000/8000.
    assert!((obs.quality - 0.875).abs() < 1e-4, "quality {}", obs.quality);
}

/// 20 000 frames of a landmark in view: u and v scatter about the noiseless pixel with the
/// configured σ (within 5 %; the standard error of σ is 0.5 %) and no mean (3 σ/√n).
#[test]
fn pixel_noise_has_its_sigma() {
    for sigma in [1.0, 3.0] {
        let p = TargetCameraParams {
            pixel_sigma_px: sigma,
            missed_detection_probability: 0.0,
            false_detection_probability: 0.0,
            landmarks_ne_m: vec![[0.0, 0.0], [150.0, -80.0]],
            ..params()
        };
        let joint = Vector3::new(0.0, 0.0, -1000.0);
        let euler = Vector3::new(0.02, -0.0366, 0.01);
        let target = [1600.0, 30.0];
        let mut cam = camera(&p, target, 7);
        let g = *cam.geometry();
        let truth: Vec<[f64; 2]> = cam
            .landmarks_ned_m
            .clone()
            .iter()
            .map(|l| match g.sight(l, &joint, &euler) {
                Sight::Visible(px) => px,
                other => panic!("{other:?}"),
            })
            .collect();
        let n = 20_000;
        let mut sum = [0.0f64; 4];
        let mut sum2 = [0.0f64; 4];
        for k in 0..n {
            let (obs, _) = cam.capture(k, &joint, &euler);
            assert_eq!(obs.detection_count, 2);
            for (i, d) in obs.detections.iter().take(2).enumerate() {
                assert_eq!(usize::from(d.landmark), i);
                let e = [f64::from(d.u_px) - truth[i][0], f64::from(d.v_px) - truth[i][1]];
                for j in 0..2 {
                    sum[2 * i + j] += e[j];
                    sum2[2 * i + j] += e[j] * e[j];
                }
            }
            assert_eq!(obs.pixel_sigma_px, sigma as f32);
        }
        for j in 0..4 {
            let mean = sum[j] / n as f64;
            let sd = (sum2[j] / n as f64 - mean * mean).sqrt();
            assert!(
                mean.abs() < 3.0 * sigma / (n as f64).sqrt(),
                "σ {sigma} axis {j}: mean {mean}"
            );
            assert!((sd / sigma - 1.0).abs() < 0.05, "σ {sigma} axis {j}: sd {sd}");
        }
    }
}

/// Misses and false detections happen at their rates per frame (binomial, 3 σ), a false
/// detection is a random pixel of the image with a quality in [0.25, 0.75), and perfect
/// sensors have neither.
#[test]
fn missed_and_false_detections_happen_at_their_rates() {
    let n = 20_000u64;
    let joint = Vector3::new(0.0, 0.0, -1000.0);
    let level = Vector3::zeros();
    let within_3_sigma = |k: u64, p: f64| {
        let mean = n as f64 * p;
        let sd = (n as f64 * p * (1.0 - p)).sqrt();
        (k as f64 - mean).abs() <= 3.0 * sd
    };
    // In view, misses only.
    let p = TargetCameraParams {
        false_detection_probability: 0.0,
        ..params()
    };
    let mut cam = camera(&p, [1732.05, 0.0], 3);
    let missed = (0..n).filter(|k| !cam.capture(*k, &joint, &level).0.in_view).count() as u64;
    assert!(within_3_sigma(missed, 0.05), "missed {missed} of {n}");
    // Out of view (behind), false detections only.
    let p = TargetCameraParams {
        missed_detection_probability: 0.0,
        false_detection_probability: 0.01,
        landmarks_ne_m: vec![[0.0, 0.0], [10.0, 0.0], [0.0, 10.0]],
        ..params()
    };
    let mut cam = camera(&p, [-1000.0, 0.0], 4);
    let (mut false_count, mut u_sum, mut landmarks) = (0u64, 0.0, [0u32; 3]);
    for k in 0..n {
        let (obs, flagged) = cam.capture(k, &joint, &level);
        assert_eq!(obs.in_view, flagged);
        if flagged {
            false_count += 1;
            let d = obs.detections[0];
            assert!(obs.detection_count == 1 && d.valid && (0.25..0.75).contains(&obs.quality));
            assert!((0.0..1024.0).contains(&d.u_px) && (0.0..1024.0).contains(&d.v_px));
            u_sum += f64::from(d.u_px);
            landmarks[usize::from(d.landmark)] += 1;
        }
    }
    assert!(within_3_sigma(false_count, 0.01), "false {false_count} of {n}");
    let u_mean = u_sum / false_count as f64;
    assert!(
        (u_mean - 512.0).abs() < 3.0 * W / 12f64.sqrt() / (false_count as f64).sqrt(),
        "u mean {u_mean}"
    );
    assert!(landmarks.iter().all(|&c| c > 30), "landmarks {landmarks:?}");
    // Both, target in view: in view unless missed and not falsely detected.
    let mut cam = camera(&params(), [1732.05, 0.0], 5);
    let out = (0..n).filter(|k| !cam.capture(*k, &joint, &level).0.in_view).count() as u64;
    assert!(within_3_sigma(out, 0.05 * 0.99), "not in view {out} of {n}");
    // Perfect sensors: every frame in view at the noiseless pixel.
    let mut cam = TargetCamera::new(
        &params(),
        [0.0; 3],
        [1732.05, 0.0],
        true,
        rng_for(5, RngStream::TargetCamera),
    );
    for k in 0..2000 {
        let (obs, flagged) = cam.capture(k, &joint, &level);
        assert!(obs.in_view && !flagged && obs.pixel_sigma_px == 0.0);
        assert!((f64::from(obs.detections[0].u_px) - 512.0).abs() < 1e-3);
    }
}

#[test]
fn the_same_seed_gives_the_same_frames() {
    let joint = Vector3::new(0.0, 0.0, -1000.0);
    let euler = Vector3::new(0.01, -0.03, 0.02);
    let frames = |seed: u64| {
        let mut cam = camera(&params(), [1700.0, 20.0], seed);
        (0..2000)
            .map(|k| cam.capture(k * 500_000, &joint, &euler))
            .collect::<Vec<_>>()
    };
    let a = frames(11);
    assert_eq!(a, frames(11));
    assert_ne!(a, frames(12));
    assert!(a.iter().enumerate().all(|(k, (o, _))| o.header.seq == k as u32));
}

/// Captures on the 2 Hz ticks from the state of the tick, delivered `latency_s` later
/// (rounded to the tick), stamped with the capture time, in order.
#[test]
fn frames_arrive_a_latency_after_capture() {
    let plant = crate::Plant::new(&PlantParams::default(), &InitialState::default(), 0, 0.01).unwrap();
    for (latency_s, delay_ticks) in [(0.2, 20u64), (0.0, 0), (0.004, 0), (0.006, 1), (1.27, 127)] {
        let p = TargetCameraParams { latency_s, ..params() };
        let mut cam = camera(&p, [0.0, 0.0], 1);
        let mut arrivals = Vec::new();
        let mut out = Vec::new();
        for tick in 0..400u64 {
            out.clear();
            cam.sample(tick, tick * 10_000, &plant, &mut out);
            for m in &out {
                let BusMessage::TargetObservation(o) = m else {
                    panic!("{m:?}")
                };
                arrivals.push((tick, o.header.time_us, o.header.seq));
            }
        }
        let expected: Vec<(u64, u64, u32)> = (0..8u64)
            .map(|k| (50 * k + delay_ticks, 500_000 * k, k as u32))
            .filter(|(t, _, _)| *t < 400)
            .collect();
        assert_eq!(arrivals, expected, "latency {latency_s}");
        assert_eq!(cam.frames(), expected.len() as u64);
    }
}

#[test]
fn bad_parameters_name_their_key() {
    let key = |p: TargetCameraParams| {
        PlantParams {
            target_camera: p,
            ..PlantParams::default()
        }
        .validate()
        .unwrap_err()
        .key
    };
    let d = TargetCameraParams::default;
    assert_eq!(
        key(TargetCameraParams {
            horizontal_fov_deg: 0.0,
            ..d()
        }),
        "plant.target_camera.horizontal_fov_deg"
    );
    assert_eq!(
        key(TargetCameraParams {
            landmarks_ne_m: vec![[0.0; 2]; 5],
            ..d()
        }),
        "plant.target_camera.landmarks_ne_m"
    );
    assert_eq!(
        key(TargetCameraParams {
            landmarks_ne_m: vec![],
            ..d()
        }),
        "plant.target_camera.landmarks_ne_m"
    );
    assert_eq!(
        key(TargetCameraParams {
            missed_detection_probability: 1.5,
            ..d()
        }),
        "plant.target_camera.missed_detection_probability"
    );
    assert_eq!(
        key(TargetCameraParams {
            latency_s: f64::NAN,
            ..d()
        }),
        "plant.target_camera.latency_s"
    );
    assert_eq!(
        key(TargetCameraParams {
            image_width_px: 1,
            ..d()
        }),
        "plant.target_camera.image_width_px"
    );
    let e = PlantParams {
        target_camera: TargetCameraParams {
            depression_deg: 95.0,
            ..d()
        },
        ..PlantParams::default()
    }
    .validate()
    .unwrap_err();
    assert_eq!(
        e.to_string(),
        "plant.target_camera.depression_deg = 95 is out of range: expected [-90, 90]"
    );
    assert_eq!(PlantParams::default().validate(), Ok(()));
}
