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
//! [[case]]                      # explicit cases, run after the product
//! rigid_ratio = 0.05
//! ```
//!
//! Parameter names are described in [`params`]. Every case gets a stable id,
//! the FNV-1a hash of its resolved scenario, so results join and resume.

pub mod params;

use crate::error::SweepError;
use flexlink_solver::{Model, Scenario};
use serde::Deserialize;
use std::path::{Path, PathBuf};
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
    /// Stability search (Table III); when present every case is a cell whose
    /// largest stable step is searched.
    #[serde(default)]
    pub stability: Option<StabilitySection>,
}

/// `[grid]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GridSection {
    /// Name (used for the default output folder `results/<name>`).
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
    /// Values (rows of values for a zipped axis).
    pub values: Vec<Value>,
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

/// The parameter assignments of a grid, case by case: the cartesian product
/// of the axes (first axis slowest), then the explicit cases.
#[derive(Debug, Clone)]
struct Assignments {
    /// Each axis's entries, each entry the (parameter, value) pairs it sets.
    axes: Vec<Vec<Vec<(String, Value)>>>,
    /// Number of cases of the product (0 when there are only explicit cases).
    product: usize,
    /// The explicit cases.
    explicit: Vec<Vec<(String, Value)>>,
}

impl Assignments {
    fn new(axes: Vec<Vec<Vec<(String, Value)>>>, explicit: &[toml::Table]) -> Assignments {
        let product = if axes.is_empty() && !explicit.is_empty() {
            0
        } else {
            axes.iter().map(Vec::len).product()
        };
        Assignments {
            axes,
            product,
            explicit: explicit
                .iter()
                .map(|c| c.iter().map(|(k, v)| (k.clone(), v.clone())).collect())
                .collect(),
        }
    }

    fn len(&self) -> usize {
        self.product + self.explicit.len()
    }

    /// The axis entries (or the explicit case) that make case `index`,
    /// in axis order: the product's index in mixed radix, first axis
    /// slowest.
    fn entries(&self, index: usize) -> impl Iterator<Item = &[(String, Value)]> + '_ {
        let explicit = index
            .checked_sub(self.product)
            .map(|i| self.explicit[i].as_slice());
        let mut stride = self.product;
        let product = self
            .axes
            .iter()
            .filter(move |_| index < self.product)
            .map(move |entries| {
                stride /= entries.len();
                entries[(index / stride) % entries.len()].as_slice()
            });
        explicit.into_iter().chain(product)
    }

    /// The value case `index` gives parameter `name`, if any.
    fn value(&self, index: usize, name: &str) -> Option<&Value> {
        self.entries(index)
            .find_map(|e| e.iter().find(|(n, _)| n == name).map(|p| &p.1))
    }

    /// The (parameter, value) pairs of case `index`, in axis order.
    fn get(&self, index: usize) -> Vec<(String, Value)> {
        self.entries(index).flatten().cloned().collect()
    }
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
}

/// Largest number of cases in one grid.
pub const MAX_CASES: usize = 1_000_000;

/// FNV-1a 64-bit hash as 16 hex digits (stable across versions and platforms).
pub fn fnv1a(bytes: &[u8]) -> String {
    let mut h = Fnv::new();
    h.write(bytes);
    h.hex()
}

/// FNV-1a 64 fed piece by piece: the hash of the concatenation, without
/// building it.
struct Fnv(u64);

impl Fnv {
    fn new() -> Fnv {
        Fnv(0xcbf2_9ce4_8422_2325)
    }

    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 ^= b as u64;
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }

    fn hex(&self) -> String {
        format!("{:016x}", self.0)
    }
}

impl Plan {
    /// Reads, expands and validates a grid file.
    pub fn from_file(path: &Path) -> Result<Plan, SweepError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| SweepError::Grid {
            file: file.clone(),
            problems: vec![format!("cannot read: {e}")],
        })?;
        Plan::from_str(&text, &file, path.parent().unwrap_or(Path::new(".")))
    }

    /// Expands and validates grid text; `dir` resolves `grid.base`.
    pub fn from_str(text: &str, file: &str, dir: &Path) -> Result<Plan, SweepError> {
        let err = |problems: Vec<String>| SweepError::Grid {
            file: file.to_string(),
            problems,
        };
        let grid: GridFile = toml::from_str(text).map_err(|e| err(vec![e.to_string()]))?;
        let base: Value = match (&grid.grid.base, &grid.scenario) {
            (Some(_), Some(_)) => {
                return Err(err(vec![
                    "grid.base and [scenario]: give one base scenario, not both".into(),
                ]))
            }
            (None, None) => {
                return Err(err(vec![
                    "a base scenario is required: grid.base = \"file.toml\" or a [scenario] table"
                        .into(),
                ]))
            }
            (None, Some(t)) => Value::Table(t.clone()),
            (Some(p), None) => {
                let bp: PathBuf = dir.join(p);
                let t = std::fs::read_to_string(&bp).map_err(|e| {
                    err(vec![format!(
                        "grid.base: cannot read {}: {e}",
                        bp.display()
                    )])
                })?;
                let v: Value = toml::from_str(&t)
                    .map_err(|e| err(vec![format!("grid.base {}: {e}", bp.display())]))?;
                v
            }
        };
        // the base must itself be a scenario
        let base_sc: Scenario = base
            .clone()
            .try_into()
            .map_err(|e: toml::de::Error| err(vec![format!("base scenario: {e}")]))?;

        let mut problems = Vec::new();
        // axes → list of assignment lists
        let mut axes: Vec<Vec<Vec<(String, Value)>>> = Vec::new();
        let mut param_names: Vec<String> = Vec::new();
        for (k, ax) in grid.axis.iter().enumerate() {
            let label = format!("axis[{}]", k + 1);
            let names: Vec<String> = match (&ax.parameter, &ax.parameters) {
                (Some(p), None) => vec![p.clone()],
                (None, Some(ps)) if !ps.is_empty() => ps.clone(),
                _ => {
                    problems.push(format!(
                        "{label}: give `parameter = \"name\"` or `parameters = [\"a\", \"b\"]`"
                    ));
                    continue;
                }
            };
            if ax.values.is_empty() {
                problems.push(format!("{label} ({}): has no values", names.join(", ")));
                continue;
            }
            let mut entries = Vec::new();
            for (i, v) in ax.values.iter().enumerate() {
                if names.len() == 1 {
                    entries.push(vec![(names[0].clone(), v.clone())]);
                } else {
                    match v.as_array() {
                        Some(row) if row.len() == names.len() => {
                            entries.push(names.iter().cloned().zip(row.iter().cloned()).collect())
                        }
                        _ => problems.push(format!(
                            "{label}: value {} must be a list of {} values (one per parameter)",
                            i + 1,
                            names.len()
                        )),
                    }
                }
            }
            for n in &names {
                if param_names.contains(n) {
                    problems.push(format!(
                        "{label}: parameter `{n}` appears in more than one axis"
                    ));
                }
                param_names.push(n.clone());
            }
            axes.push(entries);
        }
        for c in &grid.case {
            for n in c.keys() {
                if !param_names.contains(n) {
                    param_names.push(n.clone());
                }
            }
        }
        // every parameter name must address the scenario
        let overrides: Vec<(String, Value)> = grid
            .overrides
            .iter()
            .map(|(k, v)| (k.clone(), v.clone()))
            .collect();
        let mut names_to_check: Vec<(String, Value, String)> = overrides
            .iter()
            .map(|(n, v)| (n.clone(), v.clone(), "overrides".to_string()))
            .collect();
        for (k, entries) in axes.iter().enumerate() {
            if let Some(first) = entries.first() {
                for (n, v) in first {
                    names_to_check.push((n.clone(), v.clone(), format!("axis[{}]", k + 1)));
                }
            }
        }
        for (i, c) in grid.case.iter().enumerate() {
            for (n, v) in c {
                names_to_check.push((n.clone(), v.clone(), format!("case[{}]", i + 1)));
            }
        }
        for (n, v, label) in &names_to_check {
            let mut probe = base.clone();
            match params::apply(&mut probe, n, v) {
                Err(params::ParamError::Unknown(_)) => problems.push(format!(
                    "{label}: unknown parameter `{n}` (see the parameter table in README.md)"
                )),
                Err(params::ParamError::BadValue(m)) => problems.push(format!("{label}: {m}")),
                Ok(()) => {
                    if let Err(e) = probe.try_into::<Scenario>() {
                        let m = e.to_string();
                        if m.contains("unknown field") {
                            problems.push(format!(
                                "{label}: unknown parameter `{n}` ({})",
                                first_line(&m)
                            ));
                        }
                    }
                }
            }
        }
        if let Some(st) = &grid.stability {
            if !(st.epsilon > 0.0 && st.epsilon < 0.5) {
                problems.push("stability.epsilon: must be in (0, 0.5)".into());
            }
            if !(st.rel_width > 0.0 && st.rel_width < 1.0) {
                problems.push("stability.rel_width: must be in (0, 1)".into());
            }
            if !(st.max_verify_steps >= 1.0) {
                problems.push("stability.max_verify_steps: must be ≥ 1".into());
            }
            if st.max_runs < 2 {
                problems.push("stability.max_runs: must be ≥ 2".into());
            }
            if let Some(p) = &st.paper {
                if p != "table3" {
                    problems.push(format!(
                        "stability.paper: unknown table `{p}` (known: \"table3\")"
                    ));
                }
            }
            if param_names
                .iter()
                .any(|n| n == "time_step" || n == "simulation.time_step")
            {
                problems
                    .push("a stability grid searches the time step: it cannot be an axis".into());
            }
            if base_sc.link.len() != 1 {
                problems.push(
                    "a stability grid describes one link (Table III's cantilever); the base scenario has several".into(),
                );
            }
        }
        if grid.grid.flush_rows == 0 {
            problems.push("grid.flush_rows: must be ≥ 1".into());
        }
        if !problems.is_empty() {
            return Err(err(problems));
        }

        // the product of the axes (none when there are only explicit cases),
        // then the explicit cases (as `Assignments` enumerates them)
        let product = if axes.is_empty() && !grid.case.is_empty() {
            0.0
        } else {
            axes.iter().map(|e| e.len() as f64).product::<f64>()
        };
        let total = product + grid.case.len() as f64;
        if total > MAX_CASES as f64 {
            return Err(err(vec![format!("the grid has {total:e} cases; at most {MAX_CASES} are allowed (split it into several grids)")]));
        }
        // cartesian product, first axis slowest, then explicit cases (each
        // case's assignment is computed from its index when it is needed)
        let assignments = Assignments::new(axes, &grid.case);
        let mut cases = Vec::with_capacity(assignments.len());
        let mut invalid = Vec::new();
        let mut first_links = None;
        let mut no_compare = None;
        // union of the cases' output signals (name, unit), in first-seen order
        let mut signals: Vec<(String, &'static str)> = Vec::new();
        for index in 0..assignments.len() {
            let assignment = assignments.get(index);
            let mut tree = base.clone();
            let mut bad = None;
            for (n, v) in overrides.iter().chain(assignment.iter()) {
                if let Err(e) = params::apply(&mut tree, n, v) {
                    bad = Some(format!("{e:?}"));
                }
            }
            let label = describe(&assignment);
            if let Some(b) = bad {
                let b = b
                    .replace("Unknown(", "unknown parameter ")
                    .replace("BadValue(", "")
                    .trim_end_matches(')')
                    .to_string();
                invalid.push(format!("case {} ({label}): {b}", index + 1));
                continue;
            }
            let sc: Scenario = match tree.try_into() {
                Ok(s) => s,
                Err(e) => {
                    invalid.push(format!(
                        "case {} ({label}): {}",
                        index + 1,
                        first_line(&e.to_string())
                    ));
                    continue;
                }
            };
            let origin = format!("{file} case {} ({label})", index + 1);
            match Model::build(&sc, &origin) {
                Err(e) => invalid.push(e.to_string()),
                Ok(model) => {
                    let scenario_text = toml::to_string(&sc).unwrap_or_default();
                    let id = fnv1a(scenario_text.as_bytes());
                    first_links.get_or_insert(sc.link.len());
                    for s in flexlink_solver::observe::signals(&model) {
                        if !signals.iter().any(|(n, _)| n == &s.name) {
                            signals.push((s.name.clone(), s.unit));
                        }
                    }
                    if let Some(c) = &grid.grid.compare {
                        if !flexlink_solver::observe::signals(&model)
                            .iter()
                            .any(|s| &s.name == c)
                        {
                            no_compare.get_or_insert(index);
                        }
                    }
                    cases.push(Case {
                        index,
                        id,
                        cost: model.settings.n_steps as f64 * model.n_red() as f64,
                    });
                }
            }
        }
        if !invalid.is_empty() {
            return Err(err(invalid));
        }
        if cases.is_empty() {
            return Err(err(vec!["the grid has no cases".into()]));
        }
        let mut seen = std::collections::HashMap::with_capacity(cases.len());
        for c in &cases {
            if let Some(prev) = seen.insert(c.id.as_str(), c.index) {
                return Err(err(vec![format!(
                    "cases {} and {} resolve to the same scenario (id {})",
                    prev + 1,
                    c.index + 1,
                    c.id
                )]));
            }
        }
        let compare = match &grid.grid.compare {
            Some(c) => c.clone(),
            None => format!("link{}_tip_deflection", first_links.unwrap_or(1)),
        };
        let no_compare = no_compare
            .or_else(|| (!signals.iter().any(|(n, _)| n == &compare)).then_some(cases[0].index));
        if let Some(i) = no_compare {
            return Err(err(vec![format!(
                "grid.compare: case {} has no signal `{compare}`",
                i + 1
            )]));
        }
        let reference_of = match &grid.grid.reference {
            None => Vec::new(),
            Some(sel) => references(&cases, &assignments, sel).map_err(|m| err(vec![m]))?,
        };
        // the fingerprint covers the cases and the table layout (parameter
        // names and kinds), so parts of one folder always share a schema:
        // the FNV-1a of the case ids, then `|name:["kind", …]` per
        // parameter, then the stability settings, reference and compared
        // signal, fed piece by piece (the same hash as of the concatenated
        // text, without holding it: a grid's memory stays that of its cases)
        let mut fp = Fnv::new();
        for c in &cases {
            fp.write(c.id.as_bytes());
        }
        for n in &param_names {
            fp.write(format!("|{n}:[").as_bytes());
            let kinds = cases
                .iter()
                .filter_map(|c| assignments.value(c.index, n).map(Value::type_str));
            for (i, kind) in kinds.enumerate() {
                if i > 0 {
                    fp.write(b", ");
                }
                fp.write(format!("{kind:?}").as_bytes());
            }
            fp.write(b"]");
        }
        fp.write(format!("{:?}{:?}{}", grid.stability, grid.grid.reference, compare).as_bytes());
        let hash = fp.hex();
        Ok(Plan {
            file: file.to_string(),
            text: text.to_string(),
            base,
            overrides,
            signals,
            grid,
            hash,
            param_names,
            cases,
            assignments,
            reference_of,
            compare,
        })
    }

    /// The grid parameters of `case` (parameter, value), in axis order.
    pub fn params(&self, case: &Case) -> Vec<(String, Value)> {
        self.assignments.get(case.index)
    }

    /// The value of grid parameter `name` in `case`, if the case sets it.
    pub fn param(&self, case: &Case, name: &str) -> Option<&Value> {
        self.assignments.value(case.index, name)
    }

    /// Whether this is a stability (Table III) grid.
    pub fn is_stability(&self) -> bool {
        self.grid.stability.is_some()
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

fn first_line(s: &str) -> String {
    s.lines()
        .filter(|l| !l.trim().is_empty())
        .map(str::trim)
        .collect::<Vec<_>>()
        .join(" ")
}

fn describe(assignment: &[(String, Value)]) -> String {
    assignment
        .iter()
        .map(|(k, v)| format!("{k} = {v}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The reference case of every case (see [`Plan::reference_of`]): the cases
/// that `sel` selects, keyed by their other parameters' values; every case
/// must find exactly one.
fn references(
    cases: &[Case],
    assignments: &Assignments,
    sel: &toml::Table,
) -> Result<Vec<u32>, String> {
    let selected = |c: &Case| {
        sel.iter().all(|(k, v)| {
            assignments
                .value(c.index, k)
                .is_some_and(|pv| values_equal(pv, v))
        })
    };
    // the other parameters' values, numbers as f64 (1 and 1.0 are equal)
    let key = |c: &Case| {
        assignments
            .get(c.index)
            .into_iter()
            .filter(|(n, _)| !sel.contains_key(n))
            .map(
                |(n, v)| match v.as_float().or(v.as_integer().map(|i| i as f64)) {
                    Some(x) => format!("{n}={:?}", x.to_bits()),
                    None => format!("{n}={v}"),
                },
            )
            .collect::<Vec<_>>()
            .join("\u{1f}")
    };
    let mut by_key = std::collections::HashMap::new();
    for c in cases.iter().filter(|c| selected(c)) {
        if by_key.insert(key(c), c.index as u32).is_some() {
            return Err(format!(
                "grid.reference selects two cases with the same other parameters (case {} is one)",
                c.index + 1
            ));
        }
    }
    if by_key.is_empty() {
        return Err("grid.reference selects no case".into());
    }
    cases
        .iter()
        .map(|c| {
            by_key.get(&key(c)).copied().ok_or_else(|| {
                format!(
                    "grid.reference: case {} has no reference case (none of the selected cases has its other parameters)",
                    c.index + 1
                )
            })
        })
        .collect()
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
