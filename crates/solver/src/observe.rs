//! Observables: the signals sampled into a run's time history, with their
//! names and units (the column vocabulary of the history table).
//!
//! Per node `i` (from 0 along the chain): `node{i}_x`, `node{i}_y` (m),
//! `node{i}_theta` (rad). Per link `k` (from 1): `link{k}_tip_x`,
//! `link{k}_tip_y` (m), `link{k}_tip_theta` (rad) and `link{k}_tip_deflection`
//! (m): the signed transverse distance of the link's last node from the line
//! through its first node along that node's orientation,
//! `−sin θ_f·(x_t − x_f) + cos θ_f·(y_t − y_f)`. `joint0_angle` (rad): θ of
//! link 1's first node minus the base angle (the hub angle of Example 2). Per
//! joint k (between links k and k + 1): `joint{k}_angle` (rad), θ of link
//! k + 1's first node minus θ of link k's last node. Per actuator n (file order): `actuator{n}_torque`
//! (N·m; for a motion actuator, the recovered torque the motion takes). When
//! the base and every joint follow prescribed motions: the equivalent
//! rigid-link manipulator's end effector `rigid_ee_x`, `rigid_ee_y` (m),
//! `rigid_ee_theta` (rad) and `ee_deviation` (m), the distance from the last
//! link's tip to it. For a single pinned link, eq. (15)'s equivalent rigid system:
//! `rigid_hub_theta` (rad; the rigid link's orientation, also its tip's),
//! `rigid_tip_x`, `rigid_tip_y` (m). Then `kinetic_energy`,
//! `strain_energy`, `external_work`, `dissipated_energy` and
//! `neglected_inertia_work` (J): the energy balance
//! `kinetic + strain − external_work + dissipated − neglected_inertia_work = 0`
//! holds to integration accuracy, and `numerical_dissipation` (J) is what
//! is left of it, `external_work − dissipated_energy + neglected_inertia_work
//! − (kinetic + strain − their value at t = 0)`: the energy the integrator
//! itself removed (≥ 0 for generalized-α with ρ∞ < 1 on damped linear
//! motion; rounding and truncation error for RK4) (`external_work` counts loads and every
//! actuator, prescribed motions included: `τ·φ̇` with the recovered `τ`). The last term is the work of the
//! velocity-dependent inertia that the paper's mass matrix neglects
//! (`∫½·ẋᵀ·Ṁ·ẋ dt`); it measures the approximation. In the conventional
//! formulation the tips are the far ends of the rigid zones (beyond the end
//! nodes) and the history ends with `constraint_violation` (m): the largest
//! `|Φ|` of the joint constraints that a step produced, before its
//! projection, since the previous sample ([`crate::dae`]; 0 without
//! constraints, e.g. a clamped single link).

use crate::dynamics::{energies, Workspace};
use crate::integrate::State;
use crate::model::Model;
use crate::system::RIGID_ANGLE;

/// Name and unit of one sampled signal.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Signal {
    /// Column name.
    pub name: String,
    /// SI unit.
    pub unit: &'static str,
}

/// The signals of `model`, in column order (time `t` not included).
pub fn signals(model: &Model) -> Vec<Signal> {
    let mut v = Vec::new();
    let s = |name: String, unit: &'static str| Signal { name, unit };
    for i in 0..model.mesh.nodes.len() {
        v.push(s(format!("node{i}_x"), "m"));
        v.push(s(format!("node{i}_y"), "m"));
        v.push(s(format!("node{i}_theta"), "rad"));
    }
    for k in 1..=model.mesh.links.len() {
        v.push(s(format!("link{k}_tip_x"), "m"));
        v.push(s(format!("link{k}_tip_y"), "m"));
        v.push(s(format!("link{k}_tip_theta"), "rad"));
        v.push(s(format!("link{k}_tip_deflection"), "m"));
    }
    for k in 0..=model.joints.len() {
        v.push(s(format!("joint{k}_angle"), "rad"));
    }
    for k in 1..=model.actuators.len() {
        v.push(s(format!("actuator{k}_torque"), "N·m"));
    }
    if model.fully_driven() {
        v.push(s("rigid_ee_x".into(), "m"));
        v.push(s("rigid_ee_y".into(), "m"));
        v.push(s("rigid_ee_theta".into(), "rad"));
        v.push(s("ee_deviation".into(), "m"));
    }
    if model.rigid_equivalent.is_some() {
        v.push(s("rigid_hub_theta".into(), "rad"));
        v.push(s("rigid_tip_x".into(), "m"));
        v.push(s("rigid_tip_y".into(), "m"));
    }
    for e in [
        "kinetic_energy",
        "strain_energy",
        "external_work",
        "dissipated_energy",
        "neglected_inertia_work",
        "numerical_dissipation",
    ] {
        v.push(s(e.to_string(), "J"));
    }
    if model.formulation == crate::scenario::Formulation::Conventional {
        v.push(s("constraint_violation".into(), "m"));
    }
    v
}

/// End effector `(x, y, θ)` of the equivalent rigid-link manipulator at time
/// `t`: forward kinematics of the prescribed joint angles (every joint and the
/// base driven by a motion actuator).
pub fn rigid_end_effector(model: &Model, t: f64) -> (f64, f64, f64) {
    let b = &model.scenario.base;
    let phi = |j: u32| {
        model
            .scenario
            .actuator
            .iter()
            .find(|a| a.joint == j)
            .and_then(|a| a.motion.as_ref())
            .map_or(0.0, |m| m.eval(t).0)
    };
    let (mut x, mut y, mut th) = (b.x, b.y, b.angle + phi(0));
    for (k, l) in model.scenario.link.iter().enumerate() {
        if k > 0 {
            th += phi(k as u32);
        }
        x += l.length * th.cos();
        y += l.length * th.sin();
    }
    (x, y, th)
}

/// Transverse deflection of link `k` (0-based) in full coordinates `x`: of
/// its tip point from the line through its root point along its first
/// node's orientation (the end nodes in the proposed formulation, the ends
/// of the rigid zones in the conventional one).
pub fn tip_deflection(model: &Model, k: usize, x: &[f64]) -> f64 {
    let f = 3 * model.link_ends[k].first;
    let (rx, ry) = model.link_root(k, x);
    let (tx, ty) = model.link_tip(k, x);
    let (s, c) = x[f + 2].sin_cos();
    -s * (tx - rx) + c * (ty - ry)
}

/// Appends the values of [`signals`] for state `s` to `out`. `ws` is
/// scratch; its `dae.max_violation` is read as the constraint violation
/// since the previous sample ([`crate::simulate::Run`] puts it there).
pub fn sample(model: &Model, ws: &mut Workspace, s: &State, out: &mut Vec<f64>) {
    let torques = crate::dynamics::motion_torques(model, ws, s.t, &s.q, &s.qd)
        .unwrap_or_else(|_| vec![f64::NAN; model.actuators.len()]);
    let (ke, u) = energies(model, ws, s.t, &s.q, &s.qd);
    out.extend_from_slice(&ws.x);
    for (k, ln) in model.mesh.links.iter().enumerate() {
        let (tx, ty) = model.link_tip(k, &ws.x);
        out.extend_from_slice(&[tx, ty, ws.x[3 * ln.last + 2]]);
        out.push(tip_deflection(model, k, &ws.x));
    }
    if let Some(first) = model.mesh.links.first() {
        out.push(ws.x[3 * first.first + 2] - model.scenario.base.angle);
    }
    for j in &model.joints {
        out.push(ws.x[3 * j.node_b + 2] - ws.x[3 * j.node_a + 2]);
    }
    for (a, tm) in model.actuators.iter().zip(&torques) {
        out.push(if a.kind == crate::scenario::ActuatorKind::Motion {
            *tm
        } else {
            a.applied_torque(s.t, &ws.x, &ws.xd)
        });
    }
    if model.fully_driven() {
        let (x, y, th) = rigid_end_effector(model, s.t);
        let (tx, ty) = model.link_tip(model.link_ends.len() - 1, &ws.x);
        out.extend_from_slice(&[x, y, th, (tx - x).hypot(ty - y)]);
    }
    if let Some(re) = &model.rigid_equivalent {
        let b = &model.scenario.base;
        let th = b.angle + s.aux[RIGID_ANGLE];
        out.extend_from_slice(&[th, b.x + re.length * th.cos(), b.y + re.length * th.sin()]);
    }
    let (w, d, wm) = (
        s.external_work(),
        s.dissipated(),
        s.neglected_inertia_work(),
    );
    // what went in minus what is stored: the balance's residual
    let numerical = w - d + wm - (ke + u - s.initial_energy);
    out.extend_from_slice(&[ke, u, w, d, wm, numerical]);
    if model.formulation == crate::scenario::Formulation::Conventional {
        out.push(ws.dae.max_violation);
    }
}
