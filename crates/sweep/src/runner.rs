//! Runner: what is computed for one case — a simulation with its metrics,
//! or (in a stability grid) the search for the largest stable RK4 step —
//! and the rows it produces. Each function depends only on its case, so
//! results do not depend on the thread or shard that runs it.

use crate::grid::{Plan, Resolved, StabilitySection};
use crate::output::table::{Cell, Column, Kind};
use flexlink_paper::values as paper;
use flexlink_solver::scenario::{Profile, Support};
use flexlink_solver::{simulate_until, Cancel, History, Model, Outcome};
use std::time::Instant;
use toml::Value;

/// Status of a finished case, for the progress display.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Status {
    /// Ran to the end (or, for a stability cell, searched).
    Completed,
    /// Blew up.
    Unstable,
    /// An implicit step's Newton iteration failed.
    NotConverged,
    /// Failed (solver error or panic).
    Failed,
}

/// Rows produced by one case.
#[derive(Clone, Debug)]
pub struct CaseRows {
    /// Position of the case in the grid.
    pub index: usize,
    /// Row of the main table.
    pub row: Vec<Cell>,
    /// Rows of the history table (empty unless requested).
    pub history: Vec<Vec<Cell>>,
    /// Status.
    pub status: Status,
}

/// A reference signal: sample times and values.
#[derive(Clone, Debug)]
pub struct Reference {
    /// Times (s).
    pub t: Vec<f64>,
    /// Values.
    pub v: Vec<f64>,
}

impl Reference {
    /// The compared signal of a history.
    pub fn from_history(h: &History, signal: &str) -> Option<Reference> {
        Some(Reference {
            t: h.t.clone(),
            v: h.column(signal)?.to_vec(),
        })
    }

    /// Linear interpolation, held constant outside.
    pub fn at(&self, t: f64) -> f64 {
        let n = self.t.len();
        if n == 0 {
            return f64::NAN;
        }
        if t <= self.t[0] {
            return self.v[0];
        }
        if t >= self.t[n - 1] {
            return self.v[n - 1];
        }
        let k = self.t.partition_point(|&x| x <= t);
        let (ta, tb) = (self.t[k - 1], self.t[k]);
        self.v[k - 1] + (self.v[k] - self.v[k - 1]) * (t - ta) / (tb - ta)
    }
}

/// Metric columns of the cases table, declared once (after `case_id`,
/// `case_index`, the grid parameters and the resolved scenario).
pub fn metric_columns() -> Vec<Column> {
    use Kind::*;
    vec![
        Column::new("outcome", Str, "", "completed | unstable | not_converged | failed"),
        Column::new("blowup_time", F64, "s", "time at which an unstable run was stopped (the end of the failed step for not_converged)"),
        Column::new("message", Str, "", "why a run blew up, did not converge or failed"),
        Column::new("steps", I64, "1", "time steps taken"),
        Column::new("wall_time", F64, "s", "wall-clock time of the run (a batch's time shared equally by its runs)"),
        Column::new("tip_deflection_max", F64, "m", "largest |tip deflection| of the last link"),
        Column::new("tip_deflection_final", F64, "m", "tip deflection of the last link at the end"),
        Column::new("static_tip_deflection", F64, "m", "linear static tip deflection under the final loads (clamped base, constant/step/ramp loads)"),
        Column::new("final_minus_static", F64, "m", "tip_deflection_final − static_tip_deflection"),
        Column::new("energy_balance_error", F64, "J", "max |KE + U − W_ext + W_diss − W_M| over the samples"),
        Column::new("energy_balance_relative", F64, "1", "energy_balance_error / max(KE + U)"),
        Column::new("neglected_inertia_work", F64, "J", "final work of the inertia terms the mass approximation neglects"),
        Column::new("reference_diff_max", F64, "", "max |signal − reference signal| over the history (unit of the compared signal)"),
        Column::new("reference_diff_rms", F64, "", "RMS of signal − reference signal over the history"),
        Column::new("numerical_dissipation", F64, "J", "final energy removed by the integrator itself (the energy balance's residual)"),
        Column::new("newton_iterations", I64, "1", "Newton iterations of all steps (0 for RK4)"),
        Column::new("factorizations", I64, "1", "iteration matrices built and factored (0 for RK4)"),
    ]
}

/// Columns of a stability table (after `case_id`, `case_index` and the grid
/// parameters), declared once.
pub fn stability_columns() -> Vec<Column> {
    use Kind::*;
    vec![
        Column::new(
            "end_time",
            F64,
            "s",
            "simulated time of every verification run",
        ),
        Column::new(
            "tip_signal",
            Str,
            "",
            "the signal tip_deflection_max is of: the last link's tip deflection",
        ),
        Column::new(
            "dt_predicted",
            F64,
            "s",
            "largest h with |R(h·λ)| ≤ 1 for every eigenvalue λ of the linearized system",
        ),
        Column::new(
            "limiting_eigenvalue_re",
            F64,
            "1/s",
            "real part of the eigenvalue that sets dt_predicted",
        ),
        Column::new(
            "limiting_eigenvalue_im",
            F64,
            "1/s",
            "imaginary part of that eigenvalue",
        ),
        Column::new("spectral_radius", F64, "1/s", "largest |λ|"),
        Column::new(
            "dt_stable",
            F64,
            "s",
            "largest step verified bounded over the full time (null: not verified)",
        ),
        Column::new(
            "dt_unstable",
            F64,
            "s",
            "smallest step verified to blow up (null: not verified)",
        ),
        Column::new(
            "tip_deflection_max",
            F64,
            "m",
            "largest |tip_signal| of the bounded run at dt_stable (null: none bounded)",
        ),
        Column::new("runs", I64, "1", "simulation runs of the search"),
        Column::new(
            "verified",
            Bool,
            "",
            "false when verification would exceed stability.max_verify_steps",
        ),
        Column::new(
            "dt_paper",
            F64,
            "s",
            "Table III of the paper (null where it has no value)",
        ),
        Column::new(
            "ratio_to_paper",
            F64,
            "1",
            "dt_stable / dt_paper (dt_predicted / dt_paper when not verified)",
        ),
        Column::new(
            "wall_time",
            F64,
            "s",
            "wall-clock time of the cell's computations (a batch's time shared equally by its runs)",
        ),
        Column::new("note", Str, "", "why a cell is not verified, if it is not"),
    ]
}

/// Columns of the long-form history table.
pub fn history_columns(plan: &Plan) -> Vec<Column> {
    let mut cols = vec![
        Column::new("case_id", Kind::Str, "", "case id"),
        Column::new("t", Kind::F64, "s", "time"),
    ];
    for (name, unit) in &plan.signals {
        if !name.starts_with("node") && !cols.iter().any(|k| &k.name == name) {
            cols.push(Column::new(name, Kind::F64, unit, "sampled signal"));
        }
    }
    cols
}

/// Kind of a parameter column from its values across cases.
pub fn value_kind<'a>(values: impl Iterator<Item = &'a Value>) -> Kind {
    combine_kinds(values.map(|v| match v {
        Value::Integer(_) => Kind::I64,
        Value::Float(_) => Kind::F64,
        Value::Boolean(_) => Kind::Bool,
        _ => Kind::Str,
    }))
}

/// The column kind that holds values of all these kinds (integers and
/// floats together are floats; anything else mixed is text).
pub fn combine_kinds(kinds: impl Iterator<Item = Kind>) -> Kind {
    let mut kind = None;
    for k in kinds {
        kind = Some(match (kind, k) {
            (None, k) => k,
            (Some(a), b) if a == b => a,
            (Some(Kind::I64), Kind::F64) | (Some(Kind::F64), Kind::I64) => Kind::F64,
            _ => Kind::Str,
        });
    }
    kind.unwrap_or(Kind::Str)
}

/// A cell of the given kind from a TOML value.
pub fn cell(kind: Kind, v: Option<&Value>) -> Cell {
    match kind {
        Kind::F64 => Cell::F64(v.and_then(|v| v.as_float().or(v.as_integer().map(|i| i as f64)))),
        Kind::I64 => Cell::I64(v.and_then(Value::as_integer)),
        Kind::Bool => Cell::Bool(v.and_then(Value::as_bool)),
        Kind::Str => Cell::Str(v.map(|v| {
            v.as_str()
                .map(str::to_string)
                .unwrap_or_else(|| v.to_string())
        })),
    }
}

/// Scalar leaves of a resolved scenario as `(column name, value)`:
/// `simulation_time_step`, `link1_ea`, `load1_profile_kind`, …
pub fn flatten(scenario: &flexlink_solver::Scenario) -> Vec<(String, Value)> {
    let mut out = Vec::new();
    if let Ok(v) = Value::try_from(scenario) {
        walk(&v, "", &mut out);
    }
    out
}

fn walk(v: &Value, prefix: &str, out: &mut Vec<(String, Value)>) {
    match v {
        Value::Table(t) => {
            for (k, x) in t {
                let p = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}_{k}")
                };
                walk(x, &p, out);
            }
        }
        Value::Array(a) if a.iter().all(|x| x.is_table()) => {
            for (i, x) in a.iter().enumerate() {
                walk(x, &format!("{prefix}{}", i + 1), out);
            }
        }
        Value::Array(_) => {}
        scalar => out.push((prefix.to_string(), scalar.clone())),
    }
}

/// Last link's tip deflection signal name.
fn tip_signal(model: &Model) -> String {
    format!("link{}_tip_deflection", model.mesh.links.len())
}

/// Linear static tip deflection under the loads at the end time, when that
/// is meaningful (clamped base; loads constant, step or ramp).
fn static_tip(model: &Model) -> Option<f64> {
    if model.scenario.base.support != Support::Clamped || !model.reduction.driven.is_empty() {
        return None;
    }
    if model
        .loads
        .iter()
        .any(|l| matches!(l.profile, Profile::Table { .. }))
        || model.loads.is_empty()
    {
        return None;
    }
    let t_end = model.settings.n_steps as f64 * model.settings.dt;
    let q = flexlink_solver::statics::linear_static(model, t_end).ok()?;
    let mut x = vec![0.0; model.mesh.n_full()];
    model.reduction.expand(&q, &mut x);
    Some(flexlink_solver::observe::tip_deflection(
        model,
        model.mesh.links.len() - 1,
        &x,
    ))
}

/// The metric cells of a finished case, its history rows and its status.
pub type CaseResult = (Vec<Cell>, Vec<Vec<Cell>>, Status);

/// Runs one case of a simulation grid: the metric cells (in
/// [`metric_columns`] order) and the history rows if requested; `None` when
/// `cancel` stopped it (the case has no result).
pub fn run_case(
    case: &Resolved,
    compare: &str,
    reference: Option<&Reference>,
    keep_history: bool,
    hist_cols: &[Column],
    cancel: &Cancel,
) -> Option<CaseResult> {
    let start = Instant::now();
    let (outcome, h) = simulate_until(&case.model, cancel);
    let wall = start.elapsed().as_secs_f64();
    case_result(
        case,
        compare,
        reference,
        keep_history,
        hist_cols,
        (outcome, h, wall),
    )
}

/// [`run_case`]'s metrics, history rows and status from its run `ran`:
/// outcome, history and wall time (s; a batch's time shared by its runs).
pub fn case_result(
    case: &Resolved,
    compare: &str,
    reference: Option<&Reference>,
    keep_history: bool,
    hist_cols: &[Column],
    ran: (Outcome, History, f64),
) -> Option<CaseResult> {
    let (outcome, h, wall) = ran;
    let tip = h.column(&tip_signal(&case.model)).unwrap_or(&[]);
    let col = |n: &str| h.column(n).unwrap_or(&[]);
    let (ke, u, w, d, wm) = (
        col("kinetic_energy"),
        col("strain_energy"),
        col("external_work"),
        col("dissipated_energy"),
        col("neglected_inertia_work"),
    );
    let mut bal: f64 = 0.0;
    let mut emax: f64 = 0.0;
    for k in 0..ke.len() {
        bal = bal.max((ke[k] + u[k] - w[k] + d[k] - wm[k]).abs());
        emax = emax.max(ke[k] + u[k]);
    }
    let stat = static_tip(&case.model);
    let fin = tip.last().copied();
    let (status, outcome_s, blowup, msg) = match &outcome {
        Outcome::Completed { .. } => (Status::Completed, "completed", None, None),
        Outcome::Unstable { t, reason, .. } => {
            (Status::Unstable, "unstable", Some(*t), Some(reason.clone()))
        }
        Outcome::NotConverged { t, reason, .. } => (
            Status::NotConverged,
            "not_converged",
            Some(*t),
            Some(reason.clone()),
        ),
        Outcome::Cancelled { .. } => return None,
    };
    let (rmax, rrms) = match (reference, h.column(compare)) {
        (Some(r), Some(sig)) if !sig.is_empty() => {
            let mut m: f64 = 0.0;
            let mut s2 = 0.0;
            for (t, v) in h.t.iter().zip(sig) {
                let dlt = v - r.at(*t);
                m = m.max(dlt.abs());
                s2 += dlt * dlt;
            }
            (Some(m), Some((s2 / sig.len() as f64).sqrt()))
        }
        _ => (None, None),
    };
    let row = vec![
        Cell::Str(Some(outcome_s.to_string())),
        Cell::F64(blowup),
        Cell::Str(msg),
        Cell::I64(Some(outcome.steps() as i64)),
        Cell::F64(Some(wall)),
        Cell::F64(Some(tip.iter().fold(0.0f64, |a, v| a.max(v.abs())))),
        Cell::F64(fin),
        Cell::F64(stat),
        Cell::F64(match (fin, stat) {
            (Some(f), Some(s)) => Some(f - s),
            _ => None,
        }),
        Cell::F64(Some(bal)),
        Cell::F64(Some(if emax > 0.0 { bal / emax } else { 0.0 })),
        Cell::F64(wm.last().copied()),
        Cell::F64(rmax),
        Cell::F64(rrms),
        Cell::F64(col("numerical_dissipation").last().copied()),
        Cell::I64(Some(h.stats.newton_iterations as i64)),
        Cell::I64(Some(h.stats.factorizations as i64)),
    ];
    let mut hist = Vec::new();
    if keep_history {
        for k in 0..h.t.len() {
            let mut r = vec![Cell::Str(Some(case.id.clone())), Cell::F64(Some(h.t[k]))];
            for c in &hist_cols[2..] {
                r.push(Cell::F64(h.column(&c.name).map(|s| s[k])));
            }
            hist.push(r);
        }
    }
    Some((row, hist, status))
}

/// Whether `model` run with step `dt` stays bounded over its end time, and
/// if it does the largest |tip deflection| of its last link at the samples
/// (`None`: cancelled before the end). A run blows up when a translational
/// coordinate leaves its start by more than the scenario's blow-up bound or
/// a value is not finite ([`flexlink_solver::simulate`]).
pub fn bounded(model: &Model, dt: f64, cancel: &Cancel) -> Option<Option<f64>> {
    let m = at_step(model, dt);
    let (outcome, h) = simulate_until(&m, cancel);
    bounded_result(&m, &outcome, &h)
}

/// `model` run at step `dt` over its end time, sampled at its scenario's
/// interval (as `Model::build` does).
pub fn at_step(model: &Model, dt: f64) -> Model {
    let mut m = model.clone();
    let sim = &m.scenario.simulation;
    let interval = sim.sample_interval.unwrap_or(sim.end_time / 500.0);
    m.settings.n_steps = ((sim.end_time / dt) - 1e-9).ceil().max(1.0) as u64;
    m.settings.sample_every = ((interval / dt).round() as u64).max(1);
    m.settings.dt = dt;
    m
}

/// [`bounded`]'s answer from the run of `m` ([`at_step`]).
pub fn bounded_result(m: &Model, outcome: &Outcome, h: &History) -> Option<Option<f64>> {
    match outcome {
        Outcome::Completed { .. } => {
            // every model has its last link's tip signal; NaN if not
            let max = h.column(&tip_signal(m)).map_or(f64::NAN, |tip| {
                tip.iter().fold(0.0f64, |a, v| a.max(v.abs()))
            });
            Some(Some(max))
        }
        Outcome::Cancelled { .. } => None,
        Outcome::Unstable { .. } | Outcome::NotConverged { .. } => Some(None),
    }
}

/// The paper's Table III step for a scenario of its kind (one link, equal
/// rigid zones at both ends), if the table has its rigid ratio and mesh.
fn table3_value(sc: &flexlink_solver::Scenario) -> Option<f64> {
    let [link] = sc.link.as_slice() else {
        return None;
    };
    if (link.rigid_left - link.rigid_right).abs() >= 1e-12 {
        return None;
    }
    let ratio = link.rigid_left / link.length;
    paper::table3((ratio * 1e6).round() / 1e6, link.elements)
}

/// The bracket of a cell's search: runs so far, the largest step that
/// stayed bounded (with its largest tip deflection), the smallest that blew
/// up.
#[derive(Debug, Default)]
struct Bracket {
    runs: u32,
    lo: Option<f64>,
    hi: Option<f64>,
    tip_at_lo: Option<f64>,
}

impl Bracket {
    /// A run at `dt` that stayed bounded with largest tip deflection
    /// `Some(tip)`, or blew up (`None`).
    fn record(&mut self, dt: f64, r: Option<f64>) {
        self.runs += 1;
        match r {
            Some(tip) => {
                if self.lo.is_none_or(|l| dt > l) {
                    (self.lo, self.tip_at_lo) = (Some(dt), Some(tip));
                }
            }
            None => self.hi = Some(self.hi.map_or(dt, |u: f64| u.min(dt))),
        }
    }
}

/// A stability cell after its prediction, before its verification runs.
#[derive(Debug)]
pub struct CellSearch {
    /// Wall time spent on the cell so far (s).
    spent: f64,
    /// Table III's step, when the grid compares with it (s).
    paper: Option<f64>,
    /// The predicted limit and its eigenvalue.
    pred: flexlink_solver::stability::Prediction,
    /// Whether the verification runs fit in `max_verify_steps`.
    attempt: bool,
}

/// What [`start_stability`] found.
#[derive(Debug)]
pub enum CellStart {
    /// The prediction failed: the cell's row.
    Done(Vec<Cell>, Status),
    /// The search goes on with the verification runs.
    Search(CellSearch),
}

impl CellSearch {
    /// The steps of the two verification runs, at (1 ∓ ε) times the
    /// predicted step (none when they would exceed `max_verify_steps`).
    pub fn verification_steps(&self, cfg: &StabilitySection) -> Vec<f64> {
        let h = self.pred.dt;
        if self.attempt {
            vec![(1.0 - cfg.epsilon) * h, (1.0 + cfg.epsilon) * h]
        } else {
            Vec::new()
        }
    }
}

/// Predicts one stability cell's step limit: its row when the prediction
/// fails, else the search to continue.
pub fn start_stability(case: &Resolved, cfg: &StabilitySection) -> CellStart {
    let start = Instant::now();
    let m = &case.model;
    let end = case.scenario.simulation.end_time;
    let paper = match cfg.paper.as_deref() {
        Some("table3") => table3_value(&case.scenario),
        _ => None,
    };
    let pred = match flexlink_solver::stability::predict(m) {
        Ok(p) => p,
        Err(_) => {
            let row = vec![
                Cell::F64(Some(end)),
                Cell::Str(Some(tip_signal(m))),
                Cell::F64(None),
                Cell::F64(None),
                Cell::F64(None),
                Cell::F64(None),
                Cell::F64(None),
                Cell::F64(None),
                Cell::F64(None),
                Cell::I64(Some(0)),
                Cell::Bool(Some(false)),
                Cell::F64(paper),
                Cell::F64(None),
                Cell::F64(Some(start.elapsed().as_secs_f64())),
                Cell::Str(Some("prediction failed".into())),
            ];
            return CellStart::Done(row, Status::Failed);
        }
    };
    let h = pred.dt;
    let attempt = h.is_finite() && h > 0.0 && end / h <= cfg.max_verify_steps;
    CellStart::Search(CellSearch {
        spent: start.elapsed().as_secs_f64(),
        paper,
        pred,
        attempt,
    })
}

/// Searches one stability cell: cells in [`stability_columns`] order;
/// `None` when `cancel` stopped it. The verification runs one after the
/// other; `sweep run` runs those of many cells on batch lanes
/// ([`start_stability`], [`finish_stability`]), with the same results.
pub fn run_stability(
    case: &Resolved,
    cfg: &StabilitySection,
    cancel: &Cancel,
) -> Option<(Vec<Cell>, Status)> {
    match start_stability(case, cfg) {
        CellStart::Done(row, status) => Some((row, status)),
        CellStart::Search(search) => {
            let start = Instant::now();
            let first = search
                .verification_steps(cfg)
                .iter()
                .map(|&dt| bounded(&case.model, dt, cancel))
                .collect::<Option<Vec<_>>>()?;
            let spent = start.elapsed().as_secs_f64();
            finish_stability(case, cfg, search, &first, spent, cancel)
        }
    }
}

/// The rest of a cell's search after its verification runs, whose results
/// ([`bounded`], in [`CellSearch::verification_steps`] order) are `first`
/// and whose wall time was `first_secs` (s): the bisection runs when the
/// verification did not bracket the prediction, then the row.
pub fn finish_stability(
    case: &Resolved,
    cfg: &StabilitySection,
    search: CellSearch,
    first: &[Option<f64>],
    first_secs: f64,
    cancel: &Cancel,
) -> Option<(Vec<Cell>, Status)> {
    let start = Instant::now();
    let m = &case.model;
    let end = case.scenario.simulation.end_time;
    let steps = search.verification_steps(cfg);
    let (spent, paper, pred, attempt) = (search.spent, search.paper, search.pred, search.attempt);
    let signal = Cell::Str(Some(tip_signal(m)));
    let h = pred.dt;
    let mut b = Bracket::default();
    let mut note = if attempt {
        String::new()
    } else {
        "predicted only: verification exceeds max_verify_steps".to_string()
    };
    if attempt {
        for (&dt, &r) in steps.iter().zip(first) {
            b.record(dt, r);
        }
        let both_as_predicted =
            b.lo == Some((1.0 - cfg.epsilon) * h) && b.hi == Some((1.0 + cfg.epsilon) * h);
        if !both_as_predicted {
            while b.runs < cfg.max_runs {
                let cand = match (b.lo, b.hi) {
                    (Some(l), Some(u)) if u > l => {
                        if u / l - 1.0 <= cfg.rel_width {
                            break;
                        }
                        (l * u).sqrt()
                    }
                    (Some(l), None) => l * 1.25,
                    (None, Some(u)) => u * 0.8,
                    (Some(l), Some(u)) => {
                        note =
                            format!("non-monotone: bounded at {l:.4e} s but blew up at {u:.4e} s");
                        break;
                    }
                    (None, None) => break,
                };
                if end / cand > cfg.max_verify_steps {
                    break;
                }
                b.record(cand, bounded(m, cand, cancel)?);
            }
        }
    }
    // verified only with a proper bracket, as narrow as asked (or as the
    // two verification runs at (1 ∓ ε)·h make it)
    let width = cfg.rel_width.max(2.0 * cfg.epsilon / (1.0 - cfg.epsilon)) * (1.0 + 1e-9);
    let (lo, hi, tip_at_lo, runs) = (b.lo, b.hi, b.tip_at_lo, b.runs);
    let verified = match (lo, hi) {
        (Some(l), Some(u)) => u > l && u / l - 1.0 <= width,
        _ => false,
    };
    if attempt && !verified && note.is_empty() {
        note = format!("no bracket within {} runs", cfg.max_runs);
    }
    if pred.unstable_eigenvalues > 0 {
        note = format!(
            "{} eigenvalue(s) with a positive real part; {note}",
            pred.unstable_eigenvalues
        );
    }
    let ratio_paper = paper.and_then(|p| {
        if verified {
            lo.map(|l| l / p)
        } else {
            Some(h / p)
        }
    });
    let row = vec![
        Cell::F64(Some(end)),
        signal,
        Cell::F64(Some(h)),
        Cell::F64(Some(pred.limiting_eigenvalue.0)),
        Cell::F64(Some(pred.limiting_eigenvalue.1)),
        Cell::F64(Some(pred.spectral_radius)),
        Cell::F64(lo),
        Cell::F64(hi),
        Cell::F64(tip_at_lo),
        Cell::I64(Some(runs as i64)),
        Cell::Bool(Some(verified)),
        Cell::F64(paper),
        Cell::F64(ratio_paper),
        Cell::F64(Some(spent + first_secs + start.elapsed().as_secs_f64())),
        Cell::Str(Some(note)),
    ];
    Some((row, Status::Completed))
}
