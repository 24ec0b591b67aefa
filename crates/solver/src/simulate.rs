//! The run: a [`Run`] advances a [`SecondOrderSystem`](crate::system::SecondOrderSystem) with an
//! [`Integrator`] from the model's initial state to its end time, samples the
//! observables, watches for blow-up and returns an [`Outcome`] with the
//! sampled [`History`]. A run is generic over the system and the integrator;
//! [`with_run`] picks the pair a model's scenario asks for once, so every
//! step is monomorphic.
//!
//! After each step the system's after-step hook runs (the conventional
//! formulation's projection onto its constraints, [`crate::dae::project`]).
//!
//! A run is *unstable* at the first step whose state holds a NaN or infinity,
//! whose reduced mass matrix cannot be factored, or where a nodal translation
//! component leaves the blow-up bound around its reference value; it is
//! *not converged* when an implicit step's Newton iteration fails. Either
//! way it is stopped and the history up to the last good sample is kept. That
//! is a recorded outcome, never a panic.
//!
//! Observation reads the state and never writes it: it has its own scratch
//! ([`Run::observe_ws`]), not the system's.

use crate::dynamics::{energies, Workspace};
use crate::error::SolverError;
use crate::integrate::{GeneralizedAlpha, Integrator, Method, Rk4, State, Stats};
use crate::model::Model;
use crate::observe::{sample, signals, Signal};
use crate::scenario::Formulation;
use crate::system::{Conventional, ModelSystem, Proposed, N_AUX, RIGID_RATE};

/// How a run ended.
#[derive(Clone, Debug, PartialEq)]
pub enum Outcome {
    /// Reached the end time.
    Completed {
        /// Steps taken.
        steps: u64,
    },
    /// Blew up.
    Unstable {
        /// Time of the last completed step before the blow-up was seen (s).
        t: f64,
        /// Steps completed.
        steps: u64,
        /// What was seen.
        reason: String,
    },
    /// An implicit step's Newton iteration did not converge.
    NotConverged {
        /// End time of the step that failed (s).
        t: f64,
        /// Steps completed.
        steps: u64,
        /// What was seen.
        reason: String,
    },
    /// Abandoned because its [`Cancel`] token was set (a signal, in the
    /// sweep): not a result.
    Cancelled {
        /// Time reached (s).
        t: f64,
        /// Steps completed.
        steps: u64,
    },
}

/// A cancel token: shared by the runs it may stop, set from anywhere (a
/// signal handler only stores to an atomic). A run checks it every
/// [`CANCEL_CHECK_STEPS`] steps, so it stops within a few milliseconds.
#[derive(Clone, Debug, Default)]
pub struct Cancel(Option<std::sync::Arc<std::sync::atomic::AtomicBool>>);

/// Steps between two checks of a run's [`Cancel`] token.
pub const CANCEL_CHECK_STEPS: u64 = 1024;

impl Cancel {
    /// A token that is never set.
    pub fn never() -> Cancel {
        Cancel(None)
    }

    /// A fresh token, not set.
    pub fn new() -> Cancel {
        Cancel(Some(Default::default()))
    }

    /// Sets the token: every run holding it stops at its next check.
    pub fn cancel(&self) {
        if let Some(f) = &self.0 {
            f.store(true, std::sync::atomic::Ordering::SeqCst);
        }
    }

    /// Whether the token is set.
    pub fn is_cancelled(&self) -> bool {
        self.0
            .as_ref()
            .is_some_and(|f| f.load(std::sync::atomic::Ordering::Relaxed))
    }

    /// A token on `flag` (a signal handler may store `true` to it).
    pub fn from_flag(flag: std::sync::Arc<std::sync::atomic::AtomicBool>) -> Cancel {
        Cancel(Some(flag))
    }

    /// Clears the token.
    pub fn reset(&self) {
        if let Some(f) = &self.0 {
            f.store(false, std::sync::atomic::Ordering::SeqCst);
        }
    }
}

impl Outcome {
    /// Steps taken.
    pub fn steps(&self) -> u64 {
        match self {
            Outcome::Completed { steps }
            | Outcome::Unstable { steps, .. }
            | Outcome::NotConverged { steps, .. }
            | Outcome::Cancelled { steps, .. } => *steps,
        }
    }

    /// One-line description.
    pub fn describe(&self) -> String {
        match self {
            Outcome::Completed { steps } => format!("completed ({steps} steps)"),
            Outcome::Unstable { t, reason, .. } => format!("unstable at t = {t:.6e} s: {reason}"),
            Outcome::NotConverged { t, reason, .. } => {
                format!("not converged at t = {t:.6e} s: {reason}")
            }
            Outcome::Cancelled { t, .. } => format!("cancelled at t = {t:.6e} s"),
        }
    }

    /// The outcome's name in results: "completed", "unstable",
    /// "not_converged" (or "cancelled", which is never a result row).
    pub fn name(&self) -> &'static str {
        match self {
            Outcome::Completed { .. } => "completed",
            Outcome::Unstable { .. } => "unstable",
            Outcome::NotConverged { .. } => "not_converged",
            Outcome::Cancelled { .. } => "cancelled",
        }
    }
}

/// Sampled time history, column-major.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct History {
    /// Signals (names, units), in column order.
    pub signals: Vec<Signal>,
    /// Sample times (s).
    pub t: Vec<f64>,
    /// `columns[c][k]`: signal `c` at sample `k`.
    pub columns: Vec<Vec<f64>>,
    /// What the integrator did: steps, evaluations, Newton iterations,
    /// factorizations.
    pub stats: Stats,
}

impl History {
    /// The history of samples at times `t` whose values, sample after
    /// sample, are `flat` (as `observe::sample` writes them), and the
    /// integrator's counts.
    pub fn from_samples(signals: Vec<Signal>, t: Vec<f64>, flat: &[f64], stats: Stats) -> History {
        let nc = signals.len();
        let ns = t.len();
        assert_eq!(
            flat.len(),
            ns * nc,
            "observe::sample and observe::signals disagree"
        );
        let columns = (0..nc)
            .map(|c| (0..ns).map(|k| flat[k * nc + c]).collect())
            .collect();
        History {
            signals,
            t,
            columns,
            stats,
        }
    }

    /// Column by name.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.signals
            .iter()
            .position(|s| s.name == name)
            .map(|i| &self.columns[i][..])
    }
}

/// A run: owns its state, its system (with the system's scratch) and its
/// integrator; borrows the immutable model.
pub struct Run<'m, S, I> {
    /// The model.
    pub model: &'m Model,
    /// Current state.
    pub state: State,
    /// The physics.
    pub system: S,
    /// The method.
    pub integrator: I,
    /// Scratch of the observation, handed to the sampling callback.
    pub observe_ws: Workspace,
    started: bool,
    cancel: Cancel,
    reference: Vec<f64>,
    /// 1 for a translational reduced coordinate (x or y), 0 for an angle.
    translational: Vec<f64>,
}

impl<'m, S: ModelSystem, I: Integrator> Run<'m, S, I> {
    /// A run of `system` (built on `model`) by `integrator` from the model's
    /// initial state.
    pub fn new(model: &'m Model, system: S, integrator: I) -> Run<'m, S, I> {
        let mut observe_ws = Workspace::new(model);
        let state = initial_state(model, &mut observe_ws);
        Run {
            model,
            reference: state.q.clone(),
            translational: translational(model),
            state,
            system,
            integrator,
            observe_ws,
            started: false,
            cancel: Cancel::never(),
        }
    }

    /// Stops the run at its next check of `cancel` once it is set
    /// ([`Outcome::Cancelled`]).
    pub fn set_cancel(&mut self, cancel: Cancel) {
        self.cancel = cancel;
    }

    /// Checks the current state; `Some(reason)` when it has blown up.
    fn blown_up(&self) -> Option<String> {
        let s = &self.state;
        let bound = self.model.settings.blowup_bound;
        blown_up(bound, &s.q, &s.qd, &self.reference, &self.translational)
    }

    /// Runs `n_steps` steps, calling `on_sample(state, scratch)` at the start
    /// and every `sample_every` steps (and at the last step).
    pub fn run_with(
        &mut self,
        n_steps: u64,
        sample_every: u64,
        mut on_sample: impl FnMut(&State, &mut Workspace),
    ) -> Outcome {
        let dt = self.model.settings.dt;
        let k0 = self.integrator.stats().steps;
        let t0 = self.state.t;
        self.observe(&mut on_sample);
        if !self.started {
            if let Err(e) = self.integrator.start(&mut self.system, &self.state) {
                return failed(e, t0, 0);
            }
            self.started = true;
        }
        for k in 0..n_steps {
            let s = &mut self.state;
            if let Err(e) = self.integrator.step(&mut self.system, s, dt) {
                return failed(e, (k0 + k) as f64 * dt, k);
            }
            s.t = (k0 + k + 1) as f64 * dt;
            if let Err(e) = self.system.after_step(s.t, &mut s.q, &mut s.qd) {
                return failed(e, s.t, k + 1);
            }
            if let Some(reason) = self.blown_up() {
                return Outcome::Unstable {
                    t: self.state.t,
                    steps: k + 1,
                    reason,
                };
            }
            if (k + 1) % sample_every == 0 || k + 1 == n_steps {
                self.observe(&mut on_sample);
            }
            if (k + 1) % CANCEL_CHECK_STEPS == 0 && self.cancel.is_cancelled() {
                return Outcome::Cancelled {
                    t: self.state.t,
                    steps: k + 1,
                };
            }
        }
        Outcome::Completed { steps: n_steps }
    }

    /// Hands the state to `on_sample` with the observation's scratch, which
    /// carries the constraint violation since the last sample. The scratch
    /// takes the system's sine/cosine bases ([`crate::dynamics::sin_cos_near`]),
    /// so observed values are those the system's own evaluation would give,
    /// bit for bit (otherwise they could differ by an ulp).
    fn observe(&mut self, on_sample: &mut impl FnMut(&State, &mut Workspace)) {
        let ws = &mut self.observe_ws;
        ws.cs_base.copy_from_slice(&self.system.workspace().cs_base);
        ws.dae.max_violation = self.system.take_constraint_violation();
        on_sample(&self.state, &mut self.observe_ws);
    }
}

/// `Some(reason)` when the state `(q, q̇)` has blown up: not finite, or a
/// translation more than `bound` (m) from `reference` (`translational` is 1
/// for a translational coordinate, 0 for an angle). Compiled for AVX where
/// the processor has it (`lanes::avx_detected`).
pub(crate) fn blown_up(
    bound: f64,
    q: &[f64],
    qd: &[f64],
    reference: &[f64],
    translational: &[f64],
) -> Option<String> {
    #[cfg(target_arch = "x86_64")]
    if crate::lanes::avx_detected() {
        // SAFETY: the processor has AVX
        return unsafe { blown_up_avx(bound, q, qd, reference, translational) };
    }
    blown_up_any(bound, q, qd, reference, translational)
}

/// [`blown_up`] compiled for AVX.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
fn blown_up_avx(
    bound: f64,
    q: &[f64],
    qd: &[f64],
    reference: &[f64],
    translational: &[f64],
) -> Option<String> {
    blown_up_any(bound, q, qd, reference, translational)
}

/// [`blown_up`]'s body.
#[inline(always)]
fn blown_up_any(
    bound: f64,
    q: &[f64],
    qd: &[f64],
    reference: &[f64],
    translational: &[f64],
) -> Option<String> {
    // one pass: the largest translational displacement, and a sum that
    // is not finite exactly when some coordinate or velocity is not
    // (barring overflow of finite values near 1e308, a blow-up anyway)
    // four independent partial sums and maxima (the order of a sum that
    // only decides finiteness, and of a maximum, does not matter)
    let n = q.len();
    let (q, v) = (&q[..n], &qd[..n]);
    let (reference, tr) = (&reference[..n], &translational[..n]);
    let (mut sums, mut worsts) = ([0.0f64; 4], [0.0f64; 4]);
    // |q − q_ref| of a translation (times 1), 0 for an angle (times 0; a
    // non-finite angle gives NaN, which `max` ignores and the sum catches)
    let mut lane = |l: usize, q: f64, v: f64, r: f64, m: f64| {
        sums[l] += q + v;
        worsts[l] = worsts[l].max((q - r).abs() * m);
    };
    let (qc, qt) = q.as_chunks::<4>();
    let (vc, vt) = v.as_chunks::<4>();
    let (rc, rt) = reference.as_chunks::<4>();
    let (mc, mt) = tr.as_chunks::<4>();
    for (((q, v), r), m) in qc.iter().zip(vc).zip(rc).zip(mc) {
        for l in 0..4 {
            lane(l, q[l], v[l], r[l], m[l]);
        }
    }
    for (l, (((q, v), r), m)) in qt.iter().zip(vt).zip(rt).zip(mt).enumerate() {
        lane(l, *q, *v, *r, *m);
    }
    let sum = (sums[0] + sums[1]) + (sums[2] + sums[3]);
    let worst = worsts[0].max(worsts[1]).max(worsts[2].max(worsts[3]));
    if !sum.is_finite() {
        return Some("non-finite state (NaN or infinity)".to_string());
    }
    if worst > bound {
        return Some(format!("nodal displacement exceeds the bound of {bound} m"));
    }
    None
}

/// 1 for each translational reduced coordinate of `model`, 0 for an angle.
pub(crate) fn translational(model: &Model) -> Vec<f64> {
    model
        .reduction
        .red_to_full
        .iter()
        .map(|d| if d % 3 != 2 { 1.0 } else { 0.0 })
        .collect()
}

/// The state a run of `model` starts from (time 0, the model's initial
/// coordinates and rates, its initial energy evaluated with scratch `ws`).
pub(crate) fn initial_state(model: &Model, ws: &mut Workspace) -> State {
    let (q, qd) = model.initial_state();
    let (ke, u) = energies(model, ws, 0.0, &q, &qd);
    let mut aux = [0.0; N_AUX];
    aux[RIGID_RATE] = model.initial_rate();
    State {
        t: 0.0,
        q,
        qd,
        aux,
        initial_energy: ke + u,
    }
}

/// The outcome of a step that returned `e`: not converged, or unstable at
/// `t` (the last good time) after `steps` steps.
fn failed(e: SolverError, t: f64, steps: u64) -> Outcome {
    match e {
        SolverError::NotConverged { t, detail } => Outcome::NotConverged {
            t,
            steps,
            reason: detail,
        },
        e => Outcome::Unstable {
            t,
            steps,
            reason: e.to_string(),
        },
    }
}

/// Something to do with a run, whatever its system and integrator types.
pub trait RunVisitor<'m> {
    /// What it returns.
    type Output;
    /// Does it.
    fn visit<S: ModelSystem, I: Integrator>(self, run: Run<'m, S, I>) -> Self::Output;
}

/// Builds the run `model`'s scenario asks for (its formulation and
/// integrator) and hands it to `v`: the one place where either is looked up.
pub fn with_run<'m, V: RunVisitor<'m>>(model: &'m Model, v: V) -> V::Output {
    let n = model.n_red();
    let alpha =
        |rho: f64, policy| GeneralizedAlpha::new(n, rho, policy).with_jumps(model.jumps.clone());
    match (model.formulation, model.settings.method) {
        (Formulation::Proposed, Method::Rk4) => v.visit(Run::new(
            model,
            Proposed::new(model),
            Rk4::new(n).with_jumps(model.jumps.clone()),
        )),
        (Formulation::Conventional, Method::Rk4) => v.visit(Run::new(
            model,
            Conventional::new(model),
            Rk4::new(n).with_jumps(model.jumps.clone()),
        )),
        (
            Formulation::Proposed,
            Method::GeneralizedAlpha {
                spectral_radius,
                policy,
            },
        ) => v.visit(Run::new(
            model,
            Proposed::new(model),
            alpha(spectral_radius, policy),
        )),
        (
            Formulation::Conventional,
            Method::GeneralizedAlpha {
                spectral_radius,
                policy,
            },
        ) => v.visit(Run::new(
            model,
            Conventional::new(model),
            alpha(spectral_radius, policy),
        )),
    }
}

/// Runs `model` for `n_steps` steps with its formulation and integrator,
/// calling `on_sample` as [`Run::run_with`] does; returns the outcome, the
/// final state and the integrator's counts.
pub fn run_model(
    model: &Model,
    n_steps: u64,
    sample_every: u64,
    on_sample: impl FnMut(&State, &mut Workspace),
) -> (Outcome, State, Stats) {
    run_model_until(model, n_steps, sample_every, &Cancel::never(), on_sample)
}

/// [`run_model`], stopped early ([`Outcome::Cancelled`]) once `cancel` is set.
pub fn run_model_until(
    model: &Model,
    n_steps: u64,
    sample_every: u64,
    cancel: &Cancel,
    on_sample: impl FnMut(&State, &mut Workspace),
) -> (Outcome, State, Stats) {
    struct Steps<'c, F>(u64, u64, &'c Cancel, F);
    impl<'m, F: FnMut(&State, &mut Workspace)> RunVisitor<'m> for Steps<'_, F> {
        type Output = (Outcome, State, Stats);
        fn visit<S: ModelSystem, I: Integrator>(self, mut run: Run<'m, S, I>) -> Self::Output {
            let Steps(n, every, cancel, f) = self;
            run.set_cancel(cancel.clone());
            let outcome = run.run_with(n, every, f);
            (outcome, run.state, run.integrator.stats())
        }
    }
    with_run(model, Steps(n_steps, sample_every, cancel, on_sample))
}

/// Runs `model` to its end time and returns the outcome and sampled history.
pub fn simulate(model: &Model) -> (Outcome, History) {
    simulate_until(model, &Cancel::never())
}

/// [`simulate`], stopped early ([`Outcome::Cancelled`], with the history up
/// to there) once `cancel` is set.
pub fn simulate_until(model: &Model, cancel: &Cancel) -> (Outcome, History) {
    simulate_observed(model, cancel, |_| {})
}

/// [`simulate_until`], calling `on_progress(t)` at each sample (simulated
/// time `t`, s) once it is recorded: a progress display. It only observes;
/// the outcome and history are those of [`simulate_until`], bit for bit.
pub fn simulate_observed(
    model: &Model,
    cancel: &Cancel,
    mut on_progress: impl FnMut(f64),
) -> (Outcome, History) {
    let sigs = signals(model);
    let mut t = Vec::new();
    let mut flat = Vec::new();
    let st = &model.settings;
    let (outcome, _, stats) =
        run_model_until(model, st.n_steps, st.sample_every, cancel, |s, ws| {
            t.push(s.t);
            sample(model, ws, s, &mut flat);
            on_progress(s.t);
        });
    (outcome, History::from_samples(sigs, t, &flat, stats))
}
