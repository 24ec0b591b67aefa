//! Integration tests of flexlink: one binary, one module per subject.

mod alloc;
mod architecture;
mod chains;
mod cli;
mod common;
mod continuum;
mod conventional;
mod designs;
mod dynamics;
mod element;
mod figures;
mod grid;
mod implicit;
mod integrate;
mod linalg;
mod loads;
mod motions;
mod params;
mod plot;
mod readme;
mod scenario_errors;
mod solvers;
mod stability;
mod statics;
