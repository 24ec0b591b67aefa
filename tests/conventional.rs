//! The conventional formulation (rigid zones as rigid bodies, joints as
//! constraint equations solved as an index-1 DAE with projection) against
//! the proposed one, analytic values and conservation laws.

use crate::common::{analytic_tip_deflection, cantilever_toml, model};
use flexlink_solver::dynamics::Workspace;
use flexlink_solver::simulate::run_model;
use flexlink_solver::{simulate, History, Model, Outcome};

const CONV: &str = "formulation = \"conventional\"\n";

fn link(ea: f64, ei: f64, alpha: f64, beta: f64, rigid: f64, elements: u32) -> String {
    format!(
        "\n[[link]]\nlength = 0.8\nea = {ea:e}\nei = {ei:e}\nmass_per_length = 0.72\nalpha = {alpha:e}\nbeta = {beta:e}\nrigid_left = {rigid:e}\nrigid_right = {rigid:e}\nelements = {elements}\n"
    )
}

/// Example 2 (pinned hub, bang-bang hub torque), EA 1.8e7 so that a step of
/// 1e-6 s is stable.
fn example2(rigid: f64, end: f64, alpha: f64, beta: f64) -> String {
    format!(
        "[simulation]\nend_time = {end:e}\ntime_step = 1e-6\nsample_interval = 2e-3\n[base]\nsupport = \"pinned\"\n{}\n[[actuator]]\njoint = 0\ntorque = 1.0\nprofile = {{ kind = \"pulse\", t0 = 0.0, t1 = 0.5, t2 = 1.0 }}\n",
        link(1.8e7, 13.5, alpha, beta, rigid, 4)
    )
}

/// Example 3 (three links, parabolic motions at the base and both joints).
fn example3(rigid: f64, end: f64, ea: f64, dt: f64) -> String {
    let mut t = format!(
        "[simulation]\nend_time = {end:e}\ntime_step = {dt:e}\nsample_interval = 0.01\n[base]\nsupport = \"pinned\"\n"
    );
    for _ in 0..3 {
        t += &link(ea, 13.5, 0.0, 0.0, rigid, 4);
    }
    for j in 0..3 {
        t += &format!("[[actuator]]\njoint = {j}\nkind = \"motion\"\nmotion = {{ kind = \"parabolic\", angle = 0.7853981633974483, rise_time = 2.8 }}\n");
    }
    t
}

fn run(text: &str) -> (Model, History) {
    let m = model(text);
    let (out, h) = simulate(&m);
    assert!(matches!(out, Outcome::Completed { .. }), "{out:?}");
    (m, h)
}

/// Largest |a − b| over the samples of a signal, and the largest |b|.
fn diff(a: &History, b: &History, sig: &str) -> (f64, f64) {
    let (x, y) = (a.column(sig).unwrap(), b.column(sig).unwrap());
    assert_eq!(x.len(), y.len(), "{sig}: sample counts");
    let d = x
        .iter()
        .zip(y)
        .map(|(p, q)| (p - q).abs())
        .fold(0.0, f64::max);
    (d, y.iter().map(|v| v.abs()).fold(0.0, f64::max))
}

/// Largest |KE + U − W + D − W_M| over a history, relative to max(KE + U).
fn energy_balance(h: &History) -> f64 {
    let (bal, emax) = crate::common::energy_balance(h);
    bal / emax
}

fn max_violation(h: &History) -> f64 {
    h.column("constraint_violation")
        .expect("conventional histories carry constraint_violation")
        .iter()
        .fold(0.0, |a: f64, v| a.max(*v))
}

#[test]
fn with_zero_rigid_lengths_the_two_formulations_agree_to_rounding() {
    let cases: [(&str, String, &[&str]); 3] = [
        (
            "example 1",
            cantilever_toml(0.0, 4, 1.8e7, 0.1, 1.6e-4, 1e-6, 0.05),
            &["link1_tip_deflection", "link1_tip_theta"],
        ),
        (
            "example 2",
            example2(0.0, 0.3, 0.1, 1.6e-4),
            &["link1_tip_deflection", "joint0_angle", "link1_tip_x"],
        ),
        (
            "example 3",
            example3(0.0, 0.3, 1.8e7, 2e-6),
            &[
                "link3_tip_x",
                "link3_tip_y",
                "ee_deviation",
                "actuator1_torque",
                "actuator2_torque",
                "actuator3_torque",
            ],
        ),
    ];
    for (name, text, signals) in cases {
        let (_, hp) = run(&text);
        let (mc, hc) = run(&format!("{CONV}{text}"));
        assert!(mc.conventional.bodies.is_empty());
        assert_eq!(
            mc.constrained(),
            name != "example 1",
            "{name}: pins kept as equations"
        );
        for sig in signals {
            let (d, scale) = diff(&hp, &hc, sig);
            eprintln!("{name}: {sig}: max |proposed − conventional| = {d:.3e} (max |conventional| {scale:.3e})");
            // positions agree to rounding; the recovered torques, which
            // difference large elastic and constraint forces, to 1e-8
            // (positions relative to the link length, 0.8 m, at least)
            let bound = if sig.ends_with("torque") {
                1e-8 * scale
            } else {
                1e-12 * scale.max(0.8)
            };
            assert!(d <= bound, "{name}: {sig} differs by {d:e} of {scale:e}");
        }
    }
}

#[test]
fn conventional_static_cantilever_is_analytic() {
    for &n in &[1u32, 2, 4, 8] {
        for &ratio in &[0.0, 0.0125, 0.025, 0.0375, 0.05, 0.0625, 0.2] {
            let r = ratio * 0.8;
            let m = model(&format!(
                "{CONV}{}",
                cantilever_toml(r, n, 1.8e7, 0.0, 0.0, 1e-6, 1e-3)
            ));
            let q = flexlink_solver::statics::linear_static(&m, 0.0).unwrap();
            let mut x = vec![0.0; m.mesh.n_full()];
            m.reduction.expand(&q, &mut x);
            // linear theory: the rigid tip moves by v + L_rr·θ of the end node
            let last = m.mesh.links[0].last;
            let got = x[3 * last + 1] + r * x[3 * last + 2];
            let want = analytic_tip_deflection(0.8, r, r, 13.5, 1.0);
            assert!(
                ((got - want) / want).abs() < 1e-9,
                "n={n} ratio={ratio}: {got} vs {want}"
            );
        }
    }
}

#[test]
fn the_meshes_differ_as_the_paper_describes() {
    let text = cantilever_toml(0.05, 4, 1.8e7, 0.1, 1.6e-4, 1e-6, 1e-3);
    let p = model(&text);
    let c = model(&format!("{CONV}{text}"));
    // proposed: 0 … 0.8 m in 0.2 m elements, rigid zones inside the end elements
    assert_eq!(p.mesh.nodes[0].x, 0.0);
    assert!((p.mesh.nodes[4].x - 0.8).abs() < 1e-15);
    assert_eq!(p.mesh.elements[0].props.lri, 0.05);
    // conventional: the flexible part 0.05 … 0.75 m in 0.175 m elements, and
    // two rigid bodies of ρ·L_r = 0.036 kg
    assert!((c.mesh.nodes[0].x - 0.05).abs() < 1e-15);
    assert!((c.mesh.nodes[4].x - 0.75).abs() < 1e-15);
    assert!(c
        .mesh
        .elements
        .iter()
        .all(|e| e.props.lri == 0.0 && e.props.lrr == 0.0));
    assert!((c.mesh.elements[0].props.leo - 0.175).abs() < 1e-15);
    assert_eq!(c.conventional.bodies.len(), 2);
    for b in &c.conventional.bodies {
        assert!((b.mass - 0.036).abs() < 1e-15);
        assert!((b.inertia - 0.036 * 0.05 * 0.05 / 3.0).abs() < 1e-18);
    }
    // the tip load acts at the rigid tip: at rest its moment about the end node is L_rr·F
    assert_eq!(c.loads[0].node, 4);
    assert_eq!(c.loads[0].force(0.0, 0.0), [0.0, 1.0, 0.05]);
    // Translational mass carried by the free nodes (Σ of the x–x entries of
    // the reduced mass): the whole beam, 0.576 kg, minus what the clamp holds.
    // A consistent element mass ρL·[1/3 1/6; 1/6 1/3] loses all but ρL/3 of
    // the first element; the conventional model also loses its root zone.
    let free_x_mass = |m: &Model| {
        let mm = flexlink_solver::statics::mass_matrix(m, &m.reference_q());
        let xs: Vec<usize> = (0..m.n_red())
            .filter(|&r| m.reduction.red_to_full[r].is_multiple_of(3))
            .collect();
        xs.iter()
            .map(|&r| xs.iter().map(|&s| mm[(r, s)]).sum::<f64>())
            .sum::<f64>()
    };
    let (mp, mc) = (free_x_mass(&p), free_x_mass(&c));
    assert!(
        (mp - (0.576 - 2.0 / 3.0 * 0.72 * 0.2)).abs() < 1e-12,
        "proposed {mp}"
    );
    assert!(
        (mc - (0.576 - 0.036 - 2.0 / 3.0 * 0.72 * 0.175)).abs() < 1e-12,
        "conventional {mc}"
    );
}

#[test]
fn stiff_conventional_pinned_link_follows_eq15() {
    // the same check as the proposed model's (tests/chains.rs): J = ρL³/3 is
    // recovered from the flexible elements plus the two rigid bodies
    let text = format!(
        "{CONV}[simulation]\nend_time = 1.2\ntime_step = 1e-6\nsample_interval = 0.01\n[base]\nsupport = \"pinned\"\n{}\n[[actuator]]\njoint = 0\ntorque = 1.0\nprofile = {{ kind = \"pulse\", t0 = 0.0, t1 = 0.5, t2 = 1.0 }}\n",
        link(1.8e9, 1.35e4, 0.1, 0.0, 0.05, 4)
    );
    let (_, h) = run(&text);
    let hub = h.column("joint0_angle").unwrap();
    let rigid = h.column("rigid_hub_theta").unwrap();
    let mut worst: f64 = 0.0;
    for k in 0..h.t.len() {
        if h.t[k] > 0.1 {
            worst = worst.max(((hub[k] - rigid[k]) / rigid[k]).abs());
        }
    }
    eprintln!(
        "conventional eq. 15: worst relative {worst:.2e}; violation {:.2e} m",
        max_violation(&h)
    );
    assert!(worst < 1e-3, "hub angle off eq. (15) by {worst}");
}

#[test]
fn free_conventional_chain_conserves_angular_momentum_and_energy() {
    // two links of 0.4 m, 25 mm rigid zones, a perfect joint and the pin as
    // constraints; spun at 1 rad/s, no torque, no damping
    let text = format!(
        "{CONV}[simulation]\nend_time = 0.5\ntime_step = 2e-6\nsample_interval = 0.01\n[base]\nsupport = \"pinned\"\n[initial]\nangular_velocity = 1.0\n{}{}",
        link(1.8e7, 13.5, 0.0, 0.0, 0.025, 3).replace("length = 0.8", "length = 0.4"),
        link(1.8e7, 13.5, 0.0, 0.0, 0.025, 3).replace("length = 0.8", "length = 0.4"),
    );
    let m = model(&text);
    assert_eq!(
        m.n_red(),
        3 * 8,
        "nothing eliminated: pin and joint are equations"
    );
    assert_eq!(m.conventional.n_equations(), 4);
    assert_eq!(m.conventional.bodies.len(), 4);
    let crate::common::FreeRun {
        h0,
        h_drift,
        e_closed,
        ..
    } = crate::common::free_run(&m);
    eprintln!("free conventional chain: angular momentum drift {h_drift:.3e}, energy balance {e_closed:.3e} (H0 = {h0:.6e})");
    let j = 0.72 * 0.8f64.powi(3) / 3.0;
    assert!(
        (h0 - j).abs() < 1e-12 * j,
        "H0 = J·ω for a rigid spin: {h0} vs {j}"
    );
    assert!(h_drift < 1e-9, "angular momentum drift {h_drift}");
    assert!(e_closed < 1e-8, "energy balance {e_closed}");
}

#[test]
fn the_constrained_accelerations_keep_the_joints_to_third_order() {
    // From a consistent state (a spinning, vibrating arm), the path
    // q + h·q̇ + ½h²·q̈ must leave the constraints only at O(h³) if C·q̈ = γ
    // holds with the right γ (a wrong centripetal term would give O(h²)).
    let text = format!(
        "{CONV}[simulation]\nend_time = 0.02\ntime_step = 1e-6\n[base]\nsupport = \"pinned\"\n[initial]\nangular_velocity = 5.0\n{}{}\n[[actuator]]\njoint = 1\ntorque = 2.0\n",
        link(1.8e7, 13.5, 0.0, 0.0, 0.1, 2).replace("length = 0.8", "length = 0.5"),
        link(1.8e7, 13.5, 0.0, 0.0, 0.1, 2).replace("length = 0.8", "length = 0.5"),
    );
    let m = model(&text);
    let (out, s, _) = run_model(&m, m.settings.n_steps, u64::MAX, |_, _| {});
    assert!(matches!(out, Outcome::Completed { .. }));
    let n = m.n_red();
    let mut qdd = vec![0.0; n];
    let ws = &mut Workspace::new(&m);
    flexlink_solver::dynamics::accelerations(&m, ws, s.t, &s.q, &s.qd, &mut qdd).unwrap();
    let mut phi = vec![0.0; m.conventional.n_equations()];
    let mut at = |h: f64| {
        let q: Vec<f64> = (0..n)
            .map(|i| s.q[i] + h * s.qd[i] + 0.5 * h * h * qdd[i])
            .collect();
        flexlink_solver::dynamics::expand_state(&m, ws, s.t, &q, &s.qd);
        flexlink_solver::dae::residual(&m, s.t, &ws.x, &ws.cs, &mut phi)
    };
    let (e0, e1, e2) = (at(0.0), at(1e-3), at(5e-4));
    eprintln!("constraint residual along the quadratic path: {e0:.2e}, {e1:.3e} (h), {e2:.3e} (h/2), ratio {:.2}", e1 / e2);
    assert!(e0 < 1e-14, "the state is consistent: {e0}");
    assert!(
        e1 / e2 > 7.0 && e1 / e2 < 9.0,
        "third order: ratio {}",
        e1 / e2
    );
}

#[test]
fn constraint_violation_stays_below_1e_13_m_over_examples_2_and_3() {
    // Example 3 as shipped (6 s, EA 1.8e9, 2e-6 s); Example 2 over its whole
    // 2 s with EA 1.8e7 (the shipped EA 1.8e9 needs 160 M steps; docs/model.md)
    let text3 = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("sweeps/example3-conventional.toml"),
    )
    .unwrap();
    for (name, text) in [
        (
            "example 2",
            format!("{CONV}{}", example2(0.05, 2.0, 0.1, 1.6e-4)),
        ),
        ("example 3", text3),
    ] {
        let (m, h) = run(&text);
        assert!(m.constrained());
        let v = max_violation(&h);
        let e = energy_balance(&h);
        eprintln!(
            "{name}, conventional: largest constraint violation {v:.3e} m, energy balance {e:.2e}"
        );
        assert!(v < 1e-13, "{name}: violation {v}");
        assert!(e < 1e-8, "{name}: energy balance {e}");
    }
}

#[test]
fn energy_balance_closes_in_both_formulations() {
    for (name, text) in [
        (
            "example 1",
            cantilever_toml(0.05, 4, 1.8e7, 0.1, 1.6e-4, 1e-6, 0.1),
        ),
        ("example 2", example2(0.05, 0.6, 0.1, 1.6e-4)),
        ("example 3", example3(0.05, 0.6, 1.8e7, 2e-6)),
    ] {
        for conv in [false, true] {
            let text = if conv {
                format!("{CONV}{text}")
            } else {
                text.clone()
            };
            let (_, h) = run(&text);
            let e = energy_balance(&h);
            eprintln!(
                "{name}, conventional = {conv}: |KE + U − W + D − W_M| / max(KE + U) = {e:.2e}"
            );
            assert!(e < 1e-8, "{name} conventional={conv}: {e}");
        }
    }
}

/// φ̇ and φ̈ of the quintic rise `φ = A·(10s³ − 15s⁴ + 6s⁵)`, `s = t/T`.
fn quintic_rates(a: f64, rise: f64, t: f64) -> (f64, f64) {
    let s = (t / rise).clamp(0.0, 1.0);
    (
        a / rise * (30.0 * s * s - 60.0 * s.powi(3) + 30.0 * s.powi(4)),
        a / (rise * rise) * (60.0 * s - 180.0 * s * s + 120.0 * s.powi(3)),
    )
}

#[test]
fn recovered_torques_with_rigid_zones_and_damping_are_the_rigid_body_torques() {
    // A stiff pinned link (EI 1.35e6) with 0.1 m rigid zones, α = 0.5, turned
    // by a quintic motion at the base: the torque it takes is J·(φ̈ + α·φ̇),
    // J = ρL³/3, up to the link's vibration. In the conventional model the
    // rigid bodies' inertia and damping and the hub constraint's force all
    // enter the recovered torque; the energy balance (the motion's work from
    // that torque) checks it again.
    let j = 0.72 * 0.8f64.powi(3) / 3.0;
    // (predicted RK4 limits 1.15e-6 s conventional, 4.2e-7 s proposed, whose
    // end elements are stiffer: 0.1 m flexible of 0.2 m)
    for (conv, dt) in [(true, 5e-7), (false, 2.5e-7)] {
        let text = format!(
            "{}[simulation]\nend_time = 0.5\ntime_step = {dt:e}\nsample_interval = 0.01\n[base]\nsupport = \"pinned\"\n{}\n[[actuator]]\njoint = 0\nkind = \"motion\"\nmotion = {{ kind = \"quintic\", angle = 0.5, rise_time = 0.5 }}\n",
            if conv { CONV } else { "" },
            link(1.8e7, 1.35e6, 0.5, 0.0, 0.1, 4)
        );
        let (_, h) = run(&text);
        let tau = h.column("actuator1_torque").unwrap();
        let (mut worst, mut scale): (f64, f64) = (0.0, 0.0);
        for (k, &t) in h.t.iter().enumerate() {
            let (d, dd) = quintic_rates(0.5, 0.5, t);
            let want = j * (dd + 0.5 * d);
            worst = worst.max((tau[k] - want).abs());
            scale = scale.max(want.abs());
        }
        let e = energy_balance(&h);
        eprintln!("base motion, conventional = {conv}: max |τ − J(φ̈ + αφ̇)| = {worst:.3e} of {scale:.3e} ({:.2e}); energy balance {e:.2e}", worst / scale);
        assert!(
            worst < 3e-3 * scale,
            "conventional = {conv}: torque off by {worst:e} of {scale:e}"
        );
        assert!(e < 1e-8, "conventional = {conv}: energy balance {e}");
    }
}

#[test]
fn a_stiff_conventional_flexible_joint_converges_to_the_perfect_joint() {
    // Two clamped links with 25 mm rigid zones: the flexible joint pulls the
    // far ends of the rigid zones together (force and moment on the nodes),
    // the perfect joint is a constraint. Tip loaded, 0.05 s.
    let base = |joint: &str| {
        format!(
            "{CONV}[simulation]\nend_time = 0.05\ntime_step = 2e-7\nsample_interval = 0.005\n[base]\nsupport = \"clamped\"\n{}{}{joint}\n[[load]]\nlink = 2\nfy = 1.0\n",
            link(1.8e7, 13.5, 0.0, 0.0, 0.025, 2).replace("length = 0.8", "length = 0.4"),
            link(1.8e7, 13.5, 0.0, 0.0, 0.025, 2).replace("length = 0.8", "length = 0.4"),
        )
    };
    let tip = |text: &str| {
        let (m, h) = run(text);
        (
            m,
            h.column("link2_tip_y").unwrap().last().copied().unwrap(),
            energy_balance(&h),
        )
    };
    let (mp, perfect, ep) = tip(&base("[[joint]]\nbetween = [1, 2]\n"));
    assert!(mp.constrained());
    let mut diffs = Vec::new();
    for k in [1e9, 1e10, 1e11] {
        let (mf, flex, e) = tip(&base(&format!(
            "[[joint]]\nbetween = [1, 2]\nkind = \"flexible\"\nradial_stiffness = {k:e}\nradial_damping = 10.0\n"
        )));
        assert!(!mf.constrained());
        assert!(
            (mf.flexible_joints[0].arm_a - 0.025).abs() < 1e-15
                && (mf.flexible_joints[0].arm_b + 0.025).abs() < 1e-15
        );
        eprintln!("conventional flexible joint {k:e} N/m: tip y {flex:.9e} vs perfect {perfect:.9e}; energy balance {e:.2e} ({ep:.2e} perfect)");
        diffs.push((flex - perfect).abs());
        assert!(e < 1e-8, "energy balance {e}");
    }
    assert!(diffs[0] > diffs[1] && diffs[1] > diffs[2], "{diffs:?}");
    assert!(diffs[2] < 1e-8 * perfect.abs(), "{diffs:?}");
}

#[test]
fn flexible_joint_stiffness_with_arms_is_the_hessian_of_its_energy() {
    // The tangent stiffness of a conventional chain with a flexible joint
    // (no loads) against central differences of the static residual, at a
    // deformed state where the joint's gap is open (its second-order terms
    // k·Δp·∂²Δp then matter).
    let text = format!(
        "{CONV}[simulation]\nend_time = 0.01\ntime_step = 1e-6\n[base]\nsupport = \"clamped\"\n{}{}[[joint]]\nbetween = [1, 2]\nkind = \"flexible\"\nradial_stiffness = 1e7\n",
        link(1.8e7, 13.5, 0.0, 0.0, 0.05, 2).replace("length = 0.8", "length = 0.4"),
        link(1.8e7, 13.5, 0.0, 0.0, 0.04, 2).replace("length = 0.8", "length = 0.4"),
    );
    let m = model(&text);
    let mut rng = crate::common::Rng::new(7);
    let q: Vec<f64> = m
        .reference_q()
        .iter()
        .map(|v| v + rng.range(-1e-3, 1e-3))
        .collect();
    let k = flexlink_solver::statics::tangent_stiffness_matrix(&m, &q);
    let n = q.len();
    let h = 1e-6;
    let (mut worst, mut scale): (f64, f64) = (0.0, 0.0);
    for j in 0..n {
        let mut qp = q.clone();
        let mut qm = q.clone();
        qp[j] += h;
        qm[j] -= h;
        let (rp, rm) = (
            flexlink_solver::statics::static_residual(&m, &qp, 0.0),
            flexlink_solver::statics::static_residual(&m, &qm, 0.0),
        );
        for i in 0..n {
            let fd = -(rp[i] - rm[i]) / (2.0 * h);
            worst = worst.max((k[(i, j)] - fd).abs());
            scale = scale.max(k[(i, j)].abs());
        }
    }
    eprintln!("tangent stiffness vs central differences: {worst:.3e} of {scale:.3e}");
    assert!(worst < 1e-6 * scale, "{worst:e} of {scale:e}");
}

#[test]
fn the_projection_lands_on_the_constraints_with_consistent_velocities() {
    // Example 3's conventional arm off its constraints: the reference
    // configuration at t = 1 s, when the base motion (eliminated, with
    // ġ ≠ 0) has turned the first node but not the rest, plus 1e-6 noise on
    // q and q̇. After one projection: |Φ| at the tolerance, Φ̇ = 0.
    let m = model(&format!("{CONV}{}", example3(0.05, 2.0, 1.8e7, 2e-6)));
    let mut rng = crate::common::Rng::new(11);
    let (q0, _) = m.initial_state();
    let mut q: Vec<f64> = q0.iter().map(|v| v + rng.range(-1e-6, 1e-6)).collect();
    let mut qd: Vec<f64> = q0.iter().map(|_| rng.range(-1e-6, 1e-6)).collect();
    let ws = &mut Workspace::new(&m);
    let t = 1.0;
    let mut phi = vec![0.0; m.conventional.n_equations()];
    flexlink_solver::dynamics::expand_state(&m, ws, t, &q, &qd);
    let before = flexlink_solver::dae::residual(&m, t, &ws.x, &ws.cs, &mut phi);
    flexlink_solver::dae::project(&m, ws, t, &mut q, &mut qd).unwrap();
    flexlink_solver::dynamics::expand_state(&m, ws, t, &q, &qd);
    let after = flexlink_solver::dae::residual(&m, t, &ws.x, &ws.cs, &mut phi);
    flexlink_solver::dae::rate(&m, t, &ws.xd, &ws.cs, &mut phi);
    let rate = phi.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    eprintln!("projection: |Φ| {before:.3e} → {after:.3e} m, |Φ̇| after {rate:.3e} m/s");
    assert!(
        before > 1e-3,
        "the state starts off the constraints: {before}"
    );
    assert!(
        after <= flexlink_solver::dae::projection_tolerance(&m),
        "{after}"
    );
    assert!(rate < 1e-13, "{rate}");
    assert_eq!(
        ws.dae.max_violation, before,
        "the violation found is recorded"
    );
}

#[test]
fn every_conventional_history_has_the_constraint_violation_column() {
    // the clamped cantilever has no constraint equation: the column is there, 0
    let (m, h) = run(&format!(
        "{CONV}{}",
        cantilever_toml(0.05, 4, 1.8e7, 0.1, 1.6e-4, 1e-6, 1e-3)
    ));
    assert!(!m.constrained());
    assert!(h
        .column("constraint_violation")
        .unwrap()
        .iter()
        .all(|&v| v == 0.0));
    let (_, h) = run(&cantilever_toml(0.05, 4, 1.8e7, 0.1, 1.6e-4, 1e-6, 1e-3));
    assert!(
        h.column("constraint_violation").is_none(),
        "proposed histories do not carry it"
    );
}
