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
    /// The file is larger than [`crate::scenario::MAX_INPUT_BYTES`].
    #[error("{file}: refused: the file is larger than 4 MiB; a scenario file must be at most 4 MiB ({limit} bytes)")]
    TooLarge {
        /// File path.
        file: String,
        /// The cap (bytes).
        limit: u64,
    },
    /// The file is not UTF-8 text.
    #[error("{file}: refused: not UTF-8 text (invalid byte at offset {offset}); a scenario file must be UTF-8 encoded TOML")]
    NotUtf8 {
        /// File path.
        file: String,
        /// Offset of the first invalid byte.
        offset: usize,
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

/// Why an input file could not be read as text (see
/// [`crate::scenario::read_input`]); the caller names the file.
#[derive(Debug, Error, Clone, PartialEq, Eq)]
pub enum InputError {
    /// The OS refused (missing file, permissions, a folder, …).
    #[error("{0}")]
    Io(String),
    /// More than the cap.
    #[error("the file is larger than 4 MiB; it must be at most 4 MiB ({limit} bytes)")]
    TooLarge {
        /// The cap (bytes).
        limit: u64,
    },
    /// Not UTF-8.
    #[error("not UTF-8 text (invalid byte at offset {offset}); it must be UTF-8 encoded TOML")]
    NotUtf8 {
        /// Offset of the first invalid byte.
        offset: usize,
    },
}

impl ScenarioError {
    /// The error of reading scenario file `file`.
    pub fn from_input(file: &str, e: InputError) -> ScenarioError {
        let file = file.to_string();
        match e {
            InputError::Io(message) => ScenarioError::Read { file, message },
            InputError::TooLarge { limit } => ScenarioError::TooLarge { file, limit },
            InputError::NotUtf8 { offset } => ScenarioError::NotUtf8 { file, offset },
        }
    }
}

/// Widest line of a quoted parser message (characters); longer lines are
/// cut with an ellipsis.
pub const MAX_MESSAGE_LINE: usize = 200;
/// Most lines of a quoted parser message.
pub const MAX_MESSAGE_LINES: usize = 12;

/// A parser's message bounded for display: each line cut to
/// [`MAX_MESSAGE_LINE`] characters and at most [`MAX_MESSAGE_LINES`] lines
/// (toml's messages quote the offending line, which may be megabytes long).
pub fn clip_message(message: &str) -> String {
    let mut out = Vec::new();
    for (i, line) in message.lines().enumerate() {
        if i == MAX_MESSAGE_LINES {
            out.push("…".to_string());
            break;
        }
        out.push(clip(line, MAX_MESSAGE_LINE));
    }
    out.join("\n")
}

/// `s` cut to `width` characters, with an ellipsis when cut.
pub fn clip(s: &str, width: usize) -> String {
    match s.char_indices().nth(width) {
        None => s.to_string(),
        Some((at, _)) => format!("{}…", &s[..at]),
    }
}

/// Violations listed in one message; the rest are counted.
pub const MAX_LISTED_VIOLATIONS: usize = 16;

fn fmt_violations(v: &[Violation]) -> String {
    let mut s: String = v
        .iter()
        .take(MAX_LISTED_VIOLATIONS)
        .map(|x| format!("\n  - {}: {}", x.field, x.rule))
        .collect();
    if v.len() > MAX_LISTED_VIOLATIONS {
        s.push_str(&format!(
            "\n  … and {} more problems",
            v.len() - MAX_LISTED_VIOLATIONS
        ));
    }
    s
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
