//! Grid: a grid file (TOML) — a base scenario, fixed overrides, axes and
//! explicit cases — expanded into the validated list of cases it describes.
//!
//! ```toml
//! [grid]
//! name = "table3"
//! base = "example1.toml"        # or an inline [scenario] table
//! compare = "link1_tip_deflection"
//! reference = { rigid_ratio = 0.0, elements_per_link = 4 }
//! histories = false
//!
//! [overrides]                   # applied to every case
//! ea = 1.8e7
//!
//! [[axis]]                      # axes combine as a cartesian product, first axis slowest
//! parameter = "rigid_ratio"
//! values = [0.0, 0.0125]
//!
//! [[axis]]                      # a zipped axis: several parameters move together
//! parameters = ["ea", "time_step"]
//! values = [[1.8e7, 1e-6], [1.8e9, 1e-8]]
//!
//! [[axis]]                      # generated values (see [`design`])
//! parameter = "beta"
//! values = { logspace = [1e-5, 1e-3, 3] }   # endpoint values, like numpy.geomspace
//!
//! [sampling]                    # a seeded design, one more axis after the others (see [`sampling`])
//! kind = "latin_hypercube"      # or "random", "sobol"
//! n = 16
//! seed = 7
//! [[sampling.parameter]]
//! name = "alpha"
//! min = 0.0
//! max = 0.2
//!
//! [[case]]                      # explicit cases, run after the product
//! rigid_ratio = 0.05
//!
//! [cases]                       # more explicit cases, one per row (see [`cases_file`])
//! file = "points.csv"
//! ```
//!
//! Parameter names are described in [`params`]. Every case gets a stable id,
//! the FNV-1a hash of its resolved scenario, so results join and resume.
//! docs/grids.md is the user's description of the format.

mod assign;
pub mod cases_file;
pub mod design;
pub mod params;
mod pipeline;
pub mod problem;
pub mod sampling;

use crate::error::SweepError;
use assign::Assignments;
use flexlink_solver::{Model, Scenario};
pub use problem::{GridProblem, Problems, MAX_LISTED_PROBLEMS};
use serde::Deserialize;
use std::path::Path;
use toml::Value;

/// The grid file as written.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GridFile {
    /// Grid settings.
    pub grid: GridSection,
    /// Inline base scenario (instead of `grid.base`).
    #[serde(default)]
    pub scenario: Option<toml::Table>,
    /// Parameter values applied to every case.
    #[serde(default)]
    pub overrides: toml::Table,
    /// Axes.
    #[serde(default)]
    pub axis: Vec<Axis>,
    /// Explicit cases.
    #[serde(default)]
    pub case: Vec<toml::Table>,
    /// A sampling design: its points are one more axis, after the others.
    #[serde(default)]
    pub sampling: Option<sampling::SamplingSection>,
    /// Explicit cases from a CSV or Parquet file, after the `[[case]]` tables.
    #[serde(default)]
    pub cases: Option<cases_file::CasesSection>,
    /// Stability search (Table III); when present every case is a cell whose
    /// largest stable step is searched.
    #[serde(default)]
    pub stability: Option<StabilitySection>,
}

/// `[grid]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GridSection {
    /// Name, used for the default output folder `results/<name>`: so it
    /// must be one plain file-name component — ASCII letters, digits, `-`,
    /// `_` and `.`, 1 to 100 characters, not `.` or `..` (so no `/`, `\`,
    /// NUL, space or absolute path can make the folder escape `results/`).
    /// E.g. `table3`, `ex2-sweep_v1.2`. Checked by [`valid_name`].
    pub name: String,
    /// Base scenario file, relative to the grid file.
    #[serde(default)]
    pub base: Option<String>,
    /// History signal compared with the reference case (default: the last
    /// link's tip deflection).
    #[serde(default)]
    pub compare: Option<String>,
    /// Parameter values that select the reference case.
    #[serde(default)]
    pub reference: Option<toml::Table>,
    /// Also write each case's time history (long form).
    #[serde(default)]
    pub histories: bool,
    /// Rows buffered before a part file is written (default 64).
    #[serde(default = "default_flush_rows")]
    pub flush_rows: usize,
}

fn default_flush_rows() -> usize {
    64
}

/// One axis: a parameter and its values, or several zipped parameters.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Axis {
    /// Single parameter.
    #[serde(default)]
    pub parameter: Option<String>,
    /// Zipped parameters.
    #[serde(default)]
    pub parameters: Option<Vec<String>>,
    /// Values: a list (of rows of values for a zipped axis), or for one
    /// parameter `{ linspace = [a, b, n] }` or `{ logspace = [a, b, n] }`
    /// ([`design`]).
    pub values: Value,
}

/// `[stability]`: the Table III search.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct StabilitySection {
    /// Relative offset of the two verification runs, (1 ∓ ε)·h_pred.
    #[serde(default = "default_epsilon")]
    pub epsilon: f64,
    /// Relative bracket width at which bisection stops.
    #[serde(default = "default_rel_width")]
    pub rel_width: f64,
    /// Largest number of RK4 steps a verification run may take; cells whose
    /// predicted step needs more are predicted only (`verified = false`).
    #[serde(default = "default_max_verify_steps")]
    pub max_verify_steps: f64,
    /// Most simulation runs per cell.
    #[serde(default = "default_max_runs")]
    pub max_runs: u32,
    /// Attach the paper's values: "table3".
    #[serde(default)]
    pub paper: Option<String>,
}

fn default_epsilon() -> f64 {
    0.005
}
fn default_rel_width() -> f64 {
    0.01
}
fn default_max_verify_steps() -> f64 {
    1e8
}
fn default_max_runs() -> u32 {
    16
}

/// One case of a grid: what scheduling and resuming need. Its parameter
/// values are not stored but computed again from its index
/// ([`Plan::params`]), so a plan holds a few dozen bytes per case.
#[derive(Debug, Clone)]
pub struct Case {
    /// Position in the whole grid (0-based).
    pub index: usize,
    /// Stable id: FNV-1a 64 of the resolved scenario, 16 hex digits.
    pub id: String,
    /// Estimated cost (RK4 steps × reduced DOF), for scheduling.
    pub cost: f64,
}

/// A case resolved to its scenario and model. Cases keep only their index,
/// id and cost, so that a plan's memory stays small however many cases it
/// holds; each worker resolves its case when it runs it.
#[derive(Debug, Clone)]
pub struct Resolved {
    /// The case's id.
    pub id: String,
    /// The resolved scenario.
    pub scenario: Scenario,
    /// The resolved scenario as TOML.
    pub scenario_text: String,
    /// The model, validated.
    pub model: Model,
}

/// A validated grid ready to run.
#[derive(Debug, Clone)]
pub struct Plan {
    /// Grid file path.
    pub file: String,
    /// Grid file text.
    pub text: String,
    /// The base scenario as a TOML tree.
    base: Value,
    /// The grid's overrides, applied to every case before its parameters.
    overrides: Vec<(String, Value)>,
    /// The parsed file.
    pub grid: GridFile,
    /// Fingerprint of the grid: FNV-1a of its case ids and stability settings.
    pub hash: String,
    /// Grid parameter names, in column order.
    pub param_names: Vec<String>,
    /// All cases.
    pub cases: Vec<Case>,
    /// Their parameter assignments.
    assignments: Assignments,
    /// Every output signal of the cases (name, unit), in first-seen order.
    pub signals: Vec<(String, &'static str)>,
    /// For each case, the index of its reference case: the case whose
    /// parameters named in `grid.reference` have the values given there and
    /// whose other parameters are the case's own (empty without a
    /// reference).
    pub reference_of: Vec<u32>,
    /// Compared signal.
    pub compare: String,
    /// The `[cases]` file as read, which a results folder keeps.
    pub cases_input: Option<cases_file::CasesInput>,
}

/// Whether `name` is a valid [`GridSection::name`].
pub fn valid_name(name: &str) -> bool {
    !name.is_empty()
        && name.len() <= 100
        && name != "."
        && name != ".."
        && name
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || matches!(b, b'-' | b'_' | b'.'))
}

/// Largest number of cases in one grid.
pub const MAX_CASES: usize = 1_000_000;

/// The id of a case whose resolved scenario serializes to `scenario_text`:
/// the FNV-1a 64 of `flexlink-model-<MODEL_VERSION>` and a newline, then
/// the text. It changes with the scenario and with
/// [`flexlink_solver::MODEL_VERSION`], and with nothing else.
pub fn case_id(scenario_text: &str) -> String {
    let mut h = Fnv::new();
    h.write(format!("flexlink-model-{}\n", flexlink_solver::MODEL_VERSION).as_bytes());
    h.write(scenario_text.as_bytes());
    h.hex()
}

/// FNV-1a 64-bit hash as 16 hex digits (stable across versions and platforms).
pub fn fnv1a(bytes: &[u8]) -> String {
    let mut h = Fnv::new();
    h.write(bytes);
    h.hex()
}

/// FNV-1a 64 fed piece by piece: the hash of the concatenation, without
/// building it (case ids, grid fingerprints, content hashes).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Fnv(pub(crate) u64);

impl Fnv {
    pub(crate) fn new() -> Fnv {
        Fnv(0xcbf2_9ce4_8422_2325)
    }

    pub(crate) fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 ^= b as u64;
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }

    pub(crate) fn hex(&self) -> String {
        format!("{:016x}", self.0)
    }
}

impl Plan {
    /// Reads, expands and validates a grid file.
    /// The file is read as [`flexlink_solver::scenario::read_input`] reads
    /// scenarios: at most 4 MiB, UTF-8.
    pub fn from_file(path: &Path) -> Result<Plan, SweepError> {
        let file = path.display().to_string();
        let text = flexlink_solver::scenario::read_input(path)
            .map_err(|e| Problems::from(GridProblem::Input(e)).into_error(&file))?;
        Plan::from_str(&text, &file, path.parent().unwrap_or(Path::new(".")))
    }

    /// Expands and validates grid text; `dir` resolves `grid.base`.
    /// The steps are those of [`pipeline`]: parse → resolve the base →
    /// axes → checks → expand → reference → fingerprint.
    pub fn from_str(text: &str, file: &str, dir: &Path) -> Result<Plan, SweepError> {
        pipeline::build(text, file, dir)
    }

    /// The grid parameters of `case` (parameter, value), in axis order.
    pub fn params(&self, case: &Case) -> Vec<(String, Value)> {
        self.assignments.get(case.index)
    }

    /// The value of grid parameter `name` in `case`, if the case sets it.
    pub fn param(&self, case: &Case, name: &str) -> Option<&Value> {
        self.assignments.value(case.index, name)
    }

    /// Cost of one verification run of a stability cell: the RK4 steps at
    /// its predicted stable step over its end time × reduced DOF (0 when
    /// the cell is predicted only, or has no prediction).
    pub fn verification_cost(&self, case: &Case, st: &StabilitySection) -> f64 {
        let r = self.resolve(case);
        match flexlink_solver::stability::predict(&r.model) {
            Ok(p) if p.dt > 0.0 => {
                let steps = r.scenario.simulation.end_time / p.dt;
                if steps <= st.max_verify_steps {
                    steps * r.model.n_red() as f64
                } else {
                    0.0
                }
            }
            _ => 0.0,
        }
    }

    /// The predicted cost of a case (step·DOF): its steps × reduced DOF; for
    /// a stability cell its two verification runs (bisection, when the
    /// verification fails, is not foreseen).
    pub fn predicted_cost(&self, case: &Case) -> f64 {
        match &self.grid.stability {
            Some(st) => 2.0 * self.verification_cost(case, st),
            None => case.cost,
        }
    }

    /// Whether this is a stability (Table III) grid.
    pub fn is_stability(&self) -> bool {
        self.grid.stability.is_some()
    }

    /// The base scenario as TOML text (the file `grid.base` names, or the
    /// grid's `[scenario]`), as read: with the grid text, what a results
    /// folder needs to rebuild every case.
    pub fn base_text(&self) -> String {
        toml::to_string(&self.base).unwrap_or_default()
    }

    /// The scenario of `case` (rebuilt from the base, the overrides and the
    /// case's parameters, exactly as when the plan was validated).
    pub fn scenario(&self, case: &Case) -> Scenario {
        let mut tree = self.base.clone();
        for (n, v) in self.overrides.iter().chain(self.params(case).iter()) {
            // validated when the plan was made
            let _ = params::apply(&mut tree, n, v);
        }
        tree.try_into()
            .expect("a validated case resolves to its scenario again")
    }

    /// The scenario and model of `case`.
    pub fn resolve(&self, case: &Case) -> Resolved {
        let scenario = self.scenario(case);
        let origin = format!("{} case {}", self.file, case.index + 1);
        let model =
            Model::build(&scenario, &origin).expect("a validated case builds its model again");
        Resolved {
            id: case.id.clone(),
            scenario_text: toml::to_string(&scenario).unwrap_or_default(),
            scenario,
            model,
        }
    }
}

/// Numeric-tolerant equality of parameter values (1 == 1.0).
pub fn values_equal(a: &Value, b: &Value) -> bool {
    match (
        a.as_float().or(a.as_integer().map(|i| i as f64)),
        b.as_float().or(b.as_integer().map(|i| i as f64)),
    ) {
        (Some(x), Some(y)) => x == y,
        _ => a == b,
    }
}
