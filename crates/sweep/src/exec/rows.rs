//! The rows of the main table: its columns for a plan (id, index, grid
//! parameters, resolved scenario fields, then the runner's columns) and the
//! full row of a case.

use crate::grid::{params, Plan};
use crate::output::table::{Cell, Column, Kind};
use crate::runner;

/// Columns of the main table of `plan`.
pub fn main_columns(plan: &Plan) -> Vec<Column> {
    let mut cols = vec![
        Column::new(
            "case_id",
            Kind::Str,
            "",
            "stable case id: FNV-1a of the model version and the resolved scenario",
        ),
        Column::new(
            "case_index",
            Kind::I64,
            "1",
            "position of the case in the grid, from 0",
        ),
    ];
    let computed: Vec<String> = if plan.is_stability() {
        runner::stability_columns()
            .into_iter()
            .map(|c| c.name)
            .collect()
    } else {
        Vec::new()
    };
    for name in plan.param_names.iter().filter(|n| !computed.contains(n)) {
        // the declared type, whatever the literals (`[1, 2]` and `[1.0, 2.5]`
        // both give Float64 for a float parameter)
        let (kind, unit) = match params::declaration(name) {
            Some(d) => (declared_kind(d.kind), unit_of(&d)),
            None => (
                runner::value_kind(plan.cases.iter().filter_map(|c| plan.param(c, name))),
                "",
            ),
        };
        cols.push(Column::new(
            &param_column(name),
            kind,
            unit,
            "grid parameter",
        ));
    }
    let mut resolved: Vec<(String, Kind)> = Vec::new();
    // the resolved scenarios' scalar leaves: names in first-seen order, each
    // with the kind that holds all its values (one case at a time)
    for case in &plan.cases {
        for (n, v) in runner::flatten(&plan.scenario(case)) {
            if cols.iter().any(|c| c.name == n) {
                continue;
            }
            let k = runner::value_kind(std::iter::once(&v));
            match resolved.iter_mut().find(|(r, _)| r == &n) {
                Some((_, kind)) => *kind = runner::combine_kinds([*kind, k].into_iter()),
                None => resolved.push((n, k)),
            }
        }
    }
    if plan.is_stability() {
        // a resolved field named like a computed column (none today) is
        // left to the computed one
        resolved.retain(|(n, _)| !computed.contains(n));
    }
    for (n, k) in resolved {
        let unit = resolved_declaration(&n).map_or("", |d| unit_of(&d));
        cols.push(Column::new(
            &n,
            k,
            unit,
            "resolved scenario field (SI units, see the scenario format)",
        ));
    }
    if plan.is_stability() {
        cols.extend(runner::stability_columns());
    } else {
        // the differences from the reference have the compared signal's unit
        let unit = plan
            .signals
            .iter()
            .find(|(n, _)| *n == plan.compare)
            .map_or("", |s| s.1);
        cols.extend(runner::metric_columns().into_iter().map(|mut c| {
            if c.name.starts_with("reference_diff_") {
                c.unit = unit;
            }
            c
        }));
    }
    cols
}

/// The column kind of a declared parameter type.
fn declared_kind(k: params::Kind) -> Kind {
    match k {
        params::Kind::Float => Kind::F64,
        params::Kind::Integer => Kind::I64,
        params::Kind::Text => Kind::Str,
        params::Kind::Bool => Kind::Bool,
    }
}

/// A declaration's unit as a column unit: `1` for a dimensionless number,
/// none for text and booleans.
fn unit_of(d: &params::ParamDecl) -> &'static str {
    match (d.kind, d.unit) {
        (params::Kind::Text | params::Kind::Bool, _) => "",
        (_, "-") => "1",
        (_, unit) => unit,
    }
}

/// The declaration of the scenario field behind resolved column `column`
/// (`link2_ea` ← `linkK.ea`, `simulation_time_step` ← `simulation.time_step`).
fn resolved_declaration(column: &str) -> Option<params::ParamDecl> {
    params::declarations().iter().copied().find(|d| {
        let pattern = param_column(d.name);
        match pattern.split_once('K') {
            Some((stem, rest)) if d.name.contains("K.") => column
                .strip_prefix(stem)
                .and_then(|c| c.strip_suffix(rest))
                .is_some_and(|k| !k.is_empty() && k.bytes().all(|b| b.is_ascii_digit())),
            _ => d.name.contains('.') && pattern == column,
        }
    })
}

/// The column of grid parameter `name`: a snake_case identifier, with the
/// dots of a dotted name as underscores (`load1.fy` → `load1_fy`, the name
/// of the resolved field it sets, which it then replaces), so that every
/// reader (duckdb, SQL) takes it unquoted.
pub fn param_column(name: &str) -> String {
    name.replace('.', "_")
}

/// Names of the runner's columns (a grid parameter named like one of them
/// appears once, as the computed column).
fn runner_column_names(plan: &Plan) -> Vec<String> {
    if plan.is_stability() {
        runner::stability_columns()
            .into_iter()
            .map(|c| c.name)
            .collect()
    } else {
        runner::metric_columns()
            .into_iter()
            .map(|c| c.name)
            .collect()
    }
}

/// The full row of a case: id, index, parameters, resolved fields (null where
/// this case lacks one), then the runner's cells.
///
/// `scenario` is the case's resolved scenario when the caller has it (the
/// worker that ran the case), so that it is not resolved again.
pub fn full_row(
    plan: &Plan,
    cols: &[Column],
    case: &crate::grid::Case,
    scenario: Option<&flexlink_solver::Scenario>,
    metrics: Vec<Cell>,
) -> Vec<Cell> {
    let mut row = vec![
        Cell::Str(Some(case.id.clone())),
        Cell::I64(Some(case.index as i64)),
    ];
    let flat = match scenario {
        Some(sc) => runner::flatten(sc),
        None => runner::flatten(&plan.scenario(case)),
    };
    let lead = cols.len() - runner_column_names(plan).len();
    for c in &cols[2..lead] {
        if let Some(p) = plan.param_names.iter().find(|p| param_column(p) == c.name) {
            row.push(runner::cell(c.kind, plan.param(case, p)));
        } else {
            row.push(runner::cell(
                c.kind,
                flat.iter().find(|(n, _)| n == &c.name).map(|p| &p.1),
            ));
        }
    }
    row.extend(metrics);
    row
}

/// The runner cells of a case that panicked: `failed` with the message (in
/// a stability table, null but for the `note`, which says so).
pub fn failed_cells(plan: &Plan, msg: &str) -> Vec<Cell> {
    if plan.is_stability() {
        return runner::stability_columns()
            .iter()
            .map(|c| match c.name.as_str() {
                "note" => Cell::Str(Some(format!("failed: {msg}"))),
                _ => runner::cell(c.kind, None),
            })
            .collect();
    }
    runner::metric_columns()
        .iter()
        .map(|c| match c.name.as_str() {
            "outcome" => Cell::Str(Some("failed".into())),
            "message" => Cell::Str(Some(msg.to_string())),
            _ => runner::cell(c.kind, None),
        })
        .collect()
}
