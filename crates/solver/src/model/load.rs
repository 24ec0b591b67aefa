//! Nodal loads: forces and moments at nodes, scaled by a time profile.

use crate::scenario::{Frame, Profile};

/// A load resolved to one node.
#[derive(Clone, Debug, PartialEq)]
pub struct NodalLoad {
    /// Loaded node.
    pub node: usize,
    /// Frame of (fx, fy).
    pub frame: Frame,
    /// (fx (N), fy (N), moment (N·m)) at profile value 1.
    pub amplitude: [f64; 3],
    /// Time profile.
    pub profile: Profile,
    /// Signed arm (m) from the node, along its orientation, to the point
    /// where the load acts: a rigid tip in the conventional formulation
    /// (Fig. 5b), 0 otherwise.
    pub arm: f64,
}

impl NodalLoad {
    /// Generalized force on the node's (x, y, θ) at time `t`, the node having
    /// orientation `theta` (used by link-frame loads and by the arm).
    #[inline]
    pub fn force(&self, t: f64, theta: f64) -> [f64; 3] {
        let p = self.profile.eval(t);
        let [fx, fy, m] = self.amplitude;
        let mut f = match self.frame {
            Frame::Global => [p * fx, p * fy, p * m],
            Frame::Link => {
                let (s, c) = theta.sin_cos();
                [p * (c * fx - s * fy), p * (s * fx + c * fy), p * m]
            }
        };
        if self.arm != 0.0 {
            // carried to the node: plus the moment of the force about it
            let (s, c) = theta.sin_cos();
            f[2] += self.arm * (c * f[1] - s * f[0]);
        }
        f
    }
}
