//! The conventional formulation (section 3, Fig. 5b): rigid zones as rigid
//! bodies on the end nodes of the flexible part, joints and the pinned base
//! kept as equations `Φ(x) = 0`. Each evaluation solves the index-1
//! augmented system ([`crate::dae::constrain_accelerations`], called from
//! [`crate::dynamics::accelerations`]); after each step the state is projected
//! onto the constraints ([`crate::dae::project`]), which records the residual
//! it found (the `constraint_violation` signal).

use super::{Aux, Core, ModelSystem, SecondOrderSystem};
use crate::dynamics::Workspace;
use crate::error::SolverError;
use crate::model::Model;

/// The conventional formulation of a model as a constrained second-order
/// system.
#[derive(Debug)]
pub struct Conventional<'m>(Core<'m>);

impl<'m> Conventional<'m> {
    /// The system of `model`, with its own scratch.
    pub fn new(model: &'m Model) -> Conventional<'m> {
        Conventional(Core::new(model))
    }
}

impl SecondOrderSystem for Conventional<'_> {
    fn dofs(&self) -> usize {
        self.0.scale.len()
    }

    #[inline]
    fn accelerations(
        &mut self,
        t: f64,
        q: &[f64],
        qd: &[f64],
        aux: &Aux,
        qdd: &mut [f64],
    ) -> Result<Aux, SolverError> {
        self.0.accelerations(t, q, qd, aux, qdd)
    }

    fn after_step(&mut self, t: f64, q: &mut [f64], qd: &mut [f64]) -> Result<(), SolverError> {
        let core = &mut self.0;
        if core.model.constrained() {
            crate::dae::project(core.model, &mut core.ws, t, q, qd)?;
        }
        Ok(())
    }

    fn jump(&mut self, t: f64, q: &[f64], qd: &[f64], aux: &mut Aux) {
        self.0.jump(t, q, qd, aux);
    }

    fn scale(&self, i: usize) -> f64 {
        self.0.scale[i]
    }

    fn take_constraint_violation(&mut self) -> f64 {
        std::mem::take(&mut self.0.ws.dae.max_violation)
    }
}

impl ModelSystem for Conventional<'_> {
    fn workspace(&self) -> &Workspace {
        &self.0.ws
    }
}
