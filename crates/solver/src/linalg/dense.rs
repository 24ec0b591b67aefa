//! faer's dense LLᵀ on the reduced mass matrix, sequential, with its scratch
//! allocated once.

use crate::error::SolverError;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt;
use faer::{Mat, MatMut, Par};

/// Dense storage (lower triangle used) and its in-place factor.
pub struct DenseLlt {
    a: Mat<f64>,
    scratch: MemBuffer,
}

impl std::fmt::Debug for DenseLlt {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("DenseLlt")
            .field("n", &self.a.nrows())
            .finish()
    }
}

impl DenseLlt {
    /// Zero `n × n` matrix.
    pub fn new(n: usize) -> DenseLlt {
        let req = llt::factor::cholesky_in_place_scratch::<f64>(n, Par::Seq, Default::default())
            .or(llt::solve::solve_in_place_scratch::<f64>(n, 1, Par::Seq));
        DenseLlt {
            a: Mat::zeros(n, n),
            scratch: MemBuffer::new(req),
        }
    }

    /// Sets every entry to zero.
    pub fn clear(&mut self) {
        self.a.fill(0.0);
    }

    /// Adds `v` at (i, j), i ≥ j.
    #[inline(always)]
    pub fn add(&mut self, i: usize, j: usize, v: f64) {
        self.a[(i, j)] += v;
    }

    /// Factors in place.
    pub fn factor(&mut self) -> Result<(), SolverError> {
        let stack = MemStack::new(&mut self.scratch);
        llt::factor::cholesky_in_place(
            self.a.as_mut(),
            Default::default(),
            Par::Seq,
            stack,
            Default::default(),
        )
        .map(|_| ())
        .map_err(|e| match e {
            llt::factor::LltError::NonPositivePivot { index } => {
                SolverError::MassNotPositiveDefinite { index }
            }
        })
    }

    /// Solves `L·Lᵀ·x = b` in place.
    pub fn solve_in_place(&mut self, x: &mut [f64]) {
        let n = self.a.nrows();
        let rhs = MatMut::from_column_major_slice_mut(&mut x[..n], n, 1);
        let stack = MemStack::new(&mut self.scratch);
        llt::solve::solve_in_place(self.a.as_ref(), rhs, Par::Seq, stack);
    }

    /// Copies `other`'s matrix (same size).
    pub fn copy_from(&mut self, other: &DenseLlt) {
        self.a.copy_from(&other.a);
    }

    /// Dense row-major copy of the (symmetric) stored matrix.
    pub fn to_dense(&self) -> Vec<f64> {
        let n = self.a.nrows();
        let mut d = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..=i {
                d[i * n + j] = self.a[(i, j)];
                d[j * n + i] = self.a[(i, j)];
            }
        }
        d
    }
}
