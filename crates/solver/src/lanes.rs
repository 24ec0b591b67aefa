//! The element force kernel two elements at a time: the generic
//! [`crate::element::stage_kernel`] on `[f64; 2]` values ([`F2`]), so that
//! each operation is one packed (SSE2) instruction for two elements instead
//! of two scalar ones. Every lane performs the scalar kernel's IEEE
//! operations in the same order (it is the same code, and Rust never
//! contracts `a * b + c` into a fused multiply-add), so the results are
//! bit-identical to the scalar kernel (tested in `tests/element.rs`). The
//! model keeps its elements in pairs ([`ElementPair`]); an odd last element is
//! paired with itself and its second lane discarded.

use crate::element::{
    stage_kernel, ChordStrain, ElementProps, KernelConsts, PaperStrain, StageTerms, StrainMeasure,
    KERNEL_MASS_ENTRIES,
};
use crate::scenario::AxialStrain;
use std::ops::{Add, Div, Mul, Neg, Sub};

/// A number type the element kernel runs on: `f64`, or [`F2`] for two
/// elements at once.
pub trait Lane:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
{
    /// The value `v` (in every lane).
    fn splat(v: f64) -> Self;
    /// Square root, lane by lane.
    fn sqrt(self) -> Self;
    /// `atan2(self, x)`, lane by lane.
    fn atan2(self, x: Self) -> Self;
}

impl Lane for f64 {
    #[inline(always)]
    fn splat(v: f64) -> f64 {
        v
    }
    #[inline(always)]
    fn sqrt(self) -> f64 {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn atan2(self, x: f64) -> f64 {
        f64::atan2(self, x)
    }
}

impl Lane for F2 {
    #[inline(always)]
    fn splat(v: f64) -> F2 {
        F2([v; 2])
    }
    #[inline(always)]
    fn sqrt(self) -> F2 {
        F2(self.0.map(f64::sqrt))
    }
    #[inline(always)]
    fn atan2(self, x: F2) -> F2 {
        F2([self.0[0].atan2(x.0[0]), self.0[1].atan2(x.0[1])])
    }
}

/// Two `f64` lanes.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(align(16))]
pub struct F2(pub [f64; 2]);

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
lanewise!(Div, div, /);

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
    /// What the kernel reads, lane by lane.
    pub consts: KernelConsts<F2>,
    /// The strain measure of both elements.
    pub strain: AxialStrain,
}

impl ElementPair {
    /// Groups elements (node i, node j, properties) with their local masses
    /// in pairs, in order: two neighbours of the same strain measure share a
    /// pair, and an element whose neighbour has the other measure (or the odd
    /// last one) is paired with itself.
    pub fn build(
        elements: &[(usize, usize, ElementProps)],
        local_mass: &[[[f64; 6]; 6]],
    ) -> Vec<ElementPair> {
        let n = elements.len();
        let mut groups = Vec::with_capacity(n.div_ceil(2));
        let mut e = 0;
        while e < n {
            let two = e + 1 < n && elements[e + 1].2.strain == elements[e].2.strain;
            groups.push(if two { [e, e + 1] } else { [e, e] });
            e += if two { 2 } else { 1 };
        }
        groups
            .into_iter()
            .map(|idx| {
                let lane = |f: &dyn Fn(&ElementProps) -> f64| F2(idx.map(|e| f(&elements[e].2)));
                ElementPair {
                    element: idx.map(|e| e as u32),
                    count: if idx[0] == idx[1] { 1 } else { 2 },
                    node_i: idx.map(|e| elements[e].0 as u32),
                    node_j: idx.map(|e| elements[e].1 as u32),
                    strain: elements[idx[0]].2.strain,
                    consts: KernelConsts {
                        leo: lane(&|p| p.leo),
                        lrr: lane(&|p| p.lrr),
                        lf: lane(&|p| p.lf()),
                        ka: lane(&|p| p.ka),
                        kb1: lane(&|p| p.kb1),
                        kb2: lane(&|p| p.kb2),
                        kb3: lane(&|p| p.kb3),
                        alpha: lane(&|p| p.alpha),
                        beta: lane(&|p| p.beta),
                        me: KERNEL_MASS_ENTRIES.map(|(a, b)| F2(idx.map(|e| local_mass[e][a][b]))),
                    },
                }
            })
            .collect()
    }
}

/// The stage kernel for the two elements of `k`: nodal coordinates `q`,
/// velocities `qd`, (cos, sin) of node *i*'s and node *j*'s angles, lane by
/// lane; the kernel of the pair's strain measure (one predictable branch per
/// pair).
#[inline(always)]
pub fn pair_terms(
    k: &ElementPair,
    q: &[F2; 6],
    qd: &[F2; 6],
    csi: (F2, F2),
    csj: (F2, F2),
) -> StageTerms<F2> {
    match k.strain {
        AxialStrain::Paper => pair_terms_of::<PaperStrain>(k, q, qd, csi, csj),
        AxialStrain::Chord => pair_terms_of::<ChordStrain>(k, q, qd, csi, csj),
    }
}

/// [`pair_terms`] for a pair whose strain measure is `S` (the caller has
/// matched on [`ElementPair::strain`]).
#[inline(always)]
pub fn pair_terms_of<S: StrainMeasure>(
    k: &ElementPair,
    q: &[F2; 6],
    qd: &[F2; 6],
    csi: (F2, F2),
    csj: (F2, F2),
) -> StageTerms<F2> {
    debug_assert!(k.strain == S::MEASURE);
    stage_kernel::<F2, S>(&k.consts, q, qd, csi, csj)
}

/// A lane type whose lanes are separate runs ([`crate::batch`]): `W` values
/// side by side, read and written one lane at a time.
pub trait Lanes: Lane + Default + std::fmt::Debug + Send + Sync + 'static {
    /// The number of lanes.
    const W: usize;
    /// The lanes `f(0)`, …, `f(W − 1)`.
    fn from_fn(f: impl FnMut(usize) -> f64) -> Self;
    /// Lane `l`.
    fn get(&self, l: usize) -> f64;
    /// Sets lane `l`.
    fn set(&mut self, l: usize, v: f64);
    /// `|x|`, lane by lane.
    fn abs(self) -> Self;
    /// The larger of `self` and `o`, lane by lane (either when one is NaN).
    fn max(self, o: Self) -> Self;
    /// Bit `l` set where lane `l` is greater than zero (not where it is zero,
    /// negative or NaN).
    #[inline(always)]
    fn positive_mask(self) -> u32 {
        (0..Self::W).fold(0, |m, l| m | (u32::from(self.get(l) > 0.0) << l))
    }
    /// [`stage_kernel`] of measure `S` on these lanes, out of line (as the
    /// scalar path's pair kernel), compiled for the lanes' instruction set.
    #[inline(never)]
    fn element_terms<S: StrainMeasure>(
        k: &KernelConsts<Self>,
        q: &[Self; 6],
        qd: &[Self; 6],
        csi: (Self, Self),
        csj: (Self, Self),
    ) -> StageTerms<Self> {
        stage_kernel::<Self, S>(k, q, qd, csi, csj)
    }
}

impl Lanes for F2 {
    const W: usize = 2;
    #[inline(always)]
    fn from_fn(f: impl FnMut(usize) -> f64) -> F2 {
        F2(std::array::from_fn(f))
    }
    #[inline(always)]
    fn get(&self, l: usize) -> f64 {
        self.0[l]
    }
    #[inline(always)]
    fn set(&mut self, l: usize, v: f64) {
        self.0[l] = v;
    }
    #[inline(always)]
    fn abs(self) -> F2 {
        F2(self.0.map(f64::abs))
    }
    #[inline(always)]
    fn max(self, o: F2) -> F2 {
        F2([self.0[0].max(o.0[0]), self.0[1].max(o.0[1])])
    }
}

/// The instruction sets the batch lanes run on, chosen when the program
/// runs ([`Isa::detect`]), not when it is built: one binary runs on every
/// x86-64 (SSE2 is part of it) and on aarch64 (NEON is part of it), and
/// uses AVX where the processor and the operating system have it.
///
/// Neither uses fused multiply–adds, and every lane performs the scalar
/// path's IEEE operations in its order, so a run gives the same bits on
/// either instruction set, on any lane and on the scalar path.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Isa {
    /// Four lanes per 256-bit AVX register (x86-64 with AVX).
    Avx,
    /// Two lanes per 128-bit register: SSE2 on x86-64, NEON on aarch64
    /// (plain pairs of `f64` elsewhere).
    Vec128,
}

impl Isa {
    /// The widest instruction set this processor has.
    pub fn detect() -> Isa {
        if Isa::Avx.is_available() {
            Isa::Avx
        } else {
            Isa::Vec128
        }
    }

    /// Whether this processor (and its operating system) has `self`.
    pub fn is_available(self) -> bool {
        match self {
            Isa::Vec128 => true,
            Isa::Avx => avx_detected(),
        }
    }

    /// Runs per batch: 4 on AVX, 2 on 128-bit vectors.
    pub const fn lanes(self) -> usize {
        match self {
            Isa::Avx => 4,
            Isa::Vec128 => 2,
        }
    }

    /// A line for `sweep --version` and `sweep check`, e.g. "AVX, 4 lanes
    /// of f64 per register, no FMA".
    pub fn describe(self) -> &'static str {
        match self {
            Isa::Avx => "AVX, 4 lanes of f64 per register, no FMA",
            Isa::Vec128 if cfg!(target_arch = "x86_64") => {
                "SSE2, 2 lanes of f64 per register, no FMA"
            }
            Isa::Vec128 if cfg!(target_arch = "aarch64") => {
                "NEON, 2 lanes of f64 per register, no FMA"
            }
            Isa::Vec128 => "2 lanes of f64, no FMA",
        }
    }
}

/// Whether AVX can run here (`is_x86_feature_detected!` checks the
/// processor's and the operating system's support once, then reads a cached
/// flag).
///
/// The scalar path's hot functions (the RK4 update, the accelerations, the
/// expansion of the state, the element-pair kernel, the block factorization
/// and solve, the blow-up check) each have a twin compiled with AVX's three-operand (VEX)
/// encoding (`#[target_feature(enable = "avx")]`, the same body inlined),
/// called where this holds: one binary has both. The twins take the same
/// arguments as the function (not a closure, which would hide from the
/// compiler that they do not alias). Results are the same bits either way
/// (the same IEEE operations, no fused multiply–add).
pub(crate) fn avx_detected() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// Four `f64` lanes in one AVX register (`__m256d`), x86-64 only.
///
/// Its arithmetic is AVX instructions, so an `F4` may only be operated on
/// once [`Isa::Avx`] is available: the type is private to the crate, and
/// [`crate::batch`] makes one only behind that check. Its operations are
/// `#[inline(always)]` so that they compile to single instructions inside
/// the `#[target_feature(enable = "avx")]` functions the batch runs in.
#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy, Debug)]
#[repr(transparent)]
pub(crate) struct F4(std::arch::x86_64::__m256d);

/// The arithmetic of [`F4`]: one AVX instruction per operation, each the
/// IEEE operation of every lane (no fused multiply–add).
#[cfg(target_arch = "x86_64")]
mod f4_ops {
    use super::{Lane, Lanes, F4};
    use crate::element::{stage_kernel, KernelConsts, StageTerms, StrainMeasure};
    use std::arch::x86_64::*;
    use std::ops::{Add, Div, Mul, Neg, Sub};

    impl F4 {
        /// The four lanes.
        #[inline(always)]
        pub(crate) fn to_array(self) -> [f64; 4] {
            // SAFETY: __m256d and [f64; 4] have the same size, any bits are valid
            unsafe { std::mem::transmute::<__m256d, [f64; 4]>(self.0) }
        }
        /// Lanes `a`.
        #[inline(always)]
        pub(crate) fn from_array(a: [f64; 4]) -> F4 {
            // SAFETY: as in `to_array`
            F4(unsafe { std::mem::transmute::<[f64; 4], __m256d>(a) })
        }
    }

    macro_rules! avx_op {
        ($tr:ident, $f:ident, $intr:ident) => {
            impl $tr for F4 {
                type Output = F4;
                #[inline(always)]
                fn $f(self, o: F4) -> F4 {
                    // SAFETY: F4 values are operated on only where AVX is
                    // available (see the type)
                    F4(unsafe { $intr(self.0, o.0) })
                }
            }
        };
    }
    avx_op!(Add, add, _mm256_add_pd);
    avx_op!(Sub, sub, _mm256_sub_pd);
    avx_op!(Mul, mul, _mm256_mul_pd);
    avx_op!(Div, div, _mm256_div_pd);

    impl Neg for F4 {
        type Output = F4;
        #[inline(always)]
        fn neg(self) -> F4 {
            // the sign bit flipped, as scalar negation does
            // SAFETY: as for the other operations
            F4(unsafe { _mm256_xor_pd(self.0, _mm256_set1_pd(-0.0)) })
        }
    }

    impl Default for F4 {
        #[inline(always)]
        fn default() -> F4 {
            F4::from_array([0.0; 4])
        }
    }

    impl PartialEq for F4 {
        fn eq(&self, o: &F4) -> bool {
            self.to_array() == o.to_array()
        }
    }

    impl Lane for F4 {
        #[inline(always)]
        fn splat(v: f64) -> F4 {
            F4::from_array([v; 4])
        }
        /// Correctly rounded, as `f64::sqrt`.
        #[inline(always)]
        fn sqrt(self) -> F4 {
            // SAFETY: as for the other operations
            F4(unsafe { _mm256_sqrt_pd(self.0) })
        }
        #[inline(always)]
        fn atan2(self, x: F4) -> F4 {
            let (y, x) = (self.to_array(), x.to_array());
            F4::from_array(std::array::from_fn(|l| y[l].atan2(x[l])))
        }
    }

    impl Lanes for F4 {
        const W: usize = 4;
        #[inline(always)]
        fn from_fn(f: impl FnMut(usize) -> f64) -> F4 {
            F4::from_array(std::array::from_fn(f))
        }
        #[inline(always)]
        fn get(&self, l: usize) -> f64 {
            self.to_array()[l]
        }
        #[inline(always)]
        fn set(&mut self, l: usize, v: f64) {
            let mut a = self.to_array();
            a[l] = v;
            *self = F4::from_array(a);
        }
        #[inline(always)]
        fn abs(self) -> F4 {
            // SAFETY: as for the other operations
            F4(unsafe { _mm256_andnot_pd(_mm256_set1_pd(-0.0), self.0) })
        }
        #[inline(always)]
        fn max(self, o: F4) -> F4 {
            // SAFETY: as for the other operations
            F4(unsafe { _mm256_max_pd(self.0, o.0) })
        }
        #[inline(always)]
        fn positive_mask(self) -> u32 {
            // SAFETY: as for the other operations
            unsafe {
                let gt = _mm256_cmp_pd::<_CMP_GT_OQ>(self.0, _mm256_setzero_pd());
                _mm256_movemask_pd(gt) as u32
            }
        }
        #[inline(always)]
        fn element_terms<S: StrainMeasure>(
            k: &KernelConsts<F4>,
            q: &[F4; 6],
            qd: &[F4; 6],
            csi: (F4, F4),
            csj: (F4, F4),
        ) -> StageTerms<F4> {
            // SAFETY: as for the other operations
            unsafe { kernel_avx::<S>(k, q, qd, csi, csj) }
        }
    }

    /// The element kernel on AVX lanes, out of line as the scalar path's.
    #[target_feature(enable = "avx")]
    #[inline(never)]
    fn kernel_avx<S: StrainMeasure>(
        k: &KernelConsts<F4>,
        q: &[F4; 6],
        qd: &[F4; 6],
        csi: (F4, F4),
        csj: (F4, F4),
    ) -> StageTerms<F4> {
        stage_kernel::<F4, S>(k, q, qd, csi, csj)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The AVX comparison marks the lanes the scalar `x > 0.0` marks: not
    /// zero, −0, negative or NaN.
    #[test]
    fn positive_masks_agree_with_the_scalar_comparison() {
        let values = [
            1.0,
            0.0,
            -0.0,
            -1.0,
            f64::NAN,
            f64::INFINITY,
            1e-300,
            f64::MIN,
        ];
        let scalar = |v: &[f64]| {
            v.iter()
                .enumerate()
                .fold(0u32, |m, (l, x)| m | (u32::from(*x > 0.0) << l))
        };
        for w in values.windows(2) {
            assert_eq!(F2([w[0], w[1]]).positive_mask(), scalar(w), "{w:?}");
        }
        #[cfg(target_arch = "x86_64")]
        if Isa::Avx.is_available() {
            for w in values.windows(4) {
                let v = F4::from_array([w[0], w[1], w[2], w[3]]);
                assert_eq!(v.positive_mask(), scalar(w), "{w:?}");
            }
        }
    }
}
