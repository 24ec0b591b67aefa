//! Exact discontinuities: RK4 ends a step at each jump of the forcing.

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
