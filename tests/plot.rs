//! `sweep plot` end to end on tiny grids and history files: every figure is
//! written as a valid PNG and SVG with the expected legend text; the printed
//! comparison numbers equal those computed here from the Parquet histories;
//! bad input is refused with a message naming what is missing (exit 2), an
//! unwritable output folder fails with exit 1.

use arrow_array::cast::AsArray;
use arrow_array::types::{Float64Type, Int64Type};
use arrow_array::RecordBatch;
use flexlink_paper::plot::{plot, Report};
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use std::path::{Path, PathBuf};

use crate::common::{grid_scenario, sweep, write};

fn tmpdir(name: &str) -> PathBuf {
    crate::common::tmpdir("plot", name)
}

/// A cantilever grid: formulation × rigid ratio × elements, 2 ms each.
fn grid(axes: &str, histories: bool) -> String {
    format!(
        r#"
[grid]
name = "plot"
histories = {histories}
{scenario}{axes}
"#,
        scenario = grid_scenario(2e-3, 2e-5)
    )
}

const FORMULATIONS: &str = r#"
[[axis]]
parameter = "formulation"
values = ["proposed", "conventional"]
"#;

const RATIOS_ELEMENTS: &str = r#"
[[axis]]
parameter = "rigid_ratio"
values = [0.0, 0.0625]

[[axis]]
parameter = "elements_per_link"
values = [2, 4]
"#;

/// Runs `text` as a grid into `dir/out`; returns the results folder.
fn run_grid(dir: &Path, text: &str) -> PathBuf {
    let g = write(dir, "g.toml", text);
    let out = dir.join("out");
    let code = sweep(&[
        "run",
        g.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "-q",
    ])
    .unwrap();
    assert_eq!(code, 0);
    out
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
    ])
    .unwrap();
    assert_eq!(code, 0);
    out
}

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

/// Case id of the row with these formulation, rigid ratio and elements.
fn case_id(dir: &Path, formulation: &str, ratio: f64, elements: i64) -> String {
    let parts = flexlink_sweep::output::table::part_files(&dir.join("cases")).unwrap();
    for b in batches(&parts) {
        let ids = b.column_by_name("case_id").unwrap().as_string::<i32>();
        let f = b.column_by_name("formulation").unwrap().as_string::<i32>();
        let r = b
            .column_by_name("rigid_ratio")
            .unwrap()
            .as_primitive::<Float64Type>();
        let e = b
            .column_by_name("elements_per_link")
            .unwrap()
            .as_primitive::<Int64Type>();
        for i in 0..b.num_rows() {
            if f.value(i) == formulation && r.value(i) == ratio && e.value(i) == elements {
                return ids.value(i).to_string();
            }
        }
    }
    panic!("no case {formulation} {ratio} {elements}");
}

/// (t, signal) of case `id` from the long-form histories.
fn history(dir: &Path, id: &str, signal: &str) -> (Vec<f64>, Vec<f64>) {
    let parts = flexlink_sweep::output::table::part_files(&dir.join("histories")).unwrap();
    let mut rows = Vec::new();
    for b in batches(&parts) {
        let ids = b.column_by_name("case_id").unwrap().as_string::<i32>();
        let t = b.column_by_name("t").unwrap().as_primitive::<Float64Type>();
        let s = b
            .column_by_name(signal)
            .unwrap()
            .as_primitive::<Float64Type>();
        for i in 0..b.num_rows() {
            if ids.value(i) == id {
                rows.push((t.value(i), s.value(i)));
            }
        }
    }
    rows.sort_by(|a, b| a.0.total_cmp(&b.0));
    rows.into_iter().unzip()
}

/// The figure's files exist and are a PNG and an SVG; returns the SVG text.
fn check_files(r: &Report, out: &Path, figure: &str) -> String {
    let png = out.join(format!("{figure}.png"));
    let svg = out.join(format!("{figure}.svg"));
    assert_eq!(r.files, vec![png.clone(), svg.clone()]);
    let bytes = std::fs::read(&png).unwrap();
    assert!(bytes.len() > 1000, "{figure}.png has {} bytes", bytes.len());
    assert_eq!(
        &bytes[..8],
        b"\x89PNG\r\n\x1a\n",
        "{figure}.png is not a PNG"
    );
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.contains("<svg"), "{figure}.svg is not an SVG");
    // no temporary files left behind
    for e in std::fs::read_dir(out).unwrap() {
        let n = e.unwrap().file_name().to_string_lossy().into_owned();
        assert!(!n.starts_with('.'), "left over: {n}");
    }
    text
}

/// Row `line` of a printed comparison table: (max |diff|, max |ref|, %).
fn printed(text: &str, line: &str) -> (f64, f64, f64) {
    let row = text
        .lines()
        .find(|l| l.starts_with(&format!("{line} |")))
        .unwrap_or_else(|| panic!("no row {line:?} in\n{text}"));
    let v: Vec<f64> = row
        .split(" | ")
        .skip(1)
        .map(|x| x.trim().parse().unwrap())
        .collect();
    (v[0], v[1], v[2])
}

fn close(a: f64, b: f64, what: &str) {
    assert!(
        (a - b).abs() <= 1e-6 * b.abs().max(1e-300),
        "{what}: printed {a:e}, computed {b:e}"
    );
}

#[test]
fn comparison_figures_from_a_grid_print_the_numbers_of_the_histories() {
    let d = tmpdir("grid");
    let res = run_grid(&d, &grid(&format!("{FORMULATIONS}{RATIOS_ELEMENTS}"), true));
    let figs = d.join("figs");
    // fig10: proposed − conventional at 4 elements, per rigid ratio
    let r = plot("fig10", std::slice::from_ref(&res), &figs).unwrap();
    let svg = check_files(&r, &figs, "fig10");
    assert!(svg.contains("Fig. 10"), "title");
    assert!(
        svg.contains("Lr/Lbm = 0 %") && svg.contains("Lr/Lbm = 6.25 %"),
        "legend"
    );
    // 2 ms of response: times in ms, differences of a few µm
    assert!(
        svg.contains("t (ms)") && svg.contains("(µm)"),
        "axis labels"
    );
    assert_eq!(r.stats.len(), 2);
    for (ratio, label) in [(0.0, "Lr/Lbm = 0 %"), (0.0625, "Lr/Lbm = 6.25 %")] {
        let (tp, p) = history(
            &res,
            &case_id(&res, "proposed", ratio, 4),
            "link1_tip_deflection",
        );
        let (tc, c) = history(
            &res,
            &case_id(&res, "conventional", ratio, 4),
            "link1_tip_deflection",
        );
        assert_eq!(tp, tc, "twins share their sample times");
        assert!(tp.len() > 50);
        let md = crate::common::max_abs_diff(&p, &c) * 1e3;
        let mc = c.iter().fold(0.0f64, |m, b| m.max(b.abs())) * 1e3;
        let (pd, pc, pp) = printed(&r.text, label);
        eprintln!(
            "fig10 {label}: max |p − c| = {md:e} mm of {mc:e} mm ({:.4} %)",
            100.0 * md / mc
        );
        close(pd, md, "max |proposed − conventional|");
        close(pc, mc, "max |conventional|");
        assert!((pp - 100.0 * md / mc).abs() < 1e-4, "percent {pp}");
    }
    // fig11: at 6.25 %, per element count, legend with Lr/Leo
    let r = plot("fig11", std::slice::from_ref(&res), &figs).unwrap();
    let svg = check_files(&r, &figs, "fig11");
    assert!(
        svg.contains("Lr/Leo = 12.5 %") && svg.contains("Lr/Leo = 25 %"),
        "fig11 legend"
    );
    let (tp, p) = history(
        &res,
        &case_id(&res, "proposed", 0.0625, 2),
        "link1_tip_deflection",
    );
    let (_, c) = history(
        &res,
        &case_id(&res, "conventional", 0.0625, 2),
        "link1_tip_deflection",
    );
    assert!(!tp.is_empty());
    let md = crate::common::max_abs_diff(&p, &c) * 1e3;
    close(
        printed(&r.text, "Lr/Leo = 12.5 % (2 elements)").0,
        md,
        "fig11 2 elements",
    );
    // the others draw without error, with their legends
    for (fig, needle) in [
        ("fig7", "Lr/Lbm = 6.25 %"),
        ("fig9", "Lr/Lbm = 6.25 %"),
        ("fig8", "Lr/Lbm = 0 %"),
        ("fig15", "hub angle (rad)"),
        ("fig16", "conventional"),
        ("fig17", "Lr/Lbm = 6.25 %"),
    ] {
        let r =
            plot(fig, std::slice::from_ref(&res), &figs).unwrap_or_else(|e| panic!("{fig}: {e}"));
        let svg = check_files(&r, &figs, fig);
        assert!(svg.contains(needle), "{fig}: no {needle:?}");
    }
    // fig8 pairs the two element counts present (2 and 4) of the conventional cases
    let r = plot("fig8", std::slice::from_ref(&res), &figs).unwrap();
    let (t4, c4) = history(
        &res,
        &case_id(&res, "conventional", 0.0625, 4),
        "link1_tip_deflection",
    );
    let (t2, c2) = history(
        &res,
        &case_id(&res, "conventional", 0.0625, 2),
        "link1_tip_deflection",
    );
    assert_eq!(t4, t2);
    let md = crate::common::max_abs_diff(&c4, &c2) * 1e3;
    close(printed(&r.text, "Lr/Lbm = 6.25 %").0, md, "fig8");
    // through the command line: exit 0, default names
    assert_eq!(
        sweep(&[
            "plot",
            "fig10",
            res.to_str().unwrap(),
            "--out",
            figs.to_str().unwrap()
        ])
        .unwrap(),
        0
    );
    std::fs::remove_dir_all(&d).unwrap();
}

/// A pinned Table I link under a hub torque, 2 ms, damping `alpha`, `beta`.
fn rotating(alpha: f64, beta: f64, formulation: &str) -> String {
    format!(
        r#"
formulation = "{formulation}"
[simulation]
end_time = 2e-3
time_step = 1e-6
sample_interval = 2e-5

[base]
support = "pinned"

[[link]]
length = 0.8
ea = 1.8e7
ei = 13.5
mass_per_length = 0.72
alpha = {alpha:e}
beta = {beta:e}
rigid_left = 0.05
rigid_right = 0.05
elements = 4

[[actuator]]
joint = 0
kind = "torque"
torque = 1.0
profile = {{ kind = "pulse", t0 = 0.0, t1 = 1e-3, t2 = 2e-3 }}
"#
    )
}

#[test]
fn fig14_from_history_files_labels_the_damping_cases() {
    let d = tmpdir("fig14");
    let files = vec![
        simulate(&d, "ab", &rotating(0.1, 1.6e-4, "proposed")),
        simulate(&d, "b", &rotating(0.0, 1.6e-4, "proposed")),
        simulate(&d, "none", &rotating(0.0, 0.0, "proposed")),
    ];
    let figs = d.join("figs");
    let r = plot("fig14", &files, &figs).unwrap();
    let svg = check_files(&r, &figs, "fig14");
    for needle in ["α = 0.1, β = 1.6e-4", "β only", "undamped", "θ hub (µrad)"] {
        assert!(svg.contains(needle), "fig14: no {needle:?}");
    }
    // Example 2 hub and tip figures from history files, proposed vs conventional
    let conv = simulate(&d, "ab-conv", &rotating(0.1, 1.6e-4, "conventional"));
    let both = vec![files[0].clone(), conv.clone()];
    for fig in ["fig15", "fig16", "fig17"] {
        let r = plot(fig, &both, &figs).unwrap_or_else(|e| panic!("{fig}: {e}"));
        let svg = check_files(&r, &figs, fig);
        assert!(svg.contains("Lr/Lbm = 6.25 %"), "{fig} legend");
    }
    std::fs::remove_dir_all(&d).unwrap();
}

/// A three-link arm whose base and joints follow prescribed motions.
fn arm(formulation: &str) -> String {
    let link = "[[link]]\nlength = 0.8\nea = 1.8e7\nei = 13.5\nmass_per_length = 0.72\nrigid_left = 0.05\nrigid_right = 0.05\nelements = 2\n";
    let act = |j: u32| {
        format!("[[actuator]]\njoint = {j}\nkind = \"motion\"\nmotion = {{ kind = \"parabolic\", angle = 0.785, rise_time = 0.02 }}\n")
    };
    format!(
        "formulation = \"{formulation}\"\n[simulation]\nend_time = 0.02\ntime_step = 5e-6\nsample_interval = 1e-3\n\n[base]\nsupport = \"pinned\"\nx = 0.5\ny = -0.25\n\n{link}{link}{link}{}{}{}",
        act(0),
        act(1),
        act(2)
    )
}

#[test]
fn example3_path_and_frames_from_history_files() {
    let d = tmpdir("ex3");
    let p = simulate(&d, "prop", &arm("proposed"));
    let c = simulate(&d, "conv", &arm("conventional"));
    let figs = d.join("figs");
    let r = plot("ex3-ee", &[p.clone(), c], &figs).unwrap();
    let svg = check_files(&r, &figs, "ex3-ee");
    for needle in [
        "proposed",
        "conventional",
        "rigid-link manipulator",
        "end-effector deviation (m)",
    ] {
        assert!(svg.contains(needle), "ex3-ee: no {needle:?}");
    }
    let r = plot("ex3-frames", std::slice::from_ref(&p), &figs).unwrap();
    let svg = check_files(&r, &figs, "ex3-frames");
    assert!(
        svg.contains("t = 0 s") && svg.contains("t = 0.02 s"),
        "frame times"
    );
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn table3_from_a_stability_grid() {
    let d = tmpdir("table3");
    let text = grid(
        "[[axis]]\nparameter = \"rigid_ratio\"\nvalues = [0.0, 0.0625]\n\n[[axis]]\nparameter = \"elements_per_link\"\nvalues = [4]\n\n[stability]\npaper = \"table3\"\n",
        false,
    );
    let res = run_grid(&d, &text);
    let figs = d.join("figs");
    let r = plot("table3", &[res], &figs).unwrap();
    let svg = check_files(&r, &figs, "table3");
    for needle in ["ours, 4 elements", "paper, 4 elements", "Lr/Lbm (%)"] {
        assert!(svg.contains(needle), "table3: no {needle:?}");
    }
    std::fs::remove_dir_all(&d).unwrap();
}

/// `sweep plot ARGS` fails with `code` and a message holding every needle.
fn refused(args: &[&str], code: i32, needles: &[&str]) {
    let mut v = vec!["plot"];
    v.extend_from_slice(args);
    let e = sweep(&v).expect_err("must be refused");
    let msg = e.to_string();
    assert_eq!(e.exit_code(), code, "{msg}");
    for n in needles {
        assert!(msg.contains(n), "message {msg:?} lacks {n:?}");
    }
}

#[test]
fn bad_inputs_are_refused_with_what_is_missing() {
    let d = tmpdir("bad");
    let figs = d.join("figs");
    let figs = figs.to_str().unwrap();
    // unknown figure: the known ones listed
    refused(
        &["fig99", d.to_str().unwrap(), "--out", figs],
        2,
        &["fig99", "fig10", "ex3-frames", "table3"],
    );
    // missing input
    let nowhere = d.join("nowhere");
    refused(
        &["fig7", nowhere.to_str().unwrap(), "--out", figs],
        2,
        &["nowhere", "no such file"],
    );
    // a folder without a cases table
    let empty = d.join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    refused(
        &["fig7", empty.to_str().unwrap(), "--out", figs],
        2,
        &["empty", "no cases table"],
    );
    // a grid run without histories
    let g1 = d.join("nohist");
    std::fs::create_dir_all(&g1).unwrap();
    let res = run_grid(&g1, &grid(FORMULATIONS, false));
    refused(
        &["fig10", res.to_str().unwrap(), "--out", figs],
        2,
        &["histories/", "histories = true"],
    );
    // only proposed cases: no twins
    let g2 = d.join("prop");
    std::fs::create_dir_all(&g2).unwrap();
    let res = run_grid(&g2, &grid(RATIOS_ELEMENTS, true));
    refused(
        &["fig10", res.to_str().unwrap(), "--out", figs],
        2,
        &[
            "fig10 needs conventional and proposed cases with the same parameters",
            "found only proposed",
        ],
    );
    refused(
        &["fig7", res.to_str().unwrap(), "--out", figs],
        2,
        &["fig7 needs conventional cases", "only proposed"],
    );
    // grid histories have no node columns
    refused(
        &["ex3-frames", res.to_str().unwrap(), "--out", figs],
        2,
        &["ex3-frames", "node columns"],
    );
    // a column the figure needs: a clamped cantilever has no rigid system
    let cant = simulate(
        &d,
        "cantilever",
        &crate::common::cantilever_toml(0.05, 2, 1.8e7, 0.1, 1.6e-4, 1e-6, 1e-3),
    );
    refused(
        &["fig14", cant.to_str().unwrap(), "--out", figs],
        2,
        &["rigid_hub_theta", "cantilever.parquet"],
    );
    // table3 without a stability folder
    refused(
        &["table3", res.to_str().unwrap(), "--out", figs],
        2,
        &["table3 needs a stability results folder"],
    );
    // a part file instead of its folder
    let part = flexlink_sweep::output::table::part_files(&res.join("cases")).unwrap()[0].clone();
    refused(
        &["fig9", part.to_str().unwrap(), "--out", figs],
        2,
        &["pass its folder"],
    );
    // nothing was written by any of these
    assert!(!Path::new(figs).exists());
    // an output folder that cannot be created: exit 1, nothing left
    let blocker = write(&d, "blocker", "a file");
    let bad_out = blocker.join("figs");
    refused(
        &[
            "fig9",
            res.to_str().unwrap(),
            "--out",
            bad_out.to_str().unwrap(),
        ],
        1,
        &["blocker", "cannot write"],
    );
    std::fs::remove_dir_all(&d).unwrap();
}

/// (t, signal) of a wide history file.
fn wide(file: &Path, signal: &str) -> (Vec<f64>, Vec<f64>) {
    let mut t = Vec::new();
    let mut s = Vec::new();
    for b in batches(&[file.to_path_buf()]) {
        let bt = b.column_by_name("t").unwrap().as_primitive::<Float64Type>();
        let bs = b
            .column_by_name(signal)
            .unwrap()
            .as_primitive::<Float64Type>();
        t.extend(bt.values().iter());
        s.extend(bs.values().iter());
    }
    (t, s)
}

#[test]
fn twins_sampled_at_other_times_are_compared_by_interpolation() {
    let d = tmpdir("interp");
    let base = crate::common::cantilever_toml(0.05, 4, 1.8e7, 0.1, 1.6e-4, 1e-6, 2e-3);
    let si = "sample_interval = 1e-5";
    assert!(base.contains(si), "the template's sample interval");
    let p = simulate(&d, "prop", &format!("formulation = \"proposed\"\n{base}"));
    let c = simulate(
        &d,
        "conv",
        &format!(
            "formulation = \"conventional\"\n{}",
            base.replace(si, "sample_interval = 3e-5")
        ),
    );
    let figs = d.join("figs");
    let r = plot("fig10", &[p.clone(), c.clone()], &figs).unwrap();
    check_files(&r, &figs, "fig10");
    let (tp, yp) = wide(&p, "link1_tip_deflection");
    let (tc, yc) = wide(&c, "link1_tip_deflection");
    assert_ne!(tp.len(), tc.len());
    // linear interpolation of the conventional history at the proposed times
    let mut md = 0.0f64;
    for (t, y) in tp.iter().zip(&yp) {
        if *t > tc[tc.len() - 1] {
            continue;
        }
        let j = tc.iter().rposition(|s| s <= t).unwrap().min(tc.len() - 2);
        let w = (t - tc[j]) / (tc[j + 1] - tc[j]);
        md = md.max((y - (yc[j] + w * (yc[j + 1] - yc[j]))).abs());
    }
    let mc = yc.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let (pd, pc, _) = printed(&r.text, "Lr/Lbm = 6.25 %");
    close(pd, md * 1e3, "interpolated max |proposed − conventional|");
    close(pc, mc * 1e3, "max |conventional|");
    std::fs::remove_dir_all(&d).unwrap();
}
