//! One writer per results folder and shard: `sweep run --shard i/n` holds an
//! exclusive lock (`flock`, through [`std::fs::File::try_lock`]) on
//! `DIR/.lock-<i>of<n>` while it runs, with its holder (host, pid, start
//! time) written inside. A second run of the same shard, or of any shard
//! whose cases overlap it (`--shard 1/2` and `--shard 1/4`, or `1/1` and
//! anything), is refused with the holder's name. The kernel drops the lock
//! when its process dies, however it dies, so a lock left by a killed run is
//! simply taken over: the file stays, unlocked.
//!
//! On NFS and Lustre `flock` is forwarded to the server (Linux ≥ 2.6.12 on
//! NFS; Lustre mounted with `-o flock`); see docs/cluster.md.

use crate::exec::Shard;
use std::fs::{File, OpenOptions, TryLockError};
use std::io::{Read, Seek, Write};
use std::path::{Path, PathBuf};

/// A held lock; released when dropped (or when the process dies).
#[derive(Debug)]
pub struct FolderLock {
    file: File,
    /// The lock file.
    pub path: PathBuf,
    /// Whether this run created the lock file.
    created: bool,
}

/// Why a lock was not taken.
#[derive(Debug, thiserror::Error)]
pub enum LockError {
    /// Another live run holds the shard, or one that overlaps it.
    #[error(
        "{path}: another sweep run is writing shard {shard} of this folder ({holder}); \
         one run per folder and shard at a time: wait for it, or choose another --out"
    )]
    Held {
        /// The lock file.
        path: String,
        /// The holder's shard.
        shard: String,
        /// Its host, pid and start time, as it wrote them.
        holder: String,
    },
    /// The lock file could not be created or read.
    #[error("{path}: cannot lock: {message}")]
    Io {
        /// The lock file.
        path: String,
        /// Cause.
        message: String,
    },
}

/// The lock file of `shard` in `dir`.
pub fn lock_path(dir: &Path, shard: Shard) -> PathBuf {
    dir.join(format!(".lock-{}of{}", shard.index, shard.count))
}

/// The shard a lock file name stands for (`.lock-2of4`).
fn shard_of(name: &str) -> Option<Shard> {
    let (i, n) = name.strip_prefix(".lock-")?.split_once("of")?;
    format!("{i}/{n}").parse().ok()
}

/// Whether two shards may share a case: two shards of one split never do,
/// shards of two different splits may (each split balances the grid's cost
/// its own way), so they are taken to overlap.
pub fn overlap(a: Shard, b: Shard) -> bool {
    a.count != b.count || a.index == b.index
}

pub use flexlink_results::atomic::host_name;

fn io_err(path: &Path, e: impl std::fmt::Display) -> LockError {
    LockError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    }
}

impl FolderLock {
    /// Takes the lock of `shard` in `dir` (which must exist), then checks
    /// that no live run holds an overlapping shard's lock. Nothing is
    /// written into the lock file until [`FolderLock::claim`].
    pub fn acquire(dir: &Path, shard: Shard) -> Result<FolderLock, LockError> {
        let path = lock_path(dir, shard);
        let lock = loop {
            let created = !path.exists();
            let mut file = open(&path)?;
            match file.try_lock() {
                Ok(()) => {}
                Err(TryLockError::WouldBlock) => return Err(held(&path, shard, &mut file)),
                Err(TryLockError::Error(e)) => return Err(io_err(&path, e)),
            }
            // a refused run removes the lock file it created: the file
            // locked must still be the one at the path
            if same_file(&file, &path) {
                break FolderLock {
                    file,
                    path,
                    created,
                };
            }
        };
        if let Err(e) = lock.check_overlapping(dir, shard) {
            lock.abandon();
            return Err(e);
        }
        Ok(lock)
    }

    /// Writes the holder (host, pid, start time) into the lock file: called
    /// once the run is accepted.
    pub fn claim(&mut self) -> Result<(), LockError> {
        let holder = format!(
            "host {}, pid {}, started {}",
            host_name(),
            std::process::id(),
            crate::output::history::utc_now()
        );
        let path = &self.path;
        self.file.set_len(0).map_err(|e| io_err(path, e))?;
        self.file.rewind().map_err(|e| io_err(path, e))?;
        self.file
            .write_all(holder.as_bytes())
            .and_then(|_| self.file.sync_all())
            .map_err(|e| io_err(path, e))
    }

    /// Releases the lock of a refused run, removing the lock file if this
    /// run created it (so that a refused run leaves nothing behind).
    pub fn abandon(self) {
        if self.created {
            let _ = std::fs::remove_file(&self.path);
        }
    }

    /// Refuses when a live run holds the lock of a shard overlapping
    /// `shard` (probed with a lock taken and dropped at once).
    fn check_overlapping(&self, dir: &Path, shard: Shard) -> Result<(), LockError> {
        let rd = std::fs::read_dir(dir).map_err(|e| io_err(dir, e))?;
        for entry in rd.filter_map(Result::ok) {
            let name = entry.file_name().to_string_lossy().into_owned();
            let Some(other) = shard_of(&name) else {
                continue;
            };
            if other == shard || !overlap(other, shard) {
                continue;
            }
            let p = entry.path();
            let Ok(mut f) = File::open(&p) else { continue };
            match f.try_lock() {
                Ok(()) => drop(f),
                Err(TryLockError::WouldBlock) => return Err(held(&p, other, &mut f)),
                Err(TryLockError::Error(e)) => return Err(io_err(&p, e)),
            }
        }
        Ok(())
    }
}

/// Whether the open `file` is the file now at `path` (same device and inode).
fn same_file(file: &File, path: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (file.metadata(), std::fs::metadata(path)) {
        (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
        _ => false,
    }
}

fn open(path: &Path) -> Result<File, LockError> {
    OpenOptions::new()
        .read(true)
        .write(true)
        .create(true)
        .truncate(false)
        .open(path)
        .map_err(|e| io_err(path, e))
}

fn held(path: &Path, shard: Shard, file: &mut File) -> LockError {
    let mut holder = String::new();
    let _ = file.take(512).read_to_string(&mut holder);
    LockError::Held {
        path: path.display().to_string(),
        shard: format!("{}/{}", shard.index, shard.count),
        holder: if holder.trim().is_empty() {
            "holder unknown".into()
        } else {
            holder.trim().to_string()
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn s(i: usize, n: usize) -> Shard {
        Shard { index: i, count: n }
    }

    #[test]
    fn shards_overlap_unless_they_are_two_of_one_split() {
        assert!(!overlap(s(1, 2), s(2, 2)));
        assert!(!overlap(s(3, 4), s(1, 4)));
        assert!(overlap(s(2, 4), s(2, 4)));
        assert!(overlap(s(1, 2), s(3, 4)));
        assert!(overlap(s(1, 2), s(2, 4)));
        assert!(overlap(s(1, 1), s(5, 7)));
    }

    #[test]
    fn a_second_lock_of_a_shard_or_an_overlapping_one_is_refused() {
        let dir = std::env::temp_dir().join(format!("flexlink-lock-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut a = FolderLock::acquire(&dir, s(1, 2)).unwrap();
        a.claim().unwrap();
        // flock locks belong to the open file: a second open in this process
        // conflicts as another process's would
        let e = FolderLock::acquire(&dir, s(1, 2)).unwrap_err().to_string();
        assert!(
            e.contains("shard 1/2") && e.contains(&format!("pid {}", std::process::id())),
            "{e}"
        );
        let e = FolderLock::acquire(&dir, s(3, 4)).unwrap_err().to_string();
        assert!(e.contains("shard 1/2"), "{e}");
        let b = FolderLock::acquire(&dir, s(2, 2)).unwrap();
        drop(a);
        let again = FolderLock::acquire(&dir, s(1, 2)).unwrap();
        drop((again, b));
        // a refused run's lock file is removed when it created it, kept
        // (and unchanged) otherwise
        let before = std::fs::read(lock_path(&dir, s(1, 2))).unwrap();
        FolderLock::acquire(&dir, s(1, 2)).unwrap().abandon();
        assert_eq!(std::fs::read(lock_path(&dir, s(1, 2))).unwrap(), before);
        FolderLock::acquire(&dir, s(1, 3)).unwrap().abandon();
        assert!(!lock_path(&dir, s(1, 3)).exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
