use std::collections::VecDeque;

use super::accumulator::window_count;
use super::*;

#[test]
fn the_chatter_window_counts_the_events_of_the_last_100_s() {
    let mut w = VecDeque::new();
    let counts: Vec<u64> = [0.0, 10.0, 50.0, 99.9, 100.0, 150.5, 260.0]
        .iter()
        .map(|&t| window_count(&mut w, t))
        .collect();
    // At 100 s the event at 0 s has left the window (it covers (t − 100, t]).
    assert_eq!(counts, [1, 2, 3, 4, 4, 3, 1]);
}

/// Settled seconds and settled voltage sign changes of 1000 s of ticks at 10 Hz with
/// the heading command `cmd_deg(t)` and a supply voltage that reverses every second.
fn settled_under(cmd_deg: impl Fn(f64) -> f64) -> (f64, u64) {
    let mut acc = Accumulator::default();
    for k in 0..10_000u64 {
        let t = k as f64 * 0.1;
        let telemetry = interfaces::FswTelemetry {
            header: interfaces::Header {
                seq: k as u32,
                time_us: k * 100_000,
            },
            heading_cmd_rad: cmd_deg(t).to_radians() as f32,
            ..Default::default()
        };
        let v = if k % 20 < 10 { 0.05 } else { -0.05 };
        acc.add_tick(&telemetry, [v, v], 0.1, true);
    }
    let (changes, _, settled) = acc.voltage_activity(0.1);
    (settled, changes)
}

#[test]
fn a_heading_command_settles_200_s_after_it_last_left_its_band() {
    // A step at 300 s: settled from 200 to 300 s and from 500 s on.
    let (settled, changes) = settled_under(|t| if t < 300.0 { 0.0 } else { 180.0 });
    assert!((settled - 600.0).abs() < 0.2, "{settled}");
    // Two motors, one reversal a second each, over the settled time.
    assert!(changes.abs_diff(1200) <= 4, "{changes}");
    // A command drifting by 0.002 °/s (the crab law following a slowly varying wind)
    // stays in its ±1° band for 500 s at a time: settled 300 s of every 500 s.
    let (settled, _) = settled_under(|t| 0.002 * t);
    assert!((settled - 600.0).abs() < 0.2, "{settled}");
    // A command that keeps turning (1 °/s) never settles.
    assert_eq!(settled_under(|t| t).0, 0.0);
    // No heading command (NaN): every tick counts as settled.
    assert!((settled_under(|_| f64::NAN).0 - 1000.0).abs() < 0.2);
}

#[test]
#[allow(clippy::needless_range_loop)] // the index form mirrors the matrix algebra
fn nees_of_a_diagonal_covariance_is_the_sum_of_squared_normalised_errors() {
    // P = diag(4, 4, 9, 0.01, 0.01, 0.04) as an upper triangle.
    let mut upper = [0.0f32; 21];
    let diag = [4.0, 4.0, 9.0, 0.01, 0.01, 0.04];
    let mut k = 0;
    for i in 0..6 {
        for j in i..6 {
            if i == j {
                upper[k] = diag[i];
            }
            k += 1;
        }
    }
    let e = [2.0, -2.0, 3.0, 0.1, 0.0, -0.2];
    let v = nees6(&e, &upper).unwrap();
    assert!((v - 5.0).abs() < 1e-5, "{v}");
    // Not positive definite → no value.
    upper[0] = -1.0;
    assert!(nees6(&e, &upper).is_none());
}

#[test]
#[allow(clippy::needless_range_loop)] // the index form mirrors the matrix algebra
fn nees_with_correlation_matches_the_inverse() {
    // 2×2 block [[1, 0.5], [0.5, 1]] on (x, vx), identity elsewhere.
    let mut p = [[0.0f64; 6]; 6];
    for (i, row) in p.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    p[0][3] = 0.5;
    p[3][0] = 0.5;
    let mut upper = [0.0f32; 21];
    let mut k = 0;
    for i in 0..6 {
        for j in i..6 {
            upper[k] = p[i][j] as f32;
            k += 1;
        }
    }
    let e = [1.0, 0.0, 0.0, 1.0, 0.0, 0.0];
    // [1 1] · inv([[1, .5], [.5, 1]]) · [1 1]ᵀ = 2 / 1.5.
    assert!((nees6(&e, &upper).unwrap() - 2.0 / 1.5).abs() < 1e-9);
}

#[test]
fn logistic_profile_of_the_thesis() {
    // 13.29 at h = 38 km is half of a1.
    assert!((logistic_wind_mps(25.0, 38.0, 11.0, 38_000.0) - 12.5).abs() < 1e-12);
    assert!(logistic_wind_mps(25.0, 38.0, 11.0, 0.0) < 1.0);
    assert!((wrap_deg(190.0) + 170.0).abs() < 1e-12);
}
