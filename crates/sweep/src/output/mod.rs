//! Parquet output: schemas, writers and the atomic file protocol.
//!
//! * [`history`] — one run's sampled history (`sweep simulate`);
//! * [`table`] — generic column tables and part files (`sweep run`);
//! * [`atomic`] — the Parquet writer, on the atomic-write protocol of
//!   [`flexlink_results::atomic`] (temporary file, then rename);
//! * [`compact`] — `sweep compact`: many small parts into a few large ones;
//! * [`integrity`] — content hashes, `sweep verify`, stale temporaries;
//! * [`layout`] — a results folder's subfolders, one per table
//!   ([`flexlink_results::layout`]);
//! * [`lock`] — one writer per results folder and shard;
//! * [`provenance`] — the build's and the host's metadata.

pub mod atomic;
pub mod compact;
pub mod history;
pub mod integrity;
pub use flexlink_results::layout;
pub mod lock;
pub mod provenance;
pub mod table;
