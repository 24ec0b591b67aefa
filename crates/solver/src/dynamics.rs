//! Equations of motion in reduced coordinates (eq. 1):
//! `M_r(q)·q̈ = Tᵀ·F(x, ẋ, t)` with `M_r = Tᵀ·M(x)·T`, `x = T·q + x_fixed`.
//!
//! [`accelerations`] is the right-hand side evaluated once per RK4 stage: it
//! expands the reduced state to nodal coordinates, computes each node's sine
//! and cosine once, assembles element masses (eqs. 2–4) into the fixed-sparsity
//! reduced matrix, adds element elastic and damping forces (eqs. 6–14, gradient
//! form — see [`crate::element`]) and the external loads, factors and solves.
//! It also returns the external, dissipated and neglected-inertia powers,
//! integrated beside the state to close the energy balance. All buffers live in a [`Workspace`]
//! owned by the run; nothing allocates here.

use crate::element::{
    global_mass, kinematics_sc, rotated_block, ChordStrain, PaperStrain, StageTerms, StrainMeasure,
};
use crate::error::SolverError;
use crate::lanes::{pair_terms_of, ElementPair, F2};
use crate::linalg::MassMatrix;
use crate::model::{Model, FIXED};
use crate::scenario::AxialStrain;

/// Scratch buffers of one run, sized once from its model.
#[derive(Debug)]
pub struct Workspace {
    /// Reduced mass matrix and its factor.
    pub mass: MassMatrix,
    /// Full coordinates.
    pub x: Vec<f64>,
    /// Full velocities.
    pub xd: Vec<f64>,
    /// (cos θ, sin θ) of each node.
    pub cs: Vec<(f64, f64)>,
    /// Per node, an angle `θ_b` and its (cos, sin) from the library
    /// functions: nearby angles are evaluated from it (see [`sin_cos_near`]).
    pub cs_base: Vec<(f64, f64, f64)>,
    /// Accelerations `g̈(t)` of the prescribed motions, full coordinates.
    pub gdd: Vec<f64>,
    /// Full accelerations `ẍ = T·q̈ + g̈` (filled only with prescribed motions).
    pub xdd: Vec<f64>,
    /// Element masses and forces of the last evaluation (prescribed motions only).
    pub elem: Vec<([[f64; 6]; 6], [f64; 6])>,
    /// Torque of each actuator at the last evaluation: the constraint reaction
    /// for motion actuators (N·m), NaN for the others.
    pub motion_tau: Vec<f64>,
    /// The conventional formulation's constraint solve (empty otherwise).
    pub dae: crate::dae::DaeWork,
}

impl Workspace {
    /// Buffers for `model`.
    pub fn new(model: &Model) -> Workspace {
        let n = model.n_red();
        let nf = model.mesh.n_full();
        Workspace {
            mass: MassMatrix::for_elements(
                model.settings.mass_solver,
                n,
                model.reduction.bandwidth,
                &model.reduction.blocks,
                &model.reduction.element_dofs,
            ),
            x: model.reduction.fixed_value.clone(),
            xd: vec![0.0; nf],
            cs: (0..model.mesh.nodes.len())
                .map(|k| {
                    let (s, c) = model.reduction.fixed_value[3 * k + 2].sin_cos();
                    (c, s)
                })
                .collect(),
            cs_base: vec![(f64::NAN, 1.0, 0.0); model.mesh.nodes.len()],
            gdd: vec![0.0; nf],
            xdd: vec![0.0; nf],
            elem: if model.reduction.driven.is_empty() {
                Vec::new()
            } else {
                vec![([[0.0; 6]; 6], [0.0; 6]); model.mesh.elements.len()]
            },
            motion_tau: vec![f64::NAN; model.actuators.len()],
            dae: crate::dae::DaeWork::new(model),
        }
    }
}

/// Powers that enter the energy balance (W).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Powers {
    /// Power of the external loads, `F_ext·ẋ`.
    pub external: f64,
    /// Power dissipated by Rayleigh damping, `α·ẋᵀ·m·ẋ + β·ḋᵀ·K·ḋ` (≥ 0).
    pub dissipated: f64,
    /// Power of the neglected velocity-dependent inertia, `½·ẋᵀ·Ṁ·ẋ`
    /// (see [`crate::element::mass_derivative_form`]).
    pub neglected_inertia: f64,
}

/// The six local coordinates of element `(node_i, node_j)` from full ones.
#[inline(always)]
pub fn element_coords(node_i: usize, node_j: usize, x: &[f64]) -> [f64; 6] {
    [
        x[3 * node_i],
        x[3 * node_i + 1],
        x[3 * node_i + 2],
        x[3 * node_j],
        x[3 * node_j + 1],
        x[3 * node_j + 2],
    ]
}

/// Fills `ws.x`, `ws.xd` and `ws.cs` from the reduced state at time `t`:
/// `x = T·q + x_fixed + g(t)`, `ẋ = T·q̇ + ġ(t)` (`g` from prescribed motions).
/// The fixed coordinates and the angles that never change were written when
/// the workspace was made; only the free and driven ones are written here.
/// Compiled for AVX where the processor has it
/// (`lanes::avx_detected`).
#[inline(always)]
pub fn expand_state(model: &Model, ws: &mut Workspace, t: f64, q: &[f64], qd: &[f64]) {
    #[cfg(target_arch = "x86_64")]
    if crate::lanes::avx_detected() {
        // SAFETY: the processor has AVX
        return unsafe { expand_state_avx(model, ws, t, q, qd) };
    }
    expand_state_any(model, ws, t, q, qd)
}

/// [`expand_state`] compiled for AVX, out of line.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
#[inline(never)]
fn expand_state_avx(model: &Model, ws: &mut Workspace, t: f64, q: &[f64], qd: &[f64]) {
    expand_state_any(model, ws, t, q, qd)
}

/// [`expand_state`]'s body.
#[inline(always)]
fn expand_state_any(model: &Model, ws: &mut Workspace, t: f64, q: &[f64], qd: &[f64]) {
    let red = &model.reduction;
    // free nodes' three coordinates, and their angles' (cos, sin), in one
    // pass over each run of nodes (value by value: no library copy of a few
    // values, and no bounds check per node)
    let (xn, vn) = (ws.x.as_chunks_mut::<3>().0, ws.xd.as_chunks_mut::<3>().0);
    for &(k, r, n) in &red.free_node_runs {
        let (k, r, n) = (k as usize, r as usize, n as usize);
        let (p, v) = (&q[r..r + 3 * n], &qd[r..r + 3 * n]);
        let source = p.as_chunks::<3>().0.iter().zip(v.as_chunks::<3>().0);
        let nodes = xn[k..k + n]
            .iter_mut()
            .zip(&mut vn[k..k + n])
            .zip(ws.cs[k..k + n].iter_mut().zip(&mut ws.cs_base[k..k + n]));
        for (((x, xd), (cs, base)), (p, v)) in nodes.zip(source) {
            *x = *p;
            *xd = *v;
            *cs = sin_cos_near(p[2], base);
        }
    }
    for &(d, r, n) in &red.free_runs {
        let (d, r, n) = (d as usize, r as usize, n as usize);
        ws.x[d..d + n].copy_from_slice(&q[r..r + n]);
        ws.xd[d..d + n].copy_from_slice(&qd[r..r + n]);
    }
    for &(d, i) in &red.driven {
        if let Some(m) = &model.actuators[i].motion {
            let (p, dp, _) = m.eval(t);
            let r = red.full_to_red[d];
            let (x0, v0) = if r == FIXED {
                (red.fixed_value[d], 0.0)
            } else {
                (q[r as usize], qd[r as usize])
            };
            ws.x[d] = x0 + p;
            ws.xd[d] = v0 + dp;
        }
    }
    for &k in &red.varying_angles {
        let k = k as usize;
        ws.cs[k] = sin_cos_near(ws.x[3 * k + 2], &mut ws.cs_base[k]);
    }
}

/// Largest `|θ − θ_b|` (rad) that [`sin_cos_near`] evaluates from the base.
pub const NEAR_ANGLE: f64 = 1e-3;

/// (cos θ, sin θ), from the base `(θ_b, cos θ_b, sin θ_b)` when
/// `δ = θ − θ_b` is within [`NEAR_ANGLE`]:
/// `cos θ = cos θ_b·cos δ − sin θ_b·sin δ`, `sin θ = sin θ_b·cos δ + cos θ_b·sin δ`
/// with `sin δ = δ − δ³/6 + δ⁵/120` and `cos δ = 1 − δ²/2 + δ⁴/24`, whose
/// truncation errors (δ⁷/5040, δ⁶/720 < 2e-21) are far below rounding; the
/// result is within a few ulp of the library's (tested). Otherwise the library
/// `sin_cos` is called and `θ` becomes the base. During a run the angles of
/// the four RK4 stages differ by `h·θ̇`, so the library is called only when an
/// angle has moved by more than a milliradian.
#[inline(always)]
pub fn sin_cos_near(theta: f64, base: &mut (f64, f64, f64)) -> (f64, f64) {
    let d = theta - base.0;
    if d.abs() <= NEAR_ANGLE {
        let d2 = d * d;
        let sd = d * (1.0 - d2 * (1.0 / 6.0) * (1.0 - d2 * (1.0 / 20.0)));
        let cd = 1.0 - d2 * 0.5 * (1.0 - d2 * (1.0 / 12.0));
        let (cb, sb) = (base.1, base.2);
        (cb * cd - sb * sd, sb * cd + cb * sd)
    } else {
        let (s, c) = theta.sin_cos();
        *base = (theta, c, s);
        (c, s)
    }
}

/// `g̈(t)` of the prescribed motions into `ws.gdd` (full coordinates).
#[inline]
fn fill_gdd(model: &Model, ws: &mut Workspace, t: f64) {
    for &(d, i) in &model.reduction.driven {
        ws.gdd[d] = model.actuators[i]
            .motion
            .as_ref()
            .map_or(0.0, |m| m.eval(t).2);
    }
}

/// Reduced accelerations `q̈` at time `t`; returns the powers.
///
/// With prescribed motions `x = T·q + g(t)`, eq. (1) reduces to
/// `Tᵀ·M·T·q̈ = Tᵀ·(F − M·g̈)`.
///
/// The mass is assembled and factored before the forces are computed: the
/// factorization is a serial chain of dependent operations, and the force
/// kernels, which do not depend on it, then fill the processor's pipeline
/// while it runs.
///
/// Compiled for AVX where the processor has it
/// (`lanes::avx_detected`), as its hot callees are.
#[inline(always)]
pub fn accelerations(
    model: &Model,
    ws: &mut Workspace,
    t: f64,
    q: &[f64],
    qd: &[f64],
    qdd: &mut [f64],
) -> Result<Powers, SolverError> {
    #[cfg(target_arch = "x86_64")]
    if crate::lanes::avx_detected() {
        // SAFETY: the processor has AVX
        return unsafe { accelerations_avx(model, ws, t, q, qd, qdd) };
    }
    accelerations_any(model, ws, t, q, qd, qdd, false)
}

/// [`accelerations`] compiled for AVX.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
fn accelerations_avx(
    model: &Model,
    ws: &mut Workspace,
    t: f64,
    q: &[f64],
    qd: &[f64],
    qdd: &mut [f64],
) -> Result<Powers, SolverError> {
    accelerations_any(model, ws, t, q, qd, qdd, true)
}

/// [`accelerations`]' body; `avx`: whether this is its AVX copy.
#[inline(always)]
fn accelerations_any(
    model: &Model,
    ws: &mut Workspace,
    t: f64,
    q: &[f64],
    qd: &[f64],
    qdd: &mut [f64],
    avx: bool,
) -> Result<Powers, SolverError> {
    #[cfg(target_arch = "x86_64")]
    if avx {
        // SAFETY: `avx` holds only in the AVX copy
        unsafe { expand_state_avx(model, ws, t, q, qd) };
    } else {
        expand_state_any(model, ws, t, q, qd);
    }
    #[cfg(not(target_arch = "x86_64"))]
    expand_state_any(model, ws, t, q, qd);
    let driven = !model.reduction.driven.is_empty();
    if driven {
        fill_gdd(model, ws, t);
    }
    // eqs. (2)–(4): M_r = Tᵀ·M·T, then its factor. A clamped chain's blocks
    // are written once, in order (no clearing, no scatter).
    let chain = !driven && ws.mass.is_clamped_chain();
    if chain {
        let (cs, els, lm) = (&ws.cs, &model.mesh.elements, &model.local_mass);
        ws.mass.assemble_chain(
            #[inline(always)]
            |e| {
                let ((c, s), me) = (cs[els[e].node_i], &lm[e]);
                [
                    rotated_block(me, 0, 0, c, s),
                    rotated_block(me, 3, 3, c, s),
                    rotated_block(me, 3, 0, c, s),
                ]
            },
        );
    } else {
        assemble(model, ws, driven);
    }
    if !model.conventional.bodies.is_empty() {
        add_body_masses(model, ws);
    }
    let factored = ws.mass.factor();
    let mut dissipated = 0.0;
    let mut neglected_inertia = 0.0;
    // each node's (x, y, θ) as one array: one bounds check per node
    let (xn, vn) = (ws.x.as_chunks::<3>().0, ws.xd.as_chunks::<3>().0);
    let cs = &ws.cs[..];
    // Tᵀ·F, two elements at a time (crate::lanes)
    if chain {
        // reduced block k (node k + 1) = node j of element k + node i of
        // element k + 1, in that order, as the general scatter adds them
        let mut pending = [0.0; 3];
        for pair in &model.pairs {
            let terms = pair_stage_terms(pair, xn, vn, cs, avx);
            for l in 0..pair.count {
                let e = pair.element[l] as usize;
                let f: [f64; 6] = std::array::from_fn(|a| terms.force[a].0[l]);
                dissipated += terms.dissipated.0[l];
                neglected_inertia += terms.neglected.0[l];
                if e > 0 {
                    let k = &mut qdd[3 * (e - 1)..3 * e];
                    for a in 0..3 {
                        k[a] = pending[a] + f[a];
                    }
                }
                pending = [f[3], f[4], f[5]];
            }
        }
        let n = qdd.len();
        qdd[n - 3..].copy_from_slice(&pending);
    } else {
        qdd.iter_mut().for_each(|v| *v = 0.0);
        for pair in &model.pairs {
            let terms = pair_stage_terms(pair, xn, vn, cs, avx);
            for l in 0..pair.count {
                let e = pair.element[l] as usize;
                let dofs = &model.reduction.element_dofs[e];
                let mut fe: [f64; 6] = std::array::from_fn(|a| terms.force[a].0[l]);
                dissipated += terms.dissipated.0[l];
                neglected_inertia += terms.neglected.0[l];
                if driven {
                    let el = &model.mesh.elements[e];
                    ws.elem[e].1 = fe;
                    let me = &ws.elem[e].0;
                    let ge = element_coords(el.node_i, el.node_j, &ws.gdd);
                    if ge.iter().any(|&v| v != 0.0) {
                        for a in 0..6 {
                            fe[a] -= (0..6).map(|b| me[a][b] * ge[b]).sum::<f64>();
                        }
                    }
                }
                for a in 0..6 {
                    let r = dofs[a];
                    if r != FIXED {
                        qdd[r as usize] += fe[a];
                    }
                }
            }
        }
    }
    let (mut pe, pd) = external_forces(model, &ws.x, &ws.xd, t, |d, v| add_full(model, qdd, d, v));
    if !model.conventional.bodies.is_empty() {
        dissipated += body_forces(model, ws, |d, v| add_full(model, qdd, d, v));
    }
    factored?;
    ws.mass.solve_in_place(qdd);
    if model.constrained() {
        pe += crate::dae::constrain_accelerations(model, ws, t, qdd)?;
    }
    if driven {
        pe += motion_reactions(model, ws, t, qdd);
    }
    Ok(Powers {
        external: pe,
        dissipated: dissipated + pd,
        neglected_inertia,
    })
}

/// The force residual of eq. (1) at reduced accelerations `x`, for implicit
/// methods: `out = Tᵀ·(F(x, ẋ, t) − M(x)·(T·x + g̈))`, the mass acting element
/// by element (nothing is assembled or factored); returns the powers, as
/// [`accelerations`] does, the power of the prescribed motions included (their
/// torques, the reactions `M·ẍ − F` at the rotors, go to `ws.motion_tau`).
/// The proposed formulation only (no rigid bodies, no constraint equations).
pub fn force_residual(
    model: &Model,
    ws: &mut Workspace,
    t: f64,
    q: &[f64],
    qd: &[f64],
    x: &[f64],
    out: &mut [f64],
) -> Powers {
    debug_assert!(model.conventional.bodies.is_empty() && !model.constrained());
    expand_state(model, ws, t, q, qd);
    model.reduction.expand_rate(x, &mut ws.xdd);
    if !model.reduction.driven.is_empty() {
        fill_gdd(model, ws, t);
        for &(d, _) in &model.reduction.driven {
            ws.xdd[d] += ws.gdd[d];
        }
    }
    out.iter_mut().for_each(|v| *v = 0.0);
    let driven = &model.reduction.driven;
    for &(_, i) in driven {
        ws.motion_tau[i] = 0.0;
    }
    let (mut dissipated, mut neglected_inertia) = (0.0, 0.0);
    let (xn, vn) = (ws.x.as_chunks::<3>().0, ws.xd.as_chunks::<3>().0);
    for pair in &model.pairs {
        let terms = pair_stage_terms(pair, xn, vn, &ws.cs, false);
        for l in 0..pair.count {
            let e = pair.element[l] as usize;
            let el = &model.mesh.elements[e];
            let (c, s) = ws.cs[el.node_i];
            let me = global_mass(&model.local_mass[e], c, s);
            let ae = element_coords(el.node_i, el.node_j, &ws.xdd);
            dissipated += terms.dissipated.0[l];
            neglected_inertia += terms.neglected.0[l];
            let inertia = |a: usize| (0..6).map(|b| me[a][b] * ae[b]).sum::<f64>();
            for (a, &r) in model.reduction.element_dofs[e].iter().enumerate() {
                if r != FIXED {
                    out[r as usize] += terms.force[a].0[l] - inertia(a);
                }
            }
            for &(d, i) in driven {
                let a = match d / 3 {
                    n if n == el.node_i => d % 3,
                    n if n == el.node_j => 3 + d % 3,
                    _ => continue,
                };
                ws.motion_tau[i] += inertia(a) - terms.force[a].0[l];
            }
        }
    }
    let (x, xd, tau) = (&ws.x, &ws.xd, &mut ws.motion_tau);
    let (mut pe, pd) = external_forces(model, x, xd, t, |d, v| {
        add_full(model, out, d, v);
        for &(dd, i) in driven {
            if dd == d {
                tau[i] -= v;
            }
        }
    });
    for &(_, i) in driven {
        let dphi = model.actuators[i]
            .motion
            .as_ref()
            .map_or(0.0, |m| m.eval(t).1);
        pe += tau[i] * dphi;
    }
    Powers {
        external: pe,
        dissipated: dissipated + pd,
        neglected_inertia,
    }
}

/// General assembly of eqs. (2)–(4): each element's global mass scattered
/// into the cleared storage (kept in `ws.elem` with prescribed motions).
#[inline(always)]
fn assemble(model: &Model, ws: &mut Workspace, driven: bool) {
    ws.mass.clear();
    for (e, (el, dofs)) in model
        .mesh
        .elements
        .iter()
        .zip(&model.reduction.element_dofs)
        .enumerate()
    {
        let (c, s) = ws.cs[el.node_i];
        if driven {
            let me = global_mass(&model.local_mass[e], c, s);
            ws.mass.add_element(e, dofs, &me);
            ws.elem[e].0 = me;
        } else {
            ws.mass
                .add_element_rotated(e, dofs, &model.local_mass[e], c, s);
        }
    }
}

/// The stage kernel of one pair of elements, gathered from each node's
/// coordinates `xn`, velocities `vn` and (cos θ, sin θ) `cs`, in the pair's
/// strain measure: one call of the kernel of that measure, each its own
/// function, so that eq. (6)'s kernel is compiled as it is alone.
///
/// With `avx` (only in code compiled for AVX, see
/// `lanes::avx_detected`) the kernel's AVX copy.
#[inline(always)]
fn pair_stage_terms(
    pair: &ElementPair,
    xn: &[[f64; 3]],
    vn: &[[f64; 3]],
    cs: &[(f64, f64)],
    avx: bool,
) -> StageTerms<F2> {
    match pair.strain {
        AxialStrain::Paper => pair_kernel::<PaperStrain>(pair, xn, vn, cs, avx),
        AxialStrain::Chord => pair_kernel::<ChordStrain>(pair, xn, vn, cs, avx),
    }
}

/// [`pair_stage_terms_of`], or with `avx` its AVX copy.
#[inline(always)]
fn pair_kernel<S: StrainMeasure>(
    pair: &ElementPair,
    xn: &[[f64; 3]],
    vn: &[[f64; 3]],
    cs: &[(f64, f64)],
    avx: bool,
) -> StageTerms<F2> {
    #[cfg(target_arch = "x86_64")]
    if avx {
        // SAFETY: `avx` holds only where AVX was detected
        return unsafe { pair_stage_terms_avx::<S>(pair, xn, vn, cs) };
    }
    let _ = avx;
    pair_stage_terms_of::<S>(pair, xn, vn, cs)
}

/// [`pair_stage_terms_of`] compiled for AVX.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
#[inline(never)]
fn pair_stage_terms_avx<S: StrainMeasure>(
    pair: &ElementPair,
    xn: &[[f64; 3]],
    vn: &[[f64; 3]],
    cs: &[(f64, f64)],
) -> StageTerms<F2> {
    pair_stage_terms_any::<S>(pair, xn, vn, cs)
}

/// [`pair_stage_terms`] for measure `S`.
///
/// Kept out of line: the kernel needs more values than the processor has
/// vector registers, and inlined into [`accelerations`] it also competed
/// with the assembly's and the caller's live values. On its own it spills
/// less: 8 % fewer instructions per step and 0.92–0.94 of the time
/// (two sets of 41 alternating pairs), bit-identical.
#[inline(never)]
fn pair_stage_terms_of<S: StrainMeasure>(
    pair: &ElementPair,
    xn: &[[f64; 3]],
    vn: &[[f64; 3]],
    cs: &[(f64, f64)],
) -> StageTerms<F2> {
    pair_stage_terms_any::<S>(pair, xn, vn, cs)
}

/// [`pair_stage_terms_of`]'s body.
#[inline(always)]
fn pair_stage_terms_any<S: StrainMeasure>(
    pair: &ElementPair,
    xn: &[[f64; 3]],
    vn: &[[f64; 3]],
    cs: &[(f64, f64)],
) -> StageTerms<F2> {
    let [i0, i1] = pair.node_i.map(|k| k as usize);
    let [j0, j1] = pair.node_j.map(|k| k as usize);
    let coords = |x: &[[f64; 3]]| {
        let (a, b, c, d) = (x[i0], x[i1], x[j0], x[j1]);
        [
            F2([a[0], b[0]]),
            F2([a[1], b[1]]),
            F2([a[2], b[2]]),
            F2([c[0], d[0]]),
            F2([c[1], d[1]]),
            F2([c[2], d[2]]),
        ]
    };
    let (a, b, c, d) = (cs[i0], cs[i1], cs[j0], cs[j1]);
    let csi = (F2([a.0, b.0]), F2([a.1, b.1]));
    let csj = (F2([c.0, d.0]), F2([c.1, d.1]));
    pair_terms_of::<S>(pair, &coords(xn), &coords(vn), csi, csj)
}

/// After the solve: the torque each motion actuator applies, the constraint
/// reaction `(M·ẍ − F)` at its rotor's θ with `ẍ = T·q̈ + g̈`, into
/// `ws.motion_tau`; returns their power `Σ τ·φ̇` (W), which enters the
/// external work so that the energy balance closes with prescribed motions.
fn motion_reactions(model: &Model, ws: &mut Workspace, t: f64, qdd: &[f64]) -> f64 {
    model.reduction.expand_rate(qdd, &mut ws.xdd);
    for &(d, _) in &model.reduction.driven {
        ws.xdd[d] += ws.gdd[d];
    }
    let driven = &model.reduction.driven;
    for &(d, i) in driven {
        let node = d / 3;
        let mut r = 0.0;
        for (e, el) in model.mesh.elements.iter().enumerate() {
            let a = if el.node_i == node {
                d % 3
            } else if el.node_j == node {
                3 + d % 3
            } else {
                continue;
            };
            let (me, fe) = &ws.elem[e];
            let ae = element_coords(el.node_i, el.node_j, &ws.xdd);
            r += (0..6).map(|b| me[a][b] * ae[b]).sum::<f64>() - fe[a];
        }
        // conventional: the rigid zone on the rotor, and the joint's
        // constraint force −Φ_xᵀ·λ
        for body in model.conventional.bodies.iter().filter(|b| b.node == node) {
            let (mb, f) = body_state(body, ws);
            let (k, xdd) = (d % 3, &ws.xdd[3 * node..3 * node + 3]);
            r += (0..3).map(|b| mb[k][b] * xdd[b]).sum::<f64>() - f[k];
        }
        if model.constrained() {
            r += crate::dae::constraint_force_at(model, ws, d);
        }
        ws.motion_tau[i] = r;
    }
    // minus the loads, joint and actuator forces at the rotors (one pass)
    let tau = &mut ws.motion_tau;
    external_forces(model, &ws.x, &ws.xd, t, |dd, v| {
        for &(d, i) in driven {
            if dd == d {
                tau[i] -= v;
            }
        }
    });
    let mut power = 0.0;
    for &(_, i) in driven {
        let dphi = model.actuators[i]
            .motion
            .as_ref()
            .map_or(0.0, |m| m.eval(t).1);
        power += tau[i] * dphi;
    }
    power
}

/// Torques of the motion actuators (N·m, on the rotor; NaN for the other
/// kinds) in state `(q, q̇)` at time `t`. For output, not for the step loop.
pub fn motion_torques(
    model: &Model,
    ws: &mut Workspace,
    t: f64,
    q: &[f64],
    qd: &[f64],
) -> Result<Vec<f64>, SolverError> {
    if model.reduction.driven.is_empty() && model.conventional.angles.is_empty() {
        return Ok(vec![f64::NAN; model.actuators.len()]);
    }
    let mut qdd = vec![0.0; model.n_red()];
    accelerations(model, ws, t, q, qd, &mut qdd)?;
    Ok(ws.motion_tau.clone())
}

/// Kinetic energy `½·ẋᵀ·M(x)·ẋ` and strain energy `Σ U_e` (J) of a state.
pub fn energies(model: &Model, ws: &mut Workspace, t: f64, q: &[f64], qd: &[f64]) -> (f64, f64) {
    expand_state(model, ws, t, q, qd);
    let mut ke = 0.0;
    let mut u = 0.0;
    for (el, me_local) in model.mesh.elements.iter().zip(&model.local_mass) {
        let qe = element_coords(el.node_i, el.node_j, &ws.x);
        let qde = element_coords(el.node_i, el.node_j, &ws.xd);
        let (ci, si) = ws.cs[el.node_i];
        let (cj, sj) = ws.cs[el.node_j];
        let me = global_mass(me_local, ci, si);
        for a in 0..6 {
            for b in 0..6 {
                ke += 0.5 * qde[a] * me[a][b] * qde[b];
            }
        }
        let kin = kinematics_sc(&el.props, &qe, ci, si, cj, sj);
        u += crate::element::strain_energy(&el.props, &kin.d);
    }
    for body in &model.conventional.bodies {
        let (c, s) = ws.cs[body.node];
        let mb = body.mass_matrix(c, s);
        let v = &ws.xd[3 * body.node..3 * body.node + 3];
        for a in 0..3 {
            for b in 0..3 {
                ke += 0.5 * v[a] * mb[a][b] * v[b];
            }
        }
    }
    for fj in &model.flexible_joints {
        let ((dx, dy), _) = joint_gap(fj, &ws.x, &ws.xd);
        u += 0.5 * fj.stiffness * (dx * dx + dy * dy);
    }
    (ke, u)
}

/// Adds `v` to the reduced force of full DOF `d` (nothing if fixed).
#[inline(always)]
fn add_full(model: &Model, f: &mut [f64], d: usize, v: f64) {
    let r = model.reduction.full_to_red[d];
    if r != FIXED {
        f[r as usize] += v;
    }
}

/// External loads, flexible-joint spring/damper forces and actuator torques,
/// handed to `add(full DOF, force)`; returns (power of loads and actuators,
/// joint damping power) (W).
///
/// A flexible joint (Fig. 3b) pulls its two nodes together with
/// `−k·Δr − c·Δṙ` on the outboard node and the opposite on the inboard one,
/// `Δr = r_b − r_a` (they coincide at rest). A torque or PD actuator applies
/// `+τ` to the rotor's θ and `−τ` to the stator's θ (section 2); a motion
/// actuator applies nothing here (its torque is the constraint reaction).
#[inline(always)]
pub fn external_forces(
    model: &Model,
    x: &[f64],
    xd: &[f64],
    t: f64,
    mut add: impl FnMut(usize, f64),
) -> (f64, f64) {
    let power = applied_forces(model, x, xd, t, &mut add);
    let dissipated = joint_forces(model, x, xd, &mut add);
    (power, dissipated)
}

/// Loads and torque/PD actuator torques; returns their power (W).
#[inline(always)]
pub fn applied_forces(
    model: &Model,
    x: &[f64],
    xd: &[f64],
    t: f64,
    mut add: impl FnMut(usize, f64),
) -> f64 {
    let mut power = 0.0;
    for ld in &model.loads {
        let f = ld.force(t, x[3 * ld.node + 2]);
        for a in 0..3 {
            let d = 3 * ld.node + a;
            power += f[a] * xd[d];
            add(d, f[a]);
        }
    }
    for act in &model.actuators {
        let tau = act.applied_torque(t, x, xd);
        if tau == 0.0 {
            continue;
        }
        let r = 3 * act.rotor + 2;
        add(r, tau);
        power += tau * xd[r];
        if let Some(st) = act.stator {
            add(3 * st + 2, -tau);
            power -= tau * xd[3 * st + 2];
        }
    }
    power
}

/// Flexible-joint spring and damper forces; returns the damping power (W).
#[inline(always)]
pub fn joint_forces(model: &Model, x: &[f64], xd: &[f64], mut add: impl FnMut(usize, f64)) -> f64 {
    let mut dissipated = 0.0;
    for fj in &model.flexible_joints {
        let (a, b) = (3 * fj.node_a, 3 * fj.node_b);
        if fj.arm_a == 0.0 && fj.arm_b == 0.0 {
            for c in 0..2 {
                let dr = x[b + c] - x[a + c];
                let dv = xd[b + c] - xd[a + c];
                let force = -fj.stiffness * dr - fj.damping * dv;
                add(b + c, force);
                add(a + c, -force);
                dissipated += fj.damping * dv * dv;
            }
            continue;
        }
        // conventional: between the rigid zones' ends, carried to the nodes
        // as a force plus the moment `arm·e(θ) × F`
        let ((dx, dy), (dvx, dvy)) = joint_gap(fj, x, xd);
        let fx = -fj.stiffness * dx - fj.damping * dvx;
        let fy = -fj.stiffness * dy - fj.damping * dvy;
        let (sa, ca) = x[a + 2].sin_cos();
        let (sb, cb) = x[b + 2].sin_cos();
        add(b, fx);
        add(b + 1, fy);
        add(b + 2, fj.arm_b * (cb * fy - sb * fx));
        add(a, -fx);
        add(a + 1, -fy);
        add(a + 2, -fj.arm_a * (ca * fy - sa * fx));
        dissipated += fj.damping * (dvx * dvx + dvy * dvy);
    }
    dissipated
}

/// Gap `p_b − p_a` (m) between a flexible joint's two points and its rate
/// (m/s), `p = r + arm·e(θ)`.
#[inline]
pub fn joint_gap(
    fj: &crate::model::FlexibleJoint,
    x: &[f64],
    xd: &[f64],
) -> ((f64, f64), (f64, f64)) {
    let point = |n: usize, arm: f64| {
        let (s, c) = x[3 * n + 2].sin_cos();
        let w = xd[3 * n + 2];
        (
            (x[3 * n] + arm * c, x[3 * n + 1] + arm * s),
            (xd[3 * n] - arm * w * s, xd[3 * n + 1] + arm * w * c),
        )
    };
    let ((ax, ay), (avx, avy)) = point(fj.node_a, fj.arm_a);
    let ((bx, by), (bvx, bvy)) = point(fj.node_b, fj.arm_b);
    ((bx - ax, by - ay), (bvx - avx, bvy - avy))
}

/// Adds the rigid bodies' mass matrices (conventional formulation) to the
/// reduced mass matrix, at the node angles in `ws.cs`.
fn add_body_masses(model: &Model, ws: &mut Workspace) {
    let red = &model.reduction.full_to_red;
    for body in &model.conventional.bodies {
        let (c, s) = ws.cs[body.node];
        let mb = body.mass_matrix(c, s);
        for a in 0..3 {
            let ra = red[3 * body.node + a];
            if ra == FIXED {
                continue;
            }
            for b in 0..=a {
                let rb = red[3 * body.node + b];
                if rb != FIXED {
                    ws.mass
                        .add(ra.max(rb) as usize, ra.min(rb) as usize, mb[a][b]);
                }
            }
        }
    }
}

/// A rigid body's mass matrix `m_b` on its node and its force there: the
/// centripetal inertia force and mass-proportional damping `−α·m_b·ẋ`, in
/// the state of `ws`.
#[inline]
fn body_state(body: &crate::model::RigidBody, ws: &Workspace) -> ([[f64; 3]; 3], [f64; 3]) {
    let n = body.node;
    body_state_at(body, ws.cs[n], &ws.xd[3 * n..3 * n + 3])
}

/// [`body_state`] at the node's `(cos θ, sin θ)` and velocity `v`.
#[inline]
pub(crate) fn body_state_at(
    body: &crate::model::RigidBody,
    (c, s): (f64, f64),
    v: &[f64],
) -> ([[f64; 3]; 3], [f64; 3]) {
    let mb = body.mass_matrix(c, s);
    let fc = body.centripetal(c, s, v[2]);
    let f =
        std::array::from_fn(|a| fc[a] - body.alpha * (0..3).map(|b| mb[a][b] * v[b]).sum::<f64>());
    (mb, f)
}

/// One body's forces `f − m_b·g̈` on its node's three coordinates, handed
/// to `add(0..3, force)`; returns the damping power `α·ẋᵀ·m_b·ẋ` summed onto
/// `dissipated` (W), in [`body_forces`]' order.
#[inline]
pub(crate) fn body_node_forces(
    body: &crate::model::RigidBody,
    (mb, f): &([[f64; 3]; 3], [f64; 3]),
    v: &[f64],
    g: &[f64],
    mut dissipated: f64,
    mut add: impl FnMut(usize, f64),
) -> f64 {
    for a in 0..3 {
        let mv: f64 = (0..3).map(|b| mb[a][b] * v[b]).sum();
        let mg: f64 = (0..3).map(|b| mb[a][b] * g[b]).sum();
        dissipated += body.alpha * v[a] * mv;
        add(a, f[a] - mg);
    }
    dissipated
}

/// The rigid bodies' forces on their nodes (conventional formulation),
/// [`body_state`]'s and, with prescribed motions, `−m_b·g̈`; handed to
/// `add(full DOF, force)`. Returns the damping power `α·ẋᵀ·m_b·ẋ` (W).
fn body_forces(model: &Model, ws: &Workspace, mut add: impl FnMut(usize, f64)) -> f64 {
    let mut dissipated = 0.0;
    for body in &model.conventional.bodies {
        let n = body.node;
        let state = body_state(body, ws);
        let (v, g) = (&ws.xd[3 * n..3 * n + 3], &ws.gdd[3 * n..3 * n + 3]);
        dissipated = body_node_forces(body, &state, v, g, dissipated, |a, f| add(3 * n + a, f));
    }
    dissipated
}
