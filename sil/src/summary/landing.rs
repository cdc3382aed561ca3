//! The landing figures of a run in guidance mode `landing_site`: where the payload
//! touched down against the target and the aim point of the landing telemetry
//! (`/fsw/landing`, sent only in that mode), when each planner phase began, the final
//! approach against the true wind, and how well the planner predicted the touchdown.
//!
//! Fed by the fold ([`crate::fold`]) with every landing message and every truth sample in
//! log order; every figure is `None` (null) when the run sent no landing message (not in
//! mode `landing_site`), and the miss figures also when the payload did not touch down.

use interfaces::{LandingPhase, LandingTelemetry, RetargetReason};
use serde::Serialize;

use super::wrap_deg;

/// \[m\] the truth altitude at which the planner's predicted touchdown is checked
/// ([`LandingSummary::predicted_touchdown_error_at_1km_m`]).
pub const PREDICTION_CHECK_ALTITUDE_M: f64 = 1000.0;

/// The landing keys of the run summary (flattened into [`super::Summary`]). Positions
/// [North, East] in metres from the release point's surface projection, the frame of the
/// truth `position_ned_m`.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct LandingSummary {
    /// \[m\] North of the target (last landing message).
    pub target_north_m: Option<f64>,
    /// \[m\] East of the target (last landing message).
    pub target_east_m: Option<f64>,
    /// \[m\] horizontal distance from the target to the touchdown point.
    pub miss_distance_m: Option<f64>,
    /// \[m\] touchdown North − target North.
    pub miss_north_m: Option<f64>,
    /// \[m\] touchdown East − target East.
    pub miss_east_m: Option<f64>,
    /// \[m\] the miss along the final approach heading χ (`approach_heading_rad` of the
    /// last landing message): positive beyond the target.
    pub miss_along_track_m: Option<f64>,
    /// \[m\] the miss across χ, positive to the right of it.
    pub miss_cross_track_m: Option<f64>,
    /// The aim point of the last landing message is not the target.
    pub retargeted: Option<bool>,
    /// Why (last landing message): `"None"`, `"OutsideFootprint"`.
    pub retarget_reason: Option<String>,
    /// \[m\] North of the aim point of the last landing message.
    pub aim_north_m: Option<f64>,
    /// \[m\] East of the aim point of the last landing message.
    pub aim_east_m: Option<f64>,
    /// \[m\] horizontal distance from that aim point to the touchdown point (the miss of a
    /// retargeted landing).
    pub miss_from_aim_m: Option<f64>,
    /// \[s\] first time each phase is seen in the landing telemetry: [homing, energy
    /// management, final]; null for a phase never flown.
    pub phase_start_times_s: Option<[Option<f64>; 3]>,
    /// \[deg\] angle in [0, 180] between the truth ground track on final (the direction of
    /// the mean truth horizontal ground velocity over the truth samples taken while the
    /// latest landing message says `Final`) and the direction the true wind at C blows
    /// from (−mean truth wind over the same samples): 0 is a landing straight into the
    /// wind. Null without a final phase or without wind.
    pub final_approach_wind_angle_deg: Option<f64>,
    /// [m/s] horizontal truth ground speed of C at touchdown.
    pub touchdown_ground_speed_mps: Option<f64>,
    /// \[m\] distance from the predicted touchdown of the landing message current when the
    /// truth altitude first reaches 1000 m (`PREDICTION_CHECK_ALTITUDE_M`) to the
    /// touchdown point. Null if no valid prediction was current then.
    pub predicted_touchdown_error_at_1km_m: Option<f64>,
}

/// The running state of [`LandingSummary`]: one [`LandingFold::landing`] per landing
/// message, one [`LandingFold::truth`] per truth sample.
#[derive(Debug, Clone, Default)]
pub struct LandingFold {
    last: Option<LandingTelemetry>,
    phase_start_s: [Option<f64>; 3],
    /// The predicted touchdown when the altitude check was passed; `Some(None)` when it
    /// was passed without a valid prediction.
    predicted_at_check: Option<Option<[f64; 2]>>,
    final_velocity_sum_mps: [f64; 2],
    final_wind_sum_mps: [f64; 2],
    final_samples: u64,
}

fn phase_index(p: LandingPhase) -> usize {
    match p {
        LandingPhase::Homing => 0,
        LandingPhase::EnergyManagement => 1,
        LandingPhase::Final => 2,
    }
}

/// A [North, East] pair of f32 as f64, `None` unless both are finite.
fn ne(p: [f32; 2]) -> Option<[f64; 2]> {
    let p = [f64::from(p[0]), f64::from(p[1])];
    (p[0].is_finite() && p[1].is_finite()).then_some(p)
}

impl LandingFold {
    /// Take one landing message.
    pub fn landing(&mut self, msg: &LandingTelemetry) {
        let slot = &mut self.phase_start_s[phase_index(msg.phase)];
        if slot.is_none() {
            // Divided, not multiplied by 1e-6: the time in µs read back as the nearest f64.
            *slot = Some(msg.header.time_us as f64 / 1e6);
        }
        self.last = Some(*msg);
    }

    /// Take one truth sample (after the bus messages of its tick).
    pub fn truth(&mut self, truth: &plant::Truth) {
        let Some(last) = self.last.as_ref() else {
            return;
        };
        if self.predicted_at_check.is_none() && truth.altitude_m <= PREDICTION_CHECK_ALTITUDE_M {
            self.predicted_at_check = Some(ne(last.predicted_touchdown_ne_m));
        }
        if last.phase == LandingPhase::Final {
            let (v, w) = (truth.velocity_ned_mps, truth.wind_ned_mps);
            if v[0].is_finite() && v[1].is_finite() && w[0].is_finite() && w[1].is_finite() {
                self.final_velocity_sum_mps[0] += v[0];
                self.final_velocity_sum_mps[1] += v[1];
                self.final_wind_sum_mps[0] += w[0];
                self.final_wind_sum_mps[1] += w[1];
                self.final_samples += 1;
            }
        }
    }

    /// The figures, with the touchdown \[m\] [North, East] and the horizontal ground
    /// velocity there [m/s] when the payload touched down.
    #[must_use]
    pub fn finish(&self, touchdown_ne_m: Option<[f64; 2]>, touchdown_velocity_ne_mps: [f64; 2]) -> LandingSummary {
        let Some(last) = self.last.as_ref() else {
            return LandingSummary::default();
        };
        let target = ne(last.target_ne_m);
        let aim = ne(last.aim_point_ne_m);
        let miss = target.zip(touchdown_ne_m).map(|(t, d)| [d[0] - t[0], d[1] - t[1]]);
        let chi = f64::from(last.approach_heading_rad);
        let (s, c) = chi.sin_cos();
        let split = miss.filter(|_| chi.is_finite());
        let angle = (self.final_samples > 0)
            .then(|| {
                let [vn, ve] = self.final_velocity_sum_mps;
                let [wn, we] = self.final_wind_sum_mps;
                let from_wind = (-we).atan2(-wn);
                let track = ve.atan2(vn);
                (vn.hypot(ve) > 0.0 && wn.hypot(we) > 0.0).then(|| wrap_deg((track - from_wind).to_degrees()).abs())
            })
            .flatten();
        let dist = |a: [f64; 2], b: [f64; 2]| (a[0] - b[0]).hypot(a[1] - b[1]);
        LandingSummary {
            target_north_m: target.map(|t| t[0]),
            target_east_m: target.map(|t| t[1]),
            miss_distance_m: miss.map(|m| m[0].hypot(m[1])),
            miss_north_m: miss.map(|m| m[0]),
            miss_east_m: miss.map(|m| m[1]),
            miss_along_track_m: split.map(|m| m[0] * c + m[1] * s),
            miss_cross_track_m: split.map(|m| -m[0] * s + m[1] * c),
            retargeted: Some(last.retargeted),
            retarget_reason: Some(reason_name(last.retarget_reason).to_owned()),
            aim_north_m: aim.map(|a| a[0]),
            aim_east_m: aim.map(|a| a[1]),
            miss_from_aim_m: aim.zip(touchdown_ne_m).map(|(a, d)| dist(d, a)),
            phase_start_times_s: Some(self.phase_start_s),
            final_approach_wind_angle_deg: angle,
            touchdown_ground_speed_mps: touchdown_ne_m
                .map(|_| touchdown_velocity_ne_mps[0].hypot(touchdown_velocity_ne_mps[1])),
            predicted_touchdown_error_at_1km_m: self
                .predicted_at_check
                .flatten()
                .zip(touchdown_ne_m)
                .map(|(p, d)| dist(d, p)),
        }
    }
}

/// The name of a retarget reason, as serde writes it.
#[must_use]
pub fn reason_name(r: RetargetReason) -> &'static str {
    match r {
        RetargetReason::None => "None",
        RetargetReason::OutsideFootprint => "OutsideFootprint",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn msg(time_s: f64, phase: LandingPhase) -> LandingTelemetry {
        LandingTelemetry {
            header: interfaces::Header {
                seq: 0,
                time_us: (time_s * 1e6).round() as u64,
            },
            phase,
            target_ne_m: [1000.0, -500.0],
            aim_point_ne_m: [1000.0, -500.0],
            predicted_touchdown_ne_m: [f32::NAN; 2],
            approach_heading_rad: f32::NAN,
            ..Default::default()
        }
    }

    fn truth(time_s: f64, altitude_m: f64, v: [f64; 2], wind: [f64; 2]) -> plant::Truth {
        plant::Truth {
            time_s,
            altitude_m,
            velocity_ned_mps: [v[0], v[1], 3.0],
            wind_ned_mps: [wind[0], wind[1], 0.0],
            ..Default::default()
        }
    }

    #[test]
    fn no_landing_message_gives_every_key_null() {
        let mut f = LandingFold::default();
        f.truth(&truth(0.1, 500.0, [1.0, 0.0], [0.0, 1.0]));
        let s = f.finish(Some([10.0, 20.0]), [3.0, 4.0]);
        assert_eq!(s, LandingSummary::default());
        let json = serde_json::to_value(&s).unwrap();
        assert_eq!(json.as_object().unwrap().len(), 16);
        assert!(json.as_object().unwrap().values().all(serde_json::Value::is_null));
    }

    #[test]
    fn the_miss_splits_along_and_across_the_approach_heading() {
        let mut f = LandingFold::default();
        let mut m = msg(1.0, LandingPhase::Final);
        // χ = 90°: flying East; beyond the target is East, right of χ is South.
        m.approach_heading_rad = std::f32::consts::FRAC_PI_2;
        f.landing(&m);
        // Touchdown 30 m North and 40 m East of the target.
        let s = f.finish(Some([1030.0, -460.0]), [3.0, 4.0]);
        assert_eq!((s.target_north_m, s.target_east_m), (Some(1000.0), Some(-500.0)));
        assert_eq!((s.miss_north_m, s.miss_east_m), (Some(30.0), Some(40.0)));
        assert_eq!(s.miss_distance_m, Some(50.0));
        assert!((s.miss_along_track_m.unwrap() - 40.0).abs() < 1e-5);
        assert!((s.miss_cross_track_m.unwrap() + 30.0).abs() < 1e-5);
        assert_eq!(s.miss_from_aim_m, Some(50.0));
        assert_eq!(s.touchdown_ground_speed_mps, Some(5.0));
        assert_eq!(s.retargeted, Some(false));
        assert_eq!(s.retarget_reason.as_deref(), Some("None"));
        // No truth sample on final: no wind angle.
        assert_eq!(s.final_approach_wind_angle_deg, None);
        // No touchdown: no miss, but the target and the phases.
        let s = f.finish(None, [3.0, 4.0]);
        assert_eq!(
            (s.miss_distance_m, s.miss_along_track_m, s.touchdown_ground_speed_mps),
            (None, None, None)
        );
        assert_eq!(s.target_north_m, Some(1000.0));
        assert_eq!(s.phase_start_times_s, Some([None, None, Some(1.0)]));
    }

    #[test]
    fn phases_start_at_their_first_message_and_a_retarget_moves_the_aim() {
        let mut f = LandingFold::default();
        for (t, p) in [
            (0.1, LandingPhase::Homing),
            (0.2, LandingPhase::Homing),
            (50.0, LandingPhase::EnergyManagement),
            (60.0, LandingPhase::Homing),
            (70.0, LandingPhase::EnergyManagement),
            (900.5, LandingPhase::Final),
        ] {
            let mut m = msg(t, p);
            if t > 800.0 {
                m.retargeted = true;
                m.retarget_reason = RetargetReason::OutsideFootprint;
                m.aim_point_ne_m = [700.0, -100.0];
            }
            f.landing(&m);
        }
        let s = f.finish(Some([730.0, -60.0]), [0.0, 0.0]);
        assert_eq!(s.phase_start_times_s, Some([Some(0.1), Some(50.0), Some(900.5)]));
        assert_eq!(s.retargeted, Some(true));
        assert_eq!(s.retarget_reason.as_deref(), Some("OutsideFootprint"));
        assert_eq!((s.aim_north_m, s.aim_east_m), (Some(700.0), Some(-100.0)));
        assert_eq!(s.miss_from_aim_m, Some(50.0));
        assert_eq!(s.miss_distance_m, Some(270.0_f64.hypot(440.0)));
        // χ not known (NaN): no split.
        assert_eq!((s.miss_along_track_m, s.miss_cross_track_m), (None, None));
    }

    #[test]
    fn the_wind_angle_is_the_mean_final_track_against_the_wind_source() {
        let mut f = LandingFold::default();
        f.landing(&msg(0.0, LandingPhase::Homing));
        // Homing samples do not count, even though they fly downwind.
        f.truth(&truth(0.0, 3000.0, [0.0, 10.0], [0.0, 5.0]));
        f.landing(&msg(1.0, LandingPhase::Final));
        // The wind blows towards East, i.e. from the West (270°); on final the track is
        // at 290° then 310°, at the same speed.
        let west = 270.0_f64.to_radians();
        for (k, off_deg) in [20.0_f64, 40.0].into_iter().enumerate() {
            let a = west + off_deg.to_radians();
            f.truth(&truth(
                1.0 + k as f64 * 0.1,
                900.0,
                [4.0 * a.cos(), 4.0 * a.sin()],
                [0.0, 5.0 + k as f64],
            ));
        }
        let s = f.finish(Some([0.0, 0.0]), [0.0, 0.0]);
        // Mean of the two unit-speed tracks at 290° and 310°: 300°, 30° from 270°.
        assert!((s.final_approach_wind_angle_deg.unwrap() - 30.0).abs() < 1e-9);
    }

    #[test]
    fn the_prediction_is_taken_when_the_truth_first_reaches_1_km() {
        let mut f = LandingFold::default();
        let mut m = msg(0.0, LandingPhase::Homing);
        m.predicted_touchdown_ne_m = [100.0, 100.0];
        f.landing(&m);
        f.truth(&truth(0.0, 1000.5, [1.0, 0.0], [0.0, 0.0]));
        m.predicted_touchdown_ne_m = [130.0, 140.0];
        f.landing(&m);
        f.truth(&truth(0.1, 1000.0, [1.0, 0.0], [0.0, 0.0]));
        m.predicted_touchdown_ne_m = [0.0, 0.0];
        f.landing(&m);
        f.truth(&truth(0.2, 999.0, [1.0, 0.0], [0.0, 0.0]));
        let s = f.finish(Some([100.0, 100.0]), [0.0, 0.0]);
        assert_eq!(s.predicted_touchdown_error_at_1km_m, Some(50.0));
        // No wind: no wind angle, even on final.
        assert_eq!(s.final_approach_wind_angle_deg, None);

        // A NaN prediction at the check stays a null figure (not the next one).
        let mut f = LandingFold::default();
        f.landing(&msg(0.0, LandingPhase::Homing));
        f.truth(&truth(0.0, 800.0, [1.0, 0.0], [0.0, 0.0]));
        f.landing(&m);
        f.truth(&truth(0.1, 700.0, [1.0, 0.0], [0.0, 0.0]));
        assert_eq!(
            f.finish(Some([0.0, 0.0]), [0.0, 0.0])
                .predicted_touchdown_error_at_1km_m,
            None
        );
    }
}
