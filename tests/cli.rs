//! `sweep simulate` end to end: the history Parquet file has the documented
//! columns, units and metadata, and its values match the in-memory run.

use crate::common::cantilever_toml;
use arrow_array::{cast::AsArray, types::Float64Type};
use clap::Parser;
use flexlink_sweep::cli::{run, Cli};
use flexlink_sweep::output::history::history_schema;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;

fn tmpdir(name: &str) -> std::path::PathBuf {
    crate::common::tmpdir("cli", name)
}

#[test]
fn simulate_writes_the_documented_history() {
    let dir = tmpdir("hist");
    let text = cantilever_toml(0.05, 4, 1.8e7, 0.1, 1.6e-4, 1e-6, 2e-3);
    let file = dir.join("case.toml");
    std::fs::write(&file, &text).unwrap();
    let out = dir.join("h.parquet");
    let code = run(Cli::try_parse_from([
        "sweep",
        "simulate",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "-q",
    ])
    .unwrap())
    .unwrap();
    assert_eq!(code, 0);
    let f = std::fs::File::open(&out).unwrap();
    let builder = ParquetRecordBatchReaderBuilder::try_new(f).unwrap();
    let kv: std::collections::HashMap<String, String> = builder
        .metadata()
        .file_metadata()
        .key_value_metadata()
        .unwrap()
        .iter()
        .map(|k| (k.key.clone(), k.value.clone().unwrap_or_default()))
        .collect();
    assert_eq!(kv["flexlink.scenario"], text);
    assert_eq!(kv["flexlink.outcome"], "completed");
    assert_eq!(kv["flexlink.steps"], "2000");
    assert!(kv["flexlink.created"].ends_with('Z'));
    let schema = builder.schema().clone();
    let names: Vec<&str> = schema.fields().iter().map(|f| f.name().as_str()).collect();
    let mut expected = vec!["t".to_string()];
    for i in 0..5 {
        for c in ["x", "y", "theta"] {
            expected.push(format!("node{i}_{c}"));
        }
    }
    for c in ["x", "y", "theta", "deflection"] {
        expected.push(format!("link1_tip_{c}"));
    }
    expected.push("joint0_angle".into());
    for e in [
        "kinetic_energy",
        "strain_energy",
        "external_work",
        "dissipated_energy",
        "neglected_inertia_work",
        "numerical_dissipation",
    ] {
        expected.push(e.into());
    }
    assert_eq!(names, expected);
    let unit = |n: &str| schema.field_with_name(n).unwrap().metadata()["unit"].clone();
    assert_eq!(
        (
            unit("t"),
            unit("node3_theta"),
            unit("link1_tip_y"),
            unit("strain_energy")
        ),
        ("s".into(), "rad".into(), "m".into(), "J".into())
    );
    // the schema on disk is the one declared once
    let m = crate::common::model(&text);
    let declared = history_schema(&flexlink_solver::observe::signals(&m));
    assert_eq!(declared.fields().len(), schema.fields().len());
    let batches: Vec<_> = builder.build().unwrap().map(|b| b.unwrap()).collect();
    let rows: usize = batches.iter().map(|b| b.num_rows()).sum();
    assert_eq!(rows, 201); // t = 0 and every 1e-5 s
    let (_, hist) = flexlink_solver::simulate(&m);
    let tip = batches[0]
        .column_by_name("link1_tip_y")
        .unwrap()
        .as_primitive::<Float64Type>();
    assert_eq!(
        tip.value(200),
        *hist.column("link1_tip_y").unwrap().last().unwrap()
    );
    // the clamped node never moves
    let x0 = batches[0]
        .column_by_name("node0_x")
        .unwrap()
        .as_primitive::<Float64Type>();
    assert!(x0.values().iter().all(|&v| v == 0.0));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn an_unstable_run_is_an_outcome_with_its_history_written() {
    let dir = tmpdir("unstable");
    // a step far above the RK4 limit of the axial modes
    let text = cantilever_toml(0.05, 4, 1.8e9, 0.1, 1.6e-4, 1e-6, 1e-3);
    let file = dir.join("case.toml");
    std::fs::write(&file, &text).unwrap();
    let out = dir.join("h.parquet");
    let code = run(Cli::try_parse_from([
        "sweep",
        "simulate",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "-q",
    ])
    .unwrap())
    .unwrap();
    assert_eq!(code, 3);
    let builder =
        ParquetRecordBatchReaderBuilder::try_new(std::fs::File::open(&out).unwrap()).unwrap();
    let outcome = builder
        .metadata()
        .file_metadata()
        .key_value_metadata()
        .unwrap()
        .iter()
        .find(|k| k.key == "flexlink.outcome")
        .and_then(|k| k.value.clone())
        .unwrap();
    assert!(outcome.starts_with("unstable at t = "), "{outcome}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Not a test on its own: `sweep ARGS…` in a child process (this test
/// binary), the arguments in `FLEXLINK_CLI_ARGS`, one per line; exits with
/// the command's code, as the binary does.
#[test]
#[ignore]
fn child_sweep() {
    let Ok(args) = std::env::var("FLEXLINK_CLI_ARGS") else {
        return;
    };
    let mut v = vec!["sweep".to_string()];
    v.extend(args.lines().map(str::to_string));
    let cli = Cli::try_parse_from(&v).unwrap_or_else(|e| e.exit());
    match run(cli) {
        Ok(code) => std::process::exit(code),
        Err(e) => {
            eprintln!("sweep: error: {e}");
            std::process::exit(e.exit_code());
        }
    }
}

/// `sweep ARGS…` in a child process with stdout and stderr to pipes (so
/// not terminals): its exit code, stdout and stderr.
pub(crate) fn child(args: &[&str]) -> (i32, String, String) {
    let out = std::process::Command::new(std::env::current_exe().unwrap())
        .args([
            "--ignored",
            "--exact",
            "cli::child_sweep",
            "--nocapture",
            "--test-threads",
            "1",
        ])
        .env("FLEXLINK_CLI_ARGS", args.join("\n"))
        .stdin(std::process::Stdio::null())
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// A grid of 6 cases: EA 1.8e7 N (stable at 1e-6 s) and 1.8e9 N (unstable
/// with these rigid zones) × 3 tip forces, each over `end` s.
fn progress_grid(dir: &std::path::Path, end: f64) -> std::path::PathBuf {
    let text = format!(
        r#"[grid]
name = "progress"

[overrides]
rigid_ratio = 0.0625

[[axis]]
parameter = "ea"
values = [1.8e7, 1.8e9]

[[axis]]
parameter = "load1.fy"
values = [1.0, 2.0, 3.0]
{}"#,
        crate::common::grid_scenario(end, 1e-3)
    );
    crate::common::write(dir, "progress.toml", &text)
}

/// The `done` of a line `progress: done/total cases …`.
fn done_of(line: &str, total: usize) -> usize {
    let rest = line.strip_prefix("progress: ").unwrap();
    let (done, tail) = rest.split_once('/').unwrap();
    assert!(tail.starts_with(&format!("{total} cases (")), "{line}");
    done.parse().unwrap()
}

#[test]
fn run_prints_progress_lines_when_stderr_is_not_a_terminal() {
    let dir = tmpdir("progress-run");
    let grid = progress_grid(&dir, 0.1);
    let out = dir.join("out");
    let (code, _, err) = child(&[
        "run",
        grid.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--threads",
        "1",
        "--lanes",
        "1",
        "--progress-interval",
        "0.05",
    ]);
    assert_eq!(code, 0, "{err}");
    let lines: Vec<&str> = err.lines().collect();
    assert!(
        lines.contains(&"sweep run: 6 cases to do on 1 thread"),
        "{err}"
    );
    let progress: Vec<&str> = lines
        .iter()
        .copied()
        .filter(|l| l.starts_with("progress: "))
        .collect();
    // each case alone, the run takes about 0.6 s: lines while it runs, and
    // the last one
    assert!(progress.len() >= 2, "{err}");
    let done: Vec<usize> = progress.iter().map(|l| done_of(l, 6)).collect();
    assert!(done.windows(2).all(|w| w[0] <= w[1]), "{err}");
    for l in &progress[..progress.len() - 1] {
        assert!(l.contains(" cases/min, ETA "), "{l}");
        assert!(l.contains(" not converged, 0 failed, elapsed "), "{l}");
    }
    let last = progress.last().unwrap();
    assert!(
        last.starts_with("progress: 6/6 cases (100.0 %), all done, "),
        "{last}"
    );
    assert!(
        last.contains("3 unstable, 0 not converged, 0 failed"),
        "{last}"
    );
    // -q: no progress at all
    let (code, _, err) = child(&[
        "run",
        grid.to_str().unwrap(),
        "--out",
        dir.join("quiet").to_str().unwrap(),
        "--progress-interval",
        "0.2",
        "-q",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(
        !err.contains("progress") && !err.contains("cases to do"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn simulate_prints_progress_lines_over_simulated_time() {
    let dir = tmpdir("progress-simulate");
    // 300 000 RK4 steps: about half a second
    let text = cantilever_toml(0.0, 4, 1.8e7, 0.1, 1.6e-4, 1e-6, 0.3);
    let file = crate::common::write(&dir, "case.toml", &text);
    let out = dir.join("h.parquet");
    let args = [
        "simulate",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--progress-interval",
        "0.1",
    ];
    let (code, _, err) = child(&args);
    assert_eq!(code, 0, "{err}");
    assert!(
        err.contains("simulate: 300000 steps of 1e-6 s to t = 0.3 s"),
        "{err}"
    );
    let lines: Vec<&str> = err
        .lines()
        .filter(|l| l.starts_with("progress: t = "))
        .collect();
    assert!(!lines.is_empty(), "{err}");
    let mut last_t = 0.0;
    for l in &lines {
        assert!(
            l.contains(" / 0.3 s (") && l.contains(" steps/s, ETA "),
            "{l}"
        );
        let t: f64 = l["progress: t = ".len()..]
            .split(' ')
            .next()
            .unwrap()
            .parse()
            .unwrap();
        assert!(t > last_t && t <= 0.3, "{l}");
        last_t = t;
    }
    // the history is the one simulate_until gives
    let (_, hist) = flexlink_solver::simulate(&crate::common::model(&text));
    let (_, observed) = flexlink_solver::simulate::simulate_observed(
        &crate::common::model(&text),
        &flexlink_solver::Cancel::never(),
        |_| {},
    );
    assert_eq!(hist, observed);
    let mut args = args.to_vec();
    args.push("-q");
    let (code, _, err) = child(&args);
    assert_eq!(code, 0, "{err}");
    assert!(err.is_empty(), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn simulate_observed_reports_every_sample_time() {
    let text = cantilever_toml(0.05, 4, 1.8e7, 0.1, 1.6e-4, 1e-6, 2e-3);
    let m = crate::common::model(&text);
    let mut seen = Vec::new();
    let (outcome, hist) =
        flexlink_solver::simulate::simulate_observed(&m, &flexlink_solver::Cancel::never(), |t| {
            seen.push(t)
        });
    assert_eq!(outcome, flexlink_solver::Outcome::Completed { steps: 2000 });
    assert_eq!(seen, hist.t);
    assert_eq!(hist, flexlink_solver::simulate(&m).1);
}

#[test]
fn progress_interval_is_refused_outside_its_range() {
    for cmd in ["run", "simulate"] {
        for bad in ["0", "-1", "-0.5", "NaN", "inf", "86400.5", "1e9", "soon"] {
            let e = Cli::try_parse_from(["sweep", cmd, "x.toml", "--progress-interval", bad])
                .expect_err(bad);
            assert_eq!(e.exit_code(), 2, "{cmd} {bad}");
            let msg = e.to_string();
            assert!(
                msg.contains("--progress-interval") && msg.contains("> 0 and at most 86400"),
                "{cmd} {bad}: {msg}"
            );
        }
        for good in ["0.2", "10", "86400"] {
            Cli::try_parse_from(["sweep", cmd, "x.toml", "--progress-interval", good])
                .unwrap_or_else(|e| panic!("{cmd} {good}: {e}"));
        }
    }
}

#[test]
fn check_describes_a_grid_without_running_it() {
    let dir = tmpdir("check-grid");
    let grid = progress_grid(&dir, 0.1);
    let g = grid.to_str().unwrap();
    let plan = flexlink_sweep::grid::Plan::from_file(&grid).unwrap();
    let (code, out, err) = child(&["check", g, "--shard", "2/4", "--threads", "2"]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("valid grid \"progress\"; 6 cases"), "{out}");
    assert!(out.contains("shard 2/4: 2 case(s)"), "{out}");
    assert!(out.contains("  ea        2 values [N]"), "{out}");
    assert!(out.contains("  load1.fy  3 values [N]"), "{out}");
    // the shard holds cases 2 and 6 (indices 1 and 5)
    let cost: f64 = [1, 5].iter().map(|&k| plan.cases[k].cost).sum();
    assert!(
        out.contains(&format!("predicted cost: {cost:.3e} step·DOF")),
        "{cost:.3e}: {out}"
    );
    assert!(out.contains("estimated wall time on 2 threads: "), "{out}");
    assert!(out.contains("an estimate"), "{out}");
    // no results folder appears
    assert!(!std::path::Path::new("results/progress").exists());
    // the whole grid: every case's cost
    let (code, out, _) = child(&["check", g, "--threads", "1"]);
    assert_eq!(code, 0);
    let all: f64 = plan.cases.iter().map(|c| c.cost).sum();
    assert!(
        out.contains(&format!("predicted cost: {all:.3e} step·DOF")),
        "{out}"
    );
    assert!(out.contains("estimated wall time on 1 thread: "), "{out}");
    assert!(!out.contains("shard"), "{out}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn check_of_a_stability_grid_says_its_cost_is_per_verification_run() {
    let grid = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("sweeps/table3.toml");
    let (code, out, err) = child(&["check", grid.to_str().unwrap(), "--threads", "2"]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("(stability search); 24 cases"), "{out}");
    // the cost of one verification run of each cell at its predicted step
    let plan = flexlink_sweep::grid::Plan::from_file(&grid).unwrap();
    let max = plan.grid.stability.as_ref().unwrap().max_verify_steps;
    let cost: f64 = plan
        .cases
        .iter()
        .map(|c| {
            let r = plan.resolve(c);
            let p = flexlink_solver::stability::predict(&r.model).unwrap();
            let steps = r.scenario.simulation.end_time / p.dt;
            if steps <= max {
                steps * r.model.n_red() as f64
            } else {
                0.0
            }
        })
        .sum();
    assert!(cost > 0.0);
    assert!(
        out.contains(&format!(
            "predicted cost: {cost:.3e} step·DOF per verification run"
        )),
        "{cost:.3e}: {out}"
    );
    assert!(out.contains("approximate"), "{out}");
    assert!(out.contains("estimated wall time on 2 threads"), "{out}");
}

#[test]
fn check_refuses_bad_grid_options_and_bad_grids() {
    let dir = tmpdir("check-refused");
    let grid = progress_grid(&dir, 0.1);
    let g = grid.to_str().unwrap();
    let e = crate::common::sweep(&["check", g, "--shard", "5/4"]).expect_err("shard");
    assert_eq!(e.exit_code(), 2);
    assert!(e.to_string().contains("--shard"), "{e}");
    let e = crate::common::sweep(&["check", g, "--threads", "0"]).expect_err("threads");
    assert_eq!(e.exit_code(), 2);
    assert!(
        e.to_string().contains("--threads 0: must be from 1 to"),
        "{e}"
    );
    // a grid with an unknown parameter is refused as a grid
    let text = std::fs::read_to_string(&grid)
        .unwrap()
        .replace("parameter = \"ea\"", "parameter = \"stiffness\"");
    let bad = crate::common::write(&dir, "bad.toml", &text);
    let e = crate::common::sweep(&["check", bad.to_str().unwrap()]).expect_err("unknown");
    assert_eq!(e.exit_code(), 2);
    let msg = e.to_string();
    assert!(
        msg.contains("bad.toml: invalid grid") && msg.contains("stiffness"),
        "{msg}"
    );
    // a scenario takes no grid options, and is still checked as before
    let sc = crate::common::write(
        &dir,
        "sc.toml",
        &cantilever_toml(0.05, 4, 1.8e7, 0.1, 1.6e-4, 1e-6, 2e-3),
    );
    let s = sc.to_str().unwrap();
    for flag in [["--shard", "1/2"], ["--threads", "2"]] {
        let e = crate::common::sweep(&["check", s, flag[0], flag[1]]).expect_err(flag[0]);
        assert_eq!(e.exit_code(), 2);
        let msg = e.to_string();
        assert!(
            msg.contains(flag[0]) && msg.contains("only for a grid file"),
            "{msg}"
        );
    }
    assert_eq!(crate::common::sweep(&["check", s]).unwrap(), 0);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn completions_name_every_subcommand() {
    use clap::CommandFactory;
    let (code, out, err) = child(&["completions", "bash"]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("_sweep()"), "{out}");
    let names: Vec<String> = Cli::command()
        .get_subcommands()
        .map(|c| c.get_name().to_string())
        .collect();
    for n in [
        "simulate",
        "check",
        "run",
        "verify",
        "plot",
        "params",
        "completions",
    ] {
        assert!(names.iter().any(|m| m == n), "{n} is no subcommand");
    }
    for n in &names {
        assert!(out.contains(&format!("sweep,{n})")), "{n}");
    }
    for shell in ["zsh", "fish", "elvish", "powershell"] {
        let (code, out, err) = child(&["completions", shell]);
        assert_eq!(code, 0, "{shell}: {err}");
        assert!(out.contains("progress-interval"), "{shell}");
    }
    let e = Cli::try_parse_from(["sweep", "completions", "tcsh"]).expect_err("tcsh");
    assert_eq!(e.exit_code(), 2);
}

#[test]
fn version_prints_the_package_version() {
    let e = Cli::try_parse_from(["sweep", "--version"]).expect_err("version");
    assert_eq!(e.kind(), clap::error::ErrorKind::DisplayVersion);
    assert_eq!(e.exit_code(), 0);
    assert_eq!(
        e.to_string().trim(),
        format!(
            "sweep {} (batch lanes: {})",
            env!("CARGO_PKG_VERSION"),
            flexlink_solver::batch::instruction_set()
        )
    );
}
