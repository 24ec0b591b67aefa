//! Dynamics: natural frequency convergence, energy conservation, RK4 order,
//! a heavily damped run settling at the static solution, Example 1.

use crate::common::{analytic_tip_deflection, cantilever_toml, model};
use flexlink_solver::integrate::Rk4;
use flexlink_solver::simulate::{run_model, Run};
use flexlink_solver::statics::{natural_frequencies, nonlinear_static};
use flexlink_solver::system::Proposed;
use flexlink_solver::{simulate, Outcome, Scenario};

const L: f64 = 0.8;
const EI: f64 = 13.5;
const RHO: f64 = 0.72;

#[test]
fn first_bending_frequency_converges_to_euler_bernoulli() {
    // β₁L = 1.875104068711961 (root of cos x·cosh x = −1)
    let exact = 1.875104068711961f64.powi(2) * (EI / (RHO * L.powi(4))).sqrt();
    let mut errs = Vec::new();
    for &n in &[1u32, 2, 4, 8, 16] {
        let m = model(&cantilever_toml(0.0, n, 1.8e9, 0.0, 0.0, 1e-6, 1e-3));
        let w = natural_frequencies(&m, &m.reference_q()).unwrap();
        let err = (w[0] - exact) / exact;
        eprintln!(
            "elements {n:2}: ω1 = {:.9} rad/s, relative error {err:.3e}",
            w[0]
        );
        assert!(err > 0.0, "consistent mass converges from above");
        errs.push(err);
    }
    // the asymptotic rate h⁴ shows from two elements on
    for k in 1..4 {
        let rate = (errs[k] / errs[k + 1]).log2();
        eprintln!(
            "observed order between {} and {} elements: {rate:.2}",
            1 << k,
            2 << k
        );
        assert!((3.5..4.5).contains(&rate), "rate {rate}");
    }
    assert!(errs[4] < 1e-6);
}

#[test]
fn undamped_step_response_conserves_energy() {
    for &ratio in &[0.0, 0.0625] {
        let m = model(&cantilever_toml(ratio * L, 4, 1.8e7, 0.0, 0.0, 5e-6, 0.5));
        let (out, h) = simulate(&m);
        assert!(matches!(out, Outcome::Completed { .. }), "{out:?}");
        let col = |n: &str| h.column(n).unwrap();
        let (ke, u, w, d, wm) = (
            col("kinetic_energy"),
            col("strain_energy"),
            col("external_work"),
            col("dissipated_energy"),
            col("neglected_inertia_work"),
        );
        let umax = u.iter().cloned().fold(0.0, f64::max);
        let worst =
            |f: &dyn Fn(usize) -> f64| (0..h.t.len()).map(|k| f(k).abs()).fold(0.0, f64::max);
        let drift = worst(&|k| ke[k] + u[k] - w[k] + d[k]);
        let closed = worst(&|k| ke[k] + u[k] - w[k] + d[k] - wm[k]);
        eprintln!(
            "ratio {ratio}: max |KE + U − W| = {drift:.3e} J ({:.3e} of max U = {umax:.3e} J); \
             with the neglected-inertia work {closed:.3e} J ({:.3e})",
            drift / umax,
            closed / umax
        );
        assert!(umax > 0.01, "the beam deflects");
        assert!(d.iter().all(|&v| v == 0.0));
        assert!(drift / umax < 1e-5, "energy drift {drift}");
        assert!(closed / umax < 1e-8, "energy balance with W_M: {closed}");
    }
}

#[test]
fn rk4_global_error_is_fourth_order() {
    let tip = |dt: f64| {
        // undamped, step large enough for the truncation error to dominate rounding
        let m = model(&cantilever_toml(0.05, 4, 1.8e5, 0.0, 0.0, dt, 0.05));
        let (out, h) = simulate(&m);
        assert!(matches!(out, Outcome::Completed { .. }));
        *h.column("link1_tip_y").unwrap().last().unwrap()
    };
    let (a, b, c) = (tip(4e-5), tip(2e-5), tip(1e-5));
    let ratio = (a - b) / (b - c);
    eprintln!("tip y at 0.05 s: {a:.15e} {b:.15e} {c:.15e}; error ratio {ratio:.2}");
    assert!(
        (12.0..20.0).contains(&ratio),
        "ratio {ratio}, expected ≈ 16"
    );
}

#[test]
fn heavily_damped_run_settles_at_the_static_deflection() {
    let r = 0.0625 * L;
    let exact = analytic_tip_deflection(L, r, r, EI, 1.0);
    let m = model(&cantilever_toml(r, 4, 1.8e7, 50.0, 0.0, 1e-5, 1.5));
    let (out, h) = simulate(&m);
    assert!(matches!(out, Outcome::Completed { .. }));
    let settled = *h.column("link1_tip_deflection").unwrap().last().unwrap();
    let q = nonlinear_static(&m, 0.0, 1e-14, 50).unwrap();
    let mut x = vec![0.0; m.mesh.n_full()];
    m.reduction.expand(&q, &mut x);
    let nonlinear = x[3 * m.mesh.links[0].last + 1];
    eprintln!(
        "settled {settled:.9e}, nonlinear static {nonlinear:.9e}, linear analytic {exact:.9e}"
    );
    assert!(((settled - exact) / exact).abs() < 1e-3);
    assert!(((settled - nonlinear) / nonlinear).abs() < 1e-6);
    // energy balance with damping: KE + U − W + D ≈ 0
    let k = h.t.len() - 1;
    let bal = h.column("kinetic_energy").unwrap()[k] + h.column("strain_energy").unwrap()[k]
        - h.column("external_work").unwrap()[k]
        + h.column("dissipated_energy").unwrap()[k]
        - h.column("neglected_inertia_work").unwrap()[k];
    assert!(
        bal.abs() < 1e-8 * h.column("external_work").unwrap()[k],
        "balance {bal}"
    );
}

#[test]
fn example1_step_response_overshoots_to_twice_the_static_value() {
    // Table I with EA = 1.8e7 (see docs/model.md): lightly damped, so the first peak of
    // a step response is close to twice the static deflection (single mode:
    // 1 + exp(−ζπ/√(1−ζ²)) with ζ ≈ 0.004).
    for &ratio in &[0.0, 0.0625] {
        let r = ratio * L;
        let m = model(&cantilever_toml(r, 4, 1.8e7, 0.1, 1.6e-4, 1e-6, 0.5));
        let (out, h) = simulate(&m);
        assert!(matches!(out, Outcome::Completed { .. }));
        let peak = h
            .column("link1_tip_deflection")
            .unwrap()
            .iter()
            .cloned()
            .fold(0.0, f64::max);
        let stat = analytic_tip_deflection(L, r, r, EI, 1.0);
        eprintln!(
            "ratio {ratio}: peak {peak:.6e} m, static {stat:.6e} m, ratio {:.4}",
            peak / stat
        );
        assert!(
            (1.9..2.05).contains(&(peak / stat)),
            "peak/static {}",
            peak / stat
        );
    }
}

#[test]
fn shipped_example1_is_table_one_and_runs() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/sweeps/example1.toml");
    let sc = Scenario::from_file(std::path::Path::new(path)).unwrap();
    let l = &sc.link[0];
    assert_eq!(
        (l.length, l.ea, l.ei, l.mass_per_length, l.alpha, l.beta),
        (0.8, 1.8e9, 13.5, 0.72, 0.1, 1.6e-4)
    );
    assert_eq!((l.rigid_left, l.rigid_right, l.elements), (0.05, 0.05, 4));
    assert_eq!(sc.simulation.end_time, 0.5);
    assert_eq!(sc.load[0].fy, 1.0);
    // its time step is stable: the first 2e-4 s complete and stay bounded
    let m = flexlink_solver::Model::build(&sc, path).unwrap();
    let steps = (2e-4 / m.settings.dt) as u64;
    let (out, _, _) = run_model(&m, steps, steps, |_, _| {});
    assert_eq!(out, Outcome::Completed { steps });
    // and 2.5e-8 s is not: the outcome says unstable, no panic
    let mut sc2 = sc.clone();
    sc2.simulation.time_step = 2.5e-8;
    let m2 = flexlink_solver::Model::build(&sc2, path).unwrap();
    let (out2, _, _) = run_model(&m2, 8000, 8000, |_, _| {});
    assert!(matches!(out2, Outcome::Unstable { .. }), "{out2:?}");
}

#[test]
fn free_vibration_from_the_static_shape_conserves_energy() {
    // Start at the nonlinear static shape under a unit tip force, at rest,
    // with the load removed: undamped free vibration, KE + U constant up to the
    // neglected-inertia work. (The linear static shape would stretch the
    // elements to second order and excite the axial modes, which RK4 damps
    // numerically near its limit.)
    let text = cantilever_toml(0.05, 4, 1.8e7, 0.0, 0.0, 2e-6, 0.5);
    let loaded = model(&text);
    let q0 = nonlinear_static(&loaded, 0.0, 1e-14, 50).unwrap();
    let mut free = loaded.clone();
    free.loads.clear();
    let mut run = Run::new(&free, Proposed::new(&free), Rk4::new(free.n_red()));
    run.state.q.copy_from_slice(&q0);
    let mut e = Vec::new();
    let out = run.run_with(free.settings.n_steps, 500, |s, ws| {
        let (ke, u) = flexlink_solver::dynamics::energies(&free, ws, s.t, &s.q, &s.qd);
        e.push((ke, u, s.neglected_inertia_work()));
    });
    assert!(matches!(out, Outcome::Completed { .. }));
    let e0 = e[0].0 + e[0].1;
    let drift = e
        .iter()
        .map(|(k, u, _)| (k + u - e0).abs())
        .fold(0.0, f64::max);
    let closed = e
        .iter()
        .map(|(k, u, m)| (k + u - m - e0).abs())
        .fold(0.0, f64::max);
    let kmax = e.iter().map(|p| p.0).fold(0.0, f64::max);
    eprintln!(
        "free vibration: E0 = {e0:.6e} J, max |KE + U − E0| = {drift:.3e} J ({:.3e}); \
         minus the neglected-inertia work {closed:.3e} J ({:.3e})",
        drift / e0,
        closed / e0
    );
    assert!(
        kmax > 0.5 * e0,
        "energy is exchanged between strain and motion"
    );
    assert!(drift / e0 < 1e-5);
    assert!(closed / e0 < 1e-10, "energy balance with W_M: {closed}");
}

#[test]
fn pinned_stiff_link_under_a_hub_moment_turns_as_a_rigid_body() {
    // J·θ̈ = M with J = ρL³/3 about the pin (the consistent mass represents a
    // rigid rotation exactly): θ(t) = M·t²/(2J).
    let text = cantilever_toml(0.0, 4, 1.8e9, 0.0, 0.0, 2e-6, 0.2)
        .replace("support = \"clamped\"", "support = \"pinned\"")
        .replace("ei = 13.5", "ei = 1.35e5")
        .replace("at = \"tip\"\nfy = 1.0", "at = \"first\"\nmoment = 0.1");
    let m = model(&text);
    let (out, h) = simulate(&m);
    assert!(matches!(out, Outcome::Completed { .. }), "{out:?}");
    let j = RHO * L.powi(3) / 3.0;
    let t = *h.t.last().unwrap();
    let want = 0.1 * t * t / (2.0 * j);
    let hub = *h.column("node0_theta").unwrap().last().unwrap();
    let tip = *h.column("link1_tip_theta").unwrap().last().unwrap();
    eprintln!("pinned: hub {hub:.9e}, tip {tip:.9e}, rigid {want:.9e} rad");
    assert!(((hub - want) / want).abs() < 1e-3, "hub {hub} vs {want}");
    assert!(((tip - want) / want).abs() < 1e-3, "tip {tip} vs {want}");
}

#[test]
fn pinned_link_spinning_freely_keeps_its_rate() {
    let text = cantilever_toml(0.05, 4, 1.8e7, 0.0, 0.0, 2e-6, 0.2)
        .replace("support = \"clamped\"", "support = \"pinned\"")
        .replace("fy = 1.0", "fy = 0.0")
        + "\n[initial]\nangular_velocity = 2.0\n";
    let m = model(&text);
    let (out, h) = simulate(&m);
    assert!(matches!(out, Outcome::Completed { .. }), "{out:?}");
    let t = *h.t.last().unwrap();
    let tip = *h.column("link1_tip_theta").unwrap().last().unwrap();
    let x = *h.column("link1_tip_x").unwrap().last().unwrap();
    let y = *h.column("link1_tip_y").unwrap().last().unwrap();
    eprintln!(
        "spin: tip angle {tip:.9e} vs {:.9e}; radius {:.9e}",
        2.0 * t,
        x.hypot(y)
    );
    assert!((tip - 2.0 * t).abs() < 1e-3 * 2.0 * t);
    assert!((x.hypot(y) - L).abs() < 1e-5 * L, "tip stays on its circle");
}

/// The angle functions evaluated from a nearby base agree with the library's
/// to a few ulp over the whole near range, and fall back to the library
/// (exactly, with a new base) beyond it.
#[test]
fn sin_cos_near_a_base_is_the_library_value_to_a_few_ulp() {
    use flexlink_solver::dynamics::{sin_cos_near, NEAR_ANGLE};
    let mut rng = crate::common::Rng::new(77);
    let mut worst: f64 = 0.0;
    for _ in 0..20000 {
        let tb = rng.range(-20.0, 20.0);
        let (sb, cb) = tb.sin_cos();
        let mut base = (tb, cb, sb);
        let d = rng.range(-NEAR_ANGLE, NEAR_ANGLE);
        let th = tb + d;
        let (c, s) = sin_cos_near(th, &mut base);
        assert_eq!(base.0, tb, "near: the base is kept");
        let (sl, cl) = th.sin_cos();
        worst = worst.max((c - cl).abs()).max((s - sl).abs());
    }
    assert!(worst < 4.0 * f64::EPSILON, "worst difference {worst:e}");
    // beyond the range: the library value, and a new base
    let mut base = (0.0, 1.0, 0.0);
    let th = 2.0 * NEAR_ANGLE;
    let (c, s) = sin_cos_near(th, &mut base);
    assert_eq!((s, c), th.sin_cos());
    assert_eq!(base, (th, c, s));
    // an unset base (NaN) always falls back
    let mut base = (f64::NAN, 1.0, 0.0);
    assert_eq!(sin_cos_near(0.3, &mut base), (0.3f64.cos(), 0.3f64.sin()));
    // a non-finite angle gives NaN (no panic), and the next finite angle is
    // evaluated correctly again
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let mut base = (0.3, 0.3f64.cos(), 0.3f64.sin());
        let (c, s) = sin_cos_near(bad, &mut base);
        assert!(c.is_nan() && s.is_nan(), "{bad}: ({c}, {s})");
        let (c, s) = sin_cos_near(0.3005, &mut base);
        assert!(
            (c - 0.3005f64.cos()).abs() < 4.0 * f64::EPSILON,
            "after {bad}"
        );
        assert!(
            (s - 0.3005f64.sin()).abs() < 4.0 * f64::EPSILON,
            "after {bad}"
        );
    }
    eprintln!("sin_cos_near: worst difference from the library {worst:.2e}");
}
