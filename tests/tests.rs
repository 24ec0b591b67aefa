//! Integration tests of flexlink: one binary, one module per subject.

mod cli;
mod common;
mod dynamics;
mod element;
mod linalg;
mod scenario_errors;
mod statics;
