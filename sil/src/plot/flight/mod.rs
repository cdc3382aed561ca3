//! The figures of one recorded flight.

mod camera;
mod landing;
mod systems;
mod track;

use std::path::Path;

use super::backend::ensure_font;
use super::draw::draw_all;
use super::figure::Pt;
use super::{PlotError, PlotReport, TrackEnd, TrackEndKind};
use crate::fold::EndRecord;
use crate::outputs::Inputs;
use crate::review::{load_flight, FlightData};
use crate::scenario::{self, ScenarioOrigin};

/// Draw the figures of the flight recorded in `log` into `out_dir` (created if missing),
/// each as `NAME.png` and `NAME.svg`: `ground_track`, `landing_ground_track` (guidance
/// mode `landing_site` only), `trajectory_3d`,
/// `altitude_velocity`, `alpha_beta`, `heading`, `delta_a`, `line_tension`,
/// `supply_power`, `camera_pointing`, `target_camera` (the payload camera's image-plane
/// track of the target and the fix-bias estimate; `[plant.target_camera]` only), `wind`,
/// `density`. A figure whose data the flight
/// does not have is listed in [`PlotReport::skipped`] instead.
pub fn plot_log(log: &Path, out_dir: &Path) -> Result<PlotReport, PlotError> {
    let mut inputs = Inputs::new();
    inputs.add("the log", log);
    let font = ensure_font()?;
    let data = load_flight(log)?;
    if data.truth.is_empty() {
        return Err(PlotError::NoData {
            path: log.to_owned(),
            reason: "the log holds no truth sample".to_owned(),
        });
    }
    let flight = Flight::new(log, &data);
    let (track, end) = flight.ground_track();
    let planned = vec![
        track,
        flight.landing_ground_track(),
        flight.trajectory_3d(),
        flight.altitude_velocity(),
        flight.alpha_beta(),
        flight.heading(),
        flight.delta_a(),
        flight.line_tension(),
        flight.supply_power(),
        flight.camera_pointing(),
        flight.target_camera(),
        flight.wind(),
        flight.density(),
    ];
    let (figures, skipped) = draw_all(planned, font, out_dir, &inputs)?;
    Ok(PlotReport {
        source: log.to_owned(),
        out_dir: out_dir.to_owned(),
        scenario: data.meta.scenario_name.clone(),
        figures,
        skipped,
        ground_track_end: Some(end),
        damage: data.damage.as_ref().map(ToString::to_string),
        font: font.path.clone(),
    })
}

/// A decoded flight with what the figures share.
struct Flight<'a> {
    d: &'a FlightData,
    /// Truth times in µs (tick grid), for joining 10 Hz telemetry to truth.
    truth_us: Vec<u64>,
    /// The plant flew ideal actuators (no motors), per the recorded scenario.
    ideal_actuators: Option<bool>,
    /// Scenario name and seed, for captions.
    tag: String,
}

impl<'a> Flight<'a> {
    fn new(log: &Path, d: &'a FlightData) -> Self {
        let ideal_actuators = scenario::parse(&d.meta.scenario_source, ScenarioOrigin::File(log.to_owned()))
            .ok()
            .map(|s| s.scenario.plant.actuators.ideal_actuators);
        Self {
            d,
            truth_us: d.truth.iter().map(|t| (t.time_s * 1e6).round() as u64).collect(),
            ideal_actuators,
            tag: format!("scenario {}, seed {}", d.meta.scenario_name, d.meta.seed),
        }
    }

    fn title(&self, what: &str) -> String {
        format!("{what} — {}", self.d.meta.scenario_name)
    }

    /// The truth sample at `time_us`, if one was logged then.
    fn truth_at(&self, time_us: u64) -> Option<&plant::Truth> {
        self.truth_us
            .binary_search(&time_us)
            .ok()
            .and_then(|i| self.d.truth.get(i))
    }

    fn truth_series<'b>(&'b self, f: impl Fn(&plant::Truth) -> f64 + 'b) -> impl Iterator<Item = Pt> + 'b {
        self.d.truth.iter().map(move |t| (t.time_s, f(t)))
    }

    /// The last point of the ground track and where it comes from.
    fn end_point(&self) -> (TrackEnd, f64) {
        let last = self.d.truth.last();
        match &self.d.end {
            Some(EndRecord {
                touchdown: Some(td), ..
            }) => (
                TrackEnd {
                    north_m: td.position_ned_m[0],
                    east_m: td.position_ned_m[1],
                    time_s: td.time_s,
                    kind: TrackEndKind::Touchdown,
                },
                0.0,
            ),
            Some(e) => (
                TrackEnd {
                    north_m: e.final_truth.position_ned_m[0],
                    east_m: e.final_truth.position_ned_m[1],
                    time_s: e.final_truth.time_s,
                    kind: TrackEndKind::EndOfFlight,
                },
                e.final_truth.altitude_m,
            ),
            None => (
                TrackEnd {
                    north_m: last.map_or(f64::NAN, |t| t.position_ned_m[0]),
                    east_m: last.map_or(f64::NAN, |t| t.position_ned_m[1]),
                    time_s: last.map_or(f64::NAN, |t| t.time_s),
                    kind: TrackEndKind::LastTruthSample,
                },
                last.map_or(f64::NAN, |t| t.altitude_m),
            ),
        }
    }

    fn end_short(end: &TrackEnd) -> &'static str {
        match end.kind {
            TrackEndKind::Touchdown => "touchdown",
            TrackEndKind::EndOfFlight => "end of flight",
            TrackEndKind::LastTruthSample => "last sample",
        }
    }

    fn end_label(end: &TrackEnd) -> String {
        format!(
            "{} (N {:.1} m, E {:.1} m)",
            Self::end_short(end),
            end.north_m,
            end.east_m
        )
    }

    /// Truth positions (North, East, altitude), then the end point if it is not the last sample.
    fn track_points(&self) -> (Vec<(f64, f64, f64)>, TrackEnd) {
        let (end, end_alt) = self.end_point();
        let mut pts: Vec<(f64, f64, f64)> = self
            .d
            .truth
            .iter()
            .map(|t| (t.position_ned_m[0], t.position_ned_m[1], t.altitude_m))
            .collect();
        if end.kind != TrackEndKind::LastTruthSample {
            pts.push((end.north_m, end.east_m, end_alt));
        }
        (pts, end)
    }
}
