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
    pub fn factor(&mut self) -> Result<(), SolverError> {
        let (n, bw) = (self.n, self.bw);
        let w = bw + 1;
        let a = &mut self.a[..];
        for i in 0..n {
            let j0 = i.saturating_sub(bw);
            for j in j0..=i {
                let k0 = j0.max(j.saturating_sub(bw));
                let mut s = a[i * w + (j + bw - i)];
                for k in k0..j {
                    s -= a[i * w + (k + bw - i)] * a[j * w + (k + bw - j)];
                }
                if j == i {
                    if !(s > 0.0) {
                        return Err(SolverError::MassNotPositiveDefinite { index: i });
                    }
                    let d = s.sqrt();
                    a[i * w + bw] = d;
                    self.inv_diag[i] = 1.0 / d;
                } else {
                    a[i * w + (j + bw - i)] = s * self.inv_diag[j];
                }
            }
        }
        Ok(())
    }

    /// Solves `L·Lᵀ·x = b` in place.
    pub fn solve_in_place(&self, x: &mut [f64]) {
        let (n, bw) = (self.n, self.bw);
        let w = bw + 1;
        let a = &self.a[..];
        let x = &mut x[..n];
        for i in 0..n {
            let mut s = x[i];
            for k in i.saturating_sub(bw)..i {
                s -= a[i * w + (k + bw - i)] * x[k];
            }
            x[i] = s * self.inv_diag[i];
        }
        for i in (0..n).rev() {
            let mut s = x[i];
            for k in i + 1..(i + bw + 1).min(n) {
                s -= a[k * w + (i + bw - k)] * x[k];
            }
            x[i] = s * self.inv_diag[i];
        }
    }

    /// Copies `other`'s storage (same size).
    pub fn copy_from(&mut self, other: &BandLlt) {
        self.a.copy_from_slice(&other.a);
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
