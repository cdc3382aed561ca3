//! The landing figure of a flight in guidance mode `landing_site`: the ground track
//! coloured by the planner's phase, the target, the aim point when retargeted, the
//! predicted touchdowns and the energy-management pattern.

use interfaces::{LandingPhase, LandingTelemetry};
use plotters::style::RGBColor;

use super::Flight;
use crate::plot::figure::{
    figure, skip, Line, Panel, Planned, Pt, BLUE, CYAN, DARK, GOLD, GREEN, GREY, ORANGE, PURPLE, RED,
};

/// \[s\] one predicted touchdown is drawn per this period.
pub const PREDICTION_MARK_PERIOD_S: f64 = 60.0;

/// Name of the figure.
pub const LANDING_FIGURE: &str = "landing_ground_track";

fn phase_slot(p: Option<LandingPhase>) -> usize {
    match p {
        None => 0,
        Some(LandingPhase::Homing) => 1,
        Some(LandingPhase::EnergyManagement) => 2,
        Some(LandingPhase::Final) => 3,
    }
}

fn ne(p: [f32; 2]) -> Pt {
    (f64::from(p[0]), f64::from(p[1]))
}

/// Label and colour of the track before the first landing message and in each phase.
const PHASE_COLOURS: [(&str, RGBColor); 4] = [
    ("before the first landing message", GREY),
    ("homing", BLUE),
    ("energy management", PURPLE),
    ("final approach", ORANGE),
];

/// A [North, East] rectangle of a panel.
struct Window {
    north: std::ops::Range<f64>,
    east: std::ops::Range<f64>,
}

impl Window {
    /// The finite extent of `points`, padded by `pad` of its larger span on every side.
    fn around(points: impl IntoIterator<Item = Pt>, pad: f64) -> Self {
        let (mut n, mut e) = ((f64::INFINITY, f64::NEG_INFINITY), (f64::INFINITY, f64::NEG_INFINITY));
        for (pn, pe) in points {
            if pn.is_finite() && pe.is_finite() {
                n = (n.0.min(pn), n.1.max(pn));
                e = (e.0.min(pe), e.1.max(pe));
            }
        }
        if n.0 > n.1 {
            return Self {
                north: 0.0..0.0,
                east: 0.0..0.0,
            };
        }
        let m = pad * (n.1 - n.0).max(e.1 - e.0).max(1.0);
        Self {
            north: (n.0 - m)..(n.1 + m),
            east: (e.0 - m)..(e.1 + m),
        }
    }

    fn holds(&self, p: Pt) -> bool {
        p.0 >= self.north.start && p.0 <= self.north.end && p.1 >= self.east.start && p.1 <= self.east.end
    }

    /// The points outside replaced by NaN (the line breaks there).
    fn clip(&self, seg: Vec<Pt>) -> Vec<Pt> {
        seg.into_iter()
            .map(|p| if self.holds(p) { p } else { (f64::NAN, f64::NAN) })
            .collect()
    }
}

/// The truth track split into runs of one phase (the phase of the latest landing message
/// at or before each sample; slot 0: before the first one), each run starting at the
/// last point of the one before so that the track stays connected.
fn phase_runs(truth: &[(u64, Pt)], landing: &[LandingTelemetry]) -> [Vec<Vec<Pt>>; 4] {
    let mut runs: [Vec<Vec<Pt>>; 4] = Default::default();
    let mut k = 0;
    let mut current: Option<usize> = None;
    let mut prev: Option<Pt> = None;
    for &(us, p) in truth {
        while landing.get(k).is_some_and(|m| m.header.time_us <= us) {
            k += 1;
        }
        let slot = phase_slot(k.checked_sub(1).and_then(|i| landing.get(i)).map(|m| m.phase));
        if current != Some(slot) {
            runs[slot].push(prev.into_iter().collect());
            current = Some(slot);
        }
        if let Some(run) = runs[slot].last_mut() {
            run.push(p);
        }
        prev = Some(p);
    }
    runs
}

/// The predicted touchdowns to mark: the first valid one at or after each multiple of
/// [`PREDICTION_MARK_PERIOD_S`].
fn prediction_marks(landing: &[LandingTelemetry]) -> Vec<Pt> {
    let mut out = Vec::new();
    let mut next_s = f64::NEG_INFINITY;
    for m in landing {
        let t = m.header.time_us as f64 / 1e6;
        let p = ne(m.predicted_touchdown_ne_m);
        if t >= next_s && p.0.is_finite() && p.1.is_finite() {
            out.push(p);
            next_s = ((t / PREDICTION_MARK_PERIOD_S).floor() + 1.0) * PREDICTION_MARK_PERIOD_S;
        }
    }
    out
}

impl Flight<'_> {
    pub(super) fn landing_ground_track(&self) -> Planned {
        const TITLE: &str = "Landing at the chosen site";
        let landing = &self.d.landing;
        let Some(last) = landing.last() else {
            return skip(
                LANDING_FIGURE,
                TITLE,
                "no landing telemetry (/fsw/landing): the fsw was not in guidance mode landing_site",
            );
        };
        let (pts, end) = self.track_points();
        let mut truth: Vec<(u64, Pt)> = self
            .truth_us
            .iter()
            .zip(&self.d.truth)
            .map(|(&us, t)| (us, (t.position_ned_m[0], t.position_ned_m[1])))
            .collect();
        // The end point (touchdown), in the phase of the last sample.
        if pts.len() > truth.len() {
            if let Some(&(us, _)) = truth.last() {
                truth.push((us, (end.north_m, end.east_m)));
            }
        }
        let target = ne(last.target_ne_m);
        let aim = ne(last.aim_point_ne_m);
        let start = truth.first().map_or((f64::NAN, f64::NAN), |p| p.1);
        let radius = f64::from(last.pattern_radius_m);
        let centre = ne(last.pattern_center_ne_m);
        let has_pattern = radius.is_finite() && radius > 0.0 && centre.0.is_finite() && centre.1.is_finite();
        let marks = prediction_marks(landing);
        let whole = Window::around(truth.iter().map(|p| p.1).chain([target]), 0.25);
        // Near the target: the pattern, the aim point and the touchdown, at least 1 km.
        let dist = |p: Pt| (p.0 - target.0).hypot(p.1 - target.1);
        let mut reach = vec![dist(aim), dist((end.north_m, end.east_m))];
        if has_pattern {
            reach.push(dist(centre) + radius);
        }
        let half_m = reach
            .into_iter()
            .filter(|d| d.is_finite())
            .fold(1000.0_f64, |h, d| h.max(1.2 * d));
        let near = Window {
            north: (target.0 - half_m)..(target.0 + half_m),
            east: (target.1 - half_m)..(target.1 + half_m),
        };
        let panel = |title: String, w: &Window| {
            let mut panel = Panel::new(&title, "North [m]", "East [m]");
            let runs = phase_runs(&truth, landing);
            for (run, (label, colour)) in runs.into_iter().zip(PHASE_COLOURS) {
                let clipped = run.into_iter().map(|seg| w.clip(seg)).collect();
                panel = panel.line(Line::path_segments(label, colour, clipped));
            }
            if has_pattern {
                let circle = Line::circle("energy-management pattern (last plan)", GREY, centre, radius);
                let clipped = circle.segments.iter().map(|seg| w.clip(seg.clone())).collect();
                panel = panel.line(Line::path_segments(&circle.label, GREY, clipped).dashed());
            }
            let inside: Vec<Pt> = marks.iter().copied().filter(|&p| w.holds(p)).collect();
            panel = panel.scatter(
                &format!("predicted touchdown (one per {PREDICTION_MARK_PERIOD_S:.0} s)"),
                CYAN,
                inside,
            );
            let keep = |p: Pt| if w.holds(p) { p } else { (f64::NAN, f64::NAN) };
            panel = panel
                .marker("release", "release".to_owned(), GREEN, keep(start))
                .marker(
                    "target",
                    format!("target (N {:.1} m, E {:.1} m)", target.0, target.1),
                    DARK,
                    keep(target),
                );
            if last.retargeted {
                panel = panel.marker(
                    "aim point",
                    format!("aim point, retargeted (N {:.1} m, E {:.1} m)", aim.0, aim.1),
                    GOLD,
                    keep(aim),
                );
            }
            panel.marker(
                Self::end_short(&end),
                Self::end_label(&end),
                RED,
                keep((end.north_m, end.east_m)),
            )
        };
        let outside = marks.iter().filter(|&&p| !whole.holds(p)).count();
        let panels = vec![
            panel("Ground track by landing phase".to_owned(), &whole),
            panel(format!("Near the target (±{:.0} m)", half_m), &near),
        ];
        let s = &self.d.summary.landing;
        let miss = match (s.miss_distance_m, s.miss_along_track_m, s.miss_cross_track_m) {
            (Some(d), Some(a), Some(c)) => {
                format!("miss {d:.1} m ({a:.1} m along the approach heading, {c:.1} m right of it)")
            }
            (Some(d), _, _) => format!("miss {d:.1} m"),
            _ => "no touchdown: no miss".to_owned(),
        };
        let caption = format!(
            "Truth ground track of C (North along x, East along y), coloured by the phase of the latest landing message (/fsw/landing, 10 Hz), whole and near the target; the target{}, {} predicted touchdowns of the planner (straight glide on the last plan's heading; {outside} of them fall outside the first panel and are not drawn){}; {miss}. {}.",
            if last.retargeted {
                " and the aim point of the retargeted landing"
            } else {
                ""
            },
            marks.len(),
            if has_pattern {
                ", the energy-management pattern of the last plan (dashed)"
            } else {
                ""
            },
            self.tag
        );
        figure(LANDING_FIGURE, &self.title(TITLE), caption, panels)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn msg(time_s: f64, phase: LandingPhase, predicted: [f32; 2]) -> LandingTelemetry {
        LandingTelemetry {
            header: interfaces::Header {
                seq: 0,
                time_us: (time_s * 1e6).round() as u64,
            },
            phase,
            predicted_touchdown_ne_m: predicted,
            ..Default::default()
        }
    }

    #[test]
    fn the_track_splits_at_phase_changes_and_stays_connected() {
        let landing = [
            msg(1.0, LandingPhase::Homing, [0.0; 2]),
            msg(3.0, LandingPhase::Final, [0.0; 2]),
        ];
        let truth: Vec<(u64, Pt)> = (0..5u64).map(|k| (k * 1_000_000, (k as f64, 0.0))).collect();
        let runs = phase_runs(&truth, &landing);
        assert_eq!(runs[0], vec![vec![(0.0, 0.0)]]);
        assert_eq!(runs[1], vec![vec![(0.0, 0.0), (1.0, 0.0), (2.0, 0.0)]]);
        assert!(runs[2].is_empty());
        assert_eq!(runs[3], vec![vec![(2.0, 0.0), (3.0, 0.0), (4.0, 0.0)]]);
    }

    #[test]
    fn one_prediction_is_marked_per_minute() {
        let landing: Vec<LandingTelemetry> = (0..1500u32)
            .map(|k| {
                let t = f64::from(k) * 0.1;
                // No plan before 10 s.
                let p = if t < 10.0 { [f32::NAN; 2] } else { [t as f32, 0.0] };
                msg(t, LandingPhase::Homing, p)
            })
            .collect();
        let marks = prediction_marks(&landing);
        let firsts: Vec<f64> = marks.iter().map(|p| (p.0 * 10.0).round() / 10.0).collect();
        assert_eq!(firsts, vec![10.0, 60.0, 120.0]);
    }
}
