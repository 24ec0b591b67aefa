//! Batch lanes: runs of models of one topology advanced by RK4 in lockstep,
//! one run per SIMD lane ([`Lanes`]: [`F2`], or `F4` on AVX where the
//! processor has it, [`Isa`]), after heyoka's batch mode; a lane whose run
//! ends takes the batch's next run.
//!
//! The lanes take clamped chains without joints, actuators or jumps of the
//! forcing ([`topology`]): a cantilever under nodal loads, as in Example 1
//! and Table III, in the proposed formulation or in the conventional one
//! (its rigid zones as rigid bodies on the chain's nodes). The runs of a
//! batch share the formulation, the number of elements, each element's
//! strain measure and the bodies' nodes; everything else is their own:
//! element properties, loads, time step, end time, sampling, initial state
//! and outcome.
//!
//! Every lane performs, on its own values only, the IEEE operations of the
//! scalar path ([`crate::dynamics::accelerations`] on a clamped chain,
//! [`crate::integrate::Rk4`], [`crate::simulate::Run::run_with`]) in the same
//! order, and Rust never contracts `a * b + c` into a fused multiply-add: a
//! run's history and outcome are those of [`crate::simulate_until`], bit for
//! bit, whatever its lane and its neighbours (tested in `tests/batch.rs`).
//! The element kernel is the scalar one ([`crate::element::stage_kernel`], generic over the
//! number type); the block factorization is [`factor_lanes`], the scalar
//! `BlockTri::factor3`'s operations on lanes.

use crate::dynamics::{
    body_node_forces, body_state_at, sin_cos_near, Powers, Workspace, NEAR_ANGLE,
};
use crate::element::{
    rotated_block, ChordStrain, KernelConsts, PaperStrain, StageTerms, KERNEL_MASS_ENTRIES,
};
use crate::error::SolverError;
use crate::integrate::{Method, State, Stats};
#[cfg(target_arch = "x86_64")]
use crate::lanes::F4;
use crate::lanes::{Isa, Lanes, F2};
use crate::model::{Model, FIXED};
use crate::observe::{sample, signals};
use crate::scenario::{AxialStrain, Formulation};
use crate::simulate::{
    blown_up, initial_state, translational, Cancel, History, Outcome, CANCEL_CHECK_STEPS,
};
use crate::system::{aux_rates, Aux, N_AUX};

/// The lanes' instruction set on this processor ([`Isa::detect`]'s
/// description).
pub fn instruction_set() -> &'static str {
    Isa::detect().describe()
}

/// What runs of one batch share: the formulation, the number of elements
/// of the clamped chain, each element's strain measure and the nodes of the
/// conventional formulation's rigid bodies.
#[derive(Clone, Debug, PartialEq)]
pub struct Topology {
    /// The formulation.
    pub formulation: Formulation,
    /// Elements, node `e` to node `e + 1`, node 0 clamped.
    pub elements: usize,
    /// Each element's strain measure.
    pub strain: Vec<AxialStrain>,
    /// The node of each rigid body (the conventional formulation's rigid
    /// zones), in order.
    pub bodies: Vec<usize>,
}

/// The batch topology of `model`, or `None` when its runs take the scalar
/// path: only RK4 runs on a clamped chain (one link, node 0 clamped, every
/// other node free, blocks in order) with nodal loads only, no joints,
/// actuators, prescribed motions or jumps of the forcing; in the proposed
/// formulation, or in the conventional one (its rigid zones as rigid bodies
/// on the chain's nodes, no constraint equations).
pub fn topology(model: &Model) -> Option<Topology> {
    let red = &model.reduction;
    let n_el = model.mesh.elements.len();
    let formulation_ok = match model.formulation {
        Formulation::Proposed => model.conventional.bodies.is_empty(),
        Formulation::Conventional => model.conventional.angles.is_empty(),
    };
    let plain = formulation_ok
        && model.settings.method == Method::Rk4
        && model.jumps.is_empty()
        && red.driven.is_empty()
        && model.actuators.is_empty()
        && model.joints.is_empty()
        && model.flexible_joints.is_empty()
        && model.conventional.bodies.iter().all(|b| b.node <= n_el)
        && !model.constrained()
        && red.free_runs.is_empty()
        && red.varying_angles.is_empty()
        && n_el > 0
        && red.free_node_runs == [(1, 0, n_el as u32)]
        && model.n_red() == 3 * n_el
        && model
            .mesh
            .elements
            .iter()
            .enumerate()
            .all(|(e, el)| el.node_i == e && el.node_j == e + 1);
    if !plain || !Workspace::new(model).mass.is_plain_clamped_chain() {
        return None;
    }
    Some(Topology {
        formulation: model.formulation,
        elements: n_el,
        strain: model.mesh.elements.iter().map(|e| e.props.strain).collect(),
        bodies: model.conventional.bodies.iter().map(|b| b.node).collect(),
    })
}

/// Runs `models` (of one [`topology`]) to their end times, as
/// [`crate::simulate_until`] runs each, on the widest lanes of this
/// processor ([`simulate_batch_of`] with 4 lanes).
pub fn simulate_batch(models: &[&Model], cancel: &Cancel) -> Vec<(Outcome, History)> {
    simulate_batch_of(models, 4, cancel)
}

/// [`simulate_batch`] on at most `lanes` lanes: 1 runs every model alone on
/// the scalar path; 2 runs them on [`Isa::Vec128`]; 4 on [`Isa::Avx`] where
/// the processor has it, else on [`Isa::Vec128`]. A single model, or two
/// where four lanes would be half idle, take the narrower path. Returns
/// each model's outcome and history, in order.
pub fn simulate_batch_of(
    models: &[&Model],
    lanes: usize,
    cancel: &Cancel,
) -> Vec<(Outcome, History)> {
    if lanes <= 1 || models.len() <= 1 {
        return models
            .iter()
            .map(|m| crate::simulate_until(m, cancel))
            .collect();
    }
    let isa = if lanes >= 4 && models.len() > 2 {
        Isa::detect()
    } else {
        Isa::Vec128
    };
    simulate_lanes(isa, models, cancel)
}

/// Runs `models` (of one [`topology`]) on lanes of `isa`, `isa.lanes()` at
/// a time in lockstep: when a run ends, its lane takes the next model, so
/// that lanes stay busy until the last models; a lane with none left is
/// parked. Each model's outcome and history, in order.
///
/// # Panics
/// When `models` is empty, of different or no topology, or `isa` is not
/// available here ([`Isa::is_available`]).
pub fn simulate_lanes(isa: Isa, models: &[&Model], cancel: &Cancel) -> Vec<(Outcome, History)> {
    assert!(isa.is_available(), "{isa:?} is not available here");
    match isa {
        Isa::Vec128 => run_on::<F2>(models, cancel),
        #[cfg(target_arch = "x86_64")]
        Isa::Avx => run_on::<F4>(models, cancel),
        #[cfg(not(target_arch = "x86_64"))]
        Isa::Avx => unreachable!("AVX is never available off x86-64"),
    }
}

/// [`simulate_lanes`] on lanes `L`.
fn run_on<L: Drive>(models: &[&Model], cancel: &Cancel) -> Vec<(Outcome, History)> {
    assert!(!models.is_empty(), "no models");
    let top = topology(models[0]).expect("a batch topology");
    assert!(
        models.iter().all(|m| topology(m).as_ref() == Some(&top)),
        "one topology"
    );
    let mut batch = Batch::<L>::new(models, &top);
    L::drive(&mut batch, cancel);
    batch
        .out
        .into_iter()
        .map(|r| r.expect("every run ends"))
        .collect()
}

/// Lanes and the code that drives their batches, compiled for their
/// instruction set.
trait Drive: Lanes {
    /// Runs `batch` to its end.
    fn drive(batch: &mut Batch<'_, Self>, cancel: &Cancel);
}

impl Drive for F2 {
    fn drive(batch: &mut Batch<'_, F2>, cancel: &Cancel) {
        batch.run(cancel);
    }
}

#[cfg(target_arch = "x86_64")]
impl Drive for F4 {
    fn drive(batch: &mut Batch<'_, F4>, cancel: &Cancel) {
        // SAFETY: an F4 batch is made only where AVX is available
        // (`simulate_lanes` asserts it)
        unsafe { drive_avx(batch, cancel) }
    }
}

/// [`Batch::run`] compiled with AVX: the run loop and everything it calls
/// on lanes are `#[inline(always)]`, so that they are compiled here, with
/// `F4`'s operations as single AVX instructions.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
fn drive_avx(batch: &mut Batch<'_, F4>, cancel: &Cancel) {
    batch.run(cancel);
}

/// One lane's run: its model and its index among the batch's, scalar state
/// (written at samples), history and bookkeeping.
struct LaneRun<'m> {
    model: &'m Model,
    /// The model's index in the batch (`None`: a parked lane that never
    /// ran one, holding the first model's values).
    index: Option<usize>,
    state: State,
    observe_ws: Workspace,
    reference: Vec<f64>,
    translational: Vec<f64>,
    history: History,
    flat: Vec<f64>,
    outcome: Option<Outcome>,
}

impl<'m> LaneRun<'m> {
    fn new(model: &'m Model, index: Option<usize>) -> LaneRun<'m> {
        let mut observe_ws = Workspace::new(model);
        let state = initial_state(model, &mut observe_ws);
        LaneRun {
            model,
            index,
            reference: state.q.clone(),
            translational: translational(model),
            state,
            observe_ws,
            history: History {
                signals: signals(model),
                t: Vec::new(),
                columns: Vec::new(),
                stats: Stats::default(),
            },
            flat: Vec::new(),
            outcome: None,
        }
    }

    /// Whether the lane is running a model.
    fn active(&self) -> bool {
        self.index.is_some() && self.outcome.is_none()
    }

    /// Records a sample of the state, with the sine/cosine bases `base` of
    /// the lane's evaluation (as [`crate::simulate::Run`]'s observation
    /// takes its system's).
    fn observe(&mut self, base: impl Iterator<Item = (f64, f64, f64)>) {
        let ws = &mut self.observe_ws;
        for (b, v) in ws.cs_base.iter_mut().zip(base) {
            *b = v;
        }
        ws.dae.max_violation = 0.0;
        self.history.t.push(self.state.t);
        sample(self.model, ws, &self.state, &mut self.flat);
    }

    /// Ends the lane's run with `outcome` after `steps` steps.
    fn end(&mut self, outcome: Outcome, steps: u64) {
        let stats = Stats {
            steps,
            evaluations: 4 * steps,
            ..Stats::default()
        };
        let (signals, t) = (
            std::mem::take(&mut self.history.signals),
            std::mem::take(&mut self.history.t),
        );
        self.history = History::from_samples(signals, t, &self.flat, stats);
        self.flat = Vec::new();
        self.outcome = Some(outcome);
    }
}

/// The lanes' runs, physics and RK4 buffers.
struct Batch<'m, L: Lanes> {
    models: &'m [&'m Model],
    /// The next model to load into a lane that ends its run.
    next: usize,
    /// Each model's outcome and history, once its run has ended.
    out: Vec<Option<(Outcome, History)>>,
    lanes: Vec<LaneRun<'m>>,
    /// Each lane's steps taken.
    k: [u64; 8],
    /// Reduced coordinates and rates, lane by lane.
    q: Vec<L>,
    qd: Vec<L>,
    aux: Vec<Aux>,
    /// The time step of each lane (s).
    h: L,
    /// The initial coordinates, 1 for a translation and 0 for an angle, and
    /// the blow-up bound (m), lane by lane.
    reference: Vec<L>,
    translational: Vec<L>,
    bound: L,
    /// The initial rates and auxiliary states.
    qd0: Vec<L>,
    aux0: Vec<Aux>,
    sys: LaneSystem<L>,
    qs: Vec<L>,
    kq: [Vec<L>; 4],
    kv: [Vec<L>; 4],
}

/// The accelerations of a clamped chain on lanes: element constants, full
/// coordinates and the mass matrix's blocks, lane by lane.
struct LaneSystem<L: Lanes> {
    strain: Vec<AxialStrain>,
    /// Whether the runs have rigid bodies (the conventional formulation).
    has_bodies: bool,
    consts: Vec<KernelConsts<L>>,
    local_mass: Vec<[[L; 6]; 6]>,
    /// Node 0's coordinates and rates (the clamp's).
    x0: [L; 3],
    xd0: [L; 3],
    /// (cos θ, sin θ) of each node, and each node's sine/cosine base
    /// `(θ_b, cos θ_b, sin θ_b)` ([`sin_cos_near`]).
    cs: Vec<(L, L)>,
    base: Vec<(L, L, L)>,
    /// The reduced coordinates some model's loads act on, and the index of
    /// each reduced coordinate among them (`u32::MAX`: none).
    load_rows: Vec<usize>,
    load_slot: Vec<u32>,
    load_buf: Vec<[f64; 8]>,
    /// The block-tridiagonal matrix: diagonal blocks at `2k`, sub-diagonal
    /// at `2k + 1`; the factor's `W_k` and `S_k⁻¹`.
    a: Vec<[[L; 3]; 3]>,
    w: Vec<[[L; 3]; 3]>,
    sinv: Vec<[[L; 3]; 3]>,
}

/// The powers of one evaluation, and the first block whose Schur complement
/// was not positive definite, lane by lane.
struct LanePowers<L> {
    external: L,
    dissipated: L,
    neglected: L,
    failed: [Option<usize>; 8],
}

impl<'m, L: Lanes> Batch<'m, L> {
    /// The batch of `models`, its lanes loaded with the first ones (lanes
    /// beyond the models hold the first model, parked).
    fn new(models: &'m [&'m Model], top: &Topology) -> Batch<'m, L> {
        let n = 3 * top.elements;
        let z = || vec![L::default(); n];
        let mut batch = Batch {
            models,
            next: 0,
            out: (0..models.len()).map(|_| None).collect(),
            lanes: Vec::with_capacity(L::W),
            k: [0; 8],
            q: z(),
            qd: z(),
            aux: vec![[0.0; N_AUX]; L::W],
            h: L::default(),
            reference: z(),
            translational: z(),
            bound: L::default(),
            qd0: z(),
            aux0: vec![[0.0; N_AUX]; L::W],
            sys: LaneSystem::new(models, top),
            qs: z(),
            kq: [z(), z(), z(), z()],
            kv: [z(), z(), z(), z()],
        };
        for l in 0..L::W {
            batch.lanes.push(LaneRun::new(models[0], None));
            batch.refill(l);
        }
        batch
    }

    /// Loads lane `l` with the next model, if any is left, else parks it.
    /// A run of no steps ends at once, and the lane takes the next.
    fn refill(&mut self, l: usize) {
        while self.next < self.models.len() {
            let i = self.next;
            self.next += 1;
            self.load(l, i);
            self.sample(l);
            if self.models[i].settings.n_steps > 0 {
                return;
            }
            self.lanes[l].end(Outcome::Completed { steps: 0 }, 0);
            self.collect(l);
        }
        if self.lanes[l].index.is_none() {
            // a lane beyond the models: the first model's values, never run
            self.load(l, 0);
            self.lanes[l].index = None;
        }
        self.retire(l);
    }

    /// Lane `l` starts the run of model `i` at its initial state.
    fn load(&mut self, l: usize, i: usize) {
        let model = self.models[i];
        let run = LaneRun::new(model, Some(i));
        for j in 0..self.q.len() {
            self.q[j].set(l, run.state.q[j]);
            self.qd[j].set(l, run.state.qd[j]);
            self.qd0[j].set(l, run.state.qd[j]);
            self.reference[j].set(l, run.reference[j]);
            self.translational[j].set(l, run.translational[j]);
        }
        self.aux[l] = run.state.aux;
        self.aux0[l] = run.state.aux;
        self.h.set(l, model.settings.dt);
        self.bound.set(l, model.settings.blowup_bound);
        self.sys.set_lane(l, model);
        self.k[l] = 0;
        self.lanes[l] = run;
    }

    /// Moves lane `l`'s ended run to the batch's results.
    fn collect(&mut self, l: usize) {
        let r = &mut self.lanes[l];
        if let (Some(i), Some(o)) = (r.index, r.outcome.clone()) {
            self.out[i] = Some((o, std::mem::take(&mut r.history)));
        }
    }

    /// The run loop of [`crate::simulate::Run::run_with`], every lane at its
    /// own step, sample interval and end.
    #[inline(always)]
    fn run(&mut self, cancel: &Cancel) {
        let w = self.lanes.len();
        let mut scratch = (Vec::new(), Vec::new());
        while self.lanes.iter().any(LaneRun::active) {
            let t = L::from_fn(|l| self.k[l] as f64 * self.lanes[l].model.settings.dt);
            let failed = self.advance(t);
            let calm = self.calm();
            for l in 0..w {
                if self.lanes[l].active() {
                    self.after_step(l, failed[l], calm[l], cancel, &mut scratch);
                    self.k[l] += 1;
                    if self.lanes[l].outcome.is_some() {
                        self.collect(l);
                        self.refill(l);
                    }
                }
            }
        }
    }

    /// Lane `l` after its step `k` (0-based): a failure, a blow-up, a sample
    /// or its end, as [`crate::simulate::Run::run_with`] decides them.
    fn after_step(
        &mut self,
        l: usize,
        failed: Option<usize>,
        calm: bool,
        cancel: &Cancel,
        scratch: &mut (Vec<f64>, Vec<f64>),
    ) {
        let k = self.k[l];
        let settings = &self.lanes[l].model.settings;
        let (dt, n_steps, every) = (settings.dt, settings.n_steps, settings.sample_every);
        if let Some(index) = failed {
            let reason = SolverError::MassNotPositiveDefinite { index }.to_string();
            let t = k as f64 * dt;
            self.lanes[l].end(
                Outcome::Unstable {
                    t,
                    steps: k,
                    reason,
                },
                k,
            );
            return;
        }
        let t = (k + 1) as f64 * dt;
        self.lanes[l].state.t = t;
        if let Some(reason) = (!calm).then(|| self.blown_up(l, scratch)).flatten() {
            self.lanes[l].end(
                Outcome::Unstable {
                    t,
                    steps: k + 1,
                    reason,
                },
                k + 1,
            );
            return;
        }
        let last = k + 1 == n_steps;
        if (k + 1).is_multiple_of(every) || last {
            self.sample(l);
        }
        if (k + 1).is_multiple_of(CANCEL_CHECK_STEPS) && cancel.is_cancelled() {
            self.lanes[l].end(Outcome::Cancelled { t, steps: k + 1 }, k + 1);
        } else if last {
            self.lanes[l].end(Outcome::Completed { steps: n_steps }, n_steps);
        }
    }

    /// Parks lane `l`, which has no run left: back at its initial state
    /// with a zero step, so that it stays finite and calm (a blown-up lane
    /// would otherwise send every stage down the lane-by-lane paths).
    fn retire(&mut self, l: usize) {
        for i in 0..self.q.len() {
            self.q[i].set(l, self.reference[i].get(l));
            self.qd[i].set(l, self.qd0[i].get(l));
        }
        self.aux[l] = self.aux0[l];
        self.h.set(l, 0.0);
    }

    /// Whether each lane's state is surely not blown up, on lanes: every
    /// value finite and below 1e300 in magnitude (so that no sum of them
    /// overflows) and every translation within the bound. Lanes that are not
    /// calm get the scalar path's check ([`blown_up`]), which alone decides.
    #[inline(always)]
    fn calm(&self) -> [bool; 8] {
        let zero = L::splat(0.0);
        let (mut sum, mut big, mut worst) = (zero, zero, zero);
        let n = self.q.len();
        let (q, qd) = (&self.q[..n], &self.qd[..n]);
        let (r, m) = (&self.reference[..n], &self.translational[..n]);
        for i in 0..n {
            sum = sum + (q[i] + qd[i]);
            big = big.max(q[i].abs()).max(qd[i].abs());
            worst = worst.max((q[i] - r[i]).abs() * m[i]);
        }
        let mut calm = [false; 8];
        for (l, c) in calm.iter_mut().enumerate().take(L::W) {
            *c = sum.get(l).is_finite() && big.get(l) < 1e300 && worst.get(l) <= self.bound.get(l);
        }
        calm
    }

    /// The scalar path's blow-up check of lane `l` ([`blown_up`]).
    fn blown_up(&self, l: usize, (q, qd): &mut (Vec<f64>, Vec<f64>)) -> Option<String> {
        q.clear();
        q.extend(self.q.iter().map(|v| v.get(l)));
        qd.clear();
        qd.extend(self.qd.iter().map(|v| v.get(l)));
        let r = &self.lanes[l];
        blown_up(
            r.model.settings.blowup_bound,
            q,
            qd,
            &r.reference,
            &r.translational,
        )
    }

    /// Records lane `l`'s current state as a sample.
    fn sample(&mut self, l: usize) {
        let r = &mut self.lanes[l];
        for (s, v) in r.state.q.iter_mut().zip(&self.q) {
            *s = v.get(l);
        }
        for (s, v) in r.state.qd.iter_mut().zip(&self.qd) {
            *s = v.get(l);
        }
        r.state.aux = self.aux[l];
        let base = self
            .sys
            .base
            .iter()
            .map(|b| (b.0.get(l), b.1.get(l), b.2.get(l)));
        r.observe(base);
    }

    /// One RK4 step of every lane from its time `t` by its step `h`
    /// ([`crate::integrate::Rk4`]'s `advance`, lane by lane); the first
    /// failed block of each lane's evaluations.
    #[inline(always)]
    fn advance(&mut self, t: L) -> [Option<usize>; 8] {
        let h = self.h;
        let n = self.q.len();
        let w = self.lanes.len();
        let mut ka = [[[0.0f64; N_AUX]; 8]; 4];
        let mut failed = [None; 8];
        let c = [0.0, 0.5, 0.5, 1.0];
        for stage in 0..4 {
            let mut aux: [Aux; 8] = [[0.0; N_AUX]; 8];
            aux[..w].copy_from_slice(&self.aux);
            let (prev, cur) = self.kq.split_at_mut(stage);
            if stage > 0 {
                let a = L::splat(c[stage]) * h;
                let kqp: &[L] = if stage == 1 {
                    &self.qd
                } else {
                    &prev[stage - 1]
                };
                let (qs, vs) = (&mut self.qs[..n], &mut cur[0][..n]);
                let (q, qd, kq, kv) = (
                    &self.q[..n],
                    &self.qd[..n],
                    &kqp[..n],
                    &self.kv[stage - 1][..n],
                );
                for i in 0..n {
                    qs[i] = q[i] + a * kq[i];
                    vs[i] = qd[i] + a * kv[i];
                }
                for l in 0..w {
                    for i in 0..N_AUX {
                        aux[l][i] = self.aux[l][i] + a.get(l) * ka[stage - 1][l][i];
                    }
                }
            }
            let (qs, vs): (&[L], &[L]) = if stage == 0 {
                (&self.q, &self.qd)
            } else {
                (&self.qs, &self.kq[stage])
            };
            let ts = if stage == 0 {
                t
            } else {
                t + L::splat(c[stage]) * h
            };
            let p = self
                .sys
                .accelerations(&self.lanes, ts, qs, vs, &mut self.kv[stage]);
            for l in 0..w {
                failed[l] = failed[l].or(p.failed[l]);
                let powers = Powers {
                    external: p.external.get(l),
                    dissipated: p.dissipated.get(l),
                    neglected_inertia: p.neglected.get(l),
                };
                ka[stage][l] = aux_rates(self.lanes[l].model, ts.get(l), &aux[l], powers);
            }
        }
        let h6 = h / L::splat(6.0);
        let [_, k2, k3, k4] = &self.kq;
        let [v1, v2, v3, v4] = &self.kv;
        let (k2, k3, k4) = (&k2[..n], &k3[..n], &k4[..n]);
        let (v1, v2, v3, v4) = (&v1[..n], &v2[..n], &v3[..n], &v4[..n]);
        let (q, qd) = (&mut self.q[..n], &mut self.qd[..n]);
        let two = L::splat(2.0);
        for i in 0..n {
            q[i] = q[i] + h6 * (qd[i] + two * k2[i] + two * k3[i] + k4[i]);
            qd[i] = qd[i] + h6 * (v1[i] + two * v2[i] + two * v3[i] + v4[i]);
        }
        for l in 0..w {
            let h6 = h6.get(l);
            for i in 0..N_AUX {
                self.aux[l][i] +=
                    h6 * (ka[0][l][i] + 2.0 * ka[1][l][i] + 2.0 * ka[2][l][i] + ka[3][l][i]);
            }
        }
        failed
    }
}

impl<L: Lanes> LaneSystem<L> {
    /// The buffers of `top`'s chain, with the rows the loads of any of
    /// `models` act on; every lane's values are zero until
    /// [`LaneSystem::set_lane`].
    fn new(models: &[&Model], top: &Topology) -> LaneSystem<L> {
        let n_el = top.elements;
        let mut load_rows: Vec<usize> = models
            .iter()
            .flat_map(|m| {
                m.loads
                    .iter()
                    .flat_map(|ld| (0..3).map(move |a| 3 * ld.node + a))
            })
            .filter_map(|d| m_red(models[0], d))
            .collect();
        load_rows.sort_unstable();
        load_rows.dedup();
        let mut load_slot = vec![u32::MAX; 3 * n_el];
        for (i, &r) in load_rows.iter().enumerate() {
            load_slot[r] = i as u32;
        }
        let zero = L::default();
        let blk = |n| vec![[[zero; 3]; 3]; n];
        let k0 = KernelConsts {
            leo: zero,
            lrr: zero,
            lf: zero,
            ka: zero,
            kb1: zero,
            kb2: zero,
            kb3: zero,
            alpha: zero,
            beta: zero,
            me: [zero; KERNEL_MASS_ENTRIES.len()],
        };
        LaneSystem {
            strain: top.strain.clone(),
            has_bodies: !top.bodies.is_empty(),
            consts: vec![k0; n_el],
            local_mass: vec![[[zero; 6]; 6]; n_el],
            x0: [zero; 3],
            xd0: [zero; 3],
            cs: vec![(zero, zero); n_el + 1],
            base: vec![(zero, zero, zero); n_el + 1],
            load_buf: vec![[0.0; 8]; load_rows.len()],
            load_slot,
            load_rows,
            a: blk(2 * n_el),
            w: blk(n_el),
            sinv: blk(n_el),
        }
    }

    /// Lane `l`'s values from `model`: its element constants and local
    /// masses, and the clamp's state and every node's angle functions at
    /// the start (as [`Workspace::new`] has them).
    fn set_lane(&mut self, l: usize, model: &Model) {
        let ws = Workspace::new(model);
        for (e, c) in self.consts.iter_mut().enumerate() {
            let k = KernelConsts::of(&model.mesh.elements[e].props, &model.local_mass[e]);
            let pairs = [
                (&mut c.leo, k.leo),
                (&mut c.lrr, k.lrr),
                (&mut c.lf, k.lf),
                (&mut c.ka, k.ka),
                (&mut c.kb1, k.kb1),
                (&mut c.kb2, k.kb2),
                (&mut c.kb3, k.kb3),
                (&mut c.alpha, k.alpha),
                (&mut c.beta, k.beta),
            ];
            for (dst, v) in pairs {
                dst.set(l, v);
            }
            for (dst, v) in c.me.iter_mut().zip(k.me) {
                dst.set(l, v);
            }
        }
        for (dst, src) in self.local_mass.iter_mut().zip(&model.local_mass) {
            for a in 0..6 {
                for b in 0..6 {
                    dst[a][b].set(l, src[a][b]);
                }
            }
        }
        for d in 0..3 {
            self.x0[d].set(l, ws.x[d]);
            self.xd0[d].set(l, ws.xd[d]);
        }
        for (k, (cs, base)) in self.cs.iter_mut().zip(&mut self.base).enumerate() {
            cs.0.set(l, ws.cs[k].0);
            cs.1.set(l, ws.cs[k].1);
            base.0.set(l, ws.cs_base[k].0);
            base.1.set(l, ws.cs_base[k].1);
            base.2.set(l, ws.cs_base[k].2);
        }
    }

    /// Reduced accelerations `q̈` of every lane at its time `t`: the clamped
    /// chain path of [`crate::dynamics::accelerations`], lane by lane.
    #[inline(always)]
    fn accelerations(
        &mut self,
        lanes: &[LaneRun],
        t: L,
        q: &[L],
        qd: &[L],
        qdd: &mut [L],
    ) -> LanePowers<L> {
        let n_el = self.consts.len();
        let n = 3 * n_el;
        let (q, qd) = (&q[..n], &qd[..n]);
        // free nodes 1..=n_el: (cos, sin) from each lane's base
        for k in 1..=n_el {
            self.cs[k] = sin_cos_lanes(q[3 * k - 1], &mut self.base[k]);
        }
        self.assemble_chain();
        if self.has_bodies {
            self.add_body_masses(lanes);
        }
        let failed = factor_lanes(&self.a, &mut self.w, &mut self.sinv);
        let zero = L::splat(0.0);
        let (mut dissipated, mut neglected) = (zero, zero);
        let mut pending = [zero; 3];
        let (mut xi, mut vi) = (self.x0, self.xd0);
        for e in 0..n_el {
            let (xj, vj) = (node(q, e), node(qd, e));
            let x = [xi[0], xi[1], xi[2], xj[0], xj[1], xj[2]];
            let xd = [vi[0], vi[1], vi[2], vj[0], vj[1], vj[2]];
            let (k, cs) = (&self.consts[e], (self.cs[e], self.cs[e + 1]));
            let terms = element_terms(self.strain[e], k, &x, &xd, cs.0, cs.1);
            dissipated = dissipated + terms.dissipated;
            neglected = neglected + terms.neglected;
            let f = terms.force;
            if e > 0 {
                for a in 0..3 {
                    qdd[3 * (e - 1) + a] = pending[a] + f[a];
                }
            }
            pending = [f[3], f[4], f[5]];
            (xi, vi) = (xj, vj);
        }
        qdd[n - 3] = pending[0];
        qdd[n - 2] = pending[1];
        qdd[n - 1] = pending[2];
        let external = self.loads(lanes, t, q, qd, qdd);
        if self.has_bodies {
            dissipated = dissipated + self.body_forces(lanes, qd, qdd);
        }
        solve_lanes(&self.w, &self.sinv, &mut qdd[..n]);
        LanePowers {
            external,
            // the flexible joints' damping power (none here) is added as
            // the scalar path adds it
            dissipated: dissipated + zero,
            neglected,
            failed,
        }
    }

    /// Each lane's nodal loads into `qdd` ([`crate::dynamics::applied_forces`]
    /// lane by lane, in its order); their powers. The rows loads act on are
    /// read into arrays once, so that no lane is written alone.
    #[inline(always)]
    fn loads(&mut self, lanes: &[LaneRun], t: L, q: &[L], qd: &[L], qdd: &mut [L]) -> L {
        let mut rows = std::mem::take(&mut self.load_buf);
        for (row, &r) in rows.iter_mut().zip(&self.load_rows) {
            for (l, x) in row.iter_mut().enumerate().take(L::W) {
                *x = qdd[r].get(l);
            }
        }
        let mut power = [0.0f64; 8];
        for (l, r) in lanes.iter().enumerate() {
            let full = |v: &[L], x0: &[L; 3], d: usize| {
                if d < 3 {
                    x0[d].get(l)
                } else {
                    v[d - 3].get(l)
                }
            };
            let mut p = 0.0;
            for ld in &r.model.loads {
                let f = ld.force(t.get(l), full(q, &self.x0, 3 * ld.node + 2));
                for a in 0..3 {
                    let d = 3 * ld.node + a;
                    p += f[a] * full(qd, &self.xd0, d);
                    if d >= 3 {
                        rows[self.load_slot[d - 3] as usize][l] += f[a];
                    }
                }
            }
            power[l] = p;
        }
        for (row, &r) in rows.iter().zip(&self.load_rows) {
            qdd[r] = L::from_fn(|l| row[l]);
        }
        self.load_buf = rows;
        L::from_fn(|l| power[l])
    }

    /// The rigid bodies' mass matrices added to their nodes' diagonal
    /// blocks (`dynamics::add_body_masses` lane by lane; a body on the
    /// clamped node 0 adds nothing).
    fn add_body_masses(&mut self, lanes: &[LaneRun]) {
        for (l, r) in lanes.iter().enumerate() {
            for body in r.model.conventional.bodies.iter().filter(|b| b.node > 0) {
                let (c, s) = (self.cs[body.node].0.get(l), self.cs[body.node].1.get(l));
                let mb = body.mass_matrix(c, s);
                let blk = &mut self.a[2 * (body.node - 1)];
                for a in 0..3 {
                    for b in 0..=a {
                        blk[a][b].set(l, blk[a][b].get(l) + mb[a][b]);
                        if b < a {
                            blk[b][a].set(l, blk[b][a].get(l) + mb[a][b]);
                        }
                    }
                }
            }
        }
    }

    /// The rigid bodies' forces into `qdd` (`dynamics::body_forces` lane by
    /// lane, after the loads); their damping power.
    fn body_forces(&self, lanes: &[LaneRun], qd: &[L], qdd: &mut [L]) -> L {
        let mut power = [0.0f64; 8];
        for (l, r) in lanes.iter().enumerate() {
            let mut dissipated = 0.0;
            for body in &r.model.conventional.bodies {
                let k = body.node;
                let v: [f64; 3] = std::array::from_fn(|a| match k {
                    0 => self.xd0[a].get(l),
                    _ => qd[3 * (k - 1) + a].get(l),
                });
                let cs = (self.cs[k].0.get(l), self.cs[k].1.get(l));
                let state = body_state_at(body, cs, &v);
                dissipated = body_node_forces(body, &state, &v, &[0.0; 3], dissipated, |a, f| {
                    if k > 0 {
                        let d = &mut qdd[3 * (k - 1) + a];
                        d.set(l, d.get(l) + f);
                    }
                });
            }
            power[l] = dissipated;
        }
        L::from_fn(|l| power[l])
    }

    /// Eqs. (2)–(4) into the chain's blocks, in the order of
    /// `BlockTri::assemble_chain` (one block live at a time).
    #[inline(always)]
    fn assemble_chain(&mut self) {
        let n_el = self.consts.len();
        let (cs, lm, a) = (&self.cs, &self.local_mass, &mut self.a);
        let mut d = rotated_block(&lm[0], 3, 3, cs[0].0, cs[0].1);
        for e in 1..n_el {
            let ((c, s), me) = (cs[e], &lm[e]);
            let bi = rotated_block(me, 0, 0, c, s);
            let dk = &mut a[2 * e - 2];
            for r in 0..3 {
                for k in 0..3 {
                    dk[r][k] = d[r][k] + bi[r][k];
                }
            }
            a[2 * e + 1] = rotated_block(me, 3, 0, c, s);
            d = rotated_block(me, 3, 3, c, s);
        }
        a[2 * n_el - 2] = d;
    }
}

/// Node `e + 1`'s three values in the reduced vector `v`.
#[inline(always)]
fn node<L: Lanes>(v: &[L], e: usize) -> [L; 3] {
    [v[3 * e], v[3 * e + 1], v[3 * e + 2]]
}

/// The reduced coordinate of full coordinate `d` of `model`, if free.
fn m_red(model: &Model, d: usize) -> Option<usize> {
    let r = model.reduction.full_to_red[d];
    (r != FIXED).then_some(r as usize)
}

/// [`sin_cos_near`] lane by lane: the series about each lane's base, on
/// lanes when every lane is within [`NEAR_ANGLE`] of its base (the same
/// operations), else lane by lane.
#[inline(always)]
fn sin_cos_lanes<L: Lanes>(theta: L, base: &mut (L, L, L)) -> (L, L) {
    let d = theta - base.0;
    if (0..L::W).all(|l| d.get(l).abs() <= NEAR_ANGLE) {
        let one = L::splat(1.0);
        let d2 = d * d;
        let sd = d * (one - d2 * L::splat(1.0 / 6.0) * (one - d2 * L::splat(1.0 / 20.0)));
        let cd = one - d2 * L::splat(0.5) * (one - d2 * L::splat(1.0 / 12.0));
        let (cb, sb) = (base.1, base.2);
        return (cb * cd - sb * sd, sb * cd + cb * sd);
    }
    let (mut c, mut s) = ([0.0f64; 8], [0.0f64; 8]);
    let mut b = [(0.0f64, 0.0f64, 0.0f64); 8];
    for l in 0..L::W {
        b[l] = (base.0.get(l), base.1.get(l), base.2.get(l));
        (c[l], s[l]) = sin_cos_near(theta.get(l), &mut b[l]);
    }
    *base = (
        L::from_fn(|l| b[l].0),
        L::from_fn(|l| b[l].1),
        L::from_fn(|l| b[l].2),
    );
    (L::from_fn(|l| c[l]), L::from_fn(|l| s[l]))
}

/// The element kernel of measure `strain` on lanes ([`Lanes::element_terms`]).
#[inline(always)]
fn element_terms<L: Lanes>(
    strain: AxialStrain,
    k: &KernelConsts<L>,
    q: &[L; 6],
    qd: &[L; 6],
    csi: (L, L),
    csj: (L, L),
) -> StageTerms<L> {
    match strain {
        AxialStrain::Paper => L::element_terms::<PaperStrain>(k, q, qd, csi, csj),
        AxialStrain::Chord => L::element_terms::<ChordStrain>(k, q, qd, csi, csj),
    }
}

/// Block LDLᵀ of the block-tridiagonal `a` (diagonal blocks at `2k`,
/// sub-diagonal at `2k + 1`) lane by lane: `BlockTri::factor3`'s
/// operations in its order, the inverse of each Schur complement as its
/// adjugate times the reciprocal of its determinant. Returns, for each lane,
/// the first block whose complement is not positive definite (whose lane
/// values are then meaningless).
#[inline(always)]
pub fn factor_lanes<L: Lanes>(
    a: &[[[L; 3]; 3]],
    w: &mut [[[L; 3]; 3]],
    sinv: &mut [[[L; 3]; 3]],
) -> [Option<usize>; 8] {
    let nb = w.len();
    let mut failed = [None; 8];
    let zero = L::splat(0.0);
    let mut adj = [[zero; 3]; 3];
    let mut r = zero;
    for k in 0..nb {
        let d = &a[2 * k];
        let (mut s00, mut s10, mut s11) = (d[0][0], d[1][0], d[1][1]);
        let (mut s20, mut s21, mut s22) = (d[2][0], d[2][1], d[2][2]);
        if k > 0 {
            let l = &a[2 * k + 1];
            // la = l·adj, row by row
            let mut la = [[zero; 3]; 3];
            for i in 0..3 {
                for c in 0..3 {
                    la[i][c] = (l[i][0] * adj[0][c] + l[i][1] * adj[1][c]) + l[i][2] * adj[2][c];
                }
            }
            s00 = s00 - row_dot(&la[0], &l[0]) * r;
            s10 = s10 - row_dot(&la[1], &l[0]) * r;
            s11 = s11 - row_dot(&la[1], &l[1]) * r;
            s20 = s20 - row_dot(&la[2], &l[0]) * r;
            s21 = s21 - row_dot(&la[2], &l[1]) * r;
            s22 = s22 - row_dot(&la[2], &l[2]) * r;
            scale(&la, r, &mut w[k]);
        }
        let c00 = s11 * s22 - s21 * s21;
        let c10 = s20 * s21 - s10 * s22;
        let c20 = s10 * s21 - s20 * s11;
        let c11 = s00 * s22 - s20 * s20;
        let c21 = s10 * s20 - s00 * s21;
        let c22 = s00 * s11 - s10 * s10;
        let det = s00 * c00 + s10 * c10 + s20 * c20;
        // lanes where s00, c22 and det are all > 0 (as the scalar check)
        let ok = s00.positive_mask() & c22.positive_mask() & det.positive_mask();
        if ok != (1 << L::W) - 1 {
            for (l, f) in failed.iter_mut().enumerate().take(L::W) {
                if f.is_none() && ok & (1 << l) == 0 {
                    *f = Some(3 * k);
                }
            }
        }
        r = L::splat(1.0) / det;
        adj = [[c00, c10, c20], [c10, c11, c21], [c20, c21, c22]];
        scale(&adj, r, &mut sinv[k]);
    }
    failed
}

/// `(a₀b₀ + a₁b₁) + a₂b₂`. Lane arithmetic lives in `#[inline(always)]`
/// functions, not closures: a closure that is not inlined would not inherit
/// the AVX of the function the lanes run in ([`crate::lanes::F4`]).
#[inline(always)]
fn row_dot<L: Lanes>(a: &[L; 3], b: &[L; 3]) -> L {
    (a[0] * b[0] + a[1] * b[1]) + a[2] * b[2]
}

/// `((−0 + a₀v₀) + a₁v₁) + a₂v₂`, as the scalar sweep sums.
#[inline(always)]
fn sum_dot<L: Lanes>(a: &[L; 3], v: &[L; 3]) -> L {
    ((L::splat(-0.0) + a[0] * v[0]) + a[1] * v[1]) + a[2] * v[2]
}

/// `m·v` by [`sum_dot`].
#[inline(always)]
fn matvec<L: Lanes>(m: &[[L; 3]; 3], v: &[L; 3]) -> [L; 3] {
    [sum_dot(&m[0], v), sum_dot(&m[1], v), sum_dot(&m[2], v)]
}

/// `out = m·r`.
#[inline(always)]
fn scale<L: Lanes>(m: &[[L; 3]; 3], r: L, out: &mut [[L; 3]; 3]) {
    for i in 0..3 {
        for j in 0..3 {
            out[i][j] = m[i][j] * r;
        }
    }
}

/// Solves `M·x = b` in place after [`factor_lanes`]: `BlockTri::sweep`'s
/// forward and backward substitution, lane by lane.
#[inline(always)]
pub fn solve_lanes<L: Lanes>(w: &[[[L; 3]; 3]], sinv: &[[[L; 3]; 3]], x: &mut [L]) {
    let nb = w.len();
    let (zb, _) = x.as_chunks_mut::<3>();
    let zb = &mut zb[..nb];
    let mut prev = zb[0];
    for k in 1..nb {
        let mut cur = zb[k];
        for i in 0..3 {
            cur[i] = cur[i] - sum_dot(&w[k][i], &prev);
        }
        zb[k] = cur;
        prev = cur;
    }
    let mut next = matvec(&sinv[nb - 1], &prev);
    zb[nb - 1] = next;
    for k in (0..nb - 1).rev() {
        let wn = &w[k + 1];
        let mut t = matvec(&sinv[k], &zb[k]);
        for i in 0..3 {
            let col = [wn[0][i], wn[1][i], wn[2][i]];
            t[i] = t[i] - sum_dot(&col, &next);
        }
        next = t;
        zb[k] = next;
    }
}
