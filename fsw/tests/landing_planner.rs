//! The landing planner's core (`fsw::guidance::landing`): glide scaling, touchdown
//! prediction, footprint, and the phase machine on a point-mass kinematic glider.

use fsw::guidance::landing::{
    predict_touchdown, Footprint, Glide, GlideInput, GlideParams, LandingParams, LandingPhase, LandingPlanner,
    PlannerInput, PlannerOutput, RetargetReason, WindBelow, WindBlend, WindBlendParams, WindInput, MAX_WORK_PER_TICK,
};
use fsw::math::wrap_pi;
use fsw::model::VehicleParams;

const NO_FIT: [f32; 4] = [f32::NAN; 4];

fn glide_params(decay_per_km: f32) -> GlideParams {
    GlideParams {
        turn_rate_ref_dps: 1.5,
        turn_rate_ref_altitude_m: 0.0,
        density_decay_per_km: decay_per_km,
    }
}

fn perf(decay_per_km: f32, h: f32, v_h: f32, v_z: f32) -> fsw::guidance::landing::GlidePerformance {
    Glide::new(&glide_params(decay_per_km)).unwrap().step(&GlideInput {
        altitude_m: h,
        airspeed_horizontal_mps: v_h,
        sink_rate_mps: v_z,
        density_scale: 1.0,
    })
}

fn constant_wind(w: [f32; 2]) -> WindBelow {
    WindBlend::new(&WindBlendParams::from_landing(&LandingParams::default()))
        .unwrap()
        .step(&WindInput {
            altitude_m: 0.0,
            estimate_ne_mps: w,
            estimate_down_mps: 0.0,
            profile_fit: NO_FIT,
            sink_rate_mps: 3.7,
        })
}

#[test]
fn density_ratio_four_doubles_the_speeds_and_keeps_the_radius() {
    let k = 0.0512;
    let g = perf(k, 0.0, 6.0, 3.5);
    let up = 4f32.ln() / k * 1000.0; // ρ(0)/ρ(up) = 4
    let p0 = g.at(0.0);
    let p = g.at(up);
    assert!((p.airspeed_horizontal_mps - 12.0).abs() < 1e-3, "{p:?}");
    assert!((p.sink_rate_mps - 7.0).abs() < 1e-3);
    assert!((p.turn_rate_radps - 2.0 * p0.turn_rate_radps).abs() < 1e-6);
    // R = V_h / ψ̇_ref = 6 / (1.5°/s) = 229.18 m at every altitude.
    assert!((p0.turn_radius_m - 6.0 / 1.5f32.to_radians()).abs() < 1e-2);
    assert_eq!(p.turn_radius_m, p0.turn_radius_m);
    assert!((g.glide_ratio() - 6.0 / 3.5).abs() < 1e-6);
    // A density 4 times the model's: the true turn rate is half, the radius twice.
    let g4 = Glide::new(&glide_params(k)).unwrap().step(&GlideInput {
        altitude_m: 0.0,
        airspeed_horizontal_mps: 6.0,
        sink_rate_mps: 3.5,
        density_scale: 4.0,
    });
    assert!((g4.turn_radius_m - 2.0 * p0.turn_radius_m).abs() < 1e-2);
}

#[test]
fn still_air_touchdown_is_glide_ratio_times_height_and_wind_adds_wind_times_time() {
    let g = perf(0.0, 3000.0, 6.0, 3.0);
    let t = predict_touchdown(&g, &WindBelow::CALM, [100.0, -50.0], 3000.0, 90f32.to_radians());
    assert!((t.touchdown_ne_m[0] - 100.0).abs() < 1e-2, "{t:?}");
    assert!((t.touchdown_ne_m[1] - (-50.0 + 6000.0)).abs() < 0.5, "{t:?}");
    assert!((t.time_to_go_s - 1000.0).abs() < 0.05);
    let w = constant_wind([2.0, -1.0]);
    let t = predict_touchdown(&g, &w, [0.0, 0.0], 3000.0, 0.0);
    assert!((t.touchdown_ne_m[0] - (6000.0 + 2000.0)).abs() < 0.5, "{t:?}");
    assert!((t.touchdown_ne_m[1] + 1000.0).abs() < 0.5);
}

/// A vertical gust estimated now decays over the glide with T_vz (eq. 12.22): a downdraft
/// of 1 m/s at 600 m shortens the time to go, and the air distance with it, by what the
/// integral ∫ dh / (V_z + g·e^(−(h₀−h)/(V_z·T_vz))) gives (≈ g·T_vz of extra descent).
#[test]
fn a_vertical_gust_shortens_or_stretches_the_glide_as_it_decays() {
    let (h0, v_h, v_z) = (600.0_f32, 6.0_f32, 3.0_f32);
    let g = perf(0.0, h0, v_h, v_z);
    let p = LandingParams::default();
    let below = |down: f32| {
        WindBlend::new(&WindBlendParams::from_landing(&p))
            .unwrap()
            .step(&WindInput {
                altitude_m: h0,
                estimate_ne_mps: [0.0, 0.0],
                estimate_down_mps: down,
                profile_fit: NO_FIT,
                sink_rate_mps: v_z,
            })
    };
    let exact = |down: f64| {
        let n = 200_000;
        let dh = f64::from(h0) / f64::from(n);
        let tv = f64::from(p.wind_vertical_gust_time_constant_s);
        (0..n)
            .map(|i| {
                let fallen = (f64::from(i) + 0.5) * dh;
                let sink = f64::from(v_z) + down * (-fallen / (f64::from(v_z) * tv)).exp();
                dh / sink.max(0.5 * f64::from(v_z))
            })
            .sum::<f64>()
    };
    let calm = predict_touchdown(&g, &below(0.0), [0.0, 0.0], h0, 0.0);
    assert!((calm.time_to_go_s - 200.0).abs() < 0.01, "{calm:?}");
    let down = predict_touchdown(&g, &below(1.0), [0.0, 0.0], h0, 0.0);
    let t_exact = exact(1.0);
    assert!(
        (f64::from(down.time_to_go_s) - t_exact).abs() < 0.1,
        "{down:?} vs {t_exact}"
    );
    // (the 32-step midpoint rule within 0.1 s of the integral) ≈ g·T_vz = 22.7 m of extra
    // descent, 7 s and 40 m of air distance less.
    let lost_m = calm.air_distance_m - down.air_distance_m;
    assert!((35.0..45.0).contains(&lost_m), "{lost_m}");
    let up = predict_touchdown(&g, &below(-1.0), [0.0, 0.0], h0, 0.0);
    assert!((f64::from(up.time_to_go_s) - exact(-1.0)).abs() < 0.1, "{up:?}");
    assert!(
        up.air_distance_m - calm.air_distance_m > lost_m,
        "an updraft stretches more than a downdraft shortens"
    );
    // Not predicted with T_vz = 0, nor without a finite estimate.
    let off = LandingParams {
        wind_vertical_gust_time_constant_s: 0.0,
        ..p
    };
    let w = WindBlend::new(&WindBlendParams::from_landing(&off))
        .unwrap()
        .step(&WindInput {
            altitude_m: h0,
            estimate_ne_mps: [0.0, 0.0],
            estimate_down_mps: 1.0,
            profile_fit: NO_FIT,
            sink_rate_mps: v_z,
        });
    assert_eq!(w.down_at(h0), 0.0);
    assert_eq!(below(f32::NAN).down_at(h0), 0.0);
    assert_eq!(below(1.0).down_at(h0), 1.0);
}

#[test]
fn footprint_is_a_circle_shifted_by_the_drift() {
    let g = perf(0.0, 3000.0, 6.0, 3.0);
    for (wind, drift) in [([0.0, 0.0], [0.0, 0.0]), ([1.5, 1.0], [1500.0, 1000.0])] {
        let t = predict_touchdown(&g, &constant_wind(wind), [0.0, 0.0], 3000.0, 0.0);
        let f = Footprint::from_glide([0.0, 0.0], t.air_distance_m, t.drift_ne_m);
        for p in f.points_ne_m {
            let r = ((p[0] - drift[0]).powi(2) + (p[1] - drift[1]).powi(2)).sqrt();
            assert!((r - 6000.0).abs() < 1.0, "radius {r} for wind {wind:?}");
        }
        assert!(f.contains([drift[0] + 5000.0, drift[1] + 3000.0]));
        assert!(!f.contains([drift[0] - 6100.0, drift[1]]));
        // An outside target: the nearest reachable point is on the boundary, towards it.
        let target = [drift[0] + 9000.0, drift[1] + 9000.0];
        let q = f.nearest_reachable(target);
        let r = ((q[0] - drift[0]).powi(2) + (q[1] - drift[1]).powi(2)).sqrt();
        assert!((5900.0..=6000.5).contains(&r), "boundary radius {r}");
        let ang = (q[1] - drift[1]).atan2(q[0] - drift[0]);
        assert!((ang - 45f32.to_radians()).abs() < 0.01, "towards the target: {ang}");
        assert_eq!(
            f.nearest_reachable([drift[0] + 10.0, drift[1]]),
            [drift[0] + 10.0, drift[1]]
        );
    }
}

#[test]
fn the_blended_wind_equals_the_estimate_here_and_the_fit_below_the_band() {
    let fit = [25.0, 38.0, 11.0, 0.0];
    let mut b = WindBlend::new(&WindBlendParams::from_landing(&LandingParams::default())).unwrap();
    let w = b.step(&WindInput {
        altitude_m: 5000.0,
        estimate_ne_mps: [3.0, 1.0],
        estimate_down_mps: 0.0,
        profile_fit: fit,
        sink_rate_mps: 4.0,
    });
    assert!(w.has_fit);
    let here = w.at(5000.0);
    assert!((here[0] - 3.0).abs() < 1e-5 && (here[1] - 1.0).abs() < 1e-5, "{here:?}");
    let low = w.at(2000.0);
    let fit_low = fsw::estimation::wind_prediction::logistic_wind_mps(25.0, 38.0, 11.0, 2000.0);
    assert!((low[0] - fit_low).abs() < 1e-5 && low[1].abs() < 1e-6, "{low:?}");
}

/// The residual's slow part follows a step of the estimate over its time constant; the
/// rest, the gust, holds at the current altitude and decays as e^(−Δh/(V_z·T_vh)) below,
/// while the slow part fades linearly over the band.
#[test]
fn a_gust_in_the_residual_decays_below_and_its_slow_part_fades_over_the_band() {
    let p = LandingParams::default();
    let fit = [25.0, 38.0, 11.0, 0.0];
    let mut b = WindBlend::new(&WindBlendParams::from_landing(&p)).unwrap();
    let (h0, v_z) = (5000.0, 4.0);
    let w_fit = fsw::estimation::wind_prediction::logistic_wind_mps(25.0, 38.0, 11.0, h0);
    let input = |est: [f32; 2]| WindInput {
        altitude_m: h0,
        estimate_ne_mps: est,
        estimate_down_mps: 0.0,
        profile_fit: fit,
        sink_rate_mps: v_z,
    };
    // A steady residual of +1 m/s North for long: all of it slow.
    for _ in 0..2000 {
        b.step(&input([w_fit + 1.0, 0.0]));
    }
    // Then a gust of +2 m/s East, one step.
    let w = b.step(&input([w_fit + 1.0, 2.0]));
    let here = w.at(h0);
    assert!(
        (here[0] - (w_fit + 1.0)).abs() < 1e-3 && (here[1] - 2.0).abs() < 0.05,
        "{here:?}"
    );
    // One gust time constant of descent below: the gust at e^−1 (less the step's share
    // taken by the slow part), the slow part at 1 − Δh/band.
    let dh = v_z * p.wind_gust_time_constant_s;
    let below = w.at(h0 - dh);
    let k = p.replan_period_s / p.wind_residual_time_constant_s;
    let gust = 2.0 * (1.0 - k);
    let slow_e = 2.0 * k;
    let f = 1.0 - dh / p.wind_residual_band_m;
    let fit_below = fsw::estimation::wind_prediction::logistic_wind_mps(25.0, 38.0, 11.0, h0 - dh);
    assert!((below[0] - (fit_below + f)).abs() < 1e-3, "{below:?}");
    let expected_e = gust * (-1.0f32).exp() + slow_e * f;
    assert!((below[1] - expected_e).abs() < 1e-3, "{below:?} vs {expected_e}");
    // Below the band only the gust's tail is left: e^(−2000/(4·35.3)) ≈ 7e−7.
    assert!(w.at(h0 - 2500.0)[1].abs() < 1e-3);
}

/// A point-mass glider: the glide model of the planner (ρ of the on-board model), the
/// heading first-order towards the command at 1 rad/s, limited to the full-deflection
/// turn rate; wind(h) [N, E].
struct Sim {
    pos: [f32; 2],
    h: f32,
    psi: f32,
    t: f32,
}

const V_H0: f32 = 6.2;
const V_Z0: f32 = 3.65;

fn fly(
    planner: &mut LandingPlanner,
    start: Sim,
    wind: &dyn Fn(f32) -> [f32; 2],
    fit: [f32; 4],
) -> (Sim, Vec<PlannerOutput>, Vec<f32>) {
    let vehicle = VehicleParams::default();
    let truth = perf(vehicle.density_decay_per_km, 0.0, V_H0, V_Z0);
    let mut s = start;
    let dt = 0.1;
    let mut outs = Vec::new();
    let mut track_vs_wind = Vec::new();
    let mut last_rate = 0.0;
    while s.h > 0.0 {
        let g = truth.at(s.h);
        let w = wind(s.h);
        let out = planner.step(&PlannerInput {
            time_s: s.t,
            dt_s: dt,
            position_ne_m: s.pos,
            altitude_m: s.h,
            heading_rad: s.psi,
            yaw_rate_radps: last_rate,
            airspeed_horizontal_mps: g.airspeed_horizontal_mps,
            sink_rate_mps: g.sink_rate_mps,
            density_scale: 1.0,
            wind_ne_mps: w,
            wind_down_mps: 0.0,
            wind_profile_fit: fit,
        });
        let rate = (out.heading_cmd_rad - s.psi).clamp(-g.turn_rate_radps, g.turn_rate_radps);
        last_rate = rate;
        s.psi += rate * dt;
        let v = [
            g.airspeed_horizontal_mps * s.psi.cos() + w[0],
            g.airspeed_horizontal_mps * s.psi.sin() + w[1],
        ];
        if out.report.phase == LandingPhase::Final {
            // Into the wind; in (near) still air, along the approach heading.
            let from = if w[0].hypot(w[1]) > 0.1 {
                (-w[1]).atan2(-w[0])
            } else {
                out.report.approach_heading_rad
            };
            track_vs_wind.push(wrap_pi(v[1].atan2(v[0]) - from).to_degrees());
        }
        s.pos = [s.pos[0] + v[0] * dt, s.pos[1] + v[1] * dt];
        s.h -= g.sink_rate_mps * dt;
        s.t += dt;
        outs.push(out);
    }
    (s, outs, track_vs_wind)
}

fn planner(target: [f32; 2]) -> LandingPlanner {
    let p = LandingParams {
        target_north_m: target[0],
        target_east_m: target[1],
        // The simulated glider's full-deflection rate (the planner's default is the rate
        // measured in closed loop through the motors, slower).
        turn_rate_ref_dps: 1.5,
        ..LandingParams::default()
    };
    LandingPlanner::new(&p, &VehicleParams::default()).unwrap()
}

fn start() -> Sim {
    Sim {
        pos: [0.0, 0.0],
        h: 3000.0,
        psi: 0.0,
        t: 0.0,
    }
}

/// Phases in order of first appearance.
fn phase_order(outs: &[PlannerOutput]) -> Vec<LandingPhase> {
    let mut v: Vec<LandingPhase> = Vec::new();
    for o in outs {
        if v.last() != Some(&o.report.phase) {
            v.push(o.report.phase);
        }
    }
    v
}

fn check_landing(name: &str, wind: &dyn Fn(f32) -> [f32; 2], fit: [f32; 4], target: [f32; 2], bound_m: f32) {
    let mut pl = planner(target);
    let (s, outs, on_final) = fly(&mut pl, start(), wind, fit);
    use LandingPhase::*;
    assert_eq!(phase_order(&outs), vec![Homing, EnergyManagement, Final], "{name}");
    let miss = ((s.pos[0] - target[0]).powi(2) + (s.pos[1] - target[1]).powi(2)).sqrt();
    println!(
        "{name}: miss {miss:.1} m at {:?}, {} s, final {} ticks",
        s.pos,
        s.t,
        on_final.len()
    );
    assert!(miss < bound_m, "{name}: miss {miss} m");
    assert!(outs
        .iter()
        .all(|o| !o.report.retargeted && o.work_this_tick <= MAX_WORK_PER_TICK));
    // After the turn onto final (first tick within 20°): the weave burns the surplus at
    // up to final_max_offset_deg either side, its mean track is into the wind.
    let turned = on_final.iter().position(|a| a.abs() < 20.0).expect("turns onto final");
    let after = &on_final[turned..];
    let mean = after.iter().sum::<f32>() / after.len() as f32;
    let worst = after.iter().map(|a| a.abs()).fold(0.0, f32::max);
    println!("{name}: final track vs into-wind: mean {mean:.1}°, worst {worst:.1}°");
    assert!(mean.abs() < 20.0, "{name}: mean {mean}°");
    assert!(
        worst <= LandingParams::default().final_max_offset_deg + 5.0,
        "{name}: {worst}°"
    );
    // The weave is unwound before the ground: over the last 30 s (300 ticks of 0.1 s, the
    // weave's θ gone 60 s before touchdown) the track stays near the line.
    let last = &on_final[on_final.len().saturating_sub(300)..];
    let worst_last = last.iter().map(|a| a.abs()).fold(0.0, f32::max);
    println!("{name}: last 30 s: worst {worst_last:.1}° from into-wind");
    assert!(worst_last < 15.0, "{name}: {worst_last}° in the last 30 s");
}

#[test]
fn lands_near_the_target_in_still_air() {
    check_landing("still", &|_| [1e-3, 0.0], NO_FIT, [-2000.0, 1000.0], 100.0);
}

#[test]
fn lands_near_the_target_in_a_constant_wind() {
    check_landing("constant", &|_| [1.5, -0.5], NO_FIT, [-2500.0, 1500.0], 100.0);
}

/// The lateral drift wind 7.1 with its exact profile fit (session 14: 88 m; 279 m with the
/// 15° final of session 13).
#[test]
fn lands_near_the_target_in_the_logistic_wind() {
    let fit = [25.0, 38.0, 11.0, 90f32.to_radians()];
    let w = |h: f32| {
        let s = fsw::estimation::wind_prediction::logistic_wind_mps(25.0, 38.0, 11.0, h);
        [0.0, s]
    };
    check_landing("logistic", &w, fit, [1000.0, -2500.0], 100.0);
}

#[test]
fn an_unreachable_target_is_retargeted_and_the_chosen_point_reached() {
    let target = [20_000.0, 0.0];
    let mut pl = planner(target);
    let (s, outs, _) = fly(&mut pl, start(), &|_| [0.5, 0.0], NO_FIT);
    let last = outs.last().unwrap();
    assert!(last.report.retargeted && last.report.retarget_reason == RetargetReason::OutsideFootprint);
    let aim = last.report.aim_point_ne_m;
    let miss = ((s.pos[0] - aim[0]).powi(2) + (s.pos[1] - aim[1]).powi(2)).sqrt();
    println!("unreachable: aim {aim:?}, touchdown {:?}, miss {miss:.1} m", s.pos);
    assert!(miss < 100.0, "miss of the chosen point {miss}");
    // The chosen point: about the still-air reach 6.2/3.65·3000 plus the drift, towards T.
    assert!(aim[0] > 5000.0 && aim[1].abs() < 300.0, "{aim:?}");
}

#[test]
fn reset_mid_run_gives_the_first_step_again() {
    let mut pl = planner([1500.0, 2000.0]);
    let x = PlannerInput {
        time_s: 0.0,
        dt_s: 0.01,
        position_ne_m: [0.0, 0.0],
        altitude_m: 3000.0,
        heading_rad: 0.0,
        yaw_rate_radps: 0.0,
        airspeed_horizontal_mps: 6.5,
        sink_rate_mps: 3.8,
        density_scale: 1.0,
        wind_ne_mps: [0.0, 0.0],
        wind_down_mps: 0.0,
        wind_profile_fit: NO_FIT,
    };
    let first = pl.step(&x);
    assert_eq!(first.report.phase, LandingPhase::Homing);
    assert!(
        (first.heading_cmd_rad - 2000f32.atan2(1500.0)).abs() < 1e-5,
        "homes on T first"
    );
    assert_eq!(first.report.plans_done, 0);
    let _ = fly(&mut pl, start(), &|_| [0.0, 0.0], NO_FIT);
    pl.reset();
    // Debug text: NaN fields (no plan yet) compare unequal as f32.
    assert_eq!(format!("{:?}", pl.step(&x)), format!("{first:?}"));
}
