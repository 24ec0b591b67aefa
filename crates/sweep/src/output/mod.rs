//! Parquet output: schemas, writers and the atomic file protocol.
//!
//! * [`history`] — one run's sampled history (`sweep simulate`);
//! * [`table`] — generic column tables and part files (`sweep run`);
//! * [`atomic`] — temporary file, then rename;
//! * [`integrity`] — content hashes, `sweep verify`, stale temporaries;
//! * [`lock`] — one writer per results folder and shard;
//! * [`provenance`] — the build's and the host's metadata.

pub mod atomic;
pub mod history;
pub mod integrity;
pub mod lock;
pub mod provenance;
pub mod table;
