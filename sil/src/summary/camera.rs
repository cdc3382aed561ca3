//! The payload camera's figures of a run (`[plant.target_camera]`, `[fsw.camera_nav]`,
//! issue 21): frames, the target in view during the final approach, the fix-bias filter's
//! updates, its estimate against the true bias, and the false detections it took.
//!
//! Fed by the fold ([`crate::fold`]) in bus order with every target observation, every
//! camera-nav and landing message, and every truth record (10 Hz). The phase is the one the
//! landing message last received says; "in view" is the truth's geometry (the target inside
//! the image, below the haze and within range), not a detection: the 5 % of frames the
//! detector misses do not take the target out of the image. A false detection is known from
//! the truth record after it (its sequence number); the filter's verdict on it is looked up
//! among the last few camera-nav messages.

use interfaces::{CameraNavTelemetry, LandingPhase, LandingTelemetry, TargetObservation};
use plant::Truth;
use serde::Serialize;

/// Camera-nav messages kept to look a false detection's verdict up (2 Hz against the
/// 10 Hz truth: one or two are enough).
const RECENT: usize = 8;

/// A false detection that the fix-bias filter accepted, with its innovation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct AcceptedFalseDetection {
    /// \[s\] time the fsw took it.
    pub time_s: f64,
    /// The observation's sequence number.
    pub observation_seq: u32,
    /// \[px\] its innovation (u, v).
    pub innovation_px: [f32; 2],
    /// Its normalised innovation squared.
    pub nis: f32,
}

/// The running counts.
#[derive(Debug, Clone, Default)]
pub struct CameraFold {
    frames: u64,
    in_view: u64,
    final_samples: u64,
    final_in_view: u64,
    phase: Option<LandingPhase>,
    last_nav: Option<CameraNavTelemetry>,
    recent: [Option<CameraNavTelemetry>; RECENT],
    recent_next: usize,
    false_seen: u32,
    false_rejected: u32,
    false_accepted: Vec<AcceptedFalseDetection>,
    bias_error_at_final_m: Option<f64>,
    bias_error_m: Option<f64>,
    nees_sum: f64,
    nees_n: u64,
}

impl CameraFold {
    /// One landing message (its phase holds until the next).
    pub fn landing(&mut self, l: &LandingTelemetry) {
        self.phase = Some(l.phase);
    }

    /// One target observation.
    pub fn observation(&mut self, o: &TargetObservation) {
        self.frames += 1;
        self.in_view += u64::from(o.in_view);
    }

    /// One update of the fix-bias filter.
    pub fn camera_nav(&mut self, c: &CameraNavTelemetry) {
        self.last_nav = Some(*c);
        if let Some(slot) = self.recent.get_mut(self.recent_next) {
            *slot = Some(*c);
        }
        self.recent_next = (self.recent_next + 1) % RECENT;
    }

    /// One truth record: the target in view during the final, a new false detection's
    /// verdict, and the bias estimate against the true bias.
    pub fn truth(&mut self, truth: &Truth) {
        if self.phase == Some(LandingPhase::Final) {
            self.final_samples += 1;
            self.final_in_view += u64::from(truth.target_in_view);
        }
        if truth.target_camera_false_detections > self.false_seen {
            self.false_seen = truth.target_camera_false_detections;
            let seq = truth.target_camera_last_false_seq;
            let verdict = self.recent.iter().flatten().find(|c| c.observation_seq == seq);
            match verdict {
                Some(c) if c.accepted > 0 => self.false_accepted.push(AcceptedFalseDetection {
                    time_s: c.header.time_us as f64 * 1e-6,
                    observation_seq: seq,
                    innovation_px: c.innovation_px,
                    nis: c.nis,
                }),
                Some(_) => self.false_rejected += 1,
                // The fsw did not process it (filter off, or the frame rejected by ingest).
                None => {}
            }
        }
        let Some(c) = self.last_nav.filter(|c| c.updates_accepted > 0) else {
            return;
        };
        let e = [
            f64::from(c.bias_ne_m[0]) - truth.nav_fix_bias_ne_m[0],
            f64::from(c.bias_ne_m[1]) - truth.nav_fix_bias_ne_m[1],
        ];
        let error_m = e[0].hypot(e[1]);
        self.bias_error_m = Some(error_m);
        if self.phase == Some(LandingPhase::Final) && self.bias_error_at_final_m.is_none() {
            self.bias_error_at_final_m = Some(error_m);
        }
        let [pnn, pne, pee] = c.bias_covariance_m2.map(f64::from);
        let det = pnn * pee - pne * pne;
        if det > 0.0 {
            let nees = (pee * e[0] * e[0] - 2.0 * pne * e[0] * e[1] + pnn * e[1] * e[1]) / det;
            if nees.is_finite() {
                self.nees_sum += nees;
                self.nees_n += 1;
            }
        }
    }

    /// Frames received by the fsw.
    #[must_use]
    pub fn frames(&self) -> u64 {
        self.frames
    }

    /// Frames with a detection (true or false).
    #[must_use]
    pub fn frames_in_view(&self) -> u64 {
        self.in_view
    }

    /// Share of the truth records of the final approach with the target in the image;
    /// `None` without a final or without the camera.
    #[must_use]
    pub fn in_view_final_fraction(&self) -> Option<f64> {
        (self.final_samples > 0).then(|| self.final_in_view as f64 / self.final_samples as f64)
    }

    /// The fix-bias filter's last telemetry (`None` with the filter off).
    #[must_use]
    pub fn last_nav(&self) -> Option<&CameraNavTelemetry> {
        self.last_nav.as_ref()
    }

    /// \[m\] |b̂ − b| at the last truth record and at the first one of the final approach
    /// (`None` before the filter's first accepted update).
    #[must_use]
    pub fn bias_errors_m(&self) -> (Option<f64>, Option<f64>) {
        (self.bias_error_m, self.bias_error_at_final_m)
    }

    /// Mean NEES of the bias estimate over the truth records since its first update
    /// (2 degrees of freedom: 2 when consistent).
    #[must_use]
    pub fn bias_nees_mean(&self) -> Option<f64> {
        (self.nees_n > 0).then(|| self.nees_sum / self.nees_n as f64)
    }

    /// False detections the filter rejected, and those it accepted.
    #[must_use]
    pub fn false_detections(&self) -> (u32, &[AcceptedFalseDetection]) {
        (self.false_rejected, &self.false_accepted)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn truth(in_view: bool, false_count: u32, false_seq: u32, bias: [f64; 2]) -> Truth {
        let mut t = plant::Plant::new(&plant::PlantParams::default(), &plant::InitialState::default(), 0, 0.01)
            .unwrap()
            .truth();
        t.target_in_view = in_view;
        t.target_camera_false_detections = false_count;
        t.target_camera_last_false_seq = false_seq;
        t.nav_fix_bias_ne_m = bias;
        t
    }

    #[test]
    fn final_fraction_counts_truth_records_after_a_final_landing_message() {
        let mut c = CameraFold::default();
        c.truth(&truth(true, 0, 0, [0.0; 2]));
        assert_eq!(c.in_view_final_fraction(), None);
        let mut l = LandingTelemetry {
            phase: LandingPhase::Final,
            ..LandingTelemetry::default()
        };
        c.landing(&l);
        for v in [true, true, false, true] {
            c.truth(&truth(v, 0, 0, [0.0; 2]));
        }
        l.phase = LandingPhase::Homing;
        c.landing(&l);
        c.truth(&truth(false, 0, 0, [0.0; 2]));
        c.observation(&TargetObservation {
            in_view: true,
            ..TargetObservation::default()
        });
        c.observation(&TargetObservation::default());
        assert_eq!((c.frames(), c.frames_in_view()), (2, 1));
        assert_eq!(c.in_view_final_fraction(), Some(0.75));
    }

    #[test]
    fn false_detections_are_sorted_by_the_filters_verdict_and_the_bias_scored() {
        let mut c = CameraFold::default();
        let nav = |seq: u32, accepted: u8, bias: [f32; 2]| CameraNavTelemetry {
            observation_seq: seq,
            accepted,
            rejected: 1 - accepted,
            innovation_px: [3.0, -4.0],
            nis: 2.5,
            bias_ne_m: bias,
            bias_covariance_m2: [100.0, 0.0, 400.0],
            updates_accepted: 1,
            ..CameraNavTelemetry::default()
        };
        c.camera_nav(&nav(7, 0, [10.0, 20.0]));
        c.truth(&truth(false, 1, 7, [0.0, 0.0]));
        c.camera_nav(&nav(9, 1, [10.0, 20.0]));
        c.truth(&truth(false, 2, 9, [0.0, 0.0]));
        let (rejected, accepted) = c.false_detections();
        assert_eq!(rejected, 1);
        assert_eq!(accepted.len(), 1);
        assert_eq!(
            (accepted[0].observation_seq, accepted[0].innovation_px),
            (9, [3.0, -4.0])
        );
        // NEES = 10²/100 + 20²/400 = 2, the bias error √500.
        assert!((c.bias_nees_mean().unwrap() - 2.0).abs() < 1e-12);
        assert!((c.bias_errors_m().0.unwrap() - 500f64.sqrt()).abs() < 1e-9);
    }
}
