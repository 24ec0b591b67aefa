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
    /// Band storage, with each element's scatter precomputed.
    Banded(banded::BandLlt, ElementScatter),
}

impl MassMatrix {
    /// Storage for an `n × n` matrix with half-bandwidth `bw`, without
    /// element offsets (use [`MassMatrix::add`]).
    pub fn new(kind: MassSolverKind, n: usize, bw: usize) -> MassMatrix {
        MassMatrix::for_elements(kind, n, bw, &[])
    }

    /// Storage for an `n × n` matrix with half-bandwidth `bw` that
    /// [`MassMatrix::add_element`] fills from elements with these reduced DOFs.
    pub fn for_elements(
        kind: MassSolverKind,
        n: usize,
        bw: usize,
        element_dofs: &[[u32; 6]],
    ) -> MassMatrix {
        match kind {
            MassSolverKind::Dense => MassMatrix::Dense(dense::DenseLlt::new(n)),
            MassSolverKind::Banded => {
                let band = banded::BandLlt::new(n, bw);
                let mut sc = ElementScatter {
                    entries: Vec::new(),
                    ranges: Vec::new(),
                };
                for dofs in element_dofs {
                    let start = sc.entries.len() as u32;
                    for a in 0..6 {
                        for b in 0..6 {
                            let (ra, rb) = (dofs[a], dofs[b]);
                            if ra != FIXED && rb != FIXED && rb <= ra {
                                sc.entries.push((
                                    band.offset(ra as usize, rb as usize) as u32,
                                    (6 * a + b) as u32,
                                ));
                            }
                        }
                    }
                    sc.ranges.push((start, sc.entries.len() as u32));
                }
                MassMatrix::Banded(band, sc)
            }
        }
    }

    /// Sets every entry to zero.
    pub fn clear(&mut self) {
        match self {
            MassMatrix::Dense(m) => m.clear(),
            MassMatrix::Banded(m, _) => m.clear(),
        }
    }

    /// Scatter-adds the 6×6 block of element `e` (of the `element_dofs`
    /// given to [`MassMatrix::for_elements`]) through its reduced indices
    /// `dofs`; fixed DOFs are skipped, only the lower triangle is stored.
    #[inline]
    pub fn add_element(&mut self, e: usize, dofs: &[u32; 6], m: &[[f64; 6]; 6]) {
        match self {
            MassMatrix::Dense(d) => scatter(dofs, m, |i, j, v| d.add(i, j, v)),
            MassMatrix::Banded(b, sc) => {
                let (s, t) = sc.ranges[e];
                let a = b.storage_mut();
                let m = m.as_flattened();
                for &(off, k) in &sc.entries[s as usize..t as usize] {
                    a[off as usize] += m[k as usize];
                }
            }
        }
    }

    /// Adds `v` at (i, j), i ≥ j.
    pub fn add(&mut self, i: usize, j: usize, v: f64) {
        match self {
            MassMatrix::Dense(d) => d.add(i, j, v),
            MassMatrix::Banded(b, _) => b.add(i, j, v),
        }
    }

    /// Factors in place.
    pub fn factor(&mut self) -> Result<(), SolverError> {
        match self {
            MassMatrix::Dense(d) => d.factor(),
            MassMatrix::Banded(b, _) => b.factor(),
        }
    }

    /// Solves `M·x = b` in place (after [`MassMatrix::factor`]).
    pub fn solve_in_place(&mut self, rhs: &mut [f64]) {
        match self {
            MassMatrix::Dense(d) => d.solve_in_place(rhs),
            MassMatrix::Banded(b, _) => b.solve_in_place(rhs),
        }
    }

    /// The assembled (not yet factored) matrix as a dense row-major `n·n` array.
    pub fn to_dense(&self) -> Vec<f64> {
        match self {
            MassMatrix::Dense(d) => d.to_dense(),
            MassMatrix::Banded(b, _) => b.to_dense(),
        }
    }
}

/// Precomputed scatter of element blocks into band storage: for element `e`,
/// `entries[ranges[e].0 .. ranges[e].1]` are (storage offset, flat index
/// `6·a + b` into the element block) for the free lower-triangle entries.
#[derive(Debug, Clone)]
pub struct ElementScatter {
    entries: Vec<(u32, u32)>,
    ranges: Vec<(u32, u32)>,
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
