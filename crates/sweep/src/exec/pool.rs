//! The workers: a rayon pool of `--threads` threads, one case per thread at
//! a time (faer sequential inside), longest predicted cases first, each
//! worker taking the next one. Workers report to the writing thread through
//! a bounded channel of [`Event`]s, so that when cases finish faster than
//! their rows are written (many tiny cases) the workers wait instead of
//! piling rows up in memory.

use super::rows::{failed_cells, full_row};
use crate::grid::{Case, Plan};
use crate::output::table::{Cell, Column};
use crate::runner::{self, Reference, Status};
use flexlink_solver::Cancel;
use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc::SyncSender;

/// What a worker reports.
#[derive(Debug)]
pub enum Event {
    /// A case ran: its whole main-table row (built beside the run, off the
    /// writing thread), its history rows and its status.
    Finished {
        /// The case's index in the grid.
        index: usize,
        /// Its main-table row.
        row: Vec<Cell>,
        /// Its history rows (empty unless the grid keeps histories).
        history: Vec<Vec<Cell>>,
        /// How it ended.
        status: Status,
    },
    /// A case was abandoned because the run was cancelled: it has no row,
    /// and `--resume` runs it again.
    Abandoned {
        /// The case's index in the grid.
        index: usize,
    },
}

/// What the workers share.
pub struct Work<'a> {
    /// The grid.
    pub plan: &'a Plan,
    /// The cases to run.
    pub todo: &'a [&'a Case],
    /// Reference signals by reference case index.
    pub references: &'a HashMap<u32, Reference>,
    /// Main-table columns.
    pub cols: &'a [Column],
    /// History columns (when histories are kept).
    pub hist_cols: &'a [Column],
    /// Whether histories are kept.
    pub keep_hist: bool,
    /// Set by a signal: running cases are abandoned, no new one starts.
    pub cancel: &'a Cancel,
    /// Set by the writer when it fails: no new case starts.
    pub halt: &'a AtomicBool,
}

/// Runs every case of `work.todo` on `pool`, longest first, sending one
/// event per case taken. Returns when all workers are done.
pub fn run_all(pool: &rayon::ThreadPool, work: &Work<'_>, tx: SyncSender<Event>) {
    let mut order: Vec<(f64, usize)> = work
        .todo
        .iter()
        .enumerate()
        .map(|(k, c)| (cost(work.plan, c), k))
        .collect();
    order.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
    let next = AtomicUsize::new(0);
    pool.broadcast(|_| loop {
        let k = next.fetch_add(1, Ordering::SeqCst);
        if k >= order.len() || work.cancel.is_cancelled() || work.halt.load(Ordering::SeqCst) {
            break;
        }
        let event = run_one(work, work.todo[order[k].1]);
        if tx.send(event).is_err() {
            break; // the writer is gone
        }
    });
}

/// Runs one case; a panic becomes a `failed` row with its message.
fn run_one(work: &Work<'_>, case: &Case) -> Event {
    let plan = work.plan;
    let res = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        let resolved = &plan.resolve(case);
        let ran = match &plan.grid.stability {
            Some(st) => {
                runner::run_stability(resolved, st, work.cancel).map(|(r, s)| (r, Vec::new(), s))
            }
            None => runner::run_case(
                resolved,
                &plan.compare,
                plan.reference_of
                    .get(case.index)
                    .and_then(|r| work.references.get(r)),
                work.keep_hist,
                work.hist_cols,
                work.cancel,
            ),
        };
        ran.map(|(metrics, history, status)| {
            let row = full_row(plan, work.cols, case, Some(&resolved.scenario), metrics);
            (row, history, status)
        })
    }));
    match res {
        Ok(Some((row, history, status))) => Event::Finished {
            index: case.index,
            row,
            history,
            status,
        },
        Ok(None) => Event::Abandoned { index: case.index },
        Err(p) => {
            let msg = p
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_else(|| "panic".into());
            Event::Finished {
                index: case.index,
                row: full_row(plan, work.cols, case, None, failed_cells(plan, &msg)),
                history: Vec::new(),
                status: Status::Failed,
            }
        }
    }
}

/// Estimated cost of a case (RK4 steps × reduced DOF), for scheduling only.
fn cost(plan: &Plan, case: &Case) -> f64 {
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

/// The reference signals of the cases in `todo` (recomputed in every shard:
/// deterministic), in parallel on `pool`.
pub fn references(
    pool: &rayon::ThreadPool,
    plan: &Plan,
    todo: &[&Case],
    cancel: &Cancel,
) -> HashMap<u32, Reference> {
    if plan.is_stability() {
        return HashMap::new();
    }
    let mut wanted: Vec<u32> = todo
        .iter()
        .filter_map(|c| plan.reference_of.get(c.index).copied())
        .collect();
    wanted.sort_unstable();
    wanted.dedup();
    pool.install(|| {
        use rayon::prelude::*;
        wanted
            .par_iter()
            .filter_map(|&r| {
                let model = &plan.resolve(&plan.cases[r as usize]).model;
                let (outcome, h) = flexlink_solver::simulate_until(model, cancel);
                if matches!(outcome, flexlink_solver::Outcome::Cancelled { .. }) {
                    return None;
                }
                Reference::from_history(&h, &plan.compare).map(|rf| (r, rf))
            })
            .collect()
    })
}
