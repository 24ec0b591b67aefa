//! Simulation driver: runs a model from its initial state to the end time
//! with fixed-step RK4, samples the observables, watches for blow-up and
//! returns an [`Outcome`] with the sampled [`History`].
//!
//! In the conventional formulation each step is followed by the projection
//! onto the constraints ([`crate::dae::project`]).
//!
//! A run is *unstable* at the first step whose state holds a NaN or infinity,
//! whose reduced mass matrix cannot be factored, or where a nodal translation
//! component leaves the blow-up bound around its reference value; it is then
//! stopped and the history up to the last good sample is kept. That is a
//! recorded outcome, never a panic.

use crate::dynamics::Workspace;
use crate::integrator::{Rk4, State};
use crate::model::Model;
use crate::observe::{sample, signals, Signal};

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
}

impl Outcome {
    /// Steps taken.
    pub fn steps(&self) -> u64 {
        match self {
            Outcome::Completed { steps } | Outcome::Unstable { steps, .. } => *steps,
        }
    }

    /// One-line description.
    pub fn describe(&self) -> String {
        match self {
            Outcome::Completed { steps } => format!("completed ({steps} steps)"),
            Outcome::Unstable { t, reason, .. } => format!("unstable at t = {t:.6e} s: {reason}"),
        }
    }
}

/// Sampled time history, column-major.
#[derive(Clone, Debug, PartialEq)]
pub struct History {
    /// Signals (names, units), in column order.
    pub signals: Vec<Signal>,
    /// Sample times (s).
    pub t: Vec<f64>,
    /// `columns[c][k]`: signal `c` at sample `k`.
    pub columns: Vec<Vec<f64>>,
}

impl History {
    /// Column by name.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.signals
            .iter()
            .position(|s| s.name == name)
            .map(|i| &self.columns[i][..])
    }
}

/// A run: owns its state and scratch; borrows the immutable model.
pub struct Run<'m> {
    /// The model.
    pub model: &'m Model,
    /// Current state.
    pub state: State,
    /// Scratch of the right-hand side.
    pub ws: Workspace,
    rk4: Rk4,
    reference: Vec<f64>,
    /// 1 for a translational reduced coordinate (x or y), 0 for an angle.
    translational: Vec<f64>,
}

impl<'m> Run<'m> {
    /// A run from the model's initial state.
    pub fn new(model: &'m Model) -> Run<'m> {
        let (q, qd) = model.initial_state();
        let reference = q.clone();
        let translational = model
            .reduction
            .red_to_full
            .iter()
            .map(|d| if d % 3 != 2 { 1.0 } else { 0.0 })
            .collect();
        Run {
            model,
            state: State {
                t: 0.0,
                q,
                qd,
                external_work: 0.0,
                dissipated: 0.0,
                neglected_inertia_work: 0.0,
                rigid: [0.0, model.scenario.initial.angular_velocity],
            },
            ws: Workspace::new(model),
            rk4: Rk4::new(model.n_red()),
            reference,
            translational,
        }
    }

    /// Checks the current state; `Some(reason)` when it has blown up.
    fn blown_up(&self) -> Option<String> {
        let s = &self.state;
        // one pass: the largest translational displacement, and a sum that
        // is not finite exactly when some coordinate or velocity is not
        // (barring overflow of finite values near 1e308, a blow-up anyway)
        let bound = self.model.settings.blowup_bound;
        // four independent partial sums and maxima (the order of a sum that
        // only decides finiteness, and of a maximum, does not matter)
        let n = s.q.len();
        let (q, v) = (&s.q[..n], &s.qd[..n]);
        let (reference, tr) = (&self.reference[..n], &self.translational[..n]);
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

    /// Runs `n_steps` steps, calling `on_sample(state, ws)` at t = 0 and every
    /// `sample_every` steps (and at the last step).
    pub fn run_with(
        &mut self,
        n_steps: u64,
        sample_every: u64,
        mut on_sample: impl FnMut(&State, &mut Workspace),
    ) -> Outcome {
        let dt = self.model.settings.dt;
        on_sample(&self.state, &mut self.ws);
        for k in 0..n_steps {
            if let Err(e) = self.rk4.step(self.model, &mut self.ws, &mut self.state, dt) {
                return Outcome::Unstable {
                    t: k as f64 * dt,
                    steps: k,
                    reason: e.to_string(),
                };
            }
            self.state.t = (k + 1) as f64 * dt;
            if self.model.constrained() {
                let s = &mut self.state;
                if let Err(e) =
                    crate::dae::project(self.model, &mut self.ws, s.t, &mut s.q, &mut s.qd)
                {
                    return Outcome::Unstable {
                        t: s.t,
                        steps: k + 1,
                        reason: e.to_string(),
                    };
                }
            }
            if let Some(reason) = self.blown_up() {
                return Outcome::Unstable {
                    t: self.state.t,
                    steps: k + 1,
                    reason,
                };
            }
            if (k + 1) % sample_every == 0 || k + 1 == n_steps {
                on_sample(&self.state, &mut self.ws);
            }
        }
        Outcome::Completed { steps: n_steps }
    }
}

/// Runs `model` to its end time and returns the outcome and sampled history.
pub fn simulate(model: &Model) -> (Outcome, History) {
    let sigs = signals(model);
    let mut t = Vec::new();
    let mut flat = Vec::new();
    let mut run = Run::new(model);
    let st = &model.settings;
    let outcome = run.run_with(st.n_steps, st.sample_every, |s, ws| {
        t.push(s.t);
        sample(model, ws, s, &mut flat);
    });
    let nc = sigs.len();
    let ns = t.len();
    assert_eq!(
        flat.len(),
        ns * nc,
        "observe::sample and observe::signals disagree"
    );
    let columns = (0..nc)
        .map(|c| (0..ns).map(|k| flat[k * nc + c]).collect())
        .collect();
    (
        outcome,
        History {
            signals: sigs,
            t,
            columns,
        },
    )
}
