//! `sweep compact DIR`: the many small parts of a results folder (one per
//! flush of every shard) rewritten as a few large ones, table by table.
//!
//! * It runs alone: it takes the lock of shard 1/1, which overlaps every
//!   shard, so it is refused while any run writes into the folder (and a
//!   run is refused while it compacts).
//! * It starts only from a clean folder ([`verify_folder`]): no damaged
//!   part, duplicate case id, mixed grid or stale temporary.
//! * Each table is written whole into a hidden sibling folder
//!   (`DIR/.cases.compact.tmp-PID@HOST`), then exchanged with the table's folder in
//!   one `renameat2(RENAME_EXCHANGE)`: a reader lists either every old part
//!   or every new one, never both, and files it already opened stay
//!   readable. A killed compaction leaves the table as it was (and a hidden
//!   folder, which the next compaction removes).
//! * Rows keep their order (parts in name order) and every value; the file
//!   metadata keeps the `flexlink.*` entries the parts share, the others
//!   (shard, host, …) as the distinct values joined by `; ` (those `sweep
//!   rerun` and `--resume` read back, the first part's), sets
//!   `flexlink.created` to the compaction's time and adds
//!   `flexlink.compacted_from` (the number of parts). The new parts are
//!   `part-1of1-compact<token>-<seq>.parquet`: a `--resume` of the whole grid
//!   owns them, and sets a damaged one aside. History parts are no longer
//!   twins of the main table's parts.

use super::atomic::write_batch;
use super::integrity::{key_values, verify_folder, CONTENT_HASH_KEY};
use super::layout::Table;
use super::lock::{FolderLock, LockError};
use crate::error::SweepError;
use crate::exec::Shard;
use arrow_array::RecordBatch;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Rows per compacted part, by default.
pub const DEFAULT_ROWS_PER_PART: usize = 1_000_000;

/// What the compaction of one table did.
#[derive(Debug, Clone, PartialEq)]
pub struct Compacted {
    /// The table.
    pub table: Table,
    /// Parts before and after.
    pub parts_before: usize,
    /// Parts after.
    pub parts_after: usize,
    /// Rows (the same before and after).
    pub rows: usize,
}

/// Compacts every table of results folder `dir` into parts of at most
/// `rows_per_part` rows; tables of one part or none are left alone.
pub fn compact_folder(dir: &Path, rows_per_part: usize) -> Result<Vec<Compacted>, SweepError> {
    if rows_per_part == 0 {
        return Err(SweepError::Usage("--rows 0: must be at least 1".into()));
    }
    crate::output::layout::refuse_old_layout(dir)?;
    if !dir.is_dir() {
        return Err(SweepError::Usage(format!(
            "{}: not a results folder (no such directory)",
            dir.display()
        )));
    }
    let mut lock = FolderLock::acquire(dir, Shard::ALL).map_err(|e| match e {
        LockError::Held { .. } => SweepError::Locked(e.to_string()),
        LockError::Io { .. } => SweepError::write(dir, e),
    })?;
    let report = match verify_folder(dir) {
        Ok(r) => r,
        Err(e) => {
            lock.abandon();
            return Err(e);
        }
    };
    if !report.clean() {
        lock.abandon();
        return Err(SweepError::Resume {
            path: dir.display().to_string(),
            message: "is not clean (damaged parts, duplicate case ids, several grids or stale \
                      temporaries): run `sweep verify` and repair it first"
                .into(),
        });
    }
    if let Err(e) = lock.claim() {
        lock.abandon();
        return Err(SweepError::write(dir, e));
    }
    let mut done = Vec::new();
    for table in Table::ALL {
        match compact_table(dir, table, rows_per_part) {
            Ok(Some(c)) => done.push(c),
            Ok(None) => {}
            Err(e) => {
                lock.abandon();
                return Err(e);
            }
        }
    }
    lock.abandon();
    Ok(done)
}

/// Compacts one table (see the module doc); `None` when it has at most one
/// part.
fn compact_table(
    dir: &Path,
    table: Table,
    rows_per_part: usize,
) -> Result<Option<Compacted>, SweepError> {
    let live = table.dir(dir);
    let parts = super::table::part_files(&live)?;
    if parts.len() <= 1 {
        return Ok(None);
    }
    refuse_other_files(&live, &parts)?;
    let staging = dir.join(super::atomic::temp_name(&staging_target(table)));
    remove_old_staging(dir, table);
    std::fs::create_dir_all(&staging).map_err(|e| SweepError::write(&staging, e))?;
    let (rows, written) = match rewrite(&parts, &staging, rows_per_part) {
        Ok(r) => r,
        Err(e) => {
            let _ = std::fs::remove_dir_all(&staging);
            return Err(e);
        }
    };
    if let Err(e) = exchange(&staging, &live) {
        let _ = std::fs::remove_dir_all(&staging);
        return Err(e);
    }
    // `staging` now holds the old parts; a folder left by a failed removal
    // is removed by the next compaction (and named by `sweep verify`)
    if let Err(e) = std::fs::remove_dir_all(&staging) {
        eprintln!(
            "warning: {}: the old parts could not be removed: {e}",
            staging.display()
        );
    }
    Ok(Some(Compacted {
        table,
        parts_before: parts.len(),
        parts_after: written,
        rows,
    }))
}

/// Refuses a table folder holding anything but its parts (a part set aside
/// as `.damaged`, a user's file): the exchange would remove it.
fn refuse_other_files(live: &Path, parts: &[PathBuf]) -> Result<(), SweepError> {
    let rd = std::fs::read_dir(live).map_err(|e| SweepError::write(live, e))?;
    let others: Vec<String> = rd
        .flatten()
        .map(|e| e.path())
        .filter(|p| !parts.contains(p))
        .map(|p| p.display().to_string())
        .collect();
    if others.is_empty() {
        return Ok(());
    }
    Err(SweepError::Resume {
        path: live.display().to_string(),
        message: format!(
            "holds {} file(s) that are not parts ({}{}): compaction replaces the folder whole; \
             move them elsewhere first",
            others.len(),
            others[..others.len().min(3)].join(", "),
            if others.len() > 3 { ", …" } else { "" }
        ),
    })
}

/// The target name of `table`'s staging folder, whose own name is a
/// temporary name (`.cases.compact.tmp-PID@HOST`), so that `sweep verify`
/// names one a killed compaction left.
fn staging_target(table: Table) -> String {
    format!("{}.compact", table.name())
}

/// Removes staging folders of `table` left by killed compactions (none can
/// be live: this one holds the lock of every shard).
fn remove_old_staging(dir: &Path, table: Table) {
    let target = staging_target(table);
    for e in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        let is_staging =
            flexlink_results::atomic::parse_temp(&name).is_some_and(|(t, _, _)| t == target);
        if is_staging && e.path().is_dir() {
            let _ = std::fs::remove_dir_all(e.path());
        }
    }
}

/// Writes the rows of `parts`, in order, into `out` as parts of at most
/// `rows_per_part` rows: (rows, parts written).
fn rewrite(
    parts: &[PathBuf],
    out: &Path,
    rows_per_part: usize,
) -> Result<(usize, usize), SweepError> {
    let metadata = shared_metadata(parts)?;
    let token = &crate::grid::fnv1a(
        format!("{}-{:?}", std::process::id(), std::time::SystemTime::now()).as_bytes(),
    )[..8];
    let (mut pending, mut pending_rows, mut rows, mut seq) = (Vec::new(), 0usize, 0usize, 0usize);
    let flush = |pending: &mut Vec<RecordBatch>, seq: &mut usize| -> Result<(), SweepError> {
        if pending.is_empty() {
            return Ok(());
        }
        let schema = pending[0].schema();
        let batch = arrow_select::concat::concat_batches(&schema, pending.iter())
            .map_err(|e| SweepError::write(out, e))?;
        let path = out.join(format!("part-1of1-compact{token}-{:05}.parquet", *seq));
        write_batch(&path, &batch, &metadata, super::table::PART_ROW_GROUP_ROWS)?;
        *seq += 1;
        pending.clear();
        Ok(())
    };
    for p in parts {
        for batch in read_batches(p)? {
            let mut batch = batch;
            while batch.num_rows() > 0 {
                let take = (rows_per_part - pending_rows).min(batch.num_rows());
                pending.push(batch.slice(0, take));
                batch = batch.slice(take, batch.num_rows() - take);
                (pending_rows, rows) = (pending_rows + take, rows + take);
                if pending_rows == rows_per_part {
                    flush(&mut pending, &mut seq)?;
                    pending_rows = 0;
                }
            }
        }
    }
    flush(&mut pending, &mut seq)?;
    Ok((rows, seq))
}

/// The batches of part `p`, with the schema's metadata dropped (the parts'
/// differ; the compacted part gets its own).
fn read_batches(p: &Path) -> Result<Vec<RecordBatch>, SweepError> {
    let bad = |e: String| SweepError::write(p, e);
    let f = std::fs::File::open(p).map_err(|e| bad(e.to_string()))?;
    let reader = ParquetRecordBatchReaderBuilder::try_new(f)
        .map_err(|e| bad(e.to_string()))?
        .build()
        .map_err(|e| bad(e.to_string()))?;
    let mut out = Vec::new();
    for b in reader {
        let b = b.map_err(|e| bad(e.to_string()))?;
        let schema = Arc::new(
            b.schema()
                .as_ref()
                .clone()
                .with_metadata(std::collections::HashMap::<String, String>::new()),
        );
        out.push(b.with_schema(schema).map_err(|e| bad(e.to_string()))?);
    }
    Ok(out)
}

/// Entries that must hold one value, read back by `sweep rerun` and
/// `--resume`: where parts of one grid (one grid hash, which a clean folder
/// has) differ in them (a comment in the grid text, another path), the
/// first part's value stands, and reproduces every row as well.
const SINGLE_VALUED: &[&str] = &[
    "flexlink.grid",
    "flexlink.grid_path",
    "flexlink.grid_hash",
    "flexlink.base_scenario",
    "flexlink.cases_file",
    "flexlink.model_version",
    "flexlink.schema_version",
    "flexlink.table",
];

/// The `flexlink.*` entries of the parts: a shared value as it is; a
/// differing one as the distinct values joined by `; ` ([`SINGLE_VALUED`]
/// ones: the first part's value); the content hash left out (the writer
/// computes the new one); the time of compaction and the number of parts
/// added.
fn shared_metadata(parts: &[PathBuf]) -> Result<Vec<(String, String)>, SweepError> {
    let mut values: BTreeMap<String, Vec<String>> = BTreeMap::new();
    for p in parts {
        let f = std::fs::File::open(p).map_err(|e| SweepError::write(p, e))?;
        let b = ParquetRecordBatchReaderBuilder::try_new(f).map_err(|e| SweepError::write(p, e))?;
        for (k, v) in key_values(&b) {
            if k.starts_with("flexlink.") && k != CONTENT_HASH_KEY && k != "flexlink.created" {
                let vs = values.entry(k).or_default();
                if !vs.contains(&v) {
                    vs.push(v);
                }
            }
        }
    }
    let mut meta: Vec<(String, String)> = values
        .into_iter()
        .map(|(k, mut vs)| {
            if SINGLE_VALUED.contains(&k.as_str()) {
                vs.truncate(1);
            }
            vs.sort();
            (k, vs.join("; "))
        })
        .collect();
    meta.push(("flexlink.created".into(), super::history::utc_now()));
    meta.push((
        "flexlink.compacted_from".into(),
        format!("{} parts", parts.len()),
    ));
    Ok(meta)
}

/// Exchanges folders `a` and `b` atomically (Linux `renameat2` with
/// `RENAME_EXCHANGE`).
fn exchange(a: &Path, b: &Path) -> Result<(), SweepError> {
    use std::os::unix::ffi::OsStrExt;
    let c = |p: &Path| {
        std::ffi::CString::new(p.as_os_str().as_bytes()).map_err(|e| SweepError::write(p, e))
    };
    let (ca, cb) = (c(a)?, c(b)?);
    // SAFETY: both are valid NUL-terminated paths; renameat2 only reads them.
    let r = unsafe {
        libc::renameat2(
            libc::AT_FDCWD,
            ca.as_ptr(),
            libc::AT_FDCWD,
            cb.as_ptr(),
            libc::RENAME_EXCHANGE,
        )
    };
    if r != 0 {
        return Err(SweepError::write(
            b,
            format!(
                "cannot exchange with {}: {}",
                a.display(),
                std::io::Error::last_os_error()
            ),
        ));
    }
    Ok(())
}
