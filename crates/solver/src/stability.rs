//! Linear stability of fixed-step RK4 on a model (the basis of the paper's
//! Table III): the reduced first-order system `ẏ = f(y, t)`, `y = (q, q̇)`, is
//! linearized at its initial state, the eigenvalues `λ` of the Jacobian are
//! computed (faer), and for each `λ` the largest step `h` with
//! `|R(h·λ)| ≤ 1` is found, `R(z) = 1 + z + z²/2 + z³/6 + z⁴/24` being RK4's
//! stability polynomial. The smallest of those steps is the prediction.
//!
//! The Jacobian is taken by central differences of the same right-hand side
//! the integrator uses ([`crate::dynamics::accelerations`]), so it includes
//! every term of the model (mass, elastic and damping forces, the reduction)
//! and no separately derived linearization can disagree with the simulation.

use crate::dynamics::{accelerations, Workspace};
use crate::error::SolverError;
use crate::model::Model;
use faer::Mat;

/// Largest model (reduced coordinates `n`) whose RK4 stability limit is
/// predicted: the prediction takes a dense `2n × 2n` Jacobian (2n right-hand
/// side evaluations) and all its eigenvalues (faer's dense nonsymmetric
/// solver, O((2n)³)), which is about 1 s at this size. Measured (`sweep
/// check` of one clamped link, Xeon @ 2.60 GHz): 0.10 s and 8 MB at 150
/// coordinates, 0.27 s / 14 MB at 300, 0.54 s / 21 MB at 450, 0.97 s /
/// 32 MB at 600; before this limit, 158 s at 3 000 and a failed 28.8 GB
/// allocation (a panic) at 30 000. Larger models are refused with
/// [`SolverError::TooLargeForDense`] (`sweep check` then prints "no
/// stability prediction: skipped: …").
pub const MAX_DENSE_COORDINATES: usize = 600;

/// `|R(z)|` for RK4, `z = x + i·y`.
pub fn rk4_amplification(x: f64, y: f64) -> f64 {
    // R(z) = 1 + z + z²/2 + z³/6 + z⁴/24, by Horner in complex arithmetic
    let coef = [1.0 / 24.0, 1.0 / 6.0, 0.5, 1.0, 1.0];
    let (mut re, mut im) = (0.0f64, 0.0f64);
    for c in coef {
        let (r2, i2) = (re * x - im * y, re * y + im * x);
        re = r2 + c;
        im = i2;
    }
    re.hypot(im)
}

/// Largest `h ≥ 0` with `|R(h·λ)| ≤ 1` for all smaller steps, for the
/// eigenvalue `λ = re + i·im`. `f64::INFINITY` for `λ = 0`; `0` when the
/// ray leaves the stability region at once (`Re λ > 0`).
pub fn rk4_step_limit(re: f64, im: f64) -> f64 {
    let mag = re.hypot(im);
    if mag == 0.0 {
        return f64::INFINITY;
    }
    let (dx, dy) = (re / mag, im / mag);
    // scan s = |z| outwards; RK4's region lies within |z| < 3
    let ds = 1e-3;
    let mut s_prev = 0.0;
    let mut s = ds;
    while s <= 4.0 {
        if rk4_amplification(s * dx, s * dy) > 1.0 {
            let (mut lo, mut hi) = (s_prev, s);
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                if rk4_amplification(mid * dx, mid * dy) > 1.0 {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            return lo / mag;
        }
        s_prev = s;
        s += ds;
    }
    4.0 / mag
}

/// Result of [`predict`].
#[derive(Clone, Debug, PartialEq)]
pub struct Prediction {
    /// Predicted largest stable step (s).
    pub dt: f64,
    /// The eigenvalue that limits it (1/s), real and imaginary parts.
    pub limiting_eigenvalue: (f64, f64),
    /// Largest |λ| (1/s).
    pub spectral_radius: f64,
    /// Number of eigenvalues with a real part above `1e-6·|λ|` (a physically
    /// unstable linearization; 0 for every model of the paper).
    pub unstable_eigenvalues: usize,
}

/// Jacobian `∂f/∂y` (2n × 2n) of the reduced first-order system at the
/// model's initial state and `t = 0`, by central differences.
/// Refused above [`MAX_DENSE_COORDINATES`] (the matrix alone is
/// `32·n²` bytes).
pub fn jacobian(model: &Model) -> Result<Mat<f64>, SolverError> {
    let n = model.n_red();
    if n > MAX_DENSE_COORDINATES {
        return Err(SolverError::TooLargeForDense {
            coordinates: n,
            max: MAX_DENSE_COORDINATES,
        });
    }
    let (q0, v0) = model.initial_state();
    let mut ws = Workspace::new(model);
    let length = model.scenario.total_length();
    let mut jac = Mat::zeros(2 * n, 2 * n);
    let (mut ap, mut am) = (vec![0.0; n], vec![0.0; n]);
    for c in 0..2 * n {
        let (mut q, mut v) = (q0.clone(), v0.clone());
        let h;
        if c < n {
            let d = model.reduction.red_to_full[c];
            h = 1e-7 * if d % 3 == 2 { 1.0 } else { length };
            q[c] = q0[c] + h;
            accelerations(model, &mut ws, 0.0, &q, &v, &mut ap)?;
            q[c] = q0[c] - h;
            accelerations(model, &mut ws, 0.0, &q, &v, &mut am)?;
            // ∂q̇/∂q = 0
        } else {
            h = 1e-4;
            v[c - n] = v0[c - n] + h;
            accelerations(model, &mut ws, 0.0, &q, &v, &mut ap)?;
            v[c - n] = v0[c - n] - h;
            accelerations(model, &mut ws, 0.0, &q, &v, &mut am)?;
            jac[(c - n, c)] = 1.0; // ∂q̇/∂q̇ = I
        }
        for r in 0..n {
            jac[(n + r, c)] = (ap[r] - am[r]) / (2.0 * h);
        }
    }
    Ok(jac)
}

/// Predicts the largest stable RK4 step of `model` (see the module doc);
/// refused ([`SolverError::TooLargeForDense`]) for models of more than
/// [`MAX_DENSE_COORDINATES`] reduced coordinates.
pub fn predict(model: &Model) -> Result<Prediction, SolverError> {
    let jac = jacobian(model)?;
    let ev = jac
        .eigenvalues()
        .map_err(|e| SolverError::Numerical(format!("eigenvalues failed: {e:?}")))?;
    let radius = ev.iter().map(|z| z.re.hypot(z.im)).fold(0.0, f64::max);
    let mut best = (f64::INFINITY, (0.0, 0.0));
    let mut unstable = 0;
    for z in &ev {
        let mag = z.re.hypot(z.im);
        if mag <= 1e-9 * radius {
            continue; // rigid-body modes
        }
        let mut re = z.re;
        if re > 0.0 {
            if re > 1e-6 * mag {
                unstable += 1;
                continue;
            }
            re = 0.0; // an undamped mode, up to differencing noise
        }
        let h = rk4_step_limit(re, z.im);
        if h < best.0 {
            best = (h, (z.re, z.im));
        }
    }
    Ok(Prediction {
        dt: best.0,
        limiting_eigenvalue: best.1,
        spectral_radius: radius,
        unstable_eigenvalues: unstable,
    })
}
