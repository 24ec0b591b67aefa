//! Mesh: nodes with absolute coordinates (x, y, θ) and the elements joining
//! them (paper Fig. 2, 4).
//!
//! Each link of length `L_bm` is cut into `n` elements of equal length
//! `L_eo = L_bm / n`. The link's first element carries the left rigid zone
//! (`L_rie = L_rl`), its last element the right one (`L_rre = L_rr`), the others
//! none; a one-element link carries both. In the conventional formulation
//! (see [`super::conventional`]) only the flexible part `L_bm − L_rl − L_rr`
//! is cut into `n` elements without rigid zones, its first node `L_rl` from
//! the link's start. Nodes are numbered from 0 along the
//! chain; node `k` has full DOFs `3k` (x, m), `3k+1` (y, m), `3k+2` (θ, rad).

use crate::element::ElementProps;
use crate::scenario::{Formulation, Scenario};

/// A node in its reference (undeformed) configuration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Node {
    /// Reference x (m).
    pub x: f64,
    /// Reference y (m).
    pub y: f64,
    /// Reference orientation θ (rad).
    pub theta: f64,
    /// Link index (0-based) the node belongs to.
    pub link: usize,
}

/// An element joining nodes `i` and `i + 1`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Element {
    /// First node.
    pub node_i: usize,
    /// Second node.
    pub node_j: usize,
    /// Link index (0-based).
    pub link: usize,
    /// Constant properties.
    pub props: ElementProps,
}

/// Range of nodes that belong to one link.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinkNodes {
    /// First node of the link.
    pub first: usize,
    /// Last node of the link (its tip).
    pub last: usize,
}

/// Nodes and elements of the whole chain.
#[derive(Clone, Debug, PartialEq)]
pub struct Mesh {
    /// All nodes, in chain order.
    pub nodes: Vec<Node>,
    /// All elements, in chain order.
    pub elements: Vec<Element>,
    /// Node range of each link.
    pub links: Vec<LinkNodes>,
}

impl Mesh {
    /// Meshes a (validated) scenario's links, laid out straight from the base
    /// point along the base angle.
    pub fn build(sc: &Scenario) -> Mesh {
        let mut nodes = Vec::new();
        let mut elements = Vec::new();
        let mut links = Vec::new();
        let (c, s) = (sc.base.angle.cos(), sc.base.angle.sin());
        let mut start = 0.0;
        let conventional = sc.formulation == Formulation::Conventional;
        for (k, l) in sc.link.iter().enumerate() {
            let n = l.elements as usize;
            // conventional: only the flexible part, from L_rl to L − L_rr
            let (offset, meshed) = if conventional {
                (l.rigid_left, l.length - l.rigid_left - l.rigid_right)
            } else {
                (0.0, l.length)
            };
            let leo = meshed / n as f64;
            let first = nodes.len();
            for e in 0..=n {
                let r = start + offset + leo * e as f64;
                nodes.push(Node {
                    x: sc.base.x + r * c,
                    y: sc.base.y + r * s,
                    theta: sc.base.angle,
                    link: k,
                });
            }
            for e in 0..n {
                let lri = if e == 0 && !conventional {
                    l.rigid_left
                } else {
                    0.0
                };
                let lrr = if e == n - 1 && !conventional {
                    l.rigid_right
                } else {
                    0.0
                };
                elements.push(Element {
                    node_i: first + e,
                    node_j: first + e + 1,
                    link: k,
                    props: ElementProps::new(
                        leo,
                        lri,
                        lrr,
                        l.ea,
                        l.ei,
                        l.mass_per_length,
                        l.alpha,
                        l.beta,
                    )
                    .with_strain(l.axial_strain),
                });
            }
            links.push(LinkNodes {
                first,
                last: first + n,
            });
            start += l.length;
        }
        Mesh {
            nodes,
            elements,
            links,
        }
    }

    /// Number of full coordinates (3 per node).
    pub fn n_full(&self) -> usize {
        3 * self.nodes.len()
    }

    /// Reference full coordinates.
    pub fn reference(&self) -> Vec<f64> {
        self.nodes
            .iter()
            .flat_map(|n| [n.x, n.y, n.theta])
            .collect()
    }
}
