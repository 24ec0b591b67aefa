//! Generalized-α on the models: against RK4 on the examples, the mass-form
//! iteration matrix against the accelerations' form, the non-converged
//! outcome, the new scenario fields.

use crate::common::{cantilever_toml, model, sweep, tmpdir, write};
use flexlink_solver::integrate::generalized_alpha::Coefficients;
use flexlink_solver::integrate::newton::{iteration_matrix, DenseLu, FdScratch};
use flexlink_solver::scenario::IntegratorChoice;
use flexlink_solver::system::{Proposed, SecondOrderSystem, N_AUX};
use flexlink_solver::{simulate, Model, Outcome, Scenario};

/// `text` with the integrator switched to generalized-α and step `dt`.
fn implicit(text: &str, dt: f64) -> Model {
    let mut sc = Scenario::from_toml_str(text, "test").unwrap();
    sc.simulation.integrator = IntegratorChoice::GeneralizedAlpha;
    sc.simulation.time_step = dt;
    Model::build(&sc, "test").unwrap()
}

/// Largest |a − b| of column `c` over the common sample times (`b` sampled
/// at a multiple of `a`'s interval or at the same times), and max |a|.
fn compare(a: &flexlink_solver::History, b: &flexlink_solver::History, c: &str) -> (f64, f64) {
    let (xa, xb) = (a.column(c).unwrap(), b.column(c).unwrap());
    let mut worst: f64 = 0.0;
    for (k, t) in b.t.iter().enumerate() {
        let i = a.t.iter().position(|s| (s - t).abs() < 1e-9).unwrap();
        worst = worst.max((xa[i] - xb[k]).abs());
    }
    (worst, xa.iter().fold(0.0f64, |m, v| m.max(v.abs())))
}

#[test]
fn generalized_alpha_follows_rk4_on_example1_at_second_order() {
    // Table I cantilever, EA = 1.8e7 N (RK4 stable at 1e-6 s), 0.2 s: the
    // tip deflection at 2e-4 s and 1e-4 s steps against RK4
    let text = cantilever_toml(0.05, 4, 1.8e7, 0.1, 1.6e-4, 1e-6, 0.2);
    let (_, reference) = simulate(&model(&text));
    let mut errors = Vec::new();
    for dt in [2e-4, 1e-4] {
        let (out, h) = simulate(&implicit(&text, dt));
        assert!(matches!(out, Outcome::Completed { .. }), "{out:?}");
        let (e, peak) = compare(&reference, &h, "link1_tip_deflection");
        eprintln!(
            "dt = {dt:e}: max |Δ tip| = {e:.3e} m of {peak:.3e} m; {:.2} Newton iterations per step, {} factorizations",
            h.stats.newton_iterations as f64 / h.stats.steps as f64,
            h.stats.factorizations
        );
        errors.push((e, peak));
    }
    let order = (errors[0].0 / errors[1].0).log2();
    eprintln!("order {order:.2}");
    assert!(errors[1].0 < 1e-4 * errors[1].1, "{errors:?}");
    assert!((order - 2.0).abs() < 0.3, "order {order}");
}

#[test]
fn shipped_examples_run_with_generalized_alpha_in_both_formulations() {
    // every shipped example scenario, 0.3 s at a 0.1 or 1 ms step: completes, and
    // its energy balance's residual is small beside the energies
    for name in [
        "example1",
        "example1-conventional",
        "example2",
        "example2-beta",
        "example2-undamped",
        "example2-conventional",
        "example3",
        "example3-conventional",
    ] {
        let path = format!("sweeps/{name}.toml");
        let mut sc = Scenario::from_file(std::path::Path::new(&path)).unwrap();
        sc.simulation.end_time = 0.3;
        sc.simulation.sample_interval = Some(0.01);
        sc.simulation.integrator = IntegratorChoice::GeneralizedAlpha;
        // Example 1's unit step force at t = 0 needs the smaller step (at
        // 1 ms the first step's Newton iteration does not converge)
        sc.simulation.time_step = if name.starts_with("example1") {
            1e-4
        } else {
            1e-3
        };
        let m = Model::build(&sc, &path).unwrap();
        let (out, h) = simulate(&m);
        assert!(matches!(out, Outcome::Completed { .. }), "{name}: {out:?}");
        let col = |c: &str| h.column(c).unwrap();
        let scale = col("kinetic_energy")
            .iter()
            .zip(col("strain_energy"))
            .chain(col("external_work").iter().zip(col("dissipated_energy")))
            .fold(0.0f64, |a, (x, y)| a.max(x.abs()).max(y.abs()));
        let nd = col("numerical_dissipation")
            .iter()
            .fold(0.0f64, |a, v| a.max(v.abs()));
        eprintln!(
            "{name}: {} steps, {:.2} iterations/step, {} factorizations; |numerical_dissipation| ≤ {nd:.2e} J of {scale:.2e} J",
            h.stats.steps,
            h.stats.newton_iterations as f64 / h.stats.steps as f64,
            h.stats.factorizations
        );
        assert!(nd < 1e-2 * scale, "{name}: {nd} of {scale}");
    }
}

#[test]
fn generalized_alpha_follows_rk4_on_a_driven_chain_and_a_pinned_conventional_arm() {
    // Example 3's motions on links of EA = 1.8e7 N (RK4 at 2e-6 s), 1 s; and
    // Example 2's hub torque in the conventional formulation, 0.5 s
    let ex3 = std::fs::read_to_string("sweeps/example3.toml")
        .unwrap()
        .replace("ea = 1.8e9", "ea = 1.8e7")
        .replace("end_time = 6.0", "end_time = 1.0")
        .replace("sample_interval = 0.01", "sample_interval = 0.05");
    let ex2 = std::fs::read_to_string("sweeps/example2-conventional.toml")
        .unwrap()
        .replace("ea = 1.8e9", "ea = 1.8e7")
        .replace("end_time = 2.0", "end_time = 0.5")
        .replace("sample_interval = 2.0e-3", "sample_interval = 0.01");
    for (text, rk4_dt, dt, signal, bound) in [
        (ex3.as_str(), 2e-6, 5e-4, "link3_tip_y", 1e-3),
        (ex2.as_str(), 1e-6, 5e-4, "joint0_angle", 1e-3),
    ] {
        let mut sc = Scenario::from_toml_str(text, "test").unwrap();
        sc.simulation.time_step = rk4_dt;
        let (_, reference) = simulate(&Model::build(&sc, "test").unwrap());
        let (out, h) = simulate(&implicit(text, dt));
        assert!(matches!(out, Outcome::Completed { .. }), "{out:?}");
        let (e, peak) = compare(&reference, &h, signal);
        eprintln!("{signal}: max |Δ| = {e:.3e} of {peak:.3e}");
        assert!(e < bound * peak, "{signal}: {e} of {peak}");
    }
}

#[test]
fn mass_form_iteration_matrix_solves_as_the_accelerations_form() {
    // At x = A(q, q̇) the mass form's S = M·J with J the accelerations'
    // form: S⁻¹·(M·r) = J⁻¹·r for any r. A driven two-link chain with a
    // flexible joint, a PD actuator, a follower load and damping, at a
    // deformed, moving state.
    let text = "[simulation]\nend_time = 1.0\ntime_step = 1e-3\nintegrator = \"generalized_alpha\"\n[base]\nsupport = \"pinned\"\n\
        [[link]]\nlength = 0.5\nea = 1.8e7\nei = 13.5\nmass_per_length = 0.72\nalpha = 0.1\nbeta = 1e-3\nrigid_left = 0.03\nrigid_right = 0.03\nelements = 3\n\
        [[link]]\nlength = 0.4\nea = 1.8e7\nei = 13.5\nmass_per_length = 0.72\nalpha = 0.1\nbeta = 1e-3\nrigid_left = 0.03\nrigid_right = 0.03\nelements = 2\n\
        [[joint]]\nbetween = [1, 2]\nkind = \"flexible\"\nradial_stiffness = 1e5\nradial_damping = 10.0\n\
        [[actuator]]\njoint = 0\nkind = \"motion\"\nmotion = { kind = \"quintic\", angle = 0.5, rise_time = 1.0 }\n\
        [[actuator]]\njoint = 1\nkind = \"pd\"\nkp = 50.0\nkd = 2.0\nmotion = { kind = \"quintic\", angle = 0.3, rise_time = 1.0 }\n\
        [[load]]\nlink = 2\nat = \"tip\"\nframe = \"link\"\nfy = 2.0\n";
    let m = model(text);
    let n = m.n_red();
    let mut rng = crate::common::Rng::new(5);
    // a state of the motion itself: 0.4 s into it
    let (out, state, _) = flexlink_solver::simulate::run_model(&m, 400, u64::MAX, |_, _| {});
    assert!(matches!(out, Outcome::Completed { .. }), "{out:?}");
    let (q, qd) = (state.q, state.qd);
    let (t, aux) = (0.4, [0.0; N_AUX]);
    let c = Coefficients::new(0.8).sensitivities(1e-3);
    let mut sys = Proposed::new(&m);
    let mut a = vec![0.0; n];
    sys.accelerations(t, &q, &qd, &aux, &mut a).unwrap();
    // the accelerations' form, by differences
    let mut lu = DenseLu::new(n);
    let mut fd = FdScratch::new(n);
    iteration_matrix(&mut sys, t, &q, &qd, &aux, &a, c, &mut lu, &mut fd).unwrap();
    lu.factor().unwrap();
    // the mass form (exact)
    let evaluations = sys
        .iteration_matrix(t, &q, &qd, &aux, &a, c, true)
        .unwrap()
        .unwrap();
    let r: Vec<f64> = (0..n).map(|_| rng.range(-1.0, 1.0)).collect();
    let (mut want, mut tmp) = (r.clone(), vec![0.0; n]);
    lu.solve(&mut want, &mut tmp);
    // M·r from the mass form's residual F − M·ẍ, which is linear in x
    let m_times = |sys: &mut Proposed, r: &[f64]| -> Vec<f64> {
        let (mut g0, mut g1) = (vec![0.0; n], vec![0.0; n]);
        let x1: Vec<f64> = a.iter().zip(r).map(|(a, r)| a + r).collect();
        sys.residual(t, &q, &qd, &aux, &a, &mut g0).unwrap();
        sys.residual(t, &q, &qd, &aux, &x1, &mut g1).unwrap();
        g0.iter().zip(&g1).map(|(a, b)| a - b).collect()
    };
    let mut got = m_times(&mut sys, &r);
    sys.solve_iteration(&mut got);
    let scale = want.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let diff = crate::common::max_abs_diff(&got, &want);
    eprintln!("{n} coordinates, {evaluations} evaluations (colours + 1): max |Δ| {diff:.3e} of {scale:.3e}");
    assert!(diff < 1e-5 * scale, "{diff} of {scale}");
    assert!(
        (evaluations as usize) < n,
        "{evaluations} evaluations for {n} columns"
    );
    // the approximation assembled from the elements, joints and actuators is
    // close to it
    let evaluations = sys
        .iteration_matrix(t, &q, &qd, &aux, &a, c, false)
        .unwrap()
        .unwrap();
    assert_eq!(
        evaluations, 0,
        "assembled from its parts, not by differences"
    );
    let mut approx = m_times(&mut sys, &r);
    sys.solve_iteration(&mut approx);
    let d2 = crate::common::max_abs_diff(&approx, &want);
    eprintln!("assembled: max |Δ| {d2:.3e}");
    assert!(d2 < 0.01 * scale, "{d2} of {scale}");
}

#[test]
fn a_newton_failure_is_an_outcome_with_its_exit_code() {
    // one iteration allowed at a tight tolerance: the first step cannot
    // converge, nor its halves down to 1/16; the run stops, says when (the
    // end of the last 1/16 tried), keeps its first sample, exit 5
    let text = cantilever_toml(0.05, 4, 1.8e9, 0.1, 1.6e-4, 1e-3, 0.1).replace(
        "[simulation]",
        "[simulation]\nintegrator = \"generalized_alpha\"\nmax_iterations = 1\nnewton_tolerance = 1e-12",
    );
    let (out, h) = simulate(&model(&text));
    match &out {
        Outcome::NotConverged { t, steps, reason } => {
            assert_eq!((*t, *steps), (1e-3 / 16.0, 0), "{out:?}");
            assert!(
                reason.contains("no convergence in 1 Newton iterations"),
                "{reason}"
            );
        }
        other => panic!("expected not converged: {other:?}"),
    }
    assert_eq!(h.t, vec![0.0]);
    assert!(
        out.describe()
            .starts_with("not converged at t = 6.250000e-5 s"),
        "{}",
        out.describe()
    );
    let d = tmpdir("implicit", "fail");
    let f = write(&d, "fail.toml", &text);
    let o = d.join("h.parquet");
    let code = sweep(&[
        "simulate",
        f.to_str().unwrap(),
        "--out",
        o.to_str().unwrap(),
        "-q",
    ]);
    assert_eq!(code.unwrap(), 5);
    assert!(o.exists(), "the history up to the failure is written");
}

#[test]
fn a_work_precision_grid_runs_and_plots() {
    // integrator × step against RK4 at 1e-6 s: generalized-α's error falls
    // at second order with the step, and the figure is drawn
    let d = tmpdir("implicit", "wp");
    let text = format!(
        "[grid]\nname = \"wp\"\ncompare = \"link1_tip_deflection\"\nreference = {{ integrator = \"rk4\", time_step = 1e-6 }}\n{}\n\
         [[axis]]\nparameters = [\"integrator\", \"time_step\"]\nvalues = [[\"rk4\", 1e-6], [\"rk4\", 2e-6], [\"generalized_alpha\", 2e-4], [\"generalized_alpha\", 1e-4]]\n",
        crate::common::grid_scenario(0.05, 1e-3)
    );
    let g = write(&d, "wp.toml", &text);
    let out = d.join("wp");
    assert_eq!(
        sweep(&[
            "run",
            g.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "-q"
        ])
        .unwrap(),
        0
    );
    let figs = d.join("figs");
    let code = sweep(&[
        "plot",
        "work-precision",
        out.to_str().unwrap(),
        "--out",
        figs.to_str().unwrap(),
    ]);
    assert_eq!(code.unwrap(), 0);
    assert!(figs.join("work-precision.png").exists() && figs.join("work-precision.svg").exists());
    // the errors themselves: second order in the step for generalized-α
    let plan = flexlink_sweep::grid::Plan::from_file(&g).unwrap();
    assert_eq!(plan.reference_of, vec![0, 0, 0, 0]);
    let model_of = |i: usize| plan.resolve(&plan.cases[i]).model;
    let (_, reference) = simulate(&model_of(0));
    let errors: Vec<f64> = [2, 3]
        .iter()
        .map(|&i| {
            compare(
                &reference,
                &simulate(&model_of(i)).1,
                "link1_tip_deflection",
            )
            .0
        })
        .collect();
    let order = (errors[0] / errors[1]).log2();
    eprintln!("generalized-α errors {errors:?}, order {order:.2}");
    assert!((order - 2.0).abs() < 0.3, "{order}");
}
