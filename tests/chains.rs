//! Multi-link chains, joints and torque actuators: the rigid-body limit of
//! eq. (15), conservation laws of a free chain, the flexible joint's
//! stiff-spring limit.

use crate::common::model;
use flexlink_solver::{simulate, Outcome};

const RHO: f64 = 0.72;

fn link(length: f64, ea: f64, ei: f64, alpha: f64, beta: f64, rigid: f64, elements: u32) -> String {
    format!(
        "\n[[link]]\nlength = {length:e}\nea = {ea:e}\nei = {ei:e}\nmass_per_length = {RHO:e}\nalpha = {alpha:e}\nbeta = {beta:e}\nrigid_left = {rigid:e}\nrigid_right = {rigid:e}\nelements = {elements}\n"
    )
}

/// A motion actuator at joint `j` rising by `angle` (rad) in `rise` (s).
fn motion_actuator(j: u32, kind: &str, angle: f64, rise: f64) -> String {
    format!("[[actuator]]\njoint = {j}\nkind = \"motion\"\nmotion = {{ kind = \"{kind}\", angle = {angle:e}, rise_time = {rise:e} }}\n")
}

/// Eq. (15), J·θ̈ = T(t) − α·J·θ̇, for a piecewise-constant torque, in closed
/// form: on each piece with `a = T/J`, ω(τ) = ω₀e^{−ατ} + (a/α)(1 − e^{−ατ}),
/// θ(τ) = θ₀ + (a/α)τ + (ω₀ − a/α)(1 − e^{−ατ})/α.
fn rigid_hub_angle(pieces: &[(f64, f64)], j: f64, alpha: f64, t: f64) -> f64 {
    let (mut th, mut w, mut t0) = (0.0, 0.0, 0.0);
    for &(t_end, torque) in pieces {
        let tau = (t.min(t_end) - t0).max(0.0);
        let a = torque / j;
        let e = (-alpha * tau).exp();
        th += a / alpha * tau + (w - a / alpha) * (1.0 - e) / alpha;
        w = w * e + a / alpha * (1.0 - e);
        t0 = t_end;
        if t <= t_end {
            break;
        }
    }
    th
}

#[test]
fn stiff_pinned_link_under_a_hub_torque_follows_eq15() {
    // bang-bang hub torque ±1 N·m (0–0.5 s, 0.5–1 s), α = 0.1, a very stiff link
    let (l, alpha) = (0.8, 0.1);
    let text = format!(
        "[simulation]\nend_time = 1.2\ntime_step = 1e-6\nsample_interval = 0.01\n[base]\nsupport = \"pinned\"\n{}\n[[actuator]]\njoint = 0\ntorque = 1.0\nprofile = {{ kind = \"pulse\", t0 = 0.0, t1 = 0.5, t2 = 1.0 }}\n",
        link(l, 1.8e9, 1.35e4, alpha, 0.0, 0.05, 4)
    );
    let m = model(&text);
    let (out, h) = simulate(&m);
    assert!(matches!(out, Outcome::Completed { .. }), "{out:?}");
    let j = RHO * l.powi(3) / 3.0;
    let pieces = [(0.5, 1.0), (1.0, -1.0), (f64::INFINITY, 0.0)];
    let hub = h.column("node0_theta").unwrap();
    let mut worst: f64 = 0.0;
    for (k, &t) in h.t.iter().enumerate() {
        let want = rigid_hub_angle(&pieces, j, alpha, t);
        if t > 0.1 {
            worst = worst.max(((hub[k] - want) / want).abs());
        }
    }
    let k = h.t.len() - 1;
    eprintln!(
        "eq. 15: hub {:.6} rad vs rigid {:.6} rad at {:.2} s; worst relative {worst:.2e}",
        hub[k],
        rigid_hub_angle(&pieces, j, alpha, h.t[k]),
        h.t[k]
    );
    assert!(worst < 1e-3, "hub angle off eq. (15) by {worst}");
}

#[test]
fn free_two_link_chain_conserves_angular_momentum_and_energy() {
    // Pinned two-link chain (perfect joint), no torque, no damping, spun at 1 rad/s.
    let text = format!(
        "[simulation]\nend_time = 0.5\ntime_step = 2e-6\nsample_interval = 0.01\n[base]\nsupport = \"pinned\"\n[initial]\nangular_velocity = 1.0\n{}{}",
        link(0.4, 1.8e7, 13.5, 0.0, 0.0, 0.025, 3),
        link(0.4, 1.8e7, 13.5, 0.0, 0.0, 0.025, 3)
    );
    let m = model(&text);
    assert_eq!(
        m.n_red(),
        3 * 8 - 2 - 2,
        "two shared translations and the pin eliminated"
    );
    let crate::common::FreeRun {
        h0,
        h_drift,
        e_drift,
        e_closed,
    } = crate::common::free_run(&m);
    eprintln!("free chain: angular momentum drift {h_drift:.3e}, energy drift {e_drift:.3e}, with W_M {e_closed:.3e} (H0 = {h0:.6e})");
    // J about the pin of a straight 0.8 m chain: ρL³/3
    let j = RHO * 0.8f64.powi(3) / 3.0;
    assert!((h0 - j).abs() < 1e-12 * j, "H0 = J·ω for a rigid spin");
    assert!(h_drift < 1e-3, "angular momentum drift {h_drift}");
    assert!(e_closed < 1e-8, "energy balance {e_closed}");
}

#[test]
fn a_stiff_flexible_joint_converges_to_the_perfect_joint() {
    let base = |joint: &str| {
        format!(
            "[simulation]\nend_time = 0.05\ntime_step = 2e-7\nsample_interval = 0.005\n[base]\nsupport = \"clamped\"\n{}{}{joint}\n[[load]]\nlink = 2\nfy = 1.0\n",
            link(0.4, 1.8e7, 13.5, 0.0, 0.0, 0.025, 2),
            link(0.4, 1.8e7, 13.5, 0.0, 0.0, 0.025, 2)
        )
    };
    let tip = |text: &str| {
        let (out, h) = simulate(&model(text));
        assert!(matches!(out, Outcome::Completed { .. }), "{out:?}");
        *h.column("link2_tip_y").unwrap().last().unwrap()
    };
    let perfect = tip(&base("[[joint]]\nbetween = [1, 2]\n"));
    let mut diffs = Vec::new();
    for k in [1e6, 1e7, 1e8, 1e9, 1e10, 1e11] {
        let flex = tip(&base(&format!(
            "[[joint]]\nbetween = [1, 2]\nkind = \"flexible\"\nradial_stiffness = {k:e}\n"
        )));
        diffs.push((flex - perfect).abs());
        eprintln!("radial stiffness {k:e} N/m: tip y {flex:.9e} vs perfect {perfect:.9e}");
    }
    // measured: 6.5e-7, 9.2e-7, 6.6e-7 m (phase of the radial oscillation),
    // then 9.5e-9, 1.1e-9, 1.3e-10 m: ∝ 1/k once k ≥ 1e9 N/m
    assert!(diffs[3] > diffs[4] && diffs[4] > diffs[5], "{diffs:?}");
    assert!(diffs[5] < 1e-8 * perfect.abs(), "{diffs:?}");
    assert!(diffs[3] / diffs[5] > 30.0, "{diffs:?}");
}

/// Planar recursive Newton–Euler for a serial chain of uniform rigid links
/// (mass ρL, centre at L/2, inertia mL²/12 about it), horizontal plane:
/// joint torques for relative angles q, rates qd, accelerations qdd.
fn rne(lengths: &[f64], q: &[f64], qd: &[f64], qdd: &[f64]) -> Vec<f64> {
    let n = lengths.len();
    let cross = |a: (f64, f64), b: (f64, f64)| a.0 * b.1 - a.1 * b.0;
    let (mut th, mut w, mut al) = (0.0, 0.0, 0.0);
    let mut ap = (0.0, 0.0); // acceleration of the joint origin
    let mut p = (0.0, 0.0);
    let mut data = Vec::new();
    for k in 0..n {
        th += q[k];
        w += qd[k];
        al += qdd[k];
        let e = (th.cos(), th.sin());
        let l = lengths[k];
        let acc = |r: f64| {
            (
                ap.0 - al * r * e.1 - w * w * r * e.0,
                ap.1 + al * r * e.0 - w * w * r * e.1,
            )
        };
        let ac = acc(l / 2.0);
        let next_ap = acc(l);
        data.push((p, e, l, ac, al));
        ap = next_ap;
        p = (p.0 + l * e.0, p.1 + l * e.1);
    }
    let mut tau = vec![0.0; n];
    let (mut f_next, mut n_next) = ((0.0, 0.0), 0.0);
    for k in (0..n).rev() {
        let (_p, e, l, ac, al) = data[k];
        let m = RHO * l;
        let f = (m * ac.0 + f_next.0, m * ac.1 + f_next.1);
        let rc = (l / 2.0 * e.0, l / 2.0 * e.1);
        let rn = (l * e.0, l * e.1);
        let nk =
            m * l * l / 12.0 * al + cross(rc, (m * ac.0, m * ac.1)) + cross(rn, f_next) + n_next;
        tau[k] = nk;
        f_next = f;
        n_next = nk;
    }
    tau
}

fn quintic(angle: f64, rise: f64, t: f64) -> (f64, f64, f64) {
    flexlink_solver::scenario::Motion::Quintic {
        angle,
        rise_time: rise,
        t0: 0.0,
    }
    .eval(t)
}

#[test]
fn prescribed_joint_angles_are_exact_and_stiff_links_need_the_rigid_torques() {
    // two stiff links (EI 10⁵ × Table I's), base and joint driven by quintic
    // rises. What remains of the torque error is the links' vibration, excited
    // by the rise's jerk, which falls as the links stiffen: measured 5.6 % of
    // the peak torque with EI = 1.35e4 N·m², 0.72 % with 1.35e6.
    let (a0, a1, rise) = (0.6, -0.4, 0.4);
    let act = |j: u32, a: f64| motion_actuator(j, "quintic", a, rise);
    let text = format!(
        "[simulation]\nend_time = 0.45\ntime_step = 3e-7\nsample_interval = 0.01\n[base]\nsupport = \"pinned\"\n{}{}{}{}",
        link(0.5, 1.8e9, 1.35e6, 0.0, 0.0, 0.03, 3),
        link(0.4, 1.8e9, 1.35e6, 0.0, 0.0, 0.03, 3),
        act(0, a0),
        act(1, a1)
    );
    let m = model(&text);
    let (out, h) = simulate(&m);
    assert!(matches!(out, Outcome::Completed { .. }), "{out:?}");
    let (base, joint) = (
        h.column("node0_theta").unwrap(),
        h.column("joint1_angle").unwrap(),
    );
    let (tau0, tau1) = (
        h.column("actuator1_torque").unwrap(),
        h.column("actuator2_torque").unwrap(),
    );
    let (mut worst_angle, mut worst_tau, mut peak): (f64, f64, f64) = (0.0, 0.0, 0.0);
    for (k, &t) in h.t.iter().enumerate() {
        let (p0, v0, c0) = quintic(a0, rise, t);
        let (p1, v1, c1) = quintic(a1, rise, t);
        worst_angle = worst_angle
            .max((base[k] - p0).abs())
            .max((joint[k] - p1).abs());
        let want = rne(&[0.5, 0.4], &[p0, p1], &[v0, v1], &[c0, c1]);
        peak = peak.max(want[0].abs()).max(want[1].abs());
        worst_tau = worst_tau
            .max((tau0[k] - want[0]).abs())
            .max((tau1[k] - want[1]).abs());
        if std::env::var("FLEXLINK_DEBUG").is_ok() && k % 4 == 0 {
            eprintln!(
                "t {t:.2}: tau0 {:.5} rne {:.5} | tau1 {:.5} rne {:.5}",
                tau0[k], want[0], tau1[k], want[1]
            );
        }
    }
    eprintln!("prescribed: joint angle error {worst_angle:.2e} rad; torque error {worst_tau:.3e} N·m of peak {peak:.3e} ({:.2e})", worst_tau / peak);
    assert!(
        worst_angle < 1e-12,
        "joint angles follow the profile to rounding: {worst_angle}"
    );
    assert!(
        worst_tau < 0.01 * peak,
        "recovered torques vs rigid inverse dynamics: {worst_tau} of {peak}"
    );
    // the equivalent rigid manipulator's end effector, and the flexible one near it
    let dev = h
        .column("ee_deviation")
        .unwrap()
        .iter()
        .cloned()
        .fold(0.0, f64::max);
    assert!(dev < 1e-3, "stiff links stay on the rigid path: {dev}");
}

#[test]
fn shipped_examples_2_and_3_are_the_papers_and_start_running() {
    let root = env!("CARGO_MANIFEST_DIR");
    let sc = flexlink_solver::Scenario::from_file(std::path::Path::new(&format!(
        "{root}/sweeps/example3.toml"
    )))
    .unwrap();
    assert_eq!(sc.link.len(), 3);
    for l in &sc.link {
        assert_eq!(
            (l.length, l.ea, l.ei, l.mass_per_length, l.alpha, l.beta),
            (0.8, 1.8e9, 13.5, 0.72, 0.0, 0.0)
        );
        assert_eq!((l.rigid_left, l.rigid_right, l.elements), (0.05, 0.05, 4));
    }
    assert_eq!(sc.simulation.end_time, 6.0);
    assert_eq!(sc.actuator.len(), 3);
    let m = flexlink_solver::Model::build(&sc, "example3.toml").unwrap();
    assert!(m.fully_driven());
    let p = flexlink_solver::stability::predict(&m).unwrap();
    assert!(
        m.settings.dt < p.dt,
        "the shipped step is below the predicted limit"
    );
    let mut short = m.clone();
    short.settings.n_steps = 5000;
    let (out, h) = simulate(&short);
    assert!(matches!(out, Outcome::Completed { .. }), "{out:?}");
    for k in 1..=2 {
        assert!(h.column(&format!("joint{k}_angle")).is_some());
    }
    for c in [
        "rigid_ee_x",
        "ee_deviation",
        "actuator3_torque",
        "link3_tip_theta",
    ] {
        assert!(h.column(c).is_some(), "{c}");
    }
    for f in [
        "example2.toml",
        "example2-beta.toml",
        "example2-undamped.toml",
    ] {
        let sc = flexlink_solver::Scenario::from_file(std::path::Path::new(&format!(
            "{root}/sweeps/{f}"
        )))
        .unwrap();
        let m = flexlink_solver::Model::build(&sc, f).unwrap();
        assert!(m.rigid_equivalent.is_some(), "{f}");
        assert!(
            m.settings.dt < flexlink_solver::stability::predict(&m).unwrap().dt,
            "{f}"
        );
    }
}

#[test]
fn a_pd_servo_at_the_hub_settles_on_its_reference() {
    // stiff link, PD at the base: kp, kd chosen for critical damping of the
    // rigid link, J·θ̈ = kp(φ − θ) − kd·θ̇ (J = ρL³/3), then held
    let j = RHO * 0.5f64.powi(3) / 3.0;
    let (kp, kd) = (j * 400.0, 2.0 * j * 20.0); // ω = 20 rad/s, ζ = 1
    let text = format!(
        "[simulation]\nend_time = 1.5\ntime_step = 1e-6\nsample_interval = 0.01\n[base]\nsupport = \"pinned\"\n{}[[actuator]]\njoint = 0\nkind = \"pd\"\nkp = {kp:e}\nkd = {kd:e}\nmotion = {{ kind = \"cubic\", angle = 0.3, rise_time = 0.5 }}\n",
        link(0.5, 1.8e9, 1.35e4, 0.0, 0.0, 0.03, 3)
    );
    let (out, h) = simulate(&model(&text));
    assert!(matches!(out, Outcome::Completed { .. }), "{out:?}");
    let th = *h.column("link1_tip_theta").unwrap().last().unwrap();
    let tau = *h.column("actuator1_torque").unwrap().last().unwrap();
    eprintln!("pd: final angle {th:.6} rad (reference 0.3), final torque {tau:.3e} N·m");
    assert!((th - 0.3).abs() < 1e-3, "settled at {th}");
    assert!(tau.abs() < 1e-2, "no torque needed at rest: {tau}");
}

#[test]
fn the_energy_balance_closes_with_prescribed_motions() {
    // two flexible links (Table I stiffness), base and joint rising by
    // parabolic blends: the motions' work τ·φ̇ enters external_work
    let act = |j: u32, a: f64| motion_actuator(j, "parabolic", a, 0.3);
    let text = format!(
        "[simulation]\nend_time = 0.5\ntime_step = 1e-6\nsample_interval = 0.005\n[base]\nsupport = \"pinned\"\n{}{}{}{}",
        link(0.4, 1.8e7, 13.5, 0.0, 0.0, 0.025, 3),
        link(0.4, 1.8e7, 13.5, 0.0, 0.0, 0.025, 3),
        act(0, 0.5),
        act(1, 0.5)
    );
    let (out, h) = simulate(&model(&text));
    assert!(matches!(out, Outcome::Completed { .. }), "{out:?}");
    let (bal, emax) = crate::common::energy_balance(&h);
    eprintln!("prescribed motions: max |KE + U − W + D − W_M| = {bal:.3e} J of max KE + U = {emax:.3e} J ({:.2e})", bal / emax);
    assert!(emax > 1e-3);
    assert!(bal < 1e-6 * emax, "energy balance {bal} of {emax}");
}
