//! The physics side of time integration: a second-order system
//! `M_r(q)·q̈ = F_r(q, q̇, t)` in reduced coordinates, with auxiliary
//! first-order states integrated beside it (after diffsol's split of the
//! equations from the solver and Chrono's `ChIntegrableIIorder`).
//!
//! A system owns its scratch and borrows the immutable [`Model`]; an
//! integrator ([`crate::integrate`]) advances any type implementing
//! [`SecondOrderSystem`], and a run ([`crate::simulate::Run`]) is generic over
//! both, so the hot path is monomorphic. The two formulations are two types:
//! [`Proposed`] (section 2: rigid zones inside the elements, joints by the
//! reduction) and [`Conventional`] (section 3, Fig. 5b: rigid bodies and
//! joint equations, with the projection after each step).

mod conventional;
mod mass_form;
mod proposed;

pub use conventional::Conventional;
pub use proposed::Proposed;

use crate::dynamics::Workspace;
use crate::error::SolverError;
use crate::model::Model;

/// Number of auxiliary states.
pub const N_AUX: usize = 5;

/// Auxiliary states `(W_ext, W_diss, W_M, θ_rigid, ω_rigid)`, or their rates.
pub type Aux = [f64; N_AUX];

/// Index of the work of external loads and actuators, `∫P_ext dt` (J).
pub const EXTERNAL_WORK: usize = 0;
/// Index of the energy dissipated by damping, `∫P_diss dt` (J).
pub const DISSIPATED: usize = 1;
/// Index of the work of the neglected velocity-dependent inertia,
/// `∫½·ẋᵀ·Ṁ·ẋ dt` (J).
pub const NEGLECTED_INERTIA_WORK: usize = 2;
/// Index of eq. (15)'s rigid angle, relative to the base angle (rad).
pub const RIGID_ANGLE: usize = 3;
/// Index of eq. (15)'s rigid rate (rad/s).
pub const RIGID_RATE: usize = 4;

/// A second-order system in reduced coordinates, seen by the integrators.
pub trait SecondOrderSystem {
    /// Number of reduced coordinates.
    fn dofs(&self) -> usize;

    /// The accelerations `q̈ = M_r⁻¹·F_r(q, q̇, t)` into `qdd`, and the rates
    /// of the auxiliary states `aux` (returned).
    fn accelerations(
        &mut self,
        t: f64,
        q: &[f64],
        qd: &[f64],
        aux: &Aux,
        qdd: &mut [f64],
    ) -> Result<Aux, SolverError>;

    /// Called after every accepted step at its end time `t`; may move the
    /// state (the conventional formulation projects it onto its constraints).
    fn after_step(&mut self, _t: f64, _q: &mut [f64], _qd: &mut [f64]) -> Result<(), SolverError> {
        Ok(())
    }

    /// Called by the integrators when a step ends at a jump of the forcing
    /// at `t` ([`crate::model::Model::jumps`]), with the state there; may
    /// change the aux states. A prescribed motion whose `φ̇` jumps (a table's
    /// points, a hold after a nonzero last rate) changes the kinetic energy
    /// without a force doing work — the model drops the impulse that would
    /// cause the jump — and the systems book that change,
    /// `KE(t⁺) − KE(t⁻)`, into the external work, so the energy balance
    /// closes.
    fn jump(&mut self, _t: f64, _q: &[f64], _qd: &[f64], _aux: &mut Aux) {}

    /// Scale of coordinate `i` for convergence tests and finite-difference
    /// increments: a length (m) for translations, 1 for angles (rad).
    fn scale(&self, i: usize) -> f64;

    /// Implicit methods: the residual of the equations of motion at the
    /// accelerations `x` into `out` (its zero is the solution), and the aux
    /// rates. The default is the accelerations' form `A(q, q̇, t) − x`; a
    /// system with its own iteration matrix
    /// ([`SecondOrderSystem::iteration_matrix`]) may use another form with
    /// the same zero (the proposed formulation: forces, `F − M·ẍ`).
    fn residual(
        &mut self,
        t: f64,
        q: &[f64],
        qd: &[f64],
        aux: &Aux,
        x: &[f64],
        out: &mut [f64],
    ) -> Result<Aux, SolverError> {
        let rates = self.accelerations(t, q, qd, aux, out)?;
        for (o, x) in out.iter_mut().zip(x) {
            *o -= x;
        }
        Ok(rates)
    }

    /// Implicit methods: builds and factors the iteration matrix of
    /// [`SecondOrderSystem::residual`], `S = −d residual/d x` when `x` moves
    /// `q` by `c_q·Δx` and `q̇` by `c_v·Δx`, at `(t, q, q̇, x)`; `exact` asks
    /// for `S` itself rather than a cheaper approximation. Returns the
    /// evaluations it took, or `None` for a system without a matrix of its
    /// own (the integrator then builds the accelerations' form by
    /// differences).
    #[allow(clippy::too_many_arguments)]
    fn iteration_matrix(
        &mut self,
        _t: f64,
        _q: &[f64],
        _qd: &[f64],
        _aux: &Aux,
        _x: &[f64],
        _c: (f64, f64),
        _exact: bool,
    ) -> Option<Result<u64, SolverError>> {
        None
    }

    /// Solves `S·Δ = r` in place with the matrix of the last
    /// [`SecondOrderSystem::iteration_matrix`] that returned `Some`.
    fn solve_iteration(&mut self, _r: &mut [f64]) {}

    /// The largest constraint residual seen by [`SecondOrderSystem::after_step`]
    /// since the last call (m), which resets it; 0 without constraints.
    fn take_constraint_violation(&mut self) -> f64 {
        0.0
    }
}

/// A system built on a [`Model`], whose scratch a run's observation may read.
pub trait ModelSystem: SecondOrderSystem {
    /// The system's scratch, read-only.
    fn workspace(&self) -> &Workspace;
}

/// The parts both formulations share: the model, the run's scratch, and the
/// per-coordinate scales.
#[derive(Debug)]
struct Core<'m> {
    model: &'m Model,
    ws: Workspace,
    scale: Vec<f64>,
}

impl<'m> Core<'m> {
    fn new(model: &'m Model) -> Core<'m> {
        let b = &model.scenario.base;
        let length = model.scenario.total_length() + b.x.abs() + b.y.abs();
        let scale = model
            .reduction
            .red_to_full
            .iter()
            .map(|d| if d % 3 == 2 { 1.0 } else { length })
            .collect();
        Core {
            model,
            ws: Workspace::new(model),
            scale,
        }
    }

    /// Eq. (1) through [`crate::dynamics::accelerations`], and eq. (15)'s
    /// rigid system `J·θ̈ = T_hub(t) − α·J·θ̇` beside it.
    #[inline(always)]
    fn accelerations(
        &mut self,
        t: f64,
        q: &[f64],
        qd: &[f64],
        aux: &Aux,
        qdd: &mut [f64],
    ) -> Result<Aux, SolverError> {
        let p = crate::dynamics::accelerations(self.model, &mut self.ws, t, q, qd, qdd)?;
        Ok(self.aux_rates(t, aux, p))
    }

    /// [`SecondOrderSystem::jump`]: the kinetic-energy change across the
    /// jump of the driven velocities at `t` into the external work (nothing
    /// without motions eliminated in the reduction).
    fn jump(&mut self, t: f64, q: &[f64], qd: &[f64], aux: &mut Aux) {
        if self.model.reduction.driven.is_empty() {
            return;
        }
        let left = t - 4.0 * f64::EPSILON * t.abs();
        let (before, _) = crate::dynamics::energies(self.model, &mut self.ws, left, q, qd);
        let (after, _) = crate::dynamics::energies(self.model, &mut self.ws, t, q, qd);
        aux[EXTERNAL_WORK] += after - before;
    }

    /// The aux rates from the powers of an evaluation at `t`.
    #[inline]
    fn aux_rates(&self, t: f64, aux: &Aux, p: crate::dynamics::Powers) -> Aux {
        aux_rates(self.model, t, aux, p)
    }
}

/// The rates of the auxiliary states at `t` from the powers `p` of an
/// evaluation of `model`'s accelerations: the three work integrals, and eq.
/// (15)'s rigid system `J·θ̈ = T_hub(t) − α·J·θ̇`.
#[inline]
pub(crate) fn aux_rates(model: &Model, t: f64, aux: &Aux, p: crate::dynamics::Powers) -> Aux {
    let mut rates = [p.external, p.dissipated, p.neglected_inertia, 0.0, 0.0];
    if let Some(re) = &model.rigid_equivalent {
        let w = aux[RIGID_RATE];
        let torque = re
            .actuator
            .map_or(0.0, |a| model.actuators[a].prescribed_torque(t));
        rates[RIGID_ANGLE] = w;
        rates[RIGID_RATE] = torque / re.j - re.alpha * w;
    }
    rates
}
