//! Linear algebra for the reduced mass matrix `M_r = Tᵀ·M(q)·T`: assembly of
//! element blocks into a storage of fixed sparsity, Cholesky factorization and
//! solves. Two back ends share one interface:
//!
//! * [`dense`]: faer's dense LLᵀ (`cholesky_in_place`, sequential), O(n³);
//! * [`banded`]: a band Cholesky whose symbolic part — the half-bandwidth —
//!   is found once from the mesh ([`crate::model::Reduction::bandwidth`]),
//!   O(n·b²).
//!
//! [`MassSolverKind::resolve`] turns the scenario's choice into one (`auto` is the
//! band kernel: see `benches/factor.rs` for the measurement behind the rule). Nothing here allocates after construction.

pub mod banded;
pub mod dense;

use crate::error::SolverError;
use crate::model::FIXED;
use crate::scenario::MassSolverChoice;

/// Which factorization a run uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MassSolverKind {
    /// faer dense LLᵀ.
    Dense,
    /// Band Cholesky.
    Banded,
}

impl MassSolverKind {
    /// Resolves the scenario's choice for size `n` and half-bandwidth `bw`.
    pub fn resolve(choice: MassSolverChoice, n: usize, bw: usize) -> MassSolverKind {
        match choice {
            MassSolverChoice::Dense => MassSolverKind::Dense,
            MassSolverChoice::Banded => MassSolverKind::Banded,
            // Measured by benches/factor.rs and benches/step.rs (2026-12-12, 2-core
            // x86-64): the band kernel beats faer's dense LLᵀ at every size,
            // from 1.8× at n = 3 (where the band is the whole matrix) to 12× at
            // n = 192, so `auto` always picks it; n and bw are kept in the
            // signature for meshes (joints, later) whose band may be wide.
            MassSolverChoice::Auto => {
                let _ = (n, bw);
                MassSolverKind::Banded
            }
        }
    }
}

/// A symmetric positive definite matrix of fixed size and sparsity, with its
/// Cholesky factor computed in place.
#[derive(Debug)]
pub enum MassMatrix {
    /// Dense storage.
    Dense(dense::DenseLlt),
    /// Band storage.
    Banded(banded::BandLlt),
}

impl MassMatrix {
    /// Storage for an `n × n` matrix with half-bandwidth `bw`.
    pub fn new(kind: MassSolverKind, n: usize, bw: usize) -> MassMatrix {
        match kind {
            MassSolverKind::Dense => MassMatrix::Dense(dense::DenseLlt::new(n)),
            MassSolverKind::Banded => MassMatrix::Banded(banded::BandLlt::new(n, bw)),
        }
    }

    /// Sets every entry to zero.
    pub fn clear(&mut self) {
        match self {
            MassMatrix::Dense(m) => m.clear(),
            MassMatrix::Banded(m) => m.clear(),
        }
    }

    /// Scatter-adds a 6×6 element block through the element's reduced indices
    /// (fixed DOFs skipped); only the lower triangle is stored.
    #[inline]
    pub fn add_element(&mut self, dofs: &[u32; 6], m: &[[f64; 6]; 6]) {
        match self {
            MassMatrix::Dense(d) => scatter(dofs, m, |i, j, v| d.add(i, j, v)),
            MassMatrix::Banded(b) => scatter(dofs, m, |i, j, v| b.add(i, j, v)),
        }
    }

    /// Adds `v` at (i, j), i ≥ j.
    pub fn add(&mut self, i: usize, j: usize, v: f64) {
        match self {
            MassMatrix::Dense(d) => d.add(i, j, v),
            MassMatrix::Banded(b) => b.add(i, j, v),
        }
    }

    /// Factors in place.
    pub fn factor(&mut self) -> Result<(), SolverError> {
        match self {
            MassMatrix::Dense(d) => d.factor(),
            MassMatrix::Banded(b) => b.factor(),
        }
    }

    /// Solves `M·x = b` in place (after [`MassMatrix::factor`]).
    pub fn solve_in_place(&mut self, rhs: &mut [f64]) {
        match self {
            MassMatrix::Dense(d) => d.solve_in_place(rhs),
            MassMatrix::Banded(b) => b.solve_in_place(rhs),
        }
    }

    /// The assembled (not yet factored) matrix as a dense row-major `n·n` array.
    pub fn to_dense(&self) -> Vec<f64> {
        match self {
            MassMatrix::Dense(d) => d.to_dense(),
            MassMatrix::Banded(b) => b.to_dense(),
        }
    }
}

#[inline(always)]
fn scatter(dofs: &[u32; 6], m: &[[f64; 6]; 6], mut add: impl FnMut(usize, usize, f64)) {
    for a in 0..6 {
        let ra = dofs[a];
        if ra == FIXED {
            continue;
        }
        for b in 0..6 {
            let rb = dofs[b];
            if rb == FIXED || rb > ra {
                continue;
            }
            add(ra as usize, rb as usize, m[a][b]);
        }
    }
}
