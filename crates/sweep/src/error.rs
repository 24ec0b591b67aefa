//! Errors of the sweep crate, reported with context by the CLI.

use thiserror::Error;

/// Anything that stops a command.
#[derive(Debug, Error)]
pub enum SweepError {
    /// The scenario was refused (file, field and rule in the message).
    #[error(transparent)]
    Scenario(#[from] flexlink_solver::ScenarioError),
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
    /// Process exit code: 2 for refused input, 1 for other failures.
    pub fn exit_code(&self) -> i32 {
        match self {
            SweepError::Scenario(_) => 2,
            SweepError::Write { .. } => 1,
        }
    }
}
