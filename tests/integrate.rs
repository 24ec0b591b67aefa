//! The integrators on toy systems, through the same trait the models
//! implement: measured orders of convergence against analytic solutions,
//! generalized-α's spectral radius at large ω·h, its energy balance, and the
//! dense LU of the iteration matrix.

use crate::common::Rng;
use flexlink_solver::integrate::generalized_alpha::Coefficients;
use flexlink_solver::integrate::newton::{DenseLu, Policy};
use flexlink_solver::integrate::{GeneralizedAlpha, Integrator, Rk4, State};
use flexlink_solver::system::{Aux, SecondOrderSystem, DISSIPATED, EXTERNAL_WORK, N_AUX};
use flexlink_solver::SolverError;

/// `q̈ = f − K·q − C·q̇` with unit mass, `C = a·I + b·K`; the aux rates are
/// the external power `fᵀ·q̇` and the dissipated power `q̇ᵀ·C·q̇`.
struct Linear {
    k: Vec<Vec<f64>>,
    c: Vec<Vec<f64>>,
    f: Vec<f64>,
}

impl Linear {
    /// One oscillator of angular frequency ω and damping ratio ζ.
    fn oscillator(omega: f64, zeta: f64) -> Linear {
        Linear {
            k: vec![vec![omega * omega]],
            c: vec![vec![2.0 * zeta * omega]],
            f: vec![0.0],
        }
    }

    /// A chain of three unit masses and springs, fixed at one end, with
    /// Rayleigh damping and a constant force on the last mass.
    fn chain(stiffness: f64, a: f64, b: f64) -> Linear {
        let k = vec![
            vec![2.0 * stiffness, -stiffness, 0.0],
            vec![-stiffness, 2.0 * stiffness, -stiffness],
            vec![0.0, -stiffness, stiffness],
        ];
        let c = (0..3)
            .map(|i| {
                (0..3)
                    .map(|j| b * k[i][j] + if i == j { a } else { 0.0 })
                    .collect()
            })
            .collect();
        Linear {
            k,
            c,
            f: vec![0.0, 0.0, 1.0],
        }
    }

    fn energy(&self, q: &[f64], qd: &[f64]) -> f64 {
        let n = q.len();
        let mut e = 0.0;
        for i in 0..n {
            e += 0.5 * qd[i] * qd[i];
            for j in 0..n {
                e += 0.5 * q[i] * self.k[i][j] * q[j];
            }
        }
        e
    }
}

impl SecondOrderSystem for Linear {
    fn dofs(&self) -> usize {
        self.f.len()
    }

    fn accelerations(
        &mut self,
        _t: f64,
        q: &[f64],
        qd: &[f64],
        _aux: &Aux,
        qdd: &mut [f64],
    ) -> Result<Aux, SolverError> {
        let mut rates = [0.0; N_AUX];
        for i in 0..q.len() {
            let mut a = self.f[i];
            for j in 0..q.len() {
                a -= self.k[i][j] * q[j] + self.c[i][j] * qd[j];
                rates[DISSIPATED] += qd[i] * self.c[i][j] * qd[j];
            }
            qdd[i] = a;
            rates[EXTERNAL_WORK] += self.f[i] * qd[i];
        }
        Ok(rates)
    }

    fn scale(&self, _i: usize) -> f64 {
        1.0
    }
}

fn start(sys: &Linear, q: Vec<f64>) -> State {
    let qd = vec![0.0; q.len()];
    State {
        t: 0.0,
        initial_energy: sys.energy(&q, &qd),
        q,
        qd,
        aux: [0.0; N_AUX],
    }
}

/// Runs `steps` steps of `h`, calling `each` after every step.
fn run<I: Integrator>(
    sys: &mut Linear,
    method: &mut I,
    s: &mut State,
    h: f64,
    steps: usize,
    mut each: impl FnMut(&Linear, &State),
) {
    method.start(sys, s).unwrap();
    for _ in 0..steps {
        method.step(sys, s, h).unwrap();
        each(sys, s);
    }
}

fn alpha(n: usize, rho: f64) -> GeneralizedAlpha {
    GeneralizedAlpha::new(n, rho, Policy::new(1e-13, 50))
}

/// `q(t)` of the oscillator from q = 1, q̇ = 0 (ζ < 1).
fn exact(omega: f64, zeta: f64, t: f64) -> f64 {
    let wd = omega * (1.0 - zeta * zeta).sqrt();
    (-zeta * omega * t).exp() * ((wd * t).cos() + zeta * omega / wd * (wd * t).sin())
}

/// Largest error over 2 s of the oscillator (ω = 3, ζ) with `steps` steps.
fn error_over_2s<I: Integrator>(mut method: I, zeta: f64, steps: usize) -> f64 {
    let mut sys = Linear::oscillator(3.0, zeta);
    let mut s = start(&sys, vec![1.0]);
    let mut worst: f64 = 0.0;
    run(
        &mut sys,
        &mut method,
        &mut s,
        2.0 / steps as f64,
        steps,
        |_, s| worst = worst.max((s.q[0] - exact(3.0, zeta, s.t)).abs()),
    );
    worst
}

/// log2 of the error ratio between 400 and 800 steps.
fn order<I: Integrator>(make: impl Fn() -> I, zeta: f64) -> f64 {
    (error_over_2s(make(), zeta, 400) / error_over_2s(make(), zeta, 800)).log2()
}

#[test]
fn rk4_is_fourth_order_on_undamped_and_damped_oscillators() {
    for zeta in [0.0, 0.1] {
        let p = order(|| Rk4::new(1), zeta);
        eprintln!("RK4, ζ = {zeta}: order {p:.3}");
        assert!((p - 4.0).abs() < 0.1, "ζ = {zeta}: order {p}");
    }
}

#[test]
fn generalized_alpha_is_second_order_for_every_spectral_radius() {
    for rho in [0.0, 0.5, 0.9, 1.0] {
        for zeta in [0.0, 0.1] {
            let p = order(|| alpha(1, rho), zeta);
            eprintln!("generalized-α, ρ∞ = {rho}, ζ = {zeta}: order {p:.3}");
            assert!((p - 2.0).abs() < 0.1, "ρ∞ = {rho}, ζ = {zeta}: order {p}");
        }
    }
}

#[test]
fn generalized_alpha_damps_by_the_spectral_radius_at_large_omega_h() {
    // ω·h = 1e4: the amplitude decays by about ρ∞ per step; measured from
    // step 200 to 400 (the triple eigenvalue −ρ∞ adds a polynomial factor
    // (400/200)^(2/200) = 1.007)
    for rho in [0.3, 0.6, 0.9, 1.0] {
        let mut sys = Linear::oscillator(1e4, 0.0);
        let mut s = start(&sys, vec![1.0]);
        let mut ga = alpha(1, rho);
        let mut amp = Vec::new();
        run(&mut sys, &mut ga, &mut s, 1.0, 400, |_, s| {
            amp.push(s.q[0].abs().max((s.qd[0] / 1e4).abs()))
        });
        let measured = (amp[399] / amp[199]).powf(1.0 / 200.0);
        eprintln!("ρ∞ = {rho}: measured spectral radius {measured:.4}");
        assert!(
            (measured - rho).abs() < 0.02 * rho.max(0.1),
            "ρ∞ = {rho}: {measured}"
        );
    }
    // ρ∞ = 0 annihilates the high frequency within a few steps
    let mut sys = Linear::oscillator(1e4, 0.0);
    let mut s = start(&sys, vec![1.0]);
    let mut ga = alpha(1, 0.0);
    run(&mut sys, &mut ga, &mut s, 1.0, 6, |_, _| {});
    assert!(s.q[0].abs() < 1e-6, "{}", s.q[0]);
}

/// The energy balance's residual `W_ext − W_diss − (E − E_0)` after each of
/// `steps` steps over 1 s of the damped, forced chain of spring stiffness
/// `k`, and the largest energy.
fn residuals(rho: f64, k: f64, steps: usize) -> (Vec<f64>, f64) {
    let mut sys = Linear::chain(k, 0.5, 2e-3);
    let mut s = start(&sys, vec![0.01, -0.02, 0.03]);
    let mut ga = alpha(3, rho);
    let mut out = Vec::new();
    let mut scale: f64 = s.initial_energy;
    run(
        &mut sys,
        &mut ga,
        &mut s,
        1.0 / steps as f64,
        steps,
        |sys, s| {
            let e = sys.energy(&s.q, &s.qd);
            scale = scale.max(e);
            out.push(s.aux[EXTERNAL_WORK] - s.aux[DISSIPATED] - (e - s.initial_energy));
        },
    );
    (out, scale)
}

fn largest(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |a, x| a.max(x.abs()))
}

fn lowest(v: &[f64]) -> f64 {
    v.iter().fold(f64::INFINITY, |a, x| a.min(*x))
}

#[test]
fn trapezoidal_generalized_alpha_closes_the_energy_balance_of_a_linear_system() {
    // ρ∞ = 1 conserves energy exactly on linear systems, and the midpoint
    // work integrals are the exact discrete work: the residual is rounding,
    // at ω·h ≈ 0.4 and on a stiff, overdamped chain at ω·h ≈ 20 alike
    for k in [400.0, 4e6] {
        let (r, scale) = residuals(1.0, k, 100);
        let worst = largest(&r);
        eprintln!("ρ∞ = 1, k = {k:e}: largest |residual| {worst:.3e} J of {scale:.3e} J");
        assert!(worst < 1e-13 * scale, "{worst}");
    }
}

#[test]
fn numerical_dissipation_vanishes_at_second_order_on_a_damped_linear_system() {
    // the largest |residual| over 1 s, from 100 to 3200 steps (ω·h from 0.4
    // to 0.012): about second order on average over the five halvings
    // (measured 2.49, 2.18, 1.77 and 1.83 for ρ∞ = 0, 0.5, 0.8, 0.9).
    // (It is not of one sign: the method's own dissipation of these low
    // frequencies is of third order, below the second-order error of the
    // work integrals, which has either sign.)
    for rho in [0.0, 0.5, 0.8, 0.9] {
        let (coarse, scale) = residuals(rho, 400.0, 100);
        let (fine, _) = residuals(rho, 400.0, 3200);
        let (a, b) = (largest(&coarse), largest(&fine));
        let p = (a / b).log2() / 5.0;
        eprintln!(
            "ρ∞ = {rho}: largest |residual| {a:.3e} J (h = 10 ms), {b:.3e} J (h = 0.31 ms), mean order {p:.2}; lowest {:.2e} J, of {scale:.2e} J",
            lowest(&coarse).min(lowest(&fine))
        );
        assert!(p > 1.7, "ρ∞ = {rho}: order {p}");
    }
}

#[test]
fn coefficients_are_chung_and_hulbert_s() {
    // ρ∞ = 1: the trapezoidal rule; ρ∞ = 0: α_m = −1, α_f = 0, γ = 3/2, β = 1
    let c = Coefficients::new(1.0);
    assert_eq!(
        (c.alpha_m, c.alpha_f, c.gamma, c.beta),
        (0.5, 0.5, 0.5, 0.25)
    );
    let c = Coefficients::new(0.0);
    assert_eq!(
        (c.alpha_m, c.alpha_f, c.gamma, c.beta),
        (-1.0, 0.0, 1.5, 1.0)
    );
}

#[test]
fn dense_lu_solves_with_pivoting_and_refuses_a_singular_matrix() {
    // a random matrix with a zero diagonal needs row exchanges
    let n = 7;
    let mut rng = Rng::new(3);
    let a: Vec<Vec<f64>> = (0..n)
        .map(|i| {
            (0..n)
                .map(|j| if i == j { 0.0 } else { rng.range(-1.0, 1.0) })
                .collect()
        })
        .collect();
    let mut lu = DenseLu::new(n);
    for i in 0..n {
        for j in 0..n {
            *lu.at(i, j) = a[i][j];
        }
    }
    lu.factor().unwrap();
    let b: Vec<f64> = (0..n).map(|i| 1.0 + i as f64).collect();
    let (mut x, mut tmp) = (b.clone(), vec![0.0; n]);
    lu.solve(&mut x, &mut tmp);
    for i in 0..n {
        let r: f64 = (0..n).map(|j| a[i][j] * x[j]).sum::<f64>() - b[i];
        assert!(r.abs() < 1e-13, "row {i}: residual {r}");
    }
    let mut singular = DenseLu::new(2);
    *singular.at(0, 0) = 1.0;
    *singular.at(0, 1) = 2.0;
    *singular.at(1, 0) = 2.0;
    *singular.at(1, 1) = 4.0;
    let e = singular.factor().unwrap_err().to_string();
    assert!(e.contains("singular iteration matrix"), "{e}");
}

/// `q̈ = +1` before `t_b`, `−1` after: a force that jumps, integrated with
/// RK4 at a step so small that a billionth of it is below the rounding of
/// `t_b` (below about 5e-8 s at t_b = 0.5 s), from 10 steps before the
/// jump to 10 after. Each part is a polynomial RK4
/// integrates exactly: the result is the closed form to rounding, whatever
/// side of the jump the step's ends round to.
#[test]
fn rk4_takes_the_left_limit_at_a_jump_on_a_tiny_step() {
    struct Jump(f64);
    impl SecondOrderSystem for Jump {
        fn dofs(&self) -> usize {
            1
        }
        fn accelerations(
            &mut self,
            t: f64,
            _q: &[f64],
            _qd: &[f64],
            _aux: &Aux,
            qdd: &mut [f64],
        ) -> Result<Aux, SolverError> {
            qdd[0] = if t < self.0 { 1.0 } else { -1.0 };
            Ok([0.0; N_AUX])
        }
        fn scale(&self, _i: usize) -> f64 {
            1.0
        }
    }
    // binary fractions, so that the tenth step ends exactly on the jump (as
    // k·h does in a run from 0 when the jump is a multiple of the step),
    // and steps that are not
    let p = |e: i32| 2f64.powi(e);
    for (tb, h) in [
        (0.5, p(-25)),
        (1.0, p(-26)),
        (2.0, p(-24)),
        (0.5, 4e-8),
        (1.0, 1.25e-8),
    ] {
        let mut sys = Jump(tb);
        let t0 = tb - 10.0 * h;
        let mut s = State {
            t: t0,
            initial_energy: 0.0,
            q: vec![0.0],
            qd: vec![0.0],
            aux: [0.0; N_AUX],
        };
        let mut rk4 = Rk4::new(1).with_jumps(vec![tb]);
        rk4.start(&mut sys, &s).unwrap();
        for _ in 0..20 {
            rk4.step(&mut sys, &mut s, h).unwrap();
        }
        // q̇ = (tb − t0) − (t − tb), exact at the end time reached
        let (a, b) = (tb - t0, s.t - tb);
        let (v, x) = (a - b, 0.5 * a * a + a * b - 0.5 * b * b);
        eprintln!(
            "jump at {tb} s, step {h:e} s: q̇ off by {:.2e}, q by {:.2e}",
            s.qd[0] - v,
            s.q[0] - x
        );
        assert!(
            (s.qd[0] - v).abs() < 1e-3 * h,
            "q̇ {} vs {v}: a stage took the wrong side",
            s.qd[0]
        );
        assert!(
            (s.q[0] - x).abs() < 1e-3 * h * h * 10.0,
            "q {} vs {x}",
            s.q[0]
        );
    }
}
