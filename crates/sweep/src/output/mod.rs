//! Parquet output: schemas, writers and the atomic file protocol.

pub mod atomic;
pub mod history;
