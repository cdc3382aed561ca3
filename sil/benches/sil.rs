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

criterion_group!(benches, plant_benches, sil_benches);
criterion_main!(benches);
