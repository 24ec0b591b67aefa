//! SIGINT (Ctrl-C) and SIGTERM (what SLURM and Kubernetes send before they
//! kill): the first one sets the process's [`Cancel`] token, so that no new
//! case starts, running cases are abandoned at their next check (every
//! [`flexlink_solver::simulate::CANCEL_CHECK_STEPS`] steps) and finished rows
//! are flushed; the command then exits with [`EXIT_INTERRUPTED`] (SIGINT) or
//! [`EXIT_TERMINATED`] (SIGTERM). A second signal exits at once with
//! 128 + its number, after removing the temporary file being written, if any
//! (finished rows not yet flushed are then lost; `--resume` runs them again).
//!
//! The handler only stores to atomics, calls `unlink` and `_exit`, all
//! async-signal-safe.

use flexlink_results::atomic::TEMPORARY;
use flexlink_solver::Cancel;
use std::sync::atomic::{AtomicBool, AtomicI32, Ordering};
use std::sync::{Arc, OnceLock};

/// Exit code after a SIGINT (Ctrl-C): finished rows are written; run again
/// with `--resume`.
pub const EXIT_INTERRUPTED: i32 = 4;
/// Exit code after a SIGTERM: finished rows are written; run again with
/// `--resume` (a requeued SLURM task does).
pub const EXIT_TERMINATED: i32 = 6;

/// The first signal received (0: none).
static RECEIVED: AtomicI32 = AtomicI32::new(0);
/// The process's cancel flag (shared by [`token`]'s clones).
static FLAG: OnceLock<Arc<AtomicBool>> = OnceLock::new();

/// A signal that stops a command.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stop {
    /// SIGINT (Ctrl-C).
    Interrupt,
    /// SIGTERM.
    Terminate,
}

impl Stop {
    /// The command's exit code after this signal.
    pub fn exit_code(self) -> i32 {
        match self {
            Stop::Interrupt => EXIT_INTERRUPTED,
            Stop::Terminate => EXIT_TERMINATED,
        }
    }

    /// The signal's name.
    pub fn name(self) -> &'static str {
        match self {
            Stop::Interrupt => "SIGINT",
            Stop::Terminate => "SIGTERM",
        }
    }
}

extern "C" fn on_signal(sig: libc::c_int) {
    if RECEIVED
        .compare_exchange(0, sig, Ordering::SeqCst, Ordering::SeqCst)
        .is_err()
    {
        // the second signal: leave at once, without a half-written file
        let tmp = TEMPORARY.load(Ordering::SeqCst);
        // SAFETY: `tmp` is null or a leaked, NUL-terminated C string; unlink
        // and _exit are async-signal-safe.
        unsafe {
            if !tmp.is_null() {
                libc::unlink(tmp);
            }
            libc::_exit(128 + sig);
        }
    }
    if let Some(f) = FLAG.get() {
        f.store(true, Ordering::SeqCst);
    }
}

/// Installs the handlers (once per process) and returns the process's
/// cancel token, cleared: call it when a command starts.
pub fn install() -> Cancel {
    static INSTALLED: std::sync::Once = std::sync::Once::new();
    let token = token();
    INSTALLED.call_once(|| {
        // SAFETY: a plain C handler that only touches atomics (see above).
        unsafe {
            let mut sa: libc::sigaction = std::mem::zeroed();
            sa.sa_sigaction = on_signal as *const () as libc::sighandler_t;
            sa.sa_flags = libc::SA_RESTART;
            libc::sigemptyset(&mut sa.sa_mask);
            libc::sigaction(libc::SIGINT, &sa, std::ptr::null_mut());
            libc::sigaction(libc::SIGTERM, &sa, std::ptr::null_mut());
        }
    });
    token
}

/// The process's cancel token (set by the first signal).
pub fn token() -> Cancel {
    let flag = FLAG.get_or_init(|| Arc::new(AtomicBool::new(false)));
    Cancel::from_flag(flag.clone())
}

/// The first signal received, if any.
pub fn received() -> Option<Stop> {
    match RECEIVED.load(Ordering::SeqCst) {
        libc::SIGINT => Some(Stop::Interrupt),
        libc::SIGTERM => Some(Stop::Terminate),
        _ => None,
    }
}
