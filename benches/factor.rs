//! The reduced mass matrix factorization + one solve alone: faer dense LLᵀ vs
//! the band Cholesky, on the Example 1 mass matrix at each size.
//!
//! Run: `cargo bench --bench factor`.

#[path = "common.rs"]
mod common;

use flexlink_solver::linalg::{MassMatrix, MassSolverKind};
use flexlink_solver::statics::mass_matrix;
use flexlink_solver::{Model, Scenario};

fn main() {
    println!(
        "{:>8} {:>6} {:>4} {:>16} {:>16} {:>8}",
        "elements", "dof", "bw", "dense ns", "banded ns", "ratio"
    );
    for n in [1u32, 2, 4, 8, 12, 16, 32, 64] {
        let sc = Scenario::from_toml_str(&common::cantilever(n, "auto"), "bench").unwrap();
        let model = Model::build(&sc, "bench").unwrap();
        let q = model.reference_q();
        let m = mass_matrix(&model, &q);
        let (dof, bw) = (model.n_red(), model.reduction.bandwidth);
        let mut times = Vec::new();
        for kind in [MassSolverKind::Dense, MassSolverKind::Banded] {
            let mut mm = MassMatrix::new(kind, dof, bw, &model.reduction.blocks);
            let mut rhs = vec![1.0; dof];
            let (_, med) = common::time_ns(
                || {
                    mm.clear();
                    for i in 0..dof {
                        for j in i.saturating_sub(bw)..=i {
                            mm.add(i, j, m[(i, j)]);
                        }
                    }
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
            "{n:>8} {dof:>6} {bw:>4} {:>16.1} {:>16.1} {:>8.2}",
            times[0],
            times[1],
            times[0] / times[1]
        );
    }
}
