//! Banded and dense Cholesky agree with each other and solve random SPD band
//! systems to a residual of order n·ε.

use crate::common::Rng;
use flexlink_solver::linalg::{MassMatrix, MassSolverKind};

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
        let mut sols = Vec::new();
        for kind in [MassSolverKind::Dense, MassSolverKind::Banded] {
            let mut m = MassMatrix::new(kind, n, bw);
            for i in 0..n {
                for j in 0..=i {
                    if i - j <= bw {
                        m.add(i, j, s[i * n + j]);
                    }
                }
            }
            assert_eq!(m.to_dense(), s, "{kind:?} storage");
            m.factor().unwrap();
            let mut x = b.clone();
            m.solve_in_place(&mut x);
            for i in 0..n {
                let r: f64 = (0..n).map(|j| s[i * n + j] * x[j]).sum::<f64>() - b[i];
                assert!(
                    r.abs() < 1e-13 * n as f64 * 10.0,
                    "{kind:?} n={n} residual {r}"
                );
            }
            sols.push(x);
        }
        for (x, y) in sols[0].iter().zip(&sols[1]) {
            assert!((x - y).abs() < 1e-12);
        }
    }
}

#[test]
fn non_positive_definite_is_an_error_not_a_panic() {
    for kind in [MassSolverKind::Dense, MassSolverKind::Banded] {
        let mut m = MassMatrix::new(kind, 3, 1);
        m.add(0, 0, 1.0);
        m.add(1, 1, -1.0);
        m.add(2, 2, 1.0);
        assert!(m.factor().is_err(), "{kind:?}");
    }
}
