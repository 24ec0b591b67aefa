//! The `sweep` command line.
//!
//! * `sweep simulate SCENARIO.toml [--out FILE.parquet]` — runs one scenario
//!   and writes its sampled history (default `results/<scenario name>.parquet`).
//! * `sweep check FILE.toml [--shard i/n] [--threads N]` — validates a
//!   scenario, or a grid (a file with a top-level `[grid]` table): its cases,
//!   parameters, predicted cost and an estimated wall time; runs nothing but
//!   a short timing of the grid's first case.
//! * `sweep params [--format text|tsv]` — every grid parameter with its
//!   type, unit, valid values and meaning ([`crate::grid::params`]).
//! * `sweep completions SHELL` — a completion script for bash, zsh, fish,
//!   elvish or powershell, on stdout.
//! * `sweep run GRID.toml [--out DIR] [--threads N] [--shard i/n] [--resume]`
//!   — runs a grid in parallel into Parquet parts (see [`crate::exec`]).
//!   `run` and `simulate` show progress: a bar on a terminal, otherwise a
//!   line every `--progress-interval SECONDS` (default 10;
//!   [`crate::exec::progress`]).
//! * `sweep plot FIGURE INPUT... [--out DIR]` — draws one of the paper's
//!   figures from results folders or history files as `DIR/FIGURE.png` and
//!   `.svg` (default `results/figures`; see [`flexlink_paper::plot`]).
//!
//! * `sweep verify DIR` — checks a results folder: every part's checksum,
//!   duplicate case ids, parts of several grids, stale temporary files.
//! * `sweep compact DIR [--rows N]` — rewrites each table's parts as a few
//!   large ones, atomically ([`crate::output::compact`]).
//!
//! Exit codes ([`crate::signals`] for the signals):
//!
//! | code | meaning |
//! |---|---|
//! | 0 | completed; for `run`, every case of the shard has a row (unstable cases are results) |
//! | 1 | an output could not be written |
//! | 2 | the input was refused, or the folder is locked by another run (nothing is computed or written) |
//! | 3 | `simulate`: the run blew up (the history up to the blow-up is written and its metadata says so) |
//! | 4 | stopped by SIGINT (Ctrl-C): finished rows are written; rerun with `--resume` |
//! | 5 | `simulate`: an implicit step did not converge (the history up to there is written likewise) |
//! | 6 | stopped by SIGTERM: as 4 |
//! | 7 | `verify`: the folder has damaged parts, duplicate case ids, several grids or stale temporaries; `rerun`: the row differs |
//! | 128 + N | a second signal N: exited at once |

use crate::error::SweepError;
use crate::exec::progress::{parse_interval, DEFAULT_INTERVAL};
use crate::output::history::{utc_now, write_history};
use clap::{CommandFactory, Parser, Subcommand, ValueEnum};
use flexlink_solver::integrate::Method;
use flexlink_solver::{Model, Outcome, Scenario};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The version `sweep --version` prints: the package's, and the batch
/// lanes' instruction set.
fn version() -> &'static str {
    static V: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    V.get_or_init(|| {
        format!(
            "{} (batch lanes: {})",
            env!("CARGO_PKG_VERSION"),
            flexlink_solver::batch::instruction_set()
        )
    })
}

/// Command-line arguments.
#[derive(Debug, Parser)]
#[command(
    name = "sweep",
    version = version(),
    about = "flexlink: flexible-link manipulator simulations, TOML in, Parquet out"
)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// Subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run one scenario and write its time history to Parquet.
    Simulate {
        /// Scenario file (TOML).
        scenario: PathBuf,
        /// Output Parquet file; default results/<scenario file stem>.parquet.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Print nothing but errors.
        #[arg(long, short)]
        quiet: bool,
        /// Seconds between two progress lines when stderr is not a
        /// terminal (> 0, at most 86400); default 10.
        #[arg(long, value_name = "SECONDS", value_parser = parse_interval, allow_negative_numbers = true)]
        progress_interval: Option<f64>,
    },
    /// Validate a scenario or grid file without running it.
    ///
    /// For a grid: its cases (per shard with --shard), parameters, predicted
    /// cost and an estimated wall time on --threads threads, from a short
    /// timed run of its first case.
    Check {
        /// Scenario or grid file (TOML); a grid has a top-level [grid] table.
        file: PathBuf,
        /// Grid only: also count the cases of shard i of n.
        #[arg(long, value_name = "i/n")]
        shard: Option<String>,
        /// Grid only: worker threads of the wall-time estimate; default all
        /// cores.
        #[arg(long)]
        threads: Option<usize>,
    },
    /// Run a grid of cases in parallel and write the results to Parquet.
    Run {
        /// Grid file (TOML).
        grid: PathBuf,
        /// Output folder; default results/<grid name>.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Worker threads; default all cores.
        #[arg(long)]
        threads: Option<usize>,
        /// Run shard i of n (1 ≤ i ≤ n) of the grid's split into n shards of
        /// about equal predicted cost (the same in every task).
        #[arg(long, default_value = "1/1")]
        shard: String,
        /// Skip cases already written in the output folder.
        #[arg(long)]
        resume: bool,
        /// No progress bar and no summary.
        #[arg(long, short)]
        quiet: bool,
        /// Seconds between two progress lines when stderr is not a
        /// terminal (> 0, at most 86400); default 10.
        #[arg(long, value_name = "SECONDS", value_parser = parse_interval, allow_negative_numbers = true)]
        progress_interval: Option<f64>,
        /// Runs per batch on SIMD lanes: 1 (every run alone, on the scalar
        /// path), 2 or 4. Runs of one batch topology (RK4 cantilevers of the
        /// proposed formulation under loads) share a batch; results are
        /// bit-identical whatever the lanes.
        #[arg(long, default_value_t = 4)]
        lanes: usize,
    },
    /// Check a results folder: checksums, duplicate case ids, mixed grids,
    /// stale temporary files.
    Verify {
        /// Results folder of `sweep run`.
        dir: PathBuf,
        /// Also check that every case of the grid (rebuilt from the parts'
        /// metadata) has a row: after the last shard, before reading.
        #[arg(long)]
        complete: bool,
    },
    /// Rewrite each table of a results folder as a few large parts (alone:
    /// refused while a run writes into it; atomic for readers).
    Compact {
        /// Results folder of `sweep run`.
        dir: PathBuf,
        /// Rows per compacted part (at least 1).
        #[arg(long, default_value_t = crate::output::compact::DEFAULT_ROWS_PER_PART)]
        rows: usize,
    },
    /// Run one row of a results folder again from the folder alone and
    /// compare it with the stored row, bit for bit.
    Rerun {
        /// Results folder of `sweep run`.
        dir: PathBuf,
        /// The row's `case_id`.
        case_id: String,
    },
    /// Draw one of the paper's figures (PNG and SVG) from Parquet results.
    Plot {
        /// Figure: fig7, fig8, fig9, fig10, fig11, fig14, fig15, fig16,
        /// fig17, ex3-ee, ex3-frames or table3.
        figure: String,
        /// Grid results folders and/or history files of `sweep simulate`.
        #[arg(required = true)]
        inputs: Vec<PathBuf>,
        /// Output folder; default results/figures.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// List every grid parameter: type, unit, valid values, meaning.
    Params {
        /// Output: an aligned table (text) or tab-separated values (tsv).
        #[arg(long, value_enum, default_value_t = ParamsFormat::Text)]
        format: ParamsFormat,
    },
    /// Print a shell completion script to stdout.
    Completions {
        /// Shell: bash, zsh, fish, elvish or powershell.
        shell: clap_complete::Shell,
    },
}

/// Output format of `sweep params`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ParamsFormat {
    /// An aligned plain-text table.
    Text,
    /// Tab-separated values with a header line.
    Tsv,
}

/// Runs a parsed command line; returns the process exit code.
pub fn run(cli: Cli) -> Result<i32, SweepError> {
    match cli.command {
        Command::Check {
            file,
            shard,
            threads,
        } => check_cmd(&file, shard.as_deref(), threads),
        Command::Simulate {
            scenario,
            out,
            quiet,
            progress_interval,
        } => simulate_cmd(&scenario, out, quiet, interval(progress_interval)),
        Command::Run {
            grid,
            out,
            threads,
            shard,
            resume,
            quiet,
            progress_interval,
            lanes,
        } => run_cmd(
            &grid,
            out,
            RunFlags {
                threads,
                resume,
                quiet,
                lanes,
            },
            &shard,
            interval(progress_interval),
        ),
        Command::Params { format } => {
            print!("{}", params_table(format));
            Ok(0)
        }
        Command::Completions { shell } => {
            clap_complete::generate(shell, &mut Cli::command(), "sweep", &mut std::io::stdout());
            Ok(0)
        }
        Command::Verify { dir, complete } => verify_cmd(&dir, complete),
        Command::Compact { dir, rows } => {
            let done = crate::output::compact::compact_folder(&dir, rows)?;
            for c in &done {
                println!(
                    "{}: {} part(s) -> {}, {} row(s)",
                    c.table.dir(&dir).display(),
                    c.parts_before,
                    c.parts_after,
                    c.rows
                );
            }
            if done.is_empty() {
                println!(
                    "{}: nothing to compact (every table has at most one part)",
                    dir.display()
                );
            }
            Ok(0)
        }
        Command::Rerun { dir, case_id } => rerun_cmd(&dir, &case_id),
        Command::Plot {
            figure,
            inputs,
            out,
        } => {
            let out = out.unwrap_or_else(|| PathBuf::from("results").join("figures"));
            let report = flexlink_paper::plot::plot(&figure, &inputs, &out)?;
            print!("{}", report.text);
            for f in &report.files {
                eprintln!("{figure} -> {}", f.display());
            }
            Ok(0)
        }
    }
}

/// The progress interval given (validated by [`parse_interval`]) or the
/// default.
fn interval(secs: Option<f64>) -> std::time::Duration {
    std::time::Duration::from_secs_f64(secs.unwrap_or(DEFAULT_INTERVAL))
}

/// Refuses `--threads 0` and more than [`crate::exec::MAX_THREADS`].
fn check_threads(threads: Option<usize>) -> Result<(), SweepError> {
    let max = crate::exec::MAX_THREADS;
    if let Some(t) = threads.filter(|t| *t == 0 || *t > max) {
        return Err(SweepError::Usage(format!(
            "--threads {t}: must be from 1 to {max}"
        )));
    }
    Ok(())
}

/// The switches of `sweep run`.
struct RunFlags {
    threads: Option<usize>,
    resume: bool,
    quiet: bool,
    lanes: usize,
}

fn run_cmd(
    path: &Path,
    out: Option<PathBuf>,
    flags: RunFlags,
    shard: &str,
    progress_interval: std::time::Duration,
) -> Result<i32, SweepError> {
    let RunFlags {
        threads,
        resume,
        quiet,
        lanes,
    } = flags;
    let shard: crate::exec::Shard = shard.parse().map_err(SweepError::Usage)?;
    check_threads(threads)?;
    if !crate::exec::LANES.contains(&lanes) {
        return Err(SweepError::Usage(format!(
            "--lanes {lanes}: must be 1 (the scalar path), 2 or 4"
        )));
    }
    let cancel = crate::signals::install();
    let plan = crate::grid::Plan::from_file(path)?;
    let out = out.unwrap_or_else(|| PathBuf::from("results").join(&plan.grid.grid.name));
    let opts = crate::exec::RunOptions {
        out: out.clone(),
        threads,
        shard,
        resume,
        quiet,
        cancel,
        progress_interval,
        lanes,
    };
    let start = Instant::now();
    let s = crate::exec::run_grid(&plan, &opts)?;
    let wall = start.elapsed().as_secs_f64();
    if !quiet {
        eprintln!(
            "{}: {} cases in shard {}/{} ({} already done): {} completed, {} unstable, {} not converged, {} failed, {} abandoned in {wall:.1} s; {} part(s) -> {}",
            path.display(),
            s.in_shard,
            shard.index,
            shard.count,
            s.skipped,
            s.completed,
            s.unstable,
            s.not_converged,
            s.failed,
            s.abandoned,
            s.parts,
            out.display()
        );
        if plan.is_stability() {
            match flexlink_paper::report::stability_table(&out) {
                Ok(t) => println!("{t}"),
                Err(e) => eprintln!("cannot print the stability table: {e}"),
            }
        }
    }
    if s.interrupted {
        let stop = crate::signals::received().unwrap_or(crate::signals::Stop::Interrupt);
        eprintln!(
            "stopped by {}: finished cases are written, {} running case(s) abandoned; run again with --resume",
            stop.name(),
            s.abandoned
        );
        return Ok(stop.exit_code());
    }
    Ok(0)
}

/// Exit code of `sweep verify` when it finds a problem.
pub const EXIT_VERIFY_FAILED: i32 = 7;

fn rerun_cmd(dir: &Path, case_id: &str) -> Result<i32, SweepError> {
    let r = crate::rerun::rerun(dir, case_id)?;
    for (name, old, new) in &r.differences {
        println!("differs: {name}: stored {old}, rerun {new}");
    }
    let wall = r
        .wall_times
        .map(|(a, b)| format!("; wall time {a:.3} s stored, {b:.3} s now"))
        .unwrap_or_default();
    if r.differences.is_empty() {
        println!(
            "case {case_id}: {} columns bit-identical to {}{wall}",
            r.compared,
            r.part.display()
        );
        Ok(0)
    } else {
        println!(
            "case {case_id}: {} of {} columns differ from {}{wall}",
            r.differences.len(),
            r.compared,
            r.part.display()
        );
        Ok(EXIT_VERIFY_FAILED)
    }
}

fn verify_cmd(dir: &Path, complete: bool) -> Result<i32, SweepError> {
    let r = crate::output::integrity::verify_folder(dir)?;
    let missing = if complete { missing_cases(dir, &r)? } else { 0 };
    for (p, d) in &r.damaged {
        println!("damaged: {}: {d}", p.display());
    }
    for (id, parts) in &r.duplicates {
        let names: Vec<String> = parts.iter().map(|p| p.display().to_string()).collect();
        println!("duplicate: case {id} in {}", names.join(", "));
    }
    if r.grids.len() > 1 {
        println!(
            "mixed: parts of {} grids (grid hashes {})",
            r.grids.len(),
            r.grids.join(", ")
        );
    }
    if r.mixed_splits() {
        println!(
            "mixed: parts of tasks that split the grid differently (splits {}): cases may be \
             missing or doubled",
            r.splits.join(", ")
        );
    }
    for p in &r.temporaries {
        println!("stale temporary: {}", p.display());
    }
    for p in &r.unchecked {
        println!("unchecked (no content hash): {}", p.display());
    }
    let clean = r.clean() && missing == 0;
    let verdict = if clean { "ok" } else { "PROBLEMS" };
    println!(
        "{}: {verdict}: {} part(s), {} row(s), {} damaged, {} duplicate case id(s), {} stale temporary file(s)",
        dir.display(),
        r.parts,
        r.rows,
        r.damaged.len(),
        r.duplicates.len(),
        r.temporaries.len()
    );
    Ok(if clean { 0 } else { EXIT_VERIFY_FAILED })
}

/// `verify --complete`: the cases of the grid its parts name (rebuilt from
/// their metadata, as `sweep rerun` does) that have no row, printed (at
/// most 16 named) and counted; rows of no case of the grid are printed too.
fn missing_cases(
    dir: &Path,
    r: &crate::output::integrity::FolderReport,
) -> Result<usize, SweepError> {
    let Some(meta) = &r.first_metadata else {
        println!("incomplete: {}: no row at all", dir.display());
        return Ok(1);
    };
    let plan = crate::rerun::plan_of(dir, meta)?;
    let missing: Vec<&crate::grid::Case> = plan
        .cases
        .iter()
        .filter(|c| !r.case_ids.contains(&c.id))
        .collect();
    for c in missing.iter().take(16) {
        println!("missing: case {} (index {}) has no row", c.id, c.index);
    }
    if missing.len() > 16 {
        println!("missing: … and {} more", missing.len() - 16);
    }
    let known: std::collections::HashSet<&str> = plan.cases.iter().map(|c| c.id.as_str()).collect();
    let unknown = r
        .case_ids
        .iter()
        .filter(|id| !known.contains(id.as_str()))
        .count();
    if unknown > 0 {
        println!("unknown: {unknown} row(s) of no case of the grid");
    }
    println!(
        "complete: {} of {} case(s) of the grid have a row",
        plan.cases.len() - missing.len(),
        plan.cases.len()
    );
    Ok(missing.len() + unknown)
}

fn simulate_cmd(
    path: &Path,
    out: Option<PathBuf>,
    quiet: bool,
    progress_interval: std::time::Duration,
) -> Result<i32, SweepError> {
    let origin = path.display().to_string();
    let text = flexlink_solver::scenario::read_input(path)
        .map_err(|e| flexlink_solver::ScenarioError::from_input(&origin, e))?;
    let sc = Scenario::from_toml_str(&text, &origin)?;
    let model = Model::build(&sc, &origin)?;
    let out = out.unwrap_or_else(|| {
        let stem = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "history".into());
        PathBuf::from("results").join(format!("{stem}.parquet"))
    });
    probe_output(&out)?;
    let cancel = crate::signals::install();
    let start = Instant::now();
    let mut progress = crate::exec::progress::SimProgress::new(
        model.scenario.simulation.end_time,
        model.settings.dt,
        model.settings.n_steps,
        quiet,
        progress_interval,
    );
    let (outcome, history) =
        flexlink_solver::simulate::simulate_observed(&model, &cancel, |t| progress.at(t));
    progress.finish();
    let wall = start.elapsed().as_secs_f64();
    let steps = outcome.steps();
    let outcome_text = match &outcome {
        Outcome::Completed { .. } => "completed".to_string(),
        Outcome::Cancelled { t, .. } => {
            let stop = crate::signals::received().unwrap_or(crate::signals::Stop::Interrupt);
            eprintln!(
                "{origin}: stopped by {} at t = {t:.6e} s after {steps} steps; nothing written",
                stop.name()
            );
            return Ok(stop.exit_code());
        }
        other => other.describe(),
    };
    let meta = vec![
        ("flexlink.scenario".to_string(), text.clone()),
        ("flexlink.scenario_path".to_string(), origin.clone()),
        (
            "flexlink.version".to_string(),
            env!("CARGO_PKG_VERSION").to_string(),
        ),
        ("flexlink.created".to_string(), utc_now()),
        ("flexlink.outcome".to_string(), outcome_text),
        ("flexlink.steps".to_string(), steps.to_string()),
        (
            "flexlink.time_step".to_string(),
            format!("{:e}", model.settings.dt),
        ),
    ];
    write_history(&out, &history, &meta)?;
    if !quiet {
        let per_step = if steps > 0 {
            wall / steps as f64 * 1e6
        } else {
            0.0
        };
        let st = &history.stats;
        let newton = if st.factorizations > 0 {
            format!(
                ", {:.2} Newton iterations/step, {} factorizations",
                st.newton_iterations as f64 / st.steps.max(1) as f64,
                st.factorizations
            )
        } else {
            String::new()
        };
        eprintln!(
            "{origin}: {} in {wall:.3} s ({per_step:.3} µs/step, {} reduced DOF{newton}); {} samples -> {}",
            outcome.describe(),
            model.n_red(),
            history.t.len(),
            out.display()
        );
    }
    Ok(match outcome {
        Outcome::Completed { .. } => 0,
        Outcome::Unstable { .. } => 3,
        Outcome::NotConverged { .. } => 5,
        Outcome::Cancelled { .. } => crate::signals::EXIT_INTERRUPTED, // returned above
    })
}

/// Checks, before any computation, that `out` can be written: its folder is
/// created and a probe file written and removed there; temporary files of
/// earlier writes of `out` by dead processes of this host are removed.
fn probe_output(out: &Path) -> Result<(), SweepError> {
    let err = |e: std::io::Error| SweepError::Write {
        path: out.display().to_string(),
        message: e.to_string(),
    };
    if out.is_dir() {
        return Err(SweepError::Usage(format!(
            "--out {}: is a folder; give a file name ending in .parquet",
            out.display()
        )));
    }
    let dir = out
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir).map_err(err)?;
    let name = out
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    crate::output::integrity::remove_stale_temporaries(dir, |_| false);
    let probe = dir.join(format!(".{name}.probe-{}", std::process::id()));
    std::fs::write(&probe, b"").map_err(err)?;
    let _ = std::fs::remove_file(&probe);
    Ok(())
}

/// Whether `text` is a grid file: a TOML table with a top-level `[grid]`
/// table (text that does not parse is not: it is reported as a scenario).
pub fn is_grid_text(text: &str) -> bool {
    text.parse::<toml::Table>()
        .is_ok_and(|t| t.get("grid").is_some_and(|g| g.is_table()))
}

fn check_cmd(path: &Path, shard: Option<&str>, threads: Option<usize>) -> Result<i32, SweepError> {
    let origin = path.display().to_string();
    let text = flexlink_solver::scenario::read_input(path)
        .map_err(|e| flexlink_solver::ScenarioError::from_input(&origin, e))?;
    if is_grid_text(&text) {
        let shard = shard
            .map(|s| s.parse::<crate::exec::Shard>().map_err(SweepError::Usage))
            .transpose()?;
        check_threads(threads)?;
        let dir = path.parent().unwrap_or(Path::new("."));
        let plan = crate::grid::Plan::from_str(&text, &origin, dir)?;
        return check_grid(&plan, shard, threads);
    }
    for (flag, given) in [
        ("--shard", shard.is_some()),
        ("--threads", threads.is_some()),
    ] {
        if given {
            return Err(SweepError::Usage(format!(
                "{flag}: only for a grid file; {origin} is a scenario (it has no top-level [grid] table)"
            )));
        }
    }
    let sc = Scenario::from_toml_str(&text, &origin)?;
    let model = Model::build(&sc, &origin)?;
    println!(
        "{}: valid; {} nodes, {} reduced coordinates (half-bandwidth {}), {} steps of {:e} s",
        path.display(),
        model.mesh.nodes.len(),
        model.n_red(),
        model.reduction.bandwidth,
        model.settings.n_steps,
        model.settings.dt
    );
    if model.formulation == flexlink_solver::scenario::Formulation::Conventional {
        println!(
            "conventional formulation: {} rigid zones as rigid bodies, {} constraint equations (projected after each step)",
            model.conventional.bodies.len(),
            model.conventional.n_equations()
        );
    }
    match model.settings.method {
        Method::Rk4 => match flexlink_solver::stability::predict(&model) {
            Ok(p) => println!(
                "integrator rk4; predicted stability limit at the initial state: {:.4e} s (time_step is {:.3} of it)",
                p.dt,
                model.settings.dt / p.dt
            ),
            Err(e) => println!("integrator rk4; no stability prediction: {e}"),
        },
        Method::GeneralizedAlpha {
            spectral_radius,
            policy,
        } => println!(
            "integrator generalized_alpha (implicit, no stability limit on the step): spectral radius {spectral_radius}, Newton tolerance {:e}, at most {} iterations per attempt",
            policy.tolerance, policy.max_iterations
        ),
    }
    match flexlink_solver::batch::topology(&model) {
        Some(t) => println!(
            "batch lanes: runs of this topology ({} elements) share batches in sweep run, on {}",
            t.elements,
            flexlink_solver::batch::instruction_set()
        ),
        None => println!("batch lanes: none (runs of this model take the scalar path)"),
    }
    Ok(0)
}

/// Steps of the timing run of `sweep check GRID` (fewer if the case is
/// shorter, or when [`TIMING_SECONDS`] pass first).
pub const TIMING_STEPS: u64 = 2_000;
/// About the longest timing run of `sweep check GRID` (s).
pub const TIMING_SECONDS: f64 = 0.2;

/// Seconds per (step × reduced DOF) of a short run of `case`, and the steps
/// it took; None when it took no step. A first run of 16 steps sizes the
/// timed run so that it lasts about [`TIMING_SECONDS`] (at most
/// [`TIMING_STEPS`] steps), so a large model is not run for long.
fn measure(plan: &crate::grid::Plan, case: &crate::grid::Case) -> Option<(f64, u64)> {
    let model = plan.resolve(case).model;
    let dof = model.n_red() as f64;
    let timed = |n: u64| {
        let start = Instant::now();
        let (outcome, _, _) = flexlink_solver::simulate::run_model(&model, n, n, |_, _| {});
        (start.elapsed().as_secs_f64(), outcome.steps())
    };
    let (wall, steps) = timed(16.min(model.settings.n_steps).max(1));
    if steps == 0 || dof == 0.0 {
        return None;
    }
    let per_step = wall / steps as f64;
    let n = ((TIMING_SECONDS / per_step.max(1e-12)) as u64)
        .clamp(steps, TIMING_STEPS)
        .min(model.settings.n_steps);
    let (wall, steps) = if n > steps { timed(n) } else { (wall, steps) };
    (steps > 0).then(|| (wall / (steps as f64 * dof), steps))
}

fn check_grid(
    plan: &crate::grid::Plan,
    shard: Option<crate::exec::Shard>,
    threads: Option<usize>,
) -> Result<i32, SweepError> {
    let n = plan.cases.len();
    println!(
        "{}: valid grid \"{}\"{}; {n} case{}",
        plan.file,
        plan.grid.grid.name,
        if plan.is_stability() {
            " (stability search)"
        } else {
            ""
        },
        if n == 1 { "" } else { "s" }
    );
    // each case's predicted cost, once (a stability cell's is a prediction)
    let costs = crate::exec::shard::predicted_costs(plan);
    let selected: Vec<&crate::grid::Case> = match shard {
        Some(s) => {
            let split = crate::exec::shard::Split::of_costs(&costs, s.count);
            println!(
                "shard {}/{}: {} case(s); the split's largest shard / mean shard predicted cost: {:.3} \
                 (by case index it would be {:.3})",
                s.index,
                s.count,
                split.owner.iter().filter(|&&o| o as usize + 1 == s.index).count(),
                split.imbalance(&costs),
                crate::exec::shard::Split::by_index(plan.cases.len(), s.count).imbalance(&costs)
            );
            plan.cases
                .iter()
                .filter(|c| split.contains(s, c.index))
                .collect()
        }
        None => plan.cases.iter().collect(),
    };
    if plan.param_names.is_empty() {
        println!("parameters: none (the base scenario only)");
    } else {
        println!("parameters:");
        let width = plan.param_names.iter().map(|p| p.len()).max().unwrap_or(0);
        for name in &plan.param_names {
            let mut seen: Vec<&toml::Value> = Vec::new();
            for c in &plan.cases {
                if let Some(v) = plan.param(c, name) {
                    if !seen.iter().any(|s| crate::grid::values_equal(s, v)) {
                        seen.push(v);
                    }
                }
            }
            let unit = crate::grid::params::declaration(name)
                .map(|d| d.unit)
                .filter(|u| *u != "-")
                .map(|u| format!(" [{u}]"))
                .unwrap_or_default();
            let k = seen.len();
            let s = if k == 1 { "" } else { "s" };
            println!("  {name:<width$}  {k} value{s}{unit}");
        }
    }
    let of = if shard.is_some() {
        "the shard's"
    } else {
        "all"
    };
    let cost: f64 = if let Some(st) = &plan.grid.stability {
        // a cell's predicted cost is its two verification runs
        let cost: f64 = selected.iter().map(|c| costs[c.index] / 2.0).sum();
        println!(
            "predicted cost: {cost:.3e} step·DOF per verification run, summed over {of} cells \
             (end_time / predicted stable step × reduced DOF; cells predicted only, beyond \
             max_verify_steps = {:e}, cost nothing); approximate: a cell takes 2 to {} runs",
            st.max_verify_steps, st.max_runs
        );
        cost
    } else {
        let cost: f64 = selected.iter().map(|c| costs[c.index]).sum();
        println!(
            "predicted cost: {cost:.3e} step·DOF (RK4/implicit steps × reduced DOF, summed over {of} cases)"
        );
        cost
    };
    let threads = threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .clamp(1, selected.len().max(1));
    let Some(first) = selected.first() else {
        println!("no case to run in this shard");
        return Ok(0);
    };
    match measure(plan, first) {
        Some((rate, steps)) => {
            let wall = cost * rate / threads as f64;
            println!(
                "estimated wall time on {threads} thread{}: {} — an estimate, from {rate:.3e} s per step·DOF \
                 measured over {steps} steps of case {} (rates differ between cases{})",
                if threads == 1 { "" } else { "s" },
                crate::exec::progress::human(wall),
                first.index + 1,
                if plan.is_stability() {
                    "; for one verification run per cell"
                } else {
                    ""
                }
            );
        }
        None => println!(
            "no wall-time estimate: the timing run of case {} took no step",
            first.index + 1
        ),
    }
    Ok(0)
}

/// The table of `sweep params`.
pub fn params_table(format: ParamsFormat) -> String {
    let decls = crate::grid::params::declarations();
    let header = ["parameter", "type", "unit", "valid values", "meaning"];
    let rows: Vec<[String; 5]> = decls
        .iter()
        .map(|d| {
            [
                d.name.to_string(),
                d.kind.name().to_string(),
                d.unit.to_string(),
                d.range.describe(),
                d.doc.to_string(),
            ]
        })
        .collect();
    let mut out = String::new();
    match format {
        ParamsFormat::Tsv => {
            out.push_str(&header.join("\t"));
            out.push('\n');
            for r in &rows {
                out.push_str(&r.join("\t"));
                out.push('\n');
            }
        }
        ParamsFormat::Text => {
            let mut w = header.map(|h| h.chars().count());
            for r in &rows {
                for (k, c) in r.iter().enumerate() {
                    w[k] = w[k].max(c.chars().count());
                }
            }
            let line = |cells: [&str; 5]| {
                let mut l = String::new();
                for (k, c) in cells.iter().enumerate() {
                    if k + 1 == cells.len() {
                        l.push_str(c);
                    } else {
                        l.push_str(c);
                        let pad = w[k] - c.chars().count() + 2;
                        l.extend(std::iter::repeat_n(' ', pad));
                    }
                }
                l.push('\n');
                l
            };
            out.push_str(&line(header));
            let rule = w.map(|n| "-".repeat(n));
            out.push_str(&line([&rule[0], &rule[1], &rule[2], &rule[3], &rule[4]]));
            for r in &rows {
                out.push_str(&line([&r[0], &r[1], &r[2], &r[3], &r[4]]));
            }
            out.push_str(
                "\nK stands for an index from 1 (load1.fy, actuator2.kp); shortcuts set the field \
                 on every link. The scenario's checks are the authority on valid values.\n",
            );
        }
    }
    out
}
