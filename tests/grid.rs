//! `sweep run` end to end on small grids: parallel run, schema, metrics,
//! determinism across threads and shards, kill + resume, bad input.

use arrow_array::{Array, BooleanArray, Float64Array, Int64Array, RecordBatch, StringArray};
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::common::{grid_scenario, sweep, write};

fn tmpdir(name: &str) -> PathBuf {
    crate::common::tmpdir("grid", name)
}

/// A small grid: 3 rigid ratios × 2 element counts, 0.01 s each.
fn small_grid(extra: &str) -> String {
    format!(
        r#"
[grid]
name = "small"
reference = {{ rigid_ratio = 0.0, elements_per_link = 4 }}
histories = true
flush_rows = 2
{extra}

{scenario}
[[axis]]
parameter = "rigid_ratio"
values = [0.0, 0.03125, 0.0625]

[[axis]]
parameter = "elements_per_link"
values = [2, 4]
"#,
        scenario = grid_scenario(0.01, 1e-4)
    )
}

/// One cell of the small grid (6.25 %, 4 elements), without histories or a
/// reference, for stability searches (append a `[stability]` section).
fn stability_cell() -> String {
    small_grid("")
        .replace("histories = true", "")
        .replace(
            "reference = { rigid_ratio = 0.0, elements_per_link = 4 }",
            "",
        )
        .replace("values = [0.0, 0.03125, 0.0625]", "values = [0.0625]")
        .replace("values = [2, 4]", "values = [4]")
}

/// The main table's folder of results folder `out`: `stability/` when it
/// exists, else `cases/`.
fn main_table(out: &Path) -> PathBuf {
    let stability = out.join("stability");
    if stability.is_dir() {
        stability
    } else {
        out.join("cases")
    }
}

/// Every row of the main table of results folder `out`, as column →
/// printed value.
fn read_rows(out: &Path) -> Vec<BTreeMap<String, String>> {
    read_parts(&main_table(out))
}

/// Every row of the `*.parquet` parts of `dir`, as column → printed value.
fn read_parts(dir: &Path) -> Vec<BTreeMap<String, String>> {
    let mut rows = Vec::new();
    for p in flexlink_sweep::output::table::part_files(dir).unwrap() {
        let r = ParquetRecordBatchReaderBuilder::try_new(std::fs::File::open(&p).unwrap()).unwrap();
        for b in r.build().unwrap() {
            rows.extend(batch_rows(&b.unwrap()));
        }
    }
    rows
}

/// `sweep run G --out OUT --resume -q`, which must succeed.
fn resume(grid: &Path, out: &Path) {
    sweep(&[
        "run",
        grid.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--resume",
        "-q",
    ])
    .unwrap();
}

/// The case ids of `rows`, sorted (duplicates kept).
fn sorted_ids(rows: &[BTreeMap<String, String>]) -> Vec<String> {
    let mut ids: Vec<String> = rows.iter().map(|r| r["case_id"].clone()).collect();
    ids.sort();
    ids
}

fn batch_rows(b: &RecordBatch) -> Vec<BTreeMap<String, String>> {
    let schema = b.schema();
    (0..b.num_rows())
        .map(|i| {
            schema
                .fields()
                .iter()
                .zip(b.columns())
                .map(|(f, c)| {
                    let v = if c.is_null(i) {
                        "null".to_string()
                    } else if let Some(a) = c.as_any().downcast_ref::<Float64Array>() {
                        format!("{:e}", a.value(i))
                    } else if let Some(a) = c.as_any().downcast_ref::<Int64Array>() {
                        a.value(i).to_string()
                    } else if let Some(a) = c.as_any().downcast_ref::<StringArray>() {
                        a.value(i).to_string()
                    } else if let Some(a) = c.as_any().downcast_ref::<BooleanArray>() {
                        a.value(i).to_string()
                    } else {
                        "?".into()
                    };
                    (f.name().clone(), v)
                })
                .collect()
        })
        .collect()
}

/// Rows keyed by case_index, without the wall time.
fn comparable(mut rows: Vec<BTreeMap<String, String>>) -> Vec<BTreeMap<String, String>> {
    for r in &mut rows {
        r.remove("wall_time");
    }
    rows.sort_by_key(|r| r["case_index"].parse::<i64>().unwrap());
    rows
}

#[test]
fn a_small_grid_runs_in_parallel_with_the_documented_table() {
    let d = tmpdir("small");
    let g = write(&d, "g.toml", &small_grid(""));
    let out = d.join("out");
    assert_eq!(
        sweep(&[
            "run",
            g.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--threads",
            "2",
            "-q"
        ])
        .unwrap(),
        0
    );
    let rows = comparable(read_rows(&out));
    assert_eq!(rows.len(), 6);
    // ids are unique and stable (16 hex digits)
    let mut ids: Vec<&String> = rows.iter().map(|r| &r["case_id"]).collect();
    ids.dedup();
    assert_eq!(ids.len(), 6);
    assert!(ids.iter().all(|i| i.len() == 16));
    // parameters and resolved fields in their own columns
    assert_eq!(rows[0]["rigid_ratio"], "0e0");
    assert_eq!(rows[1]["elements_per_link"], "4");
    assert_eq!(rows[5]["link1_rigid_left"], format!("{:e}", 0.0625 * 0.8));
    assert_eq!(rows[5]["link1_ea"], "1.8e7");
    assert_eq!(rows[0]["simulation_time_step"], "1e-6");
    for r in &rows {
        assert_eq!(r["outcome"], "completed");
        assert_eq!(r["steps"], "10000");
        // static value: analytic cantilever with rigid root and tip
        let a: f64 = r["link1_rigid_left"].parse().unwrap();
        let lf = 0.8 - 2.0 * a;
        let want = (lf.powi(3) / 3.0 + a * lf * lf + a * a * lf) / 13.5;
        let got: f64 = r["static_tip_deflection"].parse().unwrap();
        assert!(((got - want) / want).abs() < 1e-9, "{got} vs {want}");
        let rel: f64 = r["energy_balance_relative"].parse().unwrap();
        assert!(rel < 1e-8, "energy balance {rel}");
    }
    // the reference case (ratio 0, 4 elements = case 1) differs from itself by 0
    assert_eq!(rows[1]["reference_diff_max"], "0e0");
    let other: f64 = rows[5]["reference_diff_max"].parse().unwrap();
    assert!(other > 1e-6, "rigid zones change the response: {other}");
    // schema: units and docs in the field metadata, grid text in the key-value metadata
    let p = &flexlink_sweep::output::table::part_files(&main_table(&out)).unwrap()[0];
    let b = ParquetRecordBatchReaderBuilder::try_new(std::fs::File::open(p).unwrap()).unwrap();
    let kv: BTreeMap<String, String> = b
        .metadata()
        .file_metadata()
        .key_value_metadata()
        .unwrap()
        .iter()
        .map(|k| (k.key.clone(), k.value.clone().unwrap_or_default()))
        .collect();
    assert!(kv["flexlink.grid"].contains("rigid_ratio"));
    assert_eq!(kv["flexlink.table"], "cases");
    assert_eq!(
        b.schema()
            .field_with_name("tip_deflection_max")
            .unwrap()
            .metadata()["unit"],
        "m"
    );
    assert_eq!(
        b.schema().field_with_name("wall_time").unwrap().metadata()["unit"],
        "s"
    );
    // histories: long form, one block per case
    let h = read_parts(&out.join("histories"));
    assert_eq!(h.len(), 6 * 101);
    assert!(h.iter().all(|r| ids.contains(&&r["case_id"])));
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn results_do_not_depend_on_threads_or_shards() {
    let d = tmpdir("determinism");
    let g = write(&d, "g.toml", &small_grid(""));
    let gs = g.to_str().unwrap();
    let one = d.join("one");
    let two = d.join("two");
    let sharded = d.join("sharded");
    sweep(&[
        "run",
        gs,
        "--out",
        one.to_str().unwrap(),
        "--threads",
        "1",
        "-q",
    ])
    .unwrap();
    sweep(&[
        "run",
        gs,
        "--out",
        two.to_str().unwrap(),
        "--threads",
        "2",
        "-q",
    ])
    .unwrap();
    for s in ["1/3", "2/3", "3/3"] {
        sweep(&[
            "run",
            gs,
            "--out",
            sharded.to_str().unwrap(),
            "--shard",
            s,
            "-q",
        ])
        .unwrap();
    }
    let (a, b, c) = (
        comparable(read_rows(&one)),
        comparable(read_rows(&two)),
        comparable(read_rows(&sharded)),
    );
    assert_eq!(a.len(), 6);
    assert_eq!(a, b, "1 vs 2 threads");
    assert_eq!(a, c, "unsharded vs 3 shards");
    std::fs::remove_dir_all(&d).unwrap();
}

/// Not a test on its own: the child process of the kill-and-resume test.
#[test]
#[ignore]
fn child_run_grid() {
    if let (Ok(g), Ok(o)) = (
        std::env::var("FLEXLINK_CHILD_GRID"),
        std::env::var("FLEXLINK_CHILD_OUT"),
    ) {
        let _ = sweep(&["run", &g, "--out", &o, "--threads", "1", "-q"]);
    }
}

/// `sweep run GRID --out OUT` in a child process (this test binary running
/// [`child_run_grid`]), so that it can be killed or interrupted.
fn spawn_child(grid: &Path, out: &Path) -> std::process::Child {
    std::process::Command::new(std::env::current_exe().unwrap())
        .args([
            "--ignored",
            "--exact",
            "grid::child_run_grid",
            "--nocapture",
            "--test-threads",
            "1",
        ])
        .env("FLEXLINK_CHILD_GRID", grid)
        .env("FLEXLINK_CHILD_OUT", out)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap()
}

#[test]
fn killed_run_resumes_with_every_case_exactly_once() {
    let d = tmpdir("kill");
    // 30 cases, one part per case
    let text = small_grid("")
        .replace("flush_rows = 2", "flush_rows = 1")
        .replace(
            "values = [2, 4]",
            "values = [2, 3, 4, 5, 6, 7, 8, 9, 10, 11]",
        );
    let g = write(&d, "g.toml", &text);
    let out = d.join("out");
    let mut child = spawn_child(&g, &out);
    let start = std::time::Instant::now();
    loop {
        let n = flexlink_sweep::output::table::part_files(&main_table(&out))
            .map(|v| v.len())
            .unwrap_or(0);
        if n >= 3 || start.elapsed().as_secs() > 120 {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let before = read_rows(&out).len();
    assert!(
        (3..30).contains(&before),
        "killed mid-run: {before} rows written"
    );
    resume(&g, &out);
    let rows = read_rows(&out);
    let mut ids = sorted_ids(&rows);
    let n = ids.len();
    ids.dedup();
    assert_eq!((n, ids.len()), (30, 30), "every case exactly once");
    // the history of each case exactly once too (one t = 0 row per case)
    let h = read_parts(&out.join("histories"));
    let mut starts: Vec<&String> = h
        .iter()
        .filter(|r| r["t"] == "0e0")
        .map(|r| &r["case_id"])
        .collect();
    starts.sort();
    assert_eq!(starts.len(), 30);
    starts.dedup();
    assert_eq!(starts.len(), 30);
    // a second resume does nothing
    resume(&g, &out);
    assert_eq!(read_rows(&out).len(), 30);
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn stability_cell_brackets_the_prediction() {
    let d = tmpdir("stab");
    let text = stability_cell().replace("end_time = 0.01", "end_time = 0.05")
        + "\n[stability]\npaper = \"table3\"\n";
    let g = write(&d, "g.toml", &text);
    let out = d.join("out");
    sweep(&[
        "run",
        g.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "-q",
    ])
    .unwrap();
    let rows = read_rows(&out);
    assert_eq!(rows.len(), 1);
    let r = &rows[0];
    let f = |k: &str| r[k].parse::<f64>().unwrap();
    let (p, s, u) = (f("dt_predicted"), f("dt_stable"), f("dt_unstable"));
    eprintln!(
        "stability: stable {s:e} < predicted {p:e} < unstable {u:e}; paper {}",
        r["dt_paper"]
    );
    assert!(s < p && p < u && u / s - 1.0 < 0.011, "{s} {p} {u}");
    assert_eq!(r["verified"], "true");
    assert_eq!(r["dt_paper"], "2e-6");
    assert!((f("ratio_to_paper") - s / 2e-6).abs() < 1e-12);
    std::fs::remove_dir_all(&d).unwrap();
}

fn refused(text: &str, extra_args: &[&str], needles: &[&str]) {
    let d = tmpdir(&format!("bad-{}", needles[0].len()));
    let g = write(&d, "g.toml", text);
    let out = d.join("out");
    let mut args = vec![
        "run",
        g.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "-q",
    ];
    args.extend_from_slice(extra_args);
    let e = sweep(&args).expect_err("must be refused");
    let msg = e.to_string();
    for n in needles {
        assert!(msg.contains(n), "message lacks {n:?}: {msg}");
    }
    assert!(
        !out.exists()
            || flexlink_sweep::output::table::part_files(&main_table(&out))
                .unwrap()
                .is_empty()
    );
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn unknown_parameter_names_are_refused() {
    refused(
        &small_grid("").replace(
            "parameter = \"rigid_ratio\"",
            "parameter = \"rigid_fraction\"",
        ),
        &[],
        &["g.toml", "axis[1]", "unknown parameter `rigid_fraction`"],
    );
    refused(
        &small_grid("").replace("parameter = \"rigid_ratio\"", "parameter = \"link.young\""),
        &[],
        &["axis[1]", "unknown parameter `link.young`"],
    );
}

#[test]
fn empty_axes_are_refused() {
    refused(
        &small_grid("").replace("values = [2, 4]", "values = []"),
        &[],
        &["axis[2]", "no values"],
    );
}

#[test]
fn invalid_case_values_are_listed() {
    let t = small_grid("").replace(
        "values = [0.0, 0.03125, 0.0625]",
        "values = [0.0, 0.3, -0.1]",
    );
    // case 3 (ratio 0.3 with 2 elements) is valid; 4 (0.3 with 4), 5 and 6 (negative) are not
    refused(
        &t,
        &[],
        &[
            "invalid grid",
            "case 4",
            "case 5",
            "case 6",
            "rigid_left",
            "flexible part",
            "must be ≥ 0",
        ],
    );
}

#[test]
fn bad_shard_specs_are_refused() {
    for s in ["0/0", "5/3", "0/3", "a/b", "2"] {
        refused(&small_grid(""), &["--shard", s], &["--shard", "1 ≤ i ≤ n"]);
    }
}

#[test]
fn an_unwritable_output_folder_is_refused_before_running() {
    let d = tmpdir("unwritable");
    let g = write(&d, "g.toml", &small_grid(""));
    let file = write(&d, "a-file", "x");
    let out = file.join("out");
    let e = sweep(&[
        "run",
        g.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "-q",
    ])
    .unwrap_err();
    assert_eq!(e.exit_code(), 1);
    assert!(e.to_string().contains("a-file"), "{e}");
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn a_folder_of_another_grid_is_not_resumed_into_and_nothing_is_lost() {
    let d = tmpdir("othergrid");
    let g1 = write(&d, "g1.toml", &small_grid(""));
    let g2 = write(
        &d,
        "g2.toml",
        &small_grid("").replace("end_time = 0.01", "end_time = 0.02"),
    );
    let out = d.join("out");
    sweep(&[
        "run",
        g1.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "-q",
    ])
    .unwrap();
    let before = read_rows(&out);
    let e = sweep(&[
        "run",
        g2.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--resume",
        "-q",
    ])
    .unwrap_err();
    assert!(e.to_string().contains("different grid"), "{e}");
    // and without --resume a folder with results is refused too
    let e = sweep(&[
        "run",
        g1.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "-q",
    ])
    .unwrap_err();
    assert!(e.to_string().contains("--resume"), "{e}");
    assert_eq!(read_rows(&out), before, "nothing lost or changed");
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn a_cell_without_a_bracket_is_not_verified() {
    // a blow-up bound so tight that every run "blows up": no stable step found
    let d = tmpdir("nobracket");
    let text = stability_cell().replace(
        "sample_interval = 1e-4",
        "sample_interval = 1e-4\nblowup_factor = 1e-9",
    ) + "\n[stability]\nmax_runs = 4\n";
    let g = write(&d, "g.toml", &text);
    let out = d.join("out");
    sweep(&[
        "run",
        g.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "-q",
    ])
    .unwrap();
    let rows = read_rows(&out);
    assert_eq!(rows[0]["verified"], "false");
    assert_eq!(rows[0]["dt_stable"], "null");
    assert_eq!(rows[0]["runs"], "4");
    assert!(
        rows[0]["note"].contains("no bracket"),
        "{}",
        rows[0]["note"]
    );
    std::fs::remove_dir_all(&d).unwrap();
}

/// A plan keeps only each case's parameters; resolving a case again gives
/// the very scenario that was validated (same id, the FNV-1a of its TOML)
/// and a model with the case's parameters; distinct cases stay distinct.
#[test]
fn cases_resolve_again_to_the_validated_scenario() {
    let text = small_grid("");
    let plan = flexlink_sweep::grid::Plan::from_str(&text, "small.toml", Path::new(".")).unwrap();
    assert_eq!(plan.cases.len(), 6);
    for case in &plan.cases {
        let r = plan.resolve(case);
        assert_eq!(flexlink_sweep::grid::case_id(&r.scenario_text), case.id);
        assert_eq!(r.id, case.id);
        let n = plan
            .param(case, "elements_per_link")
            .unwrap()
            .as_integer()
            .unwrap();
        assert_eq!(r.model.mesh.elements.len() as i64, n);
    }
    let mut ids: Vec<&String> = plan.cases.iter().map(|c| &c.id).collect();
    ids.sort();
    ids.dedup();
    assert_eq!(ids.len(), 6);
}

/// The grid fingerprint (what `--resume` compares with a results folder)
/// of the shipped grids, pinned at model version 2: a change of how it is
/// computed must not change it, or existing folders could not be resumed.
/// It changes only with `flexlink_solver::MODEL_VERSION` (case ids do).
#[test]
fn shipped_grid_fingerprints_are_stable() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("sweeps");
    let pinned = [
        ("table3.toml", "bf877ddf067133bb"),
        ("compare-example1.toml", "589d1a90c89f7577"),
        ("compare-example2.toml", "e2b48bd209b1df01"),
        ("example2-damping.toml", "2ceedc186c2a11c4"),
    ];
    // pinned at model version 2: they change with MODEL_VERSION only
    assert_eq!(flexlink_solver::MODEL_VERSION, 2, "update the pins");
    for (file, hash) in pinned {
        let plan = flexlink_sweep::grid::Plan::from_file(&root.join(file)).unwrap();
        eprintln!("{file}: {}", plan.hash);
        assert_eq!(plan.hash, hash, "{file}");
    }
}

/// Case order and parameters: the product of the axes with the first axis
/// slowest, then the explicit cases; a zipped axis sets its parameters
/// together; with explicit cases only, there is no product case.
#[test]
fn cases_are_the_product_of_the_axes_then_the_explicit_cases() {
    let grid = |axes: &str| {
        format!(
            "[grid]\nname = \"order\"\n{}{axes}\n[[case]]\nrigid_ratio = 0.05\nelements_per_link = 6\n[[case]]\nelements_per_link = 3\n",
            grid_scenario(0.01, 1e-4)
        )
    };
    let axes = "[[axis]]\nparameter = \"rigid_ratio\"\nvalues = [0.0, 0.03125]\n[[axis]]\nparameters = [\"elements_per_link\", \"alpha\"]\nvalues = [[2, 0.1], [4, 0.2], [5, 0.3]]\n";
    let plan =
        flexlink_sweep::grid::Plan::from_str(&grid(axes), "order.toml", Path::new(".")).unwrap();
    let show = |c: &flexlink_sweep::grid::Case| {
        plan.params(c)
            .iter()
            .map(|(k, v)| format!("{k}={v}"))
            .collect::<Vec<_>>()
            .join(" ")
    };
    let got: Vec<String> = plan.cases.iter().map(show).collect();
    let want = [
        "rigid_ratio=0.0 elements_per_link=2 alpha=0.1",
        "rigid_ratio=0.0 elements_per_link=4 alpha=0.2",
        "rigid_ratio=0.0 elements_per_link=5 alpha=0.3",
        "rigid_ratio=0.03125 elements_per_link=2 alpha=0.1",
        "rigid_ratio=0.03125 elements_per_link=4 alpha=0.2",
        "rigid_ratio=0.03125 elements_per_link=5 alpha=0.3",
        "elements_per_link=6 rigid_ratio=0.05",
        "elements_per_link=3",
    ];
    assert_eq!(got, want);
    assert_eq!(
        plan.param(&plan.cases[4], "alpha")
            .and_then(|v| v.as_float()),
        Some(0.2)
    );
    assert_eq!(plan.param(&plan.cases[7], "alpha"), None);
    // each case resolves to its parameters
    let r = plan.resolve(&plan.cases[5]);
    assert_eq!(r.model.mesh.elements.len(), 5);
    // explicit cases only
    let only =
        flexlink_sweep::grid::Plan::from_str(&grid(""), "order.toml", Path::new(".")).unwrap();
    let got: Vec<String> = only
        .cases
        .iter()
        .map(|c| {
            only.params(c)
                .iter()
                .map(|(k, v)| format!("{k}={v}"))
                .collect::<Vec<_>>()
                .join(" ")
        })
        .collect();
    assert_eq!(
        got,
        [
            "elements_per_link=6 rigid_ratio=0.05",
            "elements_per_link=3"
        ]
    );
}

/// A write error while the worker waits on a full queue of finished rows
/// ends the run instead of hanging it: the writer's end of the bounded
/// queue is dropped before the workers are joined (`exec::run_grid`).
#[test]
fn a_write_error_with_a_full_row_queue_ends_the_run() {
    let d = tmpdir("write-error");
    // 2 000 cases of 10 steps, one part per case: the worker outpaces the writer
    let fy: Vec<String> = (1..=2000)
        .map(|i| format!("{:e}", i as f64 * 1e-3))
        .collect();
    let text = format!(
        "[grid]\nname = \"werr\"\nflush_rows = 1\n{}\n[[axis]]\nparameter = \"load1.fy\"\nvalues = [{}]\n",
        grid_scenario(1e-5, 1e-5),
        fy.join(", ")
    );
    let g = write(&d, "g.toml", &text);
    let out = d.join("out");
    let parts = |p: &Path| {
        flexlink_sweep::output::table::part_files(&main_table(p))
            .map(|v| v.len())
            .unwrap_or(0)
    };
    let mut child = spawn_child(&g, &out);
    let start = std::time::Instant::now();
    while parts(&out) < 3 {
        assert!(start.elapsed().as_secs() < 120, "no parts written");
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    // the folder goes away under the writer, and a file takes its name (the
    // part writer would make a missing folder again)
    let gone = d.join("gone");
    std::fs::rename(&out, &gone).unwrap();
    std::fs::write(&out, b"not a folder").unwrap();
    let start = std::time::Instant::now();
    let ended = loop {
        if child.try_wait().unwrap().is_some() {
            break true;
        }
        if start.elapsed().as_secs() > 60 {
            let _ = child.kill();
            break false;
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    };
    assert!(ended, "the run hung after a write error");
    let written = parts(&gone);
    eprintln!("{written} parts written before the error");
    assert!(
        written < 2000,
        "the run finished before the error: nothing tested"
    );
    assert!(out.is_file(), "nothing is written after the error");
}

#[test]
fn a_reference_per_group_compares_each_case_with_its_own_group() {
    // the small grid's reference fixes the mesh only: each rigid ratio's
    // 2-element case is compared with the 4-element case of that ratio;
    // a reference case's own difference is 0, the others' are not, and
    // they match the difference of the two runs' histories
    let d = tmpdir("refgroups");
    let text = small_grid("").replace(
        "reference = { rigid_ratio = 0.0, elements_per_link = 4 }",
        "reference = { elements_per_link = 4 }",
    );
    let plan = flexlink_sweep::grid::Plan::from_str(&text, "g.toml", Path::new(".")).unwrap();
    let of: Vec<u32> = plan.reference_of.clone();
    // cases in order (ratio slowest): (0, 2) (0, 4) (r, 2) (r, 4) ...
    assert_eq!(of, vec![1, 1, 3, 3, 5, 5]);
    let g = write(&d, "g.toml", &text);
    let out = d.join("out");
    sweep(&[
        "run",
        g.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "-q",
    ])
    .unwrap();
    let rows = read_rows(&out);
    for r in &rows {
        let diff: f64 = r["reference_diff_max"].parse().unwrap();
        let elements: i64 = r["elements_per_link"].parse().unwrap();
        if elements == 4 {
            assert_eq!(diff, 0.0, "{r:?}");
        } else {
            assert!(diff > 1e-9, "{r:?}");
        }
    }
    // one group checked against the histories themselves
    let idx = |i: usize| plan.resolve(&plan.cases[i]).model;
    let (_, a) = flexlink_solver::simulate(&idx(2));
    let (_, b) = flexlink_solver::simulate(&idx(3));
    let want = crate::common::max_abs_diff(
        a.column("link1_tip_deflection").unwrap(),
        b.column("link1_tip_deflection").unwrap(),
    );
    let got: f64 = rows.iter().find(|r| r["case_index"] == "2").unwrap()["reference_diff_max"]
        .parse()
        .unwrap();
    assert!((got - want).abs() <= 1e-12 * want.abs(), "{got} vs {want}");
    // a selection that leaves a case without a reference is refused
    let bad = small_grid("").replace(
        "reference = { rigid_ratio = 0.0, elements_per_link = 4 }",
        "reference = { rigid_ratio = 0.0 }",
    );
    let bad = bad.replace(
        "values = [2, 4]",
        "values = [2, 4]\n\n[[case]]\nrigid_ratio = 0.01\nelements_per_link = 3",
    );
    let e = flexlink_sweep::grid::Plan::from_str(&bad, "bad.toml", Path::new(".")).unwrap_err();
    assert!(
        e.to_string()
            .contains("grid.reference: case 7 has no reference case"),
        "{e}"
    );
}

/// Every shipped grid's fingerprint (it covers each case id) and every
/// shipped scenario's id (the FNV-1a of the model version and its
/// serialized form), pinned at model version 2: users resume folders by
/// these ids, so no change of validation or serialization may change them;
/// only `flexlink_solver::MODEL_VERSION` does.
#[test]
fn every_shipped_grid_and_scenario_keeps_its_ids() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("sweeps");
    let mut got = Vec::new();
    let mut files: Vec<_> = std::fs::read_dir(&root)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    for p in files {
        let name = p.file_name().unwrap().to_str().unwrap().to_string();
        let text = std::fs::read_to_string(&p).unwrap();
        let id = if text.contains("[grid]") {
            flexlink_sweep::grid::Plan::from_file(&p).unwrap().hash
        } else {
            // a grid of the scenario alone: one case, whose id is the
            // scenario's
            let g = format!("[grid]\nname = \"one\"\nbase = {:?}\n", p.to_str().unwrap());
            let plan = flexlink_sweep::grid::Plan::from_str(&g, "one.toml", &root).unwrap();
            assert_eq!(plan.cases.len(), 1);
            plan.cases[0].id.clone()
        };
        got.push(format!("{name} {id}"));
    }
    let got = got.join("\n");
    eprintln!("{got}");
    assert_eq!(flexlink_solver::MODEL_VERSION, 2, "update the pins");
    assert_eq!(got, PINNED_IDS.trim());
}

const PINNED_IDS: &str = "
compare-example1.toml 589d1a90c89f7577
compare-example2.toml e2b48bd209b1df01
compare-example3.toml 47dc33d0cce9b5c6
design-example1.toml c04acc6c264771cd
example1-conventional.toml 00dedb2392ba9555
example1.toml 44386394f9808e91
example2-beta.toml 6d046bb4ab2d3e5f
example2-conventional.toml 658fa40ff71e5989
example2-damping.toml 2ceedc186c2a11c4
example2-undamped.toml a28780bae806fbe6
example2.toml eafb6a027de856ad
example3-conventional.toml a230738f10542e5b
example3.toml 1fba0573571d312f
spinup-base.toml e2502ec04c403c6f
spinup.toml 5a925ebe219ffd43
table3-ea1.8e9.toml 8bec3283b8c8e1a9
table3.toml bf877ddf067133bb
work-precision-example2.toml 437d54eee7fd9950
work-precision.toml e724b3a3efc08372
";

/// `grid.name` names the default output folder `results/<name>`: anything
/// but one plain file-name component is refused (exit 2) before any case
/// is built; plain names pass.
#[test]
fn grid_names_that_are_not_one_plain_file_name_are_refused() {
    let with_name =
        |name: &str| small_grid("").replace("name = \"small\"", &format!("name = {name}"));
    for bad in [
        r#""../escape""#,
        r#""../../x""#,
        r#""/tmp/abs""#,
        r#""..""#,
        r#"".""#,
        r#""""#,
        r#""a/b""#,
        r#""a\\b""#,
        r#""a\u0000b""#,
        r#""with space""#,
    ] {
        let e = flexlink_sweep::grid::Plan::from_str(&with_name(bad), "g.toml", Path::new("."))
            .expect_err(bad);
        let msg = e.to_string();
        assert_eq!(e.exit_code(), 2, "{msg}");
        assert!(
            msg.contains("g.toml")
                && msg.contains("grid.name: must be one plain file-name component"),
            "{bad}: {msg}"
        );
    }
    let long = format!("\"{}\"", "n".repeat(101));
    assert!(
        flexlink_sweep::grid::Plan::from_str(&with_name(&long), "g.toml", Path::new(".")).is_err()
    );
    for good in ["table3", "ex2-sweep_v1.2", "A.b-c_9"] {
        let plan = flexlink_sweep::grid::Plan::from_str(
            &with_name(&format!("\"{good}\"")),
            "g.toml",
            Path::new("."),
        )
        .unwrap();
        assert_eq!(plan.grid.grid.name, good);
    }
}

/// An invalid base scenario is reported once, naming its file, whatever the
/// number of cases; and a grid's problems are listed up to 20, then counted.
#[test]
fn an_invalid_base_is_reported_once_and_problems_are_capped() {
    let d = tmpdir("badbase");
    let base = crate::common::cantilever_toml(0.0, 4, 1.8e7, 0.1, 1.6e-4, 1e-6, 1e-3)
        .replace("ea = 1.8e7", "ea = -1.0");
    let bp = write(&d, "base.toml", &base);
    let values: Vec<String> = (1..=1000).map(|k| format!("{}.0", k)).collect();
    let text = format!(
        "[grid]\nname = \"b\"\nbase = \"base.toml\"\n[[axis]]\nparameter = \"load1.fy\"\nvalues = [{}]\n",
        values.join(", ")
    );
    let start = std::time::Instant::now();
    let e = flexlink_sweep::grid::Plan::from_str(&text, "g.toml", &d).expect_err("invalid base");
    let msg = e.to_string();
    assert!(start.elapsed().as_secs_f64() < 1.0);
    assert_eq!(e.exit_code(), 2);
    assert!(
        msg.contains(bp.to_str().unwrap()) && msg.contains("link[1].ea"),
        "{msg}"
    );
    assert_eq!(msg.matches("link[1].ea").count(), 1, "{msg}");
    assert!(!msg.contains("case 1"), "{msg}");
    // an inline base is named as the grid's [scenario]
    let inline = small_grid("").replace("ea = 1.8e7", "ea = 0.0");
    let msg = flexlink_sweep::grid::Plan::from_str(&inline, "g.toml", &d)
        .expect_err("invalid inline base")
        .to_string();
    assert!(
        msg.contains("g.toml [scenario]") && msg.contains("link[1].ea"),
        "{msg}"
    );
    // 1000 invalid cases: MAX_LISTED_PROBLEMS (16) listed, the rest counted
    let text = text
        .replace("base.toml", "ok.toml")
        .replace("parameter = \"load1.fy\"", "parameter = \"ea\"")
        .replace(".0,", ".0e300,")
        .replace(".0]", ".0e300]");
    write(&d, "ok.toml", &base.replace("ea = -1.0", "ea = 1.8e7"));
    let e = flexlink_sweep::grid::Plan::from_str(&text, "g.toml", &d).expect_err("invalid cases");
    let msg = e.to_string();
    let listed = flexlink_sweep::grid::MAX_LISTED_PROBLEMS;
    assert_eq!(listed, 16);
    assert_eq!(msg.matches("link[1].ea").count(), listed, "{msg}");
    assert!(
        msg.contains(&format!("… and {} more problems", 1000 - listed)),
        "{msg}"
    );
    assert!(msg.len() < 8000, "{}", msg.len());
    std::fs::remove_dir_all(&d).unwrap();
}

/// A grid file, or its base file, of more than 4 MiB is refused at once.
#[test]
fn oversized_grid_and_base_files_are_refused() {
    let d = tmpdir("biggrid");
    let pad = format!("# {}\n", "x".repeat(5 << 20));
    let g = write(&d, "g.toml", &format!("{}{pad}", small_grid("")));
    let start = std::time::Instant::now();
    let e = flexlink_sweep::grid::Plan::from_file(&g).expect_err("too large");
    assert!(start.elapsed().as_secs_f64() < 1.0);
    let msg = e.to_string();
    assert_eq!(e.exit_code(), 2);
    assert!(
        msg.contains("g.toml") && msg.contains("at most 4 MiB") && msg.len() < 1000,
        "{msg}"
    );
    let base = crate::common::cantilever_toml(0.0, 4, 1.8e7, 0.1, 1.6e-4, 1e-6, 1e-3);
    write(&d, "base.toml", &format!("{base}{pad}"));
    let e = flexlink_sweep::grid::Plan::from_str(
        "[grid]\nname = \"b\"\nbase = \"base.toml\"\n",
        "g2.toml",
        &d,
    )
    .expect_err("base too large");
    let msg = e.to_string();
    assert!(
        msg.contains("base.toml") && msg.contains("at most 4 MiB"),
        "{msg}"
    );
    std::fs::remove_dir_all(&d).unwrap();
}

/// A stability cell too large for the dense prediction is refused when
/// the grid is validated, not after the search has started.
#[test]
fn stability_cells_too_large_for_the_dense_prediction_are_refused() {
    use flexlink_solver::stability::MAX_DENSE_COORDINATES;
    let k = MAX_DENSE_COORDINATES / 3 + 1;
    let text = format!("{}\n[stability]\n", stability_cell())
        .replace("values = [4]", &format!("values = [{k}]"))
        .replace("values = [0.0625]", "values = [0.0]");
    let e = flexlink_sweep::grid::Plan::from_str(&text, "g.toml", Path::new("."))
        .expect_err("too large a cell");
    let msg = e.to_string();
    assert_eq!(e.exit_code(), 2);
    assert!(
        msg.contains("case 1")
            && msg.contains("dense eigenvalue method")
            && msg.contains(&MAX_DENSE_COORDINATES.to_string()),
        "{msg}"
    );
    let ok = format!("{}\n[stability]\n", stability_cell());
    assert!(flexlink_sweep::grid::Plan::from_str(&ok, "g.toml", Path::new(".")).is_ok());
}

/// Names and values from the grid file are quoted in a bounded width: a
/// half-megabyte parameter name gives a short message.
#[test]
fn long_names_are_cut_in_messages() {
    let long = "p".repeat(1 << 19);
    let text = format!(
        "[grid]\nname = \"{long}\"\n{}\n[[axis]]\nparameters = [\"{long}\", \"{long}\"]\nvalues = []\n[[axis]]\nparameter = \"{long}\"\nvalues = [1]\n",
        grid_scenario(0.01, 1e-4)
    );
    let e =
        flexlink_sweep::grid::Plan::from_str(&text, "g.toml", Path::new(".")).expect_err("invalid");
    let msg = e.to_string();
    assert!(
        msg.contains("grid.name") && msg.contains("no values") && msg.contains("unknown parameter"),
        "{}",
        &msg[..msg.len().min(2000)]
    );
    assert!(msg.len() < 4000, "a message of {} bytes", msg.len());
}

/// Rewrites part `part` (one row group) through `edit`, which may change its
/// `flexlink.*` metadata and its rows, as an older or a tampered writer
/// would have left it (the content hash is made anew); returns the rows
/// written.
fn rewrite_part(
    part: &Path,
    edit: impl FnOnce(&mut Vec<(String, String)>, RecordBatch) -> RecordBatch,
) -> RecordBatch {
    let b = ParquetRecordBatchReaderBuilder::try_new(std::fs::File::open(part).unwrap()).unwrap();
    let mut meta: Vec<(String, String)> = b
        .metadata()
        .file_metadata()
        .key_value_metadata()
        .unwrap()
        .iter()
        .filter(|k| k.key.starts_with("flexlink.") && k.key != "flexlink.content_hash")
        .map(|k| (k.key.clone(), k.value.clone().unwrap_or_default()))
        .collect();
    let batch = edit(&mut meta, b.build().unwrap().next().unwrap().unwrap());
    flexlink_sweep::output::atomic::write_batch(part, &batch, &meta, 1 << 16).unwrap();
    batch
}

/// Rows of another model version are never resumed into: their case ids
/// differ, and the refusal names both versions.
#[test]
fn a_folder_of_another_model_version_is_not_resumed_into() {
    let d = tmpdir("model-version");
    let g = write(&d, "g.toml", &small_grid(""));
    let out = d.join("out");
    let (gs, os) = (g.to_str().unwrap(), out.to_str().unwrap());
    sweep(&["run", gs, "--out", os, "-q"]).unwrap();
    // rewrite one part as a flexlink of model version 0 would have written it
    let part = flexlink_sweep::output::table::part_files(&main_table(&out)).unwrap()[0].clone();
    rewrite_part(&part, |meta, batch| {
        for (k, v) in meta.iter_mut() {
            if k == "flexlink.model_version" {
                *v = "0".into();
            }
        }
        batch
    });
    let e = sweep(&["run", gs, "--out", os, "--resume", "-q"]).unwrap_err();
    let msg = e.to_string();
    assert_eq!(e.exit_code(), 2, "{msg}");
    assert!(
        msg.contains("model version 0")
            && msg.contains(&format!("model version {}", flexlink_solver::MODEL_VERSION)),
        "{msg}"
    );
    std::fs::remove_dir_all(&d).unwrap();
}

/// Column names are snake_case identifiers: a dotted parameter becomes the
/// resolved field's name (`load1.fy` → `load1_fy`, once, with the case's
/// value), and a stability table carries the resolved scenario too.
#[test]
fn columns_are_snake_case_and_stability_tables_have_the_resolved_fields() {
    let d = tmpdir("snake");
    let text = small_grid("").replace(
        "[[axis]]\nparameter = \"elements_per_link\"",
        "[[axis]]\nparameter = \"load1.fy\"\nvalues = [1.5, 2.5]\n\n[[axis]]\nparameter = \"elements_per_link\"",
    );
    let g = write(&d, "g.toml", &text);
    let out = d.join("out");
    sweep(&[
        "run",
        g.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "-q",
    ])
    .unwrap();
    let rows = read_rows(&out);
    assert_eq!(rows.len(), 12);
    for r in &rows {
        assert!(r.keys().all(|k| !k.contains('.')), "{:?}", r.keys());
        let fy: f64 = r["load1_fy"].parse().unwrap();
        assert!(fy == 1.5 || fy == 2.5, "{fy}");
    }
    let cell = write(
        &d,
        "cell.toml",
        &format!("{}\n[stability]\nmax_runs = 2\n", stability_cell()),
    );
    let out = d.join("cell");
    sweep(&[
        "run",
        cell.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "-q",
    ])
    .unwrap();
    let rows = read_rows(&out);
    assert_eq!(rows.len(), 1);
    for c in [
        "link1_beta",
        "link1_ea",
        "simulation_time_step",
        "dt_predicted",
        "rigid_ratio",
        "elements_per_link",
    ] {
        assert!(rows[0].contains_key(c), "{c}: {:?}", rows[0].keys());
    }
    assert_eq!(rows[0]["tip_signal"], "link1_tip_deflection");
    std::fs::remove_dir_all(&d).unwrap();
}

/// A parameter column's type is the parameter's declared type, whatever
/// the literals: integers given for a force make a Float64 column, so
/// folders of two grids concatenate.
#[test]
fn parameter_columns_have_their_declared_type_and_unit() {
    let d = tmpdir("declared");
    let text = small_grid("")
        .replace("histories = true", "")
        .replace("reference = { rigid_ratio = 0.0, elements_per_link = 4 }", "")
        .replace(
            "[[axis]]\nparameter = \"elements_per_link\"",
            "[[axis]]\nparameter = \"load1.fy\"\nvalues = [1, 2]\n\n[[axis]]\nparameter = \"elements_per_link\"",
        );
    let g = write(&d, "g.toml", &text);
    let out = d.join("out");
    sweep(&[
        "run",
        g.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "-q",
    ])
    .unwrap();
    let part = flexlink_sweep::output::table::part_files(&main_table(&out)).unwrap()[0].clone();
    let b = ParquetRecordBatchReaderBuilder::try_new(std::fs::File::open(&part).unwrap()).unwrap();
    let schema = b.schema();
    let fy = schema.field_with_name("load1_fy").unwrap();
    assert_eq!(fy.data_type(), &arrow_schema::DataType::Float64);
    assert_eq!(fy.metadata()["unit"], "N");
    let n = schema.field_with_name("elements_per_link").unwrap();
    assert_eq!(n.data_type(), &arrow_schema::DataType::Int64);
    assert_eq!(n.metadata()["unit"], "1");
    std::fs::remove_dir_all(&d).unwrap();
}

/// `sweep rerun DIR CASE_ID` reproduces every row bit for bit from the
/// folder alone (grid and base files deleted), and reports a row that
/// differs.
#[test]
fn rerun_reproduces_every_row_from_the_folder_alone() {
    use clap::Parser;
    let d = tmpdir("rerun");
    let base = crate::common::grid_scenario(0.01, 1e-4)
        .replace("[scenario.", "[")
        .replace("[[scenario.", "[[");
    write(&d, "base.toml", &base);
    let text = small_grid("").replace(&crate::common::grid_scenario(0.01, 1e-4), "");
    let text = text.replace("[grid]\n", "[grid]\nbase = \"base.toml\"\n");
    let g = write(&d, "g.toml", &text);
    let out = d.join("out");
    sweep(&[
        "run",
        g.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "-q",
    ])
    .unwrap();
    std::fs::remove_file(&g).unwrap();
    std::fs::remove_file(d.join("base.toml")).unwrap();
    // the folder elsewhere, as if copied to another machine
    let out = {
        let moved = d.join("elsewhere/copied");
        std::fs::create_dir_all(moved.parent().unwrap()).unwrap();
        std::fs::rename(&out, &moved).unwrap();
        moved
    };
    let rows = read_rows(&out);
    assert_eq!(rows.len(), 6);
    for r in &rows {
        let rr = flexlink_sweep::rerun::rerun(&out, &r["case_id"]).unwrap();
        assert!(rr.differences.is_empty(), "{:?}", rr.differences);
        assert!(rr.compared > 40, "{}", rr.compared);
    }
    // a stored value changed (the part rewritten with its metadata): found
    let part = flexlink_sweep::output::table::part_files(&main_table(&out)).unwrap()[0].clone();
    let batch = rewrite_part(&part, |_, batch| {
        let k = batch.schema().index_of("tip_deflection_max").unwrap();
        let old = batch
            .column(k)
            .as_any()
            .downcast_ref::<Float64Array>()
            .unwrap();
        let bumped: Float64Array = old.iter().map(|v| v.map(|x| x * (1.0 + 1e-15))).collect();
        let mut cols = batch.columns().to_vec();
        cols[k] = std::sync::Arc::new(bumped);
        RecordBatch::try_new(batch.schema(), cols).unwrap()
    });
    let id = batch
        .column_by_name("case_id")
        .unwrap()
        .as_any()
        .downcast_ref::<StringArray>()
        .unwrap()
        .value(0)
        .to_string();
    let rr = flexlink_sweep::rerun::rerun(&out, &id).unwrap();
    assert_eq!(rr.differences.len(), 1, "{:?}", rr.differences);
    assert_eq!(rr.differences[0].0, "tip_deflection_max");
    let cli =
        flexlink_sweep::cli::Cli::try_parse_from(["sweep", "rerun", out.to_str().unwrap(), &id])
            .unwrap();
    assert_eq!(flexlink_sweep::cli::run(cli).unwrap(), 7);
    std::fs::remove_dir_all(&d).unwrap();
}

/// A stability grid works for any scenario: Example 3's three-link chain
/// (sampled every 1e-4 s over 3 ms, at a base step, 2e-6 s, other than the
/// verified one)
/// (its prescribed motions make it nonlinear, so the verified limit need
/// not bracket the linearized prediction) is bracketed to 1 %, names the last link's tip as the signal it
/// reports, and that tip's largest deflection is the one `simulate` gives
/// at `dt_stable`.
#[test]
fn a_stability_grid_of_a_chain_names_its_tip_signal() {
    let d = tmpdir("stab-chain");
    let base = Path::new(env!("CARGO_MANIFEST_DIR")).join("sweeps/example3.toml");
    let text = format!(
        "[grid]\nname = \"chain\"\nbase = {:?}\n\n[overrides]\nend_time = 0.003\nsample_interval = 1e-4\n\n\
         [[axis]]\nparameter = \"ea\"\nvalues = [1.8e8]\n\n[stability]\n",
        base.to_str().unwrap()
    );
    let g = write(&d, "g.toml", &text);
    let out = d.join("out");
    sweep(&[
        "run",
        g.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "-q",
    ])
    .unwrap();
    let rows = read_rows(&out);
    assert_eq!(rows.len(), 1);
    let r = &rows[0];
    assert_eq!(r["tip_signal"], "link3_tip_deflection");
    let f = |k: &str| r[k].parse::<f64>().unwrap();
    let (p, s, u) = (f("dt_predicted"), f("dt_stable"), f("dt_unstable"));
    assert!(s < u && u / s - 1.0 <= 0.011, "{s} {u}");
    assert!((s / p - 1.0).abs() < 0.15, "prediction {p}, verified {s}");
    assert_eq!(r["verified"], "true");
    let mut sc = flexlink_solver::Scenario::from_file(&base).unwrap();
    sc.simulation.end_time = 0.003;
    sc.simulation.sample_interval = Some(1e-4);
    sc.simulation.time_step = s;
    for l in &mut sc.link {
        l.ea = 1.8e8;
    }
    let m = flexlink_solver::Model::build(&sc, "example3.toml").unwrap();
    let (outcome, h) = flexlink_solver::simulate(&m);
    assert!(matches!(
        outcome,
        flexlink_solver::Outcome::Completed { .. }
    ));
    let tip = h.column("link3_tip_deflection").unwrap();
    let max = tip.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    assert!(max > 0.0);
    assert_eq!(f("tip_deflection_max"), max);
    std::fs::remove_dir_all(&d).unwrap();
}

/// `--shard i/n` balances predicted cost, not case counts: on a grid whose
/// cases cost from 1 to 6 times as much as the cheapest (2 to 12 elements),
/// the largest shard is within Graham's bound of the mean and below the
/// split by index; every case is in exactly one shard, and the split is the
/// same whenever it is computed.
#[test]
fn shards_balance_predicted_cost_and_cover_every_case_once() {
    use flexlink_sweep::exec::shard::Split;
    use flexlink_sweep::exec::Shard;
    let d = tmpdir("balanced");
    let text = small_grid("").replace("values = [2, 4]", "values = [2, 4, 12]");
    let g = write(&d, "g.toml", &text);
    let plan = flexlink_sweep::grid::Plan::from_file(&g).unwrap();
    let costs: Vec<f64> = plan.cases.iter().map(|c| plan.predicted_cost(c)).collect();
    let split = Split::of(&plan, 3);
    assert_eq!(split, Split::of(&plan, 3));
    let mut seen = vec![0; plan.cases.len()];
    for i in 1..=3 {
        let shard = Shard { index: i, count: 3 };
        for c in &plan.cases {
            if split.contains(shard, c.index) {
                seen[c.index] += 1;
            }
        }
    }
    assert!(seen.iter().all(|&n| n == 1), "{seen:?}");
    // with LPT the largest shard is within 4/3 of the best split's, which is
    // at least the mean and at least the largest single case (the costs are
    // bucketed to 9 % steps before the split: one more factor 2^(1/8))
    let total: f64 = costs.iter().sum();
    let biggest = costs.iter().cloned().fold(0.0, f64::max);
    let bound = 4.0 / 3.0 * (biggest / (total / 3.0)).max(1.0) * 2f64.powf(0.125);
    let by_index = Split::by_index(plan.cases.len(), 3).imbalance(&costs);
    eprintln!(
        "imbalance {} (by index {by_index}), bound {bound}",
        split.imbalance(&costs)
    );
    assert!(
        split.imbalance(&costs) <= bound,
        "{}",
        split.imbalance(&costs)
    );
    assert!(split.imbalance(&costs) < by_index);
    std::fs::remove_dir_all(&d).unwrap();
}

/// A task that split the grid otherwise than this one (another processor
/// could round a prediction into another bucket) would put a case in two
/// shards or none: its parts carry another `flexlink.split`, which
/// `--resume` refuses and `sweep verify` reports.
#[test]
fn parts_of_another_split_are_refused_and_reported() {
    let d = tmpdir("split");
    let g = write(&d, "g.toml", &small_grid(""));
    let out = d.join("out");
    let (gs, os) = (g.to_str().unwrap(), out.to_str().unwrap());
    sweep(&["run", gs, "--out", os, "-q", "--shard", "1/2"]).unwrap();
    // every part of shard 1 (cases and histories) as a task with another
    // split would have written it
    let mut parts = flexlink_sweep::output::table::part_files(&main_table(&out)).unwrap();
    parts.extend(flexlink_sweep::output::table::part_files(&out.join("histories")).unwrap());
    for part in &parts {
        rewrite_part(part, |meta, batch| {
            let split = meta
                .iter_mut()
                .find(|(k, _)| k == "flexlink.split")
                .unwrap();
            assert!(split.1.starts_with("2:"), "{}", split.1);
            split.1 = "2:0000000000000000".into();
            batch
        });
    }
    let e = sweep(&["run", gs, "--out", os, "-q", "--shard", "2/2"]).unwrap_err();
    assert!(
        e.to_string()
            .contains("split the grid into 2 shards otherwise"),
        "{e}"
    );
    let r = flexlink_sweep::output::integrity::verify_folder(&out).unwrap();
    assert!(r.clean(), "one split only so far: {:?}", r.splits);
    // a part of the other shard, as that task would write it, beside the
    // altered one: mixed
    let other = d.join("other");
    sweep(&[
        "run",
        gs,
        "--out",
        other.to_str().unwrap(),
        "-q",
        "--shard",
        "2/2",
    ])
    .unwrap();
    for p in flexlink_sweep::output::table::part_files(&main_table(&other)).unwrap() {
        std::fs::copy(&p, main_table(&out).join(p.file_name().unwrap())).unwrap();
    }
    let r = flexlink_sweep::output::integrity::verify_folder(&out).unwrap();
    assert!(r.mixed_splits() && !r.clean(), "{:?}", r.splits);
    std::fs::remove_dir_all(&d).unwrap();
}

/// `sweep verify --complete` rebuilds the grid from the parts' metadata and
/// counts its cases without a row: 3 of 6 after the first of two shards
/// (exit 7), none after both and after a compaction (exit 0).
#[test]
fn verify_complete_finds_the_cases_without_a_row() {
    let d = tmpdir("complete");
    let g = write(&d, "g.toml", &small_grid(""));
    let out = d.join("out");
    let (gs, os) = (g.to_str().unwrap(), out.to_str().unwrap());
    sweep(&["run", gs, "--out", os, "-q", "--shard", "1/2"]).unwrap();
    assert_eq!(sweep(&["verify", os]).unwrap(), 0, "intact, if incomplete");
    assert_eq!(sweep(&["verify", "--complete", os]).unwrap(), 7);
    let r = flexlink_sweep::output::integrity::verify_folder(&out).unwrap();
    let plan = flexlink_sweep::grid::Plan::from_file(&g).unwrap();
    let missing = plan
        .cases
        .iter()
        .filter(|c| !r.case_ids.contains(&c.id))
        .count();
    assert_eq!((missing, r.case_ids.len()), (3, 3));
    sweep(&["run", gs, "--out", os, "-q", "--shard", "2/2"]).unwrap();
    assert_eq!(sweep(&["verify", "--complete", os]).unwrap(), 0);
    assert_eq!(sweep(&["compact", os]).unwrap(), 0);
    assert_eq!(sweep(&["verify", "--complete", os]).unwrap(), 0);
    std::fs::remove_dir_all(&d).unwrap();
}

/// A stability grid's rows are the same, value for value (but the cells'
/// `wall_time`), whether its verification runs share batch lanes (on one
/// thread, so that they do) or each runs alone on the scalar path.
#[test]
fn stability_rows_do_not_depend_on_the_lanes() {
    let d = tmpdir("stab-lanes");
    let text = small_grid("").replace("histories = true", "").replace(
        "reference = { rigid_ratio = 0.0, elements_per_link = 4 }",
        "",
    ) + "\n[stability]\npaper = \"table3\"\n";
    let g = write(&d, "g.toml", &text);
    let mut tables = Vec::new();
    for (lanes, threads) in [("1", "2"), ("2", "1"), ("4", "1"), ("4", "2")] {
        tables.push(rows_with_lanes(
            &g,
            &d.join(format!("out-{lanes}-{threads}")),
            lanes,
            threads,
        ));
    }
    assert_eq!(tables[0].len(), 6);
    assert!(
        tables[0].iter().all(|r| r["verified"] == "true"),
        "{:?}",
        tables[0]
    );
    for t in &tables[1..] {
        assert_eq!(t, &tables[0]);
    }
    let e = sweep(&[
        "run",
        g.to_str().unwrap(),
        "--out",
        d.join("x").to_str().unwrap(),
        "-q",
        "--lanes",
        "3",
    ])
    .expect_err("3 lanes are refused");
    assert!(e.to_string().contains("--lanes 3: must be 1"), "{e}");
    std::fs::remove_dir_all(&d).unwrap();
}

/// An ordinary grid's rows and histories are the same, value for value (but
/// `wall_time`), whether its cases share batch lanes or run alone.
#[test]
fn grid_rows_and_histories_do_not_depend_on_the_lanes() {
    let d = tmpdir("grid-lanes");
    let g = write(&d, "g.toml", &small_grid(""));
    let mut runs = Vec::new();
    for (lanes, threads) in [("1", "2"), ("4", "1"), ("2", "2")] {
        let out = d.join(format!("out-{lanes}-{threads}"));
        let rows = rows_with_lanes(&g, &out, lanes, threads);
        let mut hist = read_parts(&out.join("histories"));
        let key =
            |r: &BTreeMap<String, String>| (r["case_id"].clone(), r["t"].parse::<f64>().unwrap());
        hist.sort_by(|a, b| key(a).partial_cmp(&key(b)).unwrap());
        runs.push((rows, hist));
    }
    assert_eq!(runs[0].0.len(), 6);
    assert!(runs[0].1.len() > 6);
    for r in &runs[1..] {
        assert_eq!(r.0, runs[0].0, "cases");
        assert_eq!(r.1, runs[0].1, "histories");
    }
    std::fs::remove_dir_all(&d).unwrap();
}

/// Runs grid file `g` into `out` with `--lanes lanes --threads threads`;
/// its main table's rows without `wall_time`, in case order.
fn rows_with_lanes(
    g: &Path,
    out: &Path,
    lanes: &str,
    threads: &str,
) -> Vec<BTreeMap<String, String>> {
    sweep(&[
        "run",
        g.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "-q",
        "--lanes",
        lanes,
        "--threads",
        threads,
    ])
    .unwrap();
    let mut rows = read_rows(out);
    for r in &mut rows {
        assert!(r.remove("wall_time").is_some());
    }
    rows.sort_by_key(|r| r["case_index"].parse::<u64>().unwrap());
    rows
}
