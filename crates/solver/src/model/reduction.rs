//! Reduced coordinates: the constant linear map from the reduced coordinates
//! `q` to the full nodal coordinates, `x = T·q + x_fixed`.
//!
//! Supports (and later joints) are linear equality constraints on nodal
//! coordinates, so `T` has one 1 per free full coordinate and none for a fixed
//! one: each full DOF is either *free* (it is reduced coordinate `r`) or *fixed*
//! (it keeps its reference value). The reduced mass matrix `Tᵀ·M·T` and forces
//! `Tᵀ·F` are then scatter-adds of element contributions through the map, and
//! the reduced coordinates keep the chain order, so `Tᵀ·M·T` is banded with a
//! half-bandwidth found once here.

use super::mesh::Mesh;
use crate::linalg::BlockLayout;
use crate::scenario::{Formulation, Scenario, Support};

/// Marker for a full DOF that is fixed.
pub const FIXED: u32 = u32::MAX;

/// The map `x = T·q + x_fixed`.
#[derive(Clone, Debug, PartialEq)]
pub struct Reduction {
    /// For each full DOF, its reduced index or [`FIXED`].
    pub full_to_red: Vec<u32>,
    /// Value of each full DOF when fixed (its reference value), else 0.
    pub fixed_value: Vec<f64>,
    /// For each reduced coordinate, the full DOF it is.
    pub red_to_full: Vec<usize>,
    /// For each element, the reduced indices of its six local DOFs.
    pub element_dofs: Vec<[u32; 6]>,
    /// Half-bandwidth of `Tᵀ·M·T` (max |r − s| over coupled pairs).
    pub bandwidth: usize,
    /// Block-tridiagonal layout of `Tᵀ·M·T`: the reduced coordinates of each
    /// node, merged where an element would couple non-neighbouring blocks
    /// (at a perfect joint the outboard node's θ joins a neighbour's block).
    pub blocks: BlockLayout,
    /// (full DOF, reduced coordinate) of every full DOF that is not fixed,
    /// in full order: the non-zero entries of `T`.
    pub free_pairs: Vec<(u32, u32)>,
    /// Nodes whose three coordinates are the reduced coordinates
    /// `r, r + 1, r + 2` (link nodes away from joints and supports), as runs
    /// (first node `k`, its `r`, number of nodes `n`) of consecutive nodes
    /// with consecutive coordinates: `x[3k..3(k+n)] = q[r..r+3n]`.
    pub free_node_runs: Vec<(u32, u32, u32)>,
    /// The entries of `free_pairs` not in `free_node_runs`, as runs (first full DOF, first
    /// reduced coordinate, length) where both indices advance together:
    /// `x[d..d+n] = q[r..r+n]`.
    pub free_runs: Vec<(u32, u32, u32)>,
    /// Nodes not in `free_node_runs` whose angle changes during a run (free or
    /// driven θ); the others keep their reference angle, whose sine and
    /// cosine are computed once.
    pub varying_angles: Vec<u32>,
    /// Rheonomic part `g(t)`: (full DOF, index of its motion actuator in the
    /// scenario's `[[actuator]]` list); `x_d = (T·q)_d + φ(t)`.
    pub driven: Vec<(usize, usize)>,
}

impl Reduction {
    /// Builds the map from the base support.
    pub fn build(sc: &Scenario, mesh: &Mesh) -> Reduction {
        let n_full = mesh.n_full();
        let reference = mesh.reference();
        // The conventional formulation keeps the pinned base and the perfect
        // joints as nonlinear constraints (see super::conventional); a clamp
        // fixes the first node in both.
        let conventional = sc.formulation == Formulation::Conventional;
        let mut fixed = vec![false; n_full];
        if !conventional || sc.base.support == Support::Clamped {
            fixed[0] = true;
            fixed[1] = true;
        }
        if sc.base.support == Support::Clamped {
            fixed[2] = true;
        }
        // Perfect joints (eq. 17): the first node of link k + 1 shares x and y
        // with the last node of link k, which comes earlier in the chain.
        let mut same_as: Vec<Option<usize>> = vec![None; n_full];
        if !conventional {
            for (a, b) in perfect_joints(sc, mesh) {
                same_as[3 * b] = Some(3 * a);
                same_as[3 * b + 1] = Some(3 * a + 1);
            }
        }
        // Prescribed motion: the rotor's θ is the stator's θ plus φ(t) (at the
        // base: the fixed base angle plus φ(t)), eliminated like a joint.
        let mut driven = Vec::new();
        for (i, act) in sc.actuator.iter().enumerate() {
            if act.kind != crate::scenario::ActuatorKind::Motion {
                continue;
            }
            if act.joint == 0 {
                fixed[2] = true;
                driven.push((2, i));
            } else if conventional {
                // kept as an equation (super::conventional::AngleConstraint)
                continue;
            } else {
                let k = act.joint as usize - 1;
                let (a, b) = (mesh.links[k].last, mesh.links[k + 1].first);
                same_as[3 * b + 2] = Some(3 * a + 2);
                driven.push((3 * b + 2, i));
            }
        }
        let mut full_to_red = vec![FIXED; n_full];
        let mut fixed_value = vec![0.0; n_full];
        let mut red_to_full = Vec::new();
        for d in 0..n_full {
            if let Some(m) = same_as[d] {
                full_to_red[d] = full_to_red[m];
                fixed_value[d] = fixed_value[m];
            } else if fixed[d] {
                fixed_value[d] = reference[d];
            } else {
                full_to_red[d] = red_to_full.len() as u32;
                red_to_full.push(d);
            }
        }
        let element_dofs: Vec<[u32; 6]> = mesh
            .elements
            .iter()
            .map(|e| {
                let mut ix = [FIXED; 6];
                for a in 0..3 {
                    ix[a] = full_to_red[3 * e.node_i + a];
                    ix[3 + a] = full_to_red[3 * e.node_j + a];
                }
                ix
            })
            .collect();
        let mut bandwidth = 0;
        for ix in &element_dofs {
            for &a in ix.iter().filter(|&&a| a != FIXED) {
                for &b in ix.iter().filter(|&&b| b != FIXED) {
                    bandwidth = bandwidth.max((a as i64 - b as i64).unsigned_abs() as usize);
                }
            }
        }
        let node_of: Vec<u32> = red_to_full.iter().map(|&d| (d / 3) as u32).collect();
        let blocks = BlockLayout::from_groups(&node_of, &element_dofs);
        let free_pairs: Vec<(u32, u32)> = full_to_red
            .iter()
            .enumerate()
            .filter(|(_, &r)| r != FIXED)
            .map(|(d, &r)| (d as u32, r))
            .collect();
        let is_driven = |d: usize| driven.iter().any(|&(dd, _)| dd == d);
        let free_nodes: Vec<(u32, u32)> = (0..mesh.nodes.len())
            .filter(|&k| {
                let r = full_to_red[3 * k];
                r != FIXED
                    && full_to_red[3 * k + 1] == r + 1
                    && full_to_red[3 * k + 2] == r + 2
                    && !is_driven(3 * k + 2)
                    && !same_as[3 * k..3 * k + 3].iter().any(Option::is_some)
            })
            .map(|k| (k as u32, full_to_red[3 * k]))
            .collect();
        let mut in_free_node = vec![false; mesh.nodes.len()];
        for &(k, _) in &free_nodes {
            in_free_node[k as usize] = true;
        }
        let mut free_node_runs: Vec<(u32, u32, u32)> = Vec::new();
        for &(k, r) in &free_nodes {
            match free_node_runs.last_mut() {
                Some((k0, r0, n)) if *k0 + *n == k && *r0 + 3 * *n == r => *n += 1,
                _ => free_node_runs.push((k, r, 1)),
            }
        }
        let varying_angles = (0..mesh.nodes.len())
            .filter(|&k| {
                !in_free_node[k] && (full_to_red[3 * k + 2] != FIXED || is_driven(3 * k + 2))
            })
            .map(|k| k as u32)
            .collect();
        let mut free_runs: Vec<(u32, u32, u32)> = Vec::new();
        for &(d, r) in free_pairs
            .iter()
            .filter(|&&(d, _)| !in_free_node[d as usize / 3])
        {
            match free_runs.last_mut() {
                Some((d0, r0, n)) if *d0 + *n == d && *r0 + *n == r => *n += 1,
                _ => free_runs.push((d, r, 1)),
            }
        }
        Reduction {
            free_node_runs,
            free_runs,
            free_pairs,
            varying_angles,
            blocks,
            full_to_red,
            fixed_value,
            red_to_full,
            element_dofs,
            bandwidth,
            driven,
        }
    }

    /// Number of reduced coordinates.
    pub fn n_red(&self) -> usize {
        self.red_to_full.len()
    }

    /// Full coordinates from reduced ones: `x = T·q + x_fixed`.
    pub fn expand(&self, q: &[f64], x: &mut [f64]) {
        for (d, (&r, &f)) in self.full_to_red.iter().zip(&self.fixed_value).enumerate() {
            x[d] = if r == FIXED { f } else { q[r as usize] };
        }
    }

    /// Full velocities from reduced ones: `ẋ = T·q̇`.
    pub fn expand_rate(&self, qd: &[f64], xd: &mut [f64]) {
        for (d, &r) in self.full_to_red.iter().enumerate() {
            xd[d] = if r == FIXED { 0.0 } else { qd[r as usize] };
        }
    }
}

/// Node pairs `(last node of link k, first node of link k + 1)` joined by a
/// perfect joint: every consecutive pair when the scenario lists no joints.
pub fn perfect_joints(sc: &Scenario, mesh: &Mesh) -> Vec<(usize, usize)> {
    super::conventional::perfect_joint_links(sc, mesh)
        .into_iter()
        .map(|k| (mesh.links[k].last, mesh.links[k + 1].first))
        .collect()
}
