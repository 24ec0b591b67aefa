//! A link spinning in its plane against the rotating Euler–Bernoulli
//! cantilever ([`crate::rotating_reference`]): the first in-plane bending
//! frequency of the Table I beam (no rigid zones, no damping) at
//! `μ = Ω/√(EI/(ρA·L⁴))`, linearized about its relative equilibrium.
//!
//! # The model side
//! The link is pinned at the origin and its base angle is prescribed,
//! `φ(t) = Ω·(t + 1)` (a `table` motion from t = −1 s, so that at t = 0,
//! inside the segment, `φ̇ = Ω` and `φ̈ = 0`). With the frame angle
//! `ψ = φ(0)` and `R = R(ψ)`, a rotating-frame state `(r, ṙ, θ_r, θ̇_r)` of
//! every free node is the fixed-frame state `x = R·r`,
//! `ẋ = R·(ṙ + Ω·k×r)`, `θ = θ_r + ψ`, `θ̇ = θ̇_r + Ω`, whose accelerations
//! (the public [`SecondOrderSystem::accelerations`] of [`Proposed`]) give
//! `r̈ = Rᵀ·ẍ − 2Ω·k×ṙ + Ω²·r`, `θ̈_r = θ̈`. The relative equilibrium
//! (`ṙ = 0`, `r̈ = 0`, the centrifugally stretched beam) is found by Newton
//! with a Jacobian by central differences; the Jacobian of the first-order
//! rotating-frame system there, also by central differences, has the
//! eigenvalues `±iω` (faer's dense nonsymmetric solver, on its inverse); the
//! first in-plane frequency is the smallest `|Im λ|` (the axial modes are
//! above 9,000 rad/s). A real pair `±σ` instead means the discretized beam
//! diverges. The paper's model neglects the velocity-dependent inertia of
//! its element mass `m(θ_i)`; [`Spinning`] can restore it, to measure what
//! it changes. Nothing in the solver was made public for this.
//!
//! EA = 1.8e7 N throughout (the section's value, docs/model.md); the
//! continuum is inextensible, and EA enters the model's bending frequency only
//! through the Coriolis coupling to the axial modes and the stretch,
//! measured below at ≤ 1.1e-4 relative at μ = 10.

use crate::common::{cantilever_toml, model};
use crate::rotating_reference::first_inplane;
use faer::linalg::solvers::Solve;
use faer::Mat;
use flexlink_solver::element::{global_mass, mass_derivative_form};
use flexlink_solver::integrate::Rk4;
use flexlink_solver::model::reduction::FIXED;
use flexlink_solver::simulate::Run;
use flexlink_solver::statics::natural_frequencies;
use flexlink_solver::system::{ModelSystem, Proposed, SecondOrderSystem, N_AUX};
use flexlink_solver::{Model, Outcome};

const L: f64 = 0.8;
const EI: f64 = 13.5;
const RHO: f64 = 0.72;
const EA: f64 = 1.8e7;

/// `√(EI/(ρA·L⁴))` (rad/s): μ = 1 is this spin rate.
fn unit() -> f64 {
    (EI / (RHO * L.powi(4))).sqrt()
}

/// The scenario of the Table I link of `elements` elements spinning at
/// `omega` (rad/s) about its pinned base, with `link_extra` appended to its
/// `[[link]]` table, EA = `ea`, run for `end` s at `dt` s.
fn spinning_toml(
    elements: u32,
    omega: f64,
    ea: f64,
    link_extra: &str,
    end: f64,
    dt: f64,
) -> String {
    let t_end = end + 1.0;
    format!(
        r#"
[simulation]
end_time = {end:e}
time_step = {dt:e}
sample_interval = {si:e}

[base]
support = "pinned"

[[link]]
length = {L}
ea = {ea:e}
ei = {EI}
mass_per_length = {RHO}
elements = {elements}
{link_extra}

[[actuator]]
joint = 0
kind = "motion"
motion = {{ kind = "table", t = [-1.0, {t_end:e}], value = [0.0, {v:e}] }}
"#,
        v = omega * (t_end + 1.0),
        si = end / 100.0
    )
}

/// A model's accelerations seen in the frame spinning with its base.
struct Spinning<'m> {
    model: &'m Model,
    sys: Proposed<'m>,
    omega: f64,
    /// Frame angle at t = 0 (rad).
    psi: f64,
    /// Reduced indices `(x, y)` of every free node.
    xy: Vec<(usize, usize)>,
    /// Reduced indices of the free angles.
    angles: Vec<usize>,
    /// Add the velocity-dependent inertia of the element mass `m(θ_i)` that
    /// the paper's model neglects (the `Ṁ·ẋ − ½·∂(ẋᵀMẋ)/∂x` of Lagrange's
    /// equations with its kinetic energy `½·ẋᵀ·M(x)·ẋ`).
    full_inertia: bool,
    q: Vec<f64>,
    v: Vec<f64>,
    a: Vec<f64>,
}

impl<'m> Spinning<'m> {
    fn new(model: &'m Model, full_inertia: bool) -> Spinning<'m> {
        let sc = &model.scenario;
        let motion = sc.actuator[0].motion.as_ref().expect("base motion");
        let (phi, omega, phidd) = motion.eval(0.0);
        assert_eq!(phidd, 0.0);
        let red = &model.reduction;
        let (mut xy, mut angles) = (Vec::new(), Vec::new());
        for (r, &d) in red.red_to_full.iter().enumerate() {
            match d % 3 {
                0 => {
                    let ry = red.full_to_red[d + 1];
                    assert_ne!(ry, FIXED, "a node free in x but not in y");
                    xy.push((r, ry as usize));
                }
                1 => assert_ne!(red.full_to_red[d - 1], FIXED),
                _ => angles.push(r),
            }
        }
        let n = model.n_red();
        Spinning {
            model,
            sys: Proposed::new(model),
            omega,
            psi: sc.base.angle + phi,
            xy,
            angles,
            full_inertia,
            q: vec![0.0; n],
            v: vec![0.0; n],
            a: vec![0.0; n],
        }
    }

    fn n(&self) -> usize {
        self.model.n_red()
    }

    /// Finite-difference scale of coordinate `r`: L for a translation, 1 rad.
    fn scale(&self, r: usize) -> f64 {
        if self.model.reduction.red_to_full[r] % 3 == 2 {
            1.0
        } else {
            L
        }
    }

    /// Rotating-frame `(r, ṙ)` to fixed-frame `(q, q̇)` at t = 0.
    fn to_fixed(&self, qr: &[f64], vr: &[f64], q: &mut [f64], v: &mut [f64]) {
        let (s, c) = self.psi.sin_cos();
        let w = self.omega;
        for &r in &self.angles {
            q[r] = qr[r] + self.psi;
            v[r] = vr[r] + w;
        }
        for &(ix, iy) in &self.xy {
            let (x, y) = (qr[ix], qr[iy]);
            let (ux, uy) = (vr[ix] - w * y, vr[iy] + w * x);
            q[ix] = c * x - s * y;
            q[iy] = s * x + c * y;
            v[ix] = c * ux - s * uy;
            v[iy] = s * ux + c * uy;
        }
    }

    /// Rotating-frame accelerations `r̈` at `(r, ṙ)` into `ar`.
    fn accelerations(&mut self, qr: &[f64], vr: &[f64], ar: &mut [f64]) {
        let (mut q, mut v, mut a) = (
            std::mem::take(&mut self.q),
            std::mem::take(&mut self.v),
            std::mem::take(&mut self.a),
        );
        self.to_fixed(qr, vr, &mut q, &mut v);
        self.sys
            .accelerations(0.0, &q, &v, &[0.0; N_AUX], &mut a)
            .expect("accelerations");
        if self.full_inertia {
            let corr = self.neglected_inertia_accelerations();
            for (a, c) in a.iter_mut().zip(corr) {
                *a -= c;
            }
        }
        let (s, c) = self.psi.sin_cos();
        let w = self.omega;
        for &r in &self.angles {
            ar[r] = a[r];
        }
        for &(ix, iy) in &self.xy {
            let (ax, ay) = (c * a[ix] + s * a[iy], -s * a[ix] + c * a[iy]);
            ar[ix] = ax + 2.0 * w * vr[iy] + w * w * qr[ix];
            ar[iy] = ay - 2.0 * w * vr[ix] + w * w * qr[iy];
        }
        (self.q, self.v, self.a) = (q, v, a);
    }

    /// `M_r⁻¹·Tᵀ·h` with `h = Ṁ·ẋ − ½·∂(ẋᵀMẋ)/∂x`, element by element
    /// `h_e = θ̇_i·m′·ẋ_e − ½·(ẋ_eᵀ·m′·ẋ_e)·e_θi`, `m′ = ∂m/∂θ_i`, at the
    /// state of the last evaluation (the system's workspace).
    fn neglected_inertia_accelerations(&self) -> Vec<f64> {
        let model = self.model;
        let ws = self.sys.workspace();
        let n = model.n_red();
        let mut mr = Mat::<f64>::zeros(n, n);
        let mut rhs = Mat::<f64>::zeros(n, 1);
        for ((el, dofs), me) in model
            .mesh
            .elements
            .iter()
            .zip(&model.reduction.element_dofs)
            .zip(&model.local_mass)
        {
            let th = ws.x[3 * el.node_i + 2];
            let xd: [f64; 6] = std::array::from_fn(|a| {
                let node = if a < 3 { el.node_i } else { el.node_j };
                ws.xd[3 * node + a % 3]
            });
            let m = global_mass(me, th.cos(), th.sin());
            let dm = mass_angle_derivative(me, th);
            let dmx: [f64; 6] = std::array::from_fn(|a| (0..6).map(|b| dm[a][b] * xd[b]).sum());
            let form: f64 = (0..6).map(|a| xd[a] * dmx[a]).sum();
            // the solver's closed form of the same quadratic form
            let solver_form = mass_derivative_form(me, th.cos(), th.sin(), &xd);
            assert!(
                (form - solver_form).abs()
                    <= 1e-12 * me[0][0] * xd.iter().map(|v| v * v).sum::<f64>(),
                "{form} vs {solver_form}, θ = {th}, ẋ = {xd:?}"
            );
            let mut h: [f64; 6] = std::array::from_fn(|a| xd[2] * dmx[a]);
            h[2] -= 0.5 * form;
            for a in 0..6 {
                if dofs[a] == FIXED {
                    continue;
                }
                let ra = dofs[a] as usize;
                rhs[(ra, 0)] += h[a];
                for b in 0..6 {
                    if dofs[b] != FIXED {
                        mr[(ra, dofs[b] as usize)] += m[a][b];
                    }
                }
            }
        }
        let x = mr.partial_piv_lu().solve(&rhs);
        (0..n).map(|i| x[(i, 0)]).collect()
    }

    /// The relative equilibrium `r̈(r, 0) = 0`, by Newton from the straight
    /// unstretched link, until a step is below 1e-13 (of L, or rad).
    fn equilibrium(&mut self) -> Vec<f64> {
        let n = self.n();
        let mut qr = self.model.reference_q();
        let zero = vec![0.0; n];
        let mut a = vec![0.0; n];
        let mut step = f64::INFINITY;
        for _ in 0..12 {
            self.accelerations(&qr, &zero, &mut a);
            let jac = self.jacobian_q(&qr, &zero);
            let rhs = Mat::from_fn(n, 1, |i, _| -a[i]);
            let d = jac.partial_piv_lu().solve(&rhs);
            step = 0.0f64;
            for i in 0..n {
                qr[i] += d[(i, 0)];
                step = step.max(d[(i, 0)].abs() / self.scale(i));
            }
            if step < 1e-13 {
                break;
            }
        }
        // the last step is rounding (the axial forces' ~1e-8 m/s² over the
        // stiffness): 1e-13 but next to a divergence, where the bending
        // stiffness vanishes (1.3e-9 at 2e-5 from it)
        assert!(
            step < 1e-7,
            "relative equilibrium not found: last step {step:e}"
        );
        qr
    }

    /// `∂r̈/∂r` at `(qr, vr)` by central differences with one Richardson
    /// extrapolation (`(4·D(h) − D(2h))/3`, error O(h⁴)): with a plain central
    /// difference of `h = 1e-6·L` the cubic term of the axial stretch that a
    /// transverse displacement causes, `(EA/L_e)·h³/L_e²`, shifts the bending
    /// frequency by ~1e-8 relative (1e-6 with 100·EA), measured at rest.
    fn jacobian_q(&mut self, qr: &[f64], vr: &[f64]) -> Mat<f64> {
        let n = self.n();
        let mut jac = Mat::zeros(n, n);
        let (mut ap, mut am) = (vec![0.0; n], vec![0.0; n]);
        let mut q = qr.to_vec();
        for c in 0..n {
            let h = 1e-6 * self.scale(c);
            for (k, w) in [(1.0, 4.0 / 3.0), (2.0, -1.0 / 3.0)] {
                q[c] = qr[c] + k * h;
                self.accelerations(&q, vr, &mut ap);
                q[c] = qr[c] - k * h;
                self.accelerations(&q, vr, &mut am);
                q[c] = qr[c];
                for r in 0..n {
                    jac[(r, c)] += w * (ap[r] - am[r]) / (2.0 * k * h);
                }
            }
        }
        jac
    }

    /// The inverse of the Jacobian of the first-order rotating-frame system
    /// at the relative equilibrium `qr`, in `(r, ṙ/s)`, and `s`.
    ///
    /// With `A = [[0, I], [J_q, J_v]]` (`J_q = ∂r̈/∂r`, `J_v = ∂r̈/∂ṙ`),
    /// `A⁻¹ = [[−J_q⁻¹·J_v, J_q⁻¹], [I, 0]]`, whose largest eigenvalues `1/λ`
    /// are the lowest modes: the dense eigensolver's absolute error `ε·‖·‖`
    /// is then relative to the first bending mode, not to the axial modes
    /// (`‖J_q‖` ~ 1e11 s⁻²). The velocities are scaled by
    /// `s = 1/√max|J_q⁻¹|` (near the first frequency) to balance the blocks.
    fn inverse_first_order_jacobian(&mut self, qr: &[f64]) -> (Mat<f64>, f64) {
        let n = self.n();
        let zero = vec![0.0; n];
        let jq = self.jacobian_q(qr, &zero);
        let mut jv = Mat::<f64>::zeros(n, n);
        let (mut ap, mut am) = (vec![0.0; n], vec![0.0; n]);
        let mut v = zero.clone();
        for c in 0..n {
            // r̈ is at most quadratic in ṙ: central differences are exact
            let h = 1e-3 * self.scale(c);
            v[c] = h;
            self.accelerations(qr, &v, &mut ap);
            v[c] = -h;
            self.accelerations(qr, &v, &mut am);
            v[c] = 0.0;
            for r in 0..n {
                jv[(r, c)] = (ap[r] - am[r]) / (2.0 * h);
            }
        }
        let lu = jq.partial_piv_lu();
        let jq_inv = lu.solve(Mat::<f64>::identity(n, n));
        let jq_inv_jv = lu.solve(&jv);
        let s = 1.0
            / (0..n)
                .flat_map(|r| (0..n).map(move |c| (r, c)))
                .map(|(r, c)| jq_inv[(r, c)].abs())
                .fold(0.0, f64::max)
                .sqrt();
        let mut inv = Mat::zeros(2 * n, 2 * n);
        for r in 0..n {
            inv[(n + r, r)] = 1.0 / s;
            for c in 0..n {
                inv[(r, c)] = -jq_inv_jv[(r, c)];
                inv[(r, n + c)] = s * jq_inv[(r, c)];
            }
        }
        (inv, s)
    }
}

/// `1/(re + i·im)`.
fn reciprocal(re: f64, im: f64) -> (f64, f64) {
    let d = re * re + im * im;
    (re / d, -im / d)
}

/// The first in-plane mode of a linearization.
#[derive(Clone, Copy, Debug, PartialEq)]
enum FirstMode {
    /// Oscillating at `ω` (rad/s).
    Stable(f64),
    /// Diverging at the rate `σ` (1/s).
    Divergent(f64),
}

impl FirstMode {
    fn omega(self) -> Option<f64> {
        match self {
            FirstMode::Stable(w) => Some(w),
            FirstMode::Divergent(_) => None,
        }
    }
}

/// The eigenvalue of smallest modulus (the first bending mode) of a linearization,
/// classified; also its index.
fn first_mode(eigenvalues: &[(f64, f64)]) -> (FirstMode, usize) {
    let radius = eigenvalues
        .iter()
        .map(|(re, im)| re.hypot(*im))
        .fold(0.0, f64::max);
    let (k, &(re, im)) = eigenvalues
        .iter()
        .enumerate()
        .filter(|(_, (_, im))| *im >= 0.0)
        .min_by(|a, b| a.1 .0.hypot(a.1 .1).total_cmp(&b.1 .0.hypot(b.1 .1)))
        .expect("eigenvalues");
    let mag = re.hypot(im);
    assert!(mag > 1e-9 * radius, "a zero eigenvalue: the base is driven");
    // every undamped eigenvalue is ±iω up to differencing noise
    for (r, i) in eigenvalues {
        assert!(
            r.abs() < 1e-4 * r.hypot(*i) || i.abs() < 1e-4 * r.hypot(*i),
            "neither oscillating nor diverging: {r} + {i}i"
        );
    }
    if im.abs() < 1e-4 * mag {
        (FirstMode::Divergent(re.abs()), k)
    } else {
        (FirstMode::Stable(im), k)
    }
}

/// The linearization of a spinning link: its relative equilibrium, the
/// inverse of the first-order Jacobian there, and that Jacobian's eigenvalues.
struct Linearized {
    qr: Vec<f64>,
    /// The inverse Jacobian, in `(r, ṙ/s)`.
    inv: Mat<f64>,
    s: f64,
    eigenvalues: Vec<(f64, f64)>,
}

fn linearize(m: &Model, full_inertia: bool) -> Linearized {
    let mut sp = Spinning::new(m, full_inertia);
    let qr = sp.equilibrium();
    let (inv, s) = sp.inverse_first_order_jacobian(&qr);
    let eigenvalues = inv
        .eigenvalues()
        .expect("eigenvalues")
        .iter()
        .map(|z| reciprocal(z.re, z.im))
        .collect();
    Linearized {
        qr,
        inv,
        s,
        eigenvalues,
    }
}

/// The first in-plane mode of the Table I link of `elements` elements
/// spinning at `mu`, with `link_extra` appended to its `[[link]]` table.
fn first_inplane_mode(elements: u32, mu: f64, link_extra: &str, full_inertia: bool) -> FirstMode {
    first_inplane_mode_ea(elements, mu, EA, link_extra, full_inertia)
}

fn first_inplane_mode_ea(
    elements: u32,
    mu: f64,
    ea: f64,
    link_extra: &str,
    full_inertia: bool,
) -> FirstMode {
    let m = model(&spinning_toml(
        elements,
        mu * unit(),
        ea,
        link_extra,
        1.0,
        1e-6,
    ));
    first_mode(&linearize(&m, full_inertia).eigenvalues).0
}

/// One row of the validation table: speed, elements, the model's first
/// in-plane frequency (None: divergent), the reference, the relative error.
struct Row {
    mu: f64,
    elements: u32,
    omega: Option<f64>,
    reference: f64,
}

impl Row {
    fn error(&self) -> Option<f64> {
        self.omega.map(|w| (w - self.reference) / self.reference)
    }
}

const SPEEDS: [f64; 4] = [0.0, 2.0, 4.0, 10.0];
const MESHES: [u32; 3] = [4, 8, 16];

/// The first in-plane frequency of the spinning link against the reference
/// for every speed of [`SPEEDS`] and mesh of [`MESHES`], the element chosen by
/// `link_extra` (appended to `[[link]]`; "" for the paper's element; an
/// element measuring its strain along the chord is validated with its line).
fn validation_table(link_extra: &str) -> Vec<Row> {
    let mut rows = Vec::new();
    for &mu in &SPEEDS {
        let reference = first_inplane(mu) * unit();
        for &elements in &MESHES {
            let omega = first_inplane_mode(elements, mu, link_extra, false).omega();
            rows.push(Row {
                mu,
                elements,
                omega,
                reference,
            });
        }
    }
    eprintln!(
        "| μ | Ω (rad/s) | reference ω₁ (rad/s) | elements | model ω₁ (rad/s) | relative error |"
    );
    eprintln!("|---|---|---|---|---|---|");
    for r in &rows {
        eprintln!(
            "| {} | {:.4} | {:.6} | {} | {} | {} |",
            r.mu,
            r.mu * unit(),
            r.reference,
            r.elements,
            r.omega.map_or("divergent".into(), |w| format!("{w:.6}")),
            r.error().map_or("—".into(), |e| format!("{e:+.3e}"))
        );
    }
    rows
}

/// Measured order `log₂(e_8/e_16)` at `mu`.
fn order(rows: &[Row], mu: f64) -> f64 {
    let e = |n: u32| {
        rows.iter()
            .find(|r| r.mu == mu && r.elements == n)
            .and_then(Row::error)
            .expect("a stable row")
    };
    (e(8) / e(16)).abs().log2()
}

#[test]
fn at_rest_the_spinning_model_is_the_clamped_cantilever() {
    // Ω = 0: the same linearization must give the natural frequency of the
    // clamped cantilever (statics::natural_frequencies, checked against the
    // continuum in tests/continuum.rs)
    for n in [4u32, 8, 16] {
        let rest = model(&cantilever_toml(0.0, n, EA, 0.0, 0.0, 1e-6, 1e-3));
        let w_rest = natural_frequencies(&rest, &rest.reference_q()).unwrap()[0];
        let w = first_inplane_mode(n, 0.0, "", false).omega().unwrap();
        let w_full = first_inplane_mode(n, 0.0, "", true).omega().unwrap();
        eprintln!(
            "{n} elements: at rest {w_rest:.12}, spinning model at Ω = 0 {w:.12} ({:.1e}), with the full inertia {w_full:.12}",
            (w - w_rest) / w_rest
        );
        assert!(((w - w_rest) / w_rest).abs() < 1e-9);
        assert!(((w_full - w_rest) / w_rest).abs() < 1e-9);
    }
}

#[test]
fn the_relative_equilibrium_is_the_centrifugally_stretched_link() {
    // μ = 10, 8 elements: straight (y = θ = 0 by symmetry), and each node
    // displaced outwards by the static stretch of the continuous bar under
    // ρΩ²x, u(x) = ρΩ²·(L²x − x³/3)/(2EA), to the bar's discretization
    // (consistent mass, linear axial shape: exact at the nodes for this load
    // up to O(h²)) and EA's geometric nonlinearity (strain ~6e-5)
    let omega = 10.0 * unit();
    let m = model(&spinning_toml(8, omega, EA, "", 1.0, 1e-6));
    let lin = linearize(&m, false);
    let mut worst = 0.0f64;
    for (r, &d) in m.reduction.red_to_full.iter().enumerate() {
        let x0 = m.mesh.reference()[d - d % 3];
        match d % 3 {
            0 => {
                let u = RHO * omega * omega * (L * L * x0 - x0.powi(3) / 3.0) / (2.0 * EA);
                let got = lin.qr[r] - x0;
                worst = worst.max(((got - u) / u).abs());
            }
            _ => assert!(lin.qr[r].abs() < 1e-12, "{r}: {}", lin.qr[r]),
        }
    }
    eprintln!("largest relative difference from the bar's stretch: {worst:.2e}");
    assert!(worst < 1e-3, "{worst}");
}

/// The measured error of the cell of row `r` in `table` (μ, elements, error).
fn measured(table: &[(f64, u32, f64)], r: &Row) -> f64 {
    table
        .iter()
        .find(|m| m.0 == r.mu && m.1 == r.elements)
        .expect("a measured row")
        .2
}

/// Row `r`'s error, asserted within 1 % of its measured value in `table`.
fn assert_measured(r: &Row, table: &[(f64, u32, f64)], what: &str) -> f64 {
    let m = measured(table, r);
    let e = r.error().expect("stable at every cell of the table");
    assert!(
        (e - m).abs() <= 0.01 * m.abs(),
        "{what}, μ = {}, {} elements: {e:e} vs measured {m:e}",
        r.mu,
        r.elements
    );
    e
}

#[test]
fn spinning_link_against_the_rotating_beam() {
    let rows = validation_table("");
    // every cell within 1 % of its measured value (the last digit of the
    // table, and the ~3e-10 of the linearization at 16 elements)
    for r in &rows {
        assert_measured(r, &MEASURED, "paper");
    }
    // the meshing rule n ≥ 2.7·μ keeps the error within 1 %
    for (mu, n) in [(2.0, 6u32), (4.0, 11), (10.0, 27)] {
        let w = first_inplane_mode(n, mu, "", false)
            .omega()
            .expect("stable");
        let r = first_inplane(mu) * unit();
        let e = (w - r) / r;
        eprintln!("μ = {mu}, {n} elements: error {e:+.3e}");
        assert!(e < 0.0 && e > -0.01, "μ = {mu}, {n} elements: {e}");
    }
    let orders: Vec<f64> = [0.0, 2.0, 4.0, 10.0].map(|mu| order(&rows, mu)).to_vec();
    eprintln!("measured orders 8 → 16 elements (μ = 0, 2, 4, 10): {orders:.3?}");
    assert!(orders[0] >= 3.5, "at rest: {}", orders[0]);
    for (mu, p) in [(4.0, orders[2]), (10.0, orders[3])] {
        assert!((1.7..=2.5).contains(&p), "μ = {mu}: order {p}");
    }
}

/// Measured relative errors of the first in-plane frequency (μ, elements,
/// error) of the paper's element, EA = 1.8e7 N:
///
/// | μ  | 4 elements | 8 elements | 16 elements | order 8 → 16 |
/// |----|------------|------------|-------------|--------------|
/// | 0  | +3.271e-5  | +2.083e-6  | +1.312e-7   | 3.99         |
/// | 2  | −2.014e-2  | −4.812e-3  | −1.173e-3   | 2.04         |
/// | 4  | −7.767e-2  | −1.778e-2  | −4.260e-3   | 2.06         |
/// | 10 | −8.734e-1  | −1.031e-1  | −2.233e-2   | 2.21         |
///
/// At rest the element converges at h⁴ from above (tests/continuum.rs
/// measures 3.271e-5, 2.083e-6, 1.309e-7 against the characteristic
/// equation; the last differs here by 3e-10 of ω, the linearization's own
/// error at 16 elements); spinning it converges from below at h², the too
/// weak centrifugal stiffening of its geometric energy. The errors are close
/// to `−c·(μ/n)²` with `c` = 0.075 (μ = 2), 0.068 (μ = 4), 0.057 (μ = 10)
/// from the 16-element column, hence the meshing rule `n ≥ 2.7·μ` for 1 %,
/// checked below at n = 6, 11, 27.
const MEASURED: [(f64, u32, f64); 12] = [
    (0.0, 4, 3.271e-5),
    (0.0, 8, 2.083e-6),
    (0.0, 16, 1.312e-7),
    (2.0, 4, -2.014e-2),
    (2.0, 8, -4.812e-3),
    (2.0, 16, -1.173e-3),
    (4.0, 4, -7.767e-2),
    (4.0, 8, -1.778e-2),
    (4.0, 16, -4.260e-3),
    (10.0, 4, -8.734e-1),
    (10.0, 8, -1.031e-1),
    (10.0, 16, -2.233e-2),
];

/// `∂m/∂θ_i` of [`global_mass`], exactly: `m(θ)` is a trigonometric
/// polynomial of degree 2 in θ (entries in c², s², c·s, c, s and constants),
/// so with `D(δ) = (m(θ + δ) − m(θ − δ))/2`, whose first and second harmonics
/// are `sin δ·g₁` and `sin 2δ·g₂` (`m′ = g₁ + 2·g₂`), `D(π/2) = g₁` and
/// `D(π/4) = g₁/√2 + g₂`.
fn mass_angle_derivative(me: &[[f64; 6]; 6], th: f64) -> [[f64; 6]; 6] {
    let d = |delta: f64| {
        let (p, m) = (th + delta, th - delta);
        let (a, b) = (
            global_mass(me, p.cos(), p.sin()),
            global_mass(me, m.cos(), m.sin()),
        );
        let mut out = [[0.0; 6]; 6];
        for r in 0..6 {
            for c in 0..6 {
                out[r][c] = 0.5 * (a[r][c] - b[r][c]);
            }
        }
        out
    };
    let (d2, d4) = (
        d(std::f64::consts::FRAC_PI_2),
        d(std::f64::consts::FRAC_PI_4),
    );
    let mut out = [[0.0; 6]; 6];
    for r in 0..6 {
        for c in 0..6 {
            let g1 = d2[r][c];
            let g2 = d4[r][c] - std::f64::consts::FRAC_1_SQRT_2 * g1;
            out[r][c] = g1 + 2.0 * g2;
        }
    }
    out
}

/// The speed μ (bisected to 1e-4) above which the first in-plane mode of
/// the model diverges, searched in `[lo, hi]` (stable at `lo`, divergent at
/// `hi`).
fn divergence_speed(elements: u32, ea: f64, full_inertia: bool, lo: f64, hi: f64) -> f64 {
    let stable = |mu: f64| {
        let m = model(&spinning_toml(elements, mu * unit(), ea, "", 1.0, 1e-6));
        first_mode(&linearize(&m, full_inertia).eigenvalues)
            .0
            .omega()
            .is_some()
    };
    let (mut lo, mut hi) = (lo, hi);
    assert!(stable(lo) && !stable(hi), "[{lo}, {hi}] does not bracket");
    while hi - lo > 1e-4 {
        let mid = 0.5 * (lo + hi);
        if stable(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

#[test]
fn the_coarse_paper_element_diverges_at_high_speed() {
    // the continuum never diverges (ω₁² = ω_flap² − Ω² > 0); the paper's
    // element's too weak stiffening lets the discretized link buckle under
    // the in-plane centrifugal softening
    let d4 = divergence_speed(4, EA, false, 9.0, 11.0);
    let d8 = divergence_speed(8, EA, false, 19.0, 21.0);
    let d4_full = divergence_speed(4, EA, true, 9.0, 11.0);
    let d4_stiff = divergence_speed(4, 100.0 * EA, false, 9.0, 11.0);
    eprintln!(
        "divergence above μ = {d4:.5} (4 elements), {d8:.5} (8); 4 elements with the \
         velocity-dependent inertia {d4_full:.5}, with EA = 1.8e9 N {d4_stiff:.5}"
    );
    assert!((d4 - MEASURED_DIVERGENCE[0]).abs() < 1e-3, "{d4}");
    assert!((d8 - MEASURED_DIVERGENCE[1]).abs() < 1e-3, "{d8}");
    assert!((d4_full - MEASURED_DIVERGENCE[2]).abs() < 1e-3, "{d4_full}");
    assert!(
        (d4_stiff - MEASURED_DIVERGENCE[3]).abs() < 1e-3,
        "{d4_stiff}"
    );
    // the reference at those speeds: stable, well above zero
    assert!(first_inplane(d8) > 6.0);
}

/// Measured divergence speeds μ: 4 and 8 elements, 4 elements with the
/// velocity-dependent inertia, 4 elements with EA = 1.8e9 N.
const MEASURED_DIVERGENCE: [f64; 4] = [10.0574, 19.7583, 10.0159, 10.0573];

#[test]
fn velocity_dependent_inertia_and_ea_barely_move_the_frequency() {
    // at μ = 4 and 10, 8 and 16 elements: the first in-plane frequency with
    // the neglected inertia terms restored, and with EA ×100, relative to the
    // paper's model with EA = 1.8e7 N
    for mu in [4.0, 10.0] {
        for n in [8u32, 16] {
            let w = first_inplane_mode(n, mu, "", false).omega().unwrap();
            let full = first_inplane_mode(n, mu, "", true).omega().unwrap();
            let stiff = first_inplane_mode_ea(n, mu, 100.0 * EA, "", false)
                .omega()
                .unwrap();
            let r = first_inplane(mu) * unit();
            let (di, de) = ((full - w) / w, (stiff - w) / w);
            eprintln!(
                "μ = {mu}, {n} elements: error {:+.3e}; full inertia {di:+.3e}, EA ×100 {de:+.3e}",
                (w - r) / r
            );
            // both below 1/50 of the element's error on the same mesh
            // (measured 1/60 to 1/490)
            assert!(di > 0.0 && di < 0.02 * ((w - r) / r).abs(), "{di}");
            assert!(de > 0.0 && de < 0.02 * ((w - r) / r).abs(), "{de}");
        }
    }
}

/// An RK4 run (the solver's, in the fixed frame) of the link of `n_el`
/// elements spinning at `mu`, started at its relative equilibrium plus the
/// first linearized mode scaled to a tip deflection of `1e-4·L` (for a
/// divergent link, the growing mode): the linearized first mode and the
/// tip's deflection in the rotating frame, `y_r = −sin ψ·x + cos ψ·y` with
/// `ψ = Ω·(t + 1)`, sampled every 5 steps.
fn simulate_first_mode(n_el: u32, mu: f64, dt: f64, end: f64) -> (FirstMode, Vec<(f64, f64)>) {
    let omega = mu * unit();
    let m = model(&spinning_toml(n_el, omega, EA, "", end, dt));
    let lin = linearize(&m, false);
    let n = m.n_red();
    let e = lin.inv.eigen().expect("eigen");
    let ev: Vec<(f64, f64)> = (0..2 * n)
        .map(|i| {
            let z = e.S().column_vector()[i];
            reciprocal(z.re, z.im)
        })
        .collect();
    let (mode, mut k) = first_mode(&ev);
    if let FirstMode::Divergent(sigma) = mode {
        // the growing one of the pair ±σ
        k = (0..2 * n)
            .min_by(|&a, &b| {
                let d = |i: usize| (ev[i].0 - sigma).abs() + ev[i].1.abs();
                d(a).total_cmp(&d(b))
            })
            .unwrap();
    }
    let tip = m.mesh.nodes.len() - 1;
    let ty = m.reduction.full_to_red[3 * tip + 1] as usize;
    let tx = m.reduction.full_to_red[3 * tip] as usize;
    let u = e.U();
    let (pr, pi) = (u[(ty, k)].re, u[(ty, k)].im);
    let mag = pr.hypot(pi);
    // Re((a + ib)·(pr − i·pi)/mag) makes the tip component real
    let re = |i: usize| (u[(i, k)].re * pr + u[(i, k)].im * pi) / mag;
    let eps = 1e-4 * L / mag;
    let qr: Vec<f64> = (0..n).map(|i| lin.qr[i] + eps * re(i)).collect();
    let vr: Vec<f64> = (0..n).map(|i| eps * lin.s * re(n + i)).collect();
    let sp = Spinning::new(&m, false);
    let (mut q, mut v) = (vec![0.0; n], vec![0.0; n]);
    sp.to_fixed(&qr, &vr, &mut q, &mut v);
    let mut run = Run::new(&m, Proposed::new(&m), Rk4::new(n));
    run.state.q = q;
    run.state.qd = v;
    let mut series = Vec::new();
    let out = run.run_with(m.settings.n_steps, 5, |s, _| {
        let psi = omega * (s.t + 1.0);
        series.push((s.t, -psi.sin() * s.q[tx] + psi.cos() * s.q[ty]));
    });
    assert!(matches!(out, Outcome::Completed { .. }), "{out:?}");
    (mode, series)
}

/// The mean period (s) between the upward zero crossings of `series`, and
/// the number of periods.
fn period(series: &[(f64, f64)]) -> (f64, usize) {
    let ups: Vec<f64> = series
        .windows(2)
        .filter(|w| w[0].1 < 0.0 && w[1].1 >= 0.0)
        .map(|w| w[0].0 + (w[1].0 - w[0].0) * (-w[0].1) / (w[1].1 - w[0].1))
        .collect();
    assert!(ups.len() >= 3, "{} upward crossings", ups.len());
    (
        (ups[ups.len() - 1] - ups[0]) / (ups.len() - 1) as f64,
        ups.len() - 1,
    )
}

#[test]
fn a_time_simulation_oscillates_at_the_linearized_frequency() {
    // μ = 10, 8 elements, EA = 1.8e7 N, RK4 at 2e-6 s for 0.85 s
    let (mode, series) = simulate_first_mode(8, 10.0, 2e-6, 0.85);
    let w_lin = mode.omega().expect("stable");
    let (period, count) = period(&series);
    let p_lin = 2.0 * std::f64::consts::PI / w_lin;
    let amplitude = series.iter().map(|p| p.1.abs()).fold(0.0, f64::max);
    eprintln!(
        "simulated period {period:.9} s over {count} periods, linearized {p_lin:.9} s, relative \
         difference {:.2e}; largest |y_r| {amplitude:.3e} m",
        (period - p_lin) / p_lin
    );
    assert!(((period - p_lin) / p_lin).abs() < 1e-3);
    // the mode stays a pure oscillation of the set size (no growth, no beat)
    assert!(
        (amplitude - 1e-4 * L).abs() < 0.05 * 1e-4 * L,
        "{amplitude}"
    );
}

#[test]
fn time_simulations_bracket_the_divergence_of_four_elements() {
    // 4 elements, RK4 at 1e-5 s: at μ = 9.9 (stable by the linearization,
    // ω₁ = 7.06 rad/s) the tip oscillates at the linearized period with a
    // constant amplitude; at μ = 10.2 it grows at the linearized rate σ
    let (mode, series) = simulate_first_mode(4, 9.9, 1e-5, 3.0);
    let w_lin = mode.omega().expect("stable at μ = 9.9");
    let (period, count) = period(&series);
    let p_lin = 2.0 * std::f64::consts::PI / w_lin;
    let amplitude = series.iter().map(|p| p.1.abs()).fold(0.0, f64::max);
    eprintln!(
        "μ = 9.9: simulated period {period:.6} s over {count} periods, linearized {p_lin:.6} s \
         ({:.1e}); largest |y_r| {amplitude:.3e} m",
        (period - p_lin) / p_lin
    );
    assert!(((period - p_lin) / p_lin).abs() < 1e-3);
    assert!(
        (amplitude - 1e-4 * L).abs() < 0.05 * 1e-4 * L,
        "{amplitude}"
    );
    let (mode, series) = simulate_first_mode(4, 10.2, 1e-5, 0.5);
    let FirstMode::Divergent(sigma) = mode else {
        panic!("stable at μ = 10.2: {mode:?}")
    };
    // the rate between t = 0.1 s and 0.5 s, while the deflection is still
    // small (from 8e-5 m to ~3e-3 m)
    let (a, b) = (series[series.len() / 5], series[series.len() - 1]);
    let rate = (b.1 / a.1).ln() / (b.0 - a.0);
    eprintln!(
        "μ = 10.2: linearized σ = {sigma:.6} 1/s, simulated growth {rate:.6} 1/s ({:.1e}); y_r(0.5 s) = {:.3e} m",
        (rate - sigma) / sigma,
        b.1
    );
    assert!(b.1 > 0.0 && a.1 > 0.0);
    assert!(((rate - sigma) / sigma).abs() < 1e-3);
}

/// Measured relative errors of the first in-plane frequency of the chord
/// element (`axial_strain = "chord"`), EA = 1.8e7 N, the same links as
/// [`MEASURED`]:
///
/// | μ  | 4 elements | 8 elements | 16 elements | 32 elements |
/// |----|------------|------------|-------------|-------------|
/// | 0  | +3.271e-5  | +2.083e-6  | +1.306e-7   |             |
/// | 2  | +6.452e-4  | +1.287e-4  | +2.545e-5   | +2.223e-6   |
/// | 4  | +1.889e-3  | +3.634e-4  | +6.720e-5   | +1.121e-6   |
/// | 10 | +6.488e-3  | +7.723e-4  | +4.451e-5   | −8.030e-5   |
const MEASURED_CHORD: &[(f64, u32, f64)] = &[
    (0.0, 4, 3.271e-5),
    (0.0, 8, 2.083e-6),
    (0.0, 16, 1.306e-7),
    (2.0, 4, 6.452e-4),
    (2.0, 8, 1.287e-4),
    (2.0, 16, 2.545e-5),
    (4.0, 4, 1.889e-3),
    (4.0, 8, 3.634e-4),
    (4.0, 16, 6.720e-5),
    (10.0, 4, 6.488e-3),
    (10.0, 8, 7.723e-4),
    (10.0, 16, 4.451e-5),
];

/// The chord element against the rotating beam: 4 elements within 1 % at
/// μ = 10, every cell at least 15× closer than the paper's element on the
/// same mesh (at rest the two are the same), and the measured orders. The
/// order is about 2.4 from 8 to 16 elements at μ = 2 and 4, not the 4 of the
/// bending: the two-node element carries one axial force, so the tension
/// that stiffens it is piecewise constant along a link whose tension falls
/// as `L² − x²` (the geometric stiffness of a uniform tension is the
/// consistent one exactly, `tests/element.rs`).
#[test]
fn chord_element_against_the_rotating_beam() {
    let rows = validation_table("axial_strain = \"chord\"\n");
    for r in &rows {
        let e = assert_measured(r, MEASURED_CHORD, "chord");
        let paper = measured(&MEASURED, r);
        if r.mu > 0.0 {
            assert!(
                e.abs() * 15.0 < paper.abs(),
                "μ = {}, {} elements: chord {e:e}, paper {paper:e}",
                r.mu,
                r.elements
            );
        }
    }
    let at = |mu: f64, n: u32| rows.iter().find(|r| r.mu == mu && r.elements == n).unwrap();
    assert!(at(10.0, 4).error().unwrap().abs() < 0.01);
    let orders: Vec<f64> = [0.0, 2.0, 4.0, 10.0].map(|mu| order(&rows, mu)).to_vec();
    eprintln!("chord: measured orders 8 → 16 elements (μ = 0, 2, 4, 10): {orders:.3?}");
    assert!(orders[0] >= 3.5, "at rest: {}", orders[0]);
    for (mu, p) in [(2.0, orders[1]), (4.0, orders[2])] {
        assert!((2.0..=2.8).contains(&p), "μ = {mu}: order {p}");
    }
}
