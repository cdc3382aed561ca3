//! Drawing a figure on a plotters backend, and writing its PNG and SVG files.

use std::path::{Path, PathBuf};

use ab_glyph::FontRef;
use plotters::backend::RGBPixel;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::backend::{LoadedFont, PngBackend};
use super::figure::{
    Body, Extent, FigureSpec, Panel, Planned, Trajectory3d, BLUE, CAPTION_LINE_HEIGHT, DARK, FAMILY, GREEN, GREY,
    ORANGE, PANEL_HEIGHT, TITLE_HEIGHT, WIDTH,
};
use super::sampling::{tick, wrap_text};
use super::{FigureRecord, PlotError, SkippedFigure};
use crate::outputs::Inputs;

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
    for sc in &panel.scatters {
        let c = sc.color;
        let drawn = chart.draw_series(sc.points.iter().map(|&p| {
            EmptyElement::at(p) + Circle::new((0, 0), 4, c.filled()) + Circle::new((0, 0), 4, stroke(BLACK, 1))
        }))?;
        if !sc.label.is_empty() {
            labelled = true;
            drawn
                .label(sc.label.as_str())
                .legend(move |(x, y)| Circle::new((x + 11, y), 4, c.filled()));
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
pub(super) fn draw_all(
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
