//! Static cantilever with rigid root and tip against the analytic deflection.

use crate::common::{analytic_tip_deflection, cantilever_toml, model};
use flexlink_solver::statics::{linear_static, nonlinear_static};

const L: f64 = 0.8;
const EI: f64 = 13.5;

fn tip_y(m: &flexlink_solver::Model, q: &[f64]) -> f64 {
    let mut x = vec![0.0; m.mesh.n_full()];
    m.reduction.expand(q, &mut x);
    x[3 * m.mesh.links[0].last + 1]
}

/// The analytic value does not depend on EA. With EA = 1.8e7 N the solve
/// agrees to 1e-9; with Table I's 1.8e9 N the condition number of the
/// stiffness grows 100-fold and the agreement is 1.1e-9 (asserted at 1e-8).
#[test]
fn linear_static_tip_deflection_is_analytic() {
    for (ea, tol) in [(1.8e7, 1e-9), (1.8e9, 1e-8)] {
        linear_static_case(ea, tol);
    }
}

fn linear_static_case(ea: f64, tol: f64) {
    for &n in &[1u32, 2, 4, 8] {
        for &ratio in &[0.0, 0.0125, 0.025, 0.0375, 0.05, 0.0625] {
            let r = ratio * L;
            if n == 1 && 2.0 * r >= L {
                continue;
            }
            let m = model(&cantilever_toml(r, n, ea, 0.0, 0.0, 1e-6, 1e-3));
            let q = linear_static(&m, 0.0).unwrap();
            let got = tip_y(&m, &q);
            let want = analytic_tip_deflection(L, r, r, EI, 1.0);
            assert!(
                ((got - want) / want).abs() < tol,
                "EA={ea} n={n} ratio={ratio}: {got} vs {want}"
            );
        }
    }
}

#[test]
fn nonlinear_equilibrium_is_within_1e3_of_linear() {
    for &ratio in &[0.0, 0.0625] {
        let r = ratio * L;
        let m = model(&cantilever_toml(r, 4, 1.8e9, 0.0, 0.0, 1e-6, 1e-3));
        let q = nonlinear_static(&m, 0.0, 1e-14, 50).unwrap();
        let got = tip_y(&m, &q);
        let want = analytic_tip_deflection(L, r, r, EI, 1.0);
        let rel = (got - want) / want;
        eprintln!(
            "ratio {ratio}: nonlinear tip y {got:.9e}, linear {want:.9e}, relative {rel:.3e}"
        );
        // geometric nonlinearity of order (δ/L)²: small but not zero
        assert!(
            rel.abs() < 1e-3 && rel.abs() > 1e-7,
            "relative difference {rel}"
        );
    }
}
