//! The generalized-α method (Chung & Hulbert 1993) in the form of Arnold &
//! Brüls (2007) for `M(q)·q̈ = F(q, q̇, t)`:
//!
//! ```text
//! q_{n+1} = q_n + h·q̇_n + h²·(½ − β)·a_n + h²·β·a_{n+1}
//! q̇_{n+1} = q̇_n + h·(1 − γ)·a_n + h·γ·a_{n+1}
//! (1 − α_m)·a_{n+1} + α_m·a_n = (1 − α_f)·q̈_{n+1} + α_f·q̈_n
//! M(q_{n+1})·q̈_{n+1} = F(q_{n+1}, q̇_{n+1}, t_{n+1})
//! ```
//!
//! with `α_m = (2ρ∞ − 1)/(ρ∞ + 1)`, `α_f = ρ∞/(ρ∞ + 1)`,
//! `γ = ½ + α_f − α_m`, `β = ¼·(γ + ½)²`: second order for every ρ∞ in
//! [0, 1], unconditionally stable on linear systems, and the spectral radius
//! of a step tends to ρ∞ as `ω·h → ∞` (ρ∞ = 1 is the trapezoidal rule,
//! no numerical damping). `a` is an acceleration-like variable that
//! starts as `q̈_0`. The equation of motion at `t_{n+1}` is solved for
//! `q̈_{n+1}` by modified Newton ([`super::newton`]).
//!
//! The auxiliary states (work integrals, eq. (15)'s rigid system) are
//! integrated by the midpoint rule, `y_{n+1} = y_n + h·g(t_n + h/2, q̄, q̇̄, ȳ)`
//! at the means of the step's end states (ȳ from the trapezoidal rule), one
//! evaluation per step after Newton has converged, also second order. For a
//! linear system the work of a force is then its mean times the step's
//! displacement `h·q̇̄`, and the damping's work `h·q̇̄ᵀ·C·q̇̄`: with ρ∞ = 1,
//! which conserves energy exactly on linear systems, the energy balance then
//! closes to rounding, so its residual (`numerical_dissipation`) is what the
//! method itself removes. (The trapezoidal rule on the powers would add
//! `h/4·Δq̇ᵀ·C·Δq̇` per step, which makes the residual negative on stiff
//! damped modes.)

use super::newton::{iteration_matrix, DenseLu, FdScratch, Policy, ROUNDING};
use super::{jump_tolerance, Integrator, State, Stats};
use crate::error::SolverError;
use crate::system::{Aux, SecondOrderSystem, N_AUX};

/// The method's coefficients for one spectral radius.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Coefficients {
    /// Spectral radius at infinite frequency, ρ∞ ∈ [0, 1].
    pub rho_inf: f64,
    /// α_m.
    pub alpha_m: f64,
    /// α_f.
    pub alpha_f: f64,
    /// γ.
    pub gamma: f64,
    /// β.
    pub beta: f64,
}

impl Coefficients {
    /// Chung & Hulbert's optimal coefficients for ρ∞.
    pub fn new(rho_inf: f64) -> Coefficients {
        let alpha_m = (2.0 * rho_inf - 1.0) / (rho_inf + 1.0);
        let alpha_f = rho_inf / (rho_inf + 1.0);
        let gamma = 0.5 + alpha_f - alpha_m;
        Coefficients {
            rho_inf,
            alpha_m,
            alpha_f,
            gamma,
            beta: 0.25 * (gamma + 0.5) * (gamma + 0.5),
        }
    }

    /// `(c_q, c_v) = (∂q_{n+1}/∂q̈_{n+1}, ∂q̇_{n+1}/∂q̈_{n+1})` for step `h`.
    pub fn sensitivities(&self, h: f64) -> (f64, f64) {
        let r = (1.0 - self.alpha_f) / (1.0 - self.alpha_m);
        (h * h * self.beta * r, h * self.gamma * r)
    }
}

/// Generalized-α: coefficients, Newton policy, and the method's own state
/// (`q̈_n`, `a_n`) and buffers, allocated once.
#[derive(Clone, Debug)]
pub struct GeneralizedAlpha {
    coef: Coefficients,
    policy: Policy,
    /// `q̈_n`.
    qdd: Vec<f64>,
    /// `q̈_n − q̈_{n−1}`, the predictor's slope over the last step.
    qdd_slope: Vec<f64>,
    /// The last step `h_{n−1}`; NaN after a start (no slope yet).
    h_prev: f64,
    /// `a_n`.
    acc: Vec<f64>,
    /// The unknown `q̈_{n+1}`.
    x: Vec<f64>,
    /// `A(q, q̇, t)` at the current iterate.
    eval: Vec<f64>,
    /// Residual, then the correction.
    r: Vec<f64>,
    tmp: Vec<f64>,
    q0: Vec<f64>,
    qd0: Vec<f64>,
    /// Aux rates at `t_n` (the trapezoidal estimate during Newton).
    rate0: Aux,
    lu: DenseLu,
    fd: FdScratch,
    /// The step `h` the factored matrix was built for; NaN when none is.
    matrix_h: f64,
    /// Build the matrix before the next iteration.
    refresh: bool,
    /// Times where the forcing jumps (see [`crate::model::Model::jumps`]) and
    /// the first not yet passed.
    jumps: Vec<f64>,
    next_jump: usize,
    /// Build the matrix before the next step (this one contracted slowly).
    refresh_next: bool,
    /// Build the exact matrix (not the system's cheaper approximation).
    exact: bool,
    /// Whether the factored matrix is the system's own.
    own_matrix: bool,
    stats: Stats,
}

/// Halvings of a step whose Newton iteration fails, at most.
pub const MAX_SPLITS: u32 = 4;

/// How one attempt at a step ended.
enum Attempt {
    Converged,
    Failed(Failure),
}

/// Why an attempt failed; made into text only when the step fails for good
/// (an attempt that fails and is retried allocates nothing).
enum Failure {
    Evaluation(SolverError),
    NonFinite,
    NotContracting { norm: f64, previous: f64 },
    Iterations(usize),
}

impl std::fmt::Display for Failure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Failure::Evaluation(e) => write!(f, "{e}"),
            Failure::NonFinite => write!(f, "non-finite Newton correction"),
            Failure::NotContracting { norm, previous } => write!(
                f,
                "Newton corrections stopped contracting (relative correction {norm:.3e} after {previous:.3e})"
            ),
            Failure::Iterations(n) => write!(f, "no convergence in {n} Newton iterations"),
        }
    }
}

impl GeneralizedAlpha {
    /// The method for `n` coordinates, spectral radius `rho_inf` and Newton
    /// policy `policy`.
    pub fn new(n: usize, rho_inf: f64, policy: Policy) -> GeneralizedAlpha {
        let z = || vec![0.0; n];
        GeneralizedAlpha {
            coef: Coefficients::new(rho_inf),
            policy,
            qdd: z(),
            qdd_slope: z(),
            h_prev: f64::NAN,
            acc: z(),
            x: z(),
            eval: z(),
            r: z(),
            tmp: z(),
            q0: z(),
            qd0: z(),
            rate0: [0.0; N_AUX],
            lu: DenseLu::new(n),
            fd: FdScratch::new(n),
            matrix_h: f64::NAN,
            refresh: true,
            jumps: Vec::new(),
            next_jump: 0,
            refresh_next: false,
            exact: false,
            own_matrix: false,
            stats: Stats::default(),
        }
    }

    /// The method that also ends a step at each of `jumps` (s, increasing),
    /// where the forcing is discontinuous, and restarts from there.
    pub fn with_jumps(mut self, jumps: Vec<f64>) -> GeneralizedAlpha {
        self.jumps = jumps;
        self
    }

    /// The coefficients.
    pub fn coefficients(&self) -> Coefficients {
        self.coef
    }

    /// `a_{n+1}` from `q̈_{n+1}` = `x` (component `i`).
    #[inline]
    fn next_acc(&self, i: usize, x: f64) -> f64 {
        let c = &self.coef;
        (c.alpha_f * self.qdd[i] - c.alpha_m * self.acc[i] + (1.0 - c.alpha_f) * x)
            / (1.0 - c.alpha_m)
    }

    /// One attempt at the step from `(q0, qd0)`: the predictor extrapolates
    /// `q̈` linearly from the last two steps, `q̈_{n+1} = q̈_n + h/h_{n−1}·(q̈_n
    /// − q̈_{n−1})` (`q̈_n` after a start), then modified Newton. The iterate is left in `s.q`, `s.qd`, `self.x`.
    fn attempt<S: SecondOrderSystem>(
        &mut self,
        sys: &mut S,
        s: &mut State,
        t1: f64,
        h: f64,
    ) -> Attempt {
        let n = self.x.len();
        let c = self.coef;
        let (c_q, c_v) = c.sensitivities(h);
        let ratio = if self.h_prev.is_nan() {
            0.0
        } else {
            h / self.h_prev
        };
        for i in 0..n {
            let x = self.qdd[i] + ratio * self.qdd_slope[i];
            self.x[i] = x;
            let a1 = self.next_acc(i, x);
            s.q[i] =
                self.q0[i] + h * self.qd0[i] + h * h * ((0.5 - c.beta) * self.acc[i] + c.beta * a1);
            s.qd[i] = self.qd0[i] + h * ((1.0 - c.gamma) * self.acc[i] + c.gamma * a1);
        }
        let aux0 = s.aux;
        let mut rate = self.rate0;
        let mut previous = f64::INFINITY;
        for _ in 0..self.policy.max_iterations {
            for i in 0..N_AUX {
                s.aux[i] = aux0[i] + 0.5 * h * (self.rate0[i] + rate[i]);
            }
            rate = match sys.residual(t1, &s.q, &s.qd, &s.aux, &self.x, &mut self.r) {
                Ok(r) => r,
                Err(e) => return Attempt::Failed(Failure::Evaluation(e)),
            };
            self.stats.evaluations += 1;
            // a matrix built for h serves h within rounding (NaN: none built)
            if self.refresh || !((self.matrix_h - h).abs() <= 1e-9 * h) {
                if let Err(e) = self.build_matrix(sys, t1, s, h) {
                    return Attempt::Failed(Failure::Evaluation(e));
                }
            }
            if self.own_matrix {
                sys.solve_iteration(&mut self.r);
            } else {
                self.lu.solve(&mut self.r, &mut self.tmp);
            }
            self.stats.newton_iterations += 1;
            // the correction relative to the accelerations, each coordinate
            // by its scale: |Δq̈_i|/scale_i over max_j |q̈_j|/scale_j
            let (mut dmax, mut amax) = (0.0f64, f64::MIN_POSITIVE);
            for i in 0..n {
                let d = self.r[i];
                self.x[i] += d;
                s.q[i] += c_q * d;
                s.qd[i] += c_v * d;
                let sc = sys.scale(i);
                dmax = dmax.max(d.abs() / sc);
                amax = amax.max(self.x[i].abs() / sc);
            }
            let norm = dmax / amax;
            // a correction that moves no coordinate beyond its rounding
            // cannot be improved on (accelerations that are a small
            // difference of large forces have a rounding floor of their own)
            let at_rounding = c_q.max(h * c_v) * dmax <= ROUNDING;
            for i in 0..N_AUX {
                s.aux[i] = aux0[i] + 0.5 * h * (self.rate0[i] + rate[i]);
            }
            if !norm.is_finite() {
                return Attempt::Failed(Failure::NonFinite);
            }
            if at_rounding || self.policy.converged(norm, previous) {
                self.rate0 = rate;
                return Attempt::Converged;
            }
            let theta = norm / previous;
            if theta > self.policy.diverging {
                return Attempt::Failed(Failure::NotContracting { norm, previous });
            }
            if theta > self.policy.slow {
                self.refresh_next = true;
            }
            previous = norm;
        }
        Attempt::Failed(Failure::Iterations(self.policy.max_iterations))
    }

    /// One step `h` from `s`: attempts with the current matrix, a new one and
    /// the exact one; when all fail, two steps of `h/2` (at most
    /// [`MAX_SPLITS`] halvings), which a load that jumps at the start of a
    /// large step may need; then the step has not converged. With `left`
    /// the forces at the step's end are their limits from the left (the step
    /// ends at a jump).
    fn advance<S: SecondOrderSystem>(
        &mut self,
        sys: &mut S,
        s: &mut State,
        h: f64,
        splits: u32,
        left: bool,
    ) -> Result<(), SolverError> {
        let t1 = s.t + h;
        let t_eval = if left {
            t1 - 4.0 * f64::EPSILON * t1.abs()
        } else {
            t1
        };
        self.q0.copy_from_slice(&s.q);
        self.qd0.copy_from_slice(&s.qd);
        let aux0 = s.aux;
        let rate0 = self.rate0;
        let built = self.stats.factorizations;
        let mut outcome = self.attempt(sys, s, t_eval, h);
        // a matrix that failed this step would fail the next one too
        if !matches!(outcome, Attempt::Converged) {
            self.refresh_next = true;
        }
        // a failure with an old matrix: once more with a new one; then with
        // the exact matrix rather than the system's approximation
        for exact in [false, true] {
            if matches!(outcome, Attempt::Converged) {
                break;
            }
            if !exact && self.stats.factorizations != built {
                continue;
            }
            s.aux = aux0;
            self.rate0 = rate0;
            self.refresh = true;
            self.exact = exact;
            outcome = self.attempt(sys, s, t_eval, h);
        }
        if let Attempt::Failed(failure) = outcome {
            if splits == MAX_SPLITS {
                let detail = failure.to_string();
                return Err(SolverError::NotConverged { t: t1, detail });
            }
            s.q.copy_from_slice(&self.q0);
            s.qd.copy_from_slice(&self.qd0);
            s.aux = aux0;
            self.rate0 = rate0;
            self.refresh = true;
            self.stats.split_steps += 1;
            self.advance(sys, s, 0.5 * h, splits + 1, false)?;
            return self.advance(sys, s, 0.5 * h, splits + 1, left);
        }
        self.midpoint_aux(sys, s, &aux0, s.t + 0.5 * h, h)?;
        for i in 0..self.x.len() {
            let x = self.x[i];
            self.acc[i] = self.next_acc(i, x);
            self.qdd_slope[i] = x - self.qdd[i];
            self.qdd[i] = x;
        }
        self.h_prev = h;
        if std::mem::take(&mut self.refresh_next) {
            self.refresh = true;
        }
        s.t = t1;
        Ok(())
    }

    /// `s.aux = aux0 + h·g` at the step's mean state (`q0`, `qd0` and the
    /// end state in `s`, the accelerations `q̈_n` and `q̈_{n+1}` in `qdd` and
    /// `x`; `s.aux` holds the trapezoidal estimate on entry).
    fn midpoint_aux<S: SecondOrderSystem>(
        &mut self,
        sys: &mut S,
        s: &mut State,
        aux0: &Aux,
        t_mid: f64,
        h: f64,
    ) -> Result<(), SolverError> {
        for i in 0..self.x.len() {
            self.qd0[i] = (s.q[i] - self.q0[i]) / h;
            self.q0[i] = 0.5 * (self.q0[i] + s.q[i]);
            self.r[i] = 0.5 * (self.qdd[i] + self.x[i]);
        }
        let mut mid = [0.0; N_AUX];
        for i in 0..N_AUX {
            mid[i] = 0.5 * (aux0[i] + s.aux[i]);
        }
        let (q, v, x) = (&self.q0, &self.qd0, &self.r);
        let g = sys.residual(t_mid, q, v, &mid, x, &mut self.eval)?;
        self.stats.evaluations += 1;
        for i in 0..N_AUX {
            s.aux[i] = aux0[i] + h * g[i];
        }
        Ok(())
    }

    /// Builds and factors the iteration matrix at the current iterate
    /// (`self.r` holds the residual there): the system's own, or else the
    /// accelerations' form by differences (the residual is then `A − x`).
    fn build_matrix<S: SecondOrderSystem>(
        &mut self,
        sys: &mut S,
        t1: f64,
        s: &State,
        h: f64,
    ) -> Result<(), SolverError> {
        let cs = self.coef.sensitivities(h);
        let exact = std::mem::take(&mut self.exact);
        match sys.iteration_matrix(t1, &s.q, &s.qd, &s.aux, &self.x, cs, exact) {
            Some(evaluations) => {
                self.stats.evaluations += evaluations?;
                self.own_matrix = true;
            }
            None => {
                for i in 0..self.x.len() {
                    self.eval[i] = self.r[i] + self.x[i];
                }
                let (lu, fd) = (&mut self.lu, &mut self.fd);
                self.stats.evaluations +=
                    iteration_matrix(sys, t1, &s.q, &s.qd, &s.aux, &self.eval, cs, lu, fd)?;
                self.lu.factor()?;
                self.own_matrix = false;
            }
        }
        self.stats.factorizations += 1;
        self.matrix_h = h;
        self.refresh = false;
        Ok(())
    }
}

impl Integrator for GeneralizedAlpha {
    fn start<S: SecondOrderSystem>(&mut self, sys: &mut S, s: &State) -> Result<(), SolverError> {
        self.rate0 = sys.accelerations(s.t, &s.q, &s.qd, &s.aux, &mut self.qdd)?;
        self.acc.copy_from_slice(&self.qdd);
        self.h_prev = f64::NAN;
        self.stats.evaluations += 1;
        self.refresh = true;
        Ok(())
    }

    fn step<S: SecondOrderSystem>(
        &mut self,
        sys: &mut S,
        s: &mut State,
        h: f64,
    ) -> Result<(), SolverError> {
        // end a part of the step at each jump of the forcing inside it (or at
        // its end), and start the next part from the accelerations after it
        let (t0, t1) = (s.t, s.t + h);
        let close = jump_tolerance(t1, h);
        while self
            .jumps
            .get(self.next_jump)
            .is_some_and(|&tb| tb <= t0 + close)
        {
            self.next_jump += 1;
        }
        let mut t = t0;
        loop {
            match self.jumps.get(self.next_jump).copied() {
                Some(tb) if tb < t1 + close => {
                    self.advance(sys, s, tb - t, 0, true)?;
                    s.t = tb;
                    sys.jump(tb, &s.q, &s.qd, &mut s.aux);
                    self.start(sys, s)?;
                    self.next_jump += 1;
                    t = tb;
                    if tb >= t1 - close {
                        break;
                    }
                }
                _ => {
                    // the whole step when no jump cut it (t1 − t0 may differ
                    // from h in its last bit)
                    let rest = if t == t0 { h } else { t1 - t };
                    self.advance(sys, s, rest, 0, false)?;
                    break;
                }
            }
        }
        self.stats.steps += 1;
        Ok(())
    }

    fn stats(&self) -> Stats {
        self.stats
    }
}
