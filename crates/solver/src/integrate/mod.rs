//! The method side of time integration: fixed-step integrators that advance
//! any [`SecondOrderSystem`] from one [`State`] to the next.
//!
//! * [`Rk4`] — classic fourth-order Runge–Kutta, the paper's method
//!   (explicit; its stability limit is Table III's);
//! * [`GeneralizedAlpha`] — Chung & Hulbert's generalized-α method in the
//!   form of Arnold & Brüls (2007), second order, implicit, with numerical
//!   damping of the high frequencies set by the spectral radius ρ∞ and solved
//!   by modified Newton ([`newton`]).
//!
//! An integrator owns its buffers (allocated once, for the system's size);
//! [`Integrator::step`] allocates nothing.

pub mod generalized_alpha;
pub mod newton;
mod rk4;

pub use generalized_alpha::GeneralizedAlpha;
pub use rk4::Rk4;

use crate::error::SolverError;
use crate::system::{Aux, SecondOrderSystem, DISSIPATED, EXTERNAL_WORK, NEGLECTED_INERTIA_WORK};

/// State of a run in reduced coordinates: `{t, q, q̇, aux}`.
#[derive(Clone, Debug, PartialEq)]
pub struct State {
    /// Time (s).
    pub t: f64,
    /// Reduced coordinates.
    pub q: Vec<f64>,
    /// Reduced velocities.
    pub qd: Vec<f64>,
    /// Auxiliary states ([`crate::system::Aux`]): the work integrals and
    /// eq. (15)'s rigid system.
    pub aux: Aux,
    /// Kinetic plus strain energy at t = 0 (J), the reference of the energy
    /// balance (constant during a run).
    pub initial_energy: f64,
}

impl State {
    /// Work done by external loads and actuators since t = 0 (J).
    pub fn external_work(&self) -> f64 {
        self.aux[EXTERNAL_WORK]
    }

    /// Energy dissipated by damping since t = 0 (J).
    pub fn dissipated(&self) -> f64 {
        self.aux[DISSIPATED]
    }

    /// Work of the neglected velocity-dependent inertia since t = 0 (J):
    /// `KE + U − W_ext + W_diss − W_M` is constant but for the integrator's
    /// own dissipation.
    pub fn neglected_inertia_work(&self) -> f64 {
        self.aux[NEGLECTED_INERTIA_WORK]
    }
}

/// Counts of the work an integrator did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Stats {
    /// Steps taken.
    pub steps: u64,
    /// Evaluations of the accelerations, finite differences included.
    pub evaluations: u64,
    /// Newton iterations (implicit methods).
    pub newton_iterations: u64,
    /// Iteration matrices built and factored (implicit methods).
    pub factorizations: u64,
    /// Steps (or parts of steps) that were halved because their Newton
    /// iteration failed (implicit methods).
    pub split_steps: u64,
}

/// The integrator a model runs with, resolved from its scenario.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Method {
    /// [`Rk4`].
    Rk4,
    /// [`GeneralizedAlpha`] with spectral radius ρ∞ and a Newton policy.
    GeneralizedAlpha {
        /// ρ∞ ∈ [0, 1].
        spectral_radius: f64,
        /// Tolerance and iteration limit.
        policy: newton::Policy,
    },
}

impl Method {
    /// The method of a scenario's `[simulation]` table.
    pub fn of(s: &crate::scenario::Simulation) -> Method {
        match s.integrator {
            crate::scenario::IntegratorChoice::Rk4 => Method::Rk4,
            crate::scenario::IntegratorChoice::GeneralizedAlpha => Method::GeneralizedAlpha {
                spectral_radius: s.spectral_radius,
                policy: newton::Policy::new(s.newton_tolerance, s.max_iterations as usize),
            },
        }
    }
}

/// A fixed-step integrator.
pub trait Integrator {
    /// Prepares the first step from the initial state (an implicit method
    /// evaluates the initial accelerations).
    fn start<S: SecondOrderSystem>(&mut self, sys: &mut S, s: &State) -> Result<(), SolverError>;

    /// Advances `s` by one step `h` (s). A step that cannot be completed
    /// leaves `s` unspecified and returns the error: a non-converged Newton
    /// iteration is [`SolverError::NotConverged`].
    fn step<S: SecondOrderSystem>(
        &mut self,
        sys: &mut S,
        s: &mut State,
        h: f64,
    ) -> Result<(), SolverError>;

    /// The work done so far.
    fn stats(&self) -> Stats;
}

/// How close (s) a jump of the forcing must be to a step's start or end to
/// count as on it, for a step `h` ending at `t1`: a billionth of the step,
/// and at least four roundings of `t1` (below half a rounding, `t1 + close`
/// would round back to `t1`, and a jump exactly at a step's end would take
/// the step without the left limit: with `h` below about 5e-8 s at
/// t = 0.5 s).
#[inline]
pub(crate) fn jump_tolerance(t1: f64, h: f64) -> f64 {
    (1e-9 * h).max(4.0 * f64::EPSILON * t1.abs())
}
