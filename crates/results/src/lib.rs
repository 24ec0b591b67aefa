//! A flexlink results folder on disk, shared by the writer (the sweep
//! engine) and the readers (the paper's figures and reports, `sweep rerun`):
//!
//! * [`layout`] — one subfolder per table, and its part files;
//! * [`atomic`] — files that appear whole or not at all, and the names of
//!   their temporary files (`.NAME.tmp-PID@HOST`).
//!
//! It sits below both so that the `sweep` binary can link the paper crate
//! without a dependency cycle.

pub mod atomic;
pub mod layout;

/// A results folder that cannot be read or written as asked.
#[derive(Debug, thiserror::Error)]
pub enum FolderError {
    /// The folder holds parts in the layout of an older schema version.
    #[error("{path}: {message}")]
    OldLayout {
        /// The folder.
        path: String,
        /// What is there and how to move it.
        message: String,
    },
    /// A folder that cannot be listed.
    #[error("{path}: {message}")]
    Io {
        /// The folder.
        path: String,
        /// Why.
        message: String,
    },
}
