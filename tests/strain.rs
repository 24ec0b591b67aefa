//! The chord strain measure (`[[link]] axial_strain = "chord"`) in whole
//! models: conservation laws of a free spinning chain, the energy balance
//! with damping and a torque, both formulations, and generalized-α (whose
//! iteration matrix carries the measure's tangent). The element-level checks
//! (gradient, tangent, geometric stiffness) are in `tests/element.rs`.

use crate::common::{cantilever_toml, model};
use flexlink_solver::scenario::IntegratorChoice;
use flexlink_solver::simulate::run_model;
use flexlink_solver::{simulate, Outcome};

const RHO: f64 = 0.72;

fn chord_link(ea: f64, alpha: f64, beta: f64, rigid: f64, elements: u32) -> String {
    format!(
        "\n[[link]]\nlength = 0.4\nea = {ea:e}\nei = 13.5\nmass_per_length = {RHO:e}\nalpha = {alpha:e}\nbeta = {beta:e}\nrigid_left = {rigid:e}\nrigid_right = {rigid:e}\nelements = {elements}\naxial_strain = \"chord\"\n"
    )
}

fn with_chord(text: &str) -> String {
    text.replace("elements = ", "axial_strain = \"chord\"\nelements = ")
}

#[test]
fn free_spinning_chord_chain_conserves_angular_momentum_and_energy() {
    // pinned two-link chain, perfect joint, no torque or damping, spun at
    // 20 rad/s so that the centrifugal tension matters
    let text = format!(
        "[simulation]\nend_time = 0.1\ntime_step = 1e-6\nsample_interval = 0.01\n[base]\nsupport = \"pinned\"\n[initial]\nangular_velocity = 20.0\n{}{}",
        chord_link(1.8e7, 0.0, 0.0, 0.025, 3),
        chord_link(1.8e7, 0.0, 0.0, 0.025, 3)
    );
    let m = model(&text);
    let crate::common::FreeRun {
        h0,
        h_drift,
        e_drift,
        e_closed,
    } = crate::common::free_run(&m);
    eprintln!("chord chain: angular momentum drift {h_drift:.3e}, energy drift {e_drift:.3e}, with W_M {e_closed:.3e}");
    let j = RHO * 0.8f64.powi(3) / 3.0;
    assert!(
        (h0 - 20.0 * j).abs() < 1e-12 * j * 20.0,
        "H0 = J·ω for a rigid spin"
    );
    // measured: 1.1e-11 and 1.1e-13
    assert!(h_drift < 1e-9, "angular momentum drift {h_drift}");
    assert!(e_closed < 1e-11, "energy balance {e_closed}");
}

#[test]
fn chord_energy_balance_closes_with_damping_and_a_torque() {
    let text = format!(
        "[simulation]\nend_time = 0.2\ntime_step = 1e-6\nsample_interval = 0.002\n[base]\nsupport = \"pinned\"\n{}{}[[actuator]]\njoint = 0\nkind = \"torque\"\ntorque = 2.0\nprofile = {{ kind = \"ramp\", t0 = 0.0, t1 = 0.05 }}\n",
        chord_link(1.8e7, 0.5, 1e-5, 0.02, 3),
        chord_link(1.8e7, 0.5, 1e-5, 0.02, 3)
    );
    let (out, h) = simulate(&model(&text));
    assert!(matches!(out, Outcome::Completed { .. }), "{out:?}");
    let (bal, emax) = crate::common::energy_balance(&h);
    let dmax = h
        .column("dissipated_energy")
        .unwrap()
        .iter()
        .cloned()
        .fold(0.0, f64::max);
    eprintln!("chord, damped, torque: |KE + U − W + D − W_M| ≤ {bal:.3e} J of {emax:.3e} J; dissipated {dmax:.3e} J");
    assert!(emax > 1e-2 && dmax > 1e-4 * emax);
    // measured: 2.4e-14 of the energy
    assert!(bal < 1e-11 * emax, "energy balance {bal} of {emax}");
}

/// The conventional formulation (rigid bodies for the zones, constraint
/// equations, only the flexible parts meshed) with chord elements agrees
/// with the proposed one as closely as it does with eq. (6)'s: the two
/// meshes differ (4 elements over the link or over its flexible part), the
/// kinematics of an element's flexible part do not.
#[test]
fn both_formulations_agree_with_the_chord_measure() {
    let paper = cantilever_toml(0.05, 4, 1.8e7, 0.0, 0.0, 2e-6, 0.05);
    let tip = |text: &str| {
        let (out, h) = simulate(&model(text));
        assert!(matches!(out, Outcome::Completed { .. }), "{out:?}");
        h.column("link1_tip_y").unwrap().to_vec()
    };
    let gap = |text: &str| {
        let proposed = tip(text);
        let conventional = tip(&format!("formulation = \"conventional\"\n{text}"));
        let peak = proposed.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        (
            crate::common::max_abs_diff(&proposed, &conventional) / peak,
            peak,
        )
    };
    let (g_paper, _) = gap(&paper);
    let (g_chord, peak) = gap(&with_chord(&paper));
    eprintln!("proposed vs conventional, of the peak: chord {g_chord:.3e}, eq. (6) {g_paper:.3e}");
    assert!(peak > 1e-3);
    assert!(
        g_chord < 1.2 * g_paper && g_chord > 0.8 * g_paper,
        "chord {g_chord}, eq. (6) {g_paper}"
    );
}

/// Generalized-α on the chord element: Example 1's cantilever with its rigid
/// zones, EA = 1.8e7 N, 0.2 s; the tip follows RK4's (both chord) to 1e-4 of
/// its peak, and modified Newton converges fast with the measure's tangent
/// in the iteration matrix (few iterations, few factorizations).
#[test]
fn generalized_alpha_follows_rk4_with_the_chord_measure() {
    let rk4 = with_chord(&cantilever_toml(0.05, 4, 1.8e7, 0.1, 1.6e-4, 1e-6, 0.2));
    let alpha = rk4.replace(
        "time_step = 1e-6",
        "time_step = 1e-4\nintegrator = \"generalized_alpha\"",
    );
    let ma = model(&alpha);
    assert_eq!(
        ma.scenario.simulation.integrator,
        IntegratorChoice::GeneralizedAlpha
    );
    let tip = |text: &str| {
        let (out, h) = simulate(&model(text));
        assert!(matches!(out, Outcome::Completed { .. }), "{out:?}");
        h.column("link1_tip_y").unwrap().to_vec()
    };
    let (a, b) = (tip(&rk4), tip(&alpha));
    let peak = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let diff = crate::common::max_abs_diff(&a, &b);
    let (_, _, stats) = run_model(&ma, ma.settings.n_steps, u64::MAX, |_, _| {});
    let per_step = stats.newton_iterations as f64 / stats.steps as f64;
    eprintln!(
        "chord, generalized-α vs RK4: {diff:.3e} m of {peak:.3e} m; {per_step:.2} Newton iterations per step, {} factorizations in {} steps",
        stats.factorizations, stats.steps
    );
    assert!(diff < 1e-4 * peak, "{diff} of {peak}");
    assert!(per_step < 4.0, "{per_step} iterations per step");
    assert!(stats.factorizations * 4 < stats.steps, "{stats:?}");
}

/// First bending frequency (rad/s) of a uniform cantilever under a dead
/// axial tip tension `p`: `EI·w⁗ − p·w″ + ρA·ẅ = 0`, `w(0) = w′(0) = 0`,
/// `w″(L) = 0`, `EI·w‴(L) − p·w′(L) = 0`; with
/// `w = A·cosh(a·x) + B·sinh(a·x) + C·cos(b·x) + D·sin(b·x)`,
/// `a², −b² = (p ± √(p² + 4·EI·ρA·ω²))/(2·EI)`,
/// the first root of the 4×4 determinant (bisection on its sign).
fn tensioned_cantilever_first_frequency(l: f64, ei: f64, rho_a: f64, p: f64) -> f64 {
    let det = |w: f64| {
        let r = (p * p + 4.0 * ei * rho_a * w * w).sqrt();
        let (a, b) = (((p + r) / (2.0 * ei)).sqrt(), ((r - p) / (2.0 * ei)).sqrt());
        let (ch, sh, c, s) = ((a * l).cosh(), (a * l).sinh(), (b * l).cos(), (b * l).sin());
        // rows: w(0), w′(0), w″(L), EI·w‴(L) − p·w′(L); columns A, B, C, D
        let m = [
            [1.0, 0.0, 1.0, 0.0],
            [0.0, a, 0.0, b],
            [a * a * ch, a * a * sh, -b * b * c, -b * b * s],
            [
                (ei * a.powi(3) - p * a) * sh,
                (ei * a.powi(3) - p * a) * ch,
                (ei * b.powi(3) + p * b) * s,
                -(ei * b.powi(3) + p * b) * c,
            ],
        ];
        det4(&m)
    };
    // scan up from well below the first root, then bisect
    let w0 = (ei / (rho_a * l.powi(4))).sqrt();
    let (mut lo, mut hi) = (0.5 * w0, 0.5 * w0);
    while det(lo).signum() == det(hi + 0.01 * w0).signum() {
        hi += 0.01 * w0;
        lo = hi;
    }
    hi += 0.01 * w0;
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if det(mid).signum() == det(lo).signum() {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

fn det4(m: &[[f64; 4]; 4]) -> f64 {
    let minor = |r: usize, c: usize| {
        let rows: Vec<usize> = (0..4).filter(|&i| i != r).collect();
        let cols: Vec<usize> = (0..4).filter(|&j| j != c).collect();
        let e = |i: usize, j: usize| m[rows[i]][cols[j]];
        e(0, 0) * (e(1, 1) * e(2, 2) - e(1, 2) * e(2, 1))
            - e(0, 1) * (e(1, 0) * e(2, 2) - e(1, 2) * e(2, 0))
            + e(0, 2) * (e(1, 0) * e(2, 1) - e(1, 1) * e(2, 0))
    };
    (0..4)
        .map(|c| if c % 2 == 0 { 1.0 } else { -1.0 } * m[0][c] * minor(0, c))
        .sum()
}

/// Under a uniform tension (a dead axial tip load, `p·L²/EI` = 10) the chord
/// measure's first bending frequency converges at h⁴, as at rest: its
/// geometric stiffness is the consistent one. Eq. (6)'s converges at h² and
/// is low. Measured with 2, 4, 8 elements: chord +2.7e-3, +1.9e-4, +1.2e-5
/// (order 3.95), eq. (6) −0.23, −4.3e-2, −9.6e-3 (order 2.15). (A spinning
/// link's tension varies along it, which the two-node
/// element carries as constant per element: there the chord measure's order
/// falls to about 2, `tests/rotating.rs`.)
#[test]
fn under_uniform_tension_the_chord_measure_converges_at_fourth_order() {
    let (l, ei, rho_a) = (0.8, 13.5, 0.72);
    let p = 10.0 * ei / (l * l);
    let reference = tensioned_cantilever_first_frequency(l, ei, rho_a, p);
    // the reference at p = 0 is the clamped cantilever, (1.8751)²·√(EI/ρA L⁴)
    let at_rest = tensioned_cantilever_first_frequency(l, ei, rho_a, 0.0);
    let beta = 1.875104068711961f64;
    let analytic = beta * beta * (ei / (rho_a * l.powi(4))).sqrt();
    assert!(
        (at_rest - analytic).abs() < 1e-9 * analytic,
        "{at_rest} vs {analytic}"
    );
    let first = |strain: &str, n: u32| {
        let text = format!(
            "[simulation]\nend_time = 1e-3\ntime_step = 1e-6\n[base]\nsupport = \"clamped\"\n\
             [[link]]\nlength = {l:e}\nea = 1.8e11\nei = {ei:e}\nmass_per_length = {rho_a:e}\nelements = {n}\naxial_strain = \"{strain}\"\n\
             [[load]]\nlink = 1\nat = \"tip\"\nfx = {p:e}\n"
        );
        let m = model(&text);
        let q = flexlink_solver::statics::nonlinear_static(&m, 0.0, 1e-14, 50).unwrap();
        let w = flexlink_solver::statics::natural_frequencies(&m, &q).unwrap();
        (w[0] - reference) / reference
    };
    let mut orders = Vec::new();
    for strain in ["paper", "chord"] {
        let e: Vec<f64> = [2u32, 4, 8].iter().map(|&n| first(strain, n)).collect();
        let order = (e[1] / e[2]).abs().log2();
        eprintln!(
            "uniform tension, {strain}: errors {e:?} (2, 4, 8 elements), order 4 → 8 {order:.2}"
        );
        orders.push((e, order));
    }
    let (paper, chord) = (&orders[0], &orders[1]);
    assert!(chord.1 > 3.5, "chord order {}", chord.1);
    assert!(paper.1 < 2.5, "eq. (6) order {}", paper.1);
    assert!(paper.0[2] < 0.0 && paper.0[2].abs() > 10.0 * chord.0[2].abs());
}
