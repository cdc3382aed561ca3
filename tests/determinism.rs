//! Same scenario and seed → byte-identical MCAP; another seed → another gust realisation.

use std::collections::BTreeMap;

use sil::log::read_log;
use system_tests::{builtin, fly};

fn short_gust_scenario() -> sil::scenario::LoadedScenario {
    let mut sc = builtin("ballistic_gust");
    sc.scenario.stop.max_time_s = 120.0;
    sc
}

fn truth_winds(path: &std::path::Path) -> BTreeMap<u64, [f64; 3]> {
    let log = read_log(path).unwrap();
    assert!(!log.truncated);
    log.messages
        .iter()
        .filter(|m| m.topic == "/plant/truth")
        .map(|m| {
            let v: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
            let w = &v["wind_ned_mps"];
            (
                m.log_time_ns,
                [w[0].as_f64().unwrap(), w[1].as_f64().unwrap(), w[2].as_f64().unwrap()],
            )
        })
        .collect()
}

#[test]
fn same_scenario_and_seed_give_a_byte_identical_log() {
    let dir = tempfile::tempdir().unwrap();
    let sc = short_gust_scenario();
    let a = dir.path().join("a.mcap");
    let b = dir.path().join("b.mcap");
    let out_a = fly(&sc, 42, Some(&a));
    let out_b = fly(&sc, 42, Some(&b));
    let bytes_a = std::fs::read(&a).unwrap();
    let bytes_b = std::fs::read(&b).unwrap();
    assert!(
        bytes_a.len() > 100_000,
        "log unexpectedly small: {} bytes",
        bytes_a.len()
    );
    assert!(bytes_a == bytes_b, "logs of the same scenario and seed differ");
    assert_eq!(out_a.final_truth, out_b.final_truth);
    // Recording does not change the flight.
    let out_c = fly(&sc, 42, None);
    assert_eq!(out_a.final_truth, out_c.final_truth);
}

#[test]
fn another_seed_gives_another_gust_realisation() {
    let dir = tempfile::tempdir().unwrap();
    let sc = short_gust_scenario();
    let a = dir.path().join("s1.mcap");
    let b = dir.path().join("s2.mcap");
    let _ = fly(&sc, 1, Some(&a));
    let _ = fly(&sc, 2, Some(&b));
    let wa = truth_winds(&a);
    let wb = truth_winds(&b);
    assert_eq!(wa.len(), wb.len());
    assert!(wa.len() >= 1200, "{} truth samples", wa.len());
    let mut differ = 0;
    let mut rms_a = 0.0;
    for (t, va) in &wa {
        let vb = wb[t];
        if (0..3).any(|i| (va[i] - vb[i]).abs() > 1e-3) {
            differ += 1;
        }
        rms_a += va.iter().map(|x| x * x).sum::<f64>();
    }
    assert!(
        differ as f64 > 0.99 * wa.len() as f64,
        "only {differ} of {} samples differ",
        wa.len()
    );
    // The gusts are really there: ~σ = 0.63 m/s per axis at 40 km (Table 12.1).
    let rms = (rms_a / (3.0 * wa.len() as f64)).sqrt();
    assert!(rms > 0.2 && rms < 1.5, "gust rms {rms} m/s");
}

#[test]
fn closed_loop_run_with_motors_and_wind_is_byte_identical() {
    // blast_of_wind for its first 400 s: the wind switches on at 200 s, the PD law and
    // the motor loops act; two runs with the same seed give the same bytes.
    let dir = tempfile::tempdir().unwrap();
    let mut sc = builtin("blast_of_wind");
    sc.scenario.stop.max_time_s = 400.0;
    let a = dir.path().join("a.mcap");
    let b = dir.path().join("b.mcap");
    let out = fly(&sc, 7, Some(&a));
    let _ = fly(&sc, 7, Some(&b));
    assert!(
        out.summary.max_abs_delta_a_m > 0.05,
        "the law must act: {}",
        out.summary.max_abs_delta_a_m
    );
    assert!(std::fs::read(&a).unwrap() == std::fs::read(&b).unwrap());
}

#[test]
fn one_thread_and_two_threads_give_the_same_log_and_summary() {
    // Threads exchange frames; one thread hands the fsw the messages themselves. Both must
    // fly the same bits: the motors and the wind blast, the fast attitude loop (sub-ticks
    // with torque replies), and the navigation filter with the estimators on noisy sensors.
    for (name, max_time_s, acted) in [
        ("blast_of_wind", 260.0, "max_abs_delta_a_m"),
        ("gust_attitude", 40.0, "control_torque_max_nm"),
        ("wind_estimation_gust", 150.0, "wind_error_max_mps"),
    ] {
        let dir = tempfile::tempdir().unwrap();
        let mut sc = builtin(name);
        sc.scenario.stop.max_time_s = max_time_s;
        let threaded = dir.path().join("threaded.mcap");
        let inline_log = dir.path().join("inline.mcap");
        let a = fly(&sc, 7, Some(&threaded));
        let b = sil::run::run(
            &sc,
            &sil::run::RunOptions {
                seed: 7,
                out: Some(inline_log.clone()),
                single_thread: true,
                ..sil::run::RunOptions::default()
            },
        )
        .unwrap();
        assert!(
            std::fs::read(&threaded).unwrap() == std::fs::read(&inline_log).unwrap(),
            "{name}: the logs differ"
        );
        let strip = |s: &sil::summary::Summary| sil::summary::Summary {
            wall_time_s: 0.0,
            ..s.clone()
        };
        assert_eq!(strip(&a.summary), strip(&b.summary), "{name}");
        let bits = |s: &sil::series::Series| -> Vec<u64> {
            s.rows
                .iter()
                .flat_map(|r| std::iter::once(r.time_s).chain(r.values))
                .map(f64::to_bits)
                .collect()
        };
        assert!(!a.series.rows.is_empty());
        assert_eq!(bits(&a.series), bits(&b.series), "{name}");
        // The run exercised what it is here for.
        let value = serde_json::to_value(&a.summary).unwrap()[acted].as_f64();
        assert!(value.is_some_and(|v| v > 0.01), "{name}: {acted} = {value:?}");
    }
}
