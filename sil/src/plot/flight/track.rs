//! The flight's path and control figures: ground track, 3D trajectory, altitude and
//! velocity, α and β, heading, δa.

use super::Flight;
use crate::plot::figure::{
    figure, skip, Body, FigureSpec, Line, Panel, Planned, Trajectory3d, BLUE, GOLD, GREEN, ORANGE, PURPLE,
};
use crate::plot::sampling::stride;
use crate::plot::{TrackEnd, TrackEndKind, MAX_POINTS_PER_LINE};
use crate::summary::wrap_deg;

impl Flight<'_> {
    pub(super) fn ground_track(&self) -> (Planned, TrackEnd) {
        let (pts, end) = self.track_points();
        let start = pts.first().map_or((f64::NAN, f64::NAN), |p| (p.0, p.1));
        let end_note = match end.kind {
            TrackEndKind::Touchdown => format!("the touchdown point at t = {:.1} s (end record)", end.time_s),
            TrackEndKind::EndOfFlight => format!(
                "the end of the flight at t = {:.1} s: no touchdown within the time limit",
                end.time_s
            ),
            TrackEndKind::LastTruthSample => format!(
                "the last truth sample at t = {:.1} s: the log has no end record (cut short)",
                end.time_s
            ),
        };
        let mut path = Line::path("ground track of C", BLUE, pts.iter().map(|p| (p.0, p.1)).collect());
        // The marked end point is exactly the last point drawn.
        if let Some(seg) = path.segments.last_mut() {
            if seg.last() != Some(&(end.north_m, end.east_m)) && end.north_m.is_finite() && end.east_m.is_finite() {
                seg.push((end.north_m, end.east_m));
            }
        }
        let panel = Panel::new("2D descending trajectory", "North [m]", "East [m]")
            .line(path)
            .marker("release", "release".to_owned(), GREEN, start)
            .marker(
                Self::end_short(&end),
                Self::end_label(&end),
                ORANGE,
                (end.north_m, end.east_m),
            );
        let caption = format!(
            "Ground track of the joint C, NED position relative to the release point (North along x, East along y, as in thesis Fig. 10.3), {} truth samples at 10 Hz; marked: the release and {end_note}. {}.",
            self.d.truth.len(),
            self.tag
        );
        (
            figure("ground_track", &self.title("Ground track"), caption, vec![panel]),
            end,
        )
    }

    pub(super) fn trajectory_3d(&self) -> Planned {
        let (pts, end) = self.track_points();
        let pts: Vec<(f64, f64, f64)> = pts
            .into_iter()
            .filter(|p| p.0.is_finite() && p.1.is_finite() && p.2.is_finite())
            .collect();
        if pts.len() < 2 {
            return skip(
                "trajectory_3d",
                "3D trajectory",
                "fewer than two finite truth positions",
            );
        }
        let caption = format!(
            "3D trajectory of C (North, East, altitude; thesis Fig. 9.2, 10.2) with its ground projection; marked: the release and the {} point. {}.",
            match end.kind {
                TrackEndKind::Touchdown => "touchdown",
                TrackEndKind::EndOfFlight => "end-of-flight",
                TrackEndKind::LastTruthSample => "last",
            },
            self.tag
        );
        Ok(FigureSpec {
            name: "trajectory_3d",
            title: self.title("3D trajectory"),
            caption,
            body: Body::Trajectory(Trajectory3d {
                path: stride(&pts, MAX_POINTS_PER_LINE),
                end_label: Self::end_label(&end),
            }),
        })
    }

    pub(super) fn altitude_velocity(&self) -> Planned {
        let alt = Panel::new("Altitude", "Time [s]", "h [m]").line(Line::series(
            "altitude of C",
            BLUE,
            self.truth_series(|t| t.altitude_m),
        ));
        let hor = Panel::new("Horizontal velocity", "Time [s]", "velocity [m/s]")
            .line(Line::series(
                "ground speed |v_h|",
                BLUE,
                self.truth_series(|t| t.velocity_ned_mps[0].hypot(t.velocity_ned_mps[1])),
            ))
            .line(Line::series("v_N", ORANGE, self.truth_series(|t| t.velocity_ned_mps[0])).thin_stroke())
            .line(Line::series("v_E", GOLD, self.truth_series(|t| t.velocity_ned_mps[1])).thin_stroke());
        let ver = Panel::new("Vertical velocity", "Time [s]", "v_D [m/s]").line(Line::series(
            "v_D (positive down)",
            BLUE,
            self.truth_series(|t| t.velocity_ned_mps[2]),
        ));
        if alt.lines.is_empty() {
            return skip(
                "altitude_velocity",
                "Altitude and velocities",
                "every altitude sample is NaN",
            );
        }
        figure(
            "altitude_velocity",
            &self.title("Altitude and velocities"),
            format!(
                "Altitude of C and its NED ground velocity vs time, truth at 10 Hz (thesis Fig. 9.5, 9.6, 10.6, 10.7). {}.",
                self.tag
            ),
            vec![alt, hor, ver],
        )
    }

    pub(super) fn alpha_beta(&self) -> Planned {
        let a = Panel::new("Angle of attack", "Time [s]", "α [deg]").line(Line::series(
            "α",
            BLUE,
            self.truth_series(|t| t.alpha_deg),
        ));
        let b = Panel::new("Angle of sideslip", "Time [s]", "β [deg]").line(Line::series(
            "β",
            BLUE,
            self.truth_series(|t| t.beta_deg),
        ));
        if a.lines.is_empty() && b.lines.is_empty() {
            return skip(
                "alpha_beta",
                "Angle of attack and sideslip",
                "every α and β sample is NaN",
            );
        }
        figure(
            "alpha_beta",
            &self.title("Angle of attack and sideslip"),
            format!(
                "Canopy angle of attack α and sideslip β vs time, truth at 10 Hz (thesis Fig. 9.3, 9.4, 10.4, 10.5). {}.",
                self.tag
            ),
            vec![a, b],
        )
    }

    pub(super) fn heading(&self) -> Planned {
        const NAME: &str = "heading";
        const TITLE: &str = "Heading commanded vs actual";
        let tel = &self.d.telemetry;
        if tel.is_empty() {
            return skip(NAME, TITLE, "the log holds no fsw telemetry");
        }
        if !tel.iter().any(|t| t.heading_cmd_rad.is_finite()) {
            return skip(
                NAME,
                TITLE,
                "no heading command: the guidance of this scenario has no heading law (heading_cmd_rad is NaN in every telemetry message)",
            );
        }
        let cmd = Line::angle(
            "ψ_c commanded",
            ORANGE,
            tel.iter()
                .map(|t| (t.header.time_s(), f64::from(t.heading_cmd_rad).to_degrees())),
        )
        .dashed();
        let actual = Line::angle("ψ canopy (truth)", BLUE, self.truth_series(|t| t.euler_canopy_deg[2]));
        // Tracking error at the truth samples: the command of the same tick.
        let err = self.d.truth.iter().zip(&self.truth_us).map(|(t, &us)| {
            let c = tel
                .binary_search_by_key(&us, |m| m.header.time_us)
                .ok()
                .and_then(|i| tel.get(i))
                .map_or(f64::NAN, |m| f64::from(m.heading_cmd_rad).to_degrees());
            (t.time_s, wrap_deg(c - t.euler_canopy_deg[2]))
        });
        let p1 = Panel::new("Canopy heading", "Time [s]", "ψ [deg]")
            .line(actual)
            .line(cmd);
        let p2 = Panel::new("Heading tracking error", "Time [s]", "ψ_c − ψ [deg]").line(Line::angle(
            "ψ_c − ψ (wrapped to ±180°)",
            PURPLE,
            err,
        ));
        figure(
            NAME,
            &self.title(TITLE),
            format!(
                "Commanded canopy heading ψ_c (fsw telemetry, 100 Hz) and actual canopy heading ψ (truth, 10 Hz), in degrees as recorded (lines broken at ±180° wraps), and the tracking error ψ_c − ψ at the truth samples (thesis Fig. 10.12, 10.13). {}.",
                self.tag
            ),
            vec![p1, p2],
        )
    }

    pub(super) fn delta_a(&self) -> Planned {
        let tel = &self.d.telemetry;
        let desired = Line::series(
            "δa desired (guidance, before saturation)",
            GOLD,
            tel.iter().map(|t| (t.header.time_s(), f64::from(t.delta_a_desired_m))),
        )
        .dashed();
        let has_desired = !desired.is_empty();
        let commanded = Line::series(
            "δa commanded",
            ORANGE,
            tel.iter().map(|t| (t.header.time_s(), f64::from(t.delta_a_cmd_m))),
        );
        let effective = Line::series("δa effective (truth)", BLUE, self.truth_series(|t| t.delta_a_m));
        if commanded.is_empty() && effective.is_empty() {
            return skip(
                "delta_a",
                "Asymmetric deflection",
                "no δa data: no fsw telemetry and every effective δa is NaN",
            );
        }
        let panel = Panel::new("Asymmetric deflection", "Time [s]", "δa [m]")
            .line(effective)
            .line(commanded)
            .line(desired);
        figure(
            "delta_a",
            &self.title("Asymmetric deflection"),
            format!(
                "Asymmetric deflection δa: {}commanded after saturation (fsw telemetry, 100 Hz) and effective, the deflection that reached the aerodynamics (truth, 10 Hz; 11.24) (thesis Fig. 10.14, 11.6). {}.",
                if has_desired {
                    "desired by the guidance law before saturation (10.14), "
                } else {
                    "(no desired δa: no guidance law active) "
                },
                self.tag
            ),
            vec![panel],
        )
    }
}
