//! Error types of the solver crate.

use thiserror::Error;

/// One broken rule in a scenario: the field (a TOML path such as
/// `link[1].ea`, links and loads numbered from 1) and the rule it breaks.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Violation {
    /// Field path.
    pub field: String,
    /// The rule, e.g. "must be > 0".
    pub rule: String,
}

/// A scenario that cannot be run.
#[derive(Debug, Error)]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("{file}: cannot read scenario: {message}")]
    Read {
        /// File path.
        file: String,
        /// OS message.
        message: String,
    },
    /// TOML syntax, unknown or missing field, wrong type.
    #[error("{file}: {message}")]
    Parse {
        /// File path.
        file: String,
        /// Parser message (names the field and line).
        message: String,
    },
    /// Fields with values that break a rule.
    #[error("{file}: invalid scenario:{}", fmt_violations(violations))]
    Invalid {
        /// File path.
        file: String,
        /// Every violation found.
        violations: Vec<Violation>,
    },
}

fn fmt_violations(v: &[Violation]) -> String {
    v.iter()
        .map(|x| format!("\n  - {}: {}", x.field, x.rule))
        .collect()
}

/// Failures while advancing a run that are not a numerical blow-up.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum SolverError {
    /// The reduced mass matrix lost positive definiteness (only with
    /// non-finite or absurd states).
    #[error("reduced mass matrix is not positive definite (pivot {index})")]
    MassNotPositiveDefinite {
        /// Pivot index.
        index: usize,
    },
    /// The stability prediction skips a model too large for its dense
    /// eigenvalue method ([`crate::stability::MAX_DENSE_COORDINATES`]).
    #[error("skipped: the model has {coordinates} reduced coordinates, more than the {max} of the dense eigenvalue method")]
    TooLargeForDense {
        /// Reduced coordinates of the model.
        coordinates: usize,
        /// The largest the method takes.
        max: usize,
    },
    /// A static or modal solve failed.
    #[error("{0}")]
    Numerical(String),
    /// An implicit step's Newton iteration did not converge, even with a new
    /// iteration matrix (or that matrix was singular).
    #[error("not converged at t = {t:.6e} s: {detail}")]
    NotConverged {
        /// End time of the step that failed (s).
        t: f64,
        /// What was seen.
        detail: String,
    },
}
