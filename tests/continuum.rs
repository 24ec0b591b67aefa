//! Both formulations against the continuum: the first two bending
//! frequencies of the Euler–Bernoulli cantilever with rigid end zones,
//! computed here from the characteristic equation (no solver code).
//!
//! # The continuum
//! The root rigid zone is clamped with the base, so it does not move; the
//! flexible span `0 ≤ x ≤ L_f = L − L_rl − L_rr` is clamped at `x = 0` and
//! carries at `x = L_f` the tip rigid zone as a rigid body: mass `m = ρ·L_rr`,
//! centre `c = L_rr/2` beyond the attachment point, rotary inertia about the
//! attachment point `J = m·L_rr²/12 + m·c² = m·L_rr²/3`. In harmonic motion
//! `w(x)·sin ωt`, `EI·w'''' = ρω²·w`, so
//! `w = A cosh βx + B sinh βx + C cos βx + D sin βx` with `β⁴ = ρω²/EI`.
//!
//! **Boundary conditions.** `w(0) = w'(0) = 0` give `C = −A`, `D = −B`. At
//! the tip the body translates by `w + c·w'` (its centre) and turns by `w'`,
//! so its kinetic energy is `½m(ẇ + cẇ')² + ½(m·L_rr²/12)·ẇ'²
//! = ½m·ẇ² + m·c·ẇ·ẇ' + ½J·ẇ'²`. Stationarity of
//! `½∫EI·w''² − ½ω²·(∫ρw² + m·w² + 2m·c·w·w' + J·w'²)` leaves, at `x = L_f`,
//! the boundary terms `EI·w''·δw' − EI·w'''·δw` and the body's
//! `−ω²·[(m·w + m·c·w')·δw + (m·c·w + J·w')·δw']`, hence
//!
//! * moment: `EI·w''(L_f) = ω²·(J·w' + m·c·w)` — the bending moment carries
//!   the body's inertia moment about the attachment point;
//! * shear: `EI·w'''(L_f) = −ω²·m·(w + c·w')` — the shear force carries its
//!   inertia force.
//!
//! (With `m = J = 0` these are the free end `w'' = w''' = 0`; with `c = J = 0`
//! the classical tip mass `EI·w''' = −ω²m·w`; both limits are checked below.)
//! With `ω² = EI·β⁴/ρ`, dividing by `EI·β²` and `EI·β³`, the two conditions
//! on `(A, B)` are a 2×2 determinant in β, whose roots are bracketed on a
//! grid of `0.01/L_f` and bisected to the last bit in f64.

use crate::common::{cantilever_toml, model};
use flexlink_solver::statics::natural_frequencies;
use std::f64::consts::PI;

const L: f64 = 0.8;
const EI: f64 = 13.5;
const RHO: f64 = 0.72;
const EA: f64 = 1.8e7;
const CONV: &str = "formulation = \"conventional\"\n";

/// Tip body of the continuum, per unit ρ: `mr = m/ρ` (m), centre offset `c`
/// (m), `jr = J/ρ` (m³, about the attachment point).
#[derive(Clone, Copy)]
struct Tip {
    mr: f64,
    c: f64,
    jr: f64,
}

impl Tip {
    /// A rigid zone of length `b` of the link's own section.
    fn zone(b: f64) -> Tip {
        Tip {
            mr: b,
            c: 0.5 * b,
            jr: b * b * b / 3.0,
        }
    }
}

/// The characteristic determinant of the clamped span `lf` with `tip`,
/// scaled by `cosh²(βL_f)` to stay O(1).
fn det(beta: f64, lf: f64, tip: Tip) -> f64 {
    let z = beta * lf;
    let (ch, sh, co, s) = (z.cosh(), z.sinh(), z.cos(), z.sin());
    // w, w'/β, w''/β², w'''/β³ of the shapes A: cosh − cos and B: sinh − sin
    let w = [ch - co, sh - s];
    let w1 = [sh + s, ch - co];
    let w2 = [ch + co, sh + s];
    let w3 = [sh - s, ch + co];
    // moment: w''/β² − β³·(J/ρ)·w'/β − β²·(m·c/ρ)·w = 0
    // shear:  w'''/β³ + β·(m/ρ)·w + β²·(m·c/ρ)·w'/β = 0
    let row = |k: usize| {
        (
            w2[k] - beta.powi(3) * tip.jr * w1[k] - beta * beta * tip.mr * tip.c * w[k],
            w3[k] + beta * tip.mr * w[k] + beta * beta * tip.mr * tip.c * w1[k],
        )
    };
    let ((m_a, s_a), (m_b, s_b)) = (row(0), row(1));
    (m_a * s_b - m_b * s_a) / (ch * ch)
}

/// The first `count` roots β (1/m) of [`det`].
fn roots(lf: f64, tip: Tip, count: usize) -> Vec<f64> {
    let f = |beta: f64| det(beta, lf, tip);
    let step = 0.01 / lf;
    let mut out = Vec::new();
    let mut lo = 0.05 / lf;
    let mut flo = f(lo);
    while out.len() < count {
        assert!(lo * lf < 50.0, "no root found");
        let hi = lo + step;
        let fhi = f(hi);
        if flo == 0.0 {
            out.push(lo);
        } else if flo * fhi < 0.0 {
            let (mut a, mut b, mut fa) = (lo, hi, flo);
            loop {
                let m = 0.5 * (a + b);
                if m <= a || m >= b {
                    break;
                }
                let fm = f(m);
                if fm == 0.0 {
                    (a, b) = (m, m);
                    break;
                }
                if fa * fm < 0.0 {
                    b = m;
                } else {
                    (a, fa) = (m, fm);
                }
            }
            out.push(0.5 * (a + b));
        }
        (lo, flo) = (hi, fhi);
    }
    out
}

/// Analytic first two bending frequencies (rad/s) of the Table I cantilever
/// with rigid zones `rigid` (m) at both ends: `ω = β²·√(EI/ρ)`.
fn analytic(rigid: f64) -> [f64; 2] {
    let b = roots(L - 2.0 * rigid, Tip::zone(rigid), 2);
    let w = |beta: f64| beta * beta * (EI / RHO).sqrt();
    [w(b[0]), w(b[1])]
}

#[test]
fn continuum_reduces_to_the_textbook_cantilevers() {
    // L_r = 0: β_k·L are the roots of cos x·cosh x = −1
    let textbook = [1.875104068711961f64, 4.694091132974175];
    let scale = (EI / (RHO * L.powi(4))).sqrt();
    let w = analytic(0.0);
    for k in 0..2 {
        let exact = textbook[k].powi(2) * scale;
        let err = (w[k] - exact).abs() / exact;
        eprintln!(
            "L_r = 0: ω{} = {:.12} rad/s, textbook {exact:.12}, relative difference {err:.1e}",
            k + 1,
            w[k]
        );
        assert!(err < 1e-6, "mode {}: {err}", k + 1);
        // and the 5-digit values 1.8751², 4.6941² (their own rounding, ~4e-6)
        let short = [1.8751f64, 4.6941][k].powi(2) * scale;
        assert!((w[k] - short).abs() / short < 1e-5);
    }
    // a tip point mass equal to the beam's mass (c = J = 0): βL = 1.24792,
    // 4.03114 (Blevins, Formulas for Natural Frequency and Mode Shape,
    // table 8-8, M/(ρL) = 1)
    let b = roots(
        1.0,
        Tip {
            mr: 1.0,
            c: 0.0,
            jr: 0.0,
        },
        2,
    );
    eprintln!("tip mass M = ρL: βL = {:.6}, {:.6}", b[0], b[1]);
    assert!((b[0] - 1.24792).abs() < 1e-5 && (b[1] - 4.03114).abs() < 1e-5);
}

/// Rigid zones at both ends, as fractions of L.
const RATIOS: [f64; 6] = [0.0, 0.0125, 0.025, 0.0375, 0.05, 0.0625];
/// Elements per link.
const ELEMENTS: [u32; 3] = [4, 8, 16];

/// Measured relative errors `(ω − ω_analytic)/ω_analytic` of the
/// conventional model, `[ratio][elements 4, 8, 16][mode 1, 2]`.
///
/// | ratio % | ω1: 4 el. | 8 el.   | 16 el.  | ω2: 4 el. | 8 el.   | 16 el.  |
/// |---------|-----------|---------|---------|-----------|---------|---------|
/// | 0       | 3.271e-5  | 2.083e-6| 1.309e-7| 1.165e-3  | 7.996e-5| 5.108e-6|
/// | 1.25    | 2.953e-5  | 1.881e-6| 1.182e-7| 1.058e-3  | 7.242e-5| 4.624e-6|
/// | 2.5     | 2.655e-5  | 1.692e-6| 1.062e-7| 9.621e-4  | 6.566e-5| 4.189e-6|
/// | 3.75    | 2.377e-5  | 1.514e-6| 9.509e-8| 8.768e-4  | 5.960e-5| 3.800e-6|
/// | 5       | 2.118e-5  | 1.349e-6| 8.473e-8| 8.011e-4  | 5.421e-5| 3.452e-6|
/// | 6.25    | 1.877e-5  | 1.196e-6| 7.511e-8| 7.340e-4  | 4.940e-5| 3.142e-6|
///
/// All positive (a Rayleigh–Ritz model: consistent mass, exact rigid
/// bodies), each doubling of the elements divides them by 14.6–15.9
/// (order 3.86–3.99): the conventional model converges to the continuum
/// at the h⁴ rate of the plain beam element, which also checks the
/// characteristic equation above independently.
const CONV_MEASURED: [[[f64; 2]; 3]; 6] = [
    [
        [3.271e-5, 1.166e-3],
        [2.083e-6, 7.996e-5],
        [1.309e-7, 5.108e-6],
    ],
    [
        [2.954e-5, 1.058e-3],
        [1.881e-6, 7.243e-5],
        [1.182e-7, 4.624e-6],
    ],
    [
        [2.656e-5, 9.621e-4],
        [1.692e-6, 6.566e-5],
        [1.062e-7, 4.189e-6],
    ],
    [
        [2.377e-5, 8.768e-4],
        [1.515e-6, 5.961e-5],
        [9.509e-8, 3.800e-6],
    ],
    [
        [2.118e-5, 8.011e-4],
        [1.350e-6, 5.421e-5],
        [8.473e-8, 3.452e-6],
    ],
    [
        [1.878e-5, 7.341e-4],
        [1.197e-6, 4.940e-5],
        [7.511e-8, 3.142e-6],
    ],
];

/// Measured relative errors of the proposed model, laid out as
/// [`CONV_MEASURED`]; `None` where the rigid zone is not shorter than an
/// element (6.25 % of 0.8 m = 0.05 m = L/16), which the scenario refuses.
///
/// | ratio % | ω1: 4 el. | 8 el.   | 16 el.  | ω2: 4 el. | 8 el.   | 16 el.  |
/// |---------|-----------|---------|---------|-----------|---------|---------|
/// | 0       | 3.271e-5  | 2.083e-6| 1.309e-7| 1.165e-3  | 7.996e-5| 5.108e-6|
/// | 1.25    | 2.382e-5  | 1.706e-6| 1.229e-7| 7.704e-4  | 6.285e-5| 4.731e-6|
/// | 2.5     | 1.876e-5  | 1.781e-6| 1.611e-7| 5.097e-4  | 6.387e-5| 6.135e-6|
/// | 3.75    | 1.728e-5  | 2.237e-6| 2.392e-7| 3.836e-4  | 7.960e-5| 8.813e-6|
/// | 5       | 1.929e-5  | 3.087e-6| 3.044e-7| 3.909e-4  | 1.080e-4| 1.089e-5|
/// | 6.25    | 2.490e-5  | 4.358e-6| —       | 5.274e-4  | 1.467e-4| —       |
///
/// What this says about the proposed formulation's mass (the consistent
/// cubic over the whole end element, rigid part included):
/// * it converges to the same continuum limit: at 16 elements its errors
///   are 1.0–3.6 times the conventional model's and ≤ 3.1e-7 (ω1),
///   ≤ 1.1e-5 (ω2), although the rigid zone is then up to 80 % of its
///   element. The cubic reproduces the element's rigid motion exactly; the
///   mass error sits only in the element's deformation relative to that
///   motion, whose amplitude shrinks like h²·w'' whatever the rigid fraction;
/// * but more slowly than h⁴: from 8 to 16 elements the errors fall by
///   9.0–13.9 (order 3.2–3.8, lower as the zone grows; 4 → 8 as little as
///   ×3.6 for ω2 at 5–6.25 %), consistent with an extra ~h³ term whose size
///   grows with the tip zone (with a tip body the span's end curvature
///   `w''(L_f) ∝ ω²·(J·w' + m·c·w)` is no longer zero, so the cubic's
///   misplaced curvature in the tip element costs kinetic energy at order h³);
/// * it is not a Rayleigh–Ritz model (mass from the whole-element cubic,
///   stiffness from the flexible part with rigid offsets), so it carries no
///   upper-bound guarantee; the measured errors are nevertheless all
///   positive, and at 4 elements smaller than the conventional model's for
///   ω2 at every ratio and for ω1 up to 5 % (errors of opposite sign
///   cancelling; the conventional elements are also shorter, L_f/n).
const PROP_MEASURED: [[Option<[f64; 2]>; 3]; 6] = [
    [
        Some([3.271e-5, 1.166e-3]),
        Some([2.083e-6, 7.996e-5]),
        Some([1.309e-7, 5.108e-6]),
    ],
    [
        Some([2.382e-5, 7.705e-4]),
        Some([1.706e-6, 6.285e-5]),
        Some([1.229e-7, 4.731e-6]),
    ],
    [
        Some([1.876e-5, 5.097e-4]),
        Some([1.781e-6, 6.387e-5]),
        Some([1.611e-7, 6.135e-6]),
    ],
    [
        Some([1.728e-5, 3.836e-4]),
        Some([2.237e-6, 7.960e-5]),
        Some([2.392e-7, 8.814e-6]),
    ],
    [
        Some([1.930e-5, 3.909e-4]),
        Some([3.087e-6, 1.080e-4]),
        Some([3.044e-7, 1.090e-5]),
    ],
    [Some([2.491e-5, 5.274e-4]), Some([4.358e-6, 1.468e-4]), None],
];

/// Asserted: `|err| ≤ 1.05·measured + 5e-9` (5e-9 allows for the rounding
/// of the eigenvalues: [`bending_pair`] sees 1e-10 to 1.3e-8 between EA and
/// 100·EA, the larger values with the stiffer EA).
fn bound(measured: f64) -> f64 {
    1.05 * measured + 5e-9
}

/// The lowest two frequencies of a model, checked to be the bending modes:
/// below a tenth of the first axial frequency `π/2·√(EA/ρ)/L` (≈ 9,800
/// rad/s), and unchanged (to 1e-7) when EA is multiplied by 100 — in the
/// straight reference configuration the linearized bending and axial
/// motions decouple, so only axial frequencies depend on EA.
fn bending_pair(rigid: f64, n: u32, conventional: bool) -> [f64; 2] {
    let text = |ea: f64| {
        let t = cantilever_toml(rigid, n, ea, 0.0, 0.0, 1e-6, 1e-3);
        if conventional {
            format!("{CONV}{t}")
        } else {
            t
        }
    };
    let freqs = |ea: f64| {
        let m = model(&text(ea));
        natural_frequencies(&m, &m.reference_q()).expect("frequencies")
    };
    let (w, stiff) = (freqs(EA), freqs(100.0 * EA));
    let axial = PI / 2.0 * (EA / RHO).sqrt() / L;
    assert!(w[1] < 0.1 * axial, "ω2 = {} vs axial {axial}", w[1]);
    for k in 0..2 {
        assert!(
            ((w[k] - stiff[k]) / w[k]).abs() < 1e-7,
            "mode {} depends on EA: {} vs {}",
            k + 1,
            w[k],
            stiff[k]
        );
    }
    [w[0], w[1]]
}

#[test]
fn both_formulations_converge_to_the_continuum_with_rigid_zones() {
    let mut table = Vec::new();
    for (ri, &ratio) in RATIOS.iter().enumerate() {
        let rigid = ratio * L;
        let exact = analytic(rigid);
        let mut conv_err = Vec::new();
        let mut prop_err = Vec::new();
        for (ni, &n) in ELEMENTS.iter().enumerate() {
            let wc = bending_pair(rigid, n, true);
            let ec = [0, 1].map(|k| (wc[k] - exact[k]) / exact[k]);
            let admissible = rigid < L / n as f64;
            assert_eq!(admissible, PROP_MEASURED[ri][ni].is_some());
            let (wp, ep) = if admissible {
                let wp = bending_pair(rigid, n, false);
                (
                    Some(wp),
                    Some([0, 1].map(|k| (wp[k] - exact[k]) / exact[k])),
                )
            } else {
                (None, None)
            };
            eprintln!(
                "ratio {:5.2} %, {n:2} elements: conventional {:+.3e} {:+.3e}, proposed {}",
                100.0 * ratio,
                ec[0],
                ec[1],
                ep.map_or("n/a (rigid zone ≥ element)".into(), |e| format!(
                    "{:+.3e} {:+.3e}",
                    e[0], e[1]
                ))
            );
            for k in 0..2 {
                let m = CONV_MEASURED[ri][ni][k];
                assert!(ec[k] > 0.0, "conventional converges from above: {ec:?}");
                assert!(
                    ec[k] <= bound(m),
                    "conventional, ratio {ratio}, {n} elements, mode {}: {} > {}",
                    k + 1,
                    ec[k],
                    bound(m)
                );
                if let (Some(e), Some(pm)) = (ep, PROP_MEASURED[ri][ni]) {
                    assert!(
                        e[k].abs() <= bound(pm[k]),
                        "proposed, ratio {ratio}, {n} elements, mode {}: {} > {}",
                        k + 1,
                        e[k],
                        bound(pm[k])
                    );
                }
            }
            if n == 4 {
                table.push((
                    ratio,
                    exact[0],
                    wc[0],
                    wp.expect("4 elements admissible")[0],
                ));
            }
            conv_err.push(ec);
            prop_err.extend(ep);
        }
        // the conventional model converges at h⁴: every doubling divides
        // the error by 12–20 (order 3.6–4.3; measured 14.6–15.9)
        for w in conv_err.windows(2) {
            for k in 0..2 {
                let f = w[0][k] / w[1][k];
                assert!(
                    (12.0..20.0).contains(&f),
                    "conventional, mode {}: ×{f}",
                    k + 1
                );
            }
        }
        // the proposed model converges too: every doubling divides the error
        // by more than 3.4 (measured ≥ 3.59), the last one by more than 8.5
        // (measured ≥ 9.03)
        for (j, w) in prop_err.windows(2).enumerate() {
            for k in 0..2 {
                let f = w[0][k] / w[1][k];
                let min = if j == 1 { 8.5 } else { 3.4 };
                assert!(f > min, "proposed, ratio {ratio}, mode {}: ×{f}", k + 1);
            }
        }
    }
    eprintln!("\nFirst bending frequency (rad/s), clamped Table I cantilever, 4 elements:");
    eprintln!(
        "| rigid zones | analytic      | conventional  | rel. error | proposed      | rel. error |"
    );
    eprintln!(
        "|-------------|---------------|---------------|------------|---------------|------------|"
    );
    for (ratio, a, c, p) in table {
        eprintln!(
            "| {:6.2} %    | {a:13.9} | {c:13.9} | {:+10.3e} | {p:13.9} | {:+10.3e} |",
            100.0 * ratio,
            (c - a) / a,
            (p - a) / a
        );
    }
}
