//! The figures: which runs each one takes, how they are paired, and the
//! curves and comparison numbers drawn. Nothing here draws; a [`Figure`] is
//! plain data for [`super::render`].
//!
//! Selection rules shared by the figures:
//! * formulation: the resolved or parameter `formulation`; null or missing is
//!   `proposed` (the default is not serialised);
//! * rigid ratio: `link1_rigid_left / link1_length`, else the `rigid_ratio`
//!   parameter; elements: `link1_elements`, else `elements_per_link`;
//! * "4 elements": the cases with `link1_elements = 4`, or all of them when
//!   only one element count is present;
//! * twins: a proposed case and the conventional case with the same value in
//!   every parameter column but `formulation` (if none, also ignoring the
//!   time step, sample interval and mass solver); the conventional history is
//!   interpolated linearly onto the proposed case's sample times (exact when
//!   they share them).

use super::data::{Inputs, Run, Source, Table, Val};
use super::render::{quantity, significant};
use super::PlotError;
use std::collections::BTreeMap;

/// The figures `sweep plot` knows.
pub const FIGURES: &[&str] = &[
    "fig7",
    "fig8",
    "fig9",
    "fig10",
    "fig11",
    "fig14",
    "fig15",
    "fig16",
    "fig17",
    "ex3-ee",
    "ex3-frames",
    "table3",
    "work-precision",
];

/// How a line is drawn.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Style {
    /// Solid, 2 px.
    Solid,
    /// Dashed, 2 px.
    Dashed,
    /// Thin dashed, 1 px.
    ThinDashed,
    /// Filled markers, no line.
    Markers(Marker),
    /// Hollow markers, no line.
    OpenMarkers(Marker),
}

/// Marker shapes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Marker {
    /// A circle.
    Circle,
    /// A cross (×).
    Cross,
    /// A triangle.
    Triangle,
}

/// One curve.
#[derive(Clone, Debug)]
pub struct Line {
    /// Legend entry (None: not in the legend).
    pub label: Option<String>,
    /// Points in plot units.
    pub points: Vec<(f64, f64)>,
    /// RGB colour.
    pub color: (u8, u8, u8),
    /// Style.
    pub style: Style,
}

/// One panel (a chart with its axes).
#[derive(Clone, Debug)]
pub struct Panel {
    /// Caption above the chart, e.g. "(a) hub angle".
    pub caption: Option<String>,
    /// X axis label with unit.
    pub x_label: String,
    /// Y axis label with unit.
    pub y_label: String,
    /// Curves.
    pub lines: Vec<Line>,
    /// Logarithmic y axis.
    pub log_y: bool,
    /// Same scale on both axes (paths and configurations).
    pub equal_axes: bool,
    /// Where the legend goes.
    pub legend: Legend,
}

/// Legend corner.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Legend {
    /// Upper right (the default).
    UpperRight,
    /// Lower right.
    LowerRight,
    /// Upper left.
    UpperLeft,
    /// Lower left.
    LowerLeft,
}

/// One comparison row: a line of the figure and its size against the
/// reference.
#[derive(Clone, Debug, PartialEq)]
pub struct Stat {
    /// The line's legend text.
    pub line: String,
    /// max |difference| over the line, in `unit`.
    pub max_abs_diff: f64,
    /// max |reference| (the conventional, or the coarser mesh), in `unit`.
    pub max_abs_reference: f64,
    /// 100 · max_abs_diff / max_abs_reference.
    pub percent: f64,
    /// Unit of the two maxima.
    pub unit: String,
}

/// A figure: title, panels stacked vertically, comparison rows.
#[derive(Clone, Debug)]
pub struct Figure {
    /// File stem (the figure name).
    pub name: String,
    /// Title above the panels; its second line (after `\n`), if any, is the
    /// headline: the figure's key number, computed from the plotted data
    /// and printed below the title.
    pub title: String,
    /// Panels, top to bottom.
    pub panels: Vec<Panel>,
    /// What the comparison rows compare ("proposed − conventional").
    pub stats_what: String,
    /// Name of the reference in the table header ("conventional").
    pub stats_reference: String,
    /// Comparison rows (empty for figures that compare nothing).
    pub stats: Vec<Stat>,
}

/// The comparison table of `fig` as the CLI prints it ("" when it has none):
/// a header, then `line | max |diff| | max |reference| | percent` rows.
pub fn stats_text(fig: &Figure) -> String {
    if fig.stats.is_empty() {
        return String::new();
    }
    let unit = &fig.stats[0].unit;
    let mut s = format!(
        "{}: max |{}| / max |{}| per line\nline | max |difference| ({unit}) | max |{}| ({unit}) | ratio (%)\n",
        fig.name, fig.stats_what, fig.stats_reference, fig.stats_reference
    );
    for r in &fig.stats {
        s.push_str(&format!(
            "{} | {:.6e} | {:.6e} | {}\n",
            r.line,
            r.max_abs_diff,
            r.max_abs_reference,
            if r.percent.is_finite() {
                format!("{:.4}", r.percent)
            } else {
                "n/a".into()
            }
        ));
    }
    s
}

/// Colour `i` of a ten-colour qualitative palette (Tableau 10).
pub fn color(i: usize) -> (u8, u8, u8) {
    const C: [(u8, u8, u8); 10] = [
        (31, 119, 180),
        (255, 127, 14),
        (44, 160, 44),
        (214, 39, 40),
        (148, 103, 189),
        (140, 86, 75),
        (227, 119, 194),
        (127, 127, 127),
        (188, 189, 34),
        (23, 190, 207),
    ];
    C[i % C.len()]
}

/// A number as a legend prints it: rounded to 6 decimals, no trailing zeros.
pub fn fmt_num(x: f64) -> String {
    let r = (x * 1e6).round() / 1e6;
    if r == 0.0 {
        "0".into()
    } else {
        format!("{r}")
    }
}

/// `Lr/Lbm = 6.25 %`.
pub fn ratio_label(r: f64) -> String {
    format!("Lr/Lbm = {} %", fmt_num(r * 100.0))
}

/// `α = 0.1, β = 1.6e-4`, `β only (β = 1.6e-4)`, `α only (α = 0.1)`,
/// `undamped`.
pub fn damping_label(alpha: f64, beta: f64) -> String {
    let b = format!("{beta:e}");
    match (alpha > 0.0, beta > 0.0) {
        (true, true) => format!("α = {}, β = {b}", fmt_num(alpha)),
        (false, true) => format!("β only (β = {b})"),
        (true, false) => format!("α only (α = {})", fmt_num(alpha)),
        (false, false) => "undamped".into(),
    }
}

fn is_formulation(k: &str) -> bool {
    k == "formulation"
}

/// Time step, sample interval and mass solver parameters: a conventional
/// twin may run at another step.
fn is_step(k: &str) -> bool {
    let k = k.replace('.', "_");
    matches!(
        k.as_str(),
        "time_step"
            | "simulation_time_step"
            | "sample_interval"
            | "simulation_sample_interval"
            | "mass_solver"
            | "simulation_mass_solver"
    )
}

fn is_elements(k: &str) -> bool {
    let k = k.replace('.', "_");
    k == "elements_per_link"
        || k == "elements"
        || (k.starts_with("link") && k.ends_with("_elements"))
}

fn is_rigid(k: &str) -> bool {
    let k = k.replace('.', "_");
    k == "rigid_ratio" || k.ends_with("rigid_left") || k.ends_with("rigid_right")
}

/// Legend labels: `base(run)`, and where two runs share one, the parameters
/// that tell them apart (except those `explained` covers).
fn labels(
    runs: &[&Run],
    base: &dyn Fn(&Run) -> String,
    explained: &dyn Fn(&str) -> bool,
) -> Vec<String> {
    let bases: Vec<String> = runs.iter().map(|r| base(r)).collect();
    bases
        .iter()
        .enumerate()
        .map(|(i, b)| {
            let peers: Vec<usize> = (0..runs.len()).filter(|&j| bases[j] == *b).collect();
            if peers.len() < 2 {
                return b.clone();
            }
            let mut extra = Vec::new();
            for (k, v) in &runs[i].params {
                if explained(k) {
                    continue;
                }
                let differs = peers
                    .iter()
                    .any(|&j| runs[j].params.get(k).map(Val::key) != Some(v.key()));
                if differs {
                    extra.push(format!("{k} = {}", v.show()));
                }
            }
            if extra.is_empty() {
                extra.push(runs[i].source.short());
            }
            format!("{b}, {}", extra.join(", "))
        })
        .collect()
}

fn of_formulation<'a>(runs: &'a [Run], f: &str) -> Vec<&'a Run> {
    runs.iter().filter(|r| r.formulation() == f).collect()
}

fn counts_text(counts: &[i64]) -> String {
    if counts.is_empty() {
        "none".into()
    } else {
        counts
            .iter()
            .map(|c| c.to_string())
            .collect::<Vec<_>>()
            .join(", ")
    }
}

fn element_counts(runs: &[&Run]) -> Vec<i64> {
    let mut c: Vec<i64> = runs.iter().filter_map(|r| r.elements()).collect();
    c.sort_unstable();
    c.dedup();
    c
}

/// The runs with `want` elements, or all of them when one count is present.
fn pick_elements<'a>(
    figure: &str,
    runs: Vec<&'a Run>,
    want: i64,
) -> Result<(Option<i64>, Vec<&'a Run>), PlotError> {
    let counts = element_counts(&runs);
    if counts.contains(&want) {
        Ok((
            Some(want),
            runs.into_iter()
                .filter(|r| r.elements() == Some(want))
                .collect(),
        ))
    } else if counts.len() <= 1 {
        Ok((counts.first().copied(), runs))
    } else {
        Err(PlotError::NoMatch {
            figure: figure.to_string(),
            message: format!(
                "needs {want}-element cases (link1_elements = {want}) or a single element count; found {}",
                counts_text(&counts)
            ),
        })
    }
}

fn elements_text(n: Option<i64>) -> String {
    match n {
        Some(1) => "1 element".into(),
        Some(n) => format!("{n} elements"),
        None => "elements unknown".into(),
    }
}

fn need_formulation<'a>(figure: &str, runs: &'a [Run], f: &str) -> Result<Vec<&'a Run>, PlotError> {
    let v = of_formulation(runs, f);
    if v.is_empty() {
        let other = if f == "proposed" {
            "conventional"
        } else {
            "proposed"
        };
        return Err(PlotError::NoMatch {
            figure: figure.to_string(),
            message: format!(
                "needs {f} cases; found {}",
                if runs.is_empty() {
                    "no cases".to_string()
                } else {
                    format!("only {other} ({} case(s))", runs.len())
                }
            ),
        });
    }
    Ok(v)
}

fn rigid_ratio(figure: &str, r: &Run) -> Result<f64, PlotError> {
    r.rigid_ratio().ok_or_else(|| PlotError::MissingColumn {
        figure: figure.to_string(),
        column: "link1_rigid_left".into(),
        path: r.source.history_origin(),
    })
}

/// Sorts runs by rigid ratio (then elements).
fn sort_by_ratio(runs: &mut [&Run]) {
    runs.sort_by(|a, b| {
        let ka = (
            a.rigid_ratio().unwrap_or(f64::NAN),
            a.elements().unwrap_or(0),
        );
        let kb = (
            b.rigid_ratio().unwrap_or(f64::NAN),
            b.elements().unwrap_or(0),
        );
        ka.0.total_cmp(&kb.0).then(ka.1.cmp(&kb.1))
    });
}

/// Proposed cases and their conventional twins.
fn twins<'a>(figure: &str, runs: &'a [Run]) -> Result<Vec<(&'a Run, &'a Run)>, PlotError> {
    let prop = of_formulation(runs, "proposed");
    let conv = of_formulation(runs, "conventional");
    let mut pairs = Vec::new();
    for p in &prop {
        let mut found: Vec<&Run> = Vec::new();
        for skip in [&is_formulation as &dyn Fn(&str) -> bool, &|k: &str| {
            is_formulation(k) || is_step(k)
        }] {
            let key = p.key(skip);
            found = conv
                .iter()
                .copied()
                .filter(|c| c.key(skip) == key)
                .collect();
            if !found.is_empty() {
                break;
            }
        }
        match found.len() {
            0 => {}
            1 => pairs.push((*p, found[0])),
            n => {
                return Err(PlotError::NoMatch {
                    figure: figure.to_string(),
                    message: format!(
                        "cannot pair {}: {n} conventional cases have the same parameters",
                        p.source.history_origin()
                    ),
                })
            }
        }
    }
    if pairs.is_empty() {
        let found = match (prop.len(), conv.len()) {
            (0, 0) => "no cases".to_string(),
            (_, 0) => format!("only proposed ({} case(s))", prop.len()),
            (0, _) => format!("only conventional ({} case(s))", conv.len()),
            (p, c) => format!("{p} proposed and {c} conventional case(s), none with a twin"),
        };
        return Err(PlotError::NoMatch {
            figure: figure.to_string(),
            message: format!(
                "needs conventional and proposed cases with the same parameters; found {found}"
            ),
        });
    }
    Ok(pairs)
}

/// `a − b` at `a`'s sample times (`b` interpolated linearly; samples of `a`
/// outside `b`'s time span are dropped), with max |a − b| and max |b|.
pub fn difference(ta: &[f64], ya: &[f64], tb: &[f64], yb: &[f64]) -> (Vec<(f64, f64)>, f64, f64) {
    let same = ta == tb;
    let mut out = Vec::with_capacity(ta.len());
    let mut j = 0usize;
    for (i, (&t, &y)) in ta.iter().zip(ya).enumerate() {
        let v = if same {
            yb[i]
        } else {
            if tb.is_empty() || t < tb[0] || t > tb[tb.len() - 1] {
                continue;
            }
            while j + 1 < tb.len() && tb[j + 1] < t {
                j += 1;
            }
            if j + 1 >= tb.len() || tb[j + 1] == tb[j] {
                yb[j]
            } else {
                let w = (t - tb[j]) / (tb[j + 1] - tb[j]);
                yb[j] + w.clamp(0.0, 1.0) * (yb[j + 1] - yb[j])
            }
        };
        out.push((t, y - v));
    }
    let max_d = out.iter().fold(0.0f64, |m, p| m.max(p.1.abs()));
    let max_b = yb.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    (out, max_d, max_b)
}

fn scaled(t: &[f64], y: &[f64], s: f64) -> Vec<(f64, f64)> {
    t.iter().zip(y).map(|(&t, &y)| (t, y * s)).collect()
}

const TIP: &str = "link1_tip_deflection";
const HUB: &str = "joint0_angle";
const MM: f64 = 1e3;

fn time_panel(caption: Option<&str>, y_label: &str, lines: Vec<Line>) -> Panel {
    Panel {
        caption: caption.map(str::to_string),
        x_label: "t (s)".into(),
        y_label: y_label.into(),
        lines,
        log_y: false,
        equal_axes: false,
        legend: Legend::UpperRight,
    }
}

/// `f` with its comparison rows (what they compare and against what) and
/// their headline.
fn compared(mut f: Figure, what: String, reference: String, stats: Vec<Stat>) -> Figure {
    f.stats_what = what;
    f.stats_reference = reference;
    f.stats = stats;
    let h = stats_headline(&f);
    headlined(f, h)
}

/// `f` with `headline` as the second line of its title.
fn headlined(mut f: Figure, headline: Option<String>) -> Figure {
    if let Some(h) = headline {
        f.title = format!("{}\n{h}", f.title);
    }
    f
}

/// The comparison row with the largest ratio (the paper's measure), or
/// with the largest difference when no ratio is defined, as "at most
/// 0.0169 %: max |proposed − conventional| = 3.784 µm of max |conventional|
/// = 22.42 mm (Lr/Lbm = 3.125 %)".
fn stats_headline(f: &Figure) -> Option<String> {
    let finite = |r: &&Stat| r.percent.is_finite();
    let row = match f
        .stats
        .iter()
        .filter(finite)
        .max_by(|a, b| a.percent.total_cmp(&b.percent))
    {
        Some(r) => r,
        None => {
            let r = f
                .stats
                .iter()
                .max_by(|a, b| a.max_abs_diff.total_cmp(&b.max_abs_diff))?;
            return Some(format!(
                "max |{}| = {} ({})",
                f.stats_what,
                quantity(r.max_abs_diff, &r.unit),
                r.line
            ));
        }
    };
    Some(format!(
        "at most {} %: max |{}| = {} of max |{}| = {} ({})",
        significant(row.percent, 4),
        f.stats_what,
        quantity(row.max_abs_diff, &row.unit),
        f.stats_reference,
        quantity(row.max_abs_reference, &row.unit),
        row.line
    ))
}

/// The largest |y| over the labelled lines of `p` (in `unit`), as
/// "largest |what|: 24.67 mm (Lr/Lbm = 0 %)".
fn peak_headline(p: &Panel, what: &str, unit: &str) -> Option<String> {
    let mut best: Option<(f64, &str)> = None;
    for l in &p.lines {
        let Some(label) = &l.label else { continue };
        for q in l.points.iter().filter(|q| q.1.is_finite()) {
            if best.is_none_or(|b| q.1.abs() > b.0) {
                best = Some((q.1.abs(), label));
            }
        }
    }
    best.map(|(v, label)| format!("largest |{what}|: {} ({label})", quantity(v, unit)))
}

fn figure(name: &str, title: String, panels: Vec<Panel>) -> Figure {
    Figure {
        name: name.into(),
        title,
        panels,
        stats_what: String::new(),
        stats_reference: String::new(),
        stats: Vec::new(),
    }
}

/// One line per run of `signal` (times `scale`), labelled by rigid ratio.
fn ratio_lines(
    figure: &str,
    runs: &[&Run],
    signal: &str,
    scale: f64,
) -> Result<Vec<Line>, PlotError> {
    let labels = labels(
        runs,
        &|r| {
            r.rigid_ratio()
                .map(ratio_label)
                .unwrap_or_else(|| r.source.short())
        },
        &|k| is_rigid(k) || is_elements(k) || is_formulation(k),
    );
    let mut lines = Vec::new();
    for (i, r) in runs.iter().enumerate() {
        rigid_ratio(figure, r)?;
        let (t, y) = r.signal(signal, figure)?;
        lines.push(Line {
            label: Some(labels[i].clone()),
            points: scaled(t, y, scale),
            color: color(i),
            style: Style::Solid,
        });
    }
    Ok(lines)
}

/// Response of one formulation at 4 elements, per rigid ratio (Figs. 7, 9).
fn response(
    name: &str,
    inputs: &Inputs,
    formulation: &str,
    fig_no: u32,
) -> Result<Figure, PlotError> {
    let runs = need_formulation(name, &inputs.runs, formulation)?;
    let (n, mut runs) = pick_elements(name, runs, 4)?;
    sort_by_ratio(&mut runs);
    let lines = ratio_lines(name, &runs, TIP, MM)?;
    let panel = time_panel(None, "tip deflection (mm)", lines);
    let h = peak_headline(&panel, "tip deflection", "mm");
    let f = figure(
        name,
        format!(
            "Fig. {fig_no} — {formulation}, tip deflection, {}",
            elements_text(n)
        ),
        vec![panel],
    );
    Ok(headlined(f, h))
}

/// Differences of `signal` over pairs (a, b): one line per pair.
#[allow(clippy::too_many_arguments)]
fn diff_lines(
    figure: &str,
    pairs: &[(&Run, &Run)],
    labels: &[String],
    signal: &str,
    scale: f64,
    unit: &str,
) -> Result<(Vec<Line>, Vec<Stat>), PlotError> {
    let mut lines = Vec::new();
    let mut stats = Vec::new();
    for (i, (a, b)) in pairs.iter().enumerate() {
        let (ta, ya) = a.signal(signal, figure)?;
        let (tb, yb) = b.signal(signal, figure)?;
        let (pts, md, mb) = difference(ta, ya, tb, yb);
        stats.push(Stat {
            line: labels[i].clone(),
            max_abs_diff: md * scale,
            max_abs_reference: mb * scale,
            percent: if mb > 0.0 { 100.0 * md / mb } else { f64::NAN },
            unit: unit.into(),
        });
        lines.push(Line {
            label: Some(labels[i].clone()),
            points: pts.into_iter().map(|(t, d)| (t, d * scale)).collect(),
            color: color(i),
            style: Style::Solid,
        });
    }
    Ok((lines, stats))
}

/// (proposed, conventional) or (finer, coarser) pairs of runs.
type Pairs<'a> = Vec<(&'a Run, &'a Run)>;

/// Twins at 4 elements, sorted by rigid ratio.
fn twins_at_4<'a>(name: &str, inputs: &'a Inputs) -> Result<(Option<i64>, Pairs<'a>), PlotError> {
    let pairs = twins(name, &inputs.runs)?;
    let props: Vec<&Run> = pairs.iter().map(|p| p.0).collect();
    let (n, mut keep) = pick_elements(name, props, 4)?;
    sort_by_ratio(&mut keep);
    let pairs = keep
        .into_iter()
        .filter_map(|p| pairs.iter().find(|q| std::ptr::eq(q.0, p)).copied())
        .collect();
    Ok((n, pairs))
}

fn pair_labels(pairs: &[(&Run, &Run)], base: &dyn Fn(&Run) -> String) -> Vec<String> {
    let props: Vec<&Run> = pairs.iter().map(|p| p.0).collect();
    labels(&props, base, &|k| {
        is_rigid(k) || is_elements(k) || is_formulation(k)
    })
}

/// proposed − conventional tip deflection per rigid ratio (Figs. 10, 17).
fn prop_minus_conv(name: &str, inputs: &Inputs, title: &str) -> Result<Figure, PlotError> {
    let (n, pairs) = twins_at_4(name, inputs)?;
    for (p, _) in &pairs {
        rigid_ratio(name, p)?;
    }
    let labels = pair_labels(&pairs, &|r| {
        r.rigid_ratio().map(ratio_label).unwrap_or_default()
    });
    let (lines, stats) = diff_lines(name, &pairs, &labels, TIP, MM, "mm")?;
    Ok(tip_difference(
        name,
        format!(
            "{title} — proposed − conventional, tip deflection, {}",
            elements_text(n)
        ),
        lines,
        stats,
    ))
}

/// A one-panel figure of proposed − conventional tip deflections (mm) and
/// their comparison rows against the conventional (Figs. 10, 11, 17).
fn tip_difference(name: &str, title: String, lines: Vec<Line>, stats: Vec<Stat>) -> Figure {
    let f = figure(
        name,
        title,
        vec![time_panel(
            None,
            "Δ tip deflection, proposed − conventional (mm)",
            lines,
        )],
    );
    compared(
        f,
        "proposed − conventional".into(),
        "conventional".into(),
        stats,
    )
}

fn fig8(inputs: &Inputs) -> Result<Figure, PlotError> {
    let name = "fig8";
    let conv = need_formulation(name, &inputs.runs, "conventional")?;
    let counts = element_counts(&conv);
    let (lo, hi) = if counts.contains(&4) && counts.contains(&8) {
        (4, 8)
    } else if counts.len() == 2 {
        (counts[0], counts[1])
    } else {
        return Err(PlotError::NoMatch {
            figure: name.into(),
            message: format!(
                "needs conventional cases with 4 and 8 elements (or exactly two element counts) at the same rigid ratio; found element counts {}",
                counts_text(&counts)
            ),
        });
    };
    let skip = |k: &str| is_formulation(k) || is_elements(k) || is_step(k);
    let mut fine: Vec<&Run> = conv
        .iter()
        .copied()
        .filter(|r| r.elements() == Some(hi))
        .collect();
    sort_by_ratio(&mut fine);
    let mut pairs = Vec::new();
    for f in fine {
        let key = f.key(&skip);
        let m: Vec<&Run> = conv
            .iter()
            .copied()
            .filter(|c| c.elements() == Some(lo) && c.key(&skip) == key)
            .collect();
        match m.len() {
            0 => {}
            1 => pairs.push((f, m[0])),
            k => {
                return Err(PlotError::NoMatch {
                    figure: name.into(),
                    message: format!(
                        "cannot pair {}: {k} {lo}-element cases have the same parameters",
                        f.source.history_origin()
                    ),
                })
            }
        }
    }
    if pairs.is_empty() {
        return Err(PlotError::NoMatch {
            figure: name.into(),
            message: format!(
                "needs conventional {lo}- and {hi}-element cases with the same other parameters; found none that pair"
            ),
        });
    }
    let labels = pair_labels(&pairs, &|r| {
        r.rigid_ratio().map(ratio_label).unwrap_or_default()
    });
    let (lines, stats) = diff_lines(name, &pairs, &labels, TIP, MM, "mm")?;
    let f = figure(
        name,
        format!("Fig. 8 — conventional, {hi} − {lo} elements, tip deflection"),
        vec![time_panel(
            None,
            &format!("Δ tip deflection, {hi} − {lo} elements (mm)"),
            lines,
        )],
    );
    Ok(compared(
        f,
        format!("{hi} − {lo} elements"),
        format!("{lo} elements"),
        stats,
    ))
}

fn fig11(inputs: &Inputs) -> Result<Figure, PlotError> {
    let name = "fig11";
    let pairs = twins(name, &inputs.runs)?;
    let mut largest = f64::NEG_INFINITY;
    for (p, _) in &pairs {
        largest = largest.max(rigid_ratio(name, p)?);
    }
    let mut at: Vec<(&Run, &Run)> = pairs
        .into_iter()
        .filter(|(p, _)| {
            p.rigid_ratio()
                .is_some_and(|r| (r - largest).abs() <= 1e-12 * largest.abs().max(1.0))
        })
        .collect();
    at.sort_by_key(|(p, _)| p.elements().unwrap_or(0));
    let labels = pair_labels(&at, &|r| match r.elements() {
        Some(n) => format!(
            "Lr/Leo = {} % ({})",
            fmt_num(r.rigid_ratio().unwrap_or(0.0) * n as f64 * 100.0),
            elements_text(Some(n))
        ),
        None => r.source.short(),
    });
    let (lines, stats) = diff_lines(name, &at, &labels, TIP, MM, "mm")?;
    Ok(tip_difference(
        name,
        format!(
            "Fig. 11 — proposed − conventional, tip deflection, {}",
            ratio_label(largest)
        ),
        lines,
        stats,
    ))
}

fn fig14(inputs: &Inputs) -> Result<Figure, PlotError> {
    let name = "fig14";
    let prop = of_formulation(&inputs.runs, "proposed");
    let pool: Vec<&Run> = if prop.is_empty() {
        inputs.runs.iter().collect()
    } else {
        prop
    };
    if pool.is_empty() {
        return Err(PlotError::NoMatch {
            figure: name.into(),
            message: "needs Example 2 cases (a pinned link with rigid_hub_theta); found none"
                .into(),
        });
    }
    // one run per damping case
    let mut seen = Vec::new();
    let mut runs = Vec::new();
    for r in pool {
        let k = (
            r.alpha().map(|a| format!("{a:e}")),
            r.beta().map(|b| format!("{b:e}")),
        );
        if !seen.contains(&k) {
            seen.push(k);
            runs.push(r);
        }
    }
    // strongest damping first: α and β, β only, undamped
    runs.sort_by(|a, b| {
        let d = |r: &Run| (r.alpha().unwrap_or(0.0), r.beta().unwrap_or(0.0));
        let (x, y) = (d(a), d(b));
        y.0.total_cmp(&x.0).then(y.1.total_cmp(&x.1))
    });
    let label = |r: &Run| match (r.alpha(), r.beta()) {
        (Some(a), Some(b)) => damping_label(a, b),
        _ => r.source.short(),
    };
    let mut panels = Vec::new();
    let signals: [(&str, &str, &str); 3] = [
        (
            "rigid_hub_theta",
            "(a) orientation at the hub",
            "θ hub (rad)",
        ),
        ("rigid_tip_x", "(b) X position of the free tip", "x tip (m)"),
        ("rigid_tip_y", "(c) Y position of the free tip", "y tip (m)"),
    ];
    for (si, (sig, caption, ylab)) in signals.iter().enumerate() {
        let have = runs.iter().all(|r| r.signal(sig, name).is_ok());
        if si > 0 && !have {
            continue;
        }
        let mut lines = Vec::new();
        for (i, r) in runs.iter().enumerate() {
            let (t, y) = r.signal(sig, name)?;
            lines.push(Line {
                label: Some(label(r)),
                points: scaled(t, y, 1.0),
                color: color(i),
                // β only and undamped coincide (β does not act on a rigid
                // body): the last line, drawn on top, is dashed
                style: if i > 0 && i + 1 == runs.len() {
                    Style::Dashed
                } else {
                    Style::Solid
                },
            });
        }
        let mut p = time_panel(Some(caption), ylab, lines);
        if si != 1 {
            p.legend = Legend::LowerRight;
        }
        panels.push(p);
    }
    let h = panels
        .first()
        .and_then(|p| peak_headline(p, "θ hub", "rad"));
    let f = figure(
        name,
        "Fig. 14 — equivalent rigid system (eq. 15), per damping case".into(),
        panels,
    );
    Ok(headlined(f, h))
}

fn fig15(inputs: &Inputs) -> Result<Figure, PlotError> {
    let name = "fig15";
    let runs = need_formulation(name, &inputs.runs, "conventional")?;
    let (n, mut runs) = pick_elements(name, runs, 4)?;
    sort_by_ratio(&mut runs);
    let hub = ratio_lines(name, &runs, HUB, 1.0)?;
    let tip = ratio_lines(name, &runs, TIP, MM)?;
    let tip = time_panel(Some("(b) tip deflection"), "tip deflection (mm)", tip);
    let h = peak_headline(&tip, "tip deflection", "mm");
    let f = figure(
        name,
        format!(
            "Fig. 15 — conventional, response for different rigid part lengths, {}",
            elements_text(n)
        ),
        vec![
            {
                // the hub angle rises: the lower right is free
                let mut a = time_panel(Some("(a) hub angle"), "hub angle (rad)", hub);
                a.legend = Legend::LowerRight;
                a
            },
            tip,
        ],
    );
    Ok(headlined(f, h))
}

fn fig16(inputs: &Inputs) -> Result<Figure, PlotError> {
    let name = "fig16";
    let (n, pairs) = twins_at_4(name, inputs)?;
    for (p, _) in &pairs {
        rigid_ratio(name, p)?;
    }
    let labels = pair_labels(&pairs, &|r| {
        r.rigid_ratio().map(ratio_label).unwrap_or_default()
    });
    let mut overlay = Vec::new();
    for (i, (p, c)) in pairs.iter().enumerate() {
        let (tp, yp) = p.signal(HUB, name)?;
        let (tc, yc) = c.signal(HUB, name)?;
        overlay.push(Line {
            label: Some(format!("{}, proposed", labels[i])),
            points: scaled(tp, yp, 1.0),
            color: color(i),
            style: Style::Solid,
        });
        overlay.push(Line {
            label: Some(format!("{}, conventional", labels[i])),
            points: scaled(tc, yc, 1.0),
            color: color(i),
            style: Style::Dashed,
        });
    }
    let (lines, stats) = diff_lines(name, &pairs, &labels, HUB, 1.0, "rad")?;
    let f = figure(
        name,
        format!(
            "Fig. 16 — hub angle, proposed and conventional, {}",
            elements_text(n)
        ),
        vec![
            {
                let mut a = time_panel(
                    Some("(a) hub angle (solid: proposed, dashed: conventional)"),
                    "hub angle (rad)",
                    overlay,
                );
                a.legend = Legend::LowerRight;
                a
            },
            time_panel(
                Some("(b) proposed − conventional"),
                "Δ hub angle (rad)",
                lines,
            ),
        ],
    );
    Ok(compared(
        f,
        "proposed − conventional".into(),
        "conventional".into(),
        stats,
    ))
}

/// Largest k with `link{k}_tip_x` in the history.
fn last_link(r: &Run) -> Option<usize> {
    let h = r.history.as_ref()?;
    (1..=64)
        .take_while(|k| h.signals.contains_key(&format!("link{k}_tip_x")))
        .last()
}

fn ex3_ee(inputs: &Inputs) -> Result<Figure, PlotError> {
    let name = "ex3-ee";
    let mut runs: Vec<&Run> = inputs.runs.iter().collect();
    if runs.is_empty() {
        return Err(PlotError::NoMatch {
            figure: name.into(),
            message: "needs Example 3 histories; found no cases".into(),
        });
    }
    runs.sort_by_key(|r| r.formulation() != "proposed");
    let labels = labels(&runs, &|r| r.formulation(), &|k| is_formulation(k));
    let mut path = Vec::new();
    let mut dev = Vec::new();
    for (i, r) in runs.iter().enumerate() {
        let k = last_link(r).ok_or_else(|| PlotError::MissingColumn {
            figure: name.into(),
            column: "link1_tip_x".into(),
            path: r.source.history_origin(),
        })?;
        let (_, x) = r.signal(&format!("link{k}_tip_x"), name)?;
        let (_, y) = r.signal(&format!("link{k}_tip_y"), name)?;
        let style = if r.formulation() == "proposed" {
            Style::Solid
        } else {
            Style::Dashed
        };
        path.push(Line {
            label: Some(labels[i].clone()),
            points: x.iter().copied().zip(y.iter().copied()).collect(),
            color: color(i),
            style,
        });
        let (t, d) = r.signal("ee_deviation", name)?;
        dev.push(Line {
            label: Some(labels[i].clone()),
            points: scaled(t, d, 1.0),
            color: color(i),
            style,
        });
    }
    if let Some(r) = runs
        .iter()
        .find(|r| r.signal("rigid_ee_x", name).is_ok() && r.signal("rigid_ee_y", name).is_ok())
    {
        let (_, x) = r.signal("rigid_ee_x", name)?;
        let (_, y) = r.signal("rigid_ee_y", name)?;
        path.push(Line {
            label: Some("rigid-link manipulator".into()),
            points: x.iter().copied().zip(y.iter().copied()).collect(),
            color: (0, 0, 0),
            style: Style::ThinDashed,
        });
    }
    let mut a = time_panel(Some("(a) end-effector path"), "y (m)", path);
    a.x_label = "x (m)".into();
    a.equal_axes = true;
    let b = time_panel(
        Some("(b) distance from the rigid-link end effector"),
        "end-effector deviation (m)",
        dev,
    );
    let h = peak_headline(&b, "end-effector deviation", "m");
    let f = figure(
        name,
        "Example 3 — end effector: flexible and rigid-link manipulators".into(),
        vec![a, b],
    );
    Ok(headlined(f, h))
}

fn ex3_frames(inputs: &Inputs) -> Result<Figure, PlotError> {
    let name = "ex3-frames";
    let files: Vec<&Run> = inputs
        .runs
        .iter()
        .filter(|r| matches!(r.source, super::data::Source::File(_)))
        .collect();
    let r = match (files.len(), inputs.runs.len()) {
        (1, _) => files[0],
        (0, 0) => {
            return Err(PlotError::NoMatch {
                figure: name.into(),
                message: "needs one history file of sweep simulate; found none".into(),
            })
        }
        (0, _) => {
            return Err(PlotError::NoMatch {
                figure: name.into(),
                message: "needs a history file of sweep simulate (the node columns); grid histories have no node columns".into(),
            })
        }
        (n, _) => {
            return Err(PlotError::NoMatch {
                figure: name.into(),
                message: format!("draws one history file; got {n}"),
            })
        }
    };
    let h = r.history(name)?;
    let nodes = (0..)
        .take_while(|i| h.signals.contains_key(&format!("node{i}_x")))
        .count();
    if nodes == 0 {
        return Err(PlotError::MissingColumn {
            figure: name.into(),
            column: "node0_x".into(),
            path: r.source.history_origin(),
        });
    }
    let links = last_link(r).ok_or_else(|| PlotError::MissingColumn {
        figure: name.into(),
        column: "link1_tip_x".into(),
        path: r.source.history_origin(),
    })?;
    // nodes of each link: elements + 1, in chain order
    let mut per_link = Vec::new();
    for k in 1..=links {
        match r
            .resolved
            .get(&format!("link{k}_elements"))
            .and_then(Val::num)
        {
            Some(e) => per_link.push(e.round() as usize + 1),
            None => {
                return Err(PlotError::MissingColumn {
                    figure: name.into(),
                    column: format!("link[{k}].elements in flexlink.scenario"),
                    path: r.source.history_origin(),
                })
            }
        }
    }
    if per_link.iter().sum::<usize>() != nodes {
        return Err(PlotError::NoMatch {
            figure: name.into(),
            message: format!(
                "cannot assign the {nodes} node columns of {} to links of {:?} elements",
                r.source.history_origin(),
                per_link.iter().map(|n| n - 1).collect::<Vec<_>>()
            ),
        });
    }
    let bx = r.resolved.get("base_x").and_then(Val::num).unwrap_or(0.0);
    let by = r.resolved.get("base_y").and_then(Val::num).unwrap_or(0.0);
    let col = |n: String| r.signal(&n, name).map(|(_, v)| v);
    let ns = h.t.len();
    if ns == 0 {
        return Err(PlotError::NoMatch {
            figure: name.into(),
            message: format!("{} has no samples", r.source.history_origin()),
        });
    }
    let frames = 8usize.min(ns);
    let mut lines = Vec::new();
    for f in 0..frames {
        let i = if frames == 1 {
            0
        } else {
            f * (ns - 1) / (frames - 1)
        };
        let mut pts = vec![(bx, by)];
        let mut node = 0usize;
        for (k, n) in per_link.iter().enumerate() {
            for _ in 0..*n {
                pts.push((
                    col(format!("node{node}_x"))?[i],
                    col(format!("node{node}_y"))?[i],
                ));
                node += 1;
            }
            pts.push((
                col(format!("link{}_tip_x", k + 1))?[i],
                col(format!("link{}_tip_y", k + 1))?[i],
            ));
        }
        let w = if frames == 1 {
            1.0
        } else {
            f as f64 / (frames - 1) as f64
        };
        let mix = |a: u8, b: u8| (a as f64 + (b as f64 - a as f64) * w).round() as u8;
        lines.push(Line {
            label: Some(format!("t = {} s", fmt_num(h.t[i]))),
            points: pts,
            color: (mix(170, 10), mix(200, 30), mix(240, 120)),
            style: Style::Solid,
        });
    }
    if let (Ok(x), Ok(y)) = (col("rigid_ee_x".into()), col("rigid_ee_y".into())) {
        lines.push(Line {
            label: Some("rigid-link end effector".into()),
            points: x.iter().copied().zip(y.iter().copied()).collect(),
            color: (0, 0, 0),
            style: Style::ThinDashed,
        });
    }
    let h = lines
        .iter()
        .rev()
        .find(|l| l.style == Style::Solid)
        .and_then(|l| Some((l.label.as_deref()?, *l.points.last()?)))
        .map(|(label, (x, y))| {
            format!(
                "end effector at {label}: x = {}, y = {}",
                quantity(x, "m"),
                quantity(y, "m")
            )
        });
    let f = figure(
        name,
        format!(
            "Example 3 — configurations at {frames} times, {}",
            r.formulation()
        ),
        vec![Panel {
            caption: None,
            x_label: "x (m)".into(),
            y_label: "y (m)".into(),
            lines,
            log_y: false,
            equal_axes: true,
            legend: Legend::UpperRight,
        }],
    );
    Ok(headlined(f, h))
}

fn table3(inputs: &Inputs) -> Result<Figure, PlotError> {
    let name = "table3";
    if inputs.stability.is_empty() {
        return Err(PlotError::NoMatch {
            figure: name.into(),
            message: "needs a stability results folder (a grid with [stability], e.g. results/table3); the inputs hold none".into(),
        });
    }
    // element count → (ratio %, ours, verified, paper)
    let mut cells = Cells::new();
    for t in &inputs.stability {
        read_stability(name, t, &mut cells)?;
    }
    let mut lines = Vec::new();
    let mut any_predicted = false;
    for (i, (n, v)) in cells.iter_mut().enumerate() {
        v.sort_by(|a, b| a.0.total_cmp(&b.0));
        let c = color(i);
        let ours: Vec<(f64, f64)> = v.iter().filter_map(|c| c.1.map(|d| (c.0, d))).collect();
        lines.push(Line {
            label: Some(format!("ours, {}", elements_text(Some(*n)))),
            points: ours,
            color: c,
            style: Style::Solid,
        });
        let verified: Vec<(f64, f64)> = v
            .iter()
            .filter(|c| c.2)
            .filter_map(|c| c.1.map(|d| (c.0, d)))
            .collect();
        let predicted: Vec<(f64, f64)> = v
            .iter()
            .filter(|c| !c.2)
            .filter_map(|c| c.1.map(|d| (c.0, d)))
            .collect();
        any_predicted |= !predicted.is_empty();
        lines.push(Line {
            label: None,
            points: verified,
            color: c,
            style: Style::Markers(Marker::Circle),
        });
        lines.push(Line {
            label: None,
            points: predicted,
            color: c,
            style: Style::OpenMarkers(Marker::Circle),
        });
        let paper: Vec<(f64, f64)> = v.iter().filter_map(|c| c.3.map(|d| (c.0, d))).collect();
        if !paper.is_empty() {
            lines.push(Line {
                label: Some(format!("paper, {}", elements_text(Some(*n)))),
                points: paper,
                color: c,
                style: Style::Markers(Marker::Cross),
            });
        }
    }
    if any_predicted {
        lines.push(Line {
            label: Some("predicted only (not verified)".into()),
            points: Vec::new(),
            color: (90, 90, 90),
            style: Style::OpenMarkers(Marker::Circle),
        });
    }
    let mut p = time_panel(None, "largest stable RK4 step (s)", lines);
    p.x_label = "Lr/Lbm (%)".into();
    p.log_y = true;
    p.legend = Legend::LowerLeft;
    let f = figure(
        name,
        "Table III — largest stable RK4 step vs rigid part length (● verified, ○ predicted, × paper)".into(),
        vec![p],
    );
    Ok(headlined(f, Some(table3_headline(&cells))))
}

/// Our stable step over the paper's, across the cells with both: "ours /
/// paper: 0.998 to 1.29; farthest from 1: 1.29 (4 elements, Lr/Lbm =
/// 6.25 %)" (farthest in the ratio's logarithm).
fn table3_headline(cells: &Cells) -> String {
    let mut ratios = Vec::new();
    for (n, v) in cells {
        for c in v {
            if let (Some(ours), Some(paper)) = (c.1, c.3) {
                ratios.push((ours / paper, *n, c.0));
            }
        }
    }
    let Some(worst) = ratios
        .iter()
        .copied()
        .max_by(|a, b| a.0.ln().abs().total_cmp(&b.0.ln().abs()))
    else {
        return "no cell has the paper's step to compare with".into();
    };
    let lo = ratios.iter().fold(f64::INFINITY, |m, r| m.min(r.0));
    let hi = ratios.iter().fold(0.0f64, |m, r| m.max(r.0));
    format!(
        "ours / paper: {} to {}; farthest from 1: {} ({}, Lr/Lbm = {} %)",
        significant(lo, 4),
        significant(hi, 4),
        significant(worst.0, 4),
        elements_text(Some(worst.1)),
        fmt_num(worst.2)
    )
}

/// Work–precision: each completed case's error against the reference
/// (`reference_diff_max`) over its wall time, log–log (the x axis carries
/// log10 of the time), one line per results folder, EA and integrator, by
/// increasing wall time (RK4 as crosses); the reference cases themselves
/// (error 0) and runs that blew up or did not converge are left out.
fn work_precision(inputs: &Inputs) -> Result<Figure, PlotError> {
    let name = "work-precision";
    let mut groups = Groups::new();
    for r in &inputs.runs {
        let m = |k: &str| r.metrics.get(k);
        let (Some(wall), Some(err)) = (
            m("wall_time").and_then(Val::num),
            m("reference_diff_max").and_then(Val::num),
        ) else {
            continue;
        };
        if m("outcome").and_then(Val::text) != Some("completed") || !(err > 0.0 && wall > 0.0) {
            continue;
        }
        let folder = match &r.source {
            Source::Case { dir, .. } => dir
                .file_name()
                .map(|f| f.to_string_lossy().into_owned())
                .unwrap_or_default(),
            _ => continue,
        };
        let ea = r
            .field("link1_ea", &["ea"])
            .and_then(Val::num)
            .map_or(String::new(), |v| format!("EA {v:.1e} N"));
        let integrator = r
            .field("simulation_integrator", &["integrator"])
            .and_then(Val::text)
            .unwrap_or("rk4")
            .to_string();
        groups
            .entry((folder, ea, integrator))
            .or_default()
            .push((wall.log10(), err));
    }
    if groups.is_empty() {
        return Err(PlotError::NoMatch {
            figure: name.into(),
            message: "needs grid folders whose cases have wall_time and reference_diff_max (a grid with a reference, e.g. sweeps/work-precision.toml)".into(),
        });
    }
    let h = work_headline(&groups);
    let lines = groups
        .into_iter()
        .enumerate()
        .map(|(i, ((folder, ea, integrator), mut pts))| {
            pts.sort_by(|a, b| a.0.total_cmp(&b.0));
            Line {
                label: Some(format!("{folder}, {ea}, {integrator}")),
                points: pts,
                color: color(i),
                // RK4 is often one stable point beside its reference
                style: if integrator == "rk4" {
                    Style::Markers(Marker::Cross)
                } else {
                    Style::Solid
                },
            }
        })
        .collect();
    let mut p = time_panel(None, "max |signal − reference|", lines);
    p.x_label = "log10 of the wall time (s)".into();
    p.log_y = true;
    p.legend = Legend::UpperRight;
    let f = figure(
        name,
        "Work–precision: error against the reference vs wall time".into(),
        vec![p],
    );
    Ok(headlined(f, h))
}

/// Work–precision groups: (folder, EA, integrator) → (log10 wall time, error).
type Groups = BTreeMap<(String, String, String), Vec<(f64, f64)>>;

/// The most accurate case: "smallest error: 1.2e-9, in 3.4 ms (folder, EA
/// 1.8e7 N, gen-alpha)".
fn work_headline(groups: &Groups) -> Option<String> {
    let ((folder, ea, integrator), (lw, err)) = groups
        .iter()
        .flat_map(|(k, v)| v.iter().map(move |p| (k, *p)))
        .min_by(|a, b| a.1 .1.total_cmp(&b.1 .1))?;
    let what: Vec<&str> = [folder, ea, integrator]
        .iter()
        .map(|s| s.as_str())
        .filter(|s| !s.is_empty())
        .collect();
    Some(format!(
        "smallest error: {err:.3e}, in {} ({})",
        quantity(10f64.powf(lw), "s"),
        what.join(", ")
    ))
}

/// Table III cells: element count → (rigid ratio %, our step, verified,
/// the paper's step).
type Cells = BTreeMap<i64, Vec<(f64, Option<f64>, bool, Option<f64>)>>;

fn read_stability(name: &str, t: &Table, cells: &mut Cells) -> Result<(), PlotError> {
    let ratio = t.column("rigid_ratio", name)?;
    let el = t.column("elements_per_link", name)?;
    let stable = t.column("dt_stable", name)?;
    let pred = t.column("dt_predicted", name)?;
    let paper = t.column("dt_paper", name)?;
    let verified = t.column("verified", name)?;
    for i in 0..t.rows {
        let (Some(r), Some(n)) = (ratio[i].num(), el[i].num()) else {
            continue;
        };
        let v = verified[i].boolean().unwrap_or(false);
        let ours = if v {
            stable[i].num().or(pred[i].num())
        } else {
            pred[i].num().or(stable[i].num())
        };
        cells.entry(n.round() as i64).or_default().push((
            r * 100.0,
            ours.filter(|d| *d > 0.0),
            v,
            paper[i].num().filter(|d| *d > 0.0),
        ));
    }
    Ok(())
}

/// Builds figure `name` from `inputs`.
pub fn build(name: &str, inputs: &Inputs) -> Result<Figure, PlotError> {
    match name {
        "fig7" => response(name, inputs, "conventional", 7),
        "fig9" => response(name, inputs, "proposed", 9),
        "fig8" => fig8(inputs),
        "fig10" => prop_minus_conv(name, inputs, "Fig. 10"),
        "fig11" => fig11(inputs),
        "fig14" => fig14(inputs),
        "fig15" => fig15(inputs),
        "fig16" => fig16(inputs),
        "fig17" => prop_minus_conv(name, inputs, "Fig. 17"),
        "ex3-ee" => ex3_ee(inputs),
        "ex3-frames" => ex3_frames(inputs),
        "table3" => table3(inputs),
        "work-precision" => work_precision(inputs),
        other => Err(PlotError::UnknownFigure { name: other.into() }),
    }
}
