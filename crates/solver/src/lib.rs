//! # flexlink-solver
//!
//! Finite-segment multibody dynamics of planar flexible-link manipulators
//! whose links have rigid zones at their ends, after *Modeling and simulation
//! of planar flexible link manipulators with rigid tip connections to revolute
//! joints* (the "paper"; equation numbers below are its own).
//!
//! Data flow, one module each:
//!
//! 1. [`scenario`] — the TOML description (serde), validated with errors that
//!    name the file, the field and the rule;
//! 2. [`model`] — the immutable model: [`model::mesh`] (nodes with absolute
//!    coordinates x, y, θ and elements with rigid zones),
//!    [`model::reduction`] (reduced coordinates `x = T·q + x_fixed`),
//!    [`model::load`] (nodal loads);
//! 3. [`element`] — element kernels: consistent mass (eqs. 2–4), deformation
//!    (eq. 6), elastic forces as the exact gradient of the strain energy
//!    (eqs. 7–9 corrected), Rayleigh damping (eqs. 10–14); [`lanes`] runs
//!    the force kernel two elements at a time;
//! 4. [`linalg`] — reduced mass matrix storage and factorizations (faer
//!    dense LLᵀ, band Cholesky, block-tridiagonal LDLᵀ);
//! 5. [`dynamics`] — the right-hand side `M_r(q)·q̈ = F_r` (eq. 1);
//! 6. [`system`] — the physics side of time integration: the second-order
//!    system trait and the two formulations as types;
//! 7. [`integrate`] — the method side: the integrator trait, RK4 and
//!    generalized-α with modified Newton;
//! 8. [`simulate`](mod@simulate) and [`observe`] — the run (generic over
//!    system and integrator), blow-up detection, the sampled history and the
//!    [`simulate::Outcome`].
//!
//! [`statics`] holds linearized analyses (static solves, natural
//! frequencies) used for validation; [`stability`] predicts the largest stable
//! RK4 step from the eigenvalues of the linearized system (Table III).
//!
//! Conventions: SI units; full DOFs ordered node by node `(x, y, θ)`, nodes
//! numbered from 0 along the chain; angles counter-clockwise from global X;
//! forces are those acting *on* the nodes (`M·ẍ = F`).

#![warn(missing_docs)]

pub mod batch;
pub mod dae;
pub mod dynamics;
pub mod element;
pub mod error;
pub mod integrate;
pub mod lanes;
pub mod linalg;
pub mod model;
pub mod observe;
pub mod scenario;
pub mod simulate;
pub mod stability;
pub mod statics;
pub mod system;

pub use error::{ScenarioError, SolverError};

/// Version of the model's results: bumped whenever a change of the solver
/// changes what any scenario computes (a new element formulation, a fixed
/// kernel), never for speed alone. A grid case's id includes it, so rows
/// of two model versions never mix in one results folder.
pub const MODEL_VERSION: u32 = 2;
pub use model::Model;
pub use scenario::Scenario;
pub use simulate::{simulate, simulate_until, Cancel, History, Outcome};
