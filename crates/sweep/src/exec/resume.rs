//! What a results folder already holds, for this run: the case ids written
//! (skipped with `--resume`), checked part by part ([`check_part`]).
//!
//! * A part of another grid is refused, with or without `--resume`.
//! * A case id in two rows is refused (`sweep verify` names the parts).
//! * Without `--resume`, a folder already holding cases of this shard is
//!   refused (other shards' parts are fine: shards of one grid share a
//!   folder).
//! * With `--resume`, a damaged part of this shard (it does not decode, or
//!   its content does not match its checksum) is set aside as
//!   `NAME.parquet.damaged`, with its twin in the other table, and its cases
//!   run again: damaged rows are never trusted.

use super::Shard;
use crate::error::SweepError;
use crate::grid::Plan;
use crate::output::integrity::{check_part, Damage};
use crate::output::layout::{refuse_old_layout, Table};
use crate::output::table::part_files;
use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};

/// The folder's state for one run.
#[derive(Debug, Default)]
pub struct Written {
    /// Case ids with a main-table row.
    pub done: HashSet<String>,
    /// Case ids with history rows.
    pub hist_done: HashSet<String>,
    /// Parts set aside as damaged, with why.
    pub set_aside: Vec<(PathBuf, Damage)>,
    /// Damaged parts of other shards, left in place.
    pub damaged_elsewhere: Vec<(PathBuf, Damage)>,
}

/// Whether part file `p` was written by a run of `shard`.
fn of_shard(p: &Path, shard: Shard) -> bool {
    p.file_name().is_some_and(|n| {
        n.to_string_lossy()
            .starts_with(&format!("part-{}-", shard.tag()))
    })
}

/// Reads the parts of every table of `out` ([`Table::ALL`]).
pub fn read(
    out: &Path,
    plan: &Plan,
    shard: Shard,
    resume: bool,
    split: &str,
) -> Result<Written, SweepError> {
    refuse_old_layout(out)?;
    let mut w = Written::default();
    let mut damaged_names: HashSet<std::ffi::OsString> = HashSet::new();
    let (mut main, mut hist) = (Vec::new(), Vec::new());
    for table in Table::ALL {
        let parts = if table.is_main() {
            &mut main
        } else {
            &mut hist
        };
        for p in part_files(&table.dir(out))? {
            match check_part(&p) {
                Ok(c) => parts.push((p, c)),
                Err(d) if resume && of_shard(&p, shard) => {
                    damaged_names.extend(p.file_name().map(|n| n.to_owned()));
                    w.set_aside.push((p, d));
                }
                Err(d) if of_shard(&p, shard) => {
                    return Err(SweepError::Resume {
                        path: p.display().to_string(),
                        message: format!(
                            "{d}; pass --resume to set it aside and run its cases again"
                        ),
                    })
                }
                Err(d) => w.damaged_elsewhere.push((p, d)),
            }
        }
    }
    let mut owner: HashMap<String, PathBuf> = HashMap::new();
    for (p, c) in main.iter().chain(&hist) {
        same_split(p, &c.metadata, shard, split)?;
    }
    for (p, c) in &main {
        same_grid(p, &c.metadata, &plan.hash)?;
        if damaged_names.contains(p.file_name().unwrap_or_default()) {
            w.set_aside.push((p.clone(), Damage::Twin));
            continue;
        }
        for id in &c.case_ids {
            if let Some(first) = owner.insert(id.clone(), p.clone()) {
                return Err(SweepError::Resume {
                    path: out.display().to_string(),
                    message: format!(
                        "case {id} has rows in two parts, {} and {}; run `sweep verify {}` and remove one",
                        first.display(),
                        p.display(),
                        out.display()
                    ),
                });
            }
        }
        w.done.extend(c.case_ids.iter().cloned());
    }
    for (p, c) in &hist {
        same_grid(p, &c.metadata, &plan.hash)?;
        if damaged_names.contains(p.file_name().unwrap_or_default()) {
            w.set_aside.push((p.clone(), Damage::Twin));
            continue;
        }
        w.hist_done.extend(c.case_ids.iter().cloned());
    }
    for (p, _) in &w.set_aside {
        let mut aside = p.clone().into_os_string();
        aside.push(".damaged");
        std::fs::rename(p, &aside).map_err(|e| SweepError::Write {
            path: p.display().to_string(),
            message: format!("cannot set the damaged part aside: {e}"),
        })?;
    }
    Ok(w)
}

/// Refuses a part of another task of this split (the same shard count)
/// that computed the split otherwise: its cases and this task's would
/// overlap or leave a gap.
fn same_split(
    p: &Path,
    meta: &HashMap<String, String>,
    shard: Shard,
    split: &str,
) -> Result<(), SweepError> {
    let count = meta
        .get("flexlink.shard")
        .and_then(|s| s.parse::<Shard>().ok())
        .map(|s| s.count);
    match meta.get("flexlink.split") {
        Some(theirs) if count == Some(shard.count) && theirs != split => Err(SweepError::Resume {
            path: p.display().to_string(),
            message: format!(
                "was written by a task that split the grid into {n} shards otherwise (split \
                 {theirs}, this task's {split}): their cases would overlap or leave a gap; run \
                 every shard with one binary on one kind of processor, or resume with --shard 1/1",
                n = shard.count
            ),
        }),
        _ => Ok(()),
    }
}

fn same_grid(p: &Path, meta: &HashMap<String, String>, hash: &str) -> Result<(), SweepError> {
    let bad = |m: String| SweepError::Resume {
        path: p.display().to_string(),
        message: m,
    };
    let ours = flexlink_solver::MODEL_VERSION.to_string();
    let theirs = meta.get("flexlink.model_version").map(String::as_str);
    if theirs != Some(ours.as_str()) {
        return Err(bad(format!(
            "holds rows of flexlink model version {} and this binary computes model version {ours}: \
             their case ids differ, so they cannot be resumed together; choose another --out",
            theirs.unwrap_or("0 (written before model versions)")
        )));
    }
    match meta.get("flexlink.grid_hash") {
        Some(h) if h == hash => Ok(()),
        Some(h) => Err(bad(format!(
            "holds results of a different grid (grid hash {h}, this grid {hash}); refusing to resume into it"
        ))),
        None => Err(bad(
            "is not a flexlink grid part; refusing to resume into this folder".into(),
        )),
    }
}
