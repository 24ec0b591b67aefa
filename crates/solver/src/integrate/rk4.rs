//! Classic fixed-step fourth-order Runge–Kutta on the first-order form of
//! eq. (1), `y = (q, q̇, aux)`, `ẏ = (q̇, q̈, aux rates)`: the work integrals
//! ride along as extra states, so that the energy balance is integrated to the
//! same order as the motion. Stage buffers are allocated once in [`Rk4`];
//! [`Rk4::step`](super::Integrator::step) does not allocate.

use super::{Integrator, State, Stats};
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
        }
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
            ka[stage] = sys.accelerations(t + c[stage] * h, qs, vs, &aux, &mut self.kv[stage])?;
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
        self.stats.steps += 1;
        self.stats.evaluations += 4;
        Ok(())
    }

    fn stats(&self) -> Stats {
        self.stats
    }
}
