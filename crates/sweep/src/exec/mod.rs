//! Execution of a grid: shard → lock → resume → pool → sink.
//!
//! * [`shard`] — which cases `--shard i/n` takes;
//! * the folder's lock ([`crate::output::lock`]): one run per folder and
//!   shard; stale temporary files of this shard, and of dead processes of
//!   this host, are removed once it is held;
//! * [`resume`] — what the folder holds already, part by part checked;
//! * [`pool`] — the workers and the [`pool::Event`]s they send;
//! * [`sink`] — rows buffered into part files;
//! * [`progress`] — the progress bar.
//!
//! Output folder layout (`--out DIR`, default `results/<grid name>`;
//! [`crate::output::layout`]): `DIR/cases/` (or `DIR/stability/` for a
//! `[stability]` grid) — the grid's main table, one row per case, so that
//! `pl.read_parquet("DIR/cases")` reads every shard and every resumed run
//! as one table; `DIR/histories/` — optional long-form histories.
//! Parts appear atomically; a killed run loses only rows not yet flushed,
//! which `--resume` runs again. A cancelled run (a signal, see
//! [`crate::signals`]) abandons its running cases and flushes the rest.

pub mod pool;
pub mod progress;
pub mod resume;
pub mod rows;
pub mod shard;
pub mod sink;

pub use rows::main_columns;
pub use shard::Shard;

use crate::error::SweepError;
use crate::grid::{Case, Plan};
use crate::output::integrity::remove_stale_temporaries;
use crate::output::layout::Table;
use crate::output::lock::{FolderLock, LockError};
use flexlink_solver::Cancel;
use pool::Event;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::time::Duration;

/// Most worker threads `--threads` accepts.
pub const MAX_THREADS: usize = 1024;

/// Options of `sweep run`.
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// Output folder.
    pub out: std::path::PathBuf,
    /// Worker threads (None: all cores); at most [`MAX_THREADS`], and never
    /// more than the cases to run.
    pub threads: Option<usize>,
    /// Shard of the grid.
    pub shard: Shard,
    /// Skip cases already in the folder.
    pub resume: bool,
    /// No progress bar or summary.
    pub quiet: bool,
    /// Stops the run when set (the CLI's is set by SIGINT and SIGTERM).
    pub cancel: Cancel,
    /// Time between two progress lines when stderr is not a terminal.
    pub progress_interval: Duration,
    /// Runs per batch on SIMD lanes (`--lanes`): 1 (every run alone, on the
    /// scalar path), 2 or 4 ([`LANES`]).
    pub lanes: usize,
}

/// The lane counts `--lanes` accepts; the last is the default.
pub const LANES: [usize; 3] = [1, 2, 4];

/// What a run did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Summary {
    /// Cases in this shard.
    pub in_shard: usize,
    /// Skipped because already written.
    pub skipped: usize,
    /// Completed.
    pub completed: usize,
    /// Unstable.
    pub unstable: usize,
    /// Not converged (an implicit step's Newton iteration failed).
    pub not_converged: usize,
    /// Failed.
    pub failed: usize,
    /// Abandoned when the run was cancelled (no row; `--resume` runs them).
    pub abandoned: usize,
    /// Stopped before finishing (cancelled).
    pub interrupted: bool,
    /// Part files written.
    pub parts: usize,
    /// Damaged parts set aside (their cases ran again).
    pub set_aside: usize,
    /// Stale temporary files removed.
    pub temporaries_removed: usize,
}

/// Creates `out`, checks that it can be written, and takes its lock.
fn prepare(out: &Path, shard: Shard) -> Result<FolderLock, SweepError> {
    std::fs::create_dir_all(out).map_err(|e| SweepError::write(out, e))?;
    let probe = out.join(format!(".write-test-{}", std::process::id()));
    std::fs::write(&probe, b"").map_err(|e| SweepError::write(out, e))?;
    let _ = std::fs::remove_file(&probe);
    FolderLock::acquire(out, shard).map_err(|e| match e {
        LockError::Held { .. } => SweepError::Locked(e.to_string()),
        LockError::Io { .. } => SweepError::write(out, e),
    })
}

/// Keeps the grid's `[cases]` file in the folder (`DIR/inputs/cases.<ext>`,
/// written atomically unless it is there already), so that every row can be
/// run again from the folder alone (`sweep rerun`).
fn keep_inputs(plan: &Plan, out: &Path) -> Result<(), SweepError> {
    let Some(input) = &plan.cases_input else {
        return Ok(());
    };
    let path = out.join(input.stored_name());
    if std::fs::read(&path).is_ok_and(|b| b == input.bytes) {
        return Ok(());
    }
    crate::output::atomic::write_atomically(
        &path,
        |e| SweepError::write(&path, e),
        |mut f| {
            std::io::Write::write_all(&mut f, &input.bytes)
                .map_err(|e| SweepError::write(&path, e))?;
            Ok(f)
        },
    )
}

/// Runs the cases of `plan` selected by `opts`.
pub fn run_grid(plan: &Plan, opts: &RunOptions) -> Result<Summary, SweepError> {
    let out = &opts.out;
    if opts.threads.is_some_and(|t| t == 0 || t > MAX_THREADS) {
        return Err(SweepError::Usage(format!(
            "--threads {}: must be from 1 to {MAX_THREADS}",
            opts.threads.unwrap_or(0)
        )));
    }
    if !LANES.contains(&opts.lanes) {
        return Err(SweepError::Usage(format!(
            "--lanes {}: must be 1 (the scalar path), 2 or 4",
            opts.lanes
        )));
    }
    let mut lock = prepare(out, opts.shard)?;
    let split = shard::Split::of(plan, opts.shard.count);
    let written = match accept(plan, opts, &split) {
        Ok(w) => w,
        Err(e) => {
            lock.abandon();
            return Err(e);
        }
    };
    lock.claim().map_err(|e| SweepError::write(out, e))?;
    keep_inputs(plan, out)?;
    let tag = format!("part-{}-", opts.shard.tag());
    let mut summary = Summary::default();
    for dir in Table::ALL.map(|t| t.dir(out)) {
        summary.temporaries_removed +=
            remove_stale_temporaries(&dir, |target| target.starts_with(&tag));
    }
    let (written, todo, shard_cases) = written;
    for (p, d) in &written.set_aside {
        eprintln!(
            "warning: {}: {d}; set aside as {}.damaged, its cases run again",
            p.display(),
            p.display()
        );
    }
    for (p, d) in &written.damaged_elsewhere {
        eprintln!(
            "warning: {}: {d} (a part of another shard: left in place)",
            p.display()
        );
    }
    summary.set_aside = written.set_aside.len();
    summary.in_shard = shard_cases;
    summary.skipped = shard_cases - todo.len();
    let split = split.fingerprint();
    execute(plan, opts, &todo, &written.hist_done, &split, &mut summary)?;
    Ok(summary)
}

/// Reads what the folder holds (setting damaged parts aside with
/// `--resume`) and decides what to run: the folder's state, the cases to
/// run and the number of cases in the shard; refuses a folder this run must
/// not write into.
fn accept<'p>(
    plan: &'p Plan,
    opts: &RunOptions,
    split: &shard::Split,
) -> Result<(resume::Written, Vec<&'p Case>, usize), SweepError> {
    let written = resume::read(
        &opts.out,
        plan,
        opts.shard,
        opts.resume,
        &split.fingerprint(),
    )?;
    let shard_cases: Vec<&Case> = plan
        .cases
        .iter()
        .filter(|c| split.contains(opts.shard, c.index))
        .collect();
    let already = shard_cases
        .iter()
        .filter(|c| written.done.contains(&c.id))
        .count();
    if already > 0 && !opts.resume {
        return Err(SweepError::Resume {
            path: opts.out.display().to_string(),
            message: format!(
                "holds results for {already} case(s) of this shard already; pass --resume to continue \
                 that run, or choose another --out"
            ),
        });
    }
    let todo: Vec<&Case> = shard_cases
        .iter()
        .copied()
        .filter(|c| !written.done.contains(&c.id))
        .collect();
    Ok((written, todo, shard_cases.len()))
}

/// Runs `todo` on the pool and writes their rows.
fn execute(
    plan: &Plan,
    opts: &RunOptions,
    todo: &[&Case],
    hist_done: &std::collections::HashSet<String>,
    split: &str,
    summary: &mut Summary,
) -> Result<(), SweepError> {
    let keep_hist = plan.grid.grid.histories && !plan.is_stability();
    let cols = main_columns(plan);
    let hist_cols = crate::runner::history_columns(plan);
    let mut sink = sink::Sink::new(
        plan,
        opts,
        split,
        cols.clone(),
        hist_cols.clone(),
        keep_hist,
    );
    let threads = opts
        .threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .clamp(1, todo.len().max(1));
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| SweepError::Usage(format!("cannot start {threads} threads: {e}")))?;
    let references = pool::references(&pool, plan, todo, &opts.cancel);
    let halt = AtomicBool::new(false);
    let work = pool::Work {
        plan,
        todo,
        references: &references,
        cols: &cols,
        hist_cols: &hist_cols,
        keep_hist,
        cancel: &opts.cancel,
        halt: &halt,
        lanes: opts.lanes,
    };
    let flush_rows = plan.grid.grid.flush_rows;
    let (tx, rx) = mpsc::sync_channel::<Event>((2 * flush_rows).max(4 * threads));
    let mut progress =
        progress::Progress::new(todo.len(), threads, opts.quiet, opts.progress_interval);
    let result: Result<(), SweepError> = std::thread::scope(|s| {
        // dropped when this closure returns, before the workers are joined:
        // a worker blocked on a full channel then sees it closed
        let rx = rx;
        let work = &work;
        let lanes = opts.lanes;
        s.spawn(move || {
            if plan.is_stability() {
                pool::run_stability_all(&pool, work, tx, lanes)
            } else {
                pool::run_all(&pool, work, tx)
            }
        });
        loop {
            match rx.recv_timeout(Duration::from_millis(200)) {
                Ok(Event::Finished {
                    index,
                    row,
                    history,
                    status,
                }) => {
                    // a case re-run after its main-table part was lost may
                    // have its history written already
                    let h = if hist_done.contains(&plan.cases[index].id) {
                        Vec::new()
                    } else {
                        history
                    };
                    sink.push(row, h);
                    summary.count(status);
                    progress.finished(status);
                }
                Ok(Event::Abandoned { .. }) => summary.abandoned += 1,
                Err(mpsc::RecvTimeoutError::Timeout) => {}
                Err(mpsc::RecvTimeoutError::Disconnected) => break,
            }
            progress.tick();
            if let Err(e) = sink.flush_if_due() {
                halt.store(true, Ordering::SeqCst); // no new case starts
                return Err(e);
            }
        }
        Ok(())
    });
    result?;
    sink.flush()?;
    progress.finish();
    summary.parts = sink.parts;
    let ran = summary.completed + summary.unstable + summary.not_converged + summary.failed;
    summary.interrupted = ran < todo.len();
    Ok(())
}

impl Summary {
    fn count(&mut self, status: crate::runner::Status) {
        use crate::runner::Status::*;
        match status {
            Completed => self.completed += 1,
            Unstable => self.unstable += 1,
            NotConverged => self.not_converged += 1,
            Failed => self.failed += 1,
        }
    }
}
