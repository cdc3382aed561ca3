//! The PNG backend: plotters' bitmap backend with the figures' font for its text (each
//! glyph placed by its own bounds) and wide lines drawn with round joins.

use std::path::PathBuf;
use std::sync::OnceLock;

use ab_glyph::{Font as _, FontRef, PxScale, ScaleFont as _};
use plotters::backend::RGBPixel;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};
use plotters::style::FontStyle;
use plotters_backend::{BackendColor, BackendCoord, BackendStyle, BackendTextStyle, DrawingErrorKind};

use super::figure::FAMILY;
use super::{PlotError, FONT_ENV, FONT_PATHS};

/// The font of the figures: where it was read from and its bytes (kept for the process).
pub(super) struct LoadedFont {
    pub(super) path: PathBuf,
    pub(super) bytes: &'static [u8],
}

static FONT: OnceLock<Result<LoadedFont, String>> = OnceLock::new();

/// Register the font once per process; the font, or why none could be had.
pub(super) fn ensure_font() -> Result<&'static LoadedFont, PlotError> {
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

/// The RGB bitmap backend with two repairs of plotters 0.3.7's defaults:
/// - text: each glyph placed by its own pixel bounds (plotters' ab_glyph drawing drops the
///   left side bearing, so "10" came out as "1 0");
/// - lines wider than 1 px: drawn segment by segment with round joins (the default
///   polygonizes the path with miter joins, which spike far out of the chart at the sharp
///   reversals of min/max-thinned data).
pub(super) struct PngBackend<'a> {
    pub(super) inner: BitMapBackend<'a, RGBPixel>,
    pub(super) font: FontRef<'static>,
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
