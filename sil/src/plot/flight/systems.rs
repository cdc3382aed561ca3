//! The flight's motor, payload and estimator figures: line tension, supply power, camera
//! pointing, wind, density.

use super::Flight;
use crate::plot::figure::{figure, skip, Band, Line, Panel, Planned, BLUE, ORANGE};

impl Flight<'_> {
    /// Why the motor figures do not apply, if they do not.
    fn motors_absent(&self, values: impl Fn(&plant::Truth) -> [f64; 2]) -> Option<String> {
        if self.ideal_actuators == Some(true) {
            return Some(
                "the plant flew ideal actuators (plant.actuators.ideal_actuators = true): no motors, no line tension, voltage or power"
                    .to_owned(),
            );
        }
        let finite = self.d.truth.iter().flat_map(values).any(f64::is_finite);
        if !finite {
            return Some("every sample is NaN".to_owned());
        }
        None
    }

    pub(super) fn line_tension(&self) -> Planned {
        const TITLE: &str = "Line tension";
        if let Some(r) = self.motors_absent(|t| t.line_tension_n) {
            return skip("line_tension", TITLE, r);
        }
        let panel = Panel::new("Left and right line tension", "Time [s]", "T [N]")
            .line(Line::series("left", BLUE, self.truth_series(|t| t.line_tension_n[0])))
            .line(Line::series(
                "right",
                ORANGE,
                self.truth_series(|t| t.line_tension_n[1]),
            ));
        figure(
            "line_tension",
            &self.title(TITLE),
            format!(
                "Tension of the left and right actuation line, truth at 10 Hz (thesis Fig. 11.7, 11.11, 11.15). {}.",
                self.tag
            ),
            vec![panel],
        )
    }

    pub(super) fn supply_power(&self) -> Planned {
        const TITLE: &str = "Supply voltage and line power";
        if let Some(r) = self.motors_absent(|t| t.supply_voltage_v) {
            return skip("supply_power", TITLE, r);
        }
        let v = Panel::new("Left and right supply voltage", "Time [s]", "e_a [V]")
            .line(Line::series("left", BLUE, self.truth_series(|t| t.supply_voltage_v[0])))
            .line(Line::series(
                "right",
                ORANGE,
                self.truth_series(|t| t.supply_voltage_v[1]),
            ));
        let p = Panel::new("Left and right line power", "Time [s]", "P [W]")
            .line(Line::series("left", BLUE, self.truth_series(|t| t.line_power_w[0])))
            .line(Line::series("right", ORANGE, self.truth_series(|t| t.line_power_w[1])));
        figure(
            "supply_power",
            &self.title(TITLE),
            format!(
                "Supply voltage applied to the left and right motor (after the driver's limit) and line power T·R_m·ω of each pulley, truth at 10 Hz (thesis Fig. 11.8, 11.9, 11.12, 11.13, 11.16). {}.",
                self.tag
            ),
            vec![v, p],
        )
    }

    pub(super) fn camera_pointing(&self) -> Planned {
        let x = Line::series("α_x (North)", BLUE, self.truth_series(|t| t.camera_alpha_x_rad * 1e3));
        let y = Line::series("α_y (East)", ORANGE, self.truth_series(|t| t.camera_alpha_y_rad * 1e3));
        if x.is_empty() && y.is_empty() {
            return skip(
                "camera_pointing",
                "Camera pointing",
                "every camera pointing sample is NaN",
            );
        }
        let panel = Panel::new("Camera pointing", "Time [s]", "pointing angle [mrad]")
            .line(x)
            .line(y);
        figure(
            "camera_pointing",
            &self.title("Camera pointing"),
            format!(
                "Camera pointing angles α_x (12.32, > 0 North) and α_y (12.33, > 0 East) relative to the reference payload attitude, in mrad, truth at 10 Hz (thesis Fig. 12.4, 12.6, 12.9). {}.",
                self.tag
            ),
            vec![panel],
        )
    }

    pub(super) fn wind(&self) -> Planned {
        const NAME: &str = "wind";
        const TITLE: &str = "Wind: real and estimated";
        let atm = &self.d.atmosphere;
        if atm.is_empty() {
            return skip(NAME, TITLE, "the log holds no atmosphere telemetry");
        }
        if !atm
            .iter()
            .any(|a| a.wind_filtered_ned_mps.iter().any(|w| w.is_finite()))
        {
            return skip(
                NAME,
                TITLE,
                "the wind estimator is off: every wind estimate of the atmosphere telemetry is NaN",
            );
        }
        let has_sigma = atm.iter().any(|a| a.wind_predicted_error_mps.is_finite());
        let axes = [
            ("Longitudinal wind velocity", "w_N [m/s]"),
            ("Lateral wind velocity", "w_E [m/s]"),
            ("Vertical wind velocity", "w_D [m/s]"),
        ];
        let panels = axes
            .iter()
            .enumerate()
            .map(|(k, (title, unit))| {
                let est = atm
                    .iter()
                    .map(|a| (a.header.time_s(), f64::from(a.wind_filtered_ned_mps[k])));
                let band = atm.iter().map(|a| {
                    let w = f64::from(a.wind_filtered_ned_mps[k]);
                    let s = f64::from(a.wind_predicted_error_mps);
                    (a.header.time_s(), w - s, w + s)
                });
                Panel::new(title, "Time [s]", unit)
                    .band(Band::vertical("estimate ± predicted 1-σ error", BLUE, band))
                    .line(Line::series("estimated (filtered, 13.35)", BLUE, est).wide())
                    .line(Line::series("real (truth)", ORANGE, self.truth_series(|t| t.wind_ned_mps[k])).thin_stroke())
            })
            .collect();
        figure(
            NAME,
            &self.title(TITLE),
            format!(
                "Real wind at C (truth, 10 Hz) and the on-board estimate after the 13.35 low-pass (atmosphere telemetry, 10 Hz), per NED axis (thesis Fig. 13.1–13.3, 13.5–13.7). {}. {}.",
                if has_sigma {
                    "Band: estimate ± the predicted 1-σ error of 13.14 (its norm over the axes, so wider than the per-axis σ); the truth should lie in it most of the time"
                } else {
                    "No band: the predicted error is NaN in every message"
                },
                self.tag
            ),
            panels,
        )
    }

    pub(super) fn density(&self) -> Planned {
        const NAME: &str = "density";
        const TITLE: &str = "Density: real and estimated";
        let atm = &self.d.atmosphere;
        if atm.is_empty() {
            return skip(NAME, TITLE, "the log holds no atmosphere telemetry");
        }
        if !atm.iter().any(|a| a.density_est_kg_m3.is_finite()) {
            return skip(
                NAME,
                TITLE,
                "the density estimator is off: every density estimate of the atmosphere telemetry is NaN",
            );
        }
        // (time, altitude, true density, estimate, σ) at the telemetry samples that have a truth sample.
        let joined: Vec<(f64, f64, f64, f64, f64)> = atm
            .iter()
            .filter_map(|a| {
                let t = self.truth_at(a.header.time_us)?;
                Some((
                    t.time_s,
                    t.altitude_m,
                    t.density_kg_m3,
                    f64::from(a.density_est_kg_m3),
                    f64::from(a.density_sigma_kg_m3),
                ))
            })
            .collect();
        let profile = Panel::new("Density estimation", "ρ [kg/m³]", "h [m]")
            .band(Band::horizontal(
                "estimate ± 1-σ",
                BLUE,
                joined.iter().map(|&(_, h, _, e, s)| (h, e - s, e + s)),
            ))
            .line(Line::path(
                "estimated (EKF)",
                BLUE,
                joined.iter().map(|&(_, h, _, e, _)| (e, h)).collect(),
            ))
            .line(Line::path(
                "real (truth)",
                ORANGE,
                self.d.truth.iter().map(|t| (t.density_kg_m3, t.altitude_m)).collect(),
            ));
        let pct = |x: f64, rho: f64| 100.0 * x / rho;
        let error = Panel::new("Density estimation percentage error", "Time [s]", "e [%]")
            .band(Band::vertical(
                "± 1-σ / ρ",
                BLUE,
                joined.iter().map(|&(t, _, r, _, s)| (t, -pct(s, r), pct(s, r))),
            ))
            .line(Line::series(
                "100 (ρ_est − ρ) / ρ",
                BLUE,
                joined.iter().map(|&(t, _, r, e, _)| (t, pct(e - r, r))),
            ));
        figure(
            NAME,
            &self.title(TITLE),
            format!(
                "Real density (truth) and the EKF estimate (13.36–13.55) vs altitude, band: estimate ± its 1-σ (thesis Fig. 13.13); percentage error of the estimate vs time with ± 1-σ/ρ (Fig. 13.14); atmosphere telemetry at 10 Hz joined to the truth sample of the same tick. {}.",
                self.tag
            ),
            vec![profile, error],
        )
    }
}
