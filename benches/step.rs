//! Cost of one RK4 step (four mass assemblies + factorizations + force
//! evaluations) against model size, dense vs banded mass solver.
//!
//! Run: `cargo bench --bench step` (prints a table; no assertions).

#[path = "common.rs"]
mod common;

use flexlink_solver::simulate::Run;
use flexlink_solver::{Model, Scenario};

fn main() {
    println!(
        "{:>8} {:>6} {:>4} {:>14} {:>14} {:>14} {:>12}",
        "elements", "dof", "bw", "dense ns/step", "banded ns/step", "block ns/step", "block ns/dof"
    );
    for n in [2u32, 4, 8, 12, 16, 32, 64] {
        let mut row = Vec::new();
        let mut dof = 0;
        let mut bw = 0;
        for solver in ["dense", "banded", "block_tridiagonal"] {
            let text = common::cantilever(n, solver);
            let sc = Scenario::from_toml_str(&text, "bench").unwrap();
            let model = Model::build(&sc, "bench").unwrap();
            dof = model.n_red();
            bw = model.reduction.bandwidth;
            let mut run = Run::new(&model);
            let (_, med) = common::time_ns(
                || {
                    let out = run.run_with(100, u64::MAX, |_, _| {});
                    assert!(
                        matches!(out, flexlink_solver::Outcome::Completed { .. }),
                        "{out:?}"
                    );
                },
                7,
                60.0,
            );
            row.push(med / 100.0);
        }
        println!(
            "{n:>8} {dof:>6} {bw:>4} {:>14.1} {:>14.1} {:>14.1} {:>12.2}",
            row[0],
            row[1],
            row[2],
            row[2] / dof as f64
        );
    }
}
