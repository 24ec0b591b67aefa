//! Element kernels: mass, strain energy, internal and damping forces of one
//! finite segment with rigid zones at its ends (paper section 2.1–2.3).
//!
//! An element joins node *i* (local DOFs 0..3 = `x_i, y_i, θ_i`) to node *j*
//! (local DOFs 3..6 = `x_j, y_j, θ_j`). Its undeformed length is `L_eo`; a rigid
//! zone of length `L_ri` is attached to node *i* and one of length `L_rr` to
//! node *j*, leaving a flexible part `L_f = L_eo − L_ri − L_rr` (eq. 9).
//! All kernels work on fixed-size arrays and never allocate.
//!
//! # Deformation (eq. 6)
//! `d = (du, dv, dθ)` with
//! `[du, dv] = R(θ_i)·(r_j − r_i − L_rr·e(θ_j) + L_rr·e(θ_i)) − [L_eo, 0]`,
//! `dθ = θ_j − θ_i`, where `R(θ) = [[c, s], [−s, c]]` maps global to the
//! element axes of node *i* and `e(θ) = (cos θ, sin θ)`. This is the position and
//! rotation of the flexible part's right end relative to its left end, which is
//! clamped to node *i* through the left rigid zone.
//!
//! # Forces: the exact gradient of the strain energy
//! `U = ½·K_a·du² + ½·[dv dθ]·[[K_b1, −K_b2], [−K_b2, K_b3]]·[dv dθ]ᵀ` with the
//! constants of eq. (9). With the local generalized forces `g = K·d`
//! (`g_u = K_a du`, `g_v = K_b1 dv − K_b2 dθ`, `g_θ = −K_b2 dv + K_b3 dθ`,
//! eq. 7's first three terms) and the Jacobian `J = ∂d/∂q` (3×6), the internal
//! force on the six nodal coordinates is `f = −Jᵀ·g`. Written out, with
//! `(w_u, w_v) = R(θ_i)·(r_j − r_i − L_rr e(θ_j))` and `φ = θ_j − θ_i`:
//!
//! * forces on node *i*: `R(θ_i)ᵀ·(g_u, g_v)` (eq. 8), on node *j* the opposite;
//! * moment on node *i*: `M_i = g_θ + g_v·w_u − g_u·w_v`;
//! * moment on node *j*: `M_j = −g_θ − L_rr·(g_u·sin φ − g_v·cos φ)`.
//!
//! In the small-deformation limit (`w_u → L_eo − L_rr`, `w_v, φ → 0`) this is
//! `M_i = g_θ + g_v·(L_eo − L_rr)` and `M_j = −g_θ + g_v·L_rr`, so that
//! `M_i + M_j − g_v·L_eo = 0`: moments balance about node *i* (the force on node
//! *j*, `−g_v` transverse, acts at arm `L_eo`).
//!
//! **What we found in the printed eq. (7).** It gives `M_kzi = g_θ − g_v·L_rre`
//! and `M_kzj = −M_kzi − g_v·(L_eo − L_rre)`. Read literally, as the moments
//! on nodes *i* and *j* that go with the forces of eq. (8), the resultant
//! moment about node *i* is `M_kzi + M_kzj − g_v·L_eo = −g_v·(2·L_eo − L_rre)`,
//! not zero, for any `g_v ≠ 0`, even without rigid zones. Read instead as the
//! reactions (negated, with *i* and *j* swapped: `M_i = −M_kzj`,
//! `M_j = −M_kzi`), it is right when `L_rre = 0` and still wrong by `g_v·L_rre`
//! with a rigid zone: its lever arm `L_eo − L_rre` should be `L_eo`. Either
//! way the printed equation cannot be used as is. The gradient form above
//! agrees with eq. (7) in the terms `g_u, g_v, g_θ` and fixes the lever arms;
//! it is what this module implements and what the tests check (finite
//! differences of `U`, equilibrium, rigid-body invariance, the Euler–Bernoulli
//! stiffness).
//!
//! # The chord measure (`axial_strain = "chord"`, beyond the paper)
//! Eq. (6) measures `du` along node *i*'s axis: under a tension `N`, a
//! rotation of node *i* relative to the chord shortens `du` and so relieves
//! the strain, and the element's geometric energy is the string term minus a
//! term in that rotation, where a continuum beam has `½·N·∫v′²`. The chord
//! measure maps eq. (6)'s `d` to `d_c = φ(d)` in the axes of the chord of the
//! flexible part, `c = (L_f + du, dv)` in node *i*'s axes, of length
//! `ℓ = |c|` and angle `ψ = atan2(dv, L_f + du)`:
//!
//! ```text
//! θ̄_i = −ψ,  θ̄_j = dθ − ψ                 (end rotations relative to the chord)
//! d_c = (ℓ − L_f + L_f·B/30,  L_f·ψ,  dθ),   B = 2θ̄_i² − θ̄_i·θ̄_j + 2θ̄_j² = 3ψ² − 3ψ·dθ + 2dθ²
//! ```
//!
//! The axial entry is `L_f` times the mean of `u′ + ½·w′²` along the flexible
//! part with the cubic bending shape `w` that has the end rotations `θ̄`
//! relative to the chord (`∫w′² = L_f·B/15`); the bending entries give, with
//! eq. (9)'s constants, the beam's `(2EI/L_f)·(θ̄_i² + θ̄_i·θ̄_j + θ̄_j²)`. The
//! energy `U = ½·d_cᵀ·K·d_c` is invariant under rigid motions, equals eq. (6)'s
//! to second order at rest (`φ(0) = 0`, `∂φ/∂d = I` there: the same
//! frequencies at rest), and under tension its second variation is the
//! consistent geometric stiffness of the cubic beam, `N/(30·L_f)·[36, −3L_f;
//! −3L_f, 4L_f²]` on `(dv, dθ)`, which is `½·N·∫v′²` with `v` the cubic. The
//! forces are again the exact gradient, `f = −Jᵀ·Φᵀ·K·d_c` with
//! `Φ = ∂φ/∂d` ([`chord_map`]), and the tangent adds `Σ_s (K·d_c)_s·∂²φ_s/∂d²`
//! ([`chord_hessian`]). The stiffness-proportional damping acts on the rate
//! of `d_c`, `ḋ_c = Φ·J·q̇`.
//!
//! # Damping (eqs. 10–14)
//! Mass-proportional: `f = −α·m·ẋ` on the absolute nodal velocities. Stiffness-
//! proportional: the deformation rate `ḋ = J·q̇` is eq. (11) exactly; the force
//! is `f = −β·Jᵀ·K·ḋ` (eqs. 12–14 with the lever arms of the gradient form).
//!
//! # Mass (eqs. 2–4)
//! The consistent two-node beam mass over the whole element length `L_eo`,
//! rotated by the first node's angle, `m = Rᵀ·m_e·R` (the paper's approximation:
//! velocity-dependent inertia terms are neglected).

use crate::lanes::Lane;
use crate::scenario::AxialStrain;

/// Constant properties of one element. Units: m, N, N·m², kg/m, 1/s, s.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ElementProps {
    /// Undeformed element length `L_eo` (m).
    pub leo: f64,
    /// Rigid zone at node *i*, `L_ri` (m).
    pub lri: f64,
    /// Rigid zone at node *j*, `L_rr` (m).
    pub lrr: f64,
    /// Axial stiffness `K_a = EA / L_f` (N/m).
    pub ka: f64,
    /// `K_b1 = 12 EI / L_f³` (N/m).
    pub kb1: f64,
    /// `K_b2 = 6 EI / L_f²` (N).
    pub kb2: f64,
    /// `K_b3 = 4 EI / L_f` (N·m).
    pub kb3: f64,
    /// Mass per unit length ρ (kg/m).
    pub rho: f64,
    /// Mass-proportional Rayleigh constant α (1/s).
    pub alpha: f64,
    /// Stiffness-proportional Rayleigh constant β (s).
    pub beta: f64,
    /// The axial strain measure: eq. (6), or the chord's.
    pub strain: AxialStrain,
}

impl ElementProps {
    /// Element of length `leo` with rigid zones `lri`, `lrr` (eq. 9).
    /// The caller guarantees `leo − lri − lrr > 0`.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        leo: f64,
        lri: f64,
        lrr: f64,
        ea: f64,
        ei: f64,
        rho: f64,
        alpha: f64,
        beta: f64,
    ) -> Self {
        let lf = leo - lri - lrr;
        ElementProps {
            leo,
            lri,
            lrr,
            ka: ea / lf,
            kb1: 12.0 * ei / (lf * lf * lf),
            kb2: 6.0 * ei / (lf * lf),
            kb3: 4.0 * ei / lf,
            rho,
            alpha,
            beta,
            strain: AxialStrain::Paper,
        }
    }

    /// The element with the strain measure `strain`.
    pub fn with_strain(mut self, strain: AxialStrain) -> Self {
        self.strain = strain;
        self
    }

    /// The local stiffness `K` of eq. (9) (rows and columns du, dv, dθ).
    #[inline(always)]
    pub fn local_stiffness(&self) -> [[f64; 3]; 3] {
        [
            [self.ka, 0.0, 0.0],
            [0.0, self.kb1, -self.kb2],
            [0.0, -self.kb2, self.kb3],
        ]
    }

    /// The measured deformation: `d` (eq. 6) itself, or the chord's `φ(d)`.
    #[inline(always)]
    pub fn measured(&self, d: &[f64; 3]) -> [f64; 3] {
        match self.strain {
            AxialStrain::Paper => *d,
            AxialStrain::Chord => chord_map(self.lf(), d).0,
        }
    }

    /// Length of the flexible part `L_f` (m).
    pub fn lf(&self) -> f64 {
        self.leo - self.lri - self.lrr
    }

    /// Local generalized forces `g = K·d`.
    #[inline(always)]
    pub fn local_forces(&self, d: &[f64; 3]) -> [f64; 3] {
        [
            self.ka * d[0],
            self.kb1 * d[1] - self.kb2 * d[2],
            -self.kb2 * d[1] + self.kb3 * d[2],
        ]
    }
}

/// Deformation of one element and everything needed to map local forces back.
#[derive(Clone, Copy, Debug)]
pub struct Kinematics {
    /// `(du, dv, dθ)` of eq. (6) (m, m, rad).
    pub d: [f64; 3],
    /// `J = ∂d/∂q`, rows du, dv, dθ; columns the six local DOFs.
    pub jac: [[f64; 6]; 3],
    /// cos θ_i, sin θ_i.
    pub ci: f64,
    /// sin θ_i.
    pub si: f64,
    /// `(w_u, w_v) = R(θ_i)·(r_j − r_i − L_rr e(θ_j))`.
    pub wu: f64,
    /// See `wu`.
    pub wv: f64,
    /// cos(θ_j − θ_i).
    pub cphi: f64,
    /// sin(θ_j − θ_i).
    pub sphi: f64,
}

/// Eq. (6) and its Jacobian at configuration `q = [x_i, y_i, θ_i, x_j, y_j, θ_j]`.
#[inline(always)]
pub fn kinematics(p: &ElementProps, q: &[f64; 6]) -> Kinematics {
    let (si, ci) = q[2].sin_cos();
    let (sj, cj) = q[5].sin_cos();
    kinematics_sc(p, q, ci, si, cj, sj)
}

/// As [`kinematics`], with the sines and cosines of both node angles given.
#[inline(always)]
pub fn kinematics_sc(
    p: &ElementProps,
    q: &[f64; 6],
    ci: f64,
    si: f64,
    cj: f64,
    sj: f64,
) -> Kinematics {
    let wx = q[3] - q[0] - p.lrr * cj;
    let wy = q[4] - q[1] - p.lrr * sj;
    let wu = ci * wx + si * wy;
    let wv = -si * wx + ci * wy;
    let du = wu + p.lrr - p.leo;
    let dv = wv;
    let dth = q[5] - q[2];
    // φ = θj − θi
    let cphi = ci * cj + si * sj;
    let sphi = ci * sj - si * cj;
    let jac = [
        [-ci, -si, wv, ci, si, p.lrr * sphi],
        [si, -ci, -wu, -si, ci, -p.lrr * cphi],
        [0.0, 0.0, -1.0, 0.0, 0.0, 1.0],
    ];
    Kinematics {
        d: [du, dv, dth],
        jac,
        ci,
        si,
        wu,
        wv,
        cphi,
        sphi,
    }
}

/// `out = −Jᵀ·g` for local generalized forces `g`.
#[inline(always)]
pub fn map_back(k: &Kinematics, g: &[f64; 3], out: &mut [f64; 6]) {
    for c in 0..6 {
        out[c] = -(k.jac[0][c] * g[0] + k.jac[1][c] * g[1] + k.jac[2][c] * g[2]);
    }
}

/// `ḋ = J·q̇` (eq. 11).
#[inline(always)]
pub fn deformation_rate(k: &Kinematics, qd: &[f64; 6]) -> [f64; 3] {
    let mut r = [0.0; 3];
    for (row, rr) in k.jac.iter().zip(r.iter_mut()) {
        *rr = row.iter().zip(qd).map(|(a, b)| a * b).sum();
    }
    r
}

/// Strain energy `U` (J) of an eq.-(6) deformation `d`, in the element's
/// strain measure.
#[inline(always)]
pub fn strain_energy(p: &ElementProps, d: &[f64; 3]) -> f64 {
    let d = &p.measured(d);
    0.5 * p.ka * d[0] * d[0]
        + 0.5 * (p.kb1 * d[1] * d[1] - 2.0 * p.kb2 * d[1] * d[2] + p.kb3 * d[2] * d[2])
}

/// Internal elastic force `f = −∂U/∂q` (N, N, N·m per local DOF); returns `U`.
pub fn elastic_forces(p: &ElementProps, q: &[f64; 6], out: &mut [f64; 6]) -> f64 {
    let k = kinematics(p, q);
    let g = local_tangent(p, &k.d, &[0.0; 3]).g;
    map_back(&k, &g, out);
    strain_energy(p, &k.d)
}

/// The element's response in eq. (6)'s deformation space at `d` with rate
/// `ḋ`: what the forces and the tangent need of the strain measure.
#[derive(Clone, Copy, Debug)]
pub struct LocalTangent {
    /// `∂U/∂d` with the β-damping, `Φᵀ·K·(d_c + β·ḋ_c)` (`K·(d + β·ḋ)` for
    /// eq. 6): the force is `−Jᵀ·g`.
    pub g: [f64; 3],
    /// `Φᵀ·K·Φ + Σ_s (K·(d_c + β·ḋ_c))_s·∂²φ_s/∂d²` (`K` for eq. 6).
    pub stiffness: [[f64; 3]; 3],
    /// `Φᵀ·K·Φ`, what the β-damping's rate sees (`K` for eq. 6).
    pub damping: [[f64; 3]; 3],
}

/// [`LocalTangent`] of element `p` at deformation `d` (eq. 6) and rate `dd`.
pub fn local_tangent(p: &ElementProps, d: &[f64; 3], dd: &[f64; 3]) -> LocalTangent {
    let kl = p.local_stiffness();
    match p.strain {
        AxialStrain::Paper => {
            let (ge, gd) = (p.local_forces(d), p.local_forces(dd));
            LocalTangent {
                g: std::array::from_fn(|r| ge[r] + p.beta * gd[r]),
                stiffness: kl,
                damping: kl,
            }
        }
        AxialStrain::Chord => {
            let lf = p.lf();
            let (dc, phi) = chord_map(lf, d);
            let ddc: [f64; 3] = std::array::from_fn(|r| (0..3).map(|c| phi[r][c] * dd[c]).sum());
            let (ge, gd) = (p.local_forces(&dc), p.local_forces(&ddc));
            let gc: [f64; 3] = std::array::from_fn(|r| ge[r] + p.beta * gd[r]);
            let hc = chord_hessian(lf, d);
            let mut tangent = LocalTangent {
                g: std::array::from_fn(|c| (0..3).map(|r| phi[r][c] * gc[r]).sum()),
                stiffness: [[0.0; 3]; 3],
                damping: [[0.0; 3]; 3],
            };
            for a in 0..3 {
                for b in 0..3 {
                    let mut s = 0.0;
                    for r in 0..3 {
                        for c in 0..3 {
                            s += phi[r][a] * kl[r][c] * phi[c][b];
                        }
                    }
                    tangent.damping[a][b] = s;
                    tangent.stiffness[a][b] = s + gc[0] * hc[0][a][b] + gc[1] * hc[1][a][b];
                }
            }
            tangent
        }
    }
}

/// The chord measure of an eq.-(6) deformation `d` of a flexible part of
/// length `lf` (see the module's documentation): `d_c = φ(d)` (m, m, rad)
/// and its Jacobian `Φ = ∂φ/∂d` (rows d_c, columns du, dv, dθ).
#[inline(always)]
pub fn chord_map<T: Lane>(lf: T, d: &[T; 3]) -> ([T; 3], [[T; 3]; 3]) {
    let (a, b, r) = (lf + d[0], d[1], d[2]);
    let l2 = a * a + b * b;
    let l = l2.sqrt();
    let psi = b.atan2(a);
    let (la, lb) = (a / l, b / l);
    let (pa, pb) = (-b / l2, a / l2);
    let c = lf * T::splat(1.0 / 30.0);
    let (three, zero, one) = (T::splat(3.0), T::splat(0.0), T::splat(1.0));
    let bend = three * psi * psi - three * psi * r + T::splat(2.0) * r * r;
    let b_psi = T::splat(6.0) * psi - three * r;
    let b_r = T::splat(4.0) * r - three * psi;
    (
        [l - lf + c * bend, lf * psi, r],
        [
            [la + c * b_psi * pa, lb + c * b_psi * pb, c * b_r],
            [lf * pa, lf * pb, zero],
            [zero, zero, one],
        ],
    )
}

/// Second derivatives `∂²φ_s/∂d²` (3×3, `s` = 0, 1; `φ_2 = dθ` is linear) of
/// the chord measure [`chord_map`].
pub fn chord_hessian(lf: f64, d: &[f64; 3]) -> [[[f64; 3]; 3]; 2] {
    let (a, b, r) = (lf + d[0], d[1], d[2]);
    let l2 = a * a + b * b;
    let l = l2.sqrt();
    let (l3, l4) = (l2 * l, l2 * l2);
    let psi = b.atan2(a);
    let (pa, pb) = (-b / l2, a / l2);
    // ℓ's and ψ's second derivatives in (a, b)
    let (laa, lab, lbb) = (b * b / l3, -a * b / l3, a * a / l3);
    let (paa, pab, pbb) = (2.0 * a * b / l4, (b * b - a * a) / l4, -2.0 * a * b / l4);
    let c = lf / 30.0;
    let b_psi = 6.0 * psi - 3.0 * r;
    let h0 = [
        [
            laa + c * (6.0 * pa * pa + b_psi * paa),
            lab + c * (6.0 * pa * pb + b_psi * pab),
            -3.0 * c * pa,
        ],
        [
            lab + c * (6.0 * pa * pb + b_psi * pab),
            lbb + c * (6.0 * pb * pb + b_psi * pbb),
            -3.0 * c * pb,
        ],
        [-3.0 * c * pa, -3.0 * c * pb, 4.0 * c],
    ];
    let h1 = [
        [lf * paa, lf * pab, 0.0],
        [lf * pab, lf * pbb, 0.0],
        [0.0, 0.0, 0.0],
    ];
    [h0, h1]
}

/// Elastic plus stiffness-proportional damping force, `−Jᵀ·K·(d + β·ḋ)`.
/// Returns `(U, P_β)`: strain energy (J) and the power dissipated by the
/// β-damping, `β·ḋᵀ·K·ḋ ≥ 0` (W).
#[inline(always)]
pub fn stiffness_and_damping_forces(
    p: &ElementProps,
    k: &Kinematics,
    qd: &[f64; 6],
    out: &mut [f64; 6],
) -> (f64, f64) {
    let dd = deformation_rate(k, qd);
    let lt = local_tangent(p, &k.d, &dd);
    map_back(k, &lt.g, out);
    // β·ḋ_cᵀ·K·ḋ_c = β·ḋᵀ·(Φᵀ·K·Φ)·ḋ
    let kdd: [f64; 3] = std::array::from_fn(|r| (0..3).map(|c| lt.damping[r][c] * dd[c]).sum());
    let pdiss = p.beta * (dd[0] * kdd[0] + dd[1] * kdd[1] + dd[2] * kdd[2]);
    (strain_energy(p, &k.d), pdiss)
}

/// Second derivatives `∂²du/∂q²`, `∂²dv/∂q²` (6×6 each) of the deformation
/// (eq. 6); `dθ` is linear in q.
pub fn deformation_hessian(p: &ElementProps, k: &Kinematics) -> [[[f64; 6]; 6]; 2] {
    let (ci, si) = (k.ci, k.si);
    let lrr = p.lrr;
    let mut h = [[[0.0; 6]; 6]; 2];
    // ∂²/∂θi²  = −(w_u, w_v)
    h[0][2][2] = -k.wu;
    h[1][2][2] = -k.wv;
    // ∂²/∂θi∂x_j = (−s_i, −c_i), ∂²/∂θi∂y_j = (c_i, −s_i); the r_i terms are opposite.
    let dxj = [-si, -ci];
    let dyj = [ci, -si];
    for m in 0..2 {
        h[m][2][3] = dxj[m];
        h[m][3][2] = dxj[m];
        h[m][2][4] = dyj[m];
        h[m][4][2] = dyj[m];
        h[m][2][0] = -dxj[m];
        h[m][0][2] = -dxj[m];
        h[m][2][1] = -dyj[m];
        h[m][1][2] = -dyj[m];
    }
    // ∂²/∂θi∂θj = −L_rr (cos φ, sin φ); ∂²/∂θj² = L_rr (cos φ, sin φ)
    let hij = [-lrr * k.cphi, -lrr * k.sphi];
    for m in 0..2 {
        h[m][2][5] = hij[m];
        h[m][5][2] = hij[m];
        h[m][5][5] = -hij[m];
    }
    h
}

/// Tangent stiffness `K_t = ∂(Jᵀ·g)/∂q = Jᵀ·K·J + g_u·∂²du/∂q² + g_v·∂²dv/∂q²`
/// (symmetric, 6×6): the negative Jacobian of [`elastic_forces`]; for the
/// chord measure `K` and `g` are [`LocalTangent`]'s.
pub fn tangent_stiffness(p: &ElementProps, q: &[f64; 6]) -> [[f64; 6]; 6] {
    let k = kinematics(p, q);
    let lt = local_tangent(p, &k.d, &[0.0; 3]);
    let (g, kl) = (lt.g, lt.stiffness);
    let mut kt = [[0.0; 6]; 6];
    for a in 0..6 {
        for b in 0..6 {
            let mut s = 0.0;
            for r in 0..3 {
                for c in 0..3 {
                    s += k.jac[r][a] * kl[r][c] * k.jac[c][b];
                }
            }
            kt[a][b] = s;
        }
    }
    let h = deformation_hessian(p, &k);
    for a in 0..6 {
        for b in 0..6 {
            kt[a][b] += g[0] * h[0][a][b] + g[1] * h[1][a][b];
        }
    }
    kt
}

/// One element's block of the implicit iteration matrix,
/// `m + c_q·K + c_v·C` (6×6, symmetrized) at coordinates `q` and velocities
/// `v`: the global mass `m` (eqs. 2–4, from the local `me`); the
/// Rayleigh damping matrix `C = α·m + β·Jᵀ·K_l·J` (eqs. 10–14); and
/// `K = −∂f/∂q` of the elastic and β-damping forces `f = −Jᵀ·K_l·(d + β·ḋ)`,
///
/// ```text
/// K = Jᵀ·K_l·J + Σ_r (g + β·K_l·ḋ)_r·∂²d_r/∂q² + β·Jᵀ·K_l·D,
/// D_rb = Σ_c ∂²d_r/∂q_b∂q_c·v_c
/// ```
///
/// (the last term is the change of the deformation rate `J·v` with the
/// coordinates: with the huge axial stiffness of the paper's links, the one
/// that matters when an element rotates). The derivatives of `α·m·v` and
/// `m·ẍ` with respect to the angle are left out, and the block is
/// symmetrized: an approximation for modified Newton, which the exact matrix
/// backs up. For the chord measure `K_l` is [`LocalTangent`]'s (the
/// derivative of `Φ` in the damping's rate is left out too).
pub fn iteration_block(
    p: &ElementProps,
    me: &[[f64; 6]; 6],
    q: &[f64; 6],
    v: &[f64; 6],
    (c_q, c_v): (f64, f64),
) -> [[f64; 6]; 6] {
    let k = kinematics(p, q);
    let m = global_mass(me, k.ci, k.si);
    let h = deformation_hessian(p, &k);
    let rate = deformation_rate(&k, v);
    let lt = local_tangent(p, &k.d, &rate);
    let (ks, kc, gs) = (lt.stiffness, lt.damping, lt.g);
    // D = ∂(J·v)/∂q, rows du and dv (dθ is linear)
    let mut d = [[0.0; 6]; 3];
    for r in 0..2 {
        for b in 0..6 {
            d[r][b] = (0..6).map(|c| h[r][b][c] * v[c]).sum();
        }
    }
    let mut out = [[0.0; 6]; 6];
    for a in 0..6 {
        for b in 0..6 {
            let (mut jks, mut jkj, mut jkd) = (0.0, 0.0, 0.0);
            for r in 0..3 {
                for c in 0..3 {
                    jks += k.jac[r][a] * ks[r][c] * k.jac[c][b];
                    jkj += k.jac[r][a] * kc[r][c] * k.jac[c][b];
                    jkd += k.jac[r][a] * kc[r][c] * d[c][b];
                }
            }
            let stiffness = jks + gs[0] * h[0][a][b] + gs[1] * h[1][a][b] + p.beta * jkd;
            let damping = p.alpha * m[a][b] + p.beta * jkj;
            out[a][b] = m[a][b] + c_q * stiffness + c_v * damping;
        }
    }
    for a in 0..6 {
        for b in 0..a {
            let s = 0.5 * (out[a][b] + out[b][a]);
            out[a][b] = s;
            out[b][a] = s;
        }
    }
    out
}

/// The consistent mass matrix `[m]_e` of eq. (3) in element axes (kg, kg·m, kg·m²).
pub fn local_mass(p: &ElementProps) -> [[f64; 6]; 6] {
    let l = p.leo;
    let m = p.rho * l;
    let a = 13.0 / 35.0;
    let b = 11.0 * l / 210.0;
    let c = l * l / 105.0;
    let d = 9.0 / 70.0;
    let e = 13.0 * l / 420.0;
    let f = l * l / 140.0;
    let raw = [
        [1.0 / 3.0, 0.0, 0.0, 1.0 / 6.0, 0.0, 0.0],
        [0.0, a, b, 0.0, d, -e],
        [0.0, b, c, 0.0, e, -f],
        [1.0 / 6.0, 0.0, 0.0, 1.0 / 3.0, 0.0, 0.0],
        [0.0, d, e, 0.0, a, -b],
        [0.0, -e, -f, 0.0, -b, c],
    ];
    let mut out = [[0.0; 6]; 6];
    for r in 0..6 {
        for c2 in 0..6 {
            out[r][c2] = m * raw[r][c2];
        }
    }
    out
}

/// Global element mass `m = Rᵀ·[m]_e·R` (eqs. 2–4) for first-node angle with
/// cosine `c` and sine `s`. `me` is [`local_mass`] of the element.
///
/// `R` is block-diagonal with the 2×2 rotation `[[c, s], [−s, c]]` on each
/// node's (x, y) and 1 on θ. Written in closed form for the sparsity of eq. (3)
/// (no u–v, u–θ coupling): a node pair's translational block
/// `diag(p, q)` becomes `[[p c² + q s², (p − q) c s], [(p − q) c s, p s² + q c²]]`
/// and a v–θ entry `w` becomes `(−s w, c w)` on (x, y). About 40 flops
/// instead of the ~430 of the two dense products (checked against them in
/// `tests/element.rs`).
#[inline(always)]
pub fn global_mass(me: &[[f64; 6]; 6], c: f64, s: f64) -> [[f64; 6]; 6] {
    let mut out = [[0.0; 6]; 6];
    for a in [0usize, 3] {
        for b in [0usize, 3] {
            let blk = rotated_block(me, a, b, c, s);
            for r in 0..3 {
                out[a + r][b..b + 3].copy_from_slice(&blk[r]);
            }
        }
    }
    out
}

/// The 3×3 block of [`global_mass`] at rows `a..a+3`, columns `b..b+3`
/// (`a, b` ∈ {0, 3}: the node pair (i, i), (i, j), (j, i) or (j, j)).
#[inline(always)]
pub fn rotated_block<T: Lane>(me: &[[T; 6]; 6], a: usize, b: usize, c: T, s: T) -> [[T; 3]; 3] {
    let (cc, ss, cs) = (c * c, s * s, c * s);
    let (p, q) = (me[a][b], me[a + 1][b + 1]);
    let pq = (p - q) * cs;
    let (w1, w2) = (me[a + 1][b + 2], me[a + 2][b + 1]);
    [
        [p * cc + q * ss, pq, -s * w1],
        [pq, p * ss + q * cc, c * w1],
        [-s * w2, c * w2, me[a + 2][b + 2]],
    ]
}

/// `ẋᵀ·(∂m/∂θ_i)·ẋ` for the element mass of [`global_mass`] and element
/// velocities `qd`. Because `m` depends on the first node's angle and the
/// paper neglects the velocity-dependent inertia terms, the kinetic energy
/// obeys `d(½ẋᵀmẋ)/dt = ẋᵀ·F + ½·θ̇_i·ẋᵀ(∂m/∂θ_i)ẋ`: this is the power of that
/// second term, integrated as `neglected_inertia_work` to close the energy
/// balance. Closed form for the sparsity of eq. (3) (see [`global_mass`]).
#[inline(always)]
pub fn mass_derivative_form(me: &[[f64; 6]; 6], c: f64, s: f64, qd: &[f64; 6]) -> f64 {
    let (c2s2, cs2) = (c * c - s * s, 2.0 * c * s);
    let mut e = 0.0;
    for a in [0usize, 3] {
        for b in [0usize, 3] {
            let (p, q) = (me[a][b], me[a + 1][b + 1]);
            let (dxx, dxy, dyy) = ((q - p) * cs2, (p - q) * c2s2, (p - q) * cs2);
            e += qd[a] * (dxx * qd[b] + dxy * qd[b + 1])
                + qd[a + 1] * (dxy * qd[b] + dyy * qd[b + 1]);
            let w = me[a + 1][b + 2];
            e += (-c * w * qd[a] - s * w * qd[a + 1]) * qd[b + 2];
            let w = me[a + 2][b + 1];
            e += qd[a + 2] * (-c * w * qd[b] - s * w * qd[b + 1]);
        }
    }
    e
}

/// The forces and powers one RK4 stage needs from one element (or, with
/// `T` = [`crate::lanes::F2`], from two), computed together in the element
/// axes of node *i* (the frame in which eq. 3's mass is sparse). The mass
/// itself is [`global_mass`].
#[derive(Clone, Copy, Debug)]
pub struct StageTerms<T = f64> {
    /// Force on the six local DOFs: elastic and β-damping `−Jᵀ·K·(d + β·ḋ)`
    /// plus α-damping `−α·m·ẋ` (N, N, N·m).
    pub force: [T; 6],
    /// Dissipated power `β·ḋᵀ·K·ḋ + α·ẋᵀ·m·ẋ` (W).
    pub dissipated: T,
    /// Power of the neglected velocity-dependent inertia
    /// `½·θ̇_i·ẋᵀ·(∂m/∂θ_i)·ẋ` (W), as [`mass_derivative_form`].
    pub neglected: T,
}

/// The entries `(row, column)` of eq. (3)'s local mass that
/// [`stage_kernel`] reads, in the order of [`KernelConsts::me`].
pub const KERNEL_MASS_ENTRIES: [(usize, usize); 20] = [
    (0, 0),
    (0, 3),
    (1, 1),
    (1, 2),
    (1, 4),
    (1, 5),
    (2, 1),
    (2, 2),
    (2, 4),
    (2, 5),
    (3, 0),
    (3, 3),
    (4, 1),
    (4, 2),
    (4, 4),
    (4, 5),
    (5, 1),
    (5, 2),
    (5, 4),
    (5, 5),
];

/// What [`stage_kernel`] reads of an element: its constants and the local
/// mass entries [`KERNEL_MASS_ENTRIES`], as `f64` for one element or
/// [`crate::lanes::F2`] for two.
#[derive(Clone, Copy, Debug)]
pub struct KernelConsts<T> {
    /// `L_eo` (m).
    pub leo: T,
    /// `L_rr` (m).
    pub lrr: T,
    /// `L_f` (m).
    pub lf: T,
    /// `K_a` (N/m).
    pub ka: T,
    /// `K_b1` (N/m).
    pub kb1: T,
    /// `K_b2` (N).
    pub kb2: T,
    /// `K_b3` (N·m).
    pub kb3: T,
    /// α (1/s).
    pub alpha: T,
    /// β (s).
    pub beta: T,
    /// Local mass entries (kg, kg·m, kg·m²).
    pub me: [T; 20],
}

impl KernelConsts<f64> {
    /// The constants of one element with local mass `me`.
    #[inline(always)]
    pub fn of(p: &ElementProps, me: &[[f64; 6]; 6]) -> KernelConsts<f64> {
        KernelConsts {
            leo: p.leo,
            lrr: p.lrr,
            lf: p.lf(),
            ka: p.ka,
            kb1: p.kb1,
            kb2: p.kb2,
            kb3: p.kb3,
            alpha: p.alpha,
            beta: p.beta,
            me: KERNEL_MASS_ENTRIES.map(|(a, b)| me[a][b]),
        }
    }
}

/// The fused stage kernel of one element: [`stage_kernel`] for `f64`.
#[inline(always)]
pub fn stage_terms(
    p: &ElementProps,
    me: &[[f64; 6]; 6],
    q: &[f64; 6],
    qd: &[f64; 6],
    csi: (f64, f64),
    csj: (f64, f64),
) -> StageTerms {
    let k = &KernelConsts::of(p, me);
    match p.strain {
        AxialStrain::Paper => stage_kernel::<f64, PaperStrain>(k, q, qd, csi, csj),
        AxialStrain::Chord => stage_kernel::<f64, ChordStrain>(k, q, qd, csi, csj),
    }
}

/// What [`stage_kernel`] needs of a strain measure: from eq. (6)'s
/// deformation `d` and its rate `ḋ`, the generalized force `g` (the force is
/// `−Jᵀ·g`) and the power of the β-damping. A type per measure, so that the
/// kernel is monomorphic in it.
pub trait StrainMeasure {
    /// The scenario's name of the measure.
    const MEASURE: AxialStrain;
    /// `(g, P_β)`.
    fn local<T: Lane>(k: &KernelConsts<T>, d: &[T; 3], dd: &[T; 3]) -> ([T; 3], T);
}

/// Eq. (6): `g = K·(d + β·ḋ)`, `P_β = β·ḋᵀ·K·ḋ`.
#[derive(Clone, Copy, Debug)]
pub struct PaperStrain;

/// The chord measure: `g = Φᵀ·K·(d_c + β·ḋ_c)`, `P_β = β·ḋ_cᵀ·K·ḋ_c` with
/// `ḋ_c = Φ·ḋ` ([`chord_map`]).
#[derive(Clone, Copy, Debug)]
pub struct ChordStrain;

/// `K·d` with eq. (9)'s constants, as [`ElementProps::local_forces`].
#[inline(always)]
fn kernel_forces<T: Lane>(k: &KernelConsts<T>, d: &[T; 3]) -> [T; 3] {
    [
        k.ka * d[0],
        k.kb1 * d[1] - k.kb2 * d[2],
        -k.kb2 * d[1] + k.kb3 * d[2],
    ]
}

impl StrainMeasure for PaperStrain {
    const MEASURE: AxialStrain = AxialStrain::Paper;
    #[inline(always)]
    fn local<T: Lane>(k: &KernelConsts<T>, d: &[T; 3], dd: &[T; 3]) -> ([T; 3], T) {
        let ge = kernel_forces(k, d);
        let gd = kernel_forces(k, dd);
        let g = [
            ge[0] + k.beta * gd[0],
            ge[1] + k.beta * gd[1],
            ge[2] + k.beta * gd[2],
        ];
        let pbeta = k.beta * (dd[0] * gd[0] + dd[1] * gd[1] + dd[2] * gd[2]);
        (g, pbeta)
    }
}

impl StrainMeasure for ChordStrain {
    const MEASURE: AxialStrain = AxialStrain::Chord;
    #[inline(always)]
    fn local<T: Lane>(k: &KernelConsts<T>, d: &[T; 3], dd: &[T; 3]) -> ([T; 3], T) {
        let (dc, phi) = chord_map(k.lf, d);
        let ddc: [T; 3] = std::array::from_fn(
            #[inline(always)]
            |r| phi[r][0] * dd[0] + phi[r][1] * dd[1] + phi[r][2] * dd[2],
        );
        let ge = kernel_forces(k, &dc);
        let gd = kernel_forces(k, &ddc);
        // closures on lanes are inlined: they would not inherit the AVX of
        // the function the lanes run in (crate::lanes::F4)
        let gc: [T; 3] = std::array::from_fn(
            #[inline(always)]
            |r| ge[r] + k.beta * gd[r],
        );
        let g = std::array::from_fn(
            #[inline(always)]
            |c| phi[0][c] * gc[0] + phi[1][c] * gc[1] + phi[2][c] * gc[2],
        );
        let pbeta = k.beta * (ddc[0] * gd[0] + ddc[1] * gd[1] + ddc[2] * gd[2]);
        (g, pbeta)
    }
}

/// The fused stage kernel: [`kinematics_sc`],
/// [`stiffness_and_damping_forces`], the α-damping force and
/// [`mass_derivative_form`] in one pass. The velocities are rotated once into
/// the element axes, `u = R·ẋ`; there `w = [m]_e·u` gives the α-force
/// `−α·Rᵀ·w`, the power `α·u·w`, the deformation rate
/// `ḋ = (u_j − u_i + …)` of eq. (11) and, since `∂R/∂θ·ẋ = (u_v, −u_u, 0)` per
/// node, `ẋᵀ·(∂m/∂θ_i)·ẋ = 2·Σ_nodes (u_v·w_u − u_u·w_v)`. Checked against the
/// separate kernels in `tests/element.rs`.
///
/// Generic over the number type: `f64` for one element, or
/// [`crate::lanes::F2`] for two at once with the very same operations in
/// each lane (so the two give bit-identical results).
#[inline(always)]
pub fn stage_kernel<T: Lane, S: StrainMeasure>(
    k: &KernelConsts<T>,
    q: &[T; 6],
    qd: &[T; 6],
    (ci, si): (T, T),
    (cj, sj): (T, T),
) -> StageTerms<T> {
    let [m00, m03, m11, m12, m14, m15, m21, m22, m24, m25, m30, m33, m41, m42, m44, m45, m51, m52, m54, m55] =
        k.me;
    // velocities in the element axes of node i
    let u = [
        ci * qd[0] + si * qd[1],
        -si * qd[0] + ci * qd[1],
        qd[2],
        ci * qd[3] + si * qd[4],
        -si * qd[3] + ci * qd[4],
        qd[5],
    ];
    // w = [m]_e·u with eq. (3)'s sparsity (no u–v, u–θ coupling)
    let w = [
        m00 * u[0] + m03 * u[3],
        m11 * u[1] + m12 * u[2] + m14 * u[4] + m15 * u[5],
        m21 * u[1] + m22 * u[2] + m24 * u[4] + m25 * u[5],
        m30 * u[0] + m33 * u[3],
        m41 * u[1] + m42 * u[2] + m44 * u[4] + m45 * u[5],
        m51 * u[1] + m52 * u[2] + m54 * u[4] + m55 * u[5],
    ];
    let uw = u[0] * w[0] + u[1] * w[1] + u[2] * w[2] + u[3] * w[3] + u[4] * w[4] + u[5] * w[5];
    let form = T::splat(2.0) * ((u[1] * w[0] - u[0] * w[1]) + (u[4] * w[3] - u[3] * w[4]));
    // eq. (6)
    let wx = q[3] - q[0] - k.lrr * cj;
    let wy = q[4] - q[1] - k.lrr * sj;
    let wu = ci * wx + si * wy;
    let wv = -si * wx + ci * wy;
    let d = [wu + k.lrr - k.leo, wv, q[5] - q[2]];
    let cphi = ci * cj + si * sj;
    let sphi = ci * sj - si * cj;
    // eq. (11): ḋ = J·ẋ
    let dd = [
        (u[3] - u[0]) + wv * u[2] + k.lrr * sphi * u[5],
        (u[4] - u[1]) - wu * u[2] - k.lrr * cphi * u[5],
        u[5] - u[2],
    ];
    // g = K·(d + β·ḋ) through the strain measure
    let (g, pbeta) = S::local(k, &d, &dd);
    let a = k.alpha;
    // forces in the element axes on the translations, then rotated back
    let (fi0, fi1) = (g[0] - a * w[0], g[1] - a * w[1]);
    let (fj0, fj1) = (-g[0] - a * w[3], -g[1] - a * w[4]);
    let force = [
        ci * fi0 - si * fi1,
        si * fi0 + ci * fi1,
        -wv * g[0] + wu * g[1] + g[2] - a * w[2],
        ci * fj0 - si * fj1,
        si * fj0 + ci * fj1,
        -k.lrr * (sphi * g[0] - cphi * g[1]) - g[2] - a * w[5],
    ];
    StageTerms {
        force,
        dissipated: pbeta + a * uw,
        neglected: T::splat(0.5) * u[2] * form,
    }
}
