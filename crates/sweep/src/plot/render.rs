//! Drawing a [`Figure`] with plotters, as SVG (text kept as `<text>`) and
//! as PNG (an RGB buffer encoded with `png`), each written atomically. The
//! font is DejaVu Sans, embedded (`crates/sweep/assets/DejaVuSans.ttf`, its
//! licence beside it) and registered as plotters' `sans-serif`, so a machine
//! without system fonts draws the same picture.

use super::figures::{Figure, Legend, Line, Marker, Panel, Style};
use super::PlotError;
use crate::output::atomic::write_atomically;
use plotters::coord::ranged1d::{Ranged, ValueFormatter};
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

static FONT: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");

/// Width of a figure (px).
pub const WIDTH: u32 = 1000;
/// Height of one panel (px).
pub const PANEL_HEIGHT: u32 = 520;
/// Height of the title band (px).
pub const TITLE_HEIGHT: u32 = 50;

const X_LABEL_AREA: u32 = 50;
const Y_LABEL_AREA: u32 = 95;
const MARGIN: u32 = 15;
const CAPTION: u32 = 30;

fn register_font() -> Result<(), String> {
    static DONE: OnceLock<Result<(), String>> = OnceLock::new();
    DONE.get_or_init(|| {
        plotters::style::register_font("sans-serif", FontStyle::Normal, FONT)
            .map_err(|_| "the embedded DejaVu Sans font cannot be read".to_string())
    })
    .clone()
}

/// Pixel size of figure `fig`.
pub fn size(fig: &Figure) -> (u32, u32) {
    (
        WIDTH,
        TITLE_HEIGHT + PANEL_HEIGHT * fig.panels.len().max(1) as u32,
    )
}

/// Writes `out/<name>.png` and `out/<name>.svg`; returns their paths.
pub fn write(fig: &Figure, out: &Path) -> Result<Vec<PathBuf>, PlotError> {
    let rerr = |m: String| PlotError::Render {
        figure: fig.name.clone(),
        message: m,
    };
    register_font().map_err(rerr)?;
    let (w, h) = size(fig);
    // draw both first, so that nothing is written if drawing fails
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (w, h)).into_drawing_area();
        draw(&root, fig, false).map_err(rerr)?;
        root.present().map_err(|e| rerr(e.to_string()))?;
    }
    let mut rgb = vec![255u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        draw(&root, fig, true).map_err(rerr)?;
        root.present().map_err(|e| rerr(e.to_string()))?;
    }
    if let Err(e) = std::fs::create_dir_all(out) {
        return Err(PlotError::Write {
            path: out.display().to_string(),
            message: e.to_string(),
        });
    }
    let png_path = out.join(format!("{}.png", fig.name));
    let svg_path = out.join(format!("{}.svg", fig.name));
    let werr = |p: &Path| {
        let p = p.display().to_string();
        move |e: std::io::Error| PlotError::Write {
            path: p.clone(),
            message: e.to_string(),
        }
    };
    write_atomically(&png_path, werr(&png_path), |mut file| {
        encode_png(&mut file, &rgb, w, h).map_err(|m| PlotError::Write {
            path: png_path.display().to_string(),
            message: m,
        })?;
        Ok(file)
    })?;
    write_atomically(&svg_path, werr(&svg_path), |mut file| {
        use std::io::Write;
        file.write_all(svg.as_bytes()).map_err(werr(&svg_path))?;
        Ok(file)
    })?;
    Ok(vec![png_path, svg_path])
}

fn encode_png(
    w: &mut impl std::io::Write,
    rgb: &[u8],
    width: u32,
    height: u32,
) -> Result<(), String> {
    let mut enc = png::Encoder::new(w, width, height);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    enc.set_compression(png::Compression::Best);
    enc.set_adaptive_filter(png::AdaptiveFilterType::Adaptive);
    let mut wr = enc.write_header().map_err(|e| e.to_string())?;
    wr.write_image_data(rgb).map_err(|e| e.to_string())?;
    wr.finish().map_err(|e| e.to_string())
}

/// `segments`: draw solid lines segment by segment (the bitmap backend joins
/// the segments of a wide polyline with unlimited miters, which shoot out
/// as spikes where a curve turns sharply; SVG viewers limit them).
fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    fig: &Figure,
    segments: bool,
) -> Result<(), String> {
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
    root.fill(&WHITE).map_err(e)?;
    let (top, body) = root.split_vertically(TITLE_HEIGHT);
    top.titled(&fig.title, ("sans-serif", 22)).map_err(e)?;
    let n = fig.panels.len().max(1);
    for (area, panel) in body.split_evenly((n, 1)).iter().zip(&fig.panels) {
        draw_panel(area, panel, segments)?;
    }
    Ok(())
}

/// Range of the finite values of `v`, padded by `pad` of its span (a
/// degenerate span is widened).
fn range(v: impl Iterator<Item = f64>, pad: f64) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for x in v.filter(|x| x.is_finite()) {
        lo = lo.min(x);
        hi = hi.max(x);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo <= f64::EPSILON * hi.abs().max(lo.abs()) {
        let d = if lo == 0.0 { 1.0 } else { 0.05 * lo.abs() };
        return (lo - d, hi + d);
    }
    let d = (hi - lo) * pad;
    (lo - d, hi + d)
}

/// Tick label on an axis whose largest magnitude is `scale`: plain for
/// moderate scales, scientific otherwise (one style per axis); rounding
/// noise around zero prints as 0.
fn tick(v: f64, scale: f64) -> String {
    let a = v.abs();
    if a <= 1e-9 * scale || a == 0.0 {
        "0".into()
    } else if !(1e-2..1e5).contains(&scale) {
        let s = format!("{v:.2e}");
        // 1.00e-6 → 1e-6
        match s.split_once('e') {
            Some((m, x)) => {
                let m = m.trim_end_matches('0').trim_end_matches('.');
                format!("{m}e{x}")
            }
            None => s,
        }
    } else {
        let s = format!("{v:.4}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        s.to_string()
    }
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    p: &Panel,
    segments: bool,
) -> Result<(), String> {
    let pts = || p.lines.iter().flat_map(|l| l.points.iter());
    // markers at the ends of the x range would be cut in half: pad then
    let markers = p
        .lines
        .iter()
        .any(|l| matches!(l.style, Style::Markers(_) | Style::OpenMarkers(_)));
    let (mut x0, mut x1) = range(
        pts().map(|q| q.0),
        if p.equal_axes || markers { 0.04 } else { 0.0 },
    );
    let mut b = ChartBuilder::on(area);
    b.margin(MARGIN)
        .x_label_area_size(X_LABEL_AREA)
        .y_label_area_size(Y_LABEL_AREA);
    if let Some(c) = &p.caption {
        b.caption(c, ("sans-serif", 17));
    }
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
    if p.log_y {
        let (lo, hi) = range(pts().map(|q| q.1).filter(|y| *y > 0.0), 0.0);
        // room above the data for the legend
        // whole decades (plotters labels the decades it holds), with room
        // above the data for the legend
        let (lo, hi) = if lo > 0.0 {
            (
                10f64.powf((lo / 1.2).log10().floor()),
                10f64.powf((hi * 2.0).log10().ceil()),
            )
        } else {
            (1e-9, 1.0)
        };
        let mut chart = b
            .build_cartesian_2d(x0..x1, (lo..hi).log_scale())
            .map_err(e)?;
        series(&mut chart, p, segments)
    } else {
        let (mut y0, mut y1) = range(pts().map(|q| q.1), 0.05);
        if p.equal_axes {
            let (w, h) = area.dim_in_pixel();
            let pw = w.saturating_sub(2 * MARGIN + Y_LABEL_AREA).max(1) as f64;
            let caption = if p.caption.is_some() { CAPTION } else { 0 };
            let ph = h.saturating_sub(2 * MARGIN + X_LABEL_AREA + caption).max(1) as f64;
            let s = ((x1 - x0) / pw).max((y1 - y0) / ph);
            let (cx, cy) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
            (x0, x1) = (cx - s * pw / 2.0, cx + s * pw / 2.0);
            (y0, y1) = (cy - s * ph / 2.0, cy + s * ph / 2.0);
        }
        let mut chart = b.build_cartesian_2d(x0..x1, y0..y1).map_err(e)?;
        series(&mut chart, p, segments)
    }
}

fn rgb(l: &Line) -> RGBColor {
    RGBColor(l.color.0, l.color.1, l.color.2)
}

fn series<'a, DB, Y>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<RangedCoordf64, Y>>,
    p: &Panel,
    segments: bool,
) -> Result<(), String>
where
    DB: DrawingBackend + 'a,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
    let xr = chart.x_range();
    let yr = chart.y_range();
    let (xs, ys) = (
        xr.start.abs().max(xr.end.abs()),
        if p.log_y {
            0.0
        } else {
            yr.start.abs().max(yr.end.abs())
        },
    );
    let fx = move |v: &f64| tick(*v, xs);
    let log = p.log_y;
    let fy = move |v: &f64| {
        // on a log axis only 1, 2 and 5 of each decade are labelled
        if log && *v > 0.0 {
            let m = *v / 10f64.powf(v.log10().floor());
            if ![1.0, 2.0, 5.0].iter().any(|k| (m - k).abs() < 1e-6) {
                return String::new();
            }
        }
        tick(*v, ys)
    };
    chart
        .configure_mesh()
        .x_desc(p.x_label.as_str())
        .y_desc(p.y_label.as_str())
        .x_label_formatter(&fx)
        .y_label_formatter(&fy)
        .y_labels(if p.log_y { 20 } else { 10 })
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 16))
        .light_line_style(RGBColor(246, 246, 246))
        .bold_line_style(RGBColor(215, 215, 215))
        .draw()
        .map_err(e)?;
    let mut labelled = false;
    for l in &p.lines {
        if l.points.is_empty() && l.label.is_none() {
            continue;
        }
        let c = rgb(l);
        let pts = l
            .points
            .iter()
            .copied()
            .filter(|q| q.0.is_finite() && q.1.is_finite());
        let anno = match l.style {
            Style::Solid if segments => {
                let v: Vec<(f64, f64)> = pts.collect();
                chart
                    .draw_series(
                        v.windows(2)
                            .map(|w| PathElement::new(vec![w[0], w[1]], c.stroke_width(2))),
                    )
                    .map_err(e)?
            }
            Style::Solid => chart
                .draw_series(LineSeries::new(pts, c.stroke_width(2)))
                .map_err(e)?,
            Style::Dashed => chart
                .draw_series(DashedLineSeries::new(pts, 8, 5, c.stroke_width(2)))
                .map_err(e)?,
            Style::ThinDashed => chart
                .draw_series(DashedLineSeries::new(pts, 5, 4, c.stroke_width(1)))
                .map_err(e)?,
            Style::Markers(m) | Style::OpenMarkers(m) => {
                let st = if matches!(l.style, Style::Markers(_)) && m != Marker::Cross {
                    c.filled()
                } else {
                    c.stroke_width(2)
                };
                match m {
                    Marker::Circle => chart
                        .draw_series(pts.map(|q| Circle::new(q, 5, st)))
                        .map_err(e)?,
                    Marker::Cross => chart
                        .draw_series(pts.map(|q| Cross::new(q, 6, st)))
                        .map_err(e)?,
                    Marker::Triangle => chart
                        .draw_series(pts.map(|q| TriangleMarker::new(q, 6, st)))
                        .map_err(e)?,
                }
            }
        };
        if let Some(label) = &l.label {
            labelled = true;
            let anno = anno.label(label.as_str());
            match l.style {
                Style::Solid => {
                    anno.legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 24, y)], c.stroke_width(2))
                    });
                }
                Style::Dashed => {
                    anno.legend(move |(x, y)| {
                        DashedPathElement::new(vec![(x, y), (x + 24, y)], 6, 4, c.stroke_width(2))
                    });
                }
                Style::ThinDashed => {
                    anno.legend(move |(x, y)| {
                        DashedPathElement::new(vec![(x, y), (x + 24, y)], 4, 3, c.stroke_width(1))
                    });
                }
                Style::Markers(Marker::Circle) => {
                    anno.legend(move |(x, y)| Circle::new((x + 12, y), 5, c.filled()));
                }
                Style::OpenMarkers(Marker::Circle) => {
                    anno.legend(move |(x, y)| Circle::new((x + 12, y), 5, c.stroke_width(2)));
                }
                Style::Markers(Marker::Cross) | Style::OpenMarkers(Marker::Cross) => {
                    anno.legend(move |(x, y)| Cross::new((x + 12, y), 6, c.stroke_width(2)));
                }
                Style::Markers(Marker::Triangle) => {
                    anno.legend(move |(x, y)| TriangleMarker::new((x + 12, y), 6, c.filled()));
                }
                Style::OpenMarkers(Marker::Triangle) => {
                    anno.legend(move |(x, y)| {
                        TriangleMarker::new((x + 12, y), 6, c.stroke_width(2))
                    });
                }
            }
        }
    }
    if labelled {
        chart
            .configure_series_labels()
            .position(match p.legend {
                Legend::UpperRight => SeriesLabelPosition::UpperRight,
                Legend::LowerRight => SeriesLabelPosition::LowerRight,
                Legend::UpperLeft => SeriesLabelPosition::UpperLeft,
                Legend::LowerLeft => SeriesLabelPosition::LowerLeft,
            })
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(160, 160, 160))
            .label_font(("sans-serif", 14))
            .draw()
            .map_err(e)?;
    }
    Ok(())
}
