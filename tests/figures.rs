//! How `sweep plot` draws: axis units rescaled to the data, legends off
//! the curves, antialiased PNG lines, the SVG's font family, and the
//! headline number printed on each figure equal to the number computed
//! here from the same data. Facts are read back from the written files
//! (SVG text and shapes, decoded PNG pixels, the font's name table).

use arrow_array::cast::AsArray;
use arrow_array::types::Float64Type;
use arrow_array::{Array, RecordBatch};
use flexlink_paper::plot::figures::{Figure, Legend, Line, Panel, Style};
use flexlink_paper::plot::render::{self, quantity, scale_unit};
use flexlink_paper::plot::{plot, Report};
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use std::path::{Path, PathBuf};

use crate::common::{sweep, write};

fn tmpdir(name: &str) -> PathBuf {
    crate::common::tmpdir("figures", name)
}

// ------------------------------------------------------------ units

fn unit_is(magnitude: f64, unit: &str, factor: f64, new_unit: &str) {
    let (f, u) = scale_unit(magnitude, unit);
    assert_eq!(u, new_unit, "{magnitude} {unit}");
    assert!(
        (f - factor).abs() <= 1e-12 * factor,
        "{magnitude} {unit}: factor {f}, expected {factor}"
    );
}

#[test]
fn units_take_the_prefix_that_suits_the_magnitude() {
    // 4e-3 mm is 4 µm
    unit_is(4e-3, "mm", 1e3, "µm");
    // deflections of 4e-6 m
    unit_is(4e-6, "m", 1e6, "µm");
    // 0.5 s stays in seconds, 2 ms does not
    unit_is(0.5, "s", 1.0, "s");
    unit_is(2e-3, "s", 1e3, "ms");
    // the boundary: 0.1 of a unit keeps the unit, below it the next prefix
    unit_is(0.1, "m", 1.0, "m");
    unit_is(0.09, "m", 1e3, "mm");
    unit_is(100.0, "mm", 1e-3, "m");
    unit_is(99.0, "mm", 1.0, "mm");
    // larger values move up
    unit_is(150.0, "mm", 1e-3, "m");
    unit_is(2500.0, "m", 1e-3, "km");
    // radians take prefixes too; "u" is read as µ
    unit_is(1.2, "rad", 1.0, "rad");
    unit_is(3e-5, "rad", 1e6, "µrad");
    unit_is(3e-2, "urad", 1e3, "nrad");
    unit_is(5e-6, "s", 1e6, "µs");
    // no SI base, zero or not finite: unchanged
    unit_is(5e-3, "%", 1.0, "%");
    unit_is(0.0, "mm", 1.0, "mm");
    unit_is(f64::NAN, "mm", 1.0, "mm");
    unit_is(f64::INFINITY, "m", 1.0, "m");
    unit_is(1e-3, "", 1.0, "");
    // a printed quantity: four significant digits, no exponent
    assert_eq!(quantity(4.2e-3, "mm"), "4.2 µm");
    assert_eq!(quantity(24.66630, "mm"), "24.67 mm");
    assert_eq!(quantity(-3.283936e-3, "mm"), "-3.284 µm");
    assert_eq!(quantity(0.0169, "%"), "0.0169 %");
}

/// The text elements of an SVG: (attributes, text).
fn texts(svg: &str) -> Vec<(String, String)> {
    let mut out = Vec::new();
    for chunk in svg.split("<text").skip(1) {
        let Some((attrs, rest)) = chunk.split_once('>') else {
            continue;
        };
        let body = rest.split("</text>").next().unwrap_or("");
        out.push((attrs.to_string(), body.trim().to_string()));
    }
    out
}

/// Attribute `name` of an element's attribute text.
fn attr<'a>(attrs: &'a str, name: &str) -> Option<&'a str> {
    let start = attrs.find(&format!(" {name}=\""))? + name.len() + 3;
    let len = attrs[start..].find('"')?;
    Some(&attrs[start..start + len])
}

fn line(label: Option<&str>, points: Vec<(f64, f64)>, color: (u8, u8, u8)) -> Line {
    Line {
        label: label.map(str::to_string),
        points,
        color,
        style: Style::Solid,
    }
}

fn panel(x_label: &str, y_label: &str, lines: Vec<Line>, legend: Legend) -> Panel {
    Panel {
        caption: None,
        x_label: x_label.into(),
        y_label: y_label.into(),
        lines,
        log_y: false,
        equal_axes: false,
        legend,
    }
}

fn figure(name: &str, title: &str, panels: Vec<Panel>) -> Figure {
    Figure {
        name: name.into(),
        title: title.into(),
        panels,
        stats_what: String::new(),
        stats_reference: String::new(),
        stats: Vec::new(),
    }
}

/// Writes `fig` into a fresh folder; returns (SVG text, PNG path).
fn render_fig(fig: &Figure, dir: &Path) -> (String, PathBuf) {
    let files = render::write(fig, dir).unwrap();
    (
        std::fs::read_to_string(&files[1]).unwrap(),
        files[0].clone(),
    )
}

#[test]
fn axes_are_labelled_in_the_unit_of_their_data_with_plain_ticks() {
    let d = tmpdir("units");
    // a deflection of up to 4e-6 m over 2 ms
    let pts: Vec<(f64, f64)> = (0..=100)
        .map(|i| {
            let t = 2e-3 * i as f64 / 100.0;
            (t, 4e-6 * (t / 2e-3).powi(2))
        })
        .collect();
    let fig = figure(
        "units",
        "units",
        vec![panel(
            "t (s)",
            "tip deflection (m)",
            vec![line(Some("a"), pts, (31, 119, 180))],
            Legend::UpperLeft,
        )],
    );
    let (svg, _) = render_fig(&fig, &d);
    let t = texts(&svg);
    let has = |s: &str| t.iter().any(|(_, b)| b == s);
    assert!(has("tip deflection (µm)"), "y label: {t:?}");
    assert!(has("t (ms)"), "x label");
    // tick labels: numbers without exponents, reaching the data's 4 µm and 2 ms
    let ticks: Vec<f64> = t
        .iter()
        .filter(|(_, b)| b.parse::<f64>().is_ok())
        .map(|(_, b)| {
            assert!(!b.contains('e'), "tick {b:?} has an exponent");
            b.parse().unwrap()
        })
        .collect();
    assert!(ticks.len() > 10, "ticks {ticks:?}");
    let top = ticks.iter().fold(0.0f64, |m, v| m.max(*v));
    assert!((2.0..=4.5).contains(&top), "largest tick {top}");
    assert!(
        ticks.contains(&4.0) && ticks.contains(&2.0),
        "ticks {ticks:?}"
    );
    std::fs::remove_dir_all(&d).unwrap();
}

// ------------------------------------------------------------ legends

/// The legend box of an SVG (x0, y0, x1, y1): the rectangle with the
/// legend's grey border.
fn legend_box(svg: &str) -> (f64, f64, f64, f64) {
    let rect = svg
        .split("<rect")
        .skip(1)
        .find(|r| r.contains("stroke=\"#A0A0A0\""))
        .expect("a legend box");
    let v = |n: &str| attr(rect, n).unwrap().parse::<f64>().unwrap();
    let (x, y) = (v("x"), v("y"));
    (x, y, x + v("width"), y + v("height"))
}

/// The polylines drawn in colour `hex`, as point lists.
fn polylines(svg: &str, hex: &str) -> Vec<Vec<(f64, f64)>> {
    svg.split("<polyline")
        .skip(1)
        .filter(|p| attr(p, "stroke") == Some(hex))
        .map(|p| {
            attr(p, "points")
                .unwrap()
                .split_whitespace()
                .map(|xy| {
                    let (x, y) = xy.split_once(',').unwrap();
                    (x.parse().unwrap(), y.parse().unwrap())
                })
                .collect()
        })
        .collect()
}

/// Every curve of colour `hex` (but the legend's own 24-px samples, which
/// lie inside the box) stays out of the legend box: checked at 50 points
/// along each segment.
fn curves_avoid_the_legend(svg: &str, hex: &str) {
    let b = legend_box(svg);
    let inside = |(x, y): (f64, f64)| x >= b.0 && x <= b.2 && y >= b.1 && y <= b.3;
    let mut checked = 0;
    for pl in polylines(svg, hex) {
        if pl.len() == 2 && pl.iter().all(|q| inside(*q)) {
            continue; // the legend sample
        }
        for s in pl.windows(2) {
            for i in 0..=50 {
                let w = i as f64 / 50.0;
                let q = (
                    s[0].0 + w * (s[1].0 - s[0].0),
                    s[0].1 + w * (s[1].1 - s[0].1),
                );
                assert!(!inside(q), "{hex} passes through the legend {b:?} at {q:?}");
                checked += 1;
            }
        }
    }
    assert!(checked >= 50, "{hex}: {checked} points checked");
}

#[test]
fn the_legend_goes_where_no_curve_is() {
    let d = tmpdir("legend");
    // along the left and top edges: only the lower right is free, though
    // the panel asks for the upper right
    let edge = vec![(0.0, 0.0), (0.0, 1.0), (1.0, 1.0)];
    let fig = figure(
        "corner",
        "corner",
        vec![panel(
            "x (m)",
            "y (m)",
            vec![
                line(Some("the edge curve"), edge, (255, 0, 0)),
                line(Some("second"), vec![(0.0, 0.5), (0.3, 0.5)], (0, 0, 255)),
            ],
            Legend::UpperRight,
        )],
    );
    let (svg, _) = render_fig(&fig, &d);
    curves_avoid_the_legend(&svg, "#FF0000");
    curves_avoid_the_legend(&svg, "#0000FF");
    // the lower right: right of the middle, below it
    let b = legend_box(&svg);
    assert!(b.0 > 500.0 && b.1 > 300.0, "legend at {b:?}");
    // a curve through every corner: room is made above it
    let wave: Vec<(f64, f64)> = (0..=400)
        .map(|i| {
            let x = i as f64 / 400.0;
            (x, (40.0 * x).sin())
        })
        .collect();
    let labels = ["one", "two", "three", "four"];
    let lines = labels
        .iter()
        .enumerate()
        .map(|(i, l)| {
            let c = [(255, 0, 0), (0, 0, 255), (0, 128, 0), (128, 0, 128)][i];
            let pts = wave
                .iter()
                .map(|q| (q.0, q.1 * (1.0 - 0.1 * i as f64)))
                .collect();
            line(Some(l), pts, c)
        })
        .collect();
    let fig = figure(
        "full",
        "full",
        vec![panel("t (s)", "y (m)", lines, Legend::LowerLeft)],
    );
    let (svg, _) = render_fig(&fig, &d);
    for hex in ["#FF0000", "#0000FF", "#008000", "#800080"] {
        curves_avoid_the_legend(&svg, hex);
    }
    std::fs::remove_dir_all(&d).unwrap();
}

// -------------------------------------------------------- antialiasing

#[test]
fn png_lines_are_antialiased_at_the_size_asked() {
    let d = tmpdir("aa");
    // a shallow red line (45 px rise over the 885 px of the plot) of 200
    // segments, beside a blue one that sets the y range: drawn with its
    // vertices on whole pixels, it would wobble by up to half a pixel
    let fig = figure(
        "shallow",
        "a shallow line",
        vec![panel(
            "x (m)",
            "y (m)",
            vec![
                line(
                    None,
                    (0..=200)
                        .map(|i| (i as f64 / 200.0, i as f64 / 2000.0))
                        .collect(),
                    (255, 0, 0),
                ),
                line(None, vec![(0.0, 0.0), (0.0, 1.0)], (0, 0, 255)),
            ],
            Legend::UpperRight,
        )],
    );
    let (_, png_path) = render_fig(&fig, &d);
    let dec = png::Decoder::new(std::fs::File::open(&png_path).unwrap());
    let mut reader = dec.read_info().unwrap();
    let mut buf = vec![0u8; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    // one panel under a title band: 1000 × (50 + 520)
    assert_eq!((info.width, info.height), (1000, 570));
    assert_eq!(render::size(&fig), (1000, 570));
    assert_eq!(info.color_type, png::ColorType::Rgb);
    let (w, h) = (info.width as usize, info.height as usize);
    let px = |x: usize, y: usize| &buf[(y * w + x) * 3..(y * w + x) * 3 + 3];
    // red of coverage a over a grey g is (g + (255 − g)·a, g·(1 − a), same):
    // R − G = 255·a on white and on the grid lines alike. The line's centre
    // in each column is its coverage-weighted row.
    let mut centres = Vec::new();
    let mut shades = 0;
    for x in 0..w {
        let (mut sum, mut weight) = (0.0, 0.0);
        for y in 0..h {
            let p = px(x, y);
            if p[0] > p[1] && p[1] == p[2] {
                let a = (p[0] - p[1]) as f64 / 255.0;
                sum += a * y as f64;
                weight += a;
                shades += usize::from(a < 0.98);
            }
        }
        if weight > 1.0 {
            centres.push((x as f64, sum / weight));
        }
    }
    assert!(
        centres.len() > 700,
        "{} columns hold the red line",
        centres.len()
    );
    assert!(shades > 700, "{shades} partly covered pixels");
    // the centres of an aliased line step by whole pixels (a residual of
    // about 1/√12 = 0.29 px from a straight line); antialiased, they follow it
    let n = centres.len() as f64;
    let (mx, my) = centres
        .iter()
        .fold((0.0, 0.0), |(a, b), c| (a + c.0 / n, b + c.1 / n));
    let sxy: f64 = centres.iter().map(|c| (c.0 - mx) * (c.1 - my)).sum();
    let sxx: f64 = centres.iter().map(|c| (c.0 - mx).powi(2)).sum();
    let slope = sxy / sxx;
    let rms = (centres
        .iter()
        .map(|c| (c.1 - my - slope * (c.0 - mx)).powi(2))
        .sum::<f64>()
        / n)
        .sqrt();
    eprintln!("antialiasing: slope {slope:.4}, rms {rms:.4} px over {n} columns");
    assert!(rms < 0.12, "line centres {rms} px off a straight line");
    std::fs::remove_dir_all(&d).unwrap();
}

// ---------------------------------------------------------------- font

/// The family name (name ID 1) in the name table of a TrueType font.
fn ttf_family(font: &[u8]) -> String {
    let u16_at = |i: usize| u16::from_be_bytes([font[i], font[i + 1]]) as usize;
    let u32_at = |i: usize| u32::from_be_bytes(font[i..i + 4].try_into().unwrap()) as usize;
    let tables = u16_at(4);
    let name = (0..tables)
        .map(|t| 12 + 16 * t)
        .find(|&r| &font[r..r + 4] == b"name")
        .map(|r| u32_at(r + 8))
        .expect("a name table");
    let (count, strings) = (u16_at(name + 2), name + u16_at(name + 4));
    for i in 0..count {
        let r = name + 6 + 12 * i;
        let (platform, id, len, off) = (u16_at(r), u16_at(r + 6), u16_at(r + 8), u16_at(r + 10));
        let bytes = &font[strings + off..strings + off + len];
        if id == 1 && platform == 3 {
            let units: Vec<u16> = bytes
                .chunks(2)
                .map(|c| u16::from_be_bytes([c[0], c[1]]))
                .collect();
            return String::from_utf16(&units).unwrap();
        }
        if id == 1 && platform == 1 {
            return String::from_utf8(bytes.to_vec()).unwrap();
        }
    }
    panic!("no family name");
}

#[test]
fn svg_text_names_the_embedded_font_first_and_a_generic_family_last() {
    let d = tmpdir("font");
    let fig = figure(
        "font",
        "Title\nheadline 1.5 mm",
        vec![panel(
            "t (s)",
            "y (m)",
            vec![line(
                Some("a curve"),
                vec![(0.0, 0.0), (1.0, 1.0)],
                (0, 0, 0),
            )],
            Legend::UpperLeft,
        )],
    );
    let (svg, _) = render_fig(&fig, &d);
    let font = std::fs::read(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("crates/paper/assets/DejaVuSans.ttf"),
    )
    .unwrap();
    let family = ttf_family(&font);
    assert_eq!(family, "DejaVu Sans");
    let t = texts(&svg);
    assert!(t.len() > 10, "{} text elements", t.len());
    for (attrs, body) in &t {
        let list = attr(attrs, "font-family").unwrap_or_else(|| panic!("{body:?}: no font"));
        let names: Vec<&str> = list.split(',').map(str::trim).collect();
        assert_eq!(names[0], family, "{body:?}");
        assert_eq!(names.last(), Some(&"sans-serif"), "{body:?}");
    }
    // the headline is its own line under the title
    assert!(t.iter().any(|(_, b)| b == "Title"));
    assert!(t.iter().any(|(_, b)| b == "headline 1.5 mm"));
    assert_eq!(render::size(&fig).1, 50 + 24 + 520);
    std::fs::remove_dir_all(&d).unwrap();
}

// ----------------------------------------------------------- headlines

fn batches(files: &[PathBuf]) -> Vec<RecordBatch> {
    let mut v = Vec::new();
    for p in files {
        let r = ParquetRecordBatchReaderBuilder::try_new(std::fs::File::open(p).unwrap()).unwrap();
        for b in r.build().unwrap() {
            v.push(b.unwrap());
        }
    }
    v
}

/// (t, signal) of a wide history file.
fn wide(file: &Path, signal: &str) -> (Vec<f64>, Vec<f64>) {
    let mut t = Vec::new();
    let mut s = Vec::new();
    for b in batches(&[file.to_path_buf()]) {
        let col = |n: &str| {
            b.column_by_name(n)
                .unwrap()
                .as_primitive::<Float64Type>()
                .clone()
        };
        t.extend(col("t").values().iter());
        s.extend(col(signal).values().iter());
    }
    (t, s)
}

/// Runs scenario `text` with `sweep simulate` into `dir/<name>.parquet`.
fn simulate(dir: &Path, name: &str, text: &str) -> PathBuf {
    let s = write(dir, &format!("{name}.toml"), text);
    let out = dir.join(format!("{name}.parquet"));
    let code = sweep(&[
        "simulate",
        s.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "-q",
    ]);
    assert_eq!(code.unwrap(), 0);
    out
}

/// A pinned Table I link with rigid ends (6.25 %) under a hub torque pulse.
fn rotating(formulation: &str) -> String {
    format!(
        "formulation = \"{formulation}\"\n[simulation]\nend_time = 4e-3\ntime_step = 1e-6\nsample_interval = 2e-5\n\n[base]\nsupport = \"pinned\"\n\n[[link]]\nlength = 0.8\nea = 1.8e7\nei = 13.5\nmass_per_length = 0.72\nalpha = 0.1\nbeta = 1.6e-4\nrigid_left = 0.05\nrigid_right = 0.05\nelements = 4\n\n[[actuator]]\njoint = 0\nkind = \"torque\"\ntorque = 1.0\nprofile = {{ kind = \"pulse\", t0 = 0.0, t1 = 1e-3, t2 = 2e-3 }}\n"
    )
}

/// The headline of a written figure: the text element right after the title.
fn headline(r: &Report, title_start: &str) -> String {
    let svg = std::fs::read_to_string(&r.files[1]).unwrap();
    let t = texts(&svg);
    let i = t
        .iter()
        .position(|(_, b)| b.starts_with(title_start))
        .expect("the title");
    t[i + 1].1.clone()
}

/// "3.284 µm" in metres (the prefixes a length can print with).
fn metres(s: &str) -> f64 {
    let (v, unit) = s.trim().split_once(' ').unwrap();
    let f = match unit {
        "m" => 1.0,
        "mm" => 1e-3,
        "µm" => 1e-6,
        "nm" => 1e-9,
        "pm" => 1e-12,
        u => panic!("unit {u:?}"),
    };
    v.parse::<f64>().unwrap() * f
}

fn near(printed: f64, computed: f64, what: &str) {
    // four significant digits
    assert!(
        (printed - computed).abs() <= 6e-4 * computed.abs(),
        "{what}: printed {printed:e}, computed {computed:e}"
    );
}

/// The text between `a` and `b` in `s`.
fn between<'a>(s: &'a str, a: &str, b: &str) -> &'a str {
    let i = s.find(a).unwrap_or_else(|| panic!("{a:?} not in {s:?}")) + a.len();
    let j = s[i..]
        .find(b)
        .unwrap_or_else(|| panic!("{b:?} not in {s:?}"))
        + i;
    &s[i..j]
}

#[test]
fn figures_print_their_headline_number_from_the_plotted_data() {
    let d = tmpdir("headline");
    let p = simulate(&d, "prop", &rotating("proposed"));
    let c = simulate(&d, "conv", &rotating("conventional"));
    let figs = d.join("figs");
    // fig17: the largest ratio of max |proposed − conventional| to max |conventional|
    let r = plot("fig17", &[p.clone(), c.clone()], &figs).unwrap();
    let h = headline(&r, "Fig. 17");
    let (tp, yp) = wide(&p, "link1_tip_deflection");
    let (tc, yc) = wide(&c, "link1_tip_deflection");
    assert_eq!(tp, tc, "twins share their sample times");
    let md = crate::common::max_abs_diff(&yp, &yc);
    let mc = yc.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    eprintln!("fig17 headline: {h}");
    near(
        between(&h, "at most ", " %").parse().unwrap(),
        100.0 * md / mc,
        "percent",
    );
    near(
        metres(between(&h, "conventional| = ", " of")),
        md,
        "max |p − c|",
    );
    near(
        metres(between(&h, "max |conventional| = ", " (")),
        mc,
        "max |c|",
    );
    assert!(h.ends_with("(Lr/Lbm = 6.25 %)"), "{h}");
    // the CLI's comparison row says the same (in mm)
    near(r.stats[0].max_abs_diff * 1e-3, md, "stats row");
    // fig15: the largest |tip deflection| of the conventional case
    let r = plot("fig15", std::slice::from_ref(&c), &figs).unwrap();
    let h = headline(&r, "Fig. 15");
    eprintln!("fig15 headline: {h}");
    near(
        metres(between(&h, "largest |tip deflection|: ", " (")),
        mc,
        "fig15 peak",
    );
    std::fs::remove_dir_all(&d).unwrap();
}

/// The Parquet files anywhere under `dir` with a `dt_paper` column.
fn stability_files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            out.extend(stability_files(&p));
        } else if p.extension().is_some_and(|x| x == "parquet")
            && batches(std::slice::from_ref(&p))
                .iter()
                .any(|b| b.column_by_name("dt_paper").is_some())
        {
            out.push(p);
        }
    }
    out
}

#[test]
fn table3_prints_its_worst_ratio_to_the_paper() {
    let d = tmpdir("table3");
    let g = write(
        &d,
        "g.toml",
        &format!(
            "[grid]\nname = \"t3\"\n{}\n[[axis]]\nparameter = \"rigid_ratio\"\nvalues = [0.0, 0.0625]\n\n[[axis]]\nparameter = \"elements_per_link\"\nvalues = [4]\n\n[stability]\npaper = \"table3\"\n",
            crate::common::grid_scenario(2e-3, 2e-5)
        ),
    );
    let res = d.join("out");
    let code = sweep(&[
        "run",
        g.to_str().unwrap(),
        "--out",
        res.to_str().unwrap(),
        "-q",
    ]);
    assert_eq!(code.unwrap(), 0);
    // our step (the verified one, else the prediction) over the paper's
    let mut ratios = Vec::new();
    for b in batches(&stability_files(&res)) {
        let f = |n: &str| {
            b.column_by_name(n)
                .unwrap()
                .as_primitive::<Float64Type>()
                .clone()
        };
        let (stable, pred, paper) = (f("dt_stable"), f("dt_predicted"), f("dt_paper"));
        let verified = b.column_by_name("verified").unwrap().as_boolean().clone();
        for i in 0..b.num_rows() {
            let ours = if !verified.is_null(i) && verified.value(i) && !stable.is_null(i) {
                stable.value(i)
            } else {
                pred.value(i)
            };
            if !paper.is_null(i) {
                ratios.push(ours / paper.value(i));
            }
        }
    }
    assert_eq!(ratios.len(), 2, "two cells with the paper's step");
    let worst = ratios
        .iter()
        .copied()
        .max_by(|a, b| a.ln().abs().total_cmp(&b.ln().abs()))
        .unwrap();
    let lo = ratios.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = ratios.iter().copied().fold(0.0, f64::max);
    let r = plot("table3", &[res], &d.join("figs")).unwrap();
    let h = headline(&r, "Table III");
    eprintln!("table3 headline: {h}");
    near(
        between(&h, "ours / paper: ", " to").parse().unwrap(),
        lo,
        "lowest ratio",
    );
    near(
        between(&h, " to ", ";").parse().unwrap(),
        hi,
        "highest ratio",
    );
    near(
        between(&h, "farthest from 1: ", " (").parse().unwrap(),
        worst,
        "worst ratio",
    );
    std::fs::remove_dir_all(&d).unwrap();
}
