//! The conventional formulation's joints as an index-1 DAE (paper section
//! 3.2, eq. 16): the constraints `Φ(x) = 0` of [`crate::model::conventional`]
//! are kept, and every RK4 stage solves the augmented system
//!
//! ```text
//! [ M_r  Cᵀ ] [ q̈ ]   [ F_r ]
//! [ C    0  ] [ λ  ] = [ γ   ]      C = Φ_x·T,  γ = −Φ_x·g̈ + Σ σ·a·θ̇²·e(θ)
//! ```
//!
//! (for a motion kept as an angle constraint `θ_r − θ_s − φ(t) = 0` the row
//! is `θ̈_r − θ̈_s = φ̈(t)`, and the torque the motion takes is `−λ`)
//!
//! (`σ = +1` for a constraint's outboard anchor, `−1` for its inboard one,
//! `a` the anchor's arm; `C·q̈ = γ` is `Φ̈ = 0`). It is solved by the Schur
//! complement on the factored reduced mass matrix: `q̈₀ = M_r⁻¹·F_r`,
//! `Y = M_r⁻¹·Cᵀ` (one solve per equation), `(C·Y)·λ = C·q̈₀ − γ`,
//! `q̈ = q̈₀ − Y·λ`; the constraint forces on the nodes are `−Φ_xᵀ·λ`.
//!
//! **Stabilization: projection after each step.** RK4 keeps `Φ̈ = 0` only to
//! its order, so positions and velocities drift off the constraint manifold.
//! After every step the coordinates are projected back by Newton iterations
//! `q ← q − Cᵀ·(C·Cᵀ)⁻¹·Φ(q)` until `max|Φ|` is below
//! [`projection_tolerance`] (1e-14 of the model's size; at most
//! [`MAX_PROJECTION_ITERATIONS`]; a residual still 1000 times above it ends
//! the run as unstable), then the velocities by
//! `q̇ ← q̇ − Cᵀ·(C·Cᵀ)⁻¹·Φ̇` (one linear step: `Φ̇` is linear in `q̇`). The
//! largest `|Φ|` seen before projection since the last output sample is the
//! history's `constraint_violation` (m). No parameter has to be tuned, unlike
//! Baumgarte's method, and the step's stability limit is the ODE's. What the
//! projection changes in the energy shows in the energy balance, which the
//! tests bound (below 1e-8 of max KE + U; measured 1e-13 to 5e-10).
//! Nothing here allocates after [`DaeWork::new`].

use crate::dynamics::{expand_state, Workspace};
use crate::error::SolverError;
use crate::model::{Anchor, Model, FIXED};

/// Newton iterations of the position projection, at most.
pub const MAX_PROJECTION_ITERATIONS: usize = 4;

/// Scratch of the augmented solve and the projection, sized once.
#[derive(Debug, Clone, Default)]
pub struct DaeWork {
    /// Equations (2 per constraint).
    pub m: usize,
    n: usize,
    /// `C = Φ_x·T`, `m × n` row-major (for the projection).
    c: Vec<f64>,
    /// The non-zero entries of `C` as (row, reduced column, value), for the
    /// per-stage solve (repeated columns add up).
    entries: Vec<(u32, u32, f64)>,
    /// `Y = M_r⁻¹·Cᵀ`, stored by columns (`m` vectors of length `n`).
    y: Vec<f64>,
    /// `C·Y` or `C·Cᵀ`, `m × m`.
    s: Vec<f64>,
    /// Right-hand side and solution of the `m × m` system.
    rhs: Vec<f64>,
    /// Lagrange multipliers of the last evaluation (N).
    pub lambda: Vec<f64>,
    /// Largest `|Φ|` (m) before projection since it was last reset.
    pub max_violation: f64,
}

impl DaeWork {
    /// Buffers for `model` (empty without constraints).
    pub fn new(model: &Model) -> DaeWork {
        let m = model.conventional.n_equations();
        let n = model.n_red();
        DaeWork {
            m,
            n,
            c: vec![0.0; m * n],
            entries: Vec::with_capacity(
                8 * model.conventional.constraints.len() + 2 * model.conventional.angles.len(),
            ),
            y: vec![0.0; m * n],
            s: vec![0.0; m * m],
            rhs: vec![0.0; m],
            lambda: vec![0.0; m],
            max_violation: 0.0,
        }
    }
}

/// Calls `f(full DOF, equation, ∂Φ_equation/∂x_DOF)` for every non-zero entry
/// of the full Jacobian `Φ_x`, node angles from `cs`.
#[inline]
pub fn for_each_jacobian_entry(
    model: &Model,
    cs: &[(f64, f64)],
    mut f: impl FnMut(usize, usize, f64),
) {
    for (k, pc) in model.conventional.constraints.iter().enumerate() {
        for (anchor, sigma) in [(&pc.a, -1.0), (&pc.b, 1.0)] {
            if let Anchor::Node { node, arm } = *anchor {
                let (c, s) = cs[node];
                let d = 3 * node;
                f(d, 2 * k, sigma);
                f(d + 1, 2 * k + 1, sigma);
                // ∂(a·e(θ))/∂θ = a·(−sin θ, cos θ)
                f(d + 2, 2 * k, -sigma * arm * s);
                f(d + 2, 2 * k + 1, sigma * arm * c);
            }
        }
    }
    let p = model.conventional.point_rows();
    for (i, ac) in model.conventional.angles.iter().enumerate() {
        f(3 * ac.rotor + 2, p + i, 1.0);
        f(3 * ac.stator + 2, p + i, -1.0);
    }
}

/// `(φ, φ̇, φ̈)` of angle constraint `i`'s motion at time `t`.
#[inline]
fn angle_motion(model: &Model, i: usize, t: f64) -> (f64, f64, f64) {
    let a = &model.actuators[model.conventional.angles[i].actuator];
    a.motion.as_ref().map_or((0.0, 0.0, 0.0), |m| m.eval(t))
}

/// `Φ(x, t)` into `out` (length `m`: metres for the point rows, radians for
/// the angle rows); returns `max |Φ|` over the point rows (m).
pub fn residual(model: &Model, t: f64, x: &[f64], cs: &[(f64, f64)], out: &mut [f64]) -> f64 {
    let p = model.conventional.point_rows();
    for (i, ac) in model.conventional.angles.iter().enumerate() {
        out[p + i] = x[3 * ac.rotor + 2] - x[3 * ac.stator + 2] - angle_motion(model, i, t).0;
    }
    let mut worst: f64 = 0.0;
    for (k, pc) in model.conventional.constraints.iter().enumerate() {
        let (ax, ay) = crate::model::conventional::anchor_point(&pc.a, x, cs);
        let (bx, by) = crate::model::conventional::anchor_point(&pc.b, x, cs);
        out[2 * k] = bx - ax;
        out[2 * k + 1] = by - ay;
        worst = worst.max((bx - ax).abs()).max((by - ay).abs());
    }
    worst
}

/// `Φ̇ = Φ_x·ẋ + Φ_t` into `out` (m/s, rad/s; node angles from `cs`).
pub fn rate(model: &Model, t: f64, xd: &[f64], cs: &[(f64, f64)], out: &mut [f64]) {
    let p = model.conventional.point_rows();
    for (i, ac) in model.conventional.angles.iter().enumerate() {
        out[p + i] = xd[3 * ac.rotor + 2] - xd[3 * ac.stator + 2] - angle_motion(model, i, t).1;
    }
    for (k, pc) in model.conventional.constraints.iter().enumerate() {
        let (ax, ay) = crate::model::conventional::anchor_velocity(&pc.a, xd, cs);
        let (bx, by) = crate::model::conventional::anchor_velocity(&pc.b, xd, cs);
        out[2 * k] = bx - ax;
        out[2 * k + 1] = by - ay;
    }
}

/// Fills `C = Φ_x·T` (reduced) from the node angles `cs`.
fn fill_c(model: &Model, cs: &[(f64, f64)], dw: &mut DaeWork) {
    let n = dw.n;
    dw.c.iter_mut().for_each(|v| *v = 0.0);
    let red = &model.reduction.full_to_red;
    let c = &mut dw.c;
    for_each_jacobian_entry(model, cs, |d, row, v| {
        let r = red[d];
        if r != FIXED {
            c[row * n + r as usize] += v;
        }
    });
}

/// Cholesky factorization and solve of the `m × m` SPD system in `s`
/// (overwritten by its factor), right-hand side `b` overwritten by the
/// solution.
fn spd_solve(s: &mut [f64], m: usize, b: &mut [f64]) -> Result<(), SolverError> {
    for j in 0..m {
        let mut d = s[j * m + j];
        for k in 0..j {
            d -= s[j * m + k] * s[j * m + k];
        }
        if !(d > 0.0) || !d.is_finite() {
            return Err(SolverError::Numerical(format!(
                "constraint equations are dependent or the state is not finite (pivot {j})"
            )));
        }
        let d = d.sqrt();
        s[j * m + j] = d;
        for i in j + 1..m {
            let mut v = s[i * m + j];
            for k in 0..j {
                v -= s[i * m + k] * s[j * m + k];
            }
            s[i * m + j] = v / d;
        }
    }
    for i in 0..m {
        let mut v = b[i];
        for k in 0..i {
            v -= s[i * m + k] * b[k];
        }
        b[i] = v / s[i * m + i];
    }
    for i in (0..m).rev() {
        let mut v = b[i];
        for k in i + 1..m {
            v -= s[k * m + i] * b[k];
        }
        b[i] = v / s[i * m + i];
    }
    Ok(())
}

/// After the mass solve (`qdd` holds `q̈₀ = M_r⁻¹·F_r`, the mass factored in
/// `ws.mass`): enforces `C·q̈ = γ` and stores `λ` in `ws.dae.lambda`, and the
/// torques of the motions kept as angle constraints (`τ = −λ`, on the rotor)
/// in `ws.motion_tau`; returns their power `Σ τ·φ̇` (W).
/// `ws.x`, `ws.xd`, `ws.cs` and `ws.gdd` must hold the stage's state at `t`.
pub fn constrain_accelerations(
    model: &Model,
    ws: &mut Workspace,
    t: f64,
    qdd: &mut [f64],
) -> Result<f64, SolverError> {
    let dw = &mut ws.dae;
    let (m, n) = (dw.m, dw.n);
    dw.entries.clear();
    {
        let red = &model.reduction.full_to_red;
        let entries = &mut dw.entries;
        for_each_jacobian_entry(model, &ws.cs, |d, row, v| {
            let r = red[d];
            if r != FIXED {
                entries.push((row as u32, r, v));
            }
        });
    }
    // angle rows: θ̈_r − θ̈_s = φ̈(t)
    let p = model.conventional.point_rows();
    for i in 0..model.conventional.angles.len() {
        dw.rhs[p + i] = -angle_motion(model, i, t).2;
    }
    // γ = Σ σ·a·θ̇²·e(θ) − Φ_x·g̈
    for (k, pc) in model.conventional.constraints.iter().enumerate() {
        let (mut gx, mut gy) = (0.0, 0.0);
        for (anchor, sigma) in [(&pc.a, -1.0), (&pc.b, 1.0)] {
            if let Anchor::Node { node, arm } = *anchor {
                let (c, s) = ws.cs[node];
                let w = ws.xd[3 * node + 2];
                let g = ws.gdd[3 * node + 2];
                gx += sigma * arm * (w * w * c + g * s);
                gy += sigma * arm * (w * w * s - g * c);
            }
        }
        dw.rhs[2 * k] = -gx;
        dw.rhs[2 * k + 1] = -gy;
    }
    // rhs = C·q̈₀ − γ; Y = M_r⁻¹·Cᵀ; S = C·Y (C sparse: a few entries a row)
    dw.y.iter_mut().for_each(|v| *v = 0.0);
    for &(i, c, v) in &dw.entries {
        dw.rhs[i as usize] += v * qdd[c as usize];
        dw.y[i as usize * n + c as usize] += v;
    }
    for i in 0..m {
        ws.mass.solve_in_place(&mut dw.y[i * n..(i + 1) * n]);
    }
    dw.s.iter_mut().for_each(|v| *v = 0.0);
    for &(i, c, v) in &dw.entries {
        for j in 0..m {
            dw.s[i as usize * m + j] += v * dw.y[j * n + c as usize];
        }
    }
    for i in 0..m {
        for j in 0..i {
            // symmetric up to rounding: use one triangle
            dw.s[j * m + i] = dw.s[i * m + j];
        }
    }
    spd_solve(&mut dw.s, m, &mut dw.rhs)?;
    for i in 0..m {
        let l = dw.rhs[i];
        dw.lambda[i] = l;
        let yi = &dw.y[i * n..(i + 1) * n];
        for (a, y) in qdd.iter_mut().zip(yi) {
            *a -= l * y;
        }
    }
    let mut power = 0.0;
    for (i, ac) in model.conventional.angles.iter().enumerate() {
        let tau = -dw.lambda[p + i];
        ws.motion_tau[ac.actuator] = tau;
        power += tau * angle_motion(model, i, t).1;
    }
    Ok(power)
}

/// Solves `(C·Cᵀ)·μ = v` (v in `dw.rhs`) and applies `z ← z − Cᵀ·μ`.
fn project_with(dw: &mut DaeWork, z: &mut [f64]) -> Result<(), SolverError> {
    let (m, n) = (dw.m, dw.n);
    for i in 0..m {
        for j in 0..=i {
            let v = dw.c[i * n..(i + 1) * n]
                .iter()
                .zip(&dw.c[j * n..(j + 1) * n])
                .map(|(a, b)| a * b)
                .sum::<f64>();
            dw.s[i * m + j] = v;
            dw.s[j * m + i] = v;
        }
    }
    spd_solve(&mut dw.s, m, &mut dw.rhs)?;
    for i in 0..m {
        let mu = dw.rhs[i];
        for (zv, c) in z.iter_mut().zip(&dw.c[i * n..(i + 1) * n]) {
            *zv -= mu * c;
        }
    }
    Ok(())
}

/// Projects `(q, q̇)` at time `t` onto the constraint manifold (see the
/// module doc); records the violation found in `ws.dae.max_violation`.
pub fn project(
    model: &Model,
    ws: &mut Workspace,
    t: f64,
    q: &mut [f64],
    qd: &mut [f64],
) -> Result<(), SolverError> {
    let tol = projection_tolerance(model);
    // every row (metres and radians) against the tolerance
    let all = |r: &[f64]| r.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    expand_state(model, ws, t, q, qd);
    let points = residual(model, t, &ws.x, &ws.cs, &mut ws.dae.rhs);
    ws.dae.max_violation = ws.dae.max_violation.max(points);
    let mut worst = all(&ws.dae.rhs);
    let mut it = 0;
    while !(worst <= tol) && it < MAX_PROJECTION_ITERATIONS {
        fill_c(model, &ws.cs, &mut ws.dae);
        project_with(&mut ws.dae, q)?;
        expand_state(model, ws, t, q, qd);
        residual(model, t, &ws.x, &ws.cs, &mut ws.dae.rhs);
        worst = all(&ws.dae.rhs);
        it += 1;
    }
    // a residual left far above rounding is a failure, not a step to keep
    if !(worst <= 1e3 * tol) {
        return Err(SolverError::Numerical(format!(
            "projection onto the constraints did not converge: |Φ| = {worst:e} m after \
             {MAX_PROJECTION_ITERATIONS} Newton iterations"
        )));
    }
    fill_c(model, &ws.cs, &mut ws.dae);
    rate(model, t, &ws.xd, &ws.cs, &mut ws.dae.rhs);
    project_with(&mut ws.dae, qd)
}

/// The projection's target `max|Φ|` (m): 1e-14 of the model's size, the
/// total link length plus the base's distance from the origin (rounding of
/// the coordinates grows with both).
pub fn projection_tolerance(model: &Model) -> f64 {
    let b = &model.scenario.base;
    1e-14 * (model.scenario.total_length() + b.x.abs() + b.y.abs())
}

/// `(Φ_xᵀ·λ)` at full DOF `d` for the multipliers of the last evaluation.
pub fn constraint_force_at(model: &Model, ws: &Workspace, d: usize) -> f64 {
    let mut v = 0.0;
    let lambda = &ws.dae.lambda;
    for_each_jacobian_entry(model, &ws.cs, |dd, row, j| {
        if dd == d {
            v += j * lambda[row];
        }
    });
    v
}
