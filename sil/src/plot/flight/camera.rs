//! The payload camera's figure (issue 21, docs/camera.md): where the landing target was
//! seen in the image, and the fix-bias filter's estimate against the true bias.

use super::Flight;
use crate::plot::figure::{figure, skip, Band, Line, Panel, Planned, BLUE, GREEN, GREY, ORANGE, RED};

impl Flight<'_> {
    /// `target_camera`: the image-plane track (u, v) of every detection, and the bias
    /// estimate North and East with its ± 2-σ against the truth's bias.
    pub(super) fn target_camera(&self) -> Planned {
        const NAME: &str = "target_camera";
        const TITLE: &str = "Payload camera: the target in the image and the fix bias";
        let obs = &self.d.target_observations;
        if obs.is_empty() {
            return skip(
                NAME,
                TITLE,
                "the log holds no target observation (no [plant.target_camera])",
            );
        }
        let detections = obs.iter().filter(|o| o.valid && o.in_view).flat_map(|o| {
            o.detections
                .iter()
                .take(usize::from(o.detection_count))
                .map(|d| (f64::from(d.u_px), f64::from(d.v_px)))
        });
        // The image's frame: the widest pixel seen rounded up to a power of two (the
        // observations do not carry the image size).
        let (mut w, mut h) = (0.0f64, 0.0f64);
        let points: Vec<_> = detections.collect();
        for &(u, v) in &points {
            w = w.max(u);
            h = h.max(v);
        }
        let side = |x: f64| 2f64.powf(x.max(1.0).log2().ceil());
        let (w, h) = (side(w), side(h));
        // v grows downwards in the image: plotted as −v so that up is up.
        let image = Panel::new("The target in the image (u right, v down)", "u [px]", "−v [px]")
            .line(Line::path(
                "image border",
                GREY,
                vec![(0.0, 0.0), (w, 0.0), (w, -h), (0.0, -h), (0.0, 0.0)],
            ))
            .scatter(
                "detections (true and false)",
                BLUE,
                points.iter().map(|&(u, v)| (u, -v)),
            );
        let nav = &self.d.camera_nav;
        let mut panels = vec![image];
        if nav.is_empty() {
            return figure(
                NAME,
                &self.title(TITLE),
                format!(
                    "Every detection of the landing target in the image (pixels from the top-left corner, v drawn upwards); the fix-bias filter is off. {}.",
                    self.tag
                ),
                panels,
            );
        }
        let est = |axis: usize| {
            nav.iter().filter(|c| c.updates_accepted > 0).map(move |c| {
                let var = match axis {
                    0 => c.bias_covariance_m2[0],
                    _ => c.bias_covariance_m2[2],
                };
                let t = c.header.time_us as f64 * 1e-6;
                let b = f64::from(c.bias_ne_m[axis]);
                let s2 = 2.0 * f64::from(var).max(0.0).sqrt();
                (t, b, s2)
            })
        };
        // The truth drawn from a minute before the filter's first update: the hours before
        // the target came into view would squeeze the estimate into a corner.
        let t_first_s = est(0).next().map_or(0.0, |(t, _, _)| t - 60.0);
        for (axis, name) in [(0, "North"), (1, "East")] {
            let panel = Panel::new(&format!("Fix bias, {name}"), "Time [s]", "b [m]")
                .band(Band::vertical(
                    "estimate ± 2-σ",
                    BLUE,
                    est(axis).map(|(t, b, s2)| (t, b - s2, b + s2)),
                ))
                .line(Line::series("estimated", BLUE, est(axis).map(|(t, b, _)| (t, b))))
                .line(Line::series(
                    "true (the plant's fix)",
                    ORANGE,
                    self.truth_series(move |t| t.nav_fix_bias_ne_m[axis])
                        .filter(move |&(t, _)| t >= t_first_s),
                ));
            panels.push(panel);
        }
        let nis = Panel::new("Normalised innovation squared of each update", "Time [s]", "NIS")
            .scatter(
                "accepted",
                GREEN,
                nav.iter()
                    .filter(|c| c.accepted > 0 && c.nis.is_finite())
                    .map(|c| (c.header.time_us as f64 * 1e-6, f64::from(c.nis))),
            )
            .scatter(
                "rejected",
                RED,
                nav.iter()
                    .filter(|c| c.accepted == 0 && c.rejected > 0 && c.nis.is_finite())
                    .map(|c| (c.header.time_us as f64 * 1e-6, f64::from(c.nis).min(100.0))),
            );
        panels.push(nis);
        figure(
            NAME,
            &self.title(TITLE),
            format!(
                "Every detection of the landing target in the image (pixels from the top-left corner, v drawn upwards; the border is the widest pixel seen rounded up to a power of two); the fix-bias filter's estimate (/fsw/camera_nav) with ± 2-σ against the plant's true bias, from a minute before the first update; the NIS of each update's first detection (rejected ones above the gate, clipped at 100). {}.",
                self.tag
            ),
            panels,
        )
    }
}
