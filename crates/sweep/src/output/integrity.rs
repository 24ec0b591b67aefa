//! Checksums and folder checks: every Parquet file flexlink writes carries
//! `flexlink.content_hash`, an FNV-1a 64 of its decoded content (its other
//! `flexlink.*` key-value metadata, then column by column the names, types, null flags
//! and values), computed by [`ContentHash`] from the same Arrow arrays the
//! writer encodes and the reader decodes. A flipped byte in a data page then
//! either fails to decode or changes the hash. (The Parquet writer used,
//! parquet-rs 60, does not write page CRCs.)
//!
//! [`check_part`] reads one file whole and compares; [`verify_folder`] is
//! `sweep verify DIR`: damaged parts, duplicate case ids, mixed grids and
//! stale temporary files.

use crate::error::SweepError;
use crate::grid::Fnv;
use crate::output::layout::Table;
use arrow_array::{Array, BooleanArray, Float64Array, Int64Array, RecordBatch, StringArray};
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// Key of the content hash in a file's key-value metadata.
pub const CONTENT_HASH_KEY: &str = "flexlink.content_hash";

/// The key-value metadata of a Parquet file being read (absent values as
/// empty text).
pub fn key_values(b: &ParquetRecordBatchReaderBuilder<std::fs::File>) -> HashMap<String, String> {
    b.metadata()
        .file_metadata()
        .key_value_metadata()
        .map(|kv| {
            kv.iter()
                .map(|k| (k.key.clone(), k.value.clone().unwrap_or_default()))
                .collect()
        })
        .unwrap_or_default()
}

/// The content hash of a table, fed batch by batch.
#[derive(Debug)]
pub struct ContentHash {
    meta: Fnv,
    columns: Vec<Fnv>,
}

impl ContentHash {
    /// Starts with the `flexlink.*` entries of the key-value `metadata`
    /// (the content hash's own key left out, and the writer's own entries,
    /// such as `ARROW:schema`; order does not matter).
    pub fn new(metadata: &[(String, String)]) -> ContentHash {
        let mut kv: Vec<&(String, String)> = metadata
            .iter()
            .filter(|(k, _)| k.starts_with("flexlink.") && k != CONTENT_HASH_KEY)
            .collect();
        kv.sort();
        let mut meta = Fnv::new();
        for (k, v) in kv {
            meta.write(k.as_bytes());
            meta.write(&[0]);
            meta.write(v.as_bytes());
            meta.write(&[0]);
        }
        ContentHash {
            meta,
            columns: Vec::new(),
        }
    }

    /// Adds the rows of `batch` (every batch of one table has its schema).
    pub fn add(&mut self, batch: &RecordBatch) -> Result<(), String> {
        if self.columns.is_empty() {
            self.columns = batch
                .schema()
                .fields()
                .iter()
                .map(|f| {
                    let mut h = Fnv::new();
                    h.write(f.name().as_bytes());
                    h.write(format!("\0{}\0", f.data_type()).as_bytes());
                    h
                })
                .collect();
        }
        if self.columns.len() != batch.num_columns() {
            return Err("batches with different numbers of columns".into());
        }
        for (h, col) in self.columns.iter_mut().zip(batch.columns()) {
            hash_column(h, col.as_ref())?;
        }
        Ok(())
    }

    /// The hash, 16 hex digits.
    pub fn finish(&self) -> String {
        let mut h = self.meta;
        for c in &self.columns {
            h.write(&c.0.to_le_bytes());
        }
        h.hex()
    }
}

fn hash_column(h: &mut Fnv, col: &dyn Array) -> Result<(), String> {
    let any = col.as_any();
    for i in 0..col.len() {
        if col.is_null(i) {
            h.write(&[0]);
            continue;
        }
        h.write(&[1]);
        if let Some(a) = any.downcast_ref::<Float64Array>() {
            h.write(&a.value(i).to_bits().to_le_bytes());
        } else if let Some(a) = any.downcast_ref::<Int64Array>() {
            h.write(&a.value(i).to_le_bytes());
        } else if let Some(a) = any.downcast_ref::<BooleanArray>() {
            h.write(&[a.value(i) as u8]);
        } else if let Some(a) = any.downcast_ref::<StringArray>() {
            let s = a.value(i).as_bytes();
            h.write(&(s.len() as u64).to_le_bytes());
            h.write(s);
        } else {
            return Err(format!("unsupported column type {}", col.data_type()));
        }
    }
    Ok(())
}

/// One Parquet file read whole and checked.
#[derive(Debug)]
pub struct PartCheck {
    /// Key-value metadata.
    pub metadata: HashMap<String, String>,
    /// Rows.
    pub rows: usize,
    /// Its `case_id` values, in order (empty without the column).
    pub case_ids: Vec<String>,
    /// Whether it carried a content hash (files of flexlink before 0.2 do
    /// not): false means decoded but not checked.
    pub checked: bool,
}

/// Why a part is not trusted.
#[derive(Debug, Clone, PartialEq)]
pub enum Damage {
    /// It does not decode.
    Unreadable(String),
    /// Its content does not match its hash.
    HashMismatch {
        /// Written.
        stored: String,
        /// Computed now.
        computed: String,
    },
    /// Its twin in the other table (the same name in `histories/`, or in
    /// the main table's folder) is damaged.
    Twin,
}

impl std::fmt::Display for Damage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Damage::Unreadable(m) => write!(f, "does not decode: {m}"),
            Damage::HashMismatch { stored, computed } => write!(
                f,
                "content does not match its checksum ({CONTENT_HASH_KEY} {stored}, content {computed})"
            ),
            Damage::Twin => write!(f, "its twin part in the other table is damaged"),
        }
    }
}

/// Reads `path` whole and checks its content hash.
pub fn check_part(path: &Path) -> Result<PartCheck, Damage> {
    let bad = |e: &dyn std::fmt::Display| Damage::Unreadable(e.to_string());
    let f = std::fs::File::open(path).map_err(|e| bad(&e))?;
    let b = ParquetRecordBatchReaderBuilder::try_new(f).map_err(|e| bad(&e))?;
    let metadata = key_values(&b);
    let kv: Vec<(String, String)> = metadata
        .iter()
        .map(|(k, v)| (k.clone(), v.clone()))
        .collect();
    let mut hash = ContentHash::new(&kv);
    let (mut rows, mut case_ids) = (0, Vec::new());
    for batch in b.build().map_err(|e| bad(&e))? {
        let batch = batch.map_err(|e| bad(&e))?;
        hash.add(&batch).map_err(|e| bad(&e))?;
        rows += batch.num_rows();
        if let Some(c) = batch
            .column_by_name("case_id")
            .and_then(|c| c.as_any().downcast_ref::<StringArray>())
        {
            case_ids.extend((0..c.len()).map(|i| c.value(i).to_string()));
        }
    }
    match metadata.get(CONTENT_HASH_KEY) {
        Some(stored) if *stored != hash.finish() => Err(Damage::HashMismatch {
            stored: stored.clone(),
            computed: hash.finish(),
        }),
        stored => Ok(PartCheck {
            checked: stored.is_some(),
            metadata,
            rows,
            case_ids,
        }),
    }
}

use flexlink_results::atomic::parse_temp;
pub use flexlink_results::atomic::temp_name;

/// Whether process `pid` is alive on this host.
fn alive(pid: u32) -> bool {
    // SAFETY: signal 0 only checks that the process exists.
    let r = unsafe { libc::kill(pid as libc::pid_t, 0) };
    r == 0 || std::io::Error::last_os_error().raw_os_error() == Some(libc::EPERM)
}

/// Temporary files in `dir` left by writes that cannot finish: those of this
/// host whose process is dead, and those whose target name `ours` claims
/// (the parts of a shard whose lock this process holds).
pub fn stale_temporaries(dir: &Path, ours: impl Fn(&str) -> bool) -> Vec<PathBuf> {
    let host = flexlink_results::atomic::host_name();
    let Ok(rd) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut v: Vec<PathBuf> = rd
        .filter_map(Result::ok)
        .filter(|e| {
            let name = e.file_name().to_string_lossy().into_owned();
            match parse_temp(&name) {
                Some((_, pid, _)) if pid == std::process::id() => false,
                Some((target, _, _)) if ours(target) => true,
                Some((_, pid, h)) => h.is_none_or(|h| h == host) && !alive(pid),
                None => false,
            }
        })
        .map(|e| e.path())
        .collect();
    v.sort();
    v
}

/// Removes the files `stale_temporaries` finds; returns how many.
pub fn remove_stale_temporaries(dir: &Path, ours: impl Fn(&str) -> bool) -> usize {
    stale_temporaries(dir, ours)
        .iter()
        .filter(|p| std::fs::remove_file(p).is_ok())
        .count()
}

/// What `sweep verify` found in a folder.
#[derive(Debug, Default)]
pub struct FolderReport {
    /// Parts read (main table and histories).
    pub parts: usize,
    /// Rows of the main table.
    pub rows: usize,
    /// Parts not trusted, with why.
    pub damaged: Vec<(PathBuf, Damage)>,
    /// Parts without a content hash (decoded, not checked).
    pub unchecked: Vec<PathBuf>,
    /// Case ids in more than one row of the main table: (id, the parts).
    pub duplicates: Vec<(String, Vec<PathBuf>)>,
    /// Grid hashes seen (more than one: parts of several grids).
    pub grids: Vec<String>,
    /// Every case id with a row in a main table.
    pub case_ids: std::collections::HashSet<String>,
    /// The metadata of the first intact main-table part (what the grid is
    /// rebuilt from, for a completeness check).
    pub first_metadata: Option<HashMap<String, String>>,
    /// Shard-split fingerprints seen (`n:HASH`; two of one n: tasks that
    /// split the grid differently).
    pub splits: Vec<String>,
    /// Temporary files of writes that cannot finish.
    pub temporaries: Vec<PathBuf>,
}

impl FolderReport {
    /// Whether nothing is wrong.
    pub fn clean(&self) -> bool {
        self.damaged.is_empty()
            && self.duplicates.is_empty()
            && self.grids.len() <= 1
            && !self.mixed_splits()
            && self.temporaries.is_empty()
    }
}

impl FolderReport {
    /// Whether two parts carry different splits into the same number of
    /// shards.
    pub fn mixed_splits(&self) -> bool {
        let count = |s: &String| s.split(':').next().map(str::to_string);
        self.splits
            .iter()
            .enumerate()
            .any(|(i, a)| self.splits[..i].iter().any(|b| count(a) == count(b)))
    }
}

/// Checks every part of every table of results folder `dir`
/// ([`Table::ALL`]).
pub fn verify_folder(dir: &Path) -> Result<FolderReport, SweepError> {
    if !dir.is_dir() {
        return Err(SweepError::Usage(format!(
            "{}: not a results folder (no such directory)",
            dir.display()
        )));
    }
    crate::output::layout::refuse_old_layout(dir)?;
    let mut r = FolderReport::default();
    let mut seen: HashMap<String, Vec<PathBuf>> = HashMap::new();
    for table in Table::ALL {
        let (sub, main) = (table.dir(dir), table.is_main());
        for p in crate::output::table::part_files(&sub)? {
            r.parts += 1;
            match check_part(&p) {
                Err(d) => r.damaged.push((p, d)),
                Ok(c) => {
                    if !c.checked {
                        r.unchecked.push(p.clone());
                    }
                    if let Some(g) = c.metadata.get("flexlink.grid_hash") {
                        if !r.grids.contains(g) {
                            r.grids.push(g.clone());
                        }
                    }
                    if let Some(s) = c.metadata.get("flexlink.split") {
                        if !r.splits.contains(s) {
                            r.splits.push(s.clone());
                        }
                    }
                    if main {
                        if r.first_metadata.is_none() {
                            r.first_metadata = Some(c.metadata.clone());
                        }
                        r.rows += c.rows;
                        for id in c.case_ids {
                            seen.entry(id).or_default().push(p.clone());
                        }
                    }
                }
            }
        }
        r.temporaries.extend(stale_temporaries(&sub, |_| false));
    }
    // a compaction's staging folder left by a killed `sweep compact`
    r.temporaries.extend(stale_temporaries(dir, |_| false));
    r.case_ids = seen.keys().cloned().collect();
    r.duplicates = seen.into_iter().filter(|(_, v)| v.len() > 1).collect();
    r.duplicates.sort();
    Ok(r)
}
