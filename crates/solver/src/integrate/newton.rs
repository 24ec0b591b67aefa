//! Modified Newton for the implicit integrators: the default iteration
//! matrix, its LU factorization, and the policy that decides when to build it
//! again.
//!
//! The unknowns are the accelerations `q̈_{n+1}`; the coordinates and
//! velocities follow from them linearly, `q = q* + c_q·q̈`, `q̇ = q̇* + c_v·q̈`.
//! A system may bring its own residual and matrix (the proposed formulation's
//! force balance, [`crate::system::Proposed`]); the default here is the
//! accelerations' form: the residual is `r(q̈) = q̈ − A(q, q̇, t)`, `A` the
//! system's accelerations (`M_r⁻¹·F_r`, constraints included), and the
//! iteration matrix
//!
//! ```text
//! J = I − c_q·∂A/∂q − c_v·∂A/∂q̇
//! ```
//!
//! which is `M_r⁻¹·(β'·M + γ'·C_t + K_t)/β'` in the notation of Arnold &
//! Brüls (`β' = 1/c_q`, `γ' = c_v/c_q`, `K_t` and `C_t` the tangent stiffness
//! and damping, here with the derivative of `M(q)` along `q̈`). It is built by
//! forward differences, one evaluation of `A` per column along the direction
//! the Newton correction moves the state, `(c_q, c_v)·e_j`, so every term of
//! the model (elements, joints, loads, actuators, constraints) is in it and no
//! separate linearization can disagree with the residual. `A`'s Jacobian is
//! dense (`M_r⁻¹` couples every coordinate), so `J` is factored by a dense LU
//! with partial pivoting ([`DenseLu`]).
//!
//! The factorization is reused across iterations and steps while the
//! iteration contracts fast ([`Policy`]), and built again when it slows.

use crate::error::SolverError;
use crate::system::{Aux, SecondOrderSystem};

/// Dense LU with partial pivoting of an `n × n` matrix, row-major, factored
/// in place; no allocation after [`DenseLu::new`].
#[derive(Clone, Debug)]
pub struct DenseLu {
    n: usize,
    a: Vec<f64>,
    perm: Vec<usize>,
}

impl DenseLu {
    /// Storage for `n × n`.
    pub fn new(n: usize) -> DenseLu {
        DenseLu {
            n,
            a: vec![0.0; n * n],
            perm: (0..n).collect(),
        }
    }

    /// Order of the matrix.
    pub fn n(&self) -> usize {
        self.n
    }

    /// Entry (i, j) for writing before [`DenseLu::factor`].
    #[inline]
    pub fn at(&mut self, i: usize, j: usize) -> &mut f64 {
        &mut self.a[i * self.n + j]
    }

    /// Factors `P·A = L·U` in place. A zero or non-finite pivot is an error
    /// naming the column (a singular iteration matrix).
    pub fn factor(&mut self) -> Result<(), SolverError> {
        let n = self.n;
        let a = &mut self.a;
        for (i, p) in self.perm.iter_mut().enumerate() {
            *p = i;
        }
        for k in 0..n {
            let (mut piv, mut best) = (k, a[k * n + k].abs());
            for i in k + 1..n {
                let v = a[i * n + k].abs();
                if v > best {
                    (piv, best) = (i, v);
                }
            }
            if !(best > 0.0) || !best.is_finite() {
                return Err(SolverError::Numerical(format!(
                    "singular iteration matrix (column {k})"
                )));
            }
            if piv != k {
                for j in 0..n {
                    a.swap(k * n + j, piv * n + j);
                }
                self.perm.swap(k, piv);
            }
            let d = 1.0 / a[k * n + k];
            for i in k + 1..n {
                let l = a[i * n + k] * d;
                a[i * n + k] = l;
                if l != 0.0 {
                    for j in k + 1..n {
                        a[i * n + j] -= l * a[k * n + j];
                    }
                }
            }
        }
        Ok(())
    }

    /// Solves `A·x = b` with the factor: `b` in `x` on entry, `tmp` scratch
    /// of length n.
    pub fn solve(&self, x: &mut [f64], tmp: &mut [f64]) {
        let (n, a) = (self.n, &self.a);
        for i in 0..n {
            let mut v = x[self.perm[i]];
            for j in 0..i {
                v -= a[i * n + j] * tmp[j];
            }
            tmp[i] = v;
        }
        for i in (0..n).rev() {
            let mut v = tmp[i];
            for j in i + 1..n {
                v -= a[i * n + j] * x[j];
            }
            x[i] = v / a[i * n + i];
        }
    }
}

/// Relative size of a finite-difference increment of a coordinate, times its
/// [`SecondOrderSystem::scale`].
pub const FD_INCREMENT: f64 = 1e-7;

/// Scratch of [`iteration_matrix`]: the perturbed state and its accelerations.
#[derive(Clone, Debug)]
pub struct FdScratch {
    q: Vec<f64>,
    qd: Vec<f64>,
    a: Vec<f64>,
}

impl FdScratch {
    /// Buffers for `n` coordinates.
    pub fn new(n: usize) -> FdScratch {
        FdScratch {
            q: vec![0.0; n],
            qd: vec![0.0; n],
            a: vec![0.0; n],
        }
    }
}

/// Builds `J = I − c_q·∂A/∂q − c_v·∂A/∂q̇` at `(t, q, q̇)` into `lu` (not yet
/// factored) by forward differences; `a0 = A(t, q, q̇)`. Returns the number of
/// evaluations of `A`.
#[allow(clippy::too_many_arguments)]
pub fn iteration_matrix<S: SecondOrderSystem>(
    sys: &mut S,
    t: f64,
    q: &[f64],
    qd: &[f64],
    aux: &Aux,
    a0: &[f64],
    (c_q, c_v): (f64, f64),
    lu: &mut DenseLu,
    fd: &mut FdScratch,
) -> Result<u64, SolverError> {
    let n = q.len();
    fd.q.copy_from_slice(q);
    fd.qd.copy_from_slice(qd);
    for j in 0..n {
        // a step ε in q̈_j moves q_j by c_q·ε and q̇_j by c_v·ε
        let dq = FD_INCREMENT * sys.scale(j).max(q[j].abs());
        let eps = dq / c_q;
        fd.q[j] = q[j] + c_q * eps;
        fd.qd[j] = qd[j] + c_v * eps;
        sys.accelerations(t, &fd.q, &fd.qd, aux, &mut fd.a)?;
        fd.q[j] = q[j];
        fd.qd[j] = qd[j];
        for i in 0..n {
            let d = (fd.a[i] - a0[i]) / eps;
            *lu.at(i, j) = if i == j { 1.0 - d } else { -d };
        }
    }
    Ok(n as u64)
}

/// When the iteration has converged, when it has failed, and when to build
/// the iteration matrix again.
///
/// With `‖Δ_k‖ = max_i |Δq̈_i|/scale_i ÷ max_j |q̈_j|/scale_j`, the
/// correction of the accelerations relative to them (a fixed error in the
/// accelerations perturbs the motion like a force of that relative size,
/// whatever the step), and the contraction `θ = ‖Δ_k‖/‖Δ_{k−1}‖`, the error left after iteration
/// k is about `θ/(1 − θ)·‖Δ_k‖` (a linearly converging iteration); the step
/// has converged when that is below the tolerance (the first iteration, which
/// has no θ, when `‖Δ_0‖` is), or when `‖Δ_k‖` is at the rounding of the
/// coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Policy {
    /// Iterations allowed per attempt at a step.
    pub max_iterations: usize,
    /// The error left in the accelerations, relative to them.
    pub tolerance: f64,
    /// A contraction above this abandons the attempt (the matrix is too stale
    /// or the step too large).
    pub diverging: f64,
    /// A step whose contraction was above this builds a new matrix before
    /// the next step.
    pub slow: f64,
}

/// Corrections below this (relative to the scale) are at the rounding of the
/// coordinates.
pub const ROUNDING: f64 = 4.0 * f64::EPSILON;

impl Policy {
    /// The policy for a tolerance and an iteration limit.
    pub fn new(tolerance: f64, max_iterations: usize) -> Policy {
        Policy {
            max_iterations,
            tolerance,
            diverging: 0.9,
            slow: 0.2,
        }
    }

    /// Whether iteration `k` with correction `norm` after `previous` (the
    /// last correction, ∞ at k = 0) has converged.
    pub fn converged(&self, norm: f64, previous: f64) -> bool {
        if norm <= ROUNDING {
            return true;
        }
        if previous.is_infinite() {
            return norm <= self.tolerance;
        }
        let theta = norm / previous;
        theta < 1.0 && theta / (1.0 - theta) * norm <= self.tolerance
    }
}
