//! Block-tridiagonal solver for the reduced mass matrix: the reduced
//! coordinates of one node (or of a joint's shared nodes) form a block, and a
//! chain of elements couples only neighbouring blocks, so `M_r` is
//! block tridiagonal with small blocks (3 coordinates for a link, 4 at a
//! perfect joint, 1 at a pinned base). Every block is padded to the fixed
//! size `B` with an identity, so the kernels work on `[[f64; B]; B]` arrays the
//! compiler unrolls.
//!
//! Factorization (block LDLᵀ, the Schur complements of the Thomas algorithm):
//! `S_0 = D_0`, `W_k = L_k·S_{k−1}⁻¹`, `S_k = D_k − W_k·L_kᵀ`, with `L_k` the
//! block (k, k−1). Each `S_k` is symmetric positive definite when `M_r` is;
//! it is inverted explicitly (for `B = 3` in closed form from its cofactors,
//! `BlockTri::factor3`: one division per block instead of three dependent
//! ones; otherwise through its Cholesky factor). Solve: `y_k = b_k − W_k·y_{k−1}` forward,
//! `x_k = S_k⁻¹·y_k − W_{k+1}ᵀ·x_{k+1}` backward (`W_{k+1}ᵀ = S_k⁻¹·L_{k+1}ᵀ`). Cost O(n·B²), no
//! allocation after construction. Positive definiteness is checked by the
//! leading minors of each `S_k` (Sylvester).
//!
//! Dot products start from `−0.0`, the additive identity of IEEE
//! arithmetic, rather than `0.0` (`0.0 + x` is not `x` when `x = −0.0`, so
//! the compiler must keep that addition): one addition fewer on every link
//! of the serial chains, and the same result except possibly the sign of an
//! exactly zero sum.

use crate::error::SolverError;
use crate::lanes::F2;

/// Block layout of the reduced coordinates: block index of each reduced
/// coordinate (non-decreasing, consecutive) and the number of blocks.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct BlockLayout {
    /// Block of each reduced coordinate.
    pub block_of: Vec<u32>,
    /// Number of blocks.
    pub n_blocks: usize,
    /// Largest block size.
    pub max_block: usize,
}

impl BlockLayout {
    /// The coarsest-needed layout for the sparsity of `element_dofs`
    /// (reduced indices, `u32::MAX` = fixed), starting from an initial
    /// grouping `group_of` (non-decreasing; one group per node): groups are
    /// merged until every element spans at most two neighbouring blocks.
    pub fn from_groups(group_of: &[u32], element_dofs: &[[u32; 6]]) -> BlockLayout {
        let mut g: Vec<u32> = renumber(group_of);
        loop {
            let mut changed = false;
            for dofs in element_dofs {
                let free = dofs.iter().filter(|&&r| r != u32::MAX);
                let (lo, hi) = free.fold((u32::MAX, 0), |(lo, hi), &r| {
                    (lo.min(g[r as usize]), hi.max(g[r as usize]))
                });
                if lo != u32::MAX && hi > lo + 1 {
                    // merge groups lo+1 ..= hi into one
                    for v in g.iter_mut() {
                        if *v > lo && *v <= hi {
                            *v = lo + 1;
                        }
                    }
                    g = renumber(&g);
                    changed = true;
                }
            }
            if !changed {
                break;
            }
        }
        let n_blocks = g.last().map_or(0, |&v| v as usize + 1);
        let mut sizes = vec![0usize; n_blocks];
        for &v in &g {
            sizes[v as usize] += 1;
        }
        BlockLayout {
            block_of: g,
            n_blocks,
            max_block: sizes.into_iter().max().unwrap_or(0),
        }
    }
}

/// Renumbers non-decreasing labels to 0, 1, 2, … without gaps.
fn renumber(labels: &[u32]) -> Vec<u32> {
    let mut out = Vec::with_capacity(labels.len());
    let mut next = 0u32;
    let mut prev = None;
    for &l in labels {
        if let Some(p) = prev {
            if l != p {
                next += 1;
            }
        }
        prev = Some(l);
        out.push(next);
    }
    out
}

type Blk<const B: usize> = [[f64; B]; B];

/// The slot of node *i* in a [`BlockTri::direct_placement`] whose node *i*
/// is fixed.
pub const NODE_FIXED: u8 = u8::MAX;

/// Block-tridiagonal storage (`D_k` and `L_k` for each block) and its factor.
#[derive(Clone, Debug)]
pub struct BlockTri<const B: usize> {
    nb: usize,
    n: usize,
    /// `a[2k] = D_k`, `a[2k + 1] = L_k` (block (k, k−1); zero for k = 0).
    a: Vec<Blk<B>>,
    /// `a` after `clear`: identity on the padding of each diagonal block.
    template: Vec<Blk<B>>,
    w: Vec<Blk<B>>,
    sinv: Vec<Blk<B>>,
    /// Padded position `B·k + slot` of each reduced coordinate.
    pos: Vec<u32>,
    /// First reduced coordinate of each block (for error messages).
    first: Vec<usize>,
    /// Every block full and in order: the padded vector is the reduced one.
    identity: bool,
    z: Vec<f64>,
}

impl<const B: usize> BlockTri<B> {
    /// Zero matrix with this layout; `layout.max_block ≤ B`.
    pub fn new(layout: &BlockLayout) -> BlockTri<B> {
        assert!(layout.max_block <= B, "block of {} > {B}", layout.max_block);
        let nb = layout.n_blocks;
        let mut slot = vec![0usize; nb];
        let mut first = vec![usize::MAX; nb];
        let mut pos = Vec::with_capacity(layout.block_of.len());
        for (r, &k) in layout.block_of.iter().enumerate() {
            let k = k as usize;
            pos.push((B * k + slot[k]) as u32);
            first[k] = first[k].min(r);
            slot[k] += 1;
        }
        let mut template = vec![[[0.0; B]; B]; 2 * nb];
        for k in 0..nb {
            for s in slot[k]..B {
                template[2 * k][s][s] = 1.0;
            }
        }
        let identity = pos.iter().enumerate().all(|(r, &p)| p as usize == r) && pos.len() == B * nb;
        BlockTri {
            identity,
            nb,
            n: layout.block_of.len(),
            a: template.clone(),
            template,
            w: vec![[[0.0; B]; B]; nb],
            sinv: vec![[[0.0; B]; B]; nb],
            pos,
            first,
            z: vec![0.0; B * nb],
        }
    }

    /// Size (reduced coordinates, without padding).
    pub fn n(&self) -> usize {
        self.n
    }

    /// Resets to zero (identity on the padding).
    #[inline]
    pub fn clear(&mut self) {
        self.a.copy_from_slice(&self.template);
    }

    /// Whether entry (i, j) is inside the block-tridiagonal structure.
    pub fn holds(&self, i: usize, j: usize) -> bool {
        let (ki, kj) = (self.pos[i] as usize / B, self.pos[j] as usize / B);
        ki.abs_diff(kj) <= 1
    }

    /// Flat storage offsets of entry (i, j), i ≥ j: one, or two for an
    /// off-diagonal entry of a diagonal block (both triangles are stored).
    pub fn offsets(&self, i: usize, j: usize) -> (usize, Option<usize>) {
        let (pi, pj) = (self.pos[i] as usize, self.pos[j] as usize);
        let (ki, si) = (pi / B, pi % B);
        let (kj, sj) = (pj / B, pj % B);
        let bb = B * B;
        if ki == kj {
            let o = 2 * ki * bb + si * B + sj;
            let m = 2 * ki * bb + sj * B + si;
            (o, (si != sj).then_some(m))
        } else if ki == kj + 1 {
            ((2 * ki + 1) * bb + si * B + sj, None)
        } else if kj == ki + 1 {
            ((2 * kj + 1) * bb + sj * B + si, None)
        } else {
            panic!("({i}, {j}) outside the block-tridiagonal structure")
        }
    }

    /// Where element blocks can be added without a scatter table: for an
    /// element whose six reduced coordinates are node *i*'s three, in order,
    /// in one block and node *j*'s three, in order, in the next, returns
    /// (block of *i*, first slot of *i*, first slot of *j*). An element whose
    /// node *i* is fixed (a clamped first element) and whose node *j* has its
    /// three coordinates in order in one block is placed with
    /// `(block of j, `[`NODE_FIXED`]`, first slot of j)`: only its (j, j)
    /// block is added.
    pub fn direct_placement(&self, dofs: &[u32; 6]) -> Option<(u32, u8, u8)> {
        let fixed_i = dofs[..3].iter().all(|&r| r == u32::MAX);
        if dofs[3..].contains(&u32::MAX) || (!fixed_i && dofs[..3].contains(&u32::MAX)) {
            return None;
        }
        let p = |a: usize| self.pos[dofs[a] as usize] as usize;
        let (kj, sj) = (p(3) / B, p(3) % B);
        let j_regular = sj + 3 <= B && (0..3).all(|a| p(3 + a) == p(3) + a);
        if fixed_i {
            return j_regular.then_some((kj as u32, NODE_FIXED, sj as u8));
        }
        let (ki, si) = (p(0) / B, p(0) % B);
        let regular = j_regular && kj == ki + 1 && si + 3 <= B && (0..3).all(|a| p(a) == p(0) + a);
        regular.then_some((ki as u32, si as u8, sj as u8))
    }

    /// Adds an element's blocks at a [`BlockTri::direct_placement`]: `ii`
    /// (node *i* with itself), `jj` and `ji` (the lower coupling block).
    /// With node *i* fixed only `jj()` is evaluated and added.
    #[inline(always)]
    pub fn add_direct(
        &mut self,
        (k, si, sj): (u32, u8, u8),
        ii: impl FnOnce() -> [[f64; 3]; 3],
        jj: impl FnOnce() -> [[f64; 3]; 3],
        ji: impl FnOnce() -> [[f64; 3]; 3],
    ) {
        let k = k as usize;
        if si == NODE_FIXED {
            let (jj, dj) = (jj(), &mut self.a[2 * k]);
            let sj = (sj as usize).min(B - 3);
            for a in 0..3 {
                for b in 0..3 {
                    dj[sj + a][sj + b] += jj[a][b];
                }
            }
            return;
        }
        let (ii, jj, ji) = (ii(), jj(), ji());
        let [di, _, dj, lj] = &mut self.a[2 * k..2 * k + 4] else {
            unreachable!("placement inside the storage")
        };
        if B == 3 {
            // a direct placement in a block of 3 starts at slot 0
            for a in 0..3 {
                for b in 0..3 {
                    di[a][b] += ii[a][b];
                    dj[a][b] += jj[a][b];
                    lj[a][b] += ji[a][b];
                }
            }
            return;
        }
        let (si, sj) = ((si as usize).min(B - 3), (sj as usize).min(B - 3));
        for a in 0..3 {
            for b in 0..3 {
                di[si + a][si + b] += ii[a][b];
                dj[sj + a][sj + b] += jj[a][b];
                lj[sj + a][si + b] += ji[a][b];
            }
        }
    }

    /// Whether elements with these [`BlockTri::direct_placement`]s form one
    /// clamped chain that fills every block: element 0 is placed with its
    /// node *i* fixed at block 0, element `e ≥ 1` at blocks `e − 1` and `e`
    /// from slot 0, there are as many blocks as elements, and the padded
    /// vector is the reduced one (blocks of 3, no padding).
    pub fn is_clamped_chain(&self, direct: &[Option<(u32, u8, u8)>]) -> bool {
        B == 3
            && self.identity
            && direct.len() == self.nb
            && direct.iter().enumerate().all(|(e, d)| match e {
                0 => *d == Some((0, NODE_FIXED, 0)),
                _ => *d == Some((e as u32 - 1, 0, 0)),
            })
    }

    /// Writes the matrix of a clamped chain of `n_el` elements
    /// ([`BlockTri::is_clamped_chain`]) from the elements' node blocks
    /// `[ii, jj, ji] = blocks(e)`: `D_k = jj(k) + ii(k + 1)`
    /// (`D_{n−1} = jj(n − 1)`), `L_k = ji(k)`, the sums in the order
    /// [`BlockTri::add_direct`] makes them, without a [`BlockTri::clear`]
    /// first. `L_0` stays zero, and element 0's `ii` and `ji` are unused.
    /// `blocks` is called once per block it places and inlined, so that
    /// only one block's values are live at a time (0.986 of the step's time
    /// against calling it once per element and keeping all three).
    #[inline(always)]
    pub fn assemble_chain(&mut self, n_el: usize, blocks: impl Fn(usize) -> [[[f64; 3]; 3]; 3]) {
        if B != 3 || n_el == 0 || self.a.len() < 2 * n_el {
            return;
        }
        let a = &mut self.a[..2 * n_el];
        let mut d = blocks(0)[1];
        for e in 1..n_el {
            let (dk, lk) = (2 * e - 2, 2 * e + 1);
            let bi = blocks(e)[0];
            for r in 0..3 {
                for c in 0..3 {
                    a[dk][r][c] = d[r][c] + bi[r][c];
                }
            }
            let bl = blocks(e)[2];
            for r in 0..3 {
                for c in 0..3 {
                    a[lk][r][c] = bl[r][c];
                }
            }
            d = blocks(e)[1];
        }
        for r in 0..3 {
            for c in 0..3 {
                a[2 * n_el - 2][r][c] = d[r][c];
            }
        }
    }

    /// Whether the reduced coordinates are the blocks' slots in order (no
    /// padding, no permutation).
    pub fn is_identity(&self) -> bool {
        self.identity
    }

    /// The raw storage, flattened (offsets from [`BlockTri::offsets`]).
    #[inline(always)]
    pub fn storage_mut(&mut self) -> &mut [f64] {
        self.a.as_flattened_mut().as_flattened_mut()
    }

    /// Adds `v` at (i, j) (and (j, i)).
    pub fn add(&mut self, i: usize, j: usize, v: f64) {
        let (o, m) = self.offsets(i, j);
        let a = self.storage_mut();
        a[o] += v;
        if let Some(m) = m {
            a[m] += v;
        }
    }

    /// Factors (the assembled matrix is kept).
    ///
    /// Blocks of 3 go to `BlockTri::factor3`, which keeps the inverse of
    /// each Schur complement as its adjugate `A_k` and the reciprocal `r_k`
    /// of its determinant (`S_k⁻¹ = r_k·A_k`): the next block uses `L·A_k`
    /// and `L·A_k·Lᵀ` before scaling them by `r_k`, so the division runs
    /// beside those products instead of before them. Larger blocks are
    /// inverted through their Cholesky factor.
    ///
    /// Kept out of line: each block size is then one compact function
    /// (1.5 KB for blocks of 3) instead of a part of `MassMatrix::factor`
    /// holding every kind's code (15 KB); 0.98 of the step's time in two
    /// sets of 21 and 31 alternating runs, for 0.7 % more instructions.
    ///
    /// Compiled for AVX where the processor has it
    /// (`lanes::avx_detected`): the check is inlined where the factorization
    /// is called, each version is out of line.
    #[inline(always)]
    pub fn factor(&mut self) -> Result<(), SolverError> {
        #[cfg(target_arch = "x86_64")]
        if crate::lanes::avx_detected() {
            // SAFETY: the processor has AVX
            return unsafe { self.factor_avx() };
        }
        self.factor_plain()
    }

    /// [`BlockTri::factor`] compiled for AVX.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    #[inline(never)]
    fn factor_avx(&mut self) -> Result<(), SolverError> {
        self.factor_any()
    }

    /// [`BlockTri::factor`] compiled for the build's target.
    #[inline(never)]
    fn factor_plain(&mut self) -> Result<(), SolverError> {
        self.factor_any()
    }

    /// [`BlockTri::factor`]'s body.
    #[inline(always)]
    fn factor_any(&mut self) -> Result<(), SolverError> {
        if B == 3 {
            return self.factor3();
        }
        let nb = self.nb;
        let (a, w, sinv) = (&self.a[..2 * nb], &mut self.w[..nb], &mut self.sinv[..nb]);
        for k in 0..nb {
            let mut s = a[2 * k];
            if k > 0 {
                let l = &a[2 * k + 1];
                let wk = mul(l, &sinv[k - 1]);
                for i in 0..B {
                    for j in 0..=i {
                        let mut acc = -0.0;
                        for m in 0..B {
                            acc += wk[i][m] * l[j][m];
                        }
                        s[i][j] -= acc;
                    }
                }
                w[k] = wk;
            }
            if !inv_spd(&s, &mut sinv[k]) {
                return Err(SolverError::MassNotPositiveDefinite {
                    index: self.first[k],
                });
            }
        }
        Ok(())
    }

    /// [`BlockTri::factor`] for blocks of 3, the same operations in the
    /// same order on rows held as a pair `(x, y)` ([`F2`]) and a scalar `z`,
    /// so that the compiler packs each row's first two columns into one SSE
    /// register instead of shuffling scattered entries (bit-identical to the
    /// generic code: every entry is the same sum of the same products).
    #[inline(always)]
    fn factor3(&mut self) -> Result<(), SolverError> {
        let nb = self.nb;
        let (a, w, sinv) = (&self.a[..2 * nb], &mut self.w[..nb], &mut self.sinv[..nb]);
        let row = |b: &Blk<B>, i: usize| (F2([b[i][0], b[i][1]]), b[i][2]);
        // adjugate of the last Schur complement, by rows, and 1 / its determinant
        let mut adj = [(F2([0.0; 2]), 0.0); 3];
        let mut r = 0.0;
        for k in 0..nb {
            let d = &a[2 * k];
            let (mut s00, mut s10, mut s11) = (d[0][0], d[1][0], d[1][1]);
            let (mut s20, mut s21, mut s22) = (d[2][0], d[2][1], d[2][2]);
            if k > 0 {
                let l = &a[2 * k + 1];
                let lr = [row(l, 0), row(l, 1), row(l, 2)];
                // la = l·adj, row by row
                let la = lr.map(|(lxy, lz)| {
                    let (l0, l1, l2) = (lxy.0[0], lxy.0[1], lz);
                    let sp = |v: f64| F2([v; 2]);
                    (
                        (sp(l0) * adj[0].0 + sp(l1) * adj[1].0) + sp(l2) * adj[2].0,
                        (l0 * adj[0].1 + l1 * adj[1].1) + l2 * adj[2].1,
                    )
                });
                // (la·lᵀ)_ij = la_i · l_j
                let dot = |i: usize, j: usize| {
                    let p = la[i].0 * lr[j].0;
                    (p.0[0] + p.0[1]) + la[i].1 * lr[j].1
                };
                s00 -= dot(0, 0) * r;
                s10 -= dot(1, 0) * r;
                s11 -= dot(1, 1) * r;
                s20 -= dot(2, 0) * r;
                s21 -= dot(2, 1) * r;
                s22 -= dot(2, 2) * r;
                scale_rows(&la, r, &mut w[k]);
            }
            // closed-form inverse: cofactors (the adjugate) and determinant
            let c00 = s11 * s22 - s21 * s21;
            let c10 = s20 * s21 - s10 * s22;
            let c20 = s10 * s21 - s20 * s11;
            let c11 = s00 * s22 - s20 * s20;
            let c21 = s10 * s20 - s00 * s21;
            let c22 = s00 * s11 - s10 * s10;
            let det = s00 * c00 + s10 * c10 + s20 * c20;
            if !(s00 > 0.0 && c22 > 0.0 && det > 0.0) {
                return Err(SolverError::MassNotPositiveDefinite {
                    index: self.first[k],
                });
            }
            r = 1.0 / det;
            adj = [
                (F2([c00, c10]), c20),
                (F2([c10, c11]), c21),
                (F2([c20, c21]), c22),
            ];
            scale_rows(&adj, r, &mut sinv[k]);
        }
        Ok(())
    }

    /// Solves `M·x = b` in place (after [`BlockTri::factor`]).
    #[inline(always)]
    pub fn solve_in_place(&mut self, x: &mut [f64]) {
        if self.nb == 0 {
            return;
        }
        if self.identity {
            let (xb, _) = x[..self.n].as_chunks_mut::<B>();
            self.sweep(xb);
        } else {
            let z = &mut self.z;
            // the padding stays zero (and recovers from a non-finite solve)
            z.iter_mut().for_each(|v| *v = 0.0);
            for (r, &p) in self.pos.iter().enumerate() {
                z[p as usize] = x[r];
            }
            let mut z = std::mem::take(&mut self.z);
            self.sweep(z.as_chunks_mut::<B>().0);
            for (r, &p) in self.pos.iter().enumerate() {
                x[r] = z[p as usize];
            }
            self.z = z;
        }
    }

    /// Forward and backward block substitution on the padded vector `zb`.
    #[inline(always)]
    fn sweep(&self, zb: &mut [[f64; B]]) {
        let nb = self.nb;
        let zb = &mut zb[..nb];
        let (w, sinv) = (&self.w[..nb], &self.sinv[..nb]);
        let mut prev = zb[0];
        for k in 1..nb {
            let wk = &w[k];
            let mut cur = zb[k];
            for i in 0..B {
                let mut acc = -0.0;
                for m in 0..B {
                    acc += wk[i][m] * prev[m];
                }
                cur[i] -= acc;
            }
            zb[k] = cur;
            prev = cur;
        }
        // x_k = S_k⁻¹·y_k − W_{k+1}ᵀ·x_{k+1} (W_{k+1}ᵀ = S_k⁻¹·L_{k+1}ᵀ): only
        // the second product is on the serial chain
        let mut next = matvec(&sinv[nb - 1], &prev);
        zb[nb - 1] = next;
        for k in (0..nb - 1).rev() {
            let wn = &w[k + 1];
            let mut t = matvec(&sinv[k], &zb[k]);
            for i in 0..B {
                let mut acc = -0.0;
                for m in 0..B {
                    acc += wn[m][i] * next[m];
                }
                t[i] -= acc;
            }
            next = t;
            zb[k] = next;
        }
    }

    /// Copies `other`'s assembled matrix (same layout).
    pub fn copy_from(&mut self, other: &BlockTri<B>) {
        self.a.copy_from_slice(&other.a);
    }

    /// Dense row-major copy of the stored (unfactored) matrix, without padding.
    pub fn to_dense(&self) -> Vec<f64> {
        let n = self.n;
        let flat = self.a.as_flattened().as_flattened();
        let mut d = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..n {
                let (hi, lo) = if i >= j { (i, j) } else { (j, i) };
                let (pi, pj) = (self.pos[hi] as usize / B, self.pos[lo] as usize / B);
                if pi - pj <= 1 {
                    let (o, _) = self.offsets(hi, lo);
                    d[i * n + j] = flat[o];
                }
            }
        }
        d
    }
}

/// `out = rows·r` for a block of 3 held as rows `((x, y), z)`.
#[inline(always)]
fn scale_rows<const B: usize>(rows: &[(F2, f64); 3], r: f64, out: &mut Blk<B>) {
    for i in 0..3 {
        let xy = rows[i].0 * F2([r; 2]);
        out[i][0] = xy.0[0];
        out[i][1] = xy.0[1];
        out[i][2] = rows[i].1 * r;
    }
}

#[inline(always)]
fn mul<const B: usize>(a: &Blk<B>, b: &Blk<B>) -> Blk<B> {
    let mut c = [[0.0; B]; B];
    for i in 0..B {
        for j in 0..B {
            let mut acc = -0.0;
            for m in 0..B {
                acc += a[i][m] * b[m][j];
            }
            c[i][j] = acc;
        }
    }
    c
}

#[inline(always)]
fn matvec<const B: usize>(a: &Blk<B>, x: &[f64; B]) -> [f64; B] {
    let mut y = [0.0; B];
    for i in 0..B {
        let mut acc = -0.0;
        for m in 0..B {
            acc += a[i][m] * x[m];
        }
        y[i] = acc;
    }
    y
}

/// Inverse of a symmetric positive definite block from its lower triangle,
/// through its Cholesky factor, into `out` (both triangles); `false` when a
/// leading minor is not positive. (Blocks of 3 are inverted in closed form
/// by `BlockTri::factor3`.)
#[inline(always)]
fn inv_spd<const B: usize>(s: &Blk<B>, out: &mut Blk<B>) -> bool {
    // General B: Cholesky s = L·Lᵀ, then s⁻¹ = L⁻ᵀ·L⁻¹.
    let mut l = [[0.0; B]; B];
    for i in 0..B {
        for j in 0..=i {
            let mut acc = s[i][j];
            for m in 0..j {
                acc -= l[i][m] * l[j][m];
            }
            if i == j {
                if !(acc > 0.0) {
                    return false;
                }
                l[i][i] = acc.sqrt();
            } else {
                l[i][j] = acc / l[j][j];
            }
        }
    }
    let mut li = [[0.0; B]; B];
    for j in 0..B {
        li[j][j] = 1.0 / l[j][j];
        for i in j + 1..B {
            let mut acc = 0.0;
            for m in j..i {
                acc -= l[i][m] * li[m][j];
            }
            li[i][j] = acc / l[i][i];
        }
    }
    for i in 0..B {
        for j in 0..=i {
            let mut acc = 0.0;
            for m in i..B {
                acc += li[m][i] * li[m][j];
            }
            out[i][j] = acc;
            out[j][i] = acc;
        }
    }
    true
}
