//! The figure description, backend independent: layout, colours, lines, bands, markers,
//! panels, and the figures planned from them.

use plotters::prelude::*;

use super::sampling::{split_finite, stride, thin};
use super::{SkippedFigure, MAX_POINTS_PER_LINE};

/// \[px\] figure width.
pub(super) const WIDTH: u32 = 1200;
/// \[px\] height of one panel of a figure.
pub(super) const PANEL_HEIGHT: u32 = 380;
/// \[px\] height of the figure title.
pub(super) const TITLE_HEIGHT: u32 = 44;
/// \[px\] height of one caption line at the bottom of a figure.
pub(super) const CAPTION_LINE_HEIGHT: u32 = 20;
/// Characters per caption line.
pub(super) const CAPTION_LINE_CHARS: usize = 150;
/// The family the font is registered as (plotters' `FontFamily::SansSerif`).
pub(super) const FAMILY: &str = "sans-serif";

/// Colours of the thesis' figures (MATLAB's default order).
pub(super) const BLUE: RGBColor = RGBColor(0, 114, 189);
pub(super) const ORANGE: RGBColor = RGBColor(217, 83, 25);
pub(super) const GOLD: RGBColor = RGBColor(237, 177, 32);
pub(super) const PURPLE: RGBColor = RGBColor(126, 47, 142);
pub(super) const GREEN: RGBColor = RGBColor(119, 172, 48);
pub(super) const GREY: RGBColor = RGBColor(128, 128, 128);
pub(super) const DARK: RGBColor = RGBColor(30, 30, 30);
pub(super) const CYAN: RGBColor = RGBColor(77, 190, 238);
pub(super) const RED: RGBColor = RGBColor(162, 20, 47);

pub(super) type Pt = (f64, f64);

/// A line, as segments of finite points.
pub(super) struct Line {
    pub(super) label: String,
    pub(super) color: RGBColor,
    pub(super) width: u32,
    pub(super) dashed: bool,
    pub(super) segments: Vec<Vec<Pt>>,
}

impl Line {
    /// A time series: split at non-finite values, min/max-thinned.
    pub(super) fn series(label: &str, color: RGBColor, points: impl IntoIterator<Item = Pt>) -> Self {
        Self::from_segments(label, color, thin(split_finite(points, None)))
    }

    /// An angle in degrees: also split where it jumps by more than 180° (a wrap).
    pub(super) fn angle(label: &str, color: RGBColor, points: impl IntoIterator<Item = Pt>) -> Self {
        Self::from_segments(label, color, thin(split_finite(points, Some(180.0))))
    }

    /// A path in a plane (not a function of x): finite points, every k-th kept, the
    /// first and last always.
    pub(super) fn path(label: &str, color: RGBColor, points: Vec<Pt>) -> Self {
        let segs = split_finite(points, None)
            .into_iter()
            .map(|s| stride(&s, MAX_POINTS_PER_LINE))
            .collect();
        Self::from_segments(label, color, segs)
    }

    /// A path in a plane given as its segments (each kept whole up to
    /// [`MAX_POINTS_PER_LINE`] points, as [`Line::path`]).
    pub(super) fn path_segments(label: &str, color: RGBColor, segments: Vec<Vec<Pt>>) -> Self {
        let segs = segments
            .into_iter()
            .flat_map(|s| split_finite(s, None))
            .map(|s| stride(&s, MAX_POINTS_PER_LINE))
            .collect();
        Self::from_segments(label, color, segs)
    }

    /// A circle of `radius` about `center`, as a closed path of 181 points.
    pub(super) fn circle(label: &str, color: RGBColor, center: Pt, radius: f64) -> Self {
        let pts = (0..=180)
            .map(|k| {
                let a = f64::from(k) * std::f64::consts::TAU / 180.0;
                (center.0 + radius * a.cos(), center.1 + radius * a.sin())
            })
            .collect();
        Self::path(label, color, pts)
    }

    fn from_segments(label: &str, color: RGBColor, segments: Vec<Vec<Pt>>) -> Self {
        Self {
            label: label.to_owned(),
            color,
            width: 2,
            dashed: false,
            segments: segments.into_iter().filter(|s| !s.is_empty()).collect(),
        }
    }

    pub(super) fn dashed(mut self) -> Self {
        self.dashed = true;
        self
    }

    pub(super) fn thin_stroke(mut self) -> Self {
        self.width = 1;
        self
    }

    pub(super) fn wide(mut self) -> Self {
        self.width = 3;
        self
    }

    pub(super) fn is_empty(&self) -> bool {
        self.segments.is_empty()
    }
}

/// A filled band, as closed polygons.
pub(super) struct Band {
    pub(super) label: String,
    pub(super) color: RGBColor,
    pub(super) polygons: Vec<Vec<Pt>>,
}

impl Band {
    /// Between `lo` and `hi` over x: `(x, lo, hi)`; split where any is non-finite.
    pub(super) fn vertical(label: &str, color: RGBColor, points: impl IntoIterator<Item = (f64, f64, f64)>) -> Self {
        Self::from_runs(label, color, points, |(x, lo, hi)| ((x, lo), (x, hi)))
    }

    /// Between `lo` and `hi` over y: `(y, lo, hi)` (a band along a vertical curve).
    pub(super) fn horizontal(label: &str, color: RGBColor, points: impl IntoIterator<Item = (f64, f64, f64)>) -> Self {
        Self::from_runs(label, color, points, |(y, lo, hi)| ((lo, y), (hi, y)))
    }

    fn from_runs(
        label: &str,
        color: RGBColor,
        points: impl IntoIterator<Item = (f64, f64, f64)>,
        corner: impl Fn((f64, f64, f64)) -> (Pt, Pt),
    ) -> Self {
        let mut runs: Vec<Vec<(f64, f64, f64)>> = vec![Vec::new()];
        for p in points {
            if p.0.is_finite() && p.1.is_finite() && p.2.is_finite() {
                if let Some(run) = runs.last_mut() {
                    run.push(p);
                }
            } else if runs.last().is_some_and(|r| !r.is_empty()) {
                runs.push(Vec::new());
            }
        }
        let polygons = runs
            .into_iter()
            .filter(|r| r.len() >= 2)
            .map(|run| {
                let run = stride(&run, MAX_POINTS_PER_LINE / 2);
                let (a, b): (Vec<Pt>, Vec<Pt>) = run.into_iter().map(&corner).unzip();
                a.into_iter().chain(b.into_iter().rev()).collect()
            })
            .collect();
        Self {
            label: label.to_owned(),
            color,
            polygons,
        }
    }

    fn is_empty(&self) -> bool {
        self.polygons.is_empty()
    }
}

/// A marked point: a short label beside it, the long one in the legend.
pub(super) struct Marker {
    pub(super) short: String,
    pub(super) label: String,
    pub(super) color: RGBColor,
    pub(super) at: Pt,
}

/// Points drawn as small dots, one legend entry for all.
pub(super) struct Scatter {
    pub(super) label: String,
    pub(super) color: RGBColor,
    pub(super) points: Vec<Pt>,
}

/// One chart of a figure.
pub(super) struct Panel {
    pub(super) title: String,
    pub(super) x_label: String,
    pub(super) y_label: String,
    pub(super) bands: Vec<Band>,
    pub(super) lines: Vec<Line>,
    pub(super) markers: Vec<Marker>,
    pub(super) scatters: Vec<Scatter>,
}

impl Panel {
    pub(super) fn new(title: &str, x_label: &str, y_label: &str) -> Self {
        Self {
            title: title.to_owned(),
            x_label: x_label.to_owned(),
            y_label: y_label.to_owned(),
            bands: Vec::new(),
            lines: Vec::new(),
            markers: Vec::new(),
            scatters: Vec::new(),
        }
    }

    pub(super) fn line(mut self, line: Line) -> Self {
        if !line.is_empty() {
            self.lines.push(line);
        }
        self
    }

    pub(super) fn band(mut self, band: Band) -> Self {
        if !band.is_empty() {
            self.bands.push(band);
        }
        self
    }

    pub(super) fn marker(mut self, short: &str, label: String, color: RGBColor, at: Pt) -> Self {
        if at.0.is_finite() && at.1.is_finite() {
            self.markers.push(Marker {
                short: short.to_owned(),
                label,
                color,
                at,
            });
        }
        self
    }

    /// Points as dots (the finite ones; none: nothing drawn).
    pub(super) fn scatter(mut self, label: &str, color: RGBColor, points: impl IntoIterator<Item = Pt>) -> Self {
        let points: Vec<Pt> = points
            .into_iter()
            .filter(|p| p.0.is_finite() && p.1.is_finite())
            .collect();
        if !points.is_empty() {
            self.scatters.push(Scatter {
                label: label.to_owned(),
                color,
                points,
            });
        }
        self
    }

    /// Data ranges (x, y) over everything drawn, padded.
    pub(super) fn ranges(&self) -> (std::ops::Range<f64>, std::ops::Range<f64>) {
        let mut x = Extent::default();
        let mut y = Extent::default();
        let pts = self
            .lines
            .iter()
            .flat_map(|l| l.segments.iter().flatten())
            .chain(self.bands.iter().flat_map(|b| b.polygons.iter().flatten()))
            .chain(self.markers.iter().map(|m| &m.at))
            .chain(self.scatters.iter().flat_map(|s| s.points.iter()));
        for &(px, py) in pts {
            x.add(px);
            y.add(py);
        }
        (x.range(0.02), y.range(0.06))
    }
}

/// Min/max of finite values.
#[derive(Clone, Copy)]
pub(super) struct Extent {
    lo: f64,
    hi: f64,
}

impl Default for Extent {
    fn default() -> Self {
        Self {
            lo: f64::INFINITY,
            hi: f64::NEG_INFINITY,
        }
    }
}

impl Extent {
    pub(super) fn add(&mut self, v: f64) {
        if v.is_finite() {
            self.lo = self.lo.min(v);
            self.hi = self.hi.max(v);
        }
    }

    /// The range padded by `pad` of its span (a flat or empty range gets a span of its own).
    pub(super) fn range(self, pad: f64) -> std::ops::Range<f64> {
        if self.lo > self.hi {
            return 0.0..1.0;
        }
        let span = self.hi - self.lo;
        if span <= 1e-12 * self.lo.abs().max(self.hi.abs()) || span == 0.0 {
            let h = if self.lo == 0.0 { 1.0 } else { 0.05 * self.lo.abs() };
            return (self.lo - h)..(self.hi + h);
        }
        (self.lo - pad * span)..(self.hi + pad * span)
    }
}

/// A 3D trajectory: (North, East, altitude) points, with the release and end marked.
pub(super) struct Trajectory3d {
    pub(super) path: Vec<(f64, f64, f64)>,
    pub(super) end_label: String,
}

pub(super) enum Body {
    Panels(Vec<Panel>),
    Trajectory(Trajectory3d),
}

/// One figure to draw.
pub(super) struct FigureSpec {
    pub(super) name: &'static str,
    pub(super) title: String,
    pub(super) caption: String,
    pub(super) body: Body,
}

/// A figure, or why it does not apply.
pub(super) type Planned = Result<FigureSpec, SkippedFigure>;

pub(super) fn skip(name: &str, title: &str, reason: impl Into<String>) -> Planned {
    Err(SkippedFigure {
        name: name.to_owned(),
        title: title.to_owned(),
        reason: reason.into(),
    })
}

pub(super) fn figure(name: &'static str, title: &str, caption: String, panels: Vec<Panel>) -> Planned {
    Ok(FigureSpec {
        name,
        title: title.to_owned(),
        caption,
        body: Body::Panels(panels),
    })
}
