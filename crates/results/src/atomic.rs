//! Files that appear whole or not at all: write to a temporary file in the
//! target's directory, flush and sync, then rename over the target.

use std::ffi::CString;
use std::fs::File;
use std::io;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicPtr, Ordering};

/// The temporary file being written (a leaked C string), or null: a signal
/// handler that exits at once unlinks it (`flexlink_sweep::signals`).
pub static TEMPORARY: AtomicPtr<libc::c_char> = AtomicPtr::new(std::ptr::null_mut());

/// Writes `path` through `write`; on any error the temporary file is removed
/// and `path` is left untouched. `io_err` turns I/O failures into `E`.
pub fn write_atomically<E>(
    path: &Path,
    io_err: impl Fn(io::Error) -> E,
    write: impl FnOnce(File) -> Result<File, E>,
) -> Result<(), E> {
    let tmp = temp_path(path);
    // a second signal removes the temporary file before exiting
    let _guard = TemporaryGuard::new(&tmp);
    let result = (|| {
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(&io_err)?;
        }
        let file = File::create(&tmp).map_err(&io_err)?;
        let file = write(file)?;
        file.sync_all().map_err(&io_err)?;
        drop(file);
        std::fs::rename(&tmp, path).map_err(&io_err)?;
        Ok(())
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// `.NAME.tmp-PID@HOST` beside `path` ([`temp_name`]).
fn temp_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(temp_name(&name))
}

/// The temporary-file name of an atomic write of `target`:
/// `.NAME.tmp-PID@HOST`.
pub fn temp_name(target: &str) -> String {
    format!(".{target}.tmp-{}@{}", std::process::id(), host_name())
}

/// The (target name, pid, host) of a temporary-file name, if it is one.
pub fn parse_temp(name: &str) -> Option<(&str, u32, Option<&str>)> {
    let rest = name.strip_prefix('.')?;
    let (target, tail) = rest.rsplit_once(".tmp-")?;
    let (pid, host) = match tail.split_once('@') {
        Some((p, h)) => (p, Some(h)),
        None => (tail, None),
    };
    Some((target, pid.parse().ok()?, host))
}

/// This host's name (from the kernel; "unknown" if it cannot be read).
pub fn host_name() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .map(|s| s.trim().to_string())
        .ok()
        .filter(|s| !s.is_empty())
        .unwrap_or_else(|| "unknown".into())
}

/// While it lives, a second signal removes `path` before exiting (the
/// temporary file of an atomic write, [`write_atomically`]). The path's
/// C string is never freed (the handler may read it at any time): about a
/// hundred bytes per file written.
pub struct TemporaryGuard(*mut libc::c_char);

impl TemporaryGuard {
    /// Registers `path` (paths with a NUL byte are not registered).
    pub fn new(path: &Path) -> TemporaryGuard {
        use std::os::unix::ffi::OsStrExt;
        let p = CString::new(path.as_os_str().as_bytes())
            .map(CString::into_raw)
            .unwrap_or(std::ptr::null_mut());
        TEMPORARY.store(p, Ordering::SeqCst);
        TemporaryGuard(p)
    }
}

impl Drop for TemporaryGuard {
    fn drop(&mut self) {
        let _ = TEMPORARY.compare_exchange(
            self.0,
            std::ptr::null_mut(),
            Ordering::SeqCst,
            Ordering::SeqCst,
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_temporary_name_parses_back_to_its_target_pid_and_host() {
        let name = temp_name("part-1of2-abcd-00000.parquet");
        let (target, pid, host) = parse_temp(&name).unwrap();
        assert_eq!(target, "part-1of2-abcd-00000.parquet");
        assert_eq!(pid, std::process::id());
        assert_eq!(host, Some(host_name().as_str()));
        assert_eq!(parse_temp("part.parquet"), None);
        assert_eq!(parse_temp(".x.tmp-notapid@h"), None);
    }

    #[test]
    fn an_atomic_write_that_fails_leaves_neither_target_nor_temporary() {
        let dir = std::env::temp_dir().join(format!("flexlink-atomic-{}", std::process::id()));
        let target = dir.join("t.bin");
        let r: Result<(), io::Error> =
            write_atomically(&target, |e| e, |_f| Err(io::Error::other("refused")));
        assert!(r.is_err());
        assert!(!target.exists());
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0);
        write_atomically(
            &target,
            |e| e,
            |mut f| {
                io::Write::write_all(&mut f, b"whole")?;
                Ok(f)
            },
        )
        .unwrap();
        assert_eq!(std::fs::read(&target).unwrap(), b"whole");
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
