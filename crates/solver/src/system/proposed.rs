//! The proposed formulation (section 2): every joint and support is in the
//! reduction `x = T·q + x_fixed + g(t)`, so the system is an ODE in `q`. For
//! implicit methods its residual is the force balance and its iteration
//! matrix has the mass matrix's sparsity ([`super::mass_form`]).

use super::mass_form::MassForm;
use super::{Aux, Core, ModelSystem, SecondOrderSystem};
use crate::dynamics::{force_residual, Workspace};
use crate::error::SolverError;
use crate::model::Model;

/// The proposed formulation of a model as a second-order system.
#[derive(Debug)]
pub struct Proposed<'m> {
    core: Core<'m>,
    /// The implicit methods' matrix, made at their first use.
    mass_form: Option<Box<MassForm>>,
}

impl<'m> Proposed<'m> {
    /// The system of `model`, with its own scratch.
    pub fn new(model: &'m Model) -> Proposed<'m> {
        Proposed {
            core: Core::new(model),
            mass_form: None,
        }
    }
}

impl SecondOrderSystem for Proposed<'_> {
    fn dofs(&self) -> usize {
        self.core.scale.len()
    }

    #[inline(always)]
    fn accelerations(
        &mut self,
        t: f64,
        q: &[f64],
        qd: &[f64],
        aux: &Aux,
        qdd: &mut [f64],
    ) -> Result<Aux, SolverError> {
        self.core.accelerations(t, q, qd, aux, qdd)
    }

    fn residual(
        &mut self,
        t: f64,
        q: &[f64],
        qd: &[f64],
        aux: &Aux,
        x: &[f64],
        out: &mut [f64],
    ) -> Result<Aux, SolverError> {
        let core = &mut self.core;
        let p = force_residual(core.model, &mut core.ws, t, q, qd, x, out);
        Ok(core.aux_rates(t, aux, p))
    }

    fn iteration_matrix(
        &mut self,
        t: f64,
        q: &[f64],
        qd: &[f64],
        _aux: &Aux,
        x: &[f64],
        c: (f64, f64),
        exact: bool,
    ) -> Option<Result<u64, SolverError>> {
        let core = &mut self.core;
        let mf = self
            .mass_form
            .get_or_insert_with(|| Box::new(MassForm::new(core.model)));
        let (model, ws, scale) = (core.model, &mut core.ws, &core.scale[..]);
        Some(mf.build(model, ws, scale, t, (q, qd, x), c, exact))
    }

    fn solve_iteration(&mut self, r: &mut [f64]) {
        if let Some(mf) = &mut self.mass_form {
            mf.solve(r);
        }
    }

    fn jump(&mut self, t: f64, q: &[f64], qd: &[f64], aux: &mut Aux) {
        self.core.jump(t, q, qd, aux);
    }

    fn scale(&self, i: usize) -> f64 {
        self.core.scale[i]
    }
}

impl ModelSystem for Proposed<'_> {
    fn workspace(&self) -> &Workspace {
        &self.core.ws
    }
}
