//! What can be wrong with a grid file: one typed problem each, rendered in
//! the grid error's list ([`crate::SweepError::Grid`]), at most
//! [`MAX_LISTED_PROBLEMS`] of them.

use crate::error::SweepError;
use flexlink_solver::error::InputError;
use flexlink_solver::ScenarioError;
use thiserror::Error;

/// Most problems listed for one grid; the rest are counted
/// (`… and N more problems`), so that a grid of a million invalid cases
/// gives a message of a few lines.
pub const MAX_LISTED_PROBLEMS: usize = 16;

/// One problem of a grid file.
#[derive(Debug, Error)]
pub enum GridProblem {
    /// The grid file could not be read.
    #[error("{}", input(.0, "cannot read"))]
    Input(InputError),
    /// TOML syntax, unknown or missing field, wrong type (the parser's
    /// message, bounded in width).
    #[error("{0}")]
    Parse(String),
    /// `grid.name` is not a plain file-name component.
    #[error("grid.name: must be one plain file-name component ({NAME_RULE}) (got {given})")]
    Name {
        /// The name given, quoted and cut to a bounded width.
        given: String,
    },
    /// Both `grid.base` and `[scenario]`.
    #[error("grid.base and [scenario]: give one base scenario, not both")]
    TwoBases,
    /// Neither `grid.base` nor `[scenario]`.
    #[error("a base scenario is required: grid.base = \"file.toml\" or a [scenario] table")]
    NoBase,
    /// The `grid.base` file could not be read.
    #[error("grid.base: {}", base_input(.path, .error))]
    BaseInput {
        /// The base file.
        path: String,
        /// Why.
        error: InputError,
    },
    /// The base file is not TOML.
    #[error("grid.base {path}: {message}")]
    BaseSyntax {
        /// The base file.
        path: String,
        /// The parser's message.
        message: String,
    },
    /// The base is not a scenario (unknown field, wrong type, …).
    #[error("base scenario {origin}: {message}")]
    BaseParse {
        /// The base file, or `<grid file> [scenario]`.
        origin: String,
        /// The message.
        message: String,
    },
    /// The base scenario breaks a rule (validated once, before any case).
    #[error("base scenario {}", indent(&.0.to_string()))]
    BaseInvalid(ScenarioError),
    /// An axis without `parameter` or `parameters`.
    #[error("{axis}: give `parameter = \"name\"` or `parameters = [\"a\", \"b\"]`")]
    AxisWithoutParameter {
        /// `axis[k]`.
        axis: String,
    },
    /// An axis without values.
    #[error("{axis} ({names}): has no values")]
    AxisWithoutValues {
        /// `axis[k]`.
        axis: String,
        /// Its parameters.
        names: String,
    },
    /// An axis's `values` that is neither a list nor a well-formed
    /// linspace/logspace, or generates values its parameter cannot take.
    #[error("{axis} ({names}): {message}")]
    AxisValues {
        /// `axis[k]`.
        axis: String,
        /// Its parameters.
        names: String,
        /// Why (the rule, and what was given).
        message: String,
    },
    /// A `[sampling]` setting that breaks a rule (the message names it).
    #[error("{0}")]
    Sampling(String),
    /// The `[cases]` file cannot be read or has a bad header, row or cell.
    #[error("cases.file {path}: {message}")]
    CasesFile {
        /// The file, as resolved from the grid file's folder.
        path: String,
        /// Why, with the line or row and column where there is one.
        message: String,
    },
    /// A zipped axis's value that is not a row of one value per parameter.
    #[error("{axis}: value {value} must be a list of {width} values (one per parameter)")]
    AxisRow {
        /// `axis[k]`.
        axis: String,
        /// Position of the value, from 1.
        value: usize,
        /// Number of parameters.
        width: usize,
    },
    /// A parameter on two axes.
    #[error("{axis}: parameter `{name}` appears in more than one axis")]
    AxisTwice {
        /// `axis[k]`.
        axis: String,
        /// The parameter.
        name: String,
    },
    /// A parameter name that addresses nothing.
    #[error("{label}: unknown parameter `{name}` {}", .detail.as_deref().map_or("(see the parameter table in README.md)".to_string(), |d| format!("({d})")))]
    UnknownParameter {
        /// `overrides`, `axis[k]` or `case[k]`.
        label: String,
        /// The parameter.
        name: String,
        /// The parser's message, if any.
        detail: Option<String>,
    },
    /// A value of the wrong kind for its parameter.
    #[error("{label}: {message}")]
    BadValue {
        /// `overrides`, `axis[k]` or `case[k]`.
        label: String,
        /// Why.
        message: String,
    },
    /// A `[stability]` setting or a rule of stability grids.
    #[error("{0}")]
    Stability(String),
    /// `grid.flush_rows = 0`.
    #[error("grid.flush_rows: must be ≥ 1")]
    FlushRows,
    /// More cases than [`super::MAX_CASES`].
    #[error("the grid has {total:e} cases; at most {max} are allowed (split it into several grids)", max = super::MAX_CASES)]
    TooManyCases {
        /// Number of cases.
        total: f64,
    },
    /// A case whose parameters do not make a scenario.
    #[error("case {} ({label}): {message}", .index + 1)]
    Case {
        /// Index of the case (0-based).
        index: usize,
        /// Its parameters.
        label: String,
        /// Why.
        message: String,
    },
    /// A case whose scenario breaks a rule (the message names the case).
    #[error("{}", indent(&.0.to_string()))]
    CaseInvalid(ScenarioError),
    /// No case at all.
    #[error("the grid has no cases")]
    NoCases,
    /// Two cases with the same scenario.
    #[error("cases {} and {} resolve to the same scenario (id {id})", .first + 1, .second + 1)]
    SameScenario {
        /// First case (0-based).
        first: usize,
        /// Second case (0-based).
        second: usize,
        /// Their id.
        id: String,
    },
    /// A case without the compared signal.
    #[error("grid.compare: case {} has no signal `{signal}`", .case + 1)]
    NoCompare {
        /// The case (0-based).
        case: usize,
        /// The signal.
        signal: String,
    },
    /// `grid.reference` does not select one reference per case.
    #[error("{0}")]
    Reference(String),
}

/// The rule of `grid.name` (see [`super::GridSection::name`]).
pub const NAME_RULE: &str = "ASCII letters, digits, '-', '_', '.'; not empty, at most 100 \
     characters; not \".\" or \"..\"; no '/', '\\' or NUL";

fn input(e: &InputError, what: &str) -> String {
    match e {
        InputError::Io(m) => format!("{what}: {m}"),
        other => format!("refused: {other}"),
    }
}

fn base_input(path: &str, e: &InputError) -> String {
    match e {
        InputError::Io(m) => format!("cannot read {path}: {m}"),
        other => format!("{path}: refused: {other}"),
    }
}

fn indent(s: &str) -> String {
    s.replace('\n', "\n    ")
}

/// The problems found so far: the first [`MAX_LISTED_PROBLEMS`], and how
/// many more.
#[derive(Debug, Default)]
pub struct Problems {
    listed: Vec<GridProblem>,
    more: usize,
}

impl Problems {
    /// Adds one.
    pub fn push(&mut self, p: GridProblem) {
        if self.listed.len() < MAX_LISTED_PROBLEMS {
            self.listed.push(p);
        } else {
            self.more += 1;
        }
    }

    /// Whether there is none.
    pub fn is_empty(&self) -> bool {
        self.listed.is_empty()
    }

    /// `Ok` if there is none, else the grid error.
    pub fn check(self, file: &str) -> Result<(), SweepError> {
        if self.is_empty() {
            Ok(())
        } else {
            Err(self.into_error(file))
        }
    }

    /// The grid error listing them.
    pub fn into_error(self, file: &str) -> SweepError {
        let mut problems: Vec<String> = self.listed.iter().map(ToString::to_string).collect();
        if self.more > 0 {
            problems.push(format!(
                "… and {} more problem{}",
                self.more,
                if self.more == 1 { "" } else { "s" }
            ));
        }
        SweepError::Grid {
            file: file.to_string(),
            problems,
        }
    }
}

impl From<GridProblem> for Problems {
    fn from(p: GridProblem) -> Problems {
        let mut ps = Problems::default();
        ps.push(p);
        ps
    }
}
