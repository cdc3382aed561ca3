//! Run summary: the figures a reviewer reads first (printed as JSON and stored in the log).

use serde::Serialize;

/// Summary of one run. Times in s, distances in m, velocities in m/s, angles in deg.
/// Fields that do not apply (no touchdown within the time limit) are `null`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// Scenario name.
    pub scenario: String,
    /// Seed of every random stream.
    pub seed: u64,
    /// The payload reached the ground (altitude of C = 0) before the time limit.
    pub touched_down: bool,
    /// [s] time from release to touchdown (interpolated instant h = 0).
    pub descent_time_s: Option<f64>,
    /// [m] horizontal distance from the release point to the touchdown point.
    pub range_m: Option<f64>,
    /// [m] North coordinate of the touchdown point.
    pub touchdown_north_m: Option<f64>,
    /// [m] East coordinate of the touchdown point.
    pub touchdown_east_m: Option<f64>,
    /// [m/s] vertical (down) ground velocity of C at touchdown.
    pub touchdown_vz_mps: Option<f64>,
    /// [m/s] horizontal ground speed of C at touchdown.
    pub touchdown_vh_mps: Option<f64>,
    /// [deg] canopy angle of attack at touchdown.
    pub touchdown_alpha_deg: Option<f64>,
    /// [deg] latitude of the touchdown point.
    pub touchdown_latitude_deg: Option<f64>,
    /// [deg] longitude of the touchdown point.
    pub touchdown_longitude_deg: Option<f64>,
    /// [deg] mean canopy angle of attack after the first 500 s (sampled every fsw tick).
    pub alpha_mean_deg: Option<f64>,
    /// [deg] mean payload pitch angle after the first 500 s (sampled every fsw tick).
    pub payload_pitch_mean_deg: Option<f64>,
    /// [m] largest |East| excursion of C during the flight.
    pub max_abs_east_m: f64,
    /// [deg] largest |roll| of canopy or payload during the flight.
    pub max_abs_roll_deg: f64,
    /// [deg] largest |yaw| of canopy or payload during the flight.
    pub max_abs_yaw_deg: f64,
    /// [deg] largest |sideslip| of the canopy during the flight.
    pub max_abs_sideslip_deg: f64,
    /// Frames sent plant → fsw.
    pub frames_to_fsw: u64,
    /// Frames sent fsw → plant.
    pub frames_from_fsw: u64,
    /// Messages the fsw rejected (from its telemetry).
    pub fsw_messages_rejected: u32,
    /// [s] simulated time at the end of the run.
    pub sim_time_s: f64,
    /// [s] wall-clock time of the run (not stored in the log: logs are bit-identical).
    pub wall_time_s: f64,
}

impl Summary {
    /// Key/value pairs for the log's summary record: every field except `wall_time_s`, so
    /// that the same scenario and seed give a bit-identical log.
    #[must_use]
    pub fn log_entries(&self) -> Vec<(String, String)> {
        let value = serde_json::to_value(self).unwrap_or(serde_json::Value::Null);
        let mut out = Vec::new();
        if let serde_json::Value::Object(map) = value {
            for (k, v) in map {
                if k != "wall_time_s" {
                    out.push((k, v.to_string()));
                }
            }
        }
        out.sort();
        out
    }
}

/// Running statistics collected once per fsw tick.
#[derive(Debug, Clone, Default)]
pub struct Accumulator {
    alpha_sum: f64,
    pitch_sum: f64,
    samples_after_settle: u64,
    max_abs_east_m: f64,
    max_abs_roll_deg: f64,
    max_abs_yaw_deg: f64,
    max_abs_beta_deg: f64,
}

/// [s] samples before this time are left out of the means (the release transient).
pub const SETTLE_TIME_S: f64 = 500.0;

impl Accumulator {
    /// Take one truth sample.
    pub fn add(&mut self, truth: &plant::Truth) {
        if truth.time_s >= SETTLE_TIME_S {
            self.alpha_sum += truth.alpha_deg;
            self.pitch_sum += truth.euler_payload_deg[1];
            self.samples_after_settle += 1;
        }
        self.max_abs_east_m = self.max_abs_east_m.max(truth.position_ned_m[1].abs());
        let roll = truth.euler_canopy_deg[0].abs().max(truth.euler_payload_deg[0].abs());
        let yaw = truth.euler_canopy_deg[2].abs().max(truth.euler_payload_deg[2].abs());
        self.max_abs_roll_deg = self.max_abs_roll_deg.max(roll);
        self.max_abs_yaw_deg = self.max_abs_yaw_deg.max(yaw);
        self.max_abs_beta_deg = self.max_abs_beta_deg.max(truth.beta_deg.abs());
    }

    /// [deg] largest |β|.
    #[must_use]
    pub fn max_abs_beta_deg(&self) -> f64 {
        self.max_abs_beta_deg
    }

    /// [deg] mean α after settling.
    #[must_use]
    pub fn alpha_mean_deg(&self) -> Option<f64> {
        (self.samples_after_settle > 0).then(|| self.alpha_sum / self.samples_after_settle as f64)
    }

    /// [deg] mean payload pitch after settling.
    #[must_use]
    pub fn payload_pitch_mean_deg(&self) -> Option<f64> {
        (self.samples_after_settle > 0).then(|| self.pitch_sum / self.samples_after_settle as f64)
    }

    /// Largest |East|, |roll|, |yaw|.
    #[must_use]
    pub fn extremes(&self) -> (f64, f64, f64) {
        (self.max_abs_east_m, self.max_abs_roll_deg, self.max_abs_yaw_deg)
    }
}
