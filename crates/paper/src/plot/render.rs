//! Drawing a [`Figure`] with plotters, as SVG (text kept as `<text>`) and
//! as PNG (an RGB buffer encoded with `png`), each written atomically.
//!
//! * Font: DejaVu Sans, embedded (`crates/paper/assets/DejaVuSans.ttf`, its
//!   licence beside it): the PNG is drawn with it on any machine, and the
//!   layout of both files is measured with it. The SVG references it by name
//!   ([`FONT_FAMILY`]) rather than embedding it (see there).
//! * PNG: drawn at [`SUPERSAMPLE`] times the size (every length and font
//!   scaled with it) and box-filtered down, so lines and text are
//!   antialiased (plotters' bitmap backend draws aliased lines).
//! * Axes: a label ending in a unit, "tip deflection (mm)", is rescaled to
//!   the SI prefix that suits the data ([`scale_unit`]); tick labels are
//!   plain decimals on such axes.
//! * Legend: in the first corner of the plot, the panel's own first, whose
//!   box covers no curve; if none is free, the y range grows until the top
//!   corners are.
//! * Headline: the second line of a figure's title (after `\n`), the
//!   figure's key number, is printed below the title.

use super::figures::{Figure, Legend, Line, Marker, Panel, Style};
use super::PlotError;
use flexlink_results::atomic::write_atomically;
use plotters::coord::ranged1d::{Ranged, ValueFormatter};
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::element::{DashedPathElement, MultiLineText};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

static FONT: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");

/// The font family of every text element, in the SVG too. Referenced, not
/// embedded: the embedded font as base64 would add about 1 MB to every SVG
/// (no subsetter is at hand), and the figures in docs/ are meant to stay
/// small and diffable. DejaVu Sans, whose metrics the layout uses, ships
/// with most Linux systems; Bitstream Vera Sans is its parent with the same
/// metrics; Verdana (Windows, macOS) is the closest widely installed face in
/// width; `sans-serif` is the last resort.
pub const FONT_FAMILY: &str = "DejaVu Sans, Bitstream Vera Sans, Verdana, sans-serif";

/// Width of a figure (px).
pub const WIDTH: u32 = 1000;
/// Height of one panel (px).
pub const PANEL_HEIGHT: u32 = 520;
/// Height of the title band (px).
pub const TITLE_HEIGHT: u32 = 50;
/// Extra height of the title band when the figure has a headline (px).
pub const HEADLINE_HEIGHT: u32 = 24;
/// The PNG is drawn this many times larger and box-filtered down.
pub const SUPERSAMPLE: u32 = 3;

const X_LABEL_AREA: u32 = 50;
const Y_LABEL_AREA: u32 = 95;
const MARGIN: u32 = 15;
/// Legend: room for the line sample, inner margin, inset from the frame
/// (plotters' own inset), clearance kept from the curves (px).
const LEGEND_SAMPLE: i32 = 30;
const LEGEND_MARGIN: i32 = 10;
const LEGEND_INSET: f64 = 5.0;
const LEGEND_CLEARANCE: f64 = 6.0;

fn register_font() -> Result<(), String> {
    static DONE: OnceLock<Result<(), String>> = OnceLock::new();
    DONE.get_or_init(|| {
        for name in [FONT_FAMILY, "sans-serif"] {
            plotters::style::register_font(name, FontStyle::Normal, FONT)
                .map_err(|_| "the embedded DejaVu Sans font cannot be read".to_string())?;
        }
        Ok(())
    })
    .clone()
}

/// `fig`'s title and its headline (the text after the first newline).
fn title_parts(fig: &Figure) -> (&str, Option<&str>) {
    match fig.title.split_once('\n') {
        Some((t, h)) => (t, Some(h.trim()).filter(|h| !h.is_empty())),
        None => (fig.title.as_str(), None),
    }
}

fn title_height(fig: &Figure) -> u32 {
    TITLE_HEIGHT + title_parts(fig).1.map_or(0, |_| HEADLINE_HEIGHT)
}

/// Pixel size of figure `fig` (both files).
pub fn size(fig: &Figure) -> (u32, u32) {
    (
        WIDTH,
        title_height(fig) + PANEL_HEIGHT * fig.panels.len().max(1) as u32,
    )
}

// ---------------------------------------------------------------- units

/// SI prefixes, largest first, as powers of ten.
const PREFIXES: [(&str, i32); 8] = [
    ("G", 9),
    ("M", 6),
    ("k", 3),
    ("", 0),
    ("m", -3),
    ("µ", -6),
    ("n", -9),
    ("p", -12),
];

/// Units that take a prefix (longest first where one ends another).
const BASES: [&str; 8] = ["rad", "Hz", "Pa", "m", "s", "N", "J", "W"];

/// `unit` as (power of ten of its prefix, base unit): "mm" → (−3, "m").
fn parse_unit(unit: &str) -> Option<(i32, &str)> {
    BASES.iter().find_map(|base| {
        let prefix = unit.strip_suffix(base)?;
        let prefix = if prefix == "u" { "µ" } else { prefix };
        PREFIXES
            .iter()
            .find(|p| p.0 == prefix)
            .map(|p| (p.1, &unit[unit.len() - base.len()..]))
    })
}

/// The SI prefix for values of largest magnitude `magnitude` in `unit`:
/// the largest prefix under which that magnitude is at least 0.1 (so 0.5 s
/// stays in s, 4e-3 mm becomes 4 µm). Returns the factor that takes values
/// in `unit` to the new unit, and the new unit. A unit without an SI base
/// (%, a count) or a magnitude that is zero or not finite keeps the unit.
pub fn scale_unit(magnitude: f64, unit: &str) -> (f64, String) {
    let keep = (1.0, unit.to_string());
    let Some((from, base)) = parse_unit(unit) else {
        return keep;
    };
    if !(magnitude.is_finite() && magnitude > 0.0) {
        return keep;
    }
    let in_base = magnitude * 10f64.powi(from);
    let (name, to) = PREFIXES
        .iter()
        .find(|p| in_base * 10f64.powi(-p.1) >= 0.1 * (1.0 - 1e-9))
        .unwrap_or(&PREFIXES[PREFIXES.len() - 1]);
    (10f64.powi(from - to), format!("{name}{base}"))
}

/// An axis label split into its text and the unit in its final
/// parentheses: "tip deflection (mm)" → ("tip deflection ", "mm").
fn split_label(label: &str) -> Option<(&str, &str)> {
    let inner = label.strip_suffix(')')?;
    let open = inner.rfind('(')?;
    Some((&label[..open], &inner[open + 1..]))
}

/// The factor and label of an axis whose data reach `magnitude`.
fn scale_label(label: &str, magnitude: f64) -> (f64, String) {
    match split_label(label) {
        Some((text, unit)) => {
            let (f, u) = scale_unit(magnitude, unit);
            (f, format!("{text}({u})"))
        }
        None => (1.0, label.to_string()),
    }
}

/// `x` to `digits` significant digits, plain (no exponent), trailing zeros
/// dropped.
pub fn significant(x: f64, digits: i32) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let decimals = (digits - 1 - x.abs().log10().floor() as i32).clamp(0, 15) as usize;
    trim(format!("{x:.decimals$}"))
}

fn trim(s: String) -> String {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// `v` (in `unit`) with four significant digits in the unit [`scale_unit`]
/// picks for it: `quantity(4.2e-3, "mm")` is "4.2 µm".
pub fn quantity(v: f64, unit: &str) -> String {
    let (f, u) = scale_unit(v.abs(), unit);
    if u.is_empty() {
        significant(v * f, 4)
    } else {
        format!("{} {u}", significant(v * f, 4))
    }
}

/// Largest |v| over the finite values (0 if none).
fn magnitude(v: impl Iterator<Item = f64>) -> f64 {
    v.filter(|x| x.is_finite())
        .fold(0.0f64, |m, x| m.max(x.abs()))
}

/// Geometric middle of the positive finite values (0 if none): the
/// magnitude of a logarithmic axis.
fn log_magnitude(v: impl Iterator<Item = f64>) -> f64 {
    let (lo, hi) = v
        .filter(|x| x.is_finite() && *x > 0.0)
        .fold((f64::INFINITY, 0.0f64), |(l, h), x| (l.min(x), h.max(x)));
    if hi > 0.0 {
        (lo * hi).sqrt()
    } else {
        0.0
    }
}

/// `p` in the units suiting its data: points scaled, labels renamed. Equal
/// axes share one factor (both or neither are rescaled).
fn scale_panel(p: &Panel) -> Panel {
    let xs = || p.lines.iter().flat_map(|l| l.points.iter().map(|q| q.0));
    let ys = || p.lines.iter().flat_map(|l| l.points.iter().map(|q| q.1));
    let my = if p.log_y {
        log_magnitude(ys())
    } else {
        magnitude(ys())
    };
    let ((fx, x_label), (fy, y_label)) = if p.equal_axes {
        let same = split_label(&p.x_label).map(|s| s.1) == split_label(&p.y_label).map(|s| s.1);
        let m = magnitude(xs()).max(my);
        let (fx, xl) = scale_label(&p.x_label, m);
        let (fy, yl) = scale_label(&p.y_label, m);
        if same && fx == fy {
            ((fx, xl), (fy, yl))
        } else {
            ((1.0, p.x_label.clone()), (1.0, p.y_label.clone()))
        }
    } else {
        (
            scale_label(&p.x_label, magnitude(xs())),
            scale_label(&p.y_label, my),
        )
    };
    let mut s = p.clone();
    s.x_label = x_label;
    s.y_label = y_label;
    for l in &mut s.lines {
        for q in &mut l.points {
            *q = (q.0 * fx, q.1 * fy);
        }
    }
    s
}

/// Tick label of `v` on an axis over `lo..hi`: plain decimals with as many
/// places as the tick spacing needs, scientific only for magnitudes beyond
/// 1e-3..1e6 (an axis without a unit to rescale); rounding noise around
/// zero prints as 0. On a log axis only 1, 2 and 5 of a decade are labelled.
fn tick(v: f64, lo: f64, hi: f64, log: bool) -> String {
    if log {
        if !(v > 0.0) {
            return String::new();
        }
        let m = v / 10f64.powf(v.log10().floor());
        if ![1.0, 2.0, 5.0].iter().any(|k| (m - k).abs() < 1e-6) {
            return String::new();
        }
        return if (1e-3..1e6).contains(&hi) && lo >= 1e-4 {
            significant(v, 1)
        } else {
            scientific(v)
        };
    }
    let scale = lo.abs().max(hi.abs());
    if v.abs() <= 1e-9 * scale || v == 0.0 {
        return "0".into();
    }
    if !(1e-3..1e6).contains(&scale) {
        return scientific(v);
    }
    let step = (hi - lo).abs() / 10.0;
    let places = if step > 0.0 {
        (1.0 - step.log10().floor()).clamp(0.0, 12.0) as usize
    } else {
        4
    };
    trim(format!("{v:.places$}"))
}

/// 1.00e-6 → 1e-6.
fn scientific(v: f64) -> String {
    let s = format!("{v:.2e}");
    match s.split_once('e') {
        Some((m, x)) => format!("{}e{x}", trim(m.to_string())),
        None => s,
    }
}

// --------------------------------------------------------------- layout

/// Where a panel is drawn, decided once (at 1×) for both files.
#[derive(Clone, Debug)]
struct Layout {
    /// The panel in the rescaled units.
    panel: Panel,
    x: (f64, f64),
    y: (f64, f64),
    /// Top-left corner of the legend box in plot-area pixels at 1× (None:
    /// no legend).
    legend: Option<(i32, i32)>,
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

/// The chart builder of panel `p` on `area`, every length times `k`.
fn builder<'a, 'b, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    p: &'b Panel,
    k: u32,
) -> ChartBuilder<'a, 'b, DB> {
    let mut b = ChartBuilder::on(area);
    b.margin(MARGIN * k)
        .x_label_area_size(X_LABEL_AREA * k)
        .y_label_area_size(Y_LABEL_AREA * k);
    if let Some(c) = &p.caption {
        b.caption(c, (FONT_FAMILY, 17 * k));
    }
    b
}

/// Size of the plotting area of panel `p` at 1× (px).
fn plot_dims(p: &Panel) -> Result<(u32, u32), String> {
    let mut s = String::new();
    let root = SVGBackend::with_string(&mut s, (WIDTH, PANEL_HEIGHT)).into_drawing_area();
    let chart = builder(&root, p, 1)
        .build_cartesian_2d(0.0..1.0, 0.0..1.0)
        .map_err(|e| e.to_string())?;
    Ok(chart.plotting_area().dim_in_pixel())
}

fn legend_font(k: u32) -> TextStyle<'static> {
    (FONT_FAMILY, 14 * k).into_font().into()
}

/// Size of `p`'s legend box at 1× (None: nothing labelled), as plotters
/// lays it out.
fn legend_size(p: &Panel) -> Result<Option<(i32, i32)>, String> {
    let font = legend_font(1);
    let mut text = MultiLineText::<_, &str>::new((0, 0), &font);
    let mut any = false;
    for l in p.lines.iter() {
        if let Some(label) = &l.label {
            text.push_line(label.as_str());
            any = true;
        }
    }
    if !any {
        return Ok(None);
    }
    let (w, h) = text.estimate_dimension().map_err(|e| e.to_string())?;
    Ok(Some((
        w + LEGEND_SAMPLE + 2 * LEGEND_MARGIN,
        h + 2 * LEGEND_MARGIN,
    )))
}

/// Top-left corner of a `size` legend in `corner` of a `plot` area.
fn legend_origin(corner: Legend, plot: (u32, u32), size: (i32, i32)) -> (i32, i32) {
    let inset = LEGEND_INSET as i32;
    let right = plot.0 as i32 - size.0 - inset;
    let bottom = plot.1 as i32 - size.1 - inset;
    match corner {
        Legend::UpperLeft => (inset, inset),
        Legend::UpperRight => (right, inset),
        Legend::LowerLeft => (inset, bottom),
        Legend::LowerRight => (right, bottom),
    }
}

/// A segment in plot-area pixels (a marker is a point: both ends equal).
type Seg = ((f64, f64), (f64, f64));

/// The curves of `p` over ranges `x`, `y` in plot-area pixels (y down).
fn pixel_segments(p: &Panel, x: (f64, f64), y: (f64, f64), plot: (u32, u32)) -> Vec<Seg> {
    let (w, h) = (plot.0 as f64, plot.1 as f64);
    let ty = |v: f64| if p.log_y { v.log10() } else { v };
    let (ly0, ly1) = (ty(y.0), ty(y.1));
    let px = |q: &(f64, f64)| {
        (
            (q.0 - x.0) / (x.1 - x.0) * w,
            h - (ty(q.1) - ly0) / (ly1 - ly0) * h,
        )
    };
    let mut out = Vec::new();
    for l in &p.lines {
        let pts: Vec<(f64, f64)> = l
            .points
            .iter()
            .filter(|q| q.0.is_finite() && q.1.is_finite() && (!p.log_y || q.1 > 0.0))
            .map(px)
            .collect();
        if matches!(l.style, Style::Markers(_) | Style::OpenMarkers(_)) || pts.len() == 1 {
            out.extend(pts.iter().map(|&a| (a, a)));
        } else {
            out.extend(pts.windows(2).map(|s| (s[0], s[1])));
        }
    }
    out
}

/// Whether segment `s` meets the rectangle `r` = (x0, y0, x1, y1)
/// (Liang–Barsky clipping).
fn meets(s: Seg, r: (f64, f64, f64, f64)) -> bool {
    let ((ax, ay), (bx, by)) = s;
    let (dx, dy) = (bx - ax, by - ay);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [
        (-dx, ax - r.0),
        (dx, r.2 - ax),
        (-dy, ay - r.1),
        (dy, r.3 - ay),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return false;
            }
        } else {
            let t = q / p;
            if p < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
        }
    }
    t0 <= t1
}

/// How many segments come within the clearance of a `size` legend box at
/// `origin`.
fn hits(segs: &[Seg], origin: (i32, i32), size: (i32, i32)) -> usize {
    let c = LEGEND_CLEARANCE;
    let r = (
        origin.0 as f64 - c,
        origin.1 as f64 - c,
        (origin.0 + size.0) as f64 + c,
        (origin.1 + size.1) as f64 + c,
    );
    segs.iter().filter(|s| meets(**s, r)).count()
}

/// The corners in the order they are tried: `preferred` first.
fn corners(preferred: Legend) -> impl Iterator<Item = Legend> {
    let rest = [
        Legend::UpperRight,
        Legend::UpperLeft,
        Legend::LowerRight,
        Legend::LowerLeft,
    ];
    std::iter::once(preferred).chain(rest.into_iter().filter(move |c| *c != preferred))
}

/// The corner for a `size` legend: the first free one in [`corners`]
/// order, else the one meeting the fewest segments; with its hit count.
fn best_corner(
    segs: &[Seg],
    plot: (u32, u32),
    size: (i32, i32),
    preferred: Legend,
) -> (Legend, usize) {
    let mut best = (preferred, usize::MAX);
    for c in corners(preferred) {
        let n = hits(segs, legend_origin(c, plot, size), size);
        if n == 0 {
            return (c, 0);
        }
        if n < best.1 {
            best = (c, n);
        }
    }
    best
}

/// Ranges of `p` (already rescaled) with `room` pixels free above the data
/// in a `plot` area.
fn ranges(p: &Panel, plot: (u32, u32), room: f64) -> ((f64, f64), (f64, f64)) {
    let pts = || p.lines.iter().flat_map(|l| l.points.iter());
    // markers at the ends of the x range would be cut in half: pad then
    let markers = p
        .lines
        .iter()
        .any(|l| matches!(l.style, Style::Markers(_) | Style::OpenMarkers(_)));
    let pad = if p.equal_axes || markers { 0.04 } else { 0.0 };
    let (mut x0, mut x1) = range(pts().map(|q| q.0), pad);
    let (pw, ph) = (plot.0.max(1) as f64, plot.1.max(1) as f64);
    // the fraction of the height to add above the data
    let grow = if room > 0.0 && room < 0.8 * ph {
        room / (ph - room)
    } else {
        0.0
    };
    if p.log_y {
        return ((x0, x1), log_range(pts().map(|q| q.1), grow));
    }
    let (mut y0, mut y1) = range(pts().map(|q| q.1), 0.05);
    y1 += (y1 - y0) * grow;
    if p.equal_axes {
        let s = ((x1 - x0) / pw).max((y1 - y0) / ph);
        let (cx, cy) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
        (x0, x1) = (cx - s * pw / 2.0, cx + s * pw / 2.0);
        (y0, y1) = (cy - s * ph / 2.0, cy + s * ph / 2.0);
    }
    ((x0, x1), (y0, y1))
}

/// Whole decades around the positive values, grown by `grow` of the span
/// (in decades) at the top.
fn log_range(v: impl Iterator<Item = f64>, grow: f64) -> (f64, f64) {
    let (lo, hi) = range(v.filter(|y| *y > 0.0), 0.0);
    if !(lo > 0.0) {
        return (1e-9, 1.0);
    }
    let (l, h) = ((lo / 1.2).log10().floor(), (hi * 2.0).log10().ceil());
    let h = (h + (h - l) * grow).ceil();
    // a hair below the lowest decade: plotters' first label is at
    // 10^ceil(ln(start)/ln 10), which rounding can put a decade higher
    (10f64.powf(l) * (1.0 - 1e-9), 10f64.powf(h))
}

/// The layout of panel `p`: rescaled units, ranges, legend place.
fn layout(p: &Panel) -> Result<Layout, String> {
    let panel = scale_panel(p);
    let plot = plot_dims(&panel)?;
    let Some(size) = legend_size(&panel)? else {
        let (x, y) = ranges(&panel, plot, 0.0);
        return Ok(Layout {
            panel,
            x,
            y,
            legend: None,
        });
    };
    let need = size.1 as f64 + 2.0 * (LEGEND_INSET + LEGEND_CLEARANCE);
    let mut chosen = None;
    for room in [0.0, need, 1.5 * need, 2.5 * need, 4.0 * need] {
        let (x, y) = ranges(&panel, plot, room);
        let segs = pixel_segments(&panel, x, y, plot);
        let (corner, n) = best_corner(&segs, plot, size, panel.legend);
        let better = chosen.as_ref().is_none_or(|c: &(usize, _, _, _)| n < c.0);
        if better {
            chosen = Some((n, x, y, corner));
        }
        if n == 0 {
            break;
        }
    }
    let (_, x, y, corner) = chosen.ok_or("no layout")?;
    Ok(Layout {
        legend: Some(legend_origin(corner, plot, size)),
        panel,
        x,
        y,
    })
}

// -------------------------------------------------------------- drawing

/// Writes `out/<name>.png` and `out/<name>.svg`; returns their paths.
pub fn write(fig: &Figure, out: &Path) -> Result<Vec<PathBuf>, PlotError> {
    let rerr = |m: String| PlotError::Render {
        figure: fig.name.clone(),
        message: m,
    };
    register_font().map_err(rerr)?;
    let layouts = fig
        .panels
        .iter()
        .map(layout)
        .collect::<Result<Vec<_>, _>>()
        .map_err(rerr)?;
    // draw both first, so that nothing is written if drawing fails
    let svg = svg_text(fig, &layouts).map_err(rerr)?;
    let (w, h) = size(fig);
    let rgb = rgb_pixels(fig, &layouts).map_err(rerr)?;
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

fn svg_text(fig: &Figure, layouts: &[Layout]) -> Result<String, String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, size(fig)).into_drawing_area();
        draw(&root, fig, layouts, 1, false)?;
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(svg)
}

/// The figure as RGB bytes at its size: drawn [`SUPERSAMPLE`] times larger,
/// then box-filtered down.
fn rgb_pixels(fig: &Figure, layouts: &[Layout]) -> Result<Vec<u8>, String> {
    let (w, h) = size(fig);
    let k = SUPERSAMPLE;
    let mut big = vec![255u8; (w * k) as usize * (h * k) as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut big, (w * k, h * k)).into_drawing_area();
        draw(&root, fig, layouts, k, true)?;
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(downsample(&big, w as usize, h as usize, k as usize))
}

/// Averages each `k`×`k` block of an RGB image `k·w` × `k·h` into one pixel.
fn downsample(big: &[u8], w: usize, h: usize, k: usize) -> Vec<u8> {
    let mut out = vec![0u8; w * h * 3];
    let n = (k * k) as u32;
    for y in 0..h {
        for x in 0..w {
            for c in 0..3 {
                let mut s = 0u32;
                for dy in 0..k {
                    let row = (y * k + dy) * w * k;
                    for dx in 0..k {
                        s += big[(row + x * k + dx) * 3 + c] as u32;
                    }
                }
                out[(y * w + x) * 3 + c] = ((s + n / 2) / n) as u8;
            }
        }
    }
    out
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

/// Draws `fig` on `root` with every length times `k`. `segments`: draw
/// solid lines segment by segment (the bitmap backend joins the segments of
/// a wide polyline with unlimited miters, which shoot out as spikes where a
/// curve turns sharply; SVG viewers limit them).
fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    fig: &Figure,
    layouts: &[Layout],
    k: u32,
    segments: bool,
) -> Result<(), String> {
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
    root.fill(&WHITE).map_err(e)?;
    let (top, body) = root.split_vertically(title_height(fig) * k);
    let (title, headline) = title_parts(fig);
    let centre = (WIDTH * k / 2) as i32;
    let at_top = |size: u32| {
        TextStyle::from((FONT_FAMILY, size * k).into_font()).pos(Pos::new(HPos::Center, VPos::Top))
    };
    top.draw_text(title, &at_top(22), (centre, (12 * k) as i32))
        .map_err(e)?;
    if let Some(h) = headline {
        top.draw_text(h, &at_top(16), (centre, (TITLE_HEIGHT * k) as i32))
            .map_err(e)?;
    }
    let n = fig.panels.len().max(1);
    for (area, l) in body.split_evenly((n, 1)).iter().zip(layouts) {
        draw_panel(area, l, k, segments)?;
    }
    Ok(())
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    l: &Layout,
    k: u32,
    segments: bool,
) -> Result<(), String> {
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
    let mut b = builder(area, &l.panel, k);
    let (x0, x1) = l.x;
    let (y0, y1) = l.y;
    if l.panel.log_y {
        let mut chart = b
            .build_cartesian_2d(x0..x1, (y0..y1).log_scale())
            .map_err(e)?;
        series(&mut chart, l, k, segments)
    } else {
        let mut chart = b.build_cartesian_2d(x0..x1, y0..y1).map_err(e)?;
        series(&mut chart, l, k, segments)
    }
}

fn rgb(l: &Line) -> RGBColor {
    RGBColor(l.color.0, l.color.1, l.color.2)
}

fn mesh<'a, DB, Y>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<RangedCoordf64, Y>>,
    l: &Layout,
    k: u32,
) -> Result<(), String>
where
    DB: DrawingBackend + 'a,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
    let p = &l.panel;
    let ((x0, x1), (y0, y1), log) = (l.x, l.y, p.log_y);
    let fx = move |v: &f64| tick(*v, x0, x1, false);
    let fy = move |v: &f64| tick(*v, y0, y1, log);
    let k = k as i32;
    chart
        .configure_mesh()
        .x_desc(p.x_label.as_str())
        .y_desc(p.y_label.as_str())
        .x_label_formatter(&fx)
        .y_label_formatter(&fy)
        // on a log axis: 1 to 9 of each decade for up to three decades
        .y_labels(if p.log_y { 30 } else { 10 })
        .label_style((FONT_FAMILY, 14 * k))
        .axis_desc_style((FONT_FAMILY, 16 * k))
        .set_all_tick_mark_size(5 * k)
        .axis_style(BLACK.stroke_width(k as u32))
        .light_line_style(RGBColor(246, 246, 246).stroke_width(k as u32))
        .bold_line_style(RGBColor(215, 215, 215).stroke_width(k as u32))
        .draw()
        .map_err(e)
}

fn series<'a, DB, Y>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<RangedCoordf64, Y>>,
    l: &Layout,
    k: u32,
    segments: bool,
) -> Result<(), String>
where
    DB: DrawingBackend + 'a,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
    mesh(chart, l, k)?;
    for line in &l.panel.lines {
        if line.points.is_empty() && line.label.is_none() {
            continue;
        }
        let c = rgb(line);
        let pts: Vec<(f64, f64)> = line
            .points
            .iter()
            .copied()
            .filter(|q| q.0.is_finite() && q.1.is_finite())
            .collect();
        let w = 2 * k;
        let anno = match line.style {
            Style::Solid if segments => chart
                .draw_series(
                    pts.windows(2)
                        .map(|s| PathElement::new(vec![s[0], s[1]], c.stroke_width(w))),
                )
                .map_err(e)?,
            Style::Solid => chart
                .draw_series(LineSeries::new(pts, c.stroke_width(w)))
                .map_err(e)?,
            Style::Dashed => chart
                .draw_series(DashedLineSeries::new(pts, 8 * k, 5 * k, c.stroke_width(w)))
                .map_err(e)?,
            Style::ThinDashed => chart
                .draw_series(DashedLineSeries::new(pts, 5 * k, 4 * k, c.stroke_width(k)))
                .map_err(e)?,
            Style::Markers(m) | Style::OpenMarkers(m) => {
                let st = if matches!(line.style, Style::Markers(_)) && m != Marker::Cross {
                    c.filled()
                } else {
                    c.stroke_width(w)
                };
                let (r, s) = (5 * k as i32, 6 * k as i32);
                match m {
                    Marker::Circle => chart
                        .draw_series(pts.into_iter().map(|q| Circle::new(q, r, st)))
                        .map_err(e)?,
                    Marker::Cross => chart
                        .draw_series(pts.into_iter().map(|q| Cross::new(q, s, st)))
                        .map_err(e)?,
                    Marker::Triangle => chart
                        .draw_series(pts.into_iter().map(|q| TriangleMarker::new(q, s, st)))
                        .map_err(e)?,
                }
            }
        };
        if let Some(label) = &line.label {
            legend_sample(anno.label(label.as_str()), line.style, c, k);
        }
    }
    if let Some((x, y)) = l.legend {
        let k = k as i32;
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::Coordinate(x * k, y * k))
            .margin(LEGEND_MARGIN * k)
            .legend_area_size(LEGEND_SAMPLE * k)
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(160, 160, 160).stroke_width(k as u32))
            .label_font(legend_font(k as u32))
            .draw()
            .map_err(e)?;
    }
    Ok(())
}

/// The legend's sample of a line of `style` and colour `c`, lengths times `k`.
fn legend_sample<DB: DrawingBackend>(
    anno: &mut plotters::chart::SeriesAnno<'_, DB>,
    style: Style,
    c: RGBColor,
    k: u32,
) {
    let (ki, w) = (k as i32, 2 * k);
    let (len, mid) = (24 * ki, 12 * ki);
    match style {
        Style::Solid => {
            anno.legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + len, y)], c.stroke_width(w))
            });
        }
        Style::Dashed => {
            anno.legend(move |(x, y)| {
                DashedPathElement::new(vec![(x, y), (x + len, y)], 6 * k, 4 * k, c.stroke_width(w))
            });
        }
        Style::ThinDashed => {
            anno.legend(move |(x, y)| {
                DashedPathElement::new(vec![(x, y), (x + len, y)], 4 * k, 3 * k, c.stroke_width(k))
            });
        }
        Style::Markers(Marker::Circle) => {
            anno.legend(move |(x, y)| Circle::new((x + mid, y), 5 * ki, c.filled()));
        }
        Style::OpenMarkers(Marker::Circle) => {
            anno.legend(move |(x, y)| Circle::new((x + mid, y), 5 * ki, c.stroke_width(w)));
        }
        Style::Markers(Marker::Cross) | Style::OpenMarkers(Marker::Cross) => {
            anno.legend(move |(x, y)| Cross::new((x + mid, y), 6 * ki, c.stroke_width(w)));
        }
        Style::Markers(Marker::Triangle) => {
            anno.legend(move |(x, y)| TriangleMarker::new((x + mid, y), 6 * ki, c.filled()));
        }
        Style::OpenMarkers(Marker::Triangle) => {
            anno.legend(move |(x, y)| TriangleMarker::new((x + mid, y), 6 * ki, c.stroke_width(w)));
        }
    }
}
