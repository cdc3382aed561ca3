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
//!
//! [`load_flight`]: crate::review::load_flight

mod backend;
mod campaign;
mod draw;
mod figure;
mod flight;
mod sampling;

use std::fmt;
use std::io;
use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::review::ReviewError;

pub use campaign::plot_campaign;
pub use flight::plot_log;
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
