//! The element force kernel two elements at a time: the arithmetic of
//! [`crate::element::stage_terms`] on `[f64; 2]` values, so that each
//! operation is one packed (SSE2) instruction for two elements instead of two
//! scalar ones. Every lane performs the scalar kernel's IEEE operations in the
//! same order (Rust never contracts `a * b + c` into a fused multiply-add),
//! so the results are bit-identical to the scalar kernel (tested in
//! `tests/element.rs`). The model keeps its elements in pairs
//! ([`ElementPair`]); an odd last element is paired with itself and its second
//! lane discarded.

use crate::element::ElementProps;
use std::ops::{Add, Mul, Neg, Sub};

/// Two `f64` lanes.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(align(16))]
pub struct F2(pub [f64; 2]);

impl F2 {
    /// The same value in both lanes.
    #[inline(always)]
    pub fn splat(v: f64) -> F2 {
        F2([v; 2])
    }
}

macro_rules! lanewise {
    ($tr:ident, $f:ident, $op:tt) => {
        impl $tr for F2 {
            type Output = F2;
            #[inline(always)]
            fn $f(self, o: F2) -> F2 {
                F2([self.0[0] $op o.0[0], self.0[1] $op o.0[1]])
            }
        }
    };
}
lanewise!(Add, add, +);
lanewise!(Sub, sub, -);
lanewise!(Mul, mul, *);

impl Neg for F2 {
    type Output = F2;
    #[inline(always)]
    fn neg(self) -> F2 {
        F2([-self.0[0], -self.0[1]])
    }
}

/// Two elements' constants, lane by lane.
#[derive(Clone, Debug)]
pub struct ElementPair {
    /// Element indices (the same twice for an odd last element).
    pub element: [u32; 2],
    /// Number of valid lanes (1 or 2).
    pub count: usize,
    /// Node *i* of each lane.
    pub node_i: [u32; 2],
    /// Node *j* of each lane.
    pub node_j: [u32; 2],
    leo: F2,
    lrr: F2,
    ka: F2,
    kb1: F2,
    kb2: F2,
    kb3: F2,
    alpha: F2,
    beta: F2,
    /// The entries of eq. (3)'s local mass the force kernel uses:
    /// `[m00, m03, m11, m12, m14, m15, m21, m22, m24, m25, m30, m33, m41, m42, m44, m45, m51, m52, m54, m55]`.
    me: [F2; 20],
}

/// Forces and powers of two elements, as [`crate::element::StageTerms`].
#[derive(Clone, Copy, Debug)]
pub struct PairTerms {
    /// Forces on the six local DOFs.
    pub force: [F2; 6],
    /// Dissipated power (W).
    pub dissipated: F2,
    /// Neglected-inertia power (W).
    pub neglected: F2,
}

const ME: [(usize, usize); 20] = [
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

impl ElementPair {
    /// Groups elements (node i, node j, properties) with their local masses
    /// in pairs.
    pub fn build(
        elements: &[(usize, usize, ElementProps)],
        local_mass: &[[[f64; 6]; 6]],
    ) -> Vec<ElementPair> {
        let n = elements.len();
        (0..n.div_ceil(2))
            .map(|g| {
                let idx = [2 * g, (2 * g + 1).min(n - 1)];
                let lane = |f: &dyn Fn(&ElementProps) -> f64| F2(idx.map(|e| f(&elements[e].2)));
                ElementPair {
                    element: idx.map(|e| e as u32),
                    count: (n - 2 * g).min(2),
                    node_i: idx.map(|e| elements[e].0 as u32),
                    node_j: idx.map(|e| elements[e].1 as u32),
                    leo: lane(&|p| p.leo),
                    lrr: lane(&|p| p.lrr),
                    ka: lane(&|p| p.ka),
                    kb1: lane(&|p| p.kb1),
                    kb2: lane(&|p| p.kb2),
                    kb3: lane(&|p| p.kb3),
                    alpha: lane(&|p| p.alpha),
                    beta: lane(&|p| p.beta),
                    me: ME.map(|(a, b)| F2(idx.map(|e| local_mass[e][a][b]))),
                }
            })
            .collect()
    }
}

/// [`crate::element::stage_terms`] for two elements: nodal coordinates `q`,
/// velocities `qd`, (cos, sin) of node *i*'s and node *j*'s angles.
#[inline(always)]
pub fn pair_terms(
    k: &ElementPair,
    q: &[F2; 6],
    qd: &[F2; 6],
    (ci, si): (F2, F2),
    (cj, sj): (F2, F2),
) -> PairTerms {
    let [m00, m03, m11, m12, m14, m15, m21, m22, m24, m25, m30, m33, m41, m42, m44, m45, m51, m52, m54, m55] =
        k.me;
    let u = [
        ci * qd[0] + si * qd[1],
        -si * qd[0] + ci * qd[1],
        qd[2],
        ci * qd[3] + si * qd[4],
        -si * qd[3] + ci * qd[4],
        qd[5],
    ];
    let w = [
        m00 * u[0] + m03 * u[3],
        m11 * u[1] + m12 * u[2] + m14 * u[4] + m15 * u[5],
        m21 * u[1] + m22 * u[2] + m24 * u[4] + m25 * u[5],
        m30 * u[0] + m33 * u[3],
        m41 * u[1] + m42 * u[2] + m44 * u[4] + m45 * u[5],
        m51 * u[1] + m52 * u[2] + m54 * u[4] + m55 * u[5],
    ];
    let uw = u[0] * w[0] + u[1] * w[1] + u[2] * w[2] + u[3] * w[3] + u[4] * w[4] + u[5] * w[5];
    let form = F2::splat(2.0) * ((u[1] * w[0] - u[0] * w[1]) + (u[4] * w[3] - u[3] * w[4]));
    let wx = q[3] - q[0] - k.lrr * cj;
    let wy = q[4] - q[1] - k.lrr * sj;
    let wu = ci * wx + si * wy;
    let wv = -si * wx + ci * wy;
    let d = [wu + k.lrr - k.leo, wv, q[5] - q[2]];
    let cphi = ci * cj + si * sj;
    let sphi = ci * sj - si * cj;
    let dd = [
        (u[3] - u[0]) + wv * u[2] + k.lrr * sphi * u[5],
        (u[4] - u[1]) - wu * u[2] - k.lrr * cphi * u[5],
        u[5] - u[2],
    ];
    let lf = |d: &[F2; 3]| {
        [
            k.ka * d[0],
            k.kb1 * d[1] - k.kb2 * d[2],
            -k.kb2 * d[1] + k.kb3 * d[2],
        ]
    };
    let ge = lf(&d);
    let gd = lf(&dd);
    let g = [
        ge[0] + k.beta * gd[0],
        ge[1] + k.beta * gd[1],
        ge[2] + k.beta * gd[2],
    ];
    let a = k.alpha;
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
    let pbeta = k.beta * (dd[0] * gd[0] + dd[1] * gd[1] + dd[2] * gd[2]);
    PairTerms {
        force,
        dissipated: pbeta + a * uw,
        neglected: F2::splat(0.5) * u[2] * form,
    }
}
