//! The iteration matrix of the proposed formulation in mass form: the
//! residual is the force balance `G(x) = Tᵀ·(F − M·ẍ)`
//! ([`crate::dynamics::force_residual`]) and
//!
//! ```text
//! S = −dG/dx = M + c_q·(K_t + ∂(M·ẍ)/∂q) + c_v·C_t
//! ```
//!
//! with `K_t = −∂F/∂q` and `C_t = −∂F/∂q̇` the tangent stiffness and damping
//! of every force of the model (elements, flexible joints, actuators,
//! follower loads). `S` has the sparsity of the mass matrix, so it is built
//! by differences of `G` with the columns grouped: two coordinates share an
//! evaluation when no row depends on both (a distance-2 colouring of the
//! coupling graph, computed once), which takes 9 evaluations for a chain of
//! node blocks whatever its length. It is symmetrized (the non-symmetric
//! parts, `∂(M·ẍ)/∂q` and follower loads, are small beside `M` and `K_t`;
//! modified Newton only needs an approximation) and factored by the mass
//! matrix's own solver (block-tridiagonal, banded or dense). `exact` asks for
//! the unsymmetrized matrix, factored by a dense LU: the fallback when the
//! approximation does not converge or is not positive definite.

use crate::dynamics::{element_coords, expand_state, force_residual, Workspace};
use crate::element::iteration_block;
use crate::error::SolverError;
use crate::integrate::newton::{DenseLu, FD_INCREMENT};
use crate::linalg::MassMatrix;
use crate::model::{Model, FIXED};
use crate::scenario::ActuatorKind;

/// Storage and the colouring of the mass-form iteration matrix, sized once.
#[derive(Debug)]
pub(super) struct MassForm {
    /// Rows of each column's structural non-zeros.
    rows: Vec<Vec<u32>>,
    /// Groups of columns evaluated together.
    colours: Vec<Vec<u32>>,
    /// The matrix assembled from its parts, and its factor.
    s: MassMatrix,
    /// The matrix, dense row-major, and its LU (the exact fallback).
    dense: Vec<f64>,
    lu: DenseLu,
    use_lu: bool,
    g0: Vec<f64>,
    g1: Vec<f64>,
    q: Vec<f64>,
    qd: Vec<f64>,
    x: Vec<f64>,
    tmp: Vec<f64>,
}

impl MassForm {
    pub(super) fn new(model: &Model) -> MassForm {
        let n = model.n_red();
        let rows = coupling(model);
        let colours = colour(&rows);
        let red = &model.reduction;
        let s = MassMatrix::for_elements(
            model.settings.mass_solver,
            n,
            red.bandwidth,
            &red.blocks,
            &red.element_dofs,
        );
        let z = || vec![0.0; n];
        MassForm {
            rows,
            colours,
            s,
            dense: vec![0.0; n * n],
            lu: DenseLu::new(n),
            use_lu: false,
            g0: z(),
            g1: z(),
            q: z(),
            qd: z(),
            x: z(),
            tmp: z(),
        }
    }

    /// Builds and factors `S` at `(t, q, q̇, x)`: assembled from its parts
    /// ([`MassForm::factor_parts`]), or with `exact` (or when those are not
    /// positive definite) by differences and a dense LU. Returns the
    /// evaluations of the residual it took.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn build(
        &mut self,
        model: &Model,
        ws: &mut Workspace,
        scale: &[f64],
        t: f64,
        (q, qd, x): (&[f64], &[f64], &[f64]),
        (c_q, c_v): (f64, f64),
        exact: bool,
    ) -> Result<u64, SolverError> {
        self.use_lu = exact
            || self
                .factor_parts(model, ws, t, (q, qd), (c_q, c_v))
                .is_err();
        if !self.use_lu {
            return Ok(0);
        }
        let n = q.len();
        force_residual(model, ws, t, q, qd, x, &mut self.g0);
        self.dense.iter_mut().for_each(|v| *v = 0.0);
        for colour in &self.colours {
            self.q.copy_from_slice(q);
            self.qd.copy_from_slice(qd);
            self.x.copy_from_slice(x);
            for &j in colour {
                let j = j as usize;
                let eps = FD_INCREMENT * scale[j].max(q[j].abs()) / c_q;
                self.q[j] += c_q * eps;
                self.qd[j] += c_v * eps;
                self.x[j] += eps;
            }
            force_residual(model, ws, t, &self.q, &self.qd, &self.x, &mut self.g1);
            for &j in colour {
                let j = j as usize;
                let eps = self.x[j] - x[j];
                for &i in &self.rows[j] {
                    let i = i as usize;
                    self.dense[i * n + j] = -(self.g1[i] - self.g0[i]) / eps;
                }
            }
        }
        for i in 0..n {
            for j in 0..n {
                *self.lu.at(i, j) = self.dense[i * n + j];
            }
        }
        self.lu.factor()?;
        Ok(1 + self.colours.len() as u64)
    }

    /// The approximation of `S` assembled from its parts at `(t, q)`: each
    /// element's [`crate::element::iteration_block`], the flexible joints'
    /// spring and damper, the PD actuators' gains; factored by the mass
    /// matrix's solver.
    fn factor_parts(
        &mut self,
        model: &Model,
        ws: &mut Workspace,
        t: f64,
        (q, qd): (&[f64], &[f64]),
        (c_q, c_v): (f64, f64),
    ) -> Result<(), SolverError> {
        expand_state(model, ws, t, q, qd);
        self.s.clear();
        for (e, el) in model.mesh.elements.iter().enumerate() {
            let qe = element_coords(el.node_i, el.node_j, &ws.x);
            let ve = element_coords(el.node_i, el.node_j, &ws.xd);
            let (me, c) = (&model.local_mass[e], (c_q, c_v));
            let block = iteration_block(&el.props, me, &qe, &ve, c);
            self.s
                .add_element(e, &model.reduction.element_dofs[e], &block);
        }
        let red = &model.reduction.full_to_red;
        let s = &mut self.s;
        for fj in &model.flexible_joints {
            let v = c_q * fj.stiffness + c_v * fj.damping;
            for c in 0..2 {
                add_pair(s, red[3 * fj.node_a + c], red[3 * fj.node_b + c], v);
            }
        }
        for act in model
            .actuators
            .iter()
            .filter(|a| a.kind == ActuatorKind::Pd)
        {
            let v = c_q * act.kp + c_v * act.kd;
            let stator = act.stator.map_or(FIXED, |st| red[3 * st + 2]);
            add_pair(s, stator, red[3 * act.rotor + 2], v);
        }
        self.s.factor()
    }

    /// `S·Δ = r` in place.
    pub(super) fn solve(&mut self, r: &mut [f64]) {
        if self.use_lu {
            self.lu.solve(r, &mut self.tmp);
        } else {
            self.s.solve_in_place(r);
        }
    }
}

/// Adds the stiffness `v` of a spring between reduced coordinates `a` and
/// `b` (`+v` on the diagonal, `−v` between them; a fixed end adds nothing).
/// A coupling the storage does not hold (none in a serial chain: the two
/// are neighbouring nodes) is left out of the approximation.
fn add_pair(s: &mut MassMatrix, a: u32, b: u32, v: f64) {
    for r in [a, b].into_iter().filter(|&r| r != FIXED) {
        s.add(r as usize, r as usize, v);
    }
    let (i, j) = (a.max(b) as usize, a.min(b) as usize);
    if a != FIXED && b != FIXED && a != b && s.holds(i, j) {
        s.add(i, j, -v);
    }
}

/// For each reduced coordinate, the reduced coordinates whose force
/// residual depends on it (itself included): the coordinates of each element,
/// of both nodes of a flexible joint, of an actuator's rotor and stator, and
/// of a loaded node.
fn coupling(model: &Model) -> Vec<Vec<u32>> {
    let n = model.n_red();
    let mut rows: Vec<Vec<u32>> = (0..n as u32).map(|j| vec![j]).collect();
    let red = &model.reduction.full_to_red;
    let mut group = |dofs: &[u32]| {
        for &a in dofs.iter().filter(|&&a| a != FIXED) {
            for &b in dofs.iter().filter(|&&b| b != FIXED) {
                rows[a as usize].push(b);
            }
        }
    };
    let node = |k: usize| [red[3 * k], red[3 * k + 1], red[3 * k + 2]];
    for dofs in &model.reduction.element_dofs {
        group(dofs);
    }
    for fj in &model.flexible_joints {
        let (a, b) = (node(fj.node_a), node(fj.node_b));
        group(&[a[0], a[1], a[2], b[0], b[1], b[2]]);
    }
    for act in &model.actuators {
        let stator = act.stator.map_or(FIXED, |s| red[3 * s + 2]);
        group(&[red[3 * act.rotor + 2], stator]);
    }
    for ld in &model.loads {
        group(&node(ld.node));
    }
    for r in &mut rows {
        r.sort_unstable();
        r.dedup();
    }
    rows
}

/// Greedy distance-2 colouring: columns that share no row, in groups.
fn colour(rows: &[Vec<u32>]) -> Vec<Vec<u32>> {
    let n = rows.len();
    let mut colours: Vec<Vec<u32>> = Vec::new();
    // taken[c][i]: row i is taken by a column of colour c
    let mut taken: Vec<Vec<bool>> = Vec::new();
    for j in 0..n {
        let c = (0..colours.len())
            .find(|&c| rows[j].iter().all(|&i| !taken[c][i as usize]))
            .unwrap_or_else(|| {
                colours.push(Vec::new());
                taken.push(vec![false; n]);
                colours.len() - 1
            });
        colours[c].push(j as u32);
        for &i in &rows[j] {
            taken[c][i as usize] = true;
        }
    }
    colours
}
