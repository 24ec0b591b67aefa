//! Errors of the sweep crate, reported with context by the CLI.

use thiserror::Error;

/// Anything that stops a command.
#[derive(Debug, Error)]
pub enum SweepError {
    /// The scenario was refused (file, field and rule in the message).
    #[error(transparent)]
    Scenario(#[from] flexlink_solver::ScenarioError),
    /// The grid file was refused: every problem found.
    #[error("{file}: invalid grid:{}", problems.iter().map(|p| format!("\n  - {p}")).collect::<String>())]
    Grid {
        /// Grid file.
        file: String,
        /// Problems (unknown parameters, empty axes, invalid cases, …).
        problems: Vec<String>,
    },
    /// A results folder that cannot be resumed into.
    #[error("{path}: {message}")]
    Resume {
        /// Offending file.
        path: String,
        /// Why.
        message: String,
    },
    /// Another live run holds the folder's lock for this shard (or an
    /// overlapping one); the message names it.
    #[error("{0}")]
    Locked(String),
    /// Bad command-line use.
    #[error("{0}")]
    Usage(String),
    /// A figure could not be made (`sweep plot`).
    #[error(transparent)]
    Plot(#[from] flexlink_paper::plot::PlotError),
    /// Writing an output file failed.
    #[error("{path}: cannot write output: {message}")]
    Write {
        /// Output path.
        path: String,
        /// Cause.
        message: String,
    },
}

impl SweepError {
    /// An output at `path` that could not be written, and why.
    pub fn write(path: &std::path::Path, e: impl std::fmt::Display) -> SweepError {
        SweepError::Write {
            path: path.display().to_string(),
            message: e.to_string(),
        }
    }

    /// Process exit code: 2 for refused input, 1 for other failures.
    pub fn exit_code(&self) -> i32 {
        match self {
            SweepError::Scenario(_)
            | SweepError::Grid { .. }
            | SweepError::Usage(_)
            | SweepError::Resume { .. }
            | SweepError::Locked(_) => 2,
            SweepError::Write { .. } => 1,
            SweepError::Plot(e) => e.exit_code(),
        }
    }
}

impl From<flexlink_results::FolderError> for SweepError {
    /// A folder in an older layout is refused input (exit 2); one that
    /// cannot be listed is an output failure (exit 1).
    fn from(e: flexlink_results::FolderError) -> SweepError {
        use flexlink_results::FolderError::*;
        match e {
            OldLayout { path, message } => SweepError::Resume { path, message },
            Io { path, message } => SweepError::Write { path, message },
        }
    }
}
