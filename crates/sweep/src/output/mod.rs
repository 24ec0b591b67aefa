//! Parquet output: schemas, writers and the atomic file protocol.
//!
//! * [`history`] — one run's sampled history (`sweep simulate`);
//! * [`table`] — generic column tables and part files (`sweep run`);
//! * [`atomic`] — temporary file, then rename;
//! * [`integrity`] — content hashes, `sweep verify`, stale temporaries;
//! * [`layout`] — a results folder's subfolders, one per table;
//! * [`lock`] — one writer per results folder and shard;
//! * [`provenance`] — the build's and the host's metadata.

pub mod atomic;
pub mod history;
pub mod integrity;
pub mod layout;
pub mod lock;
pub mod provenance;
pub mod table;
