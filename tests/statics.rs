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

/// Large-deflection limit: for a tip load P on an inextensible elastica the
/// tip deflection is `δ = δ_lin·(1 − (4/35)·(P·L²/EI)² + O(P⁴))` (perturbation
/// of the elastica). The finite-segment model's nonlinear static solution
/// converges to that correction as elements are added.
#[test]
fn nonlinear_static_converges_to_the_elastica_correction() {
    let lambda = 1.0 * L * L / EI;
    let elastica = -4.0 / 35.0 * lambda * lambda;
    let mut rels = Vec::new();
    for &n in &[4u32, 8, 16, 32] {
        let m = model(&cantilever_toml(0.0, n, 1.8e9, 0.0, 0.0, 1e-6, 1e-3));
        let q = nonlinear_static(&m, 0.0, 1e-15, 50).unwrap();
        let want = analytic_tip_deflection(L, 0.0, 0.0, EI, 1.0);
        let rel = (tip_y(&m, &q) - want) / want;
        eprintln!(
            "elements {n:2}: relative correction {rel:.6e} (elastica {elastica:.6e}, ratio {:.5})",
            rel / elastica
        );
        rels.push(rel);
    }
    let last = *rels.last().unwrap();
    assert!(
        ((last - elastica) / elastica).abs() < 0.01,
        "{last} vs {elastica}"
    );
    for w in rels.windows(2) {
        assert!(
            (w[1] - elastica).abs() < (w[0] - elastica).abs(),
            "no convergence: {rels:?}"
        );
    }
}

#[test]
fn a_mechanism_has_no_static_solution_and_says_so() {
    // a clamped link and a second one on an unactuated perfect joint: the
    // stiffness is singular, and a tip load has no equilibrium
    let link = "\n[[link]]\nlength = 0.4\nea = 1.8e7\nei = 13.5\nmass_per_length = 0.72\nrigid_left = 0.025\nrigid_right = 0.025\nelements = 2\n";
    let text = format!(
        "[simulation]\nend_time = 0.01\ntime_step = 1e-6\n[base]\nsupport = \"clamped\"\n{link}{link}[[load]]\nlink = 2\nfy = 1.0\n"
    );
    let err = linear_static(&model(&text), 0.0).expect_err("a mechanism");
    assert!(err.to_string().contains("singular"), "{err}");
    // the conventional formulation keeps the joint as an equation: refused
    let conv = model(&format!("formulation = \"conventional\"\n{text}"));
    let err = linear_static(&conv, 0.0).expect_err("constrained");
    assert!(
        err.to_string().contains("conventional formulation"),
        "{err}"
    );
}
