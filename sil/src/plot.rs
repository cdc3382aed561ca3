//! `sil plot`: thesis-style figures (ch. 9–13) of a recorded flight, and the Monte Carlo
//! error curves (Fig. 13.4, 13.8) of a campaign, each as PNG and SVG.
//!
//! - [`plot_log`] decodes a log with [`load_flight`] and draws the figures that apply to
//!   its scenario; a figure whose data are absent (every sample NaN, no telemetry, ideal
//!   actuators for the motor figures) is skipped and the report says why.
//! - [`plot_campaign`] draws the per-time-step mean/min/max curves of a campaign
//!   directory's `curves.csv` (written by `sil monte-carlo` / `sil mc-merge`).
//!
//! **Text.** plotters is built without its system-font stack (font-kit, freetype,
//! fontconfig): glyphs come from ab_glyph, with one TrueType font read at run time from
//! `$SIL_PLOT_FONT` if set, else from the first of [`FONT_PATHS`] that exists (DejaVu Sans
//! of the Debian package [`FONT_PACKAGE`]). Without a font both functions fail with
//! [`PlotError::Font`] before reading anything. The SVG files keep their text as `<text>`
//! elements (font-family `sans-serif`); the font only measures it there for the layout.
//!
//! **Sampling.** Series are drawn from the recorded samples, split at NaN (no line through
//! a gap), and thinned to at most [`MAX_POINTS_PER_LINE`] points each by keeping the
//! minimum and the maximum of every bucket, so that peaks and chatter stay visible.

use std::fmt;
use std::io;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use ab_glyph::{Font as _, FontRef, PxScale, ScaleFont as _};
use plotters::backend::RGBPixel;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::FontStyle;
use plotters_backend::{BackendColor, BackendCoord, BackendStyle, BackendTextStyle, DrawingErrorKind};
use serde::Serialize;

use crate::fold::EndRecord;
use crate::outputs::Inputs;
use crate::review::{load_flight, FlightData, ReviewError};
use crate::scenario::{self, ScenarioOrigin};
use crate::series::CHANNELS;
use crate::summary::wrap_deg;

/// Environment variable naming the TrueType/OpenType font file for the figures' text.
pub const FONT_ENV: &str = "SIL_PLOT_FONT";

/// Where the font is looked for when [`FONT_ENV`] is not set: Debian/Ubuntu
/// (fonts-dejavu-core), Arch, Fedora.
pub const FONT_PATHS: [&str; 3] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu-sans-fonts/DejaVuSans.ttf",
];

/// The Debian package that provides the first of [`FONT_PATHS`].
pub const FONT_PACKAGE: &str = "fonts-dejavu-core";

/// Points kept per drawn line segment set (min/max per bucket beyond that).
pub const MAX_POINTS_PER_LINE: usize = 4000;

/// [px] figure width.
const WIDTH: u32 = 1200;
/// [px] height of one panel of a figure.
const PANEL_HEIGHT: u32 = 380;
/// [px] height of the figure title.
const TITLE_HEIGHT: u32 = 44;
/// [px] height of one caption line at the bottom of a figure.
const CAPTION_LINE_HEIGHT: u32 = 20;
/// Characters per caption line.
const CAPTION_LINE_CHARS: usize = 150;
/// The family the font is registered as (plotters' `FontFamily::SansSerif`).
const FAMILY: &str = "sans-serif";

/// Why plotting failed.
#[derive(Debug)]
#[non_exhaustive]
pub enum PlotError {
    /// The log could not be read or decoded (names the file).
    Log(ReviewError),
    /// The log decodes but holds nothing to draw.
    NoData {
        /// The log.
        path: PathBuf,
        /// What is missing.
        reason: String,
    },
    /// No usable font for the figures' text.
    Font {
        /// What was tried and why each failed.
        tried: String,
    },
    /// The output directory could not be created.
    OutDir {
        /// The directory.
        path: PathBuf,
        /// The I/O error.
        source: io::Error,
    },
    /// A figure file could not be written.
    Write {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: io::Error,
    },
    /// plotters (or the PNG encoder) failed on a figure.
    Render {
        /// The figure's name.
        figure: String,
        /// `png` or `svg`.
        format: &'static str,
        /// The backend's message.
        message: String,
    },
    /// A figure file (or the output directory) would overwrite an input: the log, or
    /// the campaign's `curves.csv`/`aggregate.json` (by path or by device and inode).
    Output(crate::outputs::OutputError),
    /// The campaign directory or its `curves.csv` is unusable.
    Campaign {
        /// The directory or file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
        /// How to fix it.
        help: &'static str,
    },
}

impl fmt::Display for PlotError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PlotError::Log(e) => write!(f, "{e}"),
            PlotError::NoData { path, reason } => write!(
                f,
                "{}: nothing to plot: {reason}\n  = help: pass a log written by `sil run --out` that recorded at least one truth sample",
                path.display()
            ),
            PlotError::Font { tried } => write!(
                f,
                "no font for the figures' text ({tried})\n  = help: install the Debian package {FONT_PACKAGE} (`apt-get install {FONT_PACKAGE}`), or set {FONT_ENV} to a .ttf/.otf file"
            ),
            PlotError::OutDir { path, source } => write!(
                f,
                "{}: cannot create the output directory: {source}\n  = help: pass an --out directory you may write to",
                path.display()
            ),
            PlotError::Write { path, source } => write!(
                f,
                "{}: cannot write the figure: {source}\n  = help: check that the --out directory is writable and the disk is not full",
                path.display()
            ),
            PlotError::Render { figure, format, message } => write!(
                f,
                "figure {figure} ({format}): drawing failed: {message}\n  = help: this is a bug of `sil plot`; please report it with the log"
            ),
            PlotError::Campaign { path, reason, help } => {
                write!(f, "{}: {reason}\n  = help: {help}", path.display())
            }
            PlotError::Output(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for PlotError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            PlotError::Log(e) => Some(e),
            PlotError::Output(e) => Some(e),
            PlotError::OutDir { source, .. } | PlotError::Write { source, .. } => Some(source),
            _ => None,
        }
    }
}

impl From<ReviewError> for PlotError {
    fn from(e: ReviewError) -> Self {
        PlotError::Log(e)
    }
}

/// What [`plot_log`] or [`plot_campaign`] drew.
#[derive(Debug, Clone, Serialize)]
pub struct PlotReport {
    /// The log or campaign directory plotted.
    pub source: PathBuf,
    /// The output directory.
    pub out_dir: PathBuf,
    /// The scenario's name.
    pub scenario: String,
    /// Figures written, in order.
    pub figures: Vec<FigureRecord>,
    /// Figures that do not apply to this flight or campaign, with the reason.
    pub skipped: Vec<SkippedFigure>,
    /// The end point marked on the ground track (`None` for a campaign).
    pub ground_track_end: Option<TrackEnd>,
    /// The log is damaged: the figures cover the flight up to the damage only.
    pub damage: Option<String>,
    /// The font file of the figures' text.
    pub font: PathBuf,
}

impl PlotReport {
    /// Every file written, in order.
    pub fn files(&self) -> impl Iterator<Item = &Path> {
        self.figures.iter().flat_map(|f| f.files.iter().map(PathBuf::as_path))
    }

    /// The figure of this name, if it was drawn.
    #[must_use]
    pub fn figure(&self, name: &str) -> Option<&FigureRecord> {
        self.figures.iter().find(|f| f.name == name)
    }

    /// Why the figure of this name was skipped, if it was.
    #[must_use]
    pub fn skip_reason(&self, name: &str) -> Option<&str> {
        self.skipped.iter().find(|s| s.name == name).map(|s| s.reason.as_str())
    }
}

/// One figure written.
#[derive(Debug, Clone, Serialize)]
pub struct FigureRecord {
    /// Name (the files' stem), e.g. `ground_track`.
    pub name: String,
    /// Title drawn on the figure.
    pub title: String,
    /// What is drawn (also printed at the bottom of the figure).
    pub caption: String,
    /// The PNG and the SVG file.
    pub files: Vec<PathBuf>,
}

/// One figure not drawn.
#[derive(Debug, Clone, Serialize)]
pub struct SkippedFigure {
    /// Name the figure would have had.
    pub name: String,
    /// Its title.
    pub title: String,
    /// Why it does not apply.
    pub reason: String,
}

/// The end point of the plotted ground track.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TrackEnd {
    /// \[m\] North of the release point.
    pub north_m: f64,
    /// \[m\] East of the release point.
    pub east_m: f64,
    /// \[s\] time of the point.
    pub time_s: f64,
    /// Where the point comes from.
    pub kind: TrackEndKind,
}

/// Source of [`TrackEnd`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum TrackEndKind {
    /// The end record's touchdown (interpolated h = 0): the summary's touchdown point.
    Touchdown,
    /// The end record's final truth (no touchdown within the time limit).
    EndOfFlight,
    /// The last truth sample (the log has no end record: cut short).
    LastTruthSample,
}

// ---------------------------------------------------------------------------------------
// Font
// ---------------------------------------------------------------------------------------

/// The font of the figures: where it was read from and its bytes (kept for the process).
struct LoadedFont {
    path: PathBuf,
    bytes: &'static [u8],
}

static FONT: OnceLock<Result<LoadedFont, String>> = OnceLock::new();

/// Register the font once per process; the font, or why none could be had.
fn ensure_font() -> Result<&'static LoadedFont, PlotError> {
    match FONT.get_or_init(load_font) {
        Ok(f) => Ok(f),
        Err(tried) => Err(PlotError::Font { tried: tried.clone() }),
    }
}

fn load_font() -> Result<LoadedFont, String> {
    let candidates: Vec<PathBuf> = match std::env::var_os(FONT_ENV) {
        Some(p) if !p.is_empty() => vec![PathBuf::from(p)],
        _ => FONT_PATHS.iter().map(PathBuf::from).collect(),
    };
    let mut tried = Vec::new();
    for path in candidates {
        match std::fs::read(&path) {
            Ok(bytes) => {
                // plotters keeps fonts for the life of the process ('static): one leak per process.
                let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
                match plotters::style::register_font(FAMILY, FontStyle::Normal, bytes) {
                    Ok(()) => return Ok(LoadedFont { path, bytes }),
                    Err(_) => tried.push(format!("{}: not a TrueType/OpenType font", path.display())),
                }
            }
            Err(e) => tried.push(format!("{}: {e}", path.display())),
        }
    }
    Err(tried.join("; "))
}

// ---------------------------------------------------------------------------------------
// Figure description (backend independent)
// ---------------------------------------------------------------------------------------

/// Colours of the thesis' figures (MATLAB's default order).
const BLUE: RGBColor = RGBColor(0, 114, 189);
const ORANGE: RGBColor = RGBColor(217, 83, 25);
const GOLD: RGBColor = RGBColor(237, 177, 32);
const PURPLE: RGBColor = RGBColor(126, 47, 142);
const GREEN: RGBColor = RGBColor(119, 172, 48);
const GREY: RGBColor = RGBColor(128, 128, 128);
const DARK: RGBColor = RGBColor(30, 30, 30);

type Pt = (f64, f64);

/// A line, as segments of finite points.
struct Line {
    label: String,
    color: RGBColor,
    width: u32,
    dashed: bool,
    segments: Vec<Vec<Pt>>,
}

impl Line {
    /// A time series: split at non-finite values, min/max-thinned.
    fn series(label: &str, color: RGBColor, points: impl IntoIterator<Item = Pt>) -> Self {
        Self::from_segments(label, color, thin(split_finite(points, None)))
    }

    /// An angle in degrees: also split where it jumps by more than 180° (a wrap).
    fn angle(label: &str, color: RGBColor, points: impl IntoIterator<Item = Pt>) -> Self {
        Self::from_segments(label, color, thin(split_finite(points, Some(180.0))))
    }

    /// A path in a plane (not a function of x): finite points, every k-th kept, the
    /// first and last always.
    fn path(label: &str, color: RGBColor, points: Vec<Pt>) -> Self {
        let segs = split_finite(points, None)
            .into_iter()
            .map(|s| stride(&s, MAX_POINTS_PER_LINE))
            .collect();
        Self::from_segments(label, color, segs)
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

    fn dashed(mut self) -> Self {
        self.dashed = true;
        self
    }

    fn thin_stroke(mut self) -> Self {
        self.width = 1;
        self
    }

    fn wide(mut self) -> Self {
        self.width = 3;
        self
    }

    fn is_empty(&self) -> bool {
        self.segments.is_empty()
    }
}

/// A filled band, as closed polygons.
struct Band {
    label: String,
    color: RGBColor,
    polygons: Vec<Vec<Pt>>,
}

impl Band {
    /// Between `lo` and `hi` over x: `(x, lo, hi)`; split where any is non-finite.
    fn vertical(label: &str, color: RGBColor, points: impl IntoIterator<Item = (f64, f64, f64)>) -> Self {
        Self::from_runs(label, color, points, |(x, lo, hi)| ((x, lo), (x, hi)))
    }

    /// Between `lo` and `hi` over y: `(y, lo, hi)` (a band along a vertical curve).
    fn horizontal(label: &str, color: RGBColor, points: impl IntoIterator<Item = (f64, f64, f64)>) -> Self {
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
struct Marker {
    short: String,
    label: String,
    color: RGBColor,
    at: Pt,
}

/// One chart of a figure.
struct Panel {
    title: String,
    x_label: String,
    y_label: String,
    bands: Vec<Band>,
    lines: Vec<Line>,
    markers: Vec<Marker>,
}

impl Panel {
    fn new(title: &str, x_label: &str, y_label: &str) -> Self {
        Self {
            title: title.to_owned(),
            x_label: x_label.to_owned(),
            y_label: y_label.to_owned(),
            bands: Vec::new(),
            lines: Vec::new(),
            markers: Vec::new(),
        }
    }

    fn line(mut self, line: Line) -> Self {
        if !line.is_empty() {
            self.lines.push(line);
        }
        self
    }

    fn band(mut self, band: Band) -> Self {
        if !band.is_empty() {
            self.bands.push(band);
        }
        self
    }

    fn marker(mut self, short: &str, label: String, color: RGBColor, at: Pt) -> Self {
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

    /// Data ranges (x, y) over everything drawn, padded.
    fn ranges(&self) -> (std::ops::Range<f64>, std::ops::Range<f64>) {
        let mut x = Extent::default();
        let mut y = Extent::default();
        let pts = self
            .lines
            .iter()
            .flat_map(|l| l.segments.iter().flatten())
            .chain(self.bands.iter().flat_map(|b| b.polygons.iter().flatten()))
            .chain(self.markers.iter().map(|m| &m.at));
        for &(px, py) in pts {
            x.add(px);
            y.add(py);
        }
        (x.range(0.02), y.range(0.06))
    }
}

/// Min/max of finite values.
#[derive(Clone, Copy)]
struct Extent {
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
    fn add(&mut self, v: f64) {
        if v.is_finite() {
            self.lo = self.lo.min(v);
            self.hi = self.hi.max(v);
        }
    }

    /// The range padded by `pad` of its span (a flat or empty range gets a span of its own).
    fn range(self, pad: f64) -> std::ops::Range<f64> {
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
struct Trajectory3d {
    path: Vec<(f64, f64, f64)>,
    end_label: String,
}

enum Body {
    Panels(Vec<Panel>),
    Trajectory(Trajectory3d),
}

/// One figure to draw.
struct FigureSpec {
    name: &'static str,
    title: String,
    caption: String,
    body: Body,
}

/// A figure, or why it does not apply.
type Planned = Result<FigureSpec, SkippedFigure>;

fn skip(name: &str, title: &str, reason: impl Into<String>) -> Planned {
    Err(SkippedFigure {
        name: name.to_owned(),
        title: title.to_owned(),
        reason: reason.into(),
    })
}

fn figure(name: &'static str, title: &str, caption: String, panels: Vec<Panel>) -> Planned {
    Ok(FigureSpec {
        name,
        title: title.to_owned(),
        caption,
        body: Body::Panels(panels),
    })
}

// ---------------------------------------------------------------------------------------
// Sampling
// ---------------------------------------------------------------------------------------

/// Runs of finite points; a new run after a non-finite point or (with `jump`) where y
/// changes by more than `jump`.
fn split_finite(points: impl IntoIterator<Item = Pt>, jump: Option<f64>) -> Vec<Vec<Pt>> {
    let mut runs: Vec<Vec<Pt>> = vec![Vec::new()];
    for p in points {
        let finite = p.0.is_finite() && p.1.is_finite();
        let Some(run) = runs.last_mut() else { break };
        if !finite {
            if !run.is_empty() {
                runs.push(Vec::new());
            }
            continue;
        }
        let wrapped = match (jump, run.last()) {
            (Some(j), Some(last)) => (p.1 - last.1).abs() > j,
            _ => false,
        };
        if wrapped {
            runs.push(vec![p]);
        } else {
            run.push(p);
        }
    }
    runs.retain(|r| !r.is_empty());
    runs
}

/// Thin every run so that all together keep about [`MAX_POINTS_PER_LINE`] points.
fn thin(runs: Vec<Vec<Pt>>) -> Vec<Vec<Pt>> {
    let total: usize = runs.iter().map(Vec::len).sum();
    if total <= MAX_POINTS_PER_LINE {
        return runs;
    }
    runs.into_iter()
        .map(|r| {
            let budget = (MAX_POINTS_PER_LINE * r.len() / total).max(4);
            min_max(&r, budget)
        })
        .collect()
}

/// At most about `budget` points: per bucket the minimum and the maximum, in order; the
/// first and the last point always.
fn min_max(run: &[Pt], budget: usize) -> Vec<Pt> {
    let buckets = (budget / 2).max(1);
    if run.len() <= budget {
        return run.to_vec();
    }
    let size = run.len().div_ceil(buckets);
    let mut out = Vec::with_capacity(2 * buckets + 2);
    if let Some(first) = run.first() {
        out.push(*first);
    }
    for chunk in run.chunks(size) {
        let (mut lo, mut hi) = (0, 0);
        for (i, p) in chunk.iter().enumerate() {
            if p.1 < chunk[lo].1 {
                lo = i;
            }
            if p.1 > chunk[hi].1 {
                hi = i;
            }
        }
        let (a, b) = if lo <= hi { (lo, hi) } else { (hi, lo) };
        out.push(chunk[a]);
        if b != a {
            out.push(chunk[b]);
        }
    }
    if let Some(last) = run.last() {
        out.push(*last);
    }
    out
}

/// Every k-th point so that at most about `max` remain; the first and the last always.
fn stride<T: Copy>(run: &[T], max: usize) -> Vec<T> {
    if run.len() <= max || max < 2 {
        return run.to_vec();
    }
    let k = run.len().div_ceil(max - 1);
    let mut out: Vec<T> = run.iter().step_by(k).copied().collect();
    if !(run.len() - 1).is_multiple_of(k) {
        if let Some(last) = run.last() {
            out.push(*last);
        }
    }
    out
}

/// Caption text broken into lines of at most [`CAPTION_LINE_CHARS`] characters.
fn wrap_text(text: &str) -> Vec<String> {
    let mut lines = Vec::new();
    let mut line = String::new();
    for word in text.split_whitespace() {
        if !line.is_empty() && line.chars().count() + 1 + word.chars().count() > CAPTION_LINE_CHARS {
            lines.push(std::mem::take(&mut line));
        }
        if !line.is_empty() {
            line.push(' ');
        }
        line.push_str(word);
    }
    if !line.is_empty() {
        lines.push(line);
    }
    lines
}

/// Tick label: at most 4 decimals, no trailing zeros; exponent form for tiny or huge
/// values; 0 for a rounding residue (below 1e-9 of the axis span).
fn tick(v: f64, span: f64) -> String {
    let v = if v.abs() < 1e-9 * span.abs() { 0.0 } else { v };
    let a = v.abs();
    if a != 0.0 && !(1e-3..1e6).contains(&a) {
        return format!("{v:.2e}");
    }
    let s = format!("{v:.4}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_owned()
    } else {
        s
    };
    if s == "-0" {
        "0".to_owned()
    } else {
        s
    }
}

// ---------------------------------------------------------------------------------------
// Drawing
// ---------------------------------------------------------------------------------------

type DrawResult<T, DB> = Result<T, DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

fn font(size: u32) -> FontDesc<'static> {
    (FAMILY, size).into_font()
}

fn stroke(color: RGBColor, width: u32) -> ShapeStyle {
    ShapeStyle {
        color: color.to_rgba(),
        filled: false,
        stroke_width: width,
    }
}

fn figure_size(spec: &FigureSpec) -> (u32, u32) {
    let body = match &spec.body {
        Body::Panels(p) => {
            let n = u32::try_from(p.len().max(1)).unwrap_or(1);
            if n == 1 {
                2 * PANEL_HEIGHT
            } else {
                n * PANEL_HEIGHT
            }
        }
        Body::Trajectory(_) => 900,
    };
    let caption = u32::try_from(wrap_text(&spec.caption).len()).unwrap_or(0) * CAPTION_LINE_HEIGHT + 16;
    (WIDTH, TITLE_HEIGHT + body + caption)
}

/// Draw a whole figure on a backend's root area.
fn draw_figure<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, spec: &FigureSpec) -> DrawResult<(), DB> {
    root.fill(&WHITE)?;
    let (_, h) = root.dim_in_pixel();
    let caption_lines = wrap_text(&spec.caption);
    let caption_h = u32::try_from(caption_lines.len()).unwrap_or(0) * CAPTION_LINE_HEIGHT + 16;
    let (main, foot) = root.split_vertically(h.saturating_sub(caption_h));
    let main = main.titled(&spec.title, font(28).color(&BLACK))?;
    for (i, line) in caption_lines.iter().enumerate() {
        let y = 6 + i32::try_from(i).unwrap_or(0) * CAPTION_LINE_HEIGHT as i32;
        foot.draw(&Text::new(line.clone(), (24, y), font(16).color(&DARK)))?;
    }
    match &spec.body {
        Body::Panels(panels) => {
            let areas = main.split_evenly((panels.len().max(1), 1));
            for (panel, area) in panels.iter().zip(areas.iter()) {
                draw_panel(area, panel)?;
            }
        }
        Body::Trajectory(t) => draw_trajectory(&main, t)?,
    }
    Ok(())
}

fn draw_panel<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, panel: &Panel) -> DrawResult<(), DB> {
    let (xr, yr) = panel.ranges();
    let (xs, ys) = (xr.end - xr.start, yr.end - yr.start);
    let (fx, fy) = (move |v: &f64| tick(*v, xs), move |v: &f64| tick(*v, ys));
    let mid_x = 0.5 * (xr.start + xr.end);
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, font(22).color(&BLACK))
        .margin(12)
        .margin_right(28)
        .x_label_area_size(48)
        .y_label_area_size(84)
        .build_cartesian_2d(xr, yr)?;
    chart
        .configure_mesh()
        .x_desc(panel.x_label.as_str())
        .y_desc(panel.y_label.as_str())
        .axis_desc_style(font(19).color(&BLACK))
        .label_style(font(16).color(&BLACK))
        .x_label_formatter(&fx)
        .y_label_formatter(&fy)
        .x_labels(10)
        .y_labels(7)
        .bold_line_style(BLACK.mix(0.12))
        .light_line_style(BLACK.mix(0.04))
        .axis_style(BLACK)
        .draw()?;
    let mut labelled = false;
    for band in &panel.bands {
        let fill = band.color.mix(0.22).filled();
        for (k, poly) in band.polygons.iter().enumerate() {
            let drawn = chart.draw_series(std::iter::once(Polygon::new(poly.clone(), fill)))?;
            if k == 0 && !band.label.is_empty() {
                labelled = true;
                drawn
                    .label(band.label.as_str())
                    .legend(move |(x, y)| Rectangle::new([(x, y - 6), (x + 22, y + 6)], fill));
            }
        }
    }
    for line in &panel.lines {
        let style = stroke(line.color, line.width);
        for (k, seg) in line.segments.iter().enumerate() {
            let drawn = if line.dashed {
                chart.draw_series(DashedLineSeries::new(seg.iter().copied(), 10, 6, style))?
            } else {
                chart.draw_series(LineSeries::new(seg.iter().copied(), style))?
            };
            if k == 0 && !line.label.is_empty() {
                labelled = true;
                drawn
                    .label(line.label.as_str())
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 22, y)], style));
            }
        }
    }
    for m in &panel.markers {
        let c = m.color;
        // The label on the side of the marker towards the middle of the chart.
        let (anchor, dx) = if m.at.0 > mid_x {
            (Pos::new(HPos::Right, VPos::Bottom), -10)
        } else {
            (Pos::new(HPos::Left, VPos::Bottom), 10)
        };
        chart
            .draw_series(std::iter::once(
                EmptyElement::at(m.at)
                    + Circle::new((0, 0), 7, c.filled())
                    + Circle::new((0, 0), 7, stroke(BLACK, 1))
                    + Text::new(m.short.clone(), (dx, -8), font(16).color(&BLACK).pos(anchor)),
            ))?
            .label(m.label.as_str())
            .legend(move |(x, y)| Circle::new((x + 11, y), 5, c.filled()));
        labelled = true;
    }
    if labelled {
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.88))
            .border_style(BLACK.mix(0.5))
            .label_font(font(16).color(&BLACK))
            .draw()?;
    }
    Ok(())
}

fn draw_trajectory<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, t: &Trajectory3d) -> DrawResult<(), DB> {
    let (mut n, mut e, mut h) = (Extent::default(), Extent::default(), Extent::default());
    for &(pn, pe, ph) in &t.path {
        n.add(pn);
        e.add(pe);
        h.add(ph);
    }
    h.add(0.0);
    let (nr, er, hr) = (n.range(0.02), e.range(0.05), h.range(0.0));
    let span = |r: &std::ops::Range<f64>| r.end - r.start;
    let (sn, sh, se) = (span(&nr), span(&hr), span(&er));
    let (fnorth, falt, feast) = (
        move |v: &f64| tick(*v, sn),
        move |v: &f64| tick(*v, sh),
        move |v: &f64| tick(*v, se),
    );
    let mut chart =
        ChartBuilder::on(area)
            .margin(24)
            .margin_left(60)
            .build_cartesian_3d(nr.clone(), hr.clone(), er.clone())?;
    chart.with_projection(|mut p| {
        p.yaw = 0.75;
        p.pitch = 0.35;
        p.scale = 0.78;
        p.into_matrix()
    });
    chart
        .configure_axes()
        .light_grid_style(BLACK.mix(0.06))
        .bold_grid_style(BLACK.mix(0.15))
        .max_light_lines(2)
        .label_style(font(16).color(&BLACK))
        .x_formatter(&fnorth)
        .y_formatter(&falt)
        .z_formatter(&feast)
        .draw()?;
    // Axis names beside the middle of the edges that carry the tick labels.
    let axis_font = font(19).color(&BLACK);
    let mid = |r: &std::ops::Range<f64>| 0.5 * (r.start + r.end);
    chart.draw_series(
        [
            ("North [m]", (mid(&nr), hr.start, er.end), (-150, 40)),
            ("East [m]", (nr.end, hr.start, mid(&er)), (70, 40)),
            ("altitude [m]", (nr.start, hr.end, er.end), (-40, -34)),
        ]
        .into_iter()
        .map(|(s, at, off)| EmptyElement::at(at) + Text::new(s, off, axis_font.clone())),
    )?;
    // Ground projection, then the trajectory.
    chart
        .draw_series(LineSeries::new(
            t.path.iter().map(|&(pn, pe, _)| (pn, hr.start, pe)),
            stroke(GREY, 1),
        ))?
        .label("ground projection")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 22, y)], stroke(GREY, 1)));
    chart
        .draw_series(LineSeries::new(
            t.path.iter().map(|&(pn, pe, ph)| (pn, ph, pe)),
            stroke(BLUE, 2),
        ))?
        .label("trajectory of C")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 22, y)], stroke(BLUE, 2)));
    if let Some(&(pn, pe, ph)) = t.path.first() {
        chart
            .draw_series(std::iter::once(Circle::new((pn, ph, pe), 6, GREEN.filled())))?
            .label("release")
            .legend(|(x, y)| Circle::new((x + 11, y), 5, GREEN.filled()));
    }
    if let Some(&(pn, pe, ph)) = t.path.last() {
        chart
            .draw_series(std::iter::once(Circle::new((pn, ph, pe), 7, ORANGE.filled())))?
            .label(t.end_label.as_str())
            .legend(|(x, y)| Circle::new((x + 11, y), 5, ORANGE.filled()));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.88))
        .border_style(BLACK.mix(0.5))
        .label_font(font(16).color(&BLACK))
        .draw()?;
    Ok(())
}

/// The RGB bitmap backend with two repairs of plotters 0.3.7's defaults:
/// - text: each glyph placed by its own pixel bounds (plotters' ab_glyph drawing drops the
///   left side bearing, so "10" came out as "1 0");
/// - lines wider than 1 px: drawn segment by segment with round joins (the default
///   polygonizes the path with miter joins, which spike far out of the chart at the sharp
///   reversals of min/max-thinned data).
struct PngBackend<'a> {
    inner: BitMapBackend<'a, RGBPixel>,
    font: FontRef<'static>,
}

impl PngBackend<'_> {
    /// The glyphs of `text` at font size `size` from a top-left origin, the text's width
    /// and height in px. The scale is plotters' (ascent − descent = `size` px), so that
    /// the layouts plotters computes itself (legend boxes) fit.
    fn layout(&self, text: &str, size: f64) -> (Vec<ab_glyph::Glyph>, f32, f32) {
        let scaled = self.font.as_scaled(PxScale::from(size as f32));
        let mut caret = 0.0f32;
        let mut prev = None;
        let mut glyphs = Vec::with_capacity(text.len());
        for c in text.chars() {
            let id = scaled.glyph_id(c);
            if let Some(p) = prev {
                caret += scaled.kern(p, id);
            }
            glyphs.push(id.with_scale_and_position(scaled.scale(), ab_glyph::point(caret, scaled.ascent())));
            caret += scaled.h_advance(id);
            prev = Some(id);
        }
        (glyphs, caret, scaled.ascent() - scaled.descent())
    }
}

type PngError<'a> = DrawingErrorKind<<BitMapBackend<'a, RGBPixel> as DrawingBackend>::ErrorType>;

impl<'a> DrawingBackend for PngBackend<'a> {
    type ErrorType = <BitMapBackend<'a, RGBPixel> as DrawingBackend>::ErrorType;

    fn get_size(&self) -> (u32, u32) {
        self.inner.get_size()
    }

    fn ensure_prepared(&mut self) -> Result<(), PngError<'a>> {
        self.inner.ensure_prepared()
    }

    fn present(&mut self) -> Result<(), PngError<'a>> {
        self.inner.present()
    }

    fn draw_pixel(&mut self, point: BackendCoord, color: BackendColor) -> Result<(), PngError<'a>> {
        self.inner.draw_pixel(point, color)
    }

    fn draw_line<S: BackendStyle>(
        &mut self,
        from: BackendCoord,
        to: BackendCoord,
        style: &S,
    ) -> Result<(), PngError<'a>> {
        self.inner.draw_line(from, to, style)
    }

    fn draw_rect<S: BackendStyle>(
        &mut self,
        upper_left: BackendCoord,
        bottom_right: BackendCoord,
        style: &S,
        fill: bool,
    ) -> Result<(), PngError<'a>> {
        self.inner.draw_rect(upper_left, bottom_right, style, fill)
    }

    fn draw_path<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        path: I,
        style: &S,
    ) -> Result<(), PngError<'a>> {
        if style.color().alpha == 0.0 {
            return Ok(());
        }
        let r = style.stroke_width() / 2;
        let mut prev: Option<BackendCoord> = None;
        for p in path {
            match prev {
                Some(a) if a == p => continue,
                Some(a) => self.inner.draw_line(a, p, style)?,
                None => {}
            }
            if r > 0 {
                self.inner.draw_circle(p, r, style, true)?;
            }
            prev = Some(p);
        }
        Ok(())
    }

    fn draw_circle<S: BackendStyle>(
        &mut self,
        center: BackendCoord,
        radius: u32,
        style: &S,
        fill: bool,
    ) -> Result<(), PngError<'a>> {
        self.inner.draw_circle(center, radius, style, fill)
    }

    fn fill_polygon<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        vert: I,
        style: &S,
    ) -> Result<(), PngError<'a>> {
        self.inner.fill_polygon(vert, style)
    }

    fn draw_text<T: BackendTextStyle>(&mut self, text: &str, style: &T, pos: BackendCoord) -> Result<(), PngError<'a>> {
        let color = style.color();
        if color.alpha == 0.0 {
            return Ok(());
        }
        let (glyphs, width, height) = self.layout(text, style.size());
        let dx = match style.anchor().h_pos {
            HPos::Left => 0.0,
            HPos::Right => -width,
            HPos::Center => -width / 2.0,
        };
        let dy = match style.anchor().v_pos {
            VPos::Top => 0.0,
            VPos::Center => -height / 2.0,
            VPos::Bottom => -height,
        };
        let trans = style.transform();
        let (font, inner) = (&self.font, &mut self.inner);
        let mut result = Ok(());
        for g in glyphs {
            let Some(outline) = font.outline_glyph(g) else { continue };
            let b = outline.px_bounds();
            outline.draw(|x, y, coverage| {
                if result.is_err() || coverage <= 0.0 {
                    return;
                }
                let gx = (b.min.x + x as f32 + dx).round() as i32;
                let gy = (b.min.y + y as f32 + dy).round() as i32;
                let (tx, ty) = trans.transform(gx, gy);
                let c = BackendColor {
                    alpha: color.alpha * f64::from(coverage.min(1.0)),
                    rgb: color.rgb,
                };
                result = inner.draw_pixel((pos.0 + tx, pos.1 + ty), c);
            });
            if result.is_err() {
                break;
            }
        }
        result
    }

    fn estimate_text_size<T: BackendTextStyle>(&self, text: &str, style: &T) -> Result<(u32, u32), PngError<'a>> {
        let (_, w, h) = self.layout(text, style.size());
        Ok((w.ceil() as u32, h.ceil() as u32))
    }

    fn blit_bitmap(&mut self, pos: BackendCoord, size: (u32, u32), src: &[u8]) -> Result<(), PngError<'a>> {
        self.inner.blit_bitmap(pos, size, src)
    }
}

/// Draw a figure to `out_dir/NAME.png` and `out_dir/NAME.svg`.
fn render(spec: &FigureSpec, font: &LoadedFont, out_dir: &Path) -> Result<Vec<PathBuf>, PlotError> {
    let (w, h) = figure_size(spec);
    let render_err = |format: &'static str, message: String| PlotError::Render {
        figure: spec.name.to_owned(),
        format,
        message,
    };

    let mut rgb = vec![255u8; w as usize * h as usize * 3];
    {
        let inner = BitMapBackend::<RGBPixel>::with_buffer_and_format(&mut rgb, (w, h))
            .map_err(|e| render_err("png", e.to_string()))?;
        let font = FontRef::try_from_slice(font.bytes).map_err(|e| render_err("png", e.to_string()))?;
        let root = PngBackend { inner, font }.into_drawing_area();
        draw_figure(&root, spec).map_err(|e| render_err("png", e.to_string()))?;
        root.present().map_err(|e| render_err("png", e.to_string()))?;
    }
    let png = encode_png(&rgb, w, h).map_err(|e| render_err("png", e))?;

    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (w, h)).into_drawing_area();
        draw_figure(&root, spec).map_err(|e| render_err("svg", e.to_string()))?;
        root.present().map_err(|e| render_err("svg", e.to_string()))?;
    }

    let [png_path, svg_path] = figure_files(spec.name, out_dir);
    for (path, bytes) in [(&png_path, png.as_slice()), (&svg_path, svg.as_bytes())] {
        std::fs::write(path, bytes).map_err(|source| PlotError::Write {
            path: path.clone(),
            source,
        })?;
    }
    Ok(vec![png_path, svg_path])
}

fn encode_png(rgb: &[u8], w: u32, h: u32) -> Result<Vec<u8>, String> {
    let mut out = Vec::new();
    let mut encoder = png::Encoder::new(&mut out, w, h);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    let mut writer = encoder.write_header().map_err(|e| e.to_string())?;
    writer.write_image_data(rgb).map_err(|e| e.to_string())?;
    writer.finish().map_err(|e| e.to_string())?;
    Ok(out)
}

fn create_out_dir(out_dir: &Path) -> Result<(), PlotError> {
    std::fs::create_dir_all(out_dir).map_err(|source| PlotError::OutDir {
        path: out_dir.to_owned(),
        source,
    })
}

/// The files of figure `name`: `out_dir/NAME.png` and `out_dir/NAME.svg`.
fn figure_files(name: &str, out_dir: &Path) -> [PathBuf; 2] {
    [out_dir.join(format!("{name}.png")), out_dir.join(format!("{name}.svg"))]
}

/// Draw the planned figures into `out_dir` (created if missing); the report's figures
/// and skips. Before anything is created, every file to be written is checked against
/// `inputs` (and the others): none may be an input, by path or by device and inode.
fn draw_all(
    planned: Vec<Planned>,
    font: &LoadedFont,
    out_dir: &Path,
    inputs: &Inputs,
) -> Result<(Vec<FigureRecord>, Vec<SkippedFigure>), PlotError> {
    let mut guard = inputs.clone();
    guard.check("--out", out_dir).map_err(PlotError::Output)?;
    for spec in planned.iter().flatten() {
        for path in figure_files(spec.name, out_dir) {
            guard.claim("--out", &path).map_err(PlotError::Output)?;
        }
    }
    create_out_dir(out_dir)?;
    let mut figures = Vec::new();
    let mut skipped = Vec::new();
    for p in planned {
        match p {
            Ok(spec) => {
                let files = render(&spec, font, out_dir)?;
                figures.push(FigureRecord {
                    name: spec.name.to_owned(),
                    title: spec.title,
                    caption: spec.caption,
                    files,
                });
            }
            Err(s) => skipped.push(s),
        }
    }
    Ok((figures, skipped))
}

// ---------------------------------------------------------------------------------------
// Figures of one flight
// ---------------------------------------------------------------------------------------

/// Draw the figures of the flight recorded in `log` into `out_dir` (created if missing),
/// each as `NAME.png` and `NAME.svg`: `ground_track`, `trajectory_3d`,
/// `altitude_velocity`, `alpha_beta`, `heading`, `delta_a`, `line_tension`,
/// `supply_power`, `camera_pointing`, `wind`, `density`. A figure whose data the flight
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
        flight.trajectory_3d(),
        flight.altitude_velocity(),
        flight.alpha_beta(),
        flight.heading(),
        flight.delta_a(),
        flight.line_tension(),
        flight.supply_power(),
        flight.camera_pointing(),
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

    fn ground_track(&self) -> (Planned, TrackEnd) {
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

    fn trajectory_3d(&self) -> Planned {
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

    fn altitude_velocity(&self) -> Planned {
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

    fn alpha_beta(&self) -> Planned {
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

    fn heading(&self) -> Planned {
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

    fn delta_a(&self) -> Planned {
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

    fn line_tension(&self) -> Planned {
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

    fn supply_power(&self) -> Planned {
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

    fn camera_pointing(&self) -> Planned {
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

    fn wind(&self) -> Planned {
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

    fn density(&self) -> Planned {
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

// ---------------------------------------------------------------------------------------
// Monte Carlo campaign
// ---------------------------------------------------------------------------------------

/// `curves.csv` of a campaign: time, runs present, and per channel mean/min/max.
struct Curves {
    time_s: Vec<f64>,
    runs: Vec<f64>,
    /// Per channel of [`CHANNELS`]: (mean, min, max) columns, `None` if the file has none.
    channels: Vec<Option<[Vec<f64>; 3]>>,
}

impl Curves {
    fn channel(&self, name: &str) -> Option<&[Vec<f64>; 3]> {
        let k = CHANNELS.iter().position(|c| *c == name)?;
        self.channels.get(k)?.as_ref()
    }
}

const CAMPAIGN_HELP: &str =
    "pass the output directory of `sil monte-carlo --out DIR` (or of `sil mc-merge`); a campaign that stopped before its aggregate has no curves.csv: re-run `sil mc-merge` on it";

fn read_curves(path: &Path) -> Result<Curves, PlotError> {
    let bad = |reason: String| {
        PlotError::Campaign {
        path: path.to_owned(),
        reason,
        help: "curves.csv is written by `sil monte-carlo` / `sil mc-merge`: re-run `sil mc-merge` on the campaign to write it anew",
    }
    };
    let mut reader = csv::Reader::from_path(path).map_err(|e| PlotError::Campaign {
        path: path.to_owned(),
        reason: format!("cannot read curves.csv: {e}"),
        help: CAMPAIGN_HELP,
    })?;
    let headers = reader
        .headers()
        .map_err(|e| bad(format!("cannot read the header line: {e}")))?
        .clone();
    let col = |name: &str| headers.iter().position(|h| h == name);
    let time_col = col("time_s").ok_or_else(|| bad("no `time_s` column in the header line".to_owned()))?;
    let runs_col = col("runs");
    let chan_cols: Vec<Option<[usize; 3]>> = CHANNELS
        .iter()
        .map(|c| {
            Some([
                col(&format!("{c}_mean"))?,
                col(&format!("{c}_min"))?,
                col(&format!("{c}_max"))?,
            ])
        })
        .collect();
    let mut curves = Curves {
        time_s: Vec::new(),
        runs: Vec::new(),
        channels: chan_cols
            .iter()
            .map(|c| c.map(|_| [Vec::new(), Vec::new(), Vec::new()]))
            .collect(),
    };
    for (i, record) in reader.records().enumerate() {
        let line = i + 2;
        let record = record.map_err(|e| bad(format!("line {line}: {e}")))?;
        let cell = |c: usize| -> Result<f64, PlotError> {
            let s = record.get(c).unwrap_or("");
            s.trim().parse::<f64>().map_err(|_| {
                bad(format!(
                    "line {line}, column `{}`: {s:?} is not a number",
                    headers.get(c).unwrap_or("?")
                ))
            })
        };
        curves.time_s.push(cell(time_col)?);
        curves.runs.push(match runs_col {
            Some(c) => cell(c)?,
            None => f64::NAN,
        });
        for (cols, out) in chan_cols.iter().zip(curves.channels.iter_mut()) {
            if let (Some(cols), Some(out)) = (cols, out.as_mut()) {
                for (c, v) in cols.iter().zip(out.iter_mut()) {
                    v.push(cell(*c)?);
                }
            }
        }
    }
    if curves.time_s.is_empty() {
        return Err(bad("no data row: the campaign aggregated no run".to_owned()));
    }
    Ok(curves)
}

/// Title, y label and thesis reference of a campaign channel.
fn channel_info(name: &str) -> (&'static str, &'static str, &'static str) {
    match name {
        "altitude_m" => ("Altitude", "h [m]", ""),
        "lateral_offset_m" => ("Lateral offset from the nominal ground track", "offset [m]", ""),
        "delta_a_cmd_m" => ("Asymmetric deflection commanded", "δa [m]", ""),
        "nav_position_error_m" => ("Navigation position error", "error [m]", ""),
        "nav_velocity_error_mps" => ("Navigation velocity error", "error [m/s]", ""),
        "nav_heading_error_deg" => ("Navigation heading error", "error [deg]", ""),
        "wind_prediction_error_pct" => ("Wind forward-prediction error", "error [%]", " (thesis Fig. 13.12)"),
        "density_error_pct" => ("Density estimation percentage error", "e [%]", " (thesis Fig. 13.14)"),
        "camera_alpha_x_mrad" => ("Camera pointing α_x", "α_x [mrad]", ""),
        "camera_alpha_y_mrad" => ("Camera pointing α_y", "α_y [mrad]", ""),
        "wind_error_mps" => ("Wind estimation error", "error [m/s]", ""),
        "wind_error_predicted_mps" => ("Predicted wind estimation error", "error [m/s]", ""),
        _ => ("Campaign channel", "value", ""),
    }
}

fn runs_note(curves: &Curves) -> String {
    let finite: Vec<f64> = curves.runs.iter().copied().filter(|r| r.is_finite()).collect();
    match (finite.first(), finite.last()) {
        (Some(a), Some(b)) if a != b => format!("{a} runs at t = 0, {b} at the last step (runs that landed drop out)"),
        (Some(a), _) => format!("{a} runs at every step"),
        _ => "runs per step not recorded".to_owned(),
    }
}

/// Draw the Monte Carlo curves of the campaign directory `dir` (its `curves.csv`, and
/// the scenario name from `aggregate.json` when readable) into `out_dir`: `wind_error`
/// (mean/min/max of the wind-estimation error with the mean predicted error, thesis
/// Fig. 13.4/13.8) and one mean/min/max figure per other channel of
/// [`CHANNELS`] that has data.
pub fn plot_campaign(dir: &Path, out_dir: &Path) -> Result<PlotReport, PlotError> {
    let font = ensure_font()?;
    if !dir.is_dir() {
        return Err(PlotError::Campaign {
            path: dir.to_owned(),
            reason: if dir.exists() {
                "not a directory"
            } else {
                "no such directory"
            }
            .to_owned(),
            help: CAMPAIGN_HELP,
        });
    }
    let curves_path = dir.join("curves.csv");
    if !curves_path.is_file() {
        return Err(PlotError::Campaign {
            path: dir.to_owned(),
            reason: "no curves.csv in the campaign directory".to_owned(),
            help: CAMPAIGN_HELP,
        });
    }
    let mut inputs = Inputs::new();
    inputs
        .add("the campaign's", &curves_path)
        .add("the campaign's", &dir.join("aggregate.json"));
    let curves = read_curves(&curves_path)?;
    let scenario = std::fs::read_to_string(dir.join("aggregate.json"))
        .ok()
        .and_then(|s| serde_json::from_str::<serde_json::Value>(&s).ok())
        .and_then(|v| v.get("scenario").and_then(|s| s.as_str()).map(str::to_owned))
        .unwrap_or_else(|| {
            dir.file_name()
                .map_or_else(|| dir.display().to_string(), |n| n.to_string_lossy().into_owned())
        });

    let mut planned = vec![campaign_wind_error(&curves, &scenario)];
    for name in CHANNELS {
        if name == "wind_error_mps" || name == "wind_error_predicted_mps" {
            continue;
        }
        planned.push(campaign_channel(&curves, &scenario, name));
    }
    let (figures, skipped) = draw_all(planned, font, out_dir, &inputs)?;
    Ok(PlotReport {
        source: dir.to_owned(),
        out_dir: out_dir.to_owned(),
        scenario,
        figures,
        skipped,
        ground_track_end: None,
        damage: None,
        font: font.path.clone(),
    })
}

fn mean_min_max_panel(curves: &Curves, cols: &[Vec<f64>; 3], title: &str, y_label: &str) -> Panel {
    let t = &curves.time_s;
    let [mean, min, max] = cols;
    Panel::new(title, "Time [s]", y_label)
        .band(Band::vertical(
            "",
            GREY,
            t.iter().zip(min).zip(max).map(|((&t, &lo), &hi)| (t, lo, hi)),
        ))
        .line(Line::series("min/max error", GREY, t.iter().copied().zip(min.iter().copied())).thin_stroke())
        .line(Line::series("", GREY, t.iter().copied().zip(max.iter().copied())).thin_stroke())
        .line(Line::series(
            "average error",
            BLUE,
            t.iter().copied().zip(mean.iter().copied()),
        ))
}

fn campaign_wind_error(curves: &Curves, scenario: &str) -> Planned {
    const NAME: &str = "wind_error";
    const TITLE: &str = "Monte Carlo simulation of wind field estimation";
    let Some(cols) = curves.channel("wind_error_mps") else {
        return skip(NAME, TITLE, "curves.csv has no wind_error_mps_mean/_min/_max columns");
    };
    if !cols[0].iter().any(|v| v.is_finite()) {
        return skip(
            NAME,
            TITLE,
            "the campaign's runs have no wind estimate (wind_error_mps is NaN in every row)",
        );
    }
    let mut panel = mean_min_max_panel(curves, cols, TITLE, "error [m/s]");
    let predicted = curves.channel("wind_error_predicted_mps").map(|p| {
        Line::series(
            "predicted error",
            ORANGE,
            curves.time_s.iter().copied().zip(p[0].iter().copied()),
        )
    });
    let has_predicted = predicted.as_ref().is_some_and(|l| !l.is_empty());
    if let Some(l) = predicted {
        panel = panel.line(l);
    }
    figure(
        NAME,
        &format!("Wind estimation error — {scenario} (Monte Carlo)"),
        format!(
            "Norm of the wind-estimation error over the runs of the campaign per 1 s step: average, and min/max (grey band) (thesis Fig. 13.4, 13.8); {}; {}. From curves.csv.",
            if has_predicted {
                "orange: the predicted 1-σ error of 13.14, averaged over the runs"
            } else {
                "no predicted error recorded"
            },
            runs_note(curves)
        ),
        vec![panel],
    )
}

fn campaign_channel(curves: &Curves, scenario: &str, name: &'static str) -> Planned {
    let (title, y_label, reference) = channel_info(name);
    let Some(cols) = curves.channel(name) else {
        return skip(name, title, format!("curves.csv has no {name}_mean/_min/_max columns"));
    };
    if !cols[0].iter().any(|v| v.is_finite()) {
        return skip(
            name,
            title,
            format!("the channel does not apply to this campaign ({name} is NaN in every row)"),
        );
    }
    let mut panel = mean_min_max_panel(curves, cols, title, y_label);
    // Not an error channel: plain labels.
    if !name.contains("error") {
        for l in &mut panel.lines {
            l.label = l.label.replace(" error", "");
        }
    }
    figure(
        name,
        &format!("{title} — {scenario} (Monte Carlo)"),
        format!(
            "{title} over the runs of the campaign per 1 s step: mean, and min/max (grey band){reference}; {}. Channel {name} of curves.csv.",
            runs_note(curves)
        ),
        vec![panel],
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn split_and_thin() {
        let pts = vec![(0.0, 1.0), (1.0, f64::NAN), (2.0, 2.0), (3.0, 3.0)];
        assert_eq!(
            split_finite(pts, None),
            vec![vec![(0.0, 1.0)], vec![(2.0, 2.0), (3.0, 3.0)]]
        );
        let wrap = vec![(0.0, 170.0), (1.0, 179.0), (2.0, -178.0)];
        assert_eq!(split_finite(wrap, Some(180.0)).len(), 2);
        let long: Vec<Pt> = (0..100_000).map(|i| (f64::from(i), f64::from(i % 7))).collect();
        let t = min_max(&long, 1000);
        assert!(t.len() <= 1004, "{}", t.len());
        assert_eq!(t.first(), long.first());
        assert_eq!(t.last(), long.last());
        assert!(t.iter().any(|p| p.1 == 6.0) && t.iter().any(|p| p.1 == 0.0));
        let s = stride(&long, 1000);
        assert!(s.len() <= 1001 && s.last() == long.last());
    }

    #[test]
    fn ticks() {
        assert_eq!(tick(40000.0, 1e4), "40000");
        assert_eq!(tick(0.1, 1.0), "0.1");
        assert_eq!(tick(-0.0, 1.0), "0");
        assert_eq!(tick(-1.11e-16, 1.0), "0");
        assert_eq!(tick(2.5e-5, 1e-4), "2.50e-5");
    }
}
