//! Band Cholesky `A = L·Lᵀ` for a symmetric positive definite matrix with
//! half-bandwidth `b` (A_ij = 0 for |i − j| > b). Row-major lower band storage:
//! row `i` keeps columns `i − b ..= i` at `i·(b+1) + (j + b − i)`. Cost
//! O(n·b²); no allocation after construction.

use crate::error::SolverError;

/// Band storage and its in-place factor.
#[derive(Clone, Debug)]
pub struct BandLlt {
    n: usize,
    bw: usize,
    a: Vec<f64>,
    inv_diag: Vec<f64>,
}

impl BandLlt {
    /// Zero `n × n` matrix of half-bandwidth `bw`.
    pub fn new(n: usize, bw: usize) -> BandLlt {
        let bw = bw.min(n.saturating_sub(1));
        BandLlt {
            n,
            bw,
            a: vec![0.0; n * (bw + 1)],
            inv_diag: vec![0.0; n],
        }
    }

    /// Size.
    pub fn n(&self) -> usize {
        self.n
    }

    /// Half-bandwidth.
    pub fn bandwidth(&self) -> usize {
        self.bw
    }

    /// Sets every entry to zero.
    pub fn clear(&mut self) {
        self.a.iter_mut().for_each(|x| *x = 0.0);
    }

    #[inline(always)]
    fn idx(&self, i: usize, j: usize) -> usize {
        i * (self.bw + 1) + (j + self.bw - i)
    }

    /// Storage offset of entry (i, j), i ≥ j, i − j ≤ bw.
    pub fn offset(&self, i: usize, j: usize) -> usize {
        assert!(
            i >= j && i - j <= self.bw && i < self.n,
            "({i}, {j}) outside the band"
        );
        self.idx(i, j)
    }

    /// The raw band storage (see the module doc for the layout).
    #[inline(always)]
    pub fn storage_mut(&mut self) -> &mut [f64] {
        &mut self.a
    }

    /// Adds `v` at (i, j) with i ≥ j, i − j ≤ bw.
    #[inline(always)]
    pub fn add(&mut self, i: usize, j: usize, v: f64) {
        assert!(
            i >= j && i - j <= self.bw && i < self.n,
            "({i}, {j}) outside the band"
        );
        let k = self.idx(i, j);
        self.a[k] += v;
    }

    /// Factors in place; the strict lower band then holds L, the diagonal L_ii.
    ///
    /// Row-oriented: `L_ij = (A_ij − Σ_k L_ik·L_jk) / L_jj` over
    /// `k = i − b .. j`. The storage slots of columns `k < 0` in the first rows
    /// exist and stay zero, so every sum has a fixed length (`b − (i − j)`)
    /// and, for the bandwidths dispatched below, a compile-time one.
    pub fn factor(&mut self) -> Result<(), SolverError> {
        let (a, inv, n) = (&mut self.a[..], &mut self.inv_diag[..], self.n);
        match self.bw {
            0 => factor_impl(a, inv, n, 0),
            1 => factor_impl(a, inv, n, 1),
            2 => factor_impl(a, inv, n, 2),
            3 => factor_impl(a, inv, n, 3),
            4 => factor_impl(a, inv, n, 4),
            5 => factor_impl(a, inv, n, 5),
            6 => factor_impl(a, inv, n, 6),
            7 => factor_impl(a, inv, n, 7),
            8 => factor_impl(a, inv, n, 8),
            b => factor_impl(a, inv, n, b),
        }
    }

    /// Solves `L·Lᵀ·x = b` in place.
    pub fn solve_in_place(&self, x: &mut [f64]) {
        let (a, inv, n) = (&self.a[..], &self.inv_diag[..], self.n);
        let x = &mut x[..n];
        match self.bw {
            0 => solve_impl(a, inv, x, 0),
            1 => solve_impl(a, inv, x, 1),
            2 => solve_impl(a, inv, x, 2),
            3 => solve_impl(a, inv, x, 3),
            4 => solve_impl(a, inv, x, 4),
            5 => solve_impl(a, inv, x, 5),
            6 => solve_impl(a, inv, x, 6),
            7 => solve_impl(a, inv, x, 7),
            8 => solve_impl(a, inv, x, 8),
            b => solve_impl(a, inv, x, b),
        }
    }

    /// Dense row-major copy of the (symmetric) stored matrix.
    pub fn to_dense(&self) -> Vec<f64> {
        let n = self.n;
        let mut d = vec![0.0; n * n];
        for i in 0..n {
            for j in i.saturating_sub(self.bw)..=i {
                let v = self.a[self.idx(i, j)];
                d[i * n + j] = v;
                d[j * n + i] = v;
            }
        }
        d
    }
}

/// Band factorization with half-bandwidth `bw`; inlined so that a constant
/// `bw` unrolls the inner loops. Row `i`, slot `t` holds column `i − bw + t`.
#[inline(always)]
fn factor_impl(a: &mut [f64], inv: &mut [f64], n: usize, bw: usize) -> Result<(), SolverError> {
    let w = bw + 1;
    for i in 0..n {
        let (done, rest) = a.split_at_mut(i * w);
        let ri = &mut rest[..w];
        // d = i − j; peeled so that full rows (i ≥ bw) have a constant trip count
        let dmax = if i >= bw { bw } else { i };
        for d in (1..=dmax).rev() {
            let j = i - d;
            let rj = &done[j * w..j * w + w];
            let mut s = ri[bw - d];
            for t in 0..bw - d {
                s -= ri[t] * rj[t + d];
            }
            ri[bw - d] = s * inv[j];
        }
        let mut s = ri[bw];
        for t in 0..bw {
            s -= ri[t] * ri[t];
        }
        if !(s > 0.0) {
            return Err(SolverError::MassNotPositiveDefinite { index: i });
        }
        let d = s.sqrt();
        ri[bw] = d;
        inv[i] = 1.0 / d;
    }
    Ok(())
}

/// Forward and back substitution with the factor of [`factor_impl`].
#[inline(always)]
fn solve_impl(a: &[f64], inv: &[f64], x: &mut [f64], bw: usize) {
    let n = x.len();
    let w = bw + 1;
    for i in 0..n {
        let row = &a[i * w..i * w + w];
        let mut s = x[i];
        if i >= bw {
            let xs = &x[i - bw..i];
            for t in 0..bw {
                s -= row[t] * xs[t];
            }
        } else {
            for t in bw - i..bw {
                s -= row[t] * x[i + t - bw];
            }
        }
        x[i] = s * inv[i];
    }
    for i in (0..n).rev() {
        let xi = x[i] * inv[i];
        x[i] = xi;
        let row = &a[i * w..i * w + w];
        if i >= bw {
            let xs = &mut x[i - bw..i];
            for t in 0..bw {
                xs[t] -= row[t] * xi;
            }
        } else {
            for t in bw - i..bw {
                x[i + t - bw] -= row[t] * xi;
            }
        }
    }
}
