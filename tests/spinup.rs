//! The spin-up benchmark of Kane, Ryan and Banerjee (1987): a 10 m beam
//! (EA = 2.8e7 N, EI = 1.4e4 N·m², ρA = 1.2 kg/m, no damping) whose hub
//! follows `φ = (Ωs/Ts)·(t²/2 + (Ts/2π)²·(cos(2πt/Ts) − 1))` up to Ts = 15 s,
//! then turns at Ωs; 30 s. The tip's transverse deflection in the rotating
//! frame (`link1_tip_deflection`), its minimum, and the frequency it keeps
//! oscillating at after the spin-up, for Ωs = 4 and 10 rad/s, both strain
//! measures and 10, 20, 40 elements (`sweeps/spinup.toml` is the grid).
//! The residual frequency is checked against the rotating Euler–Bernoulli
//! beam of `tests/rotating_reference.rs`, and the contrast is a linear
//! model without geometric stiffening, which diverges.

use crate::common::model;
use crate::rotating_reference::first_inplane;
use flexlink_solver::{simulate, Outcome};

/// Length (m), bending stiffness (N·m²), mass per length (kg/m), spin-up
/// time (s).
const L: f64 = 10.0;
const EI: f64 = 1.4e4;
const RHO_A: f64 = 1.2;
const TS: f64 = 15.0;

fn scenario(rate: f64, strain: &str, elements: u32, dt: f64) -> String {
    format!(
        "[simulation]\nend_time = 30.0\ntime_step = {dt:e}\nsample_interval = 0.01\nintegrator = \"generalized_alpha\"\n\
         [base]\nsupport = \"pinned\"\n\
         [[link]]\nlength = {L:e}\nea = 2.8e7\nei = {EI:e}\nmass_per_length = {RHO_A:e}\nelements = {elements}\naxial_strain = \"{strain}\"\n\
         [[actuator]]\njoint = 0\nkind = \"motion\"\nmotion = {{ kind = \"spin_up\", rate = {rate:e}, rise_time = {TS:e} }}\n"
    )
}

/// (minimum tip deflection (m), residual angular frequency (rad/s)) of one run.
fn spin_up(rate: f64, strain: &str, elements: u32, dt: f64) -> (f64, f64) {
    let (out, h) = simulate(&model(&scenario(rate, strain, elements, dt)));
    assert!(matches!(out, Outcome::Completed { .. }), "{out:?}");
    let w = h.column("link1_tip_deflection").unwrap();
    let min = w.iter().cloned().fold(f64::INFINITY, f64::min);
    (min, residual_frequency(&h.t, w, TS + 1.0))
}

/// Angular frequency (rad/s) of the oscillation of `w` about its mean after
/// `from`: the mean spacing of its upward zero crossings (interpolated).
fn residual_frequency(t: &[f64], w: &[f64], from: f64) -> f64 {
    let k0 = t.iter().position(|&x| x >= from).unwrap();
    let mean = w[k0..].iter().sum::<f64>() / (w.len() - k0) as f64;
    let mut ups = Vec::new();
    for k in k0 + 1..w.len() {
        let (a, b) = (w[k - 1] - mean, w[k] - mean);
        if a < 0.0 && b >= 0.0 {
            ups.push(t[k - 1] + (t[k] - t[k - 1]) * a / (a - b));
        }
    }
    assert!(ups.len() >= 4, "{} upward crossings", ups.len());
    let period = (ups[ups.len() - 1] - ups[0]) / (ups.len() - 1) as f64;
    2.0 * std::f64::consts::PI / period
}

/// A linear beam without geometric stiffening, one cantilever mode: the
/// hub's rotation excites it through `−θ̈·∫ρA·x·φ`, the in-plane centrifugal
/// softening `θ̇²` lowers its stiffness, nothing raises it:
/// `η̈ + (ω₁² − θ̇²)·η = −θ̈·∫x·φ dx / ∫φ² dx` (RK4, 1 ms). Returns the largest
/// |tip deflection| (m) over 30 s and when it first exceeds the beam's length.
fn linear_without_stiffening(rate: f64) -> (f64, Option<f64>) {
    // the first clamped-free mode, βL = 1.875104068711961
    let bl = 1.875104068711961f64;
    let s = (bl.cosh() + bl.cos()) / (bl.sinh() + bl.sin());
    let phi = |x: f64| {
        let z = bl * x / L;
        z.cosh() - z.cos() - s * (z.sinh() - z.sin())
    };
    let (mut mx, mut mm) = (0.0, 0.0);
    let n = 4000;
    for k in 0..n {
        let x = (k as f64 + 0.5) * L / n as f64;
        mx += x * phi(x) * L / n as f64;
        mm += phi(x) * phi(x) * L / n as f64;
    }
    let w1 = bl * bl * (EI / (RHO_A * L.powi(4))).sqrt();
    let (rate_of, acc_of) = (
        |t: f64| {
            if t < TS {
                rate / TS
                    * (t - TS / (2.0 * std::f64::consts::PI)
                        * (2.0 * std::f64::consts::PI * t / TS).sin())
            } else {
                rate
            }
        },
        |t: f64| {
            if t < TS {
                rate / TS * (1.0 - (2.0 * std::f64::consts::PI * t / TS).cos())
            } else {
                0.0
            }
        },
    );
    let f = |t: f64, y: [f64; 2]| {
        [
            y[1],
            -(w1 * w1 - rate_of(t).powi(2)) * y[0] - acc_of(t) * mx / mm,
        ]
    };
    let (mut y, h) = ([0.0, 0.0], 1e-3);
    let (mut worst, mut beyond) = (0.0f64, None);
    for k in 0..30_000 {
        let t = k as f64 * h;
        let k1 = f(t, y);
        let k2 = f(
            t + h / 2.0,
            [y[0] + h / 2.0 * k1[0], y[1] + h / 2.0 * k1[1]],
        );
        let k3 = f(
            t + h / 2.0,
            [y[0] + h / 2.0 * k2[0], y[1] + h / 2.0 * k2[1]],
        );
        let k4 = f(t + h, [y[0] + h * k3[0], y[1] + h * k3[1]]);
        for i in 0..2 {
            y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        let tip = (y[0] * phi(L)).abs();
        worst = worst.max(tip);
        if beyond.is_none() && tip > L {
            beyond = Some(t + h);
        }
    }
    (worst, beyond)
}

#[test]
fn spin_up_benchmark() {
    let unit = (EI / (RHO_A * L.powi(4))).sqrt();
    eprintln!("| Ωs (rad/s) | strain | elements | min tip deflection (m) | residual ω (rad/s) | reference ω₁ (rad/s) |");
    eprintln!("|---|---|---|---|---|---|");
    for rate in [4.0, 10.0] {
        let reference = first_inplane(rate / unit) * unit;
        for strain in ["paper", "chord"] {
            let runs: Vec<(f64, f64)> = [10, 20, 40]
                .iter()
                .map(|&n| spin_up(rate, strain, n, 1e-3))
                .collect();
            for (n, (min, w)) in [10, 20, 40].iter().zip(&runs) {
                eprintln!("| {rate} | {strain} | {n} | {min:.6} | {w:.5} | {reference:.5} |");
            }
            if strain == "chord" {
                // the minimum and the residual frequency converge
                let (d1, d2) = ((runs[1].0 - runs[0].0).abs(), (runs[2].0 - runs[1].0).abs());
                assert!(
                    d2 < 0.5 * d1 || d2 < 1e-4 * runs[2].0.abs(),
                    "minimum: {runs:?}"
                );
                let e = (runs[2].1 - reference) / reference;
                assert!(
                    e.abs() < 5e-3,
                    "Ωs = {rate}: residual frequency {} vs {reference} ({e:e})",
                    runs[2].1
                );
            }
        }
    }
    // the step: 0.5 ms changes the chord minimum by little
    let (a, b) = (
        spin_up(4.0, "chord", 20, 1e-3),
        spin_up(4.0, "chord", 20, 5e-4),
    );
    eprintln!(
        "Ωs = 4, chord, 20 elements: minimum {:.6} m at 1 ms, {:.6} m at 0.5 ms",
        a.0, b.0
    );
    assert!((a.0 - b.0).abs() < 1e-3 * a.0.abs());
    for rate in [4.0, 10.0] {
        let (worst, beyond) = linear_without_stiffening(rate);
        eprintln!("linear model without geometric stiffening, Ωs = {rate}: largest |tip| {worst:.3e} m, beyond L at {beyond:?} s");
        assert!(worst > L, "Ωs = {rate}: {worst}");
    }
}
