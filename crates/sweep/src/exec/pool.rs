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
    /// Runs per batch on SIMD lanes (1: every case alone).
    pub lanes: usize,
}

/// Runs every case of `work.todo` on `pool`, longest first, sending one
/// event per case taken. Returns when all workers are done.
pub fn run_all(pool: &rayon::ThreadPool, work: &Work<'_>, tx: SyncSender<Event>) {
    let mut order: Vec<(f64, usize)> = work
        .todo
        .iter()
        .enumerate()
        .map(|(k, c)| (c.cost, k))
        .collect();
    order.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
    let next = AtomicUsize::new(0);
    let take = || {
        let k = next.fetch_add(1, Ordering::SeqCst);
        let stop = work.cancel.is_cancelled() || work.halt.load(Ordering::SeqCst);
        (k < order.len() && !stop).then(|| work.todo[order[k].1])
    };
    pool.broadcast(|_| {
        while let Some(case) = take() {
            let events = if work.lanes > 1 {
                run_batch(work, case, &take)
            } else {
                vec![run_one(work, case)]
            };
            for event in events {
                if tx.send(event).is_err() {
                    return; // the writer is gone
                }
            }
        }
    });
}

/// Runs `case` and, when its model has a batch topology, up to `lanes − 1`
/// more cases taken next (`take`, longest first) with the same topology,
/// in one batch ([`flexlink_solver::batch`]); the cases taken with another
/// topology run alone after it. One event per case, in the order run.
fn run_batch<'c>(
    work: &Work<'_>,
    case: &'c Case,
    take: &dyn Fn() -> Option<&'c Case>,
) -> Vec<Event> {
    let plan = work.plan;
    let first = match caught(|| plan.resolve(case)) {
        Ok(r) => r,
        Err(_) => return vec![run_one(work, case)],
    };
    let Some(top) = flexlink_solver::batch::topology(&first.model) else {
        return vec![run_resolved(work, case, &first)];
    };
    let mut batch = vec![(case, first)];
    let mut others = Vec::new();
    while batch.len() < work.lanes {
        let Some(c) = take() else { break };
        match caught(|| plan.resolve(c)) {
            Ok(r) if flexlink_solver::batch::topology(&r.model).as_ref() == Some(&top) => {
                batch.push((c, r))
            }
            _ => others.push(c),
        }
    }
    let mut events = run_lanes(work, &batch);
    events.extend(others.into_iter().map(|c| run_one(work, c)));
    events
}

/// The cases `batch` (of one topology, resolved) in one batch of lanes;
/// if the batch panics, each case alone.
fn run_lanes(work: &Work<'_>, batch: &[(&Case, crate::grid::Resolved)]) -> Vec<Event> {
    let plan = work.plan;
    let t = std::time::Instant::now();
    let models: Vec<&flexlink_solver::Model> = batch.iter().map(|(_, r)| &r.model).collect();
    let ran = match caught(|| {
        flexlink_solver::batch::simulate_batch_of(&models, work.lanes, work.cancel)
    }) {
        Ok(ran) => ran,
        Err(_) => {
            return batch
                .iter()
                .map(|(c, r)| run_resolved(work, c, r))
                .collect()
        }
    };
    let share = t.elapsed().as_secs_f64() / batch.len() as f64;
    batch
        .iter()
        .zip(ran)
        .map(|((case, resolved), (outcome, h))| {
            let reference = plan
                .reference_of
                .get(case.index)
                .and_then(|r| work.references.get(r));
            let result = caught(|| {
                runner::case_result(
                    resolved,
                    &plan.compare,
                    reference,
                    work.keep_hist,
                    work.hist_cols,
                    (outcome, h, share),
                )
            });
            finished(work, case, Some(&resolved.scenario), result)
        })
        .collect()
}

/// The event of a case whose run gave `result`: its row, abandoned
/// (cancelled), or a `failed` row with the panic's message.
fn finished(
    work: &Work<'_>,
    case: &Case,
    scenario: Option<&flexlink_solver::Scenario>,
    result: Result<Option<runner::CaseResult>, String>,
) -> Event {
    match result {
        Ok(Some((metrics, history, status))) => Event::Finished {
            index: case.index,
            row: full_row(work.plan, work.cols, case, scenario, metrics),
            history,
            status,
        },
        Ok(None) => Event::Abandoned { index: case.index },
        Err(msg) => failed_event(work.plan, work.cols, case, &msg),
    }
}

/// [`run_one`] for a case already resolved (an ordinary grid's case).
fn run_resolved(work: &Work<'_>, case: &Case, resolved: &crate::grid::Resolved) -> Event {
    let plan = work.plan;
    let result = caught(|| {
        runner::run_case(
            resolved,
            &plan.compare,
            plan.reference_of
                .get(case.index)
                .and_then(|r| work.references.get(r)),
            work.keep_hist,
            work.hist_cols,
            work.cancel,
        )
    });
    finished(work, case, Some(&resolved.scenario), result)
}

/// Runs one case of an ordinary grid; a panic becomes a `failed` row with
/// its message.
fn run_one(work: &Work<'_>, case: &Case) -> Event {
    match caught(|| work.plan.resolve(case)) {
        Ok(resolved) => run_resolved(work, case, &resolved),
        Err(msg) => failed_event(work.plan, work.cols, case, &msg),
    }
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

/// Runs the cells of a stability grid with their verification runs on
/// batch lanes ([`flexlink_solver::batch`]): every cell is predicted, the
/// two verification runs of all cells are grouped by topology into batches
/// of up to `lanes` runs (runs of other topologies, and all of them with
/// `lanes` = 1, run alone), the batches run longest first, and each cell
/// then finishes its search (bisection runs, if any, alone) and sends its
/// row. The rows are those of [`runner::run_stability`], value for value
/// (each run's result is bit-identical on any lane), but for `wall_time`.
pub fn run_stability_all(
    pool: &rayon::ThreadPool,
    work: &Work<'_>,
    tx: SyncSender<Event>,
    lanes: usize,
) {
    let plan = work.plan;
    let Some(st) = &plan.grid.stability else {
        return;
    };
    let stop = || work.cancel.is_cancelled() || work.halt.load(Ordering::SeqCst);
    let send = |e: Event| drop(tx.send(e));
    // 1. predictions
    let started = longest_first(
        pool,
        work.todo.len(),
        |k| work.todo[k].cost,
        |k| {
            caught(|| {
                let resolved = plan.resolve(work.todo[k]);
                let start = runner::start_stability(&resolved, st);
                (resolved, start)
            })
        },
        &stop,
    );
    let mut searches = Vec::new();
    for (k, s) in started.into_iter().enumerate() {
        let case = work.todo[k];
        match s {
            None => send(Event::Abandoned { index: case.index }),
            Some(Err(msg)) => send(failed_event(plan, work.cols, case, &msg)),
            Some(Ok((resolved, runner::CellStart::Done(cells, status)))) => send(Event::Finished {
                index: case.index,
                row: full_row(plan, work.cols, case, Some(&resolved.scenario), cells),
                history: Vec::new(),
                status,
            }),
            Some(Ok((resolved, runner::CellStart::Search(search)))) => {
                searches.push((k, resolved, search))
            }
        }
    }
    // 2. the verification runs, in batches of one topology
    // (cell, which verification run, model at its step)
    let runs: Vec<(usize, usize, flexlink_solver::Model)> = searches
        .iter()
        .enumerate()
        .flat_map(|(s, (_, resolved, search))| {
            let steps = search.verification_steps(st).into_iter().enumerate();
            steps.map(move |(j, dt)| (s, j, runner::at_step(&resolved.model, dt)))
        })
        .collect();
    let batches = batches_of(&runs, lanes, pool.current_num_threads());
    let results = longest_first(
        pool,
        batches.len(),
        |b| {
            // a refilled batch lasts about its runs' total over its lanes,
            // and at least its longest run
            let costs = batches[b].iter().map(|&r| run_cost(&runs[r].2));
            let (sum, max) = costs.fold((0.0, 0.0f64), |(s, m), c| (s + c, m.max(c)));
            max.max(sum / lanes as f64)
        },
        |b| {
            caught(|| {
                let t = std::time::Instant::now();
                let models: Vec<&flexlink_solver::Model> =
                    batches[b].iter().map(|&r| &runs[r].2).collect();
                let out = flexlink_solver::batch::simulate_batch_of(&models, lanes, work.cancel);
                let share = t.elapsed().as_secs_f64() / models.len() as f64;
                let found: Vec<_> = models
                    .iter()
                    .zip(&out)
                    .map(|(m, (o, h))| runner::bounded_result(m, o, h))
                    .collect();
                (found, share)
            })
        },
        &stop,
    );
    // each cell's results in its runs' order, the time of its share, and a
    // panic's message if a batch of its runs panicked
    type First = (Vec<Option<Option<f64>>>, f64, Option<String>);
    let mut first: Vec<First> = (0..searches.len())
        .map(|_| (Vec::new(), 0.0, None))
        .collect();
    // (run, its result, its share of its batch's time, a panic's message)
    type Found = (usize, Option<Option<f64>>, f64, Option<String>);
    let mut found: Vec<Found> = Vec::new();
    for (b, res) in batches.iter().zip(results) {
        for (slot, &r) in b.iter().enumerate() {
            found.push(match &res {
                Some(Ok((f, share))) => (r, f[slot], *share, None),
                Some(Err(msg)) => (r, None, 0.0, Some(msg.clone())),
                None => (r, None, 0.0, None),
            });
        }
    }
    found.sort_by_key(|f| f.0);
    for (r, f, share, panic) in found {
        let c = &mut first[runs[r].0];
        c.0.push(f);
        c.1 += share;
        c.2 = c.2.take().or(panic);
    }
    // 3. the rest of each search (longest verification first), and its row
    let costs: Vec<f64> = first.iter().map(|f| f.1).collect();
    let cells: Vec<std::sync::Mutex<Option<_>>> = searches
        .into_iter()
        .zip(first)
        .map(|c| std::sync::Mutex::new(Some(c)))
        .collect();
    longest_first(
        pool,
        cells.len(),
        |i| costs[i],
        |i| {
            let Some(((k, resolved, search), (first, secs, panic))) =
                cells[i].lock().ok().and_then(|mut c| c.take())
            else {
                return;
            };
            let case = work.todo[k];
            if let Some(msg) = panic {
                return send(failed_event(plan, work.cols, case, &msg));
            }
            let done = caught(|| {
                let first = first.into_iter().collect::<Option<Vec<_>>>()?;
                runner::finish_stability(&resolved, st, search, &first, secs, work.cancel)
            });
            send(match done {
                Ok(Some((cells, status))) => Event::Finished {
                    index: case.index,
                    row: full_row(plan, work.cols, case, Some(&resolved.scenario), cells),
                    history: Vec::new(),
                    status,
                },
                Ok(None) => Event::Abandoned { index: case.index },
                Err(msg) => failed_event(plan, work.cols, case, &msg),
            });
        },
        &|| false,
    );
}

/// `f()`, or a panic's message.
fn caught<T>(f: impl FnOnce() -> T) -> Result<T, String> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)).map_err(|p| {
        p.downcast_ref::<String>()
            .cloned()
            .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
            .unwrap_or_else(|| "panic".into())
    })
}

/// The `failed` row of `case` with message `msg`.
fn failed_event(plan: &Plan, cols: &[Column], case: &Case, msg: &str) -> Event {
    Event::Finished {
        index: case.index,
        row: full_row(plan, cols, case, None, failed_cells(plan, msg)),
        history: Vec::new(),
        status: Status::Failed,
    }
}

/// RK4 steps × reduced coordinates of a run of `m`, for scheduling.
fn run_cost(m: &flexlink_solver::Model) -> f64 {
    m.settings.n_steps as f64 * m.n_red() as f64
}

/// The runs `runs` (cell, verification run, model) grouped into batches of
/// one batch topology and one side of the prediction (the runs above it
/// mostly blow up early), the costliest together; runs without a topology
/// alone. A batch keeps `lanes` runs in lockstep and refills a lane when its
/// run ends ([`flexlink_solver::batch::simulate_lanes`]), so a group of many
/// runs makes batches of more runs than lanes: about two per thread, of at
/// least `lanes` runs, consecutive in cost.
/// A batch step costs about `lanes / 2.5` times a run's step, for `lanes`
/// times the work, so a run that alone costs more than a
/// `lanes × threads`-th of all runs would set the wall time in a batch: it
/// runs alone, on the scalar path, while the others share lanes.
fn batches_of(
    runs: &[(usize, usize, flexlink_solver::Model)],
    lanes: usize,
    threads: usize,
) -> Vec<Vec<usize>> {
    let threads = threads.max(1);
    let total: f64 = runs.iter().map(|(_, _, m)| run_cost(m)).sum();
    let long = total / (lanes * threads) as f64;
    let mut groups: Vec<((flexlink_solver::batch::Topology, usize), Vec<usize>)> = Vec::new();
    let mut out = Vec::new();
    for (r, (_, j, m)) in runs.iter().enumerate() {
        let alone = lanes == 1 || run_cost(m) > long;
        match flexlink_solver::batch::topology(m)
            .filter(|_| !alone)
            .map(|t| (t, *j))
        {
            None => out.push(vec![r]),
            Some(t) => match groups.iter_mut().find(|(g, _)| *g == t) {
                Some((_, v)) => v.push(r),
                None => groups.push((t, vec![r])),
            },
        }
    }
    for (_, mut v) in groups {
        v.sort_by(|&a, &b| {
            run_cost(&runs[b].2)
                .total_cmp(&run_cost(&runs[a].2))
                .then(a.cmp(&b))
        });
        let size = v.len().div_ceil(2 * threads).max(lanes);
        out.extend(v.chunks(size).map(|c| c.to_vec()));
    }
    out
}

/// `job(k)` for k in 0..n on `pool`'s threads, costliest first (`cost(k)`),
/// each thread taking the next; `None` for the jobs not started once
/// `stop()` holds.
fn longest_first<T: Send>(
    pool: &rayon::ThreadPool,
    n: usize,
    cost: impl Fn(usize) -> f64 + Sync,
    job: impl Fn(usize) -> T + Sync,
    stop: &(dyn Fn() -> bool + Sync),
) -> Vec<Option<T>> {
    let mut order: Vec<(f64, usize)> = (0..n).map(|k| (cost(k), k)).collect();
    order.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
    let out: Vec<std::sync::Mutex<Option<T>>> =
        (0..n).map(|_| std::sync::Mutex::new(None)).collect();
    let next = AtomicUsize::new(0);
    pool.broadcast(|_| loop {
        let i = next.fetch_add(1, Ordering::SeqCst);
        if i >= order.len() || stop() {
            break;
        }
        let k = order[i].1;
        let v = job(k);
        if let Ok(mut slot) = out[k].lock() {
            *slot = Some(v);
        }
    });
    out.into_iter()
        .map(|m| m.into_inner().ok().flatten())
        .collect()
}
