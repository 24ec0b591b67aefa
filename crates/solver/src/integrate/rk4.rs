//! Classic fixed-step fourth-order Runge–Kutta on the first-order form of
//! eq. (1), `y = (q, q̇, aux)`, `ẏ = (q̇, q̈, aux rates)`: the work integrals
//! ride along as extra states, so that the energy balance is integrated to the
//! same order as the motion. Stage buffers are allocated once in [`Rk4`];
//! [`Rk4::step`](super::Integrator::step) does not allocate.
//!
//! A step with a jump of the forcing inside it (a step or pulse of a load or
//! torque, a motion's jump in `φ̇` or `φ̈`; [`crate::model::Model::jumps`]) is
//! cut there: a shorter step to the jump, whose last stage takes the forces'
//! limits from the left (evaluated at `t_b − 4ε·|t_b|`), then the rest of the
//! step from the jump. Each part is smooth, so the method keeps its fourth
//! order; a stage straddling the jump would make it first order. A jump at a
//! step's end takes the left limit at the step's last stage. The common step
//! costs one comparison with the next jump.

use super::{jump_tolerance, Integrator, State, Stats};
use crate::error::SolverError;
use crate::system::{Aux, SecondOrderSystem, N_AUX};

/// RK4 stage buffers: the stage coordinates, and each stage's velocities
/// (`kq`, also the stage's `q̇` argument) and accelerations (`kv`).
#[derive(Clone, Debug)]
pub struct Rk4 {
    qs: Vec<f64>,
    kq: [Vec<f64>; 4],
    kv: [Vec<f64>; 4],
    stats: Stats,
    /// Times where the forcing jumps (s, increasing).
    jumps: Vec<f64>,
    /// Index of the next jump not yet stepped over.
    next_jump: usize,
    /// `jumps[next_jump]`, or +∞ (s): the common step's one comparison.
    next_t: f64,
    /// The last jump passed (s), or −∞: a step starting there (or an ulp
    /// before, from rounding of the step count times the step) takes its
    /// first stage's forces from the right of it.
    resume: f64,
}

impl Rk4 {
    /// Buffers for `n` reduced coordinates.
    pub fn new(n: usize) -> Rk4 {
        let z = || vec![0.0; n];
        Rk4 {
            qs: z(),
            kq: [z(), z(), z(), z()],
            kv: [z(), z(), z(), z()],
            stats: Stats::default(),
            jumps: Vec::new(),
            next_jump: 0,
            next_t: f64::INFINITY,
            resume: f64::NEG_INFINITY,
        }
    }

    /// The method that also ends a step at each of `jumps` (s, increasing),
    /// as [`crate::model::Model::jumps`] lists them.
    pub fn with_jumps(mut self, jumps: Vec<f64>) -> Rk4 {
        self.next_t = jumps.first().copied().unwrap_or(f64::INFINITY);
        self.jumps = jumps;
        self.next_jump = 0;
        self
    }

    /// Moves past the current jump.
    fn pass_jump(&mut self) {
        self.resume = self.next_t;
        self.next_jump += 1;
        self.next_t = self
            .jumps
            .get(self.next_jump)
            .copied()
            .unwrap_or(f64::INFINITY);
    }

    /// One RK4 step of `h` from `s` (which moves to `s.t + h`); with `left`
    /// the last stage takes the forces' limits from the left of `s.t + h`.
    /// Compiled for AVX where the processor has it
    /// (`lanes::avx_detected`).
    fn advance<S: SecondOrderSystem>(
        &mut self,
        sys: &mut S,
        s: &mut State,
        h: f64,
        left: bool,
    ) -> Result<(), SolverError> {
        #[cfg(target_arch = "x86_64")]
        if crate::lanes::avx_detected() {
            // SAFETY: the processor has AVX
            return unsafe { self.advance_avx(sys, s, h, left) };
        }
        self.advance_any(sys, s, h, left)
    }

    /// [`Rk4::advance`] compiled for AVX.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    fn advance_avx<S: SecondOrderSystem>(
        &mut self,
        sys: &mut S,
        s: &mut State,
        h: f64,
        left: bool,
    ) -> Result<(), SolverError> {
        self.advance_any(sys, s, h, left)
    }

    /// [`Rk4::advance`]'s body.
    #[inline(always)]
    fn advance_any<S: SecondOrderSystem>(
        &mut self,
        sys: &mut S,
        s: &mut State,
        h: f64,
        left: bool,
    ) -> Result<(), SolverError> {
        let t = s.t;
        let mut ka = [[0.0f64; N_AUX]; 4];
        let c = [0.0, 0.5, 0.5, 1.0];
        for stage in 0..4 {
            let (prev, cur) = self.kq.split_at_mut(stage);
            let vs = &mut cur[0];
            let mut aux: Aux = s.aux;
            if stage > 0 {
                let a = c[stage] * h;
                let kqp: &[f64] = if stage == 1 { &s.qd } else { &prev[stage - 1] };
                let kvp = &self.kv[stage - 1];
                let n = s.q.len();
                let (qs, vs) = (&mut self.qs[..n], &mut vs[..n]);
                let (q, qd, kq, kv) = (&s.q[..n], &s.qd[..n], &kqp[..n], &kvp[..n]);
                for i in 0..n {
                    qs[i] = q[i] + a * kq[i];
                    vs[i] = qd[i] + a * kv[i];
                }
                for i in 0..N_AUX {
                    aux[i] = s.aux[i] + a * ka[stage - 1][i];
                }
            }
            // stage 1 is evaluated at the state itself
            let (qs, vs): (&[f64], &[f64]) = if stage == 0 {
                (&s.q, &s.qd)
            } else {
                (&self.qs, &self.kq[stage])
            };
            let ts = match stage {
                0 => t.max(self.resume),
                3 if left => (t + h) - 4.0 * f64::EPSILON * (t + h).abs(),
                _ => t + c[stage] * h,
            };
            ka[stage] = sys.accelerations(ts, qs, vs, &aux, &mut self.kv[stage])?;
        }
        let h6 = h / 6.0;
        let [_, k2, k3, k4] = &self.kq;
        let [v1, v2, v3, v4] = &self.kv;
        let n = s.q.len();
        let (k2, k3, k4) = (&k2[..n], &k3[..n], &k4[..n]);
        let (v1, v2, v3, v4) = (&v1[..n], &v2[..n], &v3[..n], &v4[..n]);
        let (q, qd) = (&mut s.q[..n], &mut s.qd[..n]);
        for i in 0..n {
            // k1 = q̇ itself, read before it is updated
            q[i] += h6 * (qd[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            qd[i] += h6 * (v1[i] + 2.0 * v2[i] + 2.0 * v3[i] + v4[i]);
        }
        for i in 0..N_AUX {
            s.aux[i] += h6 * (ka[0][i] + 2.0 * ka[1][i] + 2.0 * ka[2][i] + ka[3][i]);
        }
        s.t = t + h;
        self.stats.evaluations += 4;
        Ok(())
    }
}

impl Integrator for Rk4 {
    fn start<S: SecondOrderSystem>(&mut self, _: &mut S, _: &State) -> Result<(), SolverError> {
        Ok(())
    }

    fn step<S: SecondOrderSystem>(
        &mut self,
        sys: &mut S,
        s: &mut State,
        h: f64,
    ) -> Result<(), SolverError> {
        let (t0, t1) = (s.t, s.t + h);
        let close = jump_tolerance(t1, h);
        if self.next_t >= t1 + close {
            self.advance(sys, s, h, false)?;
            self.stats.steps += 1;
            return Ok(());
        }
        // a jump at the step's start was the previous step's end
        while self.next_t <= t0 + close {
            self.pass_jump();
        }
        let mut t = t0;
        loop {
            let tb = self.next_t;
            if tb < t1 + close {
                // to the jump, with the left limit at its end
                self.advance(sys, s, tb - t, true)?;
                s.t = tb;
                sys.jump(tb, &s.q, &s.qd, &mut s.aux);
                self.pass_jump();
                t = tb;
                if tb >= t1 - close {
                    break;
                }
            } else {
                // the whole step when no jump cut it (t1 − t0 may differ
                // from h in its last bit)
                let rest = if t == t0 { h } else { t1 - t };
                self.advance(sys, s, rest, false)?;
                break;
            }
        }
        self.stats.steps += 1;
        Ok(())
    }

    fn stats(&self) -> Stats {
        self.stats
    }
}
