//! How a grid file becomes a [`Plan`], step by step:
//! [`parse`] → [`resolve_base`] → [`axes`] → [`checks`] → [`expand`] →
//! [`reference`] → [`fingerprint`]. Each step either returns what the next
//! needs or the typed problems it found ([`GridProblem`]); nothing is
//! computed for a case before the grid file and its base scenario pass.

use super::assign::Block;
use super::params::{self, ParamError};
use super::problem::{GridProblem, Problems};
use super::{valid_name, Assignments, Case, Fnv, GridFile, Plan, StabilitySection, MAX_CASES};
use crate::error::SweepError;
use flexlink_solver::error::{clip, clip_message};
use flexlink_solver::scenario::{read_input, MAX_INPUT_BYTES};
use flexlink_solver::stability::MAX_DENSE_COORDINATES;
use flexlink_solver::{Model, Scenario};
use std::path::Path;
use toml::Value;

/// Widest parameter list quoted in a case's problem (characters).
const MAX_LABEL: usize = 200;

/// Every step, in order; see the module doc.
pub(super) fn build(text: &str, file: &str, dir: &Path) -> Result<Plan, SweepError> {
    let fail = |p: Problems| p.into_error(file);
    let grid = parse(text).map_err(|p| fail(p.into()))?;
    let base = resolve_base(&grid, file, dir).map_err(|p| fail(p.into()))?;
    let mut problems = Problems::default();
    let axes = axes(&grid, dir, &mut problems);
    checks(&grid, &base, &axes, &mut problems);
    problems.check(file)?;
    let cases_input = axes.cases_input.clone();
    let expanded = expand(&grid, &base, axes, file).map_err(fail)?;
    let compare = compare(&grid, &expanded).map_err(|p| fail(p.into()))?;
    let reference_of = reference(&grid, &expanded).map_err(|p| fail(p.into()))?;
    let hash = fingerprint(&grid, &expanded, &compare);
    let Expanded {
        param_names,
        overrides,
        assignments,
        cases,
        signals,
        ..
    } = expanded;
    Ok(Plan {
        file: file.to_string(),
        text: text.to_string(),
        base: base.tree,
        overrides,
        signals,
        grid,
        hash,
        param_names,
        cases,
        assignments,
        reference_of,
        compare,
        cases_input,
    })
}

/// The grid file's TOML, at most [`MAX_INPUT_BYTES`], into [`GridFile`].
fn parse(text: &str) -> Result<GridFile, GridProblem> {
    if text.len() as u64 > MAX_INPUT_BYTES {
        return Err(GridProblem::Input(
            flexlink_solver::error::InputError::TooLarge {
                limit: MAX_INPUT_BYTES,
            },
        ));
    }
    toml::from_str(text).map_err(|e| GridProblem::Parse(clip_message(&e.to_string())))
}

/// The base scenario: its TOML tree (what the cases' parameters are applied
/// to), validated.
pub(super) struct Base {
    tree: Value,
}

/// Reads the base scenario (`grid.base` or `[scenario]`) and validates it
/// once, as a scenario and by building its model, naming its file: an
/// invalid base is one problem, not one per case.
fn resolve_base(grid: &GridFile, file: &str, dir: &Path) -> Result<Base, GridProblem> {
    let (tree, origin) = match (&grid.grid.base, &grid.scenario) {
        (Some(_), Some(_)) => return Err(GridProblem::TwoBases),
        (None, None) => return Err(GridProblem::NoBase),
        (None, Some(t)) => (Value::Table(t.clone()), format!("{file} [scenario]")),
        (Some(p), None) => {
            let bp = dir.join(p);
            let path = bp.display().to_string();
            let text = read_input(&bp).map_err(|error| GridProblem::BaseInput {
                path: path.clone(),
                error,
            })?;
            let tree = toml::from_str(&text).map_err(|e| GridProblem::BaseSyntax {
                path: path.clone(),
                message: clip_message(&e.to_string()),
            })?;
            (tree, path)
        }
    };
    let scenario: Scenario =
        tree.clone()
            .try_into()
            .map_err(|e: toml::de::Error| GridProblem::BaseParse {
                origin: origin.clone(),
                message: clip_message(&e.to_string()),
            })?;
    Model::build(&scenario, &origin).map_err(GridProblem::BaseInvalid)?;
    Ok(Base { tree })
}

/// The axes and explicit cases: each axis's rows (a `[[axis]]`, then the
/// `[sampling]` design), the explicit blocks (each `[[case]]`, then the
/// `[cases]` file's rows) and the grid's parameter names in column order.
pub(super) struct Axes {
    entries: Vec<Block>,
    /// Each axis's name in problems: `axis[k]` or `sampling`.
    labels: Vec<String>,
    explicit: Vec<Block>,
    /// Each explicit block's name in problems: `case[k]` or `cases.file`.
    explicit_labels: Vec<String>,
    param_names: Vec<String>,
    /// The `[cases]` file as read.
    cases_input: Option<super::cases_file::CasesInput>,
}

/// Every axis, the sampling design and the cases file, read and checked.
/// Nothing is generated when the grid would have more than
/// [`MAX_CASES`] cases.
fn axes(grid: &GridFile, dir: &Path, problems: &mut Problems) -> Axes {
    let mut out = Axes {
        entries: Vec::new(),
        labels: Vec::new(),
        explicit: Vec::new(),
        explicit_labels: Vec::new(),
        param_names: Vec::new(),
        cases_input: None,
    };
    if let Some(total) = too_many(grid) {
        problems.push(GridProblem::TooManyCases { total });
        return out;
    }
    for (k, ax) in grid.axis.iter().enumerate() {
        let axis = format!("axis[{}]", k + 1);
        if let Some(block) = axis_block(&axis, ax, problems) {
            out.add_axis(&axis, block, problems);
        }
    }
    if let Some(s) = &grid.sampling {
        match super::sampling::design(s) {
            Ok(block) => out.add_axis("sampling", block, problems),
            Err(ms) => ms
                .into_iter()
                .for_each(|m| problems.push(GridProblem::Sampling(m))),
        }
    }
    for (i, c) in grid.case.iter().enumerate() {
        let block = Block::one(c.iter().map(|(k, v)| (k.clone(), v.clone())));
        out.add_explicit(format!("case[{}]", i + 1), block);
    }
    if let Some(c) = &grid.cases {
        match super::cases_file::read(c, dir) {
            Ok((block, input)) => {
                out.add_explicit("cases.file".into(), block);
                out.cases_input = Some(input);
            }
            Err((path, ms)) => ms.into_iter().for_each(|message| {
                problems.push(GridProblem::CasesFile {
                    path: path.clone(),
                    message,
                })
            }),
        }
    }
    out
}

/// The case count before any value is generated, when it is over
/// [`MAX_CASES`]: the product of the axes' and the design's sizes, plus the
/// `[[case]]` tables.
fn too_many(grid: &GridFile) -> Option<f64> {
    let sizes = grid
        .axis
        .iter()
        .map(|a| super::design::count(&a.values).unwrap_or(0) as f64)
        .chain(grid.sampling.as_ref().map(|s| s.n.max(0) as f64));
    let total = sizes.product::<f64>() + grid.case.len() as f64;
    (total > MAX_CASES as f64).then_some(total)
}

/// One `[[axis]]`'s rows, or its problems.
fn axis_block(axis: &str, ax: &super::Axis, problems: &mut Problems) -> Option<Block> {
    let names: Vec<String> = match (&ax.parameter, &ax.parameters) {
        (Some(p), None) => vec![p.clone()],
        (None, Some(ps)) if !ps.is_empty() => ps.clone(),
        _ => {
            let axis = axis.to_string();
            problems.push(GridProblem::AxisWithoutParameter { axis });
            return None;
        }
    };
    let label = clip(&names.join(", "), MAX_LABEL);
    let single = (names.len() == 1 && ax.parameters.is_none()).then(|| names[0].as_str());
    let values = match super::design::axis_values(single, &ax.values) {
        Ok(v) => v,
        Err(message) => {
            let (axis, names) = (axis.to_string(), label);
            problems.push(GridProblem::AxisValues {
                axis,
                names,
                message,
            });
            return None;
        }
    };
    if values.is_empty() {
        let (axis, names) = (axis.to_string(), label);
        problems.push(GridProblem::AxisWithoutValues { axis, names });
        return None;
    }
    let mut rows = Vec::with_capacity(values.len());
    for (i, v) in values.into_iter().enumerate() {
        if names.len() == 1 {
            rows.push(vec![v]);
            continue;
        }
        match v {
            Value::Array(row) if row.len() == names.len() => rows.push(row),
            _ => problems.push(GridProblem::AxisRow {
                axis: axis.to_string(),
                value: i + 1,
                width: names.len(),
            }),
        }
    }
    Some(Block { names, rows })
}

impl Axes {
    /// Adds an axis (`label` names it in problems); a parameter may be on
    /// one axis only.
    fn add_axis(&mut self, label: &str, block: Block, problems: &mut Problems) {
        for n in &block.names {
            if self.param_names.contains(n) {
                let (axis, name) = (label.to_string(), clip(n, 100));
                problems.push(GridProblem::AxisTwice { axis, name });
            }
            self.param_names.push(n.clone());
        }
        self.entries.push(block);
        self.labels.push(label.to_string());
    }

    /// Adds a block of explicit cases, named `label` in problems.
    fn add_explicit(&mut self, label: String, block: Block) {
        for n in &block.names {
            if !self.param_names.contains(n) {
                self.param_names.push(n.clone());
            }
        }
        self.explicit.push(block);
        self.explicit_labels.push(label);
    }
}

/// The rules that need no case: the name, every parameter name (applied
/// alone to the base), the stability settings, `flush_rows`.
fn checks<'a>(grid: &'a GridFile, base: &Base, axes: &'a Axes, problems: &mut Problems) {
    if !valid_name(&grid.grid.name) {
        let given = format!("\"{}\"", clip(&grid.grid.name, 60).escape_debug());
        problems.push(GridProblem::Name { given });
    }
    let overrides = grid
        .overrides
        .iter()
        .map(|(n, v)| ("overrides".into(), n, v));
    let first_rows = |blocks: &'a [Block], labels: &'a [String]| {
        blocks
            .iter()
            .zip(labels)
            .filter(|(b, _)| !b.rows.is_empty())
            .flat_map(|(b, label)| b.pairs(0).map(move |(n, v)| (label.clone(), n, v)))
    };
    let axis_names = first_rows(&axes.entries, &axes.labels);
    let case_names = first_rows(&axes.explicit, &axes.explicit_labels);
    for (label, name, value) in overrides.chain(axis_names).chain(case_names) {
        if let Some(p) = check_parameter(&base.tree, label, name, value) {
            problems.push(p);
        }
    }
    if let Some(st) = &grid.stability {
        check_stability(st, axes, problems);
    }
    if grid.grid.flush_rows == 0 {
        problems.push(GridProblem::FlushRows);
    }
}

/// The `[stability]` settings, and the rules of stability grids.
fn check_stability(st: &StabilitySection, axes: &Axes, problems: &mut Problems) {
    let mut rule = |m: &str| problems.push(GridProblem::Stability(m.to_string()));
    if !(st.epsilon > 0.0 && st.epsilon < 0.5) {
        rule("stability.epsilon: must be in (0, 0.5)");
    }
    if !(st.rel_width > 0.0 && st.rel_width < 1.0) {
        rule("stability.rel_width: must be in (0, 1)");
    }
    if !(st.max_verify_steps >= 1.0) {
        rule("stability.max_verify_steps: must be ≥ 1");
    }
    if st.max_runs < 2 {
        rule("stability.max_runs: must be ≥ 2");
    }
    if let Some(p) = &st.paper {
        if p != "table3" {
            let p = clip(p, 60);
            rule(&format!(
                "stability.paper: unknown table `{p}` (known: \"table3\")"
            ));
        }
    }
    let names = &axes.param_names;
    if names
        .iter()
        .any(|n| n == "time_step" || n == "simulation.time_step")
    {
        rule("a stability grid searches the time step: it cannot be an axis");
    }
}

/// Whether parameter `name = value` addresses the scenario (applied alone
/// to the base).
fn check_parameter(base: &Value, label: String, name: &str, value: &Value) -> Option<GridProblem> {
    let name_c = clip(name, 100);
    let mut probe = base.clone();
    match params::apply(&mut probe, name, value) {
        Err(ParamError::Unknown(_)) => Some(GridProblem::UnknownParameter {
            label,
            name: name_c,
            detail: None,
        }),
        Err(ParamError::BadValue(message)) => Some(GridProblem::BadValue { label, message }),
        Ok(()) => match probe.try_into::<Scenario>() {
            Err(e) if e.to_string().contains("unknown field") => {
                Some(GridProblem::UnknownParameter {
                    label,
                    name: name_c,
                    detail: Some(one_line(&e.to_string())),
                })
            }
            _ => None,
        },
    }
}

/// The cases and what they tell about the grid.
pub(super) struct Expanded {
    param_names: Vec<String>,
    overrides: Vec<(String, Value)>,
    assignments: Assignments,
    cases: Vec<Case>,
    /// Every output signal of the cases (name, unit), in first-seen order.
    signals: Vec<(String, &'static str)>,
    /// The number of links of the first valid case.
    first_links: Option<usize>,
    /// The first case without `grid.compare`'s signal.
    no_compare: Option<usize>,
}

/// Resolves, validates and builds every case: the product of the axes
/// (first axis slowest, none when there are only explicit cases), then the
/// explicit cases; refuses the grid if any case is invalid, if two cases
/// are the same scenario, or if there is none.
fn expand(grid: &GridFile, base: &Base, axes: Axes, file: &str) -> Result<Expanded, Problems> {
    let explicit = axes.explicit.iter().map(|b| b.rows.len()).sum::<usize>();
    let product = if axes.entries.is_empty() && explicit > 0 {
        0.0
    } else {
        axes.entries
            .iter()
            .map(|e| e.rows.len() as f64)
            .product::<f64>()
    };
    let total = product + explicit as f64;
    if total > MAX_CASES as f64 {
        return Err(GridProblem::TooManyCases { total }.into());
    }
    let overrides: Vec<(String, Value)> = grid
        .overrides
        .iter()
        .map(|(k, v)| (k.clone(), v.clone()))
        .collect();
    let assignments = Assignments::new(axes.entries, axes.explicit);
    let mut e = Expanded {
        param_names: axes.param_names,
        overrides,
        cases: Vec::with_capacity(assignments.len()),
        assignments,
        signals: Vec::new(),
        first_links: None,
        no_compare: None,
    };
    let mut problems = Problems::default();
    for index in 0..e.assignments.len() {
        match case_model(grid, base, &e, index, file) {
            Err(p) => problems.push(p),
            Ok(model) => e.add(grid, index, &model),
        }
    }
    if !problems.is_empty() {
        return Err(problems);
    }
    if e.cases.is_empty() {
        return Err(GridProblem::NoCases.into());
    }
    distinct(&e.cases)?;
    Ok(e)
}

/// The model of case `index`, or why there is none.
fn case_model(
    grid: &GridFile,
    base: &Base,
    e: &Expanded,
    index: usize,
    file: &str,
) -> Result<Model, GridProblem> {
    let assignment = e.assignments.get(index);
    let label = clip(&describe(&assignment), MAX_LABEL);
    let case = |message| GridProblem::Case {
        index,
        label: label.clone(),
        message,
    };
    let sc = case_scenario(&base.tree, &e.overrides, &assignment).map_err(case)?;
    let origin = format!("{file} case {} ({label})", index + 1);
    let model = Model::build(&sc, &origin).map_err(GridProblem::CaseInvalid)?;
    if grid.stability.is_some() && model.n_red() > MAX_DENSE_COORDINATES {
        return Err(case(format!(
            "a stability cell is predicted by the dense eigenvalue method, for at most \
             {MAX_DENSE_COORDINATES} reduced coordinates; this case has {}",
            model.n_red()
        )));
    }
    Ok(model)
}

/// No two cases may be the same scenario (the same id).
fn distinct(cases: &[Case]) -> Result<(), GridProblem> {
    let mut seen = std::collections::HashMap::with_capacity(cases.len());
    for c in cases {
        if let Some(first) = seen.insert(c.id.as_str(), c.index) {
            let (second, id) = (c.index, c.id.clone());
            return Err(GridProblem::SameScenario { first, second, id });
        }
    }
    Ok(())
}

impl Expanded {
    /// Records valid case `index` and its model.
    fn add(&mut self, grid: &GridFile, index: usize, model: &Model) {
        let scenario_text = toml::to_string(&model.scenario).unwrap_or_default();
        let id = super::case_id(&scenario_text);
        self.first_links.get_or_insert(model.scenario.link.len());
        let signals = flexlink_solver::observe::signals(model);
        for s in &signals {
            if !self.signals.iter().any(|(n, _)| n == &s.name) {
                self.signals.push((s.name.clone(), s.unit));
            }
        }
        if let Some(c) = &grid.grid.compare {
            if !signals.iter().any(|s| &s.name == c) {
                self.no_compare.get_or_insert(index);
            }
        }
        self.cases.push(Case {
            index,
            id,
            cost: model.settings.n_steps as f64 * model.n_red() as f64,
        });
    }
}

/// The scenario of a case: the base, then the overrides, then the case's
/// parameters; or why they do not make one.
fn case_scenario(
    base: &Value,
    overrides: &[(String, Value)],
    assignment: &[(String, Value)],
) -> Result<Scenario, String> {
    let mut tree = base.clone();
    for (n, v) in overrides.iter().chain(assignment) {
        params::apply(&mut tree, n, v).map_err(|e| clip(&e.to_string(), MAX_LABEL))?;
    }
    tree.try_into()
        .map_err(|e: toml::de::Error| one_line(&e.to_string()))
}

/// The compared signal (`grid.compare`, default the first case's last
/// link's tip deflection), which every case must have.
fn compare(grid: &GridFile, e: &Expanded) -> Result<String, GridProblem> {
    let compare = match &grid.grid.compare {
        Some(c) => c.clone(),
        None => format!("link{}_tip_deflection", e.first_links.unwrap_or(1)),
    };
    let no_compare = e
        .no_compare
        .or_else(|| (!e.signals.iter().any(|(n, _)| n == &compare)).then_some(e.cases[0].index));
    match no_compare {
        Some(case) => Err(GridProblem::NoCompare {
            case,
            signal: clip(&compare, 100),
        }),
        None => Ok(compare),
    }
}

/// The reference case of every case (see [`Plan::reference_of`]): the cases
/// that `grid.reference` selects, keyed by their other parameters' values;
/// every case must find exactly one.
fn reference(grid: &GridFile, e: &Expanded) -> Result<Vec<u32>, GridProblem> {
    let Some(sel) = &grid.grid.reference else {
        return Ok(Vec::new());
    };
    let (cases, assignments) = (&e.cases, &e.assignments);
    let selected = |c: &Case| {
        sel.iter().all(|(k, v)| {
            assignments
                .value(c.index, k)
                .is_some_and(|pv| super::values_equal(pv, v))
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
            return Err(GridProblem::Reference(format!(
                "grid.reference selects two cases with the same other parameters (case {} is one)",
                c.index + 1
            )));
        }
    }
    if by_key.is_empty() {
        return Err(GridProblem::Reference(
            "grid.reference selects no case".into(),
        ));
    }
    cases
        .iter()
        .map(|c| {
            by_key.get(&key(c)).copied().ok_or_else(|| {
                GridProblem::Reference(format!(
                    "grid.reference: case {} has no reference case (none of the selected cases has its other parameters)",
                    c.index + 1
                ))
            })
        })
        .collect()
}

/// The grid's fingerprint: it covers the cases and the table layout
/// (parameter names and kinds), so parts of one folder always share a
/// schema: the FNV-1a of the case ids, then `|name:["kind", …]` per
/// parameter, then the stability settings, reference and compared signal,
/// fed piece by piece (the same hash as of the concatenated text, without
/// holding it: a grid's memory stays that of its cases).
fn fingerprint(grid: &GridFile, e: &Expanded, compare: &str) -> String {
    let mut fp = Fnv::new();
    for c in &e.cases {
        fp.write(c.id.as_bytes());
    }
    for n in &e.param_names {
        fp.write(format!("|{n}:[").as_bytes());
        let kinds = e
            .cases
            .iter()
            .filter_map(|c| e.assignments.value(c.index, n).map(Value::type_str));
        for (i, kind) in kinds.enumerate() {
            if i > 0 {
                fp.write(b", ");
            }
            fp.write(format!("{kind:?}").as_bytes());
        }
        fp.write(b"]");
    }
    fp.write(format!("{:?}{:?}{}", grid.stability, grid.grid.reference, compare).as_bytes());
    fp.hex()
}

/// A parser's message on one line, bounded in width.
fn one_line(s: &str) -> String {
    let joined = clip_message(s)
        .lines()
        .filter(|l| !l.trim().is_empty())
        .map(str::trim)
        .collect::<Vec<_>>()
        .join(" ");
    clip(&joined, 2 * MAX_LABEL)
}

/// A case's parameters for its messages (floats in Rust's shortest form,
/// `1e300` rather than 301 digits).
fn describe(assignment: &[(String, Value)]) -> String {
    assignment
        .iter()
        .map(|(k, v)| match v {
            Value::Float(x) => format!("{k} = {x:?}"),
            v => format!("{k} = {v}"),
        })
        .collect::<Vec<_>>()
        .join(", ")
}
