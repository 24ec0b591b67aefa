//! The `sweep` command line.
//!
//! * `sweep simulate SCENARIO.toml [--out FILE.parquet]` — runs one scenario
//!   and writes its sampled history (default `results/<scenario name>.parquet`).
//! * `sweep check SCENARIO.toml` — validates a scenario without running it.
//! * `sweep run GRID.toml [--out DIR] [--threads N] [--shard i/n] [--resume]`
//!   — runs a grid in parallel into Parquet parts (see [`crate::exec`]).
//! * `sweep plot FIGURE INPUT... [--out DIR]` — draws one of the paper's
//!   figures from results folders or history files as `DIR/FIGURE.png` and
//!   `.svg` (default `results/figures`; see [`crate::plot`]).
//!
//! * `sweep verify DIR` — checks a results folder: every part's checksum,
//!   duplicate case ids, parts of several grids, stale temporary files.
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
//! | 7 | `verify`: the folder has damaged parts, duplicate case ids, several grids or stale temporaries |
//! | 128 + N | a second signal N: exited at once |

use crate::error::SweepError;
use crate::output::history::{utc_now, write_history};
use clap::{Parser, Subcommand};
use flexlink_solver::integrate::Method;
use flexlink_solver::{Model, Outcome, Scenario};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Command-line arguments.
#[derive(Debug, Parser)]
#[command(
    name = "sweep",
    version,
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
    },
    /// Validate a scenario file without running it.
    Check {
        /// Scenario file (TOML).
        scenario: PathBuf,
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
        /// Run shard i of n (1 ≤ i ≤ n): the cases whose index ≡ i − 1 (mod n).
        #[arg(long, default_value = "1/1")]
        shard: String,
        /// Skip cases already written in the output folder.
        #[arg(long)]
        resume: bool,
        /// No progress bar and no summary.
        #[arg(long, short)]
        quiet: bool,
    },
    /// Check a results folder: checksums, duplicate case ids, mixed grids,
    /// stale temporary files.
    Verify {
        /// Results folder of `sweep run`.
        dir: PathBuf,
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
}

/// Runs a parsed command line; returns the process exit code.
pub fn run(cli: Cli) -> Result<i32, SweepError> {
    match cli.command {
        Command::Check { scenario } => {
            let sc = Scenario::from_file(&scenario)?;
            let model = Model::build(&sc, &scenario.display().to_string())?;
            println!(
                "{}: valid; {} nodes, {} reduced coordinates (half-bandwidth {}), {} steps of {:e} s",
                scenario.display(),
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
            Ok(0)
        }
        Command::Simulate {
            scenario,
            out,
            quiet,
        } => simulate_cmd(&scenario, out, quiet),
        Command::Run {
            grid,
            out,
            threads,
            shard,
            resume,
            quiet,
        } => run_cmd(&grid, out, threads, &shard, resume, quiet),
        Command::Verify { dir } => verify_cmd(&dir),
        Command::Plot {
            figure,
            inputs,
            out,
        } => {
            let out = out.unwrap_or_else(|| PathBuf::from("results").join("figures"));
            let report = crate::plot::plot(&figure, &inputs, &out)?;
            print!("{}", report.text);
            for f in &report.files {
                eprintln!("{figure} -> {}", f.display());
            }
            Ok(0)
        }
    }
}

fn run_cmd(
    path: &Path,
    out: Option<PathBuf>,
    threads: Option<usize>,
    shard: &str,
    resume: bool,
    quiet: bool,
) -> Result<i32, SweepError> {
    let shard: crate::exec::Shard = shard.parse().map_err(SweepError::Usage)?;
    let max = crate::exec::MAX_THREADS;
    if let Some(t) = threads.filter(|t| *t == 0 || *t > max) {
        return Err(SweepError::Usage(format!(
            "--threads {t}: must be from 1 to {max}"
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
            match crate::report::stability_table(&out) {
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

fn verify_cmd(dir: &Path) -> Result<i32, SweepError> {
    let r = crate::output::integrity::verify_folder(dir)?;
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
    for p in &r.temporaries {
        println!("stale temporary: {}", p.display());
    }
    for p in &r.unchecked {
        println!("unchecked (no content hash): {}", p.display());
    }
    let verdict = if r.clean() { "ok" } else { "PROBLEMS" };
    println!(
        "{}: {verdict}: {} part(s), {} row(s), {} damaged, {} duplicate case id(s), {} stale temporary file(s)",
        dir.display(),
        r.parts,
        r.rows,
        r.damaged.len(),
        r.duplicates.len(),
        r.temporaries.len()
    );
    Ok(if r.clean() { 0 } else { EXIT_VERIFY_FAILED })
}

fn simulate_cmd(path: &Path, out: Option<PathBuf>, quiet: bool) -> Result<i32, SweepError> {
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
    let (outcome, history) = flexlink_solver::simulate_until(&model, &cancel);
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
