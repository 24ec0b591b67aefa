//! The proposed formulation (section 2): every joint and support is in the
//! reduction `x = T·q + x_fixed + g(t)`, so the system is an ODE in `q`.

use super::{Aux, Core, ModelSystem, SecondOrderSystem};
use crate::dynamics::Workspace;
use crate::error::SolverError;
use crate::model::Model;

/// The proposed formulation of a model as a second-order system.
#[derive(Debug)]
pub struct Proposed<'m>(Core<'m>);

impl<'m> Proposed<'m> {
    /// The system of `model`, with its own scratch.
    pub fn new(model: &'m Model) -> Proposed<'m> {
        Proposed(Core::new(model))
    }
}

impl SecondOrderSystem for Proposed<'_> {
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

    fn scale(&self, i: usize) -> f64 {
        self.0.scale[i]
    }
}

impl ModelSystem for Proposed<'_> {
    fn workspace(&self) -> &Workspace {
        &self.0.ws
    }
}
