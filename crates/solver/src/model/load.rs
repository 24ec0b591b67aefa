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
}

impl NodalLoad {
    /// Generalized force on the node's (x, y, θ) at time `t`, the node having
    /// orientation `theta` (used by link-frame loads).
    #[inline]
    pub fn force(&self, t: f64, theta: f64) -> [f64; 3] {
        let p = self.profile.eval(t);
        let [fx, fy, m] = self.amplitude;
        match self.frame {
            Frame::Global => [p * fx, p * fy, p * m],
            Frame::Link => {
                let (s, c) = theta.sin_cos();
                [p * (c * fx - s * fy), p * (s * fx + c * fy), p * m]
            }
        }
    }
}
