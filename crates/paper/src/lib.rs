//! # flexlink-paper
//!
//! What is specific to the paper, apart from the engine: its figures and
//! Table III drawn from results folders, and its printed values.
//!
//! * [`plot`] — `sweep plot`: the paper's figures (and comparison figures)
//!   from results folders and history files;
//! * [`report`] — a stability table in the layout of the paper's Table III;
//! * [`values`] — the paper's Table III values.
//!
//! It reads results folders through [`flexlink_results`] (their layout and
//! part files) and Parquet, never through the engine, so that the `sweep`
//! binary can link it.

#![warn(missing_docs)]

pub mod plot;
pub mod report;
pub mod values;
