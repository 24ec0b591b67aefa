//! Parquet output: schemas, writers and the atomic file protocol.
//!
//! * [`history`] — one run's sampled history (`sweep simulate`);
//! * [`table`] — generic column tables and part files (`sweep run`);
//! * [`atomic`] — temporary file, then rename.

pub mod atomic;
pub mod history;
pub mod table;
