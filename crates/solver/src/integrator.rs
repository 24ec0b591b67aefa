//! Classic fixed-step fourth-order Runge–Kutta on the first-order form of
//! eq. (1), `y = (q, q̇, W_ext, W_diss, W_M)`,
//! `ẏ = (q̇, M_r⁻¹·F_r, P_ext, P_diss, P_M)`. The three work integrals ride along as extra states so that the energy
//! balance is integrated to the same order as the motion. Stage buffers are
//! allocated once in [`Rk4`]; [`Rk4::step`] does not allocate.

use crate::dynamics::{accelerations, Workspace};
use crate::error::SolverError;
use crate::model::Model;

/// State of a run in reduced coordinates.
#[derive(Clone, Debug, PartialEq)]
pub struct State {
    /// Time (s).
    pub t: f64,
    /// Reduced coordinates.
    pub q: Vec<f64>,
    /// Reduced velocities.
    pub qd: Vec<f64>,
    /// Work done by external loads since t = 0 (J).
    pub external_work: f64,
    /// Energy dissipated by damping since t = 0 (J).
    pub dissipated: f64,
    /// Work of the neglected velocity-dependent inertia since t = 0 (J):
    /// `KE + U − W_ext + W_diss − W_M` is constant.
    pub neglected_inertia_work: f64,
    /// Eq. (15)'s rigid system (angle relative to the base angle (rad), rate
    /// (rad/s)), when the model has one.
    pub rigid: [f64; 2],
}

/// RK4 stage buffers: the stage coordinates, and each stage's velocities
/// (`kq`, also the stage's `q̇` argument) and accelerations (`kv`).
#[derive(Clone, Debug)]
pub struct Rk4 {
    qs: Vec<f64>,
    kq: [Vec<f64>; 4],
    kv: [Vec<f64>; 4],
}

impl Rk4 {
    /// Buffers for `n` reduced coordinates.
    pub fn new(n: usize) -> Rk4 {
        let z = || vec![0.0; n];
        Rk4 {
            qs: z(),
            kq: [z(), z(), z(), z()],
            kv: [z(), z(), z(), z()],
        }
    }

    /// Advances `s` by one step `h`.
    pub fn step(
        &mut self,
        model: &Model,
        ws: &mut Workspace,
        s: &mut State,
        h: f64,
    ) -> Result<(), SolverError> {
        let t = s.t;
        let mut pw = [[0.0f64; 3]; 4];
        let mut kr = [[0.0f64; 2]; 4];
        let c = [0.0, 0.5, 0.5, 1.0];
        for stage in 0..4 {
            let (prev, cur) = self.kq.split_at_mut(stage);
            let vs = &mut cur[0];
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
            }
            // stage 1 is evaluated at the state itself
            let (qs, vs): (&[f64], &[f64]) = if stage == 0 {
                (&s.q, &s.qd)
            } else {
                (&self.qs, &self.kq[stage])
            };
            let p = accelerations(model, ws, t + c[stage] * h, qs, vs, &mut self.kv[stage])?;
            pw[stage] = [p.external, p.dissipated, p.neglected_inertia];
            if let Some(re) = &model.rigid_equivalent {
                let w = if stage == 0 {
                    s.rigid[1]
                } else {
                    s.rigid[1] + c[stage] * h * kr[stage - 1][1]
                };
                let torque = re.actuator.map_or(0.0, |a| {
                    model.actuators[a].prescribed_torque(t + c[stage] * h)
                });
                kr[stage] = [w, torque / re.j - re.alpha * w];
            }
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
        s.external_work += h6 * (pw[0][0] + 2.0 * pw[1][0] + 2.0 * pw[2][0] + pw[3][0]);
        s.dissipated += h6 * (pw[0][1] + 2.0 * pw[1][1] + 2.0 * pw[2][1] + pw[3][1]);
        s.neglected_inertia_work += h6 * (pw[0][2] + 2.0 * pw[1][2] + 2.0 * pw[2][2] + pw[3][2]);
        for i in 0..2 {
            s.rigid[i] += h6 * (kr[0][i] + 2.0 * kr[1][i] + 2.0 * kr[2][i] + kr[3][i]);
        }
        s.t = t + h;
        Ok(())
    }
}
