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
//! A history part has the name of the main-table part written with it (not
//! after `sweep compact`, which rewrites each table on its own).

use crate::FolderError;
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
pub fn refuse_old_layout(root: &Path) -> Result<(), FolderError> {
    let top = part_files(root)?;
    if top.is_empty() && !root.join("_histories").exists() {
        return Ok(());
    }
    Err(FolderError::OldLayout {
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

/// The `*.parquet` files (not hidden) directly in `dir`, sorted; none when
/// `dir` does not exist.
pub fn part_files(dir: &Path) -> Result<Vec<PathBuf>, FolderError> {
    let rd = match std::fs::read_dir(dir) {
        Ok(r) => r,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => {
            return Err(FolderError::Io {
                path: dir.display().to_string(),
                message: e.to_string(),
            })
        }
    };
    let mut v: Vec<PathBuf> = rd
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .filter(|p| {
            p.extension().is_some_and(|x| x == "parquet")
                && !p
                    .file_name()
                    .is_some_and(|n| n.to_string_lossy().starts_with('.'))
        })
        .collect();
    v.sort();
    Ok(v)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tmp(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("flexlink-layout-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn part_files_are_the_visible_parquet_files_sorted() {
        let d = tmp("parts");
        for n in [
            "b.parquet",
            "a.parquet",
            ".a.parquet.tmp-1@h",
            ".hidden.parquet",
            "x.csv",
        ] {
            std::fs::write(d.join(n), b"").unwrap();
        }
        let names: Vec<String> = part_files(&d)
            .unwrap()
            .iter()
            .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
            .collect();
        assert_eq!(names, ["a.parquet", "b.parquet"]);
        assert!(part_files(&d.join("absent")).unwrap().is_empty());
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn the_older_layout_is_refused_naming_the_move() {
        let d = tmp("old");
        refuse_old_layout(&d).unwrap();
        std::fs::create_dir_all(Table::Cases.dir(&d)).unwrap();
        refuse_old_layout(&d).unwrap();
        std::fs::write(d.join("part-1of1-x-00000.parquet"), b"").unwrap();
        let e = refuse_old_layout(&d).unwrap_err().to_string();
        assert!(
            e.contains("schema version 1") && e.contains("/cases/"),
            "{e}"
        );
        std::fs::remove_dir_all(&d).unwrap();
    }
}
