//! # flexlink-sweep
//!
//! The command-line side of flexlink: reads scenario files, runs them with
//! [`flexlink_solver`] and writes the results as Parquet.
//!
//! * [`cli`] — the `sweep` command line (clap);
//! * [`grid`] → [`runner`] → [`exec`] → [`output`]: a grid file expanded into
//!   cases, each case run (simulation metrics or a stability search), the
//!   cases run in parallel and streamed into Parquet parts;
//! * `sweep plot` and the Table III report are [`flexlink_paper`]'s, which
//!   reads results folders through [`flexlink_results`];
//! * [`output`] — Parquet tables: each table's schema is declared once
//!   ([`output::history::history_schema`]) and used by the writer, the reader
//!   in tests and the README; files appear atomically (temporary file, then
//!   rename), so a refused or failed run leaves nothing behind.

#![warn(missing_docs)]

pub mod cli;
pub mod error;
pub mod exec;
pub mod grid;
pub mod output;
pub mod rerun;
pub mod runner;
pub mod signals;

pub use error::SweepError;
