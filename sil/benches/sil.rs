//! Benchmarks: plant derivative evaluations, plant steps, and SIL runs with and without
//! MCAP. `make bench` also times the full ballistic descent through `sil run`.

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use plant::model::{EvalInputs, Model};
use plant::{InitialState, Plant, PlantParams};
use sil::run::{run, RunOptions};
use sil::scenario;

fn mid_descent_plant() -> Plant {
    let mut plant = Plant::new(&PlantParams::default(), &InitialState::default(), 0, 0.01).unwrap();
    for _ in 0..50_000 {
        plant.step().unwrap();
    }
    plant
}

fn plant_benches(c: &mut Criterion) {
    let plant = mid_descent_plant();
    let model = Model::new(&PlantParams::default());
    let state = *plant.state();
    let inputs = EvalInputs::default();
    let mut g = c.benchmark_group("plant");
    g.throughput(Throughput::Elements(1));
    g.bench_function("derivative_evaluation", |b| {
        b.iter(|| model.derivatives(black_box(&state), black_box(&inputs)).unwrap())
    });
    g.bench_function("rk4_step", |b| {
        let mut p = plant.clone();
        b.iter(|| p.step().unwrap());
    });
    g.finish();
}

fn sil_benches(c: &mut Criterion) {
    let mut sc = scenario::load("ballistic").unwrap();
    sc.scenario.stop.max_time_s = 600.0;
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bench.mcap");
    let mut g = c.benchmark_group("sil_600s_ballistic");
    g.sample_size(10).measurement_time(Duration::from_secs(10));
    g.bench_function("no_log", |b| {
        b.iter(|| {
            run(
                &sc,
                &RunOptions {
                    seed: 0,
                    out: None,
                    ..RunOptions::default()
                },
            )
            .unwrap()
        })
    });
    g.bench_function("mcap", |b| {
        b.iter(|| {
            run(
                &sc,
                &RunOptions {
                    seed: 0,
                    out: Some(path.clone()),
                    ..RunOptions::default()
                },
            )
            .unwrap()
        })
    });
    g.finish();
}

/// The fix-bias filter's work per target observation (issue 21, fsw::nav::camera): a payload
/// 2.5 km short of the target at 2 km height, the fix biased by (150, 660) m; one
/// detection while tracking (the bias known), and the confirmed pair that acquires it
/// (two iterated updates from the 300 m prior).
fn camera_nav_benches(c: &mut Criterion) {
    use fsw::nav::camera::{CameraModelParams, CameraNavParams, FixBiasFilter};
    use interfaces::{Header, LandmarkDetection, TargetObservation, MAX_LANDMARKS};
    let (d, h, w, fov) = (2500.0f64, 2000.0f64, 1024.0f64, 50.0f64);
    let dep = (h / d).atan().to_degrees();
    let (s, co) = dep.to_radians().sin_cos();
    let f = 0.5 * w / (0.5 * fov).to_radians().tan();
    let (x, y, z) = (0.0, -s * d + co * h, co * d + s * h);
    let px = [(0.5 * w + f * x / z) as f32, (0.5 * w + f * y / z) as f32];
    let nav = [(-d + 150.0) as f32, 660.0, -h as f32];
    let filter = FixBiasFilter::new(
        &CameraNavParams {
            enabled: true,
            camera: Some(CameraModelParams {
                depression_deg: dep as f32,
                image_width_px: w as u32,
                image_height_px: w as u32,
                horizontal_fov_deg: fov as f32,
                position_from_joint_m: [0.0; 3],
                landmarks_ne_m: [[0.0; 2]; MAX_LANDMARKS],
                landmark_count: 1,
            }),
            ..CameraNavParams::default()
        },
        [0.0, 0.0],
    )
    .unwrap();
    let obs = |k: u64| {
        let mut detections = [LandmarkDetection::default(); MAX_LANDMARKS];
        detections[0] = LandmarkDetection {
            landmark: 0,
            u_px: px[0],
            v_px: px[1],
            valid: true,
        };
        TargetObservation {
            header: Header {
                seq: k as u32,
                time_us: k * 10_000,
            },
            in_view: true,
            detections,
            detection_count: 1,
            quality: 1.0,
            pixel_sigma_px: 1.0,
            valid: true,
        }
    };
    let step = |f: &mut FixBiasFilter, k: u64| {
        f.record(k * 10_000, nav, Some([0.0; 3]));
        f.update(
            Header {
                seq: 0,
                time_us: k * 10_000,
            },
            &obs(k),
        )
    };
    let mut acquired = filter.clone();
    step(&mut acquired, 0);
    step(&mut acquired, 50);
    let mut g = c.benchmark_group("camera_nav");
    g.bench_function("tracking_update", |b| {
        b.iter_batched(
            || acquired.clone(),
            |mut f| step(&mut f, 100),
            criterion::BatchSize::SmallInput,
        )
    });
    g.bench_function("acquiring_pair", |b| {
        b.iter_batched(
            || {
                let mut f = filter.clone();
                step(&mut f, 0);
                f
            },
            |mut f| step(&mut f, 50),
            criterion::BatchSize::SmallInput,
        )
    });
    g.finish();
}

criterion_group!(benches, plant_benches, sil_benches, camera_nav_benches);
criterion_main!(benches);
