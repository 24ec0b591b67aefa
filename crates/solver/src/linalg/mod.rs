//! Linear algebra for the reduced mass matrix `M_r = Tᵀ·M(q)·T`: assembly of
//! element blocks into a storage of fixed sparsity, Cholesky factorization and
//! solves. Three back ends share one interface:
//!
//! * [`dense`]: faer's dense LLᵀ (`cholesky_in_place`, sequential), O(n³);
//! * [`banded`]: a band Cholesky whose symbolic part — the half-bandwidth —
//!   is found once from the mesh ([`crate::model::Reduction::bandwidth`]),
//!   O(n·b²);
//! * [`blocktri`]: block LDLᵀ on the node blocks of a chain (block
//!   tridiagonal, blocks padded to 3, 4 or 6), O(n·B²) with a short serial
//!   chain.
//!
//! [`MassSolverKind::resolve`] turns the scenario's choice into one (`auto` is the
//! block kernel: see `benches/factor.rs` for the measurement behind the rule). Nothing here allocates after construction.

pub mod banded;
pub mod blocktri;
pub mod dense;

pub use blocktri::BlockLayout;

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
    /// Block-tridiagonal LDLᵀ on node blocks.
    BlockTridiagonal,
}

impl MassSolverKind {
    /// Resolves the scenario's choice for a mesh with this block layout.
    /// `block_tridiagonal` (and `auto`) fall back to the band kernel when a
    /// block has more than 6 coordinates (no topology of the scenario format
    /// makes one: a link node has 3, a perfect joint 4, a prescribed motion
    /// at a flexible joint 5).
    pub fn resolve(choice: MassSolverChoice, layout: &BlockLayout) -> MassSolverKind {
        let block_ok = layout.max_block <= 6;
        match choice {
            MassSolverChoice::Dense => MassSolverKind::Dense,
            MassSolverChoice::Banded => MassSolverKind::Banded,
            // Measured by benches/factor.rs and benches/step.rs (see
            // docs/performance.md): the block kernel beats the band
            // kernel, which beats faer's dense LLᵀ, at every size.
            MassSolverChoice::BlockTridiagonal | MassSolverChoice::Auto if block_ok => {
                MassSolverKind::BlockTridiagonal
            }
            MassSolverChoice::BlockTridiagonal | MassSolverChoice::Auto => MassSolverKind::Banded,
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
    /// Block-tridiagonal storage with blocks of 3.
    Block3(blocktri::BlockTri<3>, ElementScatter),
    /// Block-tridiagonal storage with blocks of 4.
    Block4(blocktri::BlockTri<4>, ElementScatter),
    /// Block-tridiagonal storage with blocks of 6 (blocks of 5 or 6).
    Block6(blocktri::BlockTri<6>, ElementScatter),
}

impl MassMatrix {
    /// Storage for an `n × n` matrix with half-bandwidth `bw` and block
    /// layout `layout`, without element offsets (use [`MassMatrix::add`]).
    pub fn new(kind: MassSolverKind, n: usize, bw: usize, layout: &BlockLayout) -> MassMatrix {
        MassMatrix::for_elements(kind, n, bw, layout, &[])
    }

    /// Storage for an `n × n` matrix with half-bandwidth `bw` and block
    /// layout `layout` that [`MassMatrix::add_element`] fills from elements
    /// with these reduced DOFs.
    pub fn for_elements(
        kind: MassSolverKind,
        n: usize,
        bw: usize,
        layout: &BlockLayout,
        element_dofs: &[[u32; 6]],
    ) -> MassMatrix {
        match kind {
            MassSolverKind::Dense => MassMatrix::Dense(dense::DenseLlt::new(n)),
            MassSolverKind::Banded => {
                let band = banded::BandLlt::new(n, bw);
                let sc = ElementScatter::build(element_dofs, |i, j| (band.offset(i, j), None));
                MassMatrix::Banded(band, sc)
            }
            MassSolverKind::BlockTridiagonal if layout.max_block <= 3 => {
                let b = blocktri::BlockTri::<3>::new(layout);
                let mut sc = ElementScatter::build(element_dofs, |i, j| b.offsets(i, j));
                sc.direct = element_dofs.iter().map(|d| b.direct_placement(d)).collect();
                sc.clamped_chain = b.is_clamped_chain(&sc.direct);
                MassMatrix::Block3(b, sc)
            }
            MassSolverKind::BlockTridiagonal if layout.max_block <= 4 => {
                let b = blocktri::BlockTri::<4>::new(layout);
                let mut sc = ElementScatter::build(element_dofs, |i, j| b.offsets(i, j));
                sc.direct = element_dofs.iter().map(|d| b.direct_placement(d)).collect();
                MassMatrix::Block4(b, sc)
            }
            MassSolverKind::BlockTridiagonal => {
                let b = blocktri::BlockTri::<6>::new(layout);
                let mut sc = ElementScatter::build(element_dofs, |i, j| b.offsets(i, j));
                sc.direct = element_dofs.iter().map(|d| b.direct_placement(d)).collect();
                MassMatrix::Block6(b, sc)
            }
        }
    }

    /// Sets every entry to zero.
    pub fn clear(&mut self) {
        match self {
            MassMatrix::Dense(m) => m.clear(),
            MassMatrix::Banded(m, _) => m.clear(),
            MassMatrix::Block3(m, _) => m.clear(),
            MassMatrix::Block4(m, _) => m.clear(),
            MassMatrix::Block6(m, _) => m.clear(),
        }
    }

    /// Scatter-adds the 6×6 block of element `e` (of the `element_dofs`
    /// given to [`MassMatrix::for_elements`]) through its reduced indices
    /// `dofs`; fixed DOFs are skipped, only the lower triangle is stored.
    #[inline]
    pub fn add_element(&mut self, e: usize, dofs: &[u32; 6], m: &[[f64; 6]; 6]) {
        match self {
            MassMatrix::Dense(d) => scatter(dofs, m, |i, j, v| d.add(i, j, v)),
            MassMatrix::Banded(b, sc) => sc.apply(e, b.storage_mut(), m),
            MassMatrix::Block3(b, sc) => sc.apply(e, b.storage_mut(), m),
            MassMatrix::Block4(b, sc) => sc.apply(e, b.storage_mut(), m),
            MassMatrix::Block6(b, sc) => sc.apply(e, b.storage_mut(), m),
        }
    }

    /// Adds the global mass of element `e`, `Rᵀ·me·R` for its local mass
    /// `me` and first-node angle (cos, sin) = (`c`, `s`) (see
    /// [`crate::element::global_mass`]). Where the block storage can take the
    /// element directly, only its three node-pair blocks are computed.
    #[inline(always)]
    pub fn add_element_rotated(
        &mut self,
        e: usize,
        dofs: &[u32; 6],
        me: &[[f64; 6]; 6],
        c: f64,
        s: f64,
    ) {
        use crate::element::{global_mass, rotated_block};
        let direct = |sc: &ElementScatter| sc.direct.get(e).copied().flatten();
        let ii = || rotated_block(me, 0, 0, c, s);
        let jj = || rotated_block(me, 3, 3, c, s);
        let ji = || rotated_block(me, 3, 0, c, s);
        match self {
            MassMatrix::Block3(b, sc) if direct(sc).is_some() => {
                b.add_direct(direct(sc).unwrap_or_default(), ii, jj, ji)
            }
            MassMatrix::Block4(b, sc) if direct(sc).is_some() => {
                b.add_direct(direct(sc).unwrap_or_default(), ii, jj, ji)
            }
            MassMatrix::Block6(b, sc) if direct(sc).is_some() => {
                b.add_direct(direct(sc).unwrap_or_default(), ii, jj, ji)
            }
            _ => self.add_element(e, dofs, &global_mass(me, c, s)),
        }
    }

    /// Whether the elements form one clamped chain in blocks of 3
    /// (`blocktri::BlockTri::is_clamped_chain`): element `e` joins reduced
    /// coordinates `3(e − 1)..3e` (none for `e = 0`, whose node *i* is
    /// clamped) to `3e..3e + 3`, and nothing else couples them. Then
    /// [`MassMatrix::assemble_chain`] may replace `clear` and
    /// [`MassMatrix::add_element_rotated`].
    pub fn is_clamped_chain(&self) -> bool {
        matches!(self, MassMatrix::Block3(_, sc) if sc.clamped_chain)
    }

    /// A clamped chain ([`MassMatrix::is_clamped_chain`]) whose reduced
    /// coordinates are its node blocks' in order: reduced coordinate `3k + a`
    /// is slot `a` of block `k`. The batch lanes ([`crate::batch`]) take
    /// these.
    pub fn is_plain_clamped_chain(&self) -> bool {
        matches!(self, MassMatrix::Block3(b, sc) if sc.clamped_chain && b.is_identity())
    }

    /// Turns the clamped-chain path off: [`MassMatrix::is_clamped_chain`]
    /// then says no and every element goes through the general scatter
    /// (for tests and benchmarks that compare the two paths).
    pub fn disable_chain_assembly(&mut self) {
        if let MassMatrix::Block3(_, sc) = self {
            sc.clamped_chain = false;
        }
    }

    /// Assembles the whole matrix of a clamped chain
    /// ([`MassMatrix::is_clamped_chain`]) from each element's rotated node
    /// blocks `[ii, jj, ji] = blocks(e)` (as [`MassMatrix::add_element_rotated`]
    /// computes them): each block is written once, without clearing the
    /// storage first. Does nothing for any other matrix.
    #[inline(always)]
    pub fn assemble_chain(&mut self, blocks: impl Fn(usize) -> [[[f64; 3]; 3]; 3]) {
        if let MassMatrix::Block3(b, sc) = self {
            if sc.clamped_chain {
                b.assemble_chain(sc.direct.len(), blocks);
            }
        }
    }

    /// Whether the storage holds entry (i, j) (`add` refuses the others).
    pub fn holds(&self, i: usize, j: usize) -> bool {
        match self {
            MassMatrix::Dense(_) => true,
            MassMatrix::Banded(b, _) => i.abs_diff(j) <= b.bandwidth(),
            MassMatrix::Block3(b, _) => b.holds(i, j),
            MassMatrix::Block4(b, _) => b.holds(i, j),
            MassMatrix::Block6(b, _) => b.holds(i, j),
        }
    }

    /// Adds `v` at (i, j), i ≥ j.
    pub fn add(&mut self, i: usize, j: usize, v: f64) {
        match self {
            MassMatrix::Dense(d) => d.add(i, j, v),
            MassMatrix::Banded(b, _) => b.add(i, j, v),
            MassMatrix::Block3(b, _) => b.add(i, j, v),
            MassMatrix::Block4(b, _) => b.add(i, j, v),
            MassMatrix::Block6(b, _) => b.add(i, j, v),
        }
    }

    /// Factors in place.
    pub fn factor(&mut self) -> Result<(), SolverError> {
        match self {
            MassMatrix::Dense(d) => d.factor(),
            MassMatrix::Banded(b, _) => b.factor(),
            MassMatrix::Block3(b, _) => b.factor(),
            MassMatrix::Block4(b, _) => b.factor(),
            MassMatrix::Block6(b, _) => b.factor(),
        }
    }

    /// Solves `M·x = b` in place (after [`MassMatrix::factor`]); compiled
    /// for AVX where the processor has it (`lanes::avx_detected`).
    #[inline(always)]
    pub fn solve_in_place(&mut self, rhs: &mut [f64]) {
        #[cfg(target_arch = "x86_64")]
        if crate::lanes::avx_detected() {
            // SAFETY: the processor has AVX
            return unsafe { self.solve_avx(rhs) };
        }
        self.solve_any(rhs)
    }

    /// [`MassMatrix::solve_in_place`] compiled for AVX.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    fn solve_avx(&mut self, rhs: &mut [f64]) {
        self.solve_any(rhs)
    }

    /// [`MassMatrix::solve_in_place`]'s body.
    #[inline(always)]
    fn solve_any(&mut self, rhs: &mut [f64]) {
        match self {
            MassMatrix::Dense(d) => d.solve_in_place(rhs),
            MassMatrix::Banded(b, _) => b.solve_in_place(rhs),
            MassMatrix::Block3(b, _) => b.solve_in_place(rhs),
            MassMatrix::Block4(b, _) => b.solve_in_place(rhs),
            MassMatrix::Block6(b, _) => b.solve_in_place(rhs),
        }
    }

    /// Copies the stored matrix of `other` (same kind and size) into `self`,
    /// without allocating: a matrix assembled once can be factored many times
    /// (for benchmarks of the factorization alone).
    pub fn copy_from(&mut self, other: &MassMatrix) {
        match (self, other) {
            (MassMatrix::Dense(a), MassMatrix::Dense(b)) => a.copy_from(b),
            (MassMatrix::Banded(a, _), MassMatrix::Banded(b, _)) => a.copy_from(b),
            (MassMatrix::Block3(a, _), MassMatrix::Block3(b, _)) => a.copy_from(b),
            (MassMatrix::Block4(a, _), MassMatrix::Block4(b, _)) => a.copy_from(b),
            (MassMatrix::Block6(a, _), MassMatrix::Block6(b, _)) => a.copy_from(b),
            _ => panic!("copy_from between different kinds of mass matrix"),
        }
    }

    /// The assembled (not yet factored) matrix as a dense row-major `n·n` array.
    pub fn to_dense(&self) -> Vec<f64> {
        match self {
            MassMatrix::Dense(d) => d.to_dense(),
            MassMatrix::Banded(b, _) => b.to_dense(),
            MassMatrix::Block3(b, _) => b.to_dense(),
            MassMatrix::Block4(b, _) => b.to_dense(),
            MassMatrix::Block6(b, _) => b.to_dense(),
        }
    }
}

/// Precomputed scatter of element blocks into band or block storage: for
/// element `e`, `entries[ranges[e].0 .. ranges[e].1]` are (storage offset,
/// flat index `6·a + b` into the element block) for the free lower-triangle
/// entries (twice for an entry stored in both triangles).
#[derive(Debug, Clone)]
pub struct ElementScatter {
    entries: Vec<(u32, u32)>,
    ranges: Vec<(u32, u32)>,
    /// Block storage only: elements added directly, without the table (see
    /// [`blocktri::BlockTri::direct_placement`]).
    direct: Vec<Option<(u32, u8, u8)>>,
    /// Blocks of 3 only: the elements form one clamped chain (see
    /// [`blocktri::BlockTri::is_clamped_chain`]).
    clamped_chain: bool,
}

impl ElementScatter {
    fn build(
        element_dofs: &[[u32; 6]],
        offsets: impl Fn(usize, usize) -> (usize, Option<usize>),
    ) -> ElementScatter {
        let mut sc = ElementScatter {
            entries: Vec::new(),
            ranges: Vec::new(),
            direct: Vec::new(),
            clamped_chain: false,
        };
        for dofs in element_dofs {
            let start = sc.entries.len() as u32;
            for a in 0..6 {
                for b in 0..6 {
                    let (ra, rb) = (dofs[a], dofs[b]);
                    if ra != FIXED && rb != FIXED && rb <= ra {
                        let (o, m) = offsets(ra as usize, rb as usize);
                        sc.entries.push((o as u32, (6 * a + b) as u32));
                        if let Some(m) = m {
                            sc.entries.push((m as u32, (6 * a + b) as u32));
                        }
                    }
                }
            }
            sc.ranges.push((start, sc.entries.len() as u32));
        }
        sc
    }

    #[inline(always)]
    fn apply(&self, e: usize, a: &mut [f64], m: &[[f64; 6]; 6]) {
        let (s, t) = self.ranges[e];
        let m = m.as_flattened();
        for &(off, k) in &self.entries[s as usize..t as usize] {
            a[off as usize] += m[k as usize];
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
