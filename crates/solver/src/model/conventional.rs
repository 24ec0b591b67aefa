//! The conventional model of the rigid zones (paper section 3, Fig. 5b), the
//! reference the proposed formulation is judged against.
//!
//! Only the flexible part of each link is meshed, with ordinary beam elements
//! (the element kernels with zero rigid lengths): link k's nodes run from
//! `L_rl` to `L − L_rr` along it. Each rigid zone is a [`RigidBody`] fixed to
//! its end node and turning with the node's orientation. The points where the
//! joints act are the far ends of the rigid zones, `p = r_n + a·e(θ_n)` with a
//! signed arm `a` along the node's orientation (`−L_rl` at a link's first
//! node, `+L_rr` at its last); a perfect joint, or the pinned base, is the
//! nonlinear constraint `p_b − p_a = 0` (eq. 16: `x_1 = L_r1·cos θ_1`,
//! `y_1 = L_r1·sin θ_1` at the hub), two equations per joint, solved as an
//! index-1 DAE by [`crate::dae`]. A clamped base fixes the first node (the
//! rigid zone is clamped with it) and is eliminated like the proposed
//! model's supports; a prescribed motion at the base is eliminated as in the
//! proposed model, one at a joint is an [`AngleConstraint`] (the rigid zones
//! turn with their nodes). Loads at a link's tip
//! or first point, and flexible joints, act at the rigid-zone ends and are
//! carried to the node as a force plus a moment.

use super::mesh::Mesh;
use crate::scenario::{JointKind, Scenario, Support};

/// A rigid zone as a rigid body fixed to a node: mass `m = ρ·L_r`, centre at
/// `r_n + c·e(θ_n)` with `c = ±L_r/2`, rotary inertia `m·L_r²/12` about the
/// centre.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigidBody {
    /// The node it is fixed to.
    pub node: usize,
    /// Mass (kg).
    pub mass: f64,
    /// Signed offset of the centre along the node's orientation (m).
    pub centre: f64,
    /// Rotary inertia about the node, `m·c² + m·L_r²/12 = m·L_r²/3` (kg·m²).
    pub inertia: f64,
    /// Mass-proportional Rayleigh constant α of its link (1/s).
    pub alpha: f64,
}

impl RigidBody {
    /// The body's mass matrix on its node's `(x, y, θ)` for orientation
    /// `(cos θ, sin θ)`: `[[m, 0, −m·c·s], [0, m, m·c·cos θ], [·, ·, I_n]]`.
    #[inline]
    pub fn mass_matrix(&self, c: f64, s: f64) -> [[f64; 3]; 3] {
        let mc = self.mass * self.centre;
        [
            [self.mass, 0.0, -mc * s],
            [0.0, self.mass, mc * c],
            [-mc * s, mc * c, self.inertia],
        ]
    }

    /// The centripetal inertia force on the node's `(x, y, θ)`, moved to the
    /// right-hand side: `m·c·θ̇²·(cos θ, sin θ, 0)` (Lagrange's equations of
    /// the body; the centre's acceleration holds `−c·θ̇²·e(θ)`).
    #[inline]
    pub fn centripetal(&self, c: f64, s: f64, theta_dot: f64) -> [f64; 3] {
        let f = self.mass * self.centre * theta_dot * theta_dot;
        [f * c, f * s, 0.0]
    }
}

/// One end of a point constraint or of a flexible joint: a point of a node's
/// rigid zone, or a fixed point of the ground.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Anchor {
    /// `p = r_node + arm·e(θ_node)`.
    Node {
        /// The node.
        node: usize,
        /// Signed arm along the node's orientation (m).
        arm: f64,
    },
    /// A fixed point (m).
    Ground {
        /// x (m).
        x: f64,
        /// y (m).
        y: f64,
    },
}

/// A revolute joint as the constraint `p_b − p_a = 0` (two equations).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointConstraint {
    /// Inboard end (the ground at the base).
    pub a: Anchor,
    /// Outboard end.
    pub b: Anchor,
}

/// A prescribed motion at a joint kept as the equation
/// `θ_rotor − θ_stator − φ(t) = 0` (one row); the torque it takes is the
/// reaction `−λ`. (Eliminating it instead, as the proposed model does, would
/// share the rotor's θ with the stator's and merge the two nodes into one
/// block of five coordinates, padding every block of the mass solver to six.)
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AngleConstraint {
    /// Last node of the inboard link.
    pub stator: usize,
    /// First node of the outboard link.
    pub rotor: usize,
    /// Index of the motion actuator in [`crate::model::Model::actuators`].
    pub actuator: usize,
}

/// Signed arms from each link's end nodes to its end points: the root
/// `r_first + root_arm·e(θ_first)` and the tip `r_last + tip_arm·e(θ_last)`
/// (both arms 0 in the proposed formulation, whose end nodes are the ends).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinkEnds {
    /// First node.
    pub first: usize,
    /// `−L_rl` (conventional) or 0 (m).
    pub root_arm: f64,
    /// Last node.
    pub last: usize,
    /// `L_rr` (conventional) or 0 (m).
    pub tip_arm: f64,
}

/// The conventional model's extra parts (empty in the proposed formulation).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Conventional {
    /// Rigid zones of non-zero length, in chain order.
    pub bodies: Vec<RigidBody>,
    /// The pinned base (if any) and every perfect joint (rows `2k`, `2k + 1`).
    pub constraints: Vec<PointConstraint>,
    /// Prescribed motions at joints (rows after the point constraints').
    pub angles: Vec<AngleConstraint>,
}

impl Conventional {
    /// Builds the rigid bodies and constraints of a conventional scenario.
    pub fn build(sc: &Scenario, mesh: &Mesh, ends: &[LinkEnds]) -> Conventional {
        let mut bodies = Vec::new();
        for (l, e) in sc.link.iter().zip(ends) {
            for (node, lr, sign) in [(e.first, l.rigid_left, -1.0), (e.last, l.rigid_right, 1.0)] {
                if lr > 0.0 {
                    let mass = l.mass_per_length * lr;
                    bodies.push(RigidBody {
                        node,
                        mass,
                        centre: sign * 0.5 * lr,
                        inertia: mass * lr * lr / 3.0,
                        alpha: l.alpha,
                    });
                }
            }
        }
        let mut constraints = Vec::new();
        if sc.base.support == Support::Pinned {
            constraints.push(PointConstraint {
                a: Anchor::Ground {
                    x: sc.base.x,
                    y: sc.base.y,
                },
                b: Anchor::Node {
                    node: ends[0].first,
                    arm: ends[0].root_arm,
                },
            });
        }
        for k in perfect_joint_links(sc, mesh) {
            let (a, b) = joint_anchors(ends, k);
            constraints.push(PointConstraint { a, b });
        }
        let angles = sc
            .actuator
            .iter()
            .enumerate()
            .filter(|(_, a)| a.kind == crate::scenario::ActuatorKind::Motion && a.joint > 0)
            .map(|(i, a)| {
                let k = a.joint as usize - 1;
                AngleConstraint {
                    stator: ends[k].last,
                    rotor: ends[k + 1].first,
                    actuator: i,
                }
            })
            .collect();
        Conventional {
            bodies,
            constraints,
            angles,
        }
    }

    /// Number of constraint equations.
    pub fn n_equations(&self) -> usize {
        2 * self.constraints.len() + self.angles.len()
    }

    /// Rows of the point constraints (metres); the angle rows follow.
    pub fn point_rows(&self) -> usize {
        2 * self.constraints.len()
    }
}

/// The two anchors of the joint between links k and k + 1 (0-based k): the
/// tip of link k and the root of link k + 1.
pub fn joint_anchors(ends: &[LinkEnds], k: usize) -> (Anchor, Anchor) {
    (
        Anchor::Node {
            node: ends[k].last,
            arm: ends[k].tip_arm,
        },
        Anchor::Node {
            node: ends[k + 1].first,
            arm: ends[k + 1].root_arm,
        },
    )
}

/// Inboard link index k (0-based) of every perfect joint (joint between
/// links k and k + 1): every pair when the scenario lists no joints.
pub fn perfect_joint_links(sc: &Scenario, mesh: &Mesh) -> Vec<usize> {
    if sc.joint.is_empty() {
        (0..mesh.links.len().saturating_sub(1)).collect()
    } else {
        sc.joint
            .iter()
            .filter(|j| j.kind == JointKind::Perfect)
            .map(|j| j.between[0] as usize - 1)
            .collect()
    }
}

/// Position `(x, y)` of an anchor in full coordinates `x`, with the node's
/// `(cos θ, sin θ)` given by `cs`.
#[inline]
pub fn anchor_point(a: &Anchor, x: &[f64], cs: &[(f64, f64)]) -> (f64, f64) {
    match *a {
        Anchor::Node { node, arm } => {
            let (c, s) = cs[node];
            (x[3 * node] + arm * c, x[3 * node + 1] + arm * s)
        }
        Anchor::Ground { x: gx, y: gy } => (gx, gy),
    }
}

/// Velocity of an anchor: `ṙ + arm·θ̇·(−sin θ, cos θ)`.
#[inline]
pub fn anchor_velocity(a: &Anchor, xd: &[f64], cs: &[(f64, f64)]) -> (f64, f64) {
    match *a {
        Anchor::Node { node, arm } => {
            let (c, s) = cs[node];
            let w = xd[3 * node + 2];
            (xd[3 * node] - arm * w * s, xd[3 * node + 1] + arm * w * c)
        }
        Anchor::Ground { .. } => (0.0, 0.0),
    }
}
