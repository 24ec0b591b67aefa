//! Prescribed motions and exact discontinuities: RK4 ends a step at each jump
//! of the forcing, the motion kinds' kinematics against their formulas, and
//! their energy balances.

use crate::common::model;
use flexlink_solver::integrate::{Rk4, State};
use flexlink_solver::simulate::Run;
use flexlink_solver::system::{Proposed, RIGID_ANGLE, RIGID_RATE};
use flexlink_solver::{Model, Outcome};

/// A soft pinned link (J = ρL³/3 = 0.12288 kg·m², α = 0.1 1/s) under
/// Example 2's bang-bang hub torque (+1 N·m on [0, 0.5), −1 on [0.5, 1)),
/// run to 1.3 s.
fn bang_bang(dt: f64) -> Model {
    model(&format!(
        r#"
[simulation]
end_time = 1.3
time_step = {dt:e}
[base]
support = "pinned"
[[link]]
length = 0.8
ea = 1.0e4
ei = 2.0
mass_per_length = 0.72
alpha = 0.1
elements = 2
[[actuator]]
joint = 0
torque = 1.0
profile = {{ kind = "pulse", t0 = 0.0, t1 = 0.5, t2 = 1.0 }}
"#
    ))
}

/// Eq. (15)'s rigid system `J·θ̈ = T − α·J·θ̇` under the bang-bang torque,
/// in closed form: on each piece of constant `T`, `ω = ω∞ + (ω₀ − ω∞)·e^{−ατ}`
/// with `ω∞ = T/(J·α)`, `θ = θ₀ + ω∞·τ + (ω₀ − ω∞)·(1 − e^{−ατ})/α`.
fn rigid_exact(t: f64) -> (f64, f64) {
    let (j, a) = (0.72 * 0.8f64.powi(3) / 3.0, 0.1);
    let (mut th, mut w) = (0.0, 0.0);
    for (t0, t1, torque) in [(0.0, 0.5, 1.0), (0.5, 1.0, -1.0), (1.0, f64::INFINITY, 0.0)] {
        let tau = (t.min(t1) - t0).max(0.0);
        let winf = torque / (j * a);
        let e = (-a * tau).exp();
        th += winf * tau + (w - winf) * (1.0 - e) / a;
        w = winf + (w - winf) * e;
    }
    (th, w)
}

/// The final state of `m` run by RK4, with or without its jumps.
fn final_state(m: &Model, jumps: bool) -> State {
    let s = final_state_at(m, jumps);
    assert!((s.t - 1.3).abs() < 1e-12);
    s
}

/// The state of `m` at its end time, run by RK4 with or without its jumps.
fn final_state_at(m: &Model, jumps: bool) -> State {
    let rk4 = Rk4::new(m.n_red());
    let rk4 = if jumps {
        rk4.with_jumps(m.jumps.clone())
    } else {
        rk4
    };
    let mut run = Run::new(m, Proposed::new(m), rk4);
    let out = run.run_with(m.settings.n_steps, m.settings.n_steps, |_, _| {});
    assert!(matches!(out, Outcome::Completed { .. }), "{out:?}");
    run.state
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

#[test]
fn rk4_keeps_fourth_order_across_a_torque_reversal() {
    let reference = final_state(&bang_bang(1e-5), true);
    // steps that put the jumps at step boundaries (0.5/dt whole) and inside
    // steps
    for (name, dts) in [
        ("at step ends", [2e-4, 1e-4, 5e-5]),
        ("inside steps", [1.3 / 6000.0, 1.3 / 12000.0, 1.3 / 24000.0]),
    ] {
        let mut orders = Vec::new();
        for jumps in [false, true] {
            let err: Vec<(f64, f64)> = dts
                .iter()
                .map(|&dt| {
                    let s = final_state(&bang_bang(dt), jumps);
                    let (th, w) = rigid_exact(1.3);
                    let rigid = (s.aux[RIGID_ANGLE] - th)
                        .abs()
                        .max((s.aux[RIGID_RATE] - w).abs());
                    (
                        max_diff(&s.q, &reference.q).max(max_diff(&s.qd, &reference.qd)),
                        rigid,
                    )
                })
                .collect();
            let p = |e: &dyn Fn(usize) -> f64| ((e(0) / e(1)).log2(), (e(1) / e(2)).log2());
            let (p1, p2) = p(&|k| err[k].0);
            let (r1, r2) = p(&|k| err[k].1);
            eprintln!(
                "bang-bang, jumps {name}, cut at jumps {jumps}: state errors {:.2e} {:.2e} {:.2e} \
                 (orders {p1:.2}, {p2:.2}); eq. (15) errors {:.2e} {:.2e} {:.2e} (orders {r1:.2}, {r2:.2})",
                err[0].0, err[1].0, err[2].0, err[0].1, err[1].1, err[2].1
            );
            let rigid_worst = err.iter().map(|e| e.1).fold(0.0, f64::max);
            orders.push((p1.min(p2), r1.min(r2), rigid_worst));
        }
        let (old, new) = (orders[0], orders[1]);
        // without the cut: first order, in the arm and in eq. (15)
        assert!(
            old.0 < 1.5 && old.1 < 1.5,
            "{name}: without the cut {old:?}"
        );
        // with it: fourth order in the arm; eq. (15) (exponentials between
        // the jumps, α·h ≤ 2e-5) exact to rounding at every step
        assert!(new.0 >= 3.5, "{name}: with the cut {new:?}");
        assert!(new.2 < 1e-12, "{name}: eq. (15) with the cut {new:?}");
    }
}

/// The motion written as `text` (a TOML inline table).
fn motion(text: &str) -> flexlink_solver::scenario::Motion {
    let sc =
        flexlink_solver::Scenario::from_toml_str(&driven_arm(text, 1e-4, 0.1, 1e5), "motion.toml")
            .expect("valid scenario");
    sc.actuator[0].motion.clone().unwrap()
}

/// A pinned undamped link of 0.8 m (ρ = 0.72 kg/m, EI = 5 N·m², no rigid
/// zones, 2 elements) whose base follows `motion`.
fn driven_arm(motion: &str, dt: f64, end: f64, ea: f64) -> String {
    format!(
        r#"
[simulation]
end_time = {end:e}
time_step = {dt:e}
sample_interval = {dt:e}
[base]
support = "pinned"
[[link]]
length = 0.8
ea = {ea:e}
ei = 5.0
mass_per_length = 0.72
elements = 2
[[actuator]]
joint = 0
kind = "motion"
motion = {motion}
"#
    )
}

/// Largest difference between `(φ̇, φ̈)` and central differences of `(φ, φ̇)`
/// over (0, end), relative to the largest `|φ̇|`, `|φ̈|`, at points away from
/// the motion's jumps.
fn difference_check(m: &flexlink_solver::scenario::Motion, end: f64) -> (f64, f64) {
    let jumps = m.jumps();
    let d = 1e-6;
    let (mut e1, mut e2, mut s1, mut s2) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for k in 1..400 {
        let t = end * k as f64 / 400.0 + 1.234e-5;
        if jumps.iter().any(|j| (t - j).abs() < 2.0 * d) {
            continue;
        }
        let (p0, v0, a0) = m.eval(t);
        let (pm, vm, _) = m.eval(t - d);
        let (pp, vp, _) = m.eval(t + d);
        assert!(p0.is_finite());
        e1 = e1.max(((pp - pm) / (2.0 * d) - v0).abs());
        e2 = e2.max(((vp - vm) / (2.0 * d) - a0).abs());
        s1 = s1.max(v0.abs());
        s2 = s2.max(a0.abs());
    }
    (e1 / s1.max(1e-300), e2 / s2.max(1e-300))
}

#[test]
fn spline_reproduces_a_cubic_with_clamped_ends_and_a_line_when_natural() {
    // the clamped spline through points of p(t) = t³ − 2t² + 0.5t with
    // p'(0), p'(T) as end rates is p itself
    let p = |t: f64| {
        (
            t * t * t - 2.0 * t * t + 0.5 * t,
            3.0 * t * t - 4.0 * t + 0.5,
            6.0 * t - 4.0,
        )
    };
    let ts = [0.0, 0.13, 0.4, 0.55, 0.9, 1.2];
    let vals: Vec<String> = ts.iter().map(|&t| format!("{:e}", p(t).0)).collect();
    let m = motion(&format!(
        "{{ kind = \"spline\", t = [{}], value = [{}], rate_start = {:e}, rate_end = {:e} }}",
        ts.map(|t| format!("{t:e}")).join(", "),
        vals.join(", "),
        p(0.0).1,
        p(1.2).1
    ));
    let mut worst: f64 = 0.0;
    for k in 0..=120 {
        let t = 1.2 * k as f64 / 120.0 - 1e-12;
        let t = t.max(0.0);
        let (a, b) = (m.eval(t), p(t));
        worst = worst
            .max((a.0 - b.0).abs())
            .max((a.1 - b.1).abs())
            .max((a.2 - b.2).abs());
    }
    eprintln!("clamped spline of a cubic: worst |φ − p|, |φ̇ − p'|, |φ̈ − p''| = {worst:.2e}");
    assert!(worst < 1e-12, "{worst}");
    // a natural spline through points of a line is the line, φ̈ = 0
    let m =
        motion("{ kind = \"spline\", t = [0.0, 0.3, 0.35, 1.0], value = [0.0, 0.6, 0.7, 2.0] }");
    for t in [0.0, 0.1, 0.3, 0.33, 0.8, 0.999] {
        let (a, v, acc) = m.eval(t);
        assert!(
            (a - 2.0 * t).abs() < 1e-14 && (v - 2.0).abs() < 1e-13 && acc.abs() < 1e-12,
            "{t}: {a} {v} {acc}"
        );
    }
}

#[test]
fn spline_is_c2_natural_at_free_ends_and_holds_or_continues_after() {
    let pts = "t = [0.0, 0.1, 0.25, 0.3, 0.5], value = [0.0, 0.2, -0.1, 0.4, 0.3]";
    let m = motion(&format!("{{ kind = \"spline\", {pts} }}"));
    let ts = [0.0, 0.1, 0.25, 0.3, 0.5];
    let vs = [0.0, 0.2, -0.1, 0.4, 0.3];
    for (k, (&t, &v)) in ts.iter().zip(&vs).enumerate() {
        assert!((m.eval(t).0 - v).abs() < 1e-15, "interpolates point {k}");
        if k > 0 && k < 4 {
            // both sides of an inner point: φ, φ̇, φ̈ continuous
            let (l, r) = (m.eval(t * (1.0 - 1e-13)), m.eval(t));
            assert!(
                (l.0 - r.0).abs() < 1e-11 && (l.1 - r.1).abs() < 1e-9 && (l.2 - r.2).abs() < 1e-7,
                "C² at point {k}: {l:?} {r:?}"
            );
        }
    }
    assert!(m.eval(0.0).2.abs() < 1e-12, "natural start");
    assert!(m.eval(0.5 * (1.0 - 1e-15)).2.abs() < 1e-9, "natural end");
    // analytic derivatives agree with differences of the values
    let (e1, e2) = difference_check(&m, 0.5);
    eprintln!("spline: φ̇, φ̈ against differences {e1:.1e}, {e2:.1e}");
    assert!(e1 < 1e-8 && e2 < 1e-6, "{e1} {e2}");
    // past the end: held (φ̇ = 0, a jump listed at 0.5) or continued
    let last = m.eval(0.5 * (1.0 - 1e-15));
    assert_eq!(m.eval(0.7), (0.3, 0.0, 0.0));
    assert!(m.jumps().contains(&0.5));
    let c = motion(&format!(
        "{{ kind = \"spline\", {pts}, after = \"continue\" }}"
    ));
    let (p, v, a) = c.eval(0.7);
    assert!((v - last.1).abs() < 1e-9 && (p - (0.3 + 0.2 * last.1)).abs() < 1e-9 && a == 0.0);
    // a table continues at its last slope
    let t = motion(
        "{ kind = \"table\", t = [0.0, 0.1, 0.3], value = [0.0, 0.1, 0.5], after = \"continue\" }",
    );
    assert!((t.eval(0.4).1 - 2.0).abs() < 1e-14);
    assert!((t.eval(0.4).0 - (0.5 + 0.1 * 2.0)).abs() < 1e-15);
}

#[test]
fn spin_up_and_constant_speed_follow_their_formulas() {
    // Kane, Ryan & Banerjee (1987): Ωs = 6 rad/s over Ts = 15 s
    let m = motion("{ kind = \"spin_up\", rate = 6.0, rise_time = 15.0 }");
    let (w, ts) = (6.0, 15.0);
    let pi = std::f64::consts::PI;
    for t in [0.0, 1.0, 3.75, 7.5, 14.0] {
        let phi =
            w / ts * (t * t / 2.0 + (ts / (2.0 * pi)).powi(2) * ((2.0 * pi * t / ts).cos() - 1.0));
        assert!(
            (m.eval(t).0 - phi).abs() < 1e-12 * phi.abs().max(1.0),
            "{t}"
        );
    }
    // at Ts both sides: φ = Ωs·Ts/2, φ̇ = Ωs, φ̈ = 0
    let (l, r) = (m.eval(ts * (1.0 - 1e-15)), m.eval(ts));
    for (x, y) in [(l.0, 45.0), (r.0, 45.0), (l.1, 6.0), (r.1, 6.0)] {
        assert!((x - y).abs() < 1e-12, "{l:?} {r:?}");
    }
    assert!(l.2.abs() < 1e-12 && r.2 == 0.0);
    // midway: φ̈ = 2·Ωs/Ts, φ̇ = Ωs/2
    let mid = m.eval(7.5);
    assert!((mid.2 - 0.8).abs() < 1e-14 && (mid.1 - 3.0).abs() < 1e-13);
    assert_eq!(m.eval(20.0), (6.0 * (20.0 - 7.5), 6.0, 0.0));
    let (e1, e2) = difference_check(&m, 20.0);
    assert!(e1 < 1e-8 && e2 < 1e-7, "{e1} {e2}");
    let delayed = motion("{ kind = \"spin_up\", rate = 6.0, rise_time = 15.0, t0 = 2.0 }");
    assert_eq!(delayed.eval(1.0), (0.0, 0.0, 0.0));
    assert_eq!(delayed.eval(9.5), m.eval(7.5));
    let c = motion("{ kind = \"constant_speed\", rate = -2.5 }");
    assert_eq!(c.eval(0.0), (0.0, -2.5, 0.0));
    assert_eq!(c.eval(4.0), (-10.0, -2.5, 0.0));
    assert_eq!(c.initial_rate(), -2.5);
}

#[test]
fn a_base_at_constant_speed_starts_the_arm_rotating_rigidly() {
    // Ω = 2 rad/s, a stiff arm (EA = 1e7 N, EI = 1e4 N·m²): the tip stays on
    // the rigid rotation (L cos Ωt, L sin Ωt) but for the centrifugal
    // stretch ρΩ²L³/(3EA) ≈ 4.9e-8 m (and its axial oscillation about it)
    let (w, l, rho) = (2.0, 0.8, 0.72);
    let text = driven_arm("{ kind = \"constant_speed\", rate = 2.0 }", 2e-6, 0.05, 1e7)
        .replace("ei = 5.0", "ei = 1.0e4");
    let m = model(&text);
    assert_eq!(m.initial_rate(), 2.0);
    let (out, h) = flexlink_solver::simulate(&m);
    assert!(matches!(out, Outcome::Completed { .. }), "{out:?}");
    let (x, y) = (
        h.column("link1_tip_x").unwrap(),
        h.column("link1_tip_y").unwrap(),
    );
    let worst =
        h.t.iter()
            .enumerate()
            .map(|(k, t)| (x[k] - l * (w * t).cos()).hypot(y[k] - l * (w * t).sin()))
            .fold(0.0, f64::max);
    let stretch = rho * w * w * l.powi(3) / (3.0 * 1e7);
    eprintln!("constant speed: worst tip distance from the rigid rotation {worst:.2e} m (stretch {stretch:.2e} m)");
    assert!(worst < 3.0 * stretch, "{worst}");
    // the initial kinetic energy is the rigid rotation's, ½·J·Ω² with
    // J = ρL³/3 (the consistent mass of cubic elements is exact for the
    // linear velocity field of a rigid rotation)
    let ke0 = h.column("kinetic_energy").unwrap()[0];
    let want = 0.5 * rho * l.powi(3) / 3.0 * w * w;
    assert!((ke0 - want).abs() < 1e-13 * want, "{ke0} vs {want}");
    // a given initial rate must agree with the motion's
    let agree = text.replace("[base]", "[initial]\nangular_velocity = 2.0\n[base]");
    assert!(flexlink_solver::Scenario::from_toml_str(&agree, "a.toml").is_ok());
    let e = flexlink_solver::Scenario::from_toml_str(
        &agree.replace("= 2.0\n[base]", "= 1.5\n[base]"),
        "a.toml",
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("a.toml") && e.contains("initial.angular_velocity") && e.contains("2e0 rad/s"),
        "{e}"
    );
}

#[test]
fn every_motion_kind_closes_the_energy_balance() {
    // each kind drives the base of a small undamped arm, RK4 at 1e-5 s for
    // 0.2 s: |numerical_dissipation| ≤ 1e-9 of the energy scale
    let kinds = [
        ("parabolic", "{ kind = \"parabolic\", angle = 0.5, rise_time = 0.1, t0 = 0.013 }"),
        ("cubic", "{ kind = \"cubic\", angle = 0.5, rise_time = 0.1, t0 = 0.013 }"),
        ("quintic", "{ kind = \"quintic\", angle = 0.5, rise_time = 0.1 }"),
        ("table", "{ kind = \"table\", t = [0.0, 0.0505, 0.1203], value = [0.0, 0.2, 0.3] }"),
        (
            "spline",
            "{ kind = \"spline\", t = [0.0, 0.05, 0.12, 0.15], value = [0.0, 0.1, 0.4, 0.4], rate_start = 1.0, after = \"continue\" }",
        ),
        ("spin_up", "{ kind = \"spin_up\", rate = 5.0, rise_time = 0.1 }"),
        ("constant_speed", "{ kind = \"constant_speed\", rate = 3.0 }"),
    ];
    for (name, text) in kinds {
        let m = model(&driven_arm(text, 1e-5, 0.2, 1e5));
        let (out, h) = flexlink_solver::simulate(&m);
        assert!(matches!(out, Outcome::Completed { .. }), "{name}: {out:?}");
        let c = |n: &str| h.column(n).unwrap();
        let (ke, u, w) = (c("kinetic_energy"), c("strain_energy"), c("external_work"));
        let scale = (0..h.t.len())
            .map(|k| (ke[k] + u[k]).max(w[k].abs()))
            .fold(0.0, f64::max);
        let residual = c("numerical_dissipation")
            .iter()
            .fold(0.0f64, |a, r| a.max(r.abs()));
        eprintln!(
            "{name}: energy scale {scale:.3e} J, worst |residual| {residual:.2e} J ({:.1e})",
            residual / scale
        );
        assert!(scale > 1e-3, "{name}: the motion does work");
        assert!(residual <= 1e-9 * scale, "{name}: {residual} of {scale}");
        if name == "table" {
            // without the cut at its points (and the kinetic-energy change
            // booked there) the table's balance misses its impulses
            let state = final_state_at(&m, false);
            let (ke, u) = flexlink_solver::dynamics::energies(
                &m,
                &mut flexlink_solver::dynamics::Workspace::new(&m),
                state.t,
                &state.q,
                &state.qd,
            );
            let missed = (state.external_work() - (ke + u - state.initial_energy)).abs();
            eprintln!("table without the cut: residual {missed:.2e} J");
            assert!(missed > 1e-4 * scale, "{missed}");
        }
    }
}
