//! RK4 stability: the polynomial's known limits, the finite-difference
//! Jacobian against the assembled matrices, and the prediction against
//! simulation.

use crate::common::{cantilever_toml, model};
use faer::linalg::solvers::Solve;
use flexlink_solver::simulate::run_model;
use flexlink_solver::stability::{jacobian, predict, rk4_amplification, rk4_step_limit};
use flexlink_solver::statics::{mass_matrix, tangent_stiffness_matrix};
use flexlink_solver::{Model, Outcome};

#[test]
fn rk4_stability_limits_on_the_axes() {
    // negative real axis: the root of 1 + z + z²/2 + z³/6 + z⁴/24 = −1,
    // z = −2.785293563405282; imaginary axis: |R(iy)|² = 1 − y⁶/72 + y⁸/576 → y = 2√2.
    assert!((rk4_step_limit(-1.0, 0.0) - 2.785293563405282).abs() < 1e-9);
    assert!((rk4_step_limit(-1e6, 0.0) * 1e6 - 2.785293563405282).abs() < 1e-9);
    assert!((rk4_step_limit(0.0, 3.0) * 3.0 - 8f64.sqrt()).abs() < 1e-9);
    assert!((rk4_amplification(-2.785293563405282, 0.0) - 1.0).abs() < 1e-12);
    assert_eq!(rk4_step_limit(0.0, 0.0), f64::INFINITY);
}

#[test]
fn jacobian_is_minus_inverse_mass_times_stiffness_and_damping() {
    // At rest and undeformed: ∂q̈/∂q = −M⁻¹·K_t, ∂q̈/∂q̇ = −α·I − β·M⁻¹·K_t
    // (assembled separately by statics::mass_matrix / tangent_stiffness_matrix).
    let (alpha, beta) = (0.1, 1.6e-4);
    let m = model(
        &cantilever_toml(0.05, 4, 1.8e7, alpha, beta, 1e-6, 0.5).replace("fy = 1.0", "fy = 0.0"),
    );
    let n = m.n_red();
    let q0 = m.reference_q();
    let (mm, k) = (mass_matrix(&m, &q0), tangent_stiffness_matrix(&m, &q0));
    let minv_k = mm.partial_piv_lu().solve(&k);
    let jac = jacobian(&m).unwrap();
    let scale = (0..n).map(|i| minv_k[(i, i)].abs()).fold(0.0, f64::max);
    for r in 0..n {
        for c in 0..n {
            let dq = jac[(n + r, c)] + minv_k[(r, c)];
            let dv = jac[(n + r, n + c)] + beta * minv_k[(r, c)] + if r == c { alpha } else { 0.0 };
            assert!(dq.abs() < 1e-6 * scale, "∂q̈/∂q [{r}][{c}] off by {dq}");
            assert!(
                dv.abs() < 1e-6 * beta * scale + 1e-9,
                "∂q̈/∂q̇ [{r}][{c}] off by {dv}"
            );
        }
    }
}

fn completes(m: &Model, dt: f64) -> bool {
    let mut m2 = m.clone();
    m2.settings.dt = dt;
    m2.settings.n_steps = (m.scenario.simulation.end_time / dt).ceil() as u64;
    let steps = m2.settings.n_steps;
    matches!(
        run_model(&m2, steps, u64::MAX, |_, _| {}).0,
        Outcome::Completed { .. }
    )
}

#[test]
fn prediction_brackets_the_simulated_limit_for_example1() {
    // Table I data, EA = 1.8e7 N, 6.25 % rigid zones, 4 elements, 0.5 s.
    let m = model(&cantilever_toml(0.05, 4, 1.8e7, 0.1, 1.6e-4, 1e-6, 0.5));
    let p = predict(&m).unwrap();
    eprintln!(
        "predicted dt {:.6e} s, limiting λ = {:?}, radius {:.3e}",
        p.dt, p.limiting_eigenvalue, p.spectral_radius
    );
    assert_eq!(p.unstable_eigenvalues, 0);
    // the limiting mode is an overdamped axial one: real, near −β·ω²
    assert!(p.limiting_eigenvalue.1.abs() < 1e-6 * p.limiting_eigenvalue.0.abs());
    assert!(
        completes(&m, 0.98 * p.dt),
        "0.98·h_pred must stay bounded over 0.5 s"
    );
    assert!(!completes(&m, 1.02 * p.dt), "1.02·h_pred must blow up");
}

/// The prediction's dense method is refused above its size (instead of
/// allocating a 2n × 2n Jacobian without bound) with a typed error that
/// says it skips; at the limit it still predicts, in about a second.
#[test]
fn the_dense_prediction_skips_models_above_its_size() {
    use flexlink_solver::stability::MAX_DENSE_COORDINATES;
    use flexlink_solver::SolverError;
    // a clamped cantilever of k elements has 3k reduced coordinates
    let at = |k: u32| model(&cantilever_toml(0.0, k, 1.8e7, 0.1, 1.6e-4, 1e-6, 1e-3));
    let big = at(MAX_DENSE_COORDINATES as u32 / 3 + 1);
    assert!(big.n_red() > MAX_DENSE_COORDINATES);
    let start = std::time::Instant::now();
    let e = predict(&big).expect_err("too large");
    assert!(start.elapsed().as_secs_f64() < 0.5);
    assert_eq!(
        e,
        SolverError::TooLargeForDense {
            coordinates: big.n_red(),
            max: MAX_DENSE_COORDINATES
        }
    );
    let msg = e.to_string();
    assert!(
        msg.contains("skipped") && msg.contains(&MAX_DENSE_COORDINATES.to_string()),
        "{msg}"
    );
    assert!(jacobian(&big).is_err());
    let edge = at(MAX_DENSE_COORDINATES as u32 / 3);
    assert_eq!(edge.n_red(), MAX_DENSE_COORDINATES);
    let p = predict(&edge).expect("at the limit");
    assert!(p.dt > 0.0 && p.dt.is_finite(), "{p:?}");
}
