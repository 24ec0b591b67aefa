//! The reduced mass matrix factorization + one solve alone, on Example 1's
//! mass matrix at each size: faer's dense LLᵀ, faer's sparse Cholesky with
//! its symbolic part (ordering, elimination tree, pattern of L) computed
//! once and only the numeric factorization repeated, the band Cholesky and
//! the block-tridiagonal LDLᵀ. Each timing is one factorization and one
//! solve of the assembled matrix (restored by a copy where the factorization
//! overwrites it; faer's sparse factor reads its input).
//!
//! Run: `cargo bench --bench factor`.

#[path = "common.rs"]
mod common;

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::cholesky::{factorize_symbolic_cholesky, LltRef};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, MatMut, Par, Side};
use flexlink_solver::linalg::{MassMatrix, MassSolverKind};
use flexlink_solver::statics::mass_matrix;
use flexlink_solver::{Model, Scenario};

fn main() {
    println!(
        "{:>8} {:>5} {:>12} {:>12} {:>12} {:>12} {:>12}",
        "elements", "dof", "dense ns", "sparse ns", "banded ns", "block ns", "dense/block"
    );
    for n in [1u32, 2, 4, 8, 12, 16, 32, 64] {
        let sc = Scenario::from_toml_str(&common::cantilever(n, "auto"), "bench").unwrap();
        let model = Model::build(&sc, "bench").unwrap();
        let q = model.reference_q();
        let m = mass_matrix(&model, &q);
        let (dof, bw) = (model.n_red(), model.reduction.bandwidth);
        let blocks = &model.reduction.blocks;
        let mut times = Vec::new();
        // the lower-triangle pattern of the block structure, column by column
        let blk = &blocks.block_of;
        let (mut col_ptr, mut row_idx) = (vec![0usize], Vec::new());
        for j in 0..dof {
            for i in j..dof {
                if blk[i] - blk[j] <= 1 {
                    row_idx.push(i);
                }
            }
            col_ptr.push(row_idx.len());
        }
        let sym = SymbolicSparseColMatRef::new_checked(dof, dof, &col_ptr, None, &row_idx);
        let symbolic =
            factorize_symbolic_cholesky(sym, Side::Lower, Default::default(), Default::default())
                .unwrap();
        let mut l_values = vec![0.0; symbolic.len_val()];
        let mut vals = vec![0.0; row_idx.len()];
        for j in 0..dof {
            for k in col_ptr[j]..col_ptr[j + 1] {
                vals[k] = m[(row_idx[k], j)];
            }
        }
        let mut fmem = MemBuffer::new(
            symbolic.factorize_numeric_llt_scratch::<f64>(Par::Seq, Default::default()),
        );
        let mut smem = MemBuffer::new(symbolic.solve_in_place_scratch::<f64>(1, Par::Seq));
        for kind in [
            MassSolverKind::Dense,
            MassSolverKind::Dense, // placeholder for the sparse column
            MassSolverKind::Banded,
            MassSolverKind::BlockTridiagonal,
        ]
        .into_iter()
        .enumerate()
        {
            let mut rhs = vec![1.0; dof];
            if kind.0 == 1 {
                let (_, med) = common::time_ns(
                    || {
                        let a = SparseColMatRef::new(sym, &vals);
                        symbolic
                            .factorize_numeric_llt::<f64>(
                                &mut l_values,
                                a,
                                Side::Lower,
                                Default::default(),
                                Par::Seq,
                                MemStack::new(&mut fmem),
                                Default::default(),
                            )
                            .unwrap();
                        rhs.iter_mut().for_each(|v| *v = 1.0);
                        let x = MatMut::from_column_major_slice_mut(&mut rhs, dof, 1);
                        LltRef::new(&symbolic, &l_values).solve_in_place_with_conj(
                            Conj::No,
                            x,
                            Par::Seq,
                            MemStack::new(&mut smem),
                        );
                        std::hint::black_box(&rhs);
                    },
                    7,
                    40.0,
                );
                times.push(med);
                continue;
            }
            let mut assembled = MassMatrix::new(kind.1, dof, bw, blocks);
            for i in 0..dof {
                for j in 0..=i {
                    if blk[i] - blk[j] <= 1 {
                        assembled.add(i, j, m[(i, j)]);
                    }
                }
            }
            let mut mm = MassMatrix::new(kind.1, dof, bw, blocks);
            let (_, med) = common::time_ns(
                || {
                    mm.copy_from(&assembled);
                    mm.factor().unwrap();
                    rhs.iter_mut().for_each(|v| *v = 1.0);
                    mm.solve_in_place(&mut rhs);
                    std::hint::black_box(&rhs);
                },
                7,
                40.0,
            );
            times.push(med);
        }
        println!(
            "{n:>8} {dof:>5} {:>12.1} {:>12.1} {:>12.1} {:>12.1} {:>12.2}",
            times[0],
            times[1],
            times[2],
            times[3],
            times[0] / times[3]
        );
    }
}
