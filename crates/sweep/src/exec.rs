//! Execution of a grid: shard selection, resume, parallel cases on a rayon
//! pool (one case per thread, faer sequential inside; longest cases first), a progress bar, Ctrl-C,
//! and the sink that streams finished rows into part files.
//!
//! Output folder layout (`--out DIR`, default `results/<grid name>`):
//! `DIR/part-<shard>-<run>-<seq>.parquet` — the grid's main table (cases, or
//! stability cells for a `[stability]` grid), one row per case, so that
//! `pl.read_parquet("DIR/*.parquet")` reads every shard and every resumed run
//! as one table; `DIR/_histories/*.parquet` — optional long-form histories.
//! Parts appear atomically; a killed run loses only rows not yet flushed,
//! which `--resume` runs again.

use crate::error::SweepError;
use crate::grid::Plan;
use crate::output::history::utc_now;
use crate::output::table::{read_done_ids, write_part, Cell, Column, Kind};
use crate::runner::{self, Reference, Status};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::time::{Duration, Instant};

/// Set by Ctrl-C: no new case starts; finished rows are flushed.
pub static STOP: AtomicBool = AtomicBool::new(false);

/// `--shard i/n` (1 ≤ i ≤ n).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// This shard, from 1.
    pub index: usize,
    /// Number of shards.
    pub count: usize,
}

impl std::str::FromStr for Shard {
    type Err = String;
    fn from_str(s: &str) -> Result<Shard, String> {
        let bad = || format!("--shard {s}: expected i/n with 1 ≤ i ≤ n (e.g. 1/4)");
        let (a, b) = s.split_once('/').ok_or_else(bad)?;
        let (i, n): (usize, usize) = (
            a.trim().parse().map_err(|_| bad())?,
            b.trim().parse().map_err(|_| bad())?,
        );
        if n == 0 || i == 0 || i > n {
            return Err(bad());
        }
        Ok(Shard { index: i, count: n })
    }
}

/// Options of `sweep run`.
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// Output folder.
    pub out: PathBuf,
    /// Worker threads (None: all cores).
    pub threads: Option<usize>,
    /// Shard of the grid.
    pub shard: Shard,
    /// Skip cases already in the folder.
    pub resume: bool,
    /// No progress bar or summary.
    pub quiet: bool,
}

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
    /// Stopped by Ctrl-C before finishing.
    pub interrupted: bool,
    /// Part files written.
    pub parts: usize,
}

/// Columns of the main table of `plan`.
pub fn main_columns(plan: &Plan) -> Vec<Column> {
    let mut cols = vec![
        Column::new(
            "case_id",
            Kind::Str,
            "",
            "stable case id: FNV-1a of the resolved scenario",
        ),
        Column::new(
            "case_index",
            Kind::I64,
            "",
            "position of the case in the grid, from 0",
        ),
    ];
    let computed: Vec<String> = if plan.is_stability() {
        runner::stability_columns()
            .into_iter()
            .map(|c| c.name)
            .collect()
    } else {
        Vec::new()
    };
    for name in plan.param_names.iter().filter(|n| !computed.contains(n)) {
        let kind = runner::value_kind(plan.cases.iter().filter_map(|c| plan.param(c, name)));
        cols.push(Column::new(name, kind, "", "grid parameter"));
    }
    if plan.is_stability() {
        cols.extend(runner::stability_columns());
        return cols;
    }
    let mut resolved: Vec<(String, Kind)> = Vec::new();
    // the resolved scenarios' scalar leaves: names in first-seen order, each
    // with the kind that holds all its values (one case at a time)
    for case in &plan.cases {
        for (n, v) in runner::flatten(&plan.scenario(case)) {
            if cols.iter().any(|c| c.name == n) {
                continue;
            }
            let k = runner::value_kind(std::iter::once(&v));
            match resolved.iter_mut().find(|(r, _)| r == &n) {
                Some((_, kind)) => *kind = runner::combine_kinds([*kind, k].into_iter()),
                None => resolved.push((n, k)),
            }
        }
    }
    for (n, k) in resolved {
        cols.push(Column::new(
            &n,
            k,
            "",
            "resolved scenario field (SI units, see the scenario format)",
        ));
    }
    cols.extend(runner::metric_columns());
    cols
}

/// Names of the runner's columns (in a stability grid, a grid parameter
/// named like a computed column — `rigid_ratio`, `ea`, … — appears once, as
/// the computed column).
fn runner_column_names(plan: &Plan) -> Vec<String> {
    if plan.is_stability() {
        runner::stability_columns()
            .into_iter()
            .map(|c| c.name)
            .collect()
    } else {
        runner::metric_columns()
            .into_iter()
            .map(|c| c.name)
            .collect()
    }
}

/// The full row of a case: id, index, parameters, resolved fields (null where
/// this case lacks one), then the runner's cells.
///
/// `scenario` is the case's resolved scenario when the caller has it (the
/// worker that ran the case), so that it is not resolved again.
fn full_row(
    plan: &Plan,
    cols: &[Column],
    case: &crate::grid::Case,
    scenario: Option<&flexlink_solver::Scenario>,
    metrics: Vec<Cell>,
) -> Vec<Cell> {
    let mut row = vec![
        Cell::Str(Some(case.id.clone())),
        Cell::I64(Some(case.index as i64)),
    ];
    let flat = match (plan.is_stability(), scenario) {
        (true, _) => Vec::new(),
        (false, Some(sc)) => runner::flatten(sc),
        (false, None) => runner::flatten(&plan.scenario(case)),
    };
    let lead = cols.len() - runner_column_names(plan).len();
    for c in &cols[2..lead] {
        if plan.param_names.contains(&c.name) {
            row.push(runner::cell(c.kind, plan.param(case, &c.name)));
        } else {
            row.push(runner::cell(
                c.kind,
                flat.iter().find(|(n, _)| n == &c.name).map(|p| &p.1),
            ));
        }
    }
    row.extend(metrics);
    row
}

fn metadata(plan: &Plan, opts: &RunOptions, table: &str) -> Vec<(String, String)> {
    vec![
        ("flexlink.table".into(), table.into()),
        ("flexlink.grid".into(), plan.text.clone()),
        ("flexlink.grid_path".into(), plan.file.clone()),
        ("flexlink.grid_hash".into(), plan.hash.clone()),
        ("flexlink.version".into(), env!("CARGO_PKG_VERSION").into()),
        ("flexlink.created".into(), utc_now()),
        (
            "flexlink.shard".into(),
            format!("{}/{}", opts.shard.index, opts.shard.count),
        ),
    ]
}

/// Runs the cases of `plan` selected by `opts`.
pub fn run_grid(plan: &Plan, opts: &RunOptions) -> Result<Summary, SweepError> {
    let out = &opts.out;
    let werr = |p: &Path, e: std::io::Error| SweepError::Write {
        path: p.display().to_string(),
        message: e.to_string(),
    };
    std::fs::create_dir_all(out).map_err(|e| werr(out, e))?;
    let probe = out.join(format!(".write-test-{}", std::process::id()));
    std::fs::write(&probe, b"").map_err(|e| werr(out, e))?;
    let _ = std::fs::remove_file(&probe);
    let hist_dir = out.join("_histories");
    // Parts of a different grid are refused, with or without --resume. Parts
    // of this grid are skipped with --resume; without it, a folder already
    // holding cases of this shard is refused (other shards' parts are fine:
    // shards of one grid share a folder).
    let mut hist_done = std::collections::HashSet::new();
    if hist_dir.exists() {
        hist_done = read_done_ids(&hist_dir, &plan.hash)?;
    }
    let done = read_done_ids(out, &plan.hash)?;
    let shard_cases: Vec<&crate::grid::Case> = plan
        .cases
        .iter()
        .filter(|c| c.index % opts.shard.count == opts.shard.index - 1)
        .collect();
    let already = shard_cases.iter().filter(|c| done.contains(&c.id)).count();
    if already > 0 && !opts.resume {
        return Err(SweepError::Resume {
            path: out.display().to_string(),
            message: format!(
                "holds results for {already} case(s) of this shard already; pass --resume to continue \
                 that run, or choose another --out"
            ),
        });
    }
    let todo: Vec<&crate::grid::Case> = shard_cases
        .iter()
        .copied()
        .filter(|c| !done.contains(&c.id))
        .collect();
    let mut summary = Summary {
        in_shard: shard_cases.len(),
        skipped: shard_cases.len() - todo.len(),
        ..Default::default()
    };

    let cols = main_columns(plan);
    let hist_cols = runner::history_columns(plan);
    let keep_hist = plan.grid.grid.histories && !plan.is_stability();
    let _ = ctrlc::set_handler(|| STOP.store(true, Ordering::SeqCst));
    STOP.store(false, Ordering::SeqCst);

    let bar = if opts.quiet || !std::io::stderr().is_terminal() {
        indicatif::ProgressBar::hidden()
    } else {
        let b = indicatif::ProgressBar::new(todo.len() as u64);
        if let Ok(style) =
            indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} cases  {msg}  ETA {eta}")
        {
            b.set_style(style);
        }
        b
    };
    let run_token = crate::grid::fnv1a(
        format!("{}-{:?}", std::process::id(), std::time::SystemTime::now()).as_bytes(),
    );
    let run_token = &run_token[..8];
    let mut seq = 0usize;
    let mut rows: Vec<Vec<Cell>> = Vec::new();
    let mut hist_rows: Vec<Vec<Cell>> = Vec::new();
    let mut last_flush = Instant::now();
    let mut flush = |rows: &mut Vec<Vec<Cell>>,
                     hist_rows: &mut Vec<Vec<Cell>>,
                     summary: &mut Summary|
     -> Result<(), SweepError> {
        if rows.is_empty() {
            return Ok(());
        }
        let name = format!(
            "part-{}of{}-{run_token}-{seq:05}.parquet",
            opts.shard.index, opts.shard.count
        );
        if keep_hist && !hist_rows.is_empty() {
            write_part(
                &hist_dir.join(&name),
                &hist_cols,
                hist_rows,
                &metadata(plan, opts, "histories"),
            )?;
        }
        let table = if plan.is_stability() {
            "stability"
        } else {
            "cases"
        };
        write_part(&out.join(&name), &cols, rows, &metadata(plan, opts, table))?;
        seq += 1;
        summary.parts += 1;
        rows.clear();
        hist_rows.clear();
        Ok(())
    };

    let threads = opts.threads.unwrap_or_else(|| {
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    });
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| SweepError::Usage(format!("cannot start {threads} threads: {e}")))?;
    // the reference signals of the cases to do (recomputed in every shard:
    // deterministic), in parallel
    let mut wanted: Vec<u32> = if plan.is_stability() {
        Vec::new()
    } else {
        todo.iter()
            .filter_map(|c| plan.reference_of.get(c.index).copied())
            .collect()
    };
    wanted.sort_unstable();
    wanted.dedup();
    let references: std::collections::HashMap<u32, Reference> = pool.install(|| {
        use rayon::prelude::*;
        wanted
            .par_iter()
            .filter_map(|&r| {
                let (_, h) =
                    flexlink_solver::simulate(&plan.resolve(&plan.cases[r as usize]).model);
                Reference::from_history(&h, &plan.compare).map(|rf| (r, rf))
            })
            .collect()
    });
    // a worker sends the case's whole row (built beside the run, off the
    // writing thread), its history rows and its status. The channel is
    // bounded: when cases finish faster than their rows are written (many
    // tiny cases), the workers wait for the writer instead of piling rows up
    // in memory (at most max(2 × flush_rows, 4 × threads) rows wait), so
    // memory does not grow with the number of cases.
    let flush_rows = plan.grid.grid.flush_rows;
    let (tx, rx) = mpsc::sync_channel::<(usize, Vec<Cell>, Vec<Vec<Cell>>, Status)>(
        (2 * flush_rows).max(4 * threads),
    );
    let result: Result<usize, SweepError> = std::thread::scope(|s| {
        // dropped when this closure returns, before the workers are joined:
        // a worker blocked on a full channel then sees it closed
        let rx = rx;
        let todo = &todo;
        let references = &references;
        let hist_cols = &hist_cols;
        let cols = &cols;
        s.spawn(move || {
            // Longest cases first, each worker taking the next one: the wall
            // time is then close to max(longest case, total / threads).
            let mut order: Vec<(f64, usize)> = todo
                .iter()
                .enumerate()
                .map(|(k, c)| (cost(plan, c), k))
                .collect();
            order.sort_by(|a, b| {
                b.0.partial_cmp(&a.0)
                    .unwrap_or(std::cmp::Ordering::Equal)
                    .then(a.1.cmp(&b.1))
            });
            let next = std::sync::atomic::AtomicUsize::new(0);
            let order = &order;
            let next = &next;
            pool.broadcast(|_| {
                let tx = tx.clone();
                loop {
                    let k = next.fetch_add(1, Ordering::SeqCst);
                    if k >= order.len() || STOP.load(Ordering::SeqCst) {
                        break;
                    }
                    let case = todo[order[k].1];
                    {
                        let res = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                            let resolved = &plan.resolve(case);
                            let (metrics, hist, status) = if let Some(st) = &plan.grid.stability {
                                let (r, s) = runner::run_stability(resolved, st);
                                (r, Vec::new(), s)
                            } else {
                                runner::run_case(
                                    resolved,
                                    &plan.compare,
                                    plan.reference_of
                                        .get(case.index)
                                        .and_then(|r| references.get(r)),
                                    keep_hist,
                                    hist_cols,
                                )
                            };
                            let row = full_row(plan, cols, case, Some(&resolved.scenario), metrics);
                            (row, hist, status)
                        }));
                        let (metrics, hist, status) = match res {
                            Ok(v) => v,
                            Err(p) => {
                                let msg = p
                                    .downcast_ref::<String>()
                                    .cloned()
                                    .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                                    .unwrap_or_else(|| "panic".into());
                                let row =
                                    full_row(plan, cols, case, None, failed_cells(plan, &msg));
                                (row, Vec::new(), Status::Failed)
                            }
                        };
                        let _ = tx.send((case.index, metrics, hist, status));
                    }
                }
            });
            drop(tx);
        });
        let mut received = 0usize;
        loop {
            let msg = match rx.recv_timeout(Duration::from_millis(500)) {
                Ok(m) => Some(m),
                Err(mpsc::RecvTimeoutError::Timeout) => None,
                Err(mpsc::RecvTimeoutError::Disconnected) => break,
            };
            if let Some((index, row, hist, status)) = msg {
                received += 1;
                debug_assert_eq!(row.len(), cols.len());
                rows.push(row);
                if !hist_done.contains(&plan.cases[index].id) {
                    hist_rows.extend(hist);
                }
                match status {
                    Status::Completed => summary.completed += 1,
                    Status::Unstable => summary.unstable += 1,
                    Status::NotConverged => summary.not_converged += 1,
                    Status::Failed => summary.failed += 1,
                }
                bar.inc(1);
                bar.set_message(format!(
                    "{} unstable, {} not converged, {} failed",
                    summary.unstable, summary.not_converged, summary.failed
                ));
            }
            // flush full buffers, and what is finished every 10 s even while a long case runs
            if rows.len() >= flush_rows
                || (!rows.is_empty() && last_flush.elapsed() > Duration::from_secs(10))
            {
                if let Err(e) = flush(&mut rows, &mut hist_rows, &mut summary) {
                    STOP.store(true, Ordering::SeqCst); // no new case starts
                    return Err(e);
                }
                last_flush = Instant::now();
            }
        }
        Ok(received)
    });
    let received = result?;
    flush(&mut rows, &mut hist_rows, &mut summary)?;
    bar.finish_and_clear();
    summary.interrupted = received < todo.len();
    Ok(summary)
}

/// Estimated cost of a case (RK4 steps × reduced DOF), for scheduling only.
fn cost(plan: &Plan, case: &crate::grid::Case) -> f64 {
    if !plan.is_stability() {
        return case.cost;
    }
    let r = plan.resolve(case);
    let m = &r.model;
    let steps = flexlink_solver::stability::predict(m)
        .map(|p| r.scenario.simulation.end_time / p.dt)
        .unwrap_or(0.0);
    steps * m.n_red() as f64
}

fn failed_cells(plan: &Plan, msg: &str) -> Vec<Cell> {
    if plan.is_stability() {
        let n = runner::stability_columns().len();
        let mut v: Vec<Cell> = runner::stability_columns()
            .iter()
            .map(|c| match c.kind {
                Kind::F64 => Cell::F64(None),
                Kind::I64 => Cell::I64(None),
                Kind::Bool => Cell::Bool(None),
                Kind::Str => Cell::Str(None),
            })
            .collect();
        v.truncate(n);
        return v;
    }
    runner::metric_columns()
        .iter()
        .map(|c| match (c.name.as_str(), c.kind) {
            ("outcome", _) => Cell::Str(Some("failed".into())),
            ("message", _) => Cell::Str(Some(msg.to_string())),
            (_, Kind::F64) => Cell::F64(None),
            (_, Kind::I64) => Cell::I64(None),
            (_, Kind::Bool) => Cell::Bool(None),
            (_, Kind::Str) => Cell::Str(None),
        })
        .collect()
}
