//! Model: a validated scenario turned into an immutable description of the
//! system — mesh, reduced coordinates, loads and run settings — shared by every
//! run (and thread) that simulates it.

pub mod conventional;
pub mod load;
pub mod mesh;
pub mod reduction;

use crate::error::ScenarioError;
use crate::linalg::MassSolverKind;
use crate::scenario::{Formulation, LoadPoint, NamedPoint, Scenario};
pub use conventional::{
    Anchor, AngleConstraint, Conventional, LinkEnds, PointConstraint, RigidBody,
};
pub use load::NodalLoad;
pub use mesh::{Element, LinkNodes, Mesh, Node};
pub use reduction::{Reduction, FIXED};

impl Model {
    /// Whether the base and every joint are driven by a prescribed motion
    /// (then the equivalent rigid-link manipulator is known kinematically).
    pub fn fully_driven(&self) -> bool {
        let driven = |j: u32| {
            self.scenario
                .actuator
                .iter()
                .any(|a| a.joint == j && a.kind == crate::scenario::ActuatorKind::Motion)
        };
        (0..self.scenario.link.len() as u32).all(driven)
    }
}

/// A flexible revolute joint: radial spring and damper between two points
/// that coincide at rest (Fig. 3b): the two nodes in the proposed
/// formulation, the ends of the rigid zones in the conventional one.
#[derive(Clone, Debug, PartialEq)]
pub struct FlexibleJoint {
    /// Last node of the inboard link.
    pub node_a: usize,
    /// First node of the outboard link.
    pub node_b: usize,
    /// Signed arm from `node_a` to its point, along its orientation (m).
    pub arm_a: f64,
    /// Signed arm from `node_b` to its point (m).
    pub arm_b: f64,
    /// Radial stiffness (N/m).
    pub stiffness: f64,
    /// Radial damping (N·s/m).
    pub damping: f64,
}

/// An actuator resolved to nodes (see [`crate::scenario::Actuator`]).
#[derive(Clone, Debug, PartialEq)]
pub struct JointActuator {
    /// Torque, motion or PD.
    pub kind: crate::scenario::ActuatorKind,
    /// Stator node (inboard link's last node); `None` at the base.
    pub stator: Option<usize>,
    /// Rotor node (outboard link's first node).
    pub rotor: usize,
    /// Torque amplitude (N·m).
    pub torque: f64,
    /// Time profile of the torque.
    pub profile: crate::scenario::Profile,
    /// Prescribed angle or PD reference.
    pub motion: Option<crate::scenario::Motion>,
    /// PD gains (N·m/rad, N·m·s/rad).
    pub kp: f64,
    /// See `kp`.
    pub kd: f64,
    /// Base angle (rad): the stator's orientation at the base.
    pub base_angle: f64,
}

impl JointActuator {
    /// Relative angle and rate (rotor − stator) in full coordinates.
    #[inline]
    pub fn relative(&self, x: &[f64], xd: &[f64]) -> (f64, f64) {
        let r = 3 * self.rotor + 2;
        match self.stator {
            Some(st) => (x[r] - x[3 * st + 2], xd[r] - xd[3 * st + 2]),
            None => (x[r] - self.base_angle, xd[r]),
        }
    }

    /// Torque of a torque actuator at time `t` (N·m), 0 for the other kinds.
    #[inline]
    pub fn prescribed_torque(&self, t: f64) -> f64 {
        if self.kind == crate::scenario::ActuatorKind::Torque {
            self.torque * self.profile.eval(t)
        } else {
            0.0
        }
    }

    /// Torque of a torque or PD actuator at time `t` in state `(x, ẋ)` (N·m);
    /// 0 for a motion actuator (its torque is a constraint reaction).
    #[inline]
    pub fn applied_torque(&self, t: f64, x: &[f64], xd: &[f64]) -> f64 {
        use crate::scenario::ActuatorKind::*;
        match self.kind {
            Torque => self.torque * self.profile.eval(t),
            Motion => 0.0,
            Pd => {
                let (phi, dphi, _) = self.motion.as_ref().map_or((0.0, 0.0, 0.0), |m| m.eval(t));
                let (a, da) = self.relative(x, xd);
                self.kp * (phi - a) + self.kd * (dphi - da)
            }
        }
    }
}

/// The equivalent rigid system of a single pinned link driven by a torque
/// actuator, or by none (eq. 15):
/// `J·θ̈ = T_hub(t) − α·J·θ̇`, `J = ρ·L³/3` about the pin.
#[derive(Clone, Debug, PartialEq)]
pub struct RigidEquivalent {
    /// Polar moment of inertia about the pin (kg·m²).
    pub j: f64,
    /// Mass-proportional damping α (1/s).
    pub alpha: f64,
    /// Link length (m).
    pub length: f64,
    /// Index of the base actuator in [`Model::actuators`], if any.
    pub actuator: Option<usize>,
}

/// A joint between consecutive links, for output.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointNodes {
    /// Last node of the inboard link.
    pub node_a: usize,
    /// First node of the outboard link.
    pub node_b: usize,
}

/// Run settings resolved from the scenario.
#[derive(Clone, Debug, PartialEq)]
pub struct RunSettings {
    /// Fixed step (s).
    pub dt: f64,
    /// Number of steps; the run ends at `n_steps · dt` ≥ end_time.
    pub n_steps: u64,
    /// Steps between output samples (≥ 1).
    pub sample_every: u64,
    /// Blow-up bound on nodal displacement (m).
    pub blowup_bound: f64,
    /// Factorization of the reduced mass matrix.
    pub mass_solver: MassSolverKind,
    /// The time integrator.
    pub method: crate::integrate::Method,
}

/// An immutable model.
#[derive(Clone, Debug)]
pub struct Model {
    /// The scenario it was built from.
    pub scenario: Scenario,
    /// Nodes and elements.
    pub mesh: Mesh,
    /// Constraint reduction.
    pub reduction: Reduction,
    /// Loads resolved to nodes.
    pub loads: Vec<NodalLoad>,
    /// Run settings.
    pub settings: RunSettings,
    /// Element mass matrices in element axes (eq. 3), one per element.
    pub local_mass: Vec<[[f64; 6]; 6]>,
    /// The elements in pairs for the two-lane force kernel.
    pub pairs: Vec<crate::lanes::ElementPair>,
    /// Every joint between consecutive links (k = 1.. in chain order).
    pub joints: Vec<JointNodes>,
    /// The flexible joints.
    pub flexible_joints: Vec<FlexibleJoint>,
    /// Torque actuators, in file order.
    pub actuators: Vec<JointActuator>,
    /// Eq. (15)'s rigid system, integrated beside a single pinned link.
    pub rigid_equivalent: Option<RigidEquivalent>,
    /// Proposed or conventional.
    pub formulation: Formulation,
    /// Each link's end nodes and the arms to its end points.
    pub link_ends: Vec<LinkEnds>,
    /// Rigid bodies and constraints of the conventional formulation (empty
    /// in the proposed one).
    pub conventional: Conventional,
    /// Times in (0, end_time] where a load or torque jumps or a motion's
    /// acceleration does, increasing: implicit methods end a step there and
    /// start the next from the accelerations after the jump.
    pub jumps: Vec<f64>,
}

/// Largest model (reduced coordinates) solved with dense `n × n` matrices:
/// `mass_solver = "dense"` (one matrix) or the implicit
/// `integrator = "generalized_alpha"` (three: its iteration matrix and the
/// mass form's, 24·n² bytes, 216 MB here; each factorization O(n³), about
/// 2 s here). The banded and block-tridiagonal solvers of RK4 take any model
/// of at most [`crate::scenario::MAX_ELEMENTS`] elements.
pub const MAX_DENSE_MATRIX_COORDINATES: usize = 3000;

/// Refuses a dense solver for a model too large for it.
fn dense_fits(
    sc: &Scenario,
    origin: &str,
    n: usize,
    mass_solver: MassSolverKind,
) -> Result<(), ScenarioError> {
    let max = MAX_DENSE_MATRIX_COORDINATES;
    let field = if sc.simulation.integrator == crate::scenario::IntegratorChoice::GeneralizedAlpha {
        "simulation.integrator"
    } else if mass_solver == MassSolverKind::Dense {
        "simulation.mass_solver"
    } else {
        return Ok(());
    };
    if n <= max {
        return Ok(());
    }
    Err(ScenarioError::Invalid {
        file: origin.to_string(),
        violations: vec![crate::error::Violation {
            field: field.to_string(),
            rule: format!(
                "uses dense n × n matrices, for at most {max} reduced coordinates; this model has {n} (use fewer elements, or rk4 with mass_solver = \"auto\")"
            ),
        }],
    })
}

impl Model {
    /// Validates and builds. `origin` names the scenario's file in errors.
    pub fn build(sc: &Scenario, origin: &str) -> Result<Model, ScenarioError> {
        sc.validate(origin)?;
        let mesh = Mesh::build(sc);
        let reduction = Reduction::build(sc, &mesh);
        let conv = sc.formulation == Formulation::Conventional;
        let link_ends: Vec<LinkEnds> = mesh
            .links
            .iter()
            .zip(&sc.link)
            .map(|(ln, l)| LinkEnds {
                first: ln.first,
                root_arm: if conv { -l.rigid_left } else { 0.0 },
                last: ln.last,
                tip_arm: if conv { l.rigid_right } else { 0.0 },
            })
            .collect();
        let loads = sc
            .load
            .iter()
            .map(|l| {
                let le = link_ends[l.link as usize - 1];
                let (node, arm) = match l.at {
                    LoadPoint::Named(NamedPoint::Tip) => (le.last, le.tip_arm),
                    LoadPoint::Named(NamedPoint::First) => (le.first, le.root_arm),
                    LoadPoint::Node(k) => (le.first + k as usize, 0.0),
                };
                NodalLoad {
                    node,
                    frame: l.frame,
                    amplitude: [l.fx, l.fy, l.moment],
                    profile: l.profile.clone(),
                    arm,
                }
            })
            .collect();
        let s = &sc.simulation;
        let dt = s.time_step;
        let n_steps = ((s.end_time / dt) - 1e-9).ceil().max(1.0) as u64;
        let si = s.sample_interval.unwrap_or(s.end_time / 500.0);
        let sample_every = ((si / dt).round() as u64).max(1);
        let mass_solver = MassSolverKind::resolve(s.mass_solver, &reduction.blocks);
        dense_fits(sc, origin, reduction.n_red(), mass_solver)?;
        let local_mass: Vec<[[f64; 6]; 6]> = mesh
            .elements
            .iter()
            .map(|e| crate::element::local_mass(&e.props))
            .collect();
        let pairs = crate::lanes::ElementPair::build(
            &mesh
                .elements
                .iter()
                .map(|e| (e.node_i, e.node_j, e.props))
                .collect::<Vec<_>>(),
            &local_mass,
        );
        let joints: Vec<JointNodes> = (0..mesh.links.len().saturating_sub(1))
            .map(|k| JointNodes {
                node_a: mesh.links[k].last,
                node_b: mesh.links[k + 1].first,
            })
            .collect();
        let flexible_joints = sc
            .joint
            .iter()
            .filter(|j| j.kind == crate::scenario::JointKind::Flexible)
            .map(|j| {
                let k = j.between[0] as usize - 1;
                FlexibleJoint {
                    node_a: joints[k].node_a,
                    node_b: joints[k].node_b,
                    arm_a: link_ends[k].tip_arm,
                    arm_b: link_ends[k + 1].root_arm,
                    stiffness: j.radial_stiffness,
                    damping: j.radial_damping,
                }
            })
            .collect();
        let actuators = sc
            .actuator
            .iter()
            .map(|a| {
                let (stator, rotor) = if a.joint == 0 {
                    (None, mesh.links[0].first)
                } else {
                    let jn = joints[a.joint as usize - 1];
                    (Some(jn.node_a), jn.node_b)
                };
                JointActuator {
                    kind: a.kind,
                    stator,
                    rotor,
                    torque: a.torque,
                    profile: a.profile.clone(),
                    motion: a.motion.clone(),
                    kp: a.kp,
                    kd: a.kd,
                    base_angle: sc.base.angle,
                }
            })
            .collect();
        let rigid_equivalent = (sc.base.support == crate::scenario::Support::Pinned
            && sc.link.len() == 1
            && sc
                .actuator
                .iter()
                .all(|a| a.kind == crate::scenario::ActuatorKind::Torque))
        .then(|| {
            let l = &sc.link[0];
            RigidEquivalent {
                j: l.mass_per_length * l.length.powi(3) / 3.0,
                alpha: l.alpha,
                length: l.length,
                actuator: sc.actuator.iter().position(|a| a.joint == 0),
            }
        });
        let conventional = if conv {
            Conventional::build(sc, &mesh, &link_ends)
        } else {
            Conventional::default()
        };
        let mut jumps: Vec<f64> = sc
            .load
            .iter()
            .flat_map(|l| l.profile.jumps())
            .chain(sc.actuator.iter().flat_map(|a| {
                let motion = a.motion.as_ref().map(|m| m.jumps()).unwrap_or_default();
                a.profile.jumps().into_iter().chain(motion)
            }))
            .filter(|&t| t > 0.0 && t <= s.end_time)
            .collect();
        jumps.sort_by(f64::total_cmp);
        jumps.dedup();
        Ok(Model {
            jumps,
            formulation: sc.formulation,
            link_ends,
            conventional,
            scenario: sc.clone(),
            mesh,
            reduction,
            loads,
            settings: RunSettings {
                dt,
                n_steps,
                sample_every,
                blowup_bound: s.blowup_factor * sc.total_length(),
                mass_solver,
                method: crate::integrate::Method::of(s),
            },
            local_mass,
            pairs,
            joints,
            flexible_joints,
            actuators,
            rigid_equivalent,
        })
    }

    /// Whether the motion is constrained by equations that are kept (the
    /// conventional formulation's joints and pinned base).
    pub fn constrained(&self) -> bool {
        self.conventional.n_equations() > 0
    }

    /// Root point `(x, y)` of link `k` (0-based) in full coordinates: its
    /// first node, or in the conventional formulation the far end of its
    /// left rigid zone.
    pub fn link_root(&self, k: usize, x: &[f64]) -> (f64, f64) {
        let e = &self.link_ends[k];
        let (s, c) = x[3 * e.first + 2].sin_cos();
        (
            x[3 * e.first] + e.root_arm * c,
            x[3 * e.first + 1] + e.root_arm * s,
        )
    }

    /// Tip point `(x, y)` of link `k`: its last node, or in the conventional
    /// formulation the far end of its right rigid zone.
    pub fn link_tip(&self, k: usize, x: &[f64]) -> (f64, f64) {
        let e = &self.link_ends[k];
        let (s, c) = x[3 * e.last + 2].sin_cos();
        (
            x[3 * e.last] + e.tip_arm * c,
            x[3 * e.last + 1] + e.tip_arm * s,
        )
    }

    /// Number of reduced coordinates.
    pub fn n_red(&self) -> usize {
        self.reduction.n_red()
    }

    /// Reduced coordinates of the reference configuration.
    pub fn reference_q(&self) -> Vec<f64> {
        let x = self.mesh.reference();
        self.reduction.red_to_full.iter().map(|&d| x[d]).collect()
    }

    /// Rate of the initial rigid rotation about the base point (rad/s):
    /// `φ̇(0)` of the base's motion when a motion drives the base, else
    /// `initial.angular_velocity` (validation makes them agree when both
    /// are given).
    pub fn initial_rate(&self) -> f64 {
        self.scenario
            .actuator
            .iter()
            .find(|a| a.joint == 0 && a.kind == crate::scenario::ActuatorKind::Motion)
            .and_then(|a| a.motion.as_ref())
            .map_or(self.scenario.initial.angular_velocity, |m| m.initial_rate())
    }

    /// Initial reduced state `(q, q̇)`: the reference configuration, spinning
    /// rigidly about the base point at [`Model::initial_rate`].
    pub fn initial_state(&self) -> (Vec<f64>, Vec<f64>) {
        let q = self.reference_q();
        let w = self.initial_rate();
        let (bx, by) = (self.scenario.base.x, self.scenario.base.y);
        let nodes = &self.mesh.nodes;
        let qd = self
            .reduction
            .red_to_full
            .iter()
            .map(|&d| {
                let n = &nodes[d / 3];
                match d % 3 {
                    0 => -w * (n.y - by),
                    1 => w * (n.x - bx),
                    _ => w,
                }
            })
            .collect();
        (q, qd)
    }
}
