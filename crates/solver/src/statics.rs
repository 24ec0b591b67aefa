//! Linearized and static analyses on the reduced coordinates: tangent
//! stiffness and mass matrices, the linear static solve, the nonlinear static
//! equilibrium (Newton) and the natural frequencies of the linearized system.
//! These are reference tools (tests, stability predictions), not part of the
//! time-stepping hot path, and they allocate freely.

use crate::dynamics::{element_coords, expand_state, Workspace};
use crate::element::{elastic_forces, global_mass, tangent_stiffness};
use crate::error::SolverError;
use crate::model::{Model, FIXED};
use faer::linalg::solvers::Solve;
use faer::{Mat, Par, Side};

fn scatter_mat(out: &mut Mat<f64>, dofs: &[u32; 6], m: &[[f64; 6]; 6]) {
    for a in 0..6 {
        for b in 0..6 {
            if dofs[a] != FIXED && dofs[b] != FIXED {
                out[(dofs[a] as usize, dofs[b] as usize)] += m[a][b];
            }
        }
    }
}

/// Reduced tangent stiffness `Tᵀ·K_t(x)·T` (negative Jacobian of the elastic
/// forces) at reduced coordinates `q`.
pub fn tangent_stiffness_matrix(model: &Model, q: &[f64]) -> Mat<f64> {
    let n = model.n_red();
    let mut x = vec![0.0; model.mesh.n_full()];
    model.reduction.expand(q, &mut x);
    let mut k = Mat::zeros(n, n);
    for (el, dofs) in model
        .mesh
        .elements
        .iter()
        .zip(&model.reduction.element_dofs)
    {
        let kt = tangent_stiffness(&el.props, &element_coords(el.node_i, el.node_j, &x));
        scatter_mat(&mut k, dofs, &kt);
    }
    let zero = vec![0.0; x.len()];
    for fj in &model.flexible_joints {
        // U = ½·k·|Δp|², Δp = p_b − p_a, p = r + arm·e(θ): the Hessian
        // k·JᵀJ + k·Δp·∂²Δp on [x_a, y_a, θ_a, x_b, y_b, θ_b]
        let (ta, tb) = (x[3 * fj.node_a + 2], x[3 * fj.node_b + 2]);
        let (sa, ca) = ta.sin_cos();
        let (sb, cb) = tb.sin_cos();
        let jac: [[f64; 6]; 2] = [
            [-1.0, 0.0, fj.arm_a * sa, 1.0, 0.0, -fj.arm_b * sb],
            [0.0, -1.0, -fj.arm_a * ca, 0.0, 1.0, fj.arm_b * cb],
        ];
        let ((dx, dy), _) = crate::dynamics::joint_gap(fj, &x, &zero);
        let mut h = [[0.0; 6]; 6];
        for i in 0..6 {
            for j in 0..6 {
                h[i][j] = fj.stiffness * (jac[0][i] * jac[0][j] + jac[1][i] * jac[1][j]);
            }
        }
        h[2][2] += fj.stiffness * fj.arm_a * (dx * ca + dy * sa);
        h[5][5] -= fj.stiffness * fj.arm_b * (dx * cb + dy * sb);
        let dofs: [u32; 6] = std::array::from_fn(|i| {
            let node = if i < 3 { fj.node_a } else { fj.node_b };
            model.reduction.full_to_red[3 * node + i % 3]
        });
        scatter_mat(&mut k, &dofs, &h);
    }
    k
}

/// Reduced mass matrix `Tᵀ·M(x)·T` at `q`, dense.
pub fn mass_matrix(model: &Model, q: &[f64]) -> Mat<f64> {
    let n = model.n_red();
    let mut x = vec![0.0; model.mesh.n_full()];
    model.reduction.expand(q, &mut x);
    let mut m = Mat::zeros(n, n);
    for ((el, dofs), ml) in model
        .mesh
        .elements
        .iter()
        .zip(&model.reduction.element_dofs)
        .zip(&model.local_mass)
    {
        let th = x[3 * el.node_i + 2];
        scatter_mat(&mut m, dofs, &global_mass(ml, th.cos(), th.sin()));
    }
    for body in &model.conventional.bodies {
        let th = x[3 * body.node + 2];
        let mb = body.mass_matrix(th.cos(), th.sin());
        for a in 0..3 {
            for b in 0..3 {
                let (ra, rb) = (
                    model.reduction.full_to_red[3 * body.node + a],
                    model.reduction.full_to_red[3 * body.node + b],
                );
                if ra != FIXED && rb != FIXED {
                    m[(ra as usize, rb as usize)] += mb[a][b];
                }
            }
        }
    }
    m
}

/// Reduced elastic plus external force `Tᵀ·(f_int(x) + f_ext(x, t))`.
pub fn static_residual(model: &Model, q: &[f64], t: f64) -> Vec<f64> {
    scaled_residual(model, q, t, 1.0)
}

/// `Tᵀ·(f_int(x) + λ·f_ext(x, t))`: the internal part (elements, flexible
/// joints) in full, loads and actuator torques scaled by `λ`.
fn scaled_residual(model: &Model, q: &[f64], t: f64, lambda: f64) -> Vec<f64> {
    let n = model.n_red();
    let mut ws = Workspace::new(model);
    let zero = vec![0.0; n];
    expand_state(model, &mut ws, t, q, &zero);
    let mut r = vec![0.0; n];
    for (el, dofs) in model
        .mesh
        .elements
        .iter()
        .zip(&model.reduction.element_dofs)
    {
        let mut f = [0.0; 6];
        elastic_forces(
            &el.props,
            &element_coords(el.node_i, el.node_j, &ws.x),
            &mut f,
        );
        for a in 0..6 {
            if dofs[a] != FIXED {
                r[dofs[a] as usize] += f[a];
            }
        }
    }
    let mut add = |d: usize, v: f64| {
        let rr = model.reduction.full_to_red[d];
        if rr != FIXED {
            r[rr as usize] += v;
        }
    };
    crate::dynamics::joint_forces(model, &ws.x, &ws.xd, &mut add);
    crate::dynamics::applied_forces(model, &ws.x, &ws.xd, t, |d, v| add(d, lambda * v));
    r
}

/// Statics eliminate every constraint; the conventional formulation keeps
/// its joints and pinned base as equations.
fn refuse_constrained(model: &Model, what: &str) -> Result<(), SolverError> {
    if model.constrained() {
        return Err(SolverError::Numerical(format!(
            "{what} needs every constraint eliminated; the conventional formulation \
             keeps its joints and pinned base as equations"
        )));
    }
    Ok(())
}

fn solve_dense(a: &Mat<f64>, b: &[f64]) -> Result<Vec<f64>, SolverError> {
    let llt = a
        .llt(Side::Lower)
        .map_err(|e| SolverError::Numerical(format!("stiffness not positive definite: {e:?}")))?;
    let mut x = Mat::from_fn(b.len(), 1, |i, _| b[i]);
    faer::linalg::cholesky::llt::solve::solve_in_place(
        llt.L(),
        x.as_mut(),
        Par::Seq,
        faer::dyn_stack::MemStack::new(&mut faer::dyn_stack::MemBuffer::new(
            faer::dyn_stack::StackReq::EMPTY,
        )),
    );
    Ok((0..b.len()).map(|i| x[(i, 0)]).collect())
}

/// Linear static solution: reduced coordinates `q0 + K0⁻¹·F_ext(q0, t)` with
/// the tangent stiffness at the reference configuration.
pub fn linear_static(model: &Model, t: f64) -> Result<Vec<f64>, SolverError> {
    refuse_constrained(model, "a static solution")?;
    let q0 = model.reference_q();
    let k = tangent_stiffness_matrix(model, &q0);
    let f = static_residual(model, &q0, t); // internal force is zero at q0
    let dq = solve_dense(&k, &f)?;
    // a mechanism (pinned base or unactuated hinge) has a singular stiffness
    // that Cholesky may factor with a tiny pivot: check the solution
    let n = dq.len();
    let fnorm = f.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let mut res: f64 = 0.0;
    for i in 0..n {
        let kd: f64 = (0..n).map(|j| k[(i, j)] * dq[j]).sum();
        res = res.max((kd - f[i]).abs());
    }
    if !(res <= 1e-6 * fnorm.max(f64::MIN_POSITIVE)) || dq.iter().any(|v| !v.is_finite()) {
        return Err(SolverError::Numerical(format!(
            "stiffness is singular (a mechanism: a pinned base or an unactuated joint); \
             residual {res:e} of {fnorm:e}"
        )));
    }
    Ok(q0.iter().zip(&dq).map(|(a, b)| a + b).collect())
}

/// Nonlinear static equilibrium `f_int(x) + λ·f_ext(x, t) = 0` by Newton's
/// method from the reference configuration, the load applied in
/// [`LOAD_STEPS`] equal increments of λ. Each Newton step solves with the full
/// tangent stiffness by LU (the tangent may be indefinite away from
/// equilibrium: the axial force of an overshooting predictor enters the
/// rotational terms as `−g_u·w_u`). An increment converges when the step is
/// below `tol` (coordinate units); fails after `max_iter` iterations.
pub fn nonlinear_static(
    model: &Model,
    t: f64,
    tol: f64,
    max_iter: usize,
) -> Result<Vec<f64>, SolverError> {
    refuse_constrained(model, "a static solution")?;
    let mut q = model.reference_q();
    let n = q.len();
    for inc in 1..=LOAD_STEPS {
        let lambda = inc as f64 / LOAD_STEPS as f64;
        let mut converged = false;
        for _ in 0..max_iter {
            let r = scaled_residual(model, &q, t, lambda);
            let k = tangent_stiffness_matrix(model, &q);
            let rhs = Mat::from_fn(n, 1, |i, _| r[i]);
            let dq = k.partial_piv_lu().solve(&rhs);
            let mut step = 0.0f64;
            for i in 0..n {
                let d = dq[(i, 0)];
                if !d.is_finite() {
                    return Err(SolverError::Numerical("Newton step is not finite".into()));
                }
                step = step.max(d.abs());
                q[i] += d;
            }
            if step < tol {
                converged = true;
                break;
            }
        }
        if !converged {
            return Err(SolverError::Numerical(format!(
                "Newton did not converge in {max_iter} iterations at load factor {lambda}"
            )));
        }
    }
    Ok(q)
}

/// Load increments of [`nonlinear_static`].
pub const LOAD_STEPS: usize = 4;

/// Natural angular frequencies (rad/s, ascending) of the undamped system
/// linearized at reduced coordinates `q`: `K·φ = ω²·M·φ`.
pub fn natural_frequencies(model: &Model, q: &[f64]) -> Result<Vec<f64>, SolverError> {
    refuse_constrained(model, "natural frequencies")?;
    let k = tangent_stiffness_matrix(model, q);
    let m = mass_matrix(model, q);
    let llt = m
        .llt(Side::Lower)
        .map_err(|e| SolverError::Numerical(format!("mass not positive definite: {e:?}")))?;
    let l = llt.L();
    // A = L⁻¹·K·L⁻ᵀ
    let mut x = k.clone();
    faer::linalg::triangular_solve::solve_lower_triangular_in_place(l, x.as_mut(), Par::Seq);
    let mut y = x.transpose().to_owned();
    faer::linalg::triangular_solve::solve_lower_triangular_in_place(l, y.as_mut(), Par::Seq);
    let a = Mat::from_fn(y.nrows(), y.ncols(), |i, j| 0.5 * (y[(i, j)] + y[(j, i)]));
    let ev = a
        .self_adjoint_eigenvalues(Side::Lower)
        .map_err(|e| SolverError::Numerical(format!("eigenvalues failed: {e:?}")))?;
    Ok(ev.into_iter().map(|l| l.max(0.0).sqrt()).collect())
}
