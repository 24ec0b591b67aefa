//! Every mass solver (faer dense LLᵀ, band Cholesky, block-tridiagonal LDLᵀ)
//! gives the same motion on every topology the scenario format can describe:
//! clamped and pinned links, chains with perfect joints (blocks of 4; pinned
//! and clamped), with
//! flexible joints, with torque actuators and with prescribed motions. The
//! dense solver is the independent reference.

use flexlink_solver::linalg::MassSolverKind;
use flexlink_solver::scenario::MassSolverChoice;
use flexlink_solver::simulate::run_model;
use flexlink_solver::{Model, Scenario};

fn link(elements: u32) -> String {
    format!(
        "\n[[link]]\nlength = 0.8\nea = 1.8e7\nei = 13.5\nmass_per_length = 0.72\nalpha = 0.1\nbeta = 1e-5\nrigid_left = 0.05\nrigid_right = 0.05\nelements = {elements}\n"
    )
}

fn topologies() -> Vec<(&'static str, String, usize)> {
    let sim = "[simulation]\nend_time = 1.0\ntime_step = 2e-7\n";
    let tip = "\n[[load]]\nlink = 1\nfy = 1.0\n";
    let chain_tip = "\n[[load]]\nlink = 3\nfy = 1.0\nfx = 0.5\n";
    let torques = "\n[[actuator]]\njoint = 0\ntorque = 2.0\n[[actuator]]\njoint = 1\ntorque = -1.0\nprofile = { kind = \"sine\", frequency = 5.0 }\n";
    let ex3 = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/sweeps/example3.toml"))
        .unwrap();
    vec![
        ("clamped link", format!("{sim}{}{tip}", link(4)), 3),
        (
            "pinned link, hub torque",
            format!("{sim}[base]\nsupport = \"pinned\"\n{}\n[[actuator]]\njoint = 0\ntorque = 1.0\n", link(6)),
            3,
        ),
        (
            "three links, perfect joints, torques",
            format!("{sim}[base]\nsupport = \"pinned\"\n{}{}{}{chain_tip}{torques}", link(3), link(2), link(4)),
            4,
        ),
        (
            "three links, flexible and perfect joints",
            format!(
                "{sim}[base]\nsupport = \"pinned\"\n{}{}{}{chain_tip}{torques}\n[[joint]]\nbetween = [1, 2]\nkind = \"flexible\"\nradial_stiffness = 1e6\nradial_damping = 10.0\n[[joint]]\nbetween = [2, 3]\nkind = \"perfect\"\n",
                link(3), link(3), link(3)
            ),
            4,
        ),
        (
            // blocks of 4, and a clamped first element added directly
            "clamped chain, perfect joints, torques",
            format!(
                "{sim}{}{}{}{chain_tip}\n[[actuator]]\njoint = 1\ntorque = 2.0\n[[actuator]]\njoint = 2\ntorque = -1.0\n",
                link(2), link(3), link(2)
            ),
            4,
        ),
        ("Example 3 (prescribed motions)", ex3, 3),
        (
            "prescribed motion at a flexible joint",
            format!(
                "{sim}[base]\nsupport = \"pinned\"\n{}{}{tip}\n[[joint]]\nbetween = [1, 2]\nkind = \"flexible\"\nradial_stiffness = 1e6\nradial_damping = 10.0\n[[actuator]]\njoint = 1\nkind = \"motion\"\nmotion = {{ kind = \"quintic\", angle = 0.5, rise_time = 0.001 }}\n[[actuator]]\njoint = 0\ntorque = 1.0\n",
                link(3), link(3)
            ),
            5,
        ),
    ]
}

fn final_state(text: &str, choice: MassSolverChoice, steps: u64) -> (MassSolverKind, Vec<f64>) {
    let mut sc = Scenario::from_toml_str(text, "test").unwrap();
    sc.simulation.mass_solver = choice;
    let m = Model::build(&sc, "test").unwrap();
    let (out, state, _) = run_model(&m, steps, u64::MAX, |_, _| {});
    assert!(
        matches!(out, flexlink_solver::Outcome::Completed { .. }),
        "{out:?}"
    );
    let mut v = state.q.clone();
    v.extend(&state.qd);
    (m.settings.mass_solver, v)
}

#[test]
fn every_mass_solver_gives_the_same_motion_on_every_topology() {
    for (name, text, block) in topologies() {
        let sc = Scenario::from_toml_str(&text, "test").unwrap();
        let m = Model::build(&sc, "test").unwrap();
        assert_eq!(m.reduction.blocks.max_block, block, "{name}: block size");
        assert_eq!(
            m.settings.mass_solver,
            MassSolverKind::BlockTridiagonal,
            "{name}: auto"
        );
        let (_, dense) = final_state(&text, MassSolverChoice::Dense, 3000);
        let scale = dense.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        for choice in [MassSolverChoice::Banded, MassSolverChoice::BlockTridiagonal] {
            let (kind, v) = final_state(&text, choice, 3000);
            let worst = crate::common::max_abs_diff(&v, &dense);
            eprintln!("{name}: {kind:?} vs dense: {worst:.2e} (scale {scale:.2e})");
            assert!(
                worst <= 1e-11 * scale,
                "{name}: {kind:?} differs by {worst:e}"
            );
        }
    }
}

/// A clamped link is assembled by the chain path (each block written once,
/// `MassMatrix::assemble_chain`); the matrix it factors equals the sum of
/// the elements' global masses `Rᵀ·m_e·R` (`element::global_mass`, the full
/// 6×6 product) scattered through the reduction, in a deformed state.
/// `tests/solvers.rs`'s first test checks its motion against faer dense.
#[test]
fn a_clamped_link_is_assembled_as_a_chain_equal_to_the_element_sum() {
    use flexlink_solver::dynamics::{accelerations, Workspace};
    use flexlink_solver::element::global_mass;
    use flexlink_solver::model::FIXED;
    let topo = topologies();
    for (name, text, _) in &topo {
        let m = Model::build(&Scenario::from_toml_str(text, "test").unwrap(), "test").unwrap();
        let ws = Workspace::new(&m);
        // Example 3's reduction is such a chain too (the base motion fixes
        // node 0, and each joint's motion makes its two nodes one block),
        // but prescribed motions take the general path, which keeps each
        // element's matrices for the recovered torques
        let chain = matches!(*name, "clamped link" | "Example 3 (prescribed motions)");
        assert_eq!(ws.mass.is_clamped_chain(), chain, "{name}");
    }
    for elements in [1, 2, 3, 4, 7] {
        let text = format!(
            "[simulation]\nend_time = 1.0\ntime_step = 2e-7\n{}",
            link(elements)
        );
        let m = Model::build(&Scenario::from_toml_str(&text, "test").unwrap(), "test").unwrap();
        let mut ws = Workspace::new(&m);
        assert!(ws.mass.is_clamped_chain(), "{elements} elements");
        let n = m.n_red();
        let (q_ref, _) = m.initial_state();
        // bent and stretched: every node angle and position moved
        let q: Vec<f64> = (0..n)
            .map(|i| q_ref[i] + 0.05 * (1.0 + i as f64).sin())
            .collect();
        let qd = vec![0.1; n];
        let mut qdd = vec![0.0; n];
        accelerations(&m, &mut ws, 0.0, &q, &qd, &mut qdd).unwrap();
        let got = ws.mass.to_dense();
        let mut want = vec![0.0; n * n];
        for (e, el) in m.mesh.elements.iter().enumerate() {
            let (c, s) = ws.cs[el.node_i];
            let me = global_mass(&m.local_mass[e], c, s);
            let dofs = m.reduction.element_dofs[e];
            for a in 0..6 {
                for b in 0..6 {
                    if dofs[a] != FIXED && dofs[b] != FIXED {
                        want[dofs[a] as usize * n + dofs[b] as usize] += me[a][b];
                    }
                }
            }
        }
        let scale = want.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let worst = crate::common::max_abs_diff(&got, &want);
        assert!(
            worst <= 1e-15 * scale,
            "{elements} elements: {worst:e} of {scale:e}"
        );
        assert!(qdd.iter().all(|v| v.is_finite()));
    }
}

/// The clamped-chain path (blocks written in chain order, forces summed per
/// node block) against the general path (cleared storage, scatter tables):
/// the same matrix and the same accelerations to the last bit, for 1 to 7
/// elements with tip loads, evaluated twice on one workspace (so a block
/// added to instead of written would show in the second evaluation).
#[test]
fn the_clamped_chain_path_equals_the_general_path_bit_for_bit() {
    use flexlink_solver::dynamics::{accelerations, Workspace};
    for elements in [1, 2, 3, 4, 7] {
        let text = format!(
            "[simulation]\nend_time = 1.0\ntime_step = 2e-7\n{}\n[[load]]\nlink = 1\nfx = 0.3\nfy = 1.0\nmoment = 0.2\n",
            link(elements)
        );
        let m = Model::build(&Scenario::from_toml_str(&text, "test").unwrap(), "test").unwrap();
        let n = m.n_red();
        let (mut chain, mut general) = (Workspace::new(&m), Workspace::new(&m));
        general.mass.disable_chain_assembly();
        assert!(chain.mass.is_clamped_chain() && !general.mass.is_clamped_chain());
        let (q0, _) = m.initial_state();
        for pass in 0..2 {
            let amp = 0.05 * (1 + pass) as f64;
            let q: Vec<f64> = (0..n)
                .map(|i| q0[i] + amp * (1.0 + i as f64).sin())
                .collect();
            let qd: Vec<f64> = (0..n).map(|i| amp * (2.0 + i as f64).cos()).collect();
            let (mut a, mut b) = (vec![0.0; n], vec![0.0; n]);
            let pa = accelerations(&m, &mut chain, 0.0, &q, &qd, &mut a).unwrap();
            let pb = accelerations(&m, &mut general, 0.0, &q, &qd, &mut b).unwrap();
            assert_eq!(a, b, "{elements} elements, pass {pass}: accelerations");
            assert_eq!(pa, pb, "{elements} elements, pass {pass}: powers");
            assert_eq!(
                chain.mass.to_dense(),
                general.mass.to_dense(),
                "{elements} elements, pass {pass}: mass"
            );
        }
    }
}

/// `dynamics::expand_state` (free nodes in runs, the other free coordinates
/// in runs, driven angles, each varying angle's cosine and sine) against the
/// plain map `x = T·q + x_fixed`, `ẋ = T·q̇` of `Reduction::expand`, on every
/// topology, in a deformed state at t = 0 (where the prescribed motions
/// start from zero).
#[test]
fn expand_state_equals_the_reduction_map_on_every_topology() {
    use flexlink_solver::dynamics::{expand_state, Workspace};
    for (name, text, _) in topologies() {
        let m = Model::build(&Scenario::from_toml_str(&text, "test").unwrap(), "test").unwrap();
        let (n, nf) = (m.n_red(), m.mesh.n_full());
        let (q0, _) = m.initial_state();
        let q: Vec<f64> = (0..n)
            .map(|i| q0[i] + 0.03 * (1.0 + i as f64).sin())
            .collect();
        let qd: Vec<f64> = (0..n).map(|i| 0.2 * (3.0 + i as f64).cos()).collect();
        let mut ws = Workspace::new(&m);
        expand_state(&m, &mut ws, 0.0, &q, &qd);
        let (mut x, mut xd) = (vec![0.0; nf], vec![0.0; nf]);
        m.reduction.expand(&q, &mut x);
        m.reduction.expand_rate(&qd, &mut xd);
        assert_eq!(ws.x, x, "{name}: coordinates");
        assert_eq!(ws.xd, xd, "{name}: velocities");
        for (k, &(c, s)) in ws.cs.iter().enumerate() {
            let (s0, c0) = x[3 * k + 2].sin_cos();
            assert!(
                (c - c0).abs() <= 4e-16 && (s - s0).abs() <= 4e-16,
                "{name}: node {k} angle"
            );
        }
    }
}

#[test]
fn a_cancel_token_stops_a_run_at_its_next_check_and_an_unset_one_changes_nothing() {
    use flexlink_solver::simulate::{run_model_until, CANCEL_CHECK_STEPS};
    use flexlink_solver::{simulate, simulate_until, Cancel, Outcome};
    // 10 000 steps of 1e-6 s
    let m = crate::common::model(&crate::common::cantilever_toml(
        0.05, 4, 1.8e7, 0.1, 1.6e-4, 1e-6, 1e-2,
    ));
    // unset: the same outcome and history, bit for bit
    let token = Cancel::new();
    assert_eq!(simulate_until(&m, &token), simulate(&m));
    // set before the run: stopped at the first check, after exactly
    // CANCEL_CHECK_STEPS steps, with the history up to there
    token.cancel();
    let (o, h) = simulate_until(&m, &token);
    assert_eq!(
        o,
        Outcome::Cancelled {
            t: CANCEL_CHECK_STEPS as f64 * m.settings.dt,
            steps: CANCEL_CHECK_STEPS
        }
    );
    assert_eq!(o.name(), "cancelled");
    assert!(h.t.last().copied().unwrap() <= CANCEL_CHECK_STEPS as f64 * m.settings.dt);
    // set from another thread while the run goes: it stops within one check
    let token = Cancel::new();
    let remote = token.clone();
    let setter = std::thread::spawn(move || {
        std::thread::sleep(std::time::Duration::from_millis(20));
        remote.cancel();
    });
    let (o, _, _) = run_model_until(&m, u64::MAX / 2, u64::MAX, &token, |_, _| {});
    setter.join().unwrap();
    match o {
        Outcome::Cancelled { steps, .. } => assert_eq!(steps % CANCEL_CHECK_STEPS, 0),
        other => panic!("{other:?}"),
    }
    token.reset();
    assert!(!token.is_cancelled());
}
