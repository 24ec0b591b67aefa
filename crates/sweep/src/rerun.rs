//! `sweep rerun DIR CASE_ID`: runs one row of a results folder again from
//! what the folder itself holds (the grid text and the base scenario's
//! text in every part's metadata, no other file) and compares the new row
//! with the stored one, column by column, bit for bit (the wall time
//! aside).

use crate::error::SweepError;
use crate::exec::rows::{full_row, main_columns};
use crate::grid::Plan;
use crate::output::layout::Table;
use crate::output::table::{part_files, Cell, Column};
use crate::runner;
use arrow_array::{Array, BooleanArray, Float64Array, Int64Array, StringArray};
use flexlink_solver::Cancel;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// What a rerun found.
#[derive(Debug)]
pub struct Rerun {
    /// The part that holds the stored row.
    pub part: PathBuf,
    /// Columns compared.
    pub compared: usize,
    /// Columns that differ: (name, stored, new).
    pub differences: Vec<(String, String, String)>,
    /// Stored and new wall time of the case (s), when the table has one.
    pub wall_times: Option<(f64, f64)>,
}

fn bad(dir: &Path, m: String) -> SweepError {
    SweepError::Resume {
        path: dir.display().to_string(),
        message: m,
    }
}

/// The stored row of `case_id` in `dir` (column name → cell) and its
/// part's metadata.
type Stored = (PathBuf, HashMap<String, Cell>, HashMap<String, String>);

fn find_row(dir: &Path, case_id: &str) -> Result<Stored, SweepError> {
    crate::output::layout::refuse_old_layout(dir)?;
    let mut parts = part_files(&Table::Cases.dir(dir))?;
    parts.extend(part_files(&Table::Stability.dir(dir))?);
    for p in parts {
        let f = std::fs::File::open(&p).map_err(|e| bad(&p, e.to_string()))?;
        let b = ParquetRecordBatchReaderBuilder::try_new(f).map_err(|e| bad(&p, e.to_string()))?;
        let meta = crate::output::integrity::key_values(&b);
        for batch in b.build().map_err(|e| bad(&p, e.to_string()))? {
            let batch = batch.map_err(|e| bad(&p, e.to_string()))?;
            let Some(ids) = batch
                .column_by_name("case_id")
                .and_then(|c| c.as_any().downcast_ref::<StringArray>())
            else {
                continue;
            };
            let Some(i) = (0..ids.len()).find(|&i| ids.value(i) == case_id) else {
                continue;
            };
            let schema = batch.schema();
            let row = schema
                .fields()
                .iter()
                .zip(batch.columns())
                .map(|(f, c)| (f.name().clone(), cell_at(c.as_ref(), i)))
                .collect();
            return Ok((p, row, meta));
        }
    }
    Err(bad(dir, format!("no row has case id {case_id}")))
}

fn cell_at(col: &dyn Array, i: usize) -> Cell {
    let a = col.as_any();
    let null = col.is_null(i);
    if let Some(a) = a.downcast_ref::<Float64Array>() {
        Cell::F64((!null).then(|| a.value(i)))
    } else if let Some(a) = a.downcast_ref::<Int64Array>() {
        Cell::I64((!null).then(|| a.value(i)))
    } else if let Some(a) = a.downcast_ref::<BooleanArray>() {
        Cell::Bool((!null).then(|| a.value(i)))
    } else if let Some(a) = a.downcast_ref::<StringArray>() {
        Cell::Str((!null).then(|| a.value(i).to_string()))
    } else {
        Cell::Str(None)
    }
}

/// The grid of a part's metadata, with its base scenario inline (so that
/// no file outside the folder is read).
pub fn plan_of(dir: &Path, meta: &HashMap<String, String>) -> Result<Plan, SweepError> {
    let get = |k: &str| {
        meta.get(k).ok_or_else(|| {
            bad(
                dir,
                format!("its parts lack {k}: written by an older flexlink"),
            )
        })
    };
    let mut grid: toml::Table = toml::from_str(get("flexlink.grid")?)
        .map_err(|e| bad(dir, format!("flexlink.grid: {e}")))?;
    let base: toml::Table = toml::from_str(get("flexlink.base_scenario")?)
        .map_err(|e| bad(dir, format!("flexlink.base_scenario: {e}")))?;
    if let Some(g) = grid.get_mut("grid").and_then(|g| g.as_table_mut()) {
        g.remove("base");
    }
    grid.insert("scenario".into(), toml::Value::Table(base));
    // the folder's copy of the cases file, read relative to the folder
    if let (Some(kept), Some(c)) = (
        meta.get("flexlink.cases_file"),
        grid.get_mut("cases").and_then(|c| c.as_table_mut()),
    ) {
        c.insert("file".into(), toml::Value::String(kept.clone()));
    }
    let text = toml::to_string(&grid).map_err(|e| bad(dir, e.to_string()))?;
    let file = format!("{} (from {})", get("flexlink.grid_path")?, dir.display());
    let plan = Plan::from_str(&text, &file, dir)?;
    let stored = get("flexlink.grid_hash")?;
    if &plan.hash != stored {
        return Err(bad(
            dir,
            format!(
                "the grid rebuilt from its metadata has hash {} and the folder's is {stored}: \
                 written by another model version or flexlink",
                plan.hash
            ),
        ));
    }
    Ok(plan)
}

/// Runs `case_id` of `dir` again and compares.
pub fn rerun(dir: &Path, case_id: &str) -> Result<Rerun, SweepError> {
    let (part, stored, meta) = find_row(dir, case_id)?;
    let plan = plan_of(dir, &meta)?;
    let case = plan.cases.iter().find(|c| c.id == case_id).ok_or_else(|| {
        bad(
            dir,
            format!("case {case_id} is not a case of the grid its part names"),
        )
    })?;
    let cols = main_columns(&plan);
    let new = new_row(&plan, &cols, case);
    let mut r = Rerun {
        part,
        compared: 0,
        differences: Vec::new(),
        wall_times: None,
    };
    for (c, cell) in cols.iter().zip(new) {
        let old = stored.get(&c.name).cloned().unwrap_or(Cell::Str(None));
        if c.name == "wall_time" {
            if let (Cell::F64(Some(a)), Cell::F64(Some(b))) = (&old, &cell) {
                r.wall_times = Some((*a, *b));
            }
            continue;
        }
        r.compared += 1;
        if !same(&old, &cell) {
            r.differences
                .push((c.name.clone(), show(&old), show(&cell)));
        }
    }
    Ok(r)
}

/// The row `sweep run` writes for `case`, computed here alone (with its
/// reference case's signal when the grid has one).
fn new_row(plan: &Plan, cols: &[Column], case: &crate::grid::Case) -> Vec<Cell> {
    let resolved = plan.resolve(case);
    let never = Cancel::never();
    let metrics = match &plan.grid.stability {
        Some(st) => runner::run_stability(&resolved, st, &never).map(|(m, _)| m),
        None => {
            let reference = plan.reference_of.get(case.index).and_then(|&r| {
                let model = &plan.resolve(&plan.cases[r as usize]).model;
                let (_, h) = flexlink_solver::simulate(model);
                runner::Reference::from_history(&h, &plan.compare)
            });
            let hist_cols = runner::history_columns(plan);
            runner::run_case(
                &resolved,
                &plan.compare,
                reference.as_ref(),
                false,
                &hist_cols,
                &never,
            )
            .map(|(m, _, _)| m)
        }
    };
    let metrics = metrics.unwrap_or_default();
    full_row(plan, cols, case, Some(&resolved.scenario), metrics)
}

/// Bit-for-bit equality (NaN equal to NaN of the same bits).
fn same(a: &Cell, b: &Cell) -> bool {
    match (a, b) {
        (Cell::F64(x), Cell::F64(y)) => x.map(f64::to_bits) == y.map(f64::to_bits),
        _ => a == b,
    }
}

fn show(c: &Cell) -> String {
    match c {
        Cell::F64(Some(x)) => format!("{x:e}"),
        Cell::I64(Some(x)) => x.to_string(),
        Cell::Str(Some(s)) => s.clone(),
        Cell::Bool(Some(b)) => b.to_string(),
        _ => "null".into(),
    }
}
