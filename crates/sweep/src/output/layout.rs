//! A results folder is a set of datasets, one per subfolder, so that every
//! reader (pandas, polars, pyarrow datasets, duckdb) opens each table as
//! one table, without options:
//!
//! ```text
//! DIR/cases/part-<i>of<n>-<run>-<seq>.parquet       one row per case
//! DIR/stability/part-<i>of<n>-<run>-<seq>.parquet   one row per stability cell
//! DIR/histories/part-<i>of<n>-<run>-<seq>.parquet   sampled signals, long form
//! DIR/.lock-<i>of<n>                                 the writers' locks
//! ```
//!
//! A history part has the name of the main-table part written with it.

use crate::error::SweepError;
use std::path::{Path, PathBuf};

/// One dataset of a results folder.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Table {
    /// One row per case of a grid.
    Cases,
    /// One row per cell of a stability grid.
    Stability,
    /// The cases' sampled signals, one row per case and time.
    Histories,
}

impl Table {
    /// Every table, main tables first.
    pub const ALL: [Table; 3] = [Table::Cases, Table::Stability, Table::Histories];

    /// The subfolder's name, also the files' `flexlink.table` metadata.
    pub fn name(self) -> &'static str {
        match self {
            Table::Cases => "cases",
            Table::Stability => "stability",
            Table::Histories => "histories",
        }
    }

    /// Whether rows are cases (one per case id), not history samples.
    pub fn is_main(self) -> bool {
        self != Table::Histories
    }

    /// The table's folder in results folder `root`.
    pub fn dir(self, root: &Path) -> PathBuf {
        root.join(self.name())
    }
}

/// Refuses a folder in the layout of schema version 1 (parts directly in
/// `DIR` and histories in `DIR/_histories`), which no reader of today's
/// layout would see.
pub fn refuse_old_layout(root: &Path) -> Result<(), SweepError> {
    let top = crate::output::table::part_files(root)?;
    if top.is_empty() && !root.join("_histories").exists() {
        return Ok(());
    }
    Err(SweepError::Resume {
        path: root.display().to_string(),
        message: format!(
            "holds parts in the layout of schema version 1 (`*.parquet` at its top, `_histories/`); \
             this flexlink reads and writes `cases/`, `stability/` and `histories/` subfolders; \
             move the parts (`mkdir {d}/cases && mv {d}/*.parquet {d}/cases/ && mv {d}/_histories {d}/histories`, \
             `stability/` for a stability grid) or write into another folder",
            d = root.display()
        ),
    })
}
