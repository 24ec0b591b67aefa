//! Banded, block-tridiagonal and dense Cholesky agree with each other and
//! solve random SPD band and block systems to a residual of order n·ε.

use crate::common::Rng;
use flexlink_solver::linalg::{BlockLayout, MassMatrix, MassSolverKind};

/// Layout with one block per run of `sizes`.
fn layout(sizes: &[usize]) -> BlockLayout {
    let groups: Vec<u32> = sizes
        .iter()
        .enumerate()
        .flat_map(|(k, &s)| std::iter::repeat_n(k as u32, s))
        .collect();
    BlockLayout::from_groups(&groups, &[])
}

/// Stores the non-zeros of the dense row-major SPD matrix `s` in a `kind`
/// matrix (checking the storage reads back), factors, solves `s·x = b` and
/// checks the residual against `tol·10·n`; returns `x`.
fn solve_checked(
    kind: MassSolverKind,
    bw: usize,
    lay: &BlockLayout,
    s: &[f64],
    b: &[f64],
    tol: f64,
    what: &str,
) -> Vec<f64> {
    let n = b.len();
    let mut m = MassMatrix::new(kind, n, bw, lay);
    for i in 0..n {
        for j in 0..=i {
            if s[i * n + j] != 0.0 {
                m.add(i, j, s[i * n + j]);
            }
        }
    }
    assert_eq!(m.to_dense(), s, "{kind:?} storage, {what}");
    m.factor().unwrap();
    let mut x = b.to_vec();
    m.solve_in_place(&mut x);
    for i in 0..n {
        let r: f64 = (0..n).map(|j| s[i * n + j] * x[j]).sum::<f64>() - b[i];
        assert!(
            r.abs() < tol * n as f64 * 10.0,
            "{kind:?} {what} residual {r}"
        );
    }
    x
}

#[test]
fn banded_and_dense_solve_random_spd_band_systems() {
    let mut rng = Rng::new(11);
    for &(n, bw) in &[
        (1usize, 0usize),
        (3, 2),
        (12, 5),
        (30, 5),
        (64, 7),
        (20, 19),
    ] {
        // A = Bᵀ·B + n·I with B banded → SPD with half-bandwidth bw
        let mut a = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..n {
                if i.abs_diff(j) <= bw {
                    a[i * n + j] = rng.range(-1.0, 1.0);
                }
            }
        }
        let mut s = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..n {
                if i.abs_diff(j) <= bw {
                    s[i * n + j] = 0.5 * (a[i * n + j] + a[j * n + i]);
                }
            }
            s[i * n + i] += 2.0 * (bw as f64 + 1.0);
        }
        let b: Vec<f64> = (0..n).map(|_| rng.range(-1.0, 1.0)).collect();
        let sols: Vec<Vec<f64>> = [MassSolverKind::Dense, MassSolverKind::Banded]
            .into_iter()
            .map(|kind| solve_checked(kind, bw, &layout(&[n]), &s, &b, 1e-13, &format!("n={n}")))
            .collect();
        for (x, y) in sols[0].iter().zip(&sols[1]) {
            assert!((x - y).abs() < 1e-12);
        }
    }
}

/// Random SPD block-tridiagonal systems with blocks of 1 to 4 coordinates:
/// the block kernel (padded to 3 or 4) agrees with faer's dense LLᵀ and its
/// residual is of order n·ε.
#[test]
fn block_tridiagonal_solves_random_spd_block_systems() {
    let mut rng = Rng::new(23);
    for sizes in [
        vec![3usize],
        vec![3, 3, 3, 3],
        vec![1, 3, 3, 3, 3],
        vec![3, 3, 4, 3, 3, 4, 3],
        vec![2, 4, 1, 4, 3],
        vec![3; 21],
    ] {
        let n: usize = sizes.iter().sum();
        let lay = layout(&sizes);
        let block: Vec<usize> = lay.block_of.iter().map(|&b| b as usize).collect();
        let mut s = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..=i {
                if block[i] - block[j] <= 1 {
                    let v = rng.range(-1.0, 1.0);
                    s[i * n + j] = v;
                    s[j * n + i] = v;
                }
            }
            s[i * n + i] = 4.0 * 4.0 + rng.range(0.0, 1.0);
        }
        let b: Vec<f64> = (0..n).map(|_| rng.range(-1.0, 1.0)).collect();
        let sols: Vec<Vec<f64>> = [MassSolverKind::Dense, MassSolverKind::BlockTridiagonal]
            .into_iter()
            .map(|kind| solve_checked(kind, n - 1, &lay, &s, &b, 1e-14, &format!("{sizes:?}")))
            .collect();
        for (x, y) in sols[0].iter().zip(&sols[1]) {
            assert!((x - y).abs() < 1e-13, "{sizes:?}: {x} vs {y}");
        }
    }
}

/// Groups are merged until every element couples neighbouring blocks only:
/// a perfect joint's outboard θ (a group of one) joins a block of 4.
#[test]
fn block_layout_merges_groups_spanning_more_than_two_blocks() {
    // reduced DOFs: node A (x, y, θ) = 0..3, node B (θ) = 3, node C (x, y, θ) = 4..7;
    // an element from B (sharing A's x, y) to C touches groups A, B and C.
    let groups = [0, 0, 0, 1, 2, 2, 2];
    let lay = BlockLayout::from_groups(&groups, &[[0, 1, 3, 4, 5, 6]]);
    assert_eq!(lay.n_blocks, 2);
    assert_eq!(lay.max_block, 4);
    assert_eq!(lay.block_of, vec![0, 0, 0, 1, 1, 1, 1]);
    // without the element the three groups stay
    let lay = BlockLayout::from_groups(&groups, &[]);
    assert_eq!((lay.n_blocks, lay.max_block), (3, 3));
}

/// Blocks that are indefinite only in a leading 2×2 minor or only in the
/// whole 3×3 (or 4×4) determinant are refused too, with blocks of 3 and 4.
#[test]
fn block_kernel_refuses_blocks_indefinite_in_any_minor() {
    // [[1, 2], [2, 1]]: s00 > 0, the 2×2 minor −3 < 0
    let minor2 = [[1.0, 0.0, 0.0], [2.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    // [[1, 0, 2], [0, 1, 0], [2, 0, 1]]: 2×2 minor 1 > 0, det −3 < 0
    let det3 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [2.0, 0.0, 1.0]];
    for (name, lower) in [("2x2 minor", minor2), ("3x3 determinant", det3)] {
        for sizes in [vec![3usize], vec![3, 3], vec![4, 3]] {
            let n: usize = sizes.iter().sum();
            let lay = layout(&sizes);
            // the block kernel refuses it, and faer's dense factorization
            // agrees that it is not positive definite
            for kind in [MassSolverKind::BlockTridiagonal, MassSolverKind::Dense] {
                let mut m = MassMatrix::new(kind, n, n - 1, &lay);
                // a well-conditioned matrix, with the bad block in the last three coordinates
                for i in 0..n - 3 {
                    m.add(i, i, 1.0);
                }
                for i in 0..3 {
                    for j in 0..=i {
                        m.add(n - 3 + i, n - 3 + j, lower[i][j]);
                    }
                }
                assert!(m.factor().is_err(), "{kind:?}: {name}, blocks {sizes:?}");
            }
        }
    }
}

#[test]
fn non_positive_definite_is_an_error_not_a_panic() {
    for kind in [
        MassSolverKind::Dense,
        MassSolverKind::Banded,
        MassSolverKind::BlockTridiagonal,
    ] {
        let mut m = MassMatrix::new(kind, 3, 1, &layout(&[1, 1, 1]));
        m.add(0, 0, 1.0);
        m.add(1, 1, -1.0);
        m.add(2, 2, 1.0);
        assert!(m.factor().is_err(), "{kind:?}");
    }
}
