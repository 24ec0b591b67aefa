//! The rotating Euler–Bernoulli cantilever, computed here (no solver code):
//! the reference of `tests/rotating.rs`.
//!
//! # The continuum
//! A uniform beam of length `L`, clamped at the hub (hub radius 0), spins at
//! `Ω` about the axis normal to the plane of rotation. In the rotating frame
//! the centrifugal load stretches it with the tension
//! `T(x) = ∫ₓᴸ ρA·Ω²·s ds = ρA·Ω²·(L² − x²)/2`. A small transverse
//! displacement `w(x, t)` then obeys
//!
//! * out of the plane of rotation (flapwise):
//!   `ρA·ẅ + (EI·w″)″ − (T·w′)′ = 0`: the centrifugal force `ρA·Ω²·r` has no
//!   component along the spin axis, so only the tension acts;
//! * in the plane of rotation (chordwise, what a planar model computes):
//!   `ρA·ẅ + (EI·w″)″ − (T·w′)′ − ρA·Ω²·w = 0`: the centrifugal force of the
//!   displaced point `ρA·Ω²·(x, w)` has the component `ρA·Ω²·w` along the
//!   displacement, pushing it further out (softening). (The Coriolis force
//!   `2ρA·Ω·ẇ` acts along the beam and couples only to axial motion, absent
//!   from this inextensible theory.)
//!
//! So `ω_inplane² = ω_flap² − Ω²` for every mode, the same shape.
//! Nondimensional, `ξ = x/L`, `ν = Ω/√(EI/(ρA·L⁴))` and `λ = ω²·ρA·L⁴/EI`:
//! `w⁗ − (ν²/2)·((1 − ξ²)·w′)′ = λ_flap·w`, with `w(0) = w′(0) = 0` and the
//! free end `w″(1) = 0`, `w‴(1) − (1 − 1²)·(ν²/2)·w′(1) = w‴(1) = 0`.
//!
//! # Legendre–Galerkin (Rayleigh–Ritz)
//! The weak form `∫w″v″ + (ν²/2)∫(1 − ξ²)·w′v′ = λ∫w·v` over the functions
//! with `w(0) = w′(0) = 0` (the free-end conditions are natural). The basis
//! is `w_k″ = P_k(2ξ − 1)`, `k = 0 … N−1`, integrated twice from `ξ = 0`, so
//! that every `w_k` is clamped and the bending part of the stiffness is
//! diagonal, `∫w_j″w_k″ = δ_jk/(2k + 1)`. Polynomial integrands are
//! integrated exactly by Gauss–Legendre quadrature. The generalized problem
//! `K·c = λ·M·c` is symmetric positive definite; with `K = L·Lᵀ`
//! (well conditioned: its bending part is diagonal) the largest eigenvalues
//! of `L⁻¹·M·L⁻ᵀ` are `1/λ` of the lowest modes, each to a relative rounding
//! error. A Ritz method converges from above; for this polynomial-coefficient
//! problem exponentially in `N`.

use faer::{Mat, Par, Side};

/// Gauss–Legendre nodes and weights on [−1, 1] (`n` points; Newton on
/// `P_n` from Tricomi's initial guesses).
pub fn gauss_legendre(n: usize) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 0.0;
        for _ in 0..100 {
            let (p, d) = legendre_with_derivative(n, x);
            dp = d;
            let dx = p / d;
            x -= dx;
            if dx.abs() < 1e-16 {
                break;
            }
        }
        let (_, d) = legendre_with_derivative(n, x);
        dp = if d != 0.0 { d } else { dp };
        out.push((x, 2.0 / ((1.0 - x * x) * dp * dp)));
    }
    out
}

/// `(P_n(x), P_n′(x))` by the three-term recurrence.
fn legendre_with_derivative(n: usize, x: f64) -> (f64, f64) {
    let (mut p0, mut p1) = (1.0, x);
    if n == 0 {
        return (1.0, 0.0);
    }
    for k in 2..=n {
        let kf = k as f64;
        let p2 = ((2.0 * kf - 1.0) * x * p1 - (kf - 1.0) * p0) / kf;
        p0 = p1;
        p1 = p2;
    }
    let d = n as f64 * (x * p1 - p0) / (x * x - 1.0);
    (p1, d)
}

/// `P_0(s) … P_{m}(s)`.
fn legendre_all(m: usize, s: f64) -> Vec<f64> {
    let mut p = vec![0.0; m + 1];
    p[0] = 1.0;
    if m >= 1 {
        p[1] = s;
    }
    for k in 2..=m {
        let kf = k as f64;
        p[k] = ((2.0 * kf - 1.0) * s * p[k - 1] - (kf - 1.0) * p[k - 2]) / kf;
    }
    p
}

/// The first `count` flapwise eigenvalues `λ = (ω/√(EI/(ρA·L⁴)))²` of the
/// uniform cantilever spinning at `ν`, with `n` basis functions, ascending.
pub fn flap_eigenvalues(nu: f64, n: usize, count: usize) -> Vec<f64> {
    assert!(n >= count + 2 && n >= 4);
    let quad = gauss_legendre(n + 8);
    let mut k = Mat::<f64>::zeros(n, n);
    let mut m = Mat::<f64>::zeros(n, n);
    for &(s, wq) in &quad {
        let xi = 0.5 * (s + 1.0);
        let p = legendre_all(n + 2, s);
        // ∫_{-1}^{s} P_j
        let j = |i: usize| {
            if i == 0 {
                s + 1.0
            } else {
                (p[i + 1] - p[i - 1]) / (2 * i + 1) as f64
            }
        };
        // w_k″ = P_k; w_k′ = ½·∫P_k; w_k = ¼·∫∫P_k (d/dξ = 2·d/ds)
        let mut w = vec![0.0; n];
        let mut w1 = vec![0.0; n];
        let mut w2 = vec![0.0; n];
        for i in 0..n {
            w2[i] = p[i];
            w1[i] = 0.5 * j(i);
            let i2 = if i == 0 {
                0.5 * (s + 1.0) * (s + 1.0)
            } else {
                (j(i + 1) - j(i - 1)) / (2 * i + 1) as f64
            };
            w[i] = 0.25 * i2;
        }
        let dxi = 0.5 * wq;
        let tension = 0.5 * nu * nu * (1.0 - xi * xi);
        for a in 0..n {
            for b in 0..n {
                k[(a, b)] += dxi * (w2[a] * w2[b] + tension * w1[a] * w1[b]);
                m[(a, b)] += dxi * w[a] * w[b];
            }
        }
    }
    let llt = k.llt(Side::Lower).expect("K positive definite");
    let l = llt.L();
    let mut x = m.clone();
    faer::linalg::triangular_solve::solve_lower_triangular_in_place(l, x.as_mut(), Par::Seq);
    let mut y = x.transpose().to_owned();
    faer::linalg::triangular_solve::solve_lower_triangular_in_place(l, y.as_mut(), Par::Seq);
    let c = Mat::from_fn(n, n, |i, j| 0.5 * (y[(i, j)] + y[(j, i)]));
    let mut inv: Vec<f64> = c
        .self_adjoint_eigenvalues(Side::Lower)
        .expect("eigenvalues");
    inv.sort_by(|a, b| b.total_cmp(a));
    inv.iter().take(count).map(|mu| 1.0 / mu).collect()
}

/// Basis size of the reference, and the coarser one its convergence is
/// checked against.
pub const N_FINE: usize = 28;
/// See [`N_FINE`].
pub const N_COARSE: usize = 20;

/// First flapwise nondimensional frequency `ω/√(EI/(ρA·L⁴))` at `ν`.
pub fn first_flap(nu: f64) -> f64 {
    flap_eigenvalues(nu, N_FINE, 1)[0].sqrt()
}

/// First in-plane (chordwise) nondimensional frequency at `ν`:
/// `√(λ_flap − ν²)`.
pub fn first_inplane(nu: f64) -> f64 {
    (flap_eigenvalues(nu, N_FINE, 1)[0] - nu * nu).sqrt()
}

/// First flapwise nondimensional frequencies of the uniform cantilever at hub
/// radius 0 for `ν = 0, 1, …, 12`, as commonly quoted from Wright, Smith,
/// Thresher and Wang (1982) and Banerjee (2000), Table 1.
pub const PUBLISHED_FLAP: [f64; 13] = [
    3.5160, 3.6816, 4.1373, 4.7973, 5.5850, 6.4495, 7.3604, 8.2996, 9.2568, 10.2257, 11.2023,
    12.1843, 13.1702,
];

#[test]
fn gauss_legendre_integrates_polynomials_exactly() {
    // ∫_{-1}^{1} x^k = 2/(k + 1) for even k, 0 for odd, exact up to degree 2n − 1
    let q = gauss_legendre(10);
    for deg in 0..20 {
        let got: f64 = q.iter().map(|(x, w)| w * x.powi(deg)).sum();
        let exact = if deg % 2 == 0 {
            2.0 / (deg as f64 + 1.0)
        } else {
            0.0
        };
        assert!(
            (got - exact).abs() < 1e-14,
            "degree {deg}: {got} vs {exact}"
        );
    }
}

#[test]
fn reference_converges_and_matches_the_textbook_at_rest() {
    // at rest: λ^(1/2) = (β₁L)², β₁L the first root of cos x·cosh x = −1
    let b1: f64 = 1.875104068711961;
    let w0 = first_flap(0.0);
    eprintln!("ν = 0: {w0:.15}, (β₁L)² = {:.15}", b1 * b1);
    assert!((w0 - b1 * b1).abs() / (b1 * b1) < 1e-12);
    // second mode at rest: β₂L = 4.694091132974175
    let l2 = flap_eigenvalues(0.0, N_FINE, 2)[1].sqrt();
    assert!(
        (l2 - 4.694091132974175f64.powi(2)).abs() / l2 < 1e-11,
        "{l2}"
    );
    // two resolutions agree at every speed of the table (and at ν = 20)
    let mut worst = 0.0f64;
    for nu in (0..=12).map(f64::from).chain([20.0]) {
        let (fine, coarse) = (
            flap_eigenvalues(nu, N_FINE, 2),
            flap_eigenvalues(nu, N_COARSE, 2),
        );
        for k in 0..2 {
            let d = (fine[k] - coarse[k]).abs() / fine[k];
            worst = worst.max(d);
            assert!(d < 1e-9, "ν = {nu}, mode {}: {d:e}", k + 1);
            // a Ritz method: the coarse basis is a subspace, so from above
            assert!(coarse[k] >= fine[k] * (1.0 - 1e-13));
        }
    }
    eprintln!("largest relative difference of λ, N = {N_COARSE} vs {N_FINE}: {worst:.1e}");
}

#[test]
fn reference_matches_the_published_flapwise_table() {
    let mut worst = 0.0f64;
    for (i, &published) in PUBLISHED_FLAP.iter().enumerate() {
        let nu = i as f64;
        let w = first_flap(nu);
        let d = (w - published).abs();
        worst = worst.max(d);
        eprintln!(
            "ν = {nu:4.1}: flapwise {w:.8} (published {published:.4}, |Δ| = {d:.1e}), in-plane {:.8}",
            first_inplane(nu)
        );
        assert!(d < 5e-5, "ν = {nu}: {w} vs {published}");
    }
    eprintln!("largest |reference − published| = {worst:.2e}");
}
