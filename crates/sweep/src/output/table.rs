//! Generic column tables for the grid outputs: a table is a list of
//! [`Column`] declarations (name, kind, unit, doc) and rows of [`Cell`]s;
//! [`write_part`] turns them into one Parquet part file, atomically;
//! [`part_files`] lists the parts of a folder (read back, for `--resume`,
//! by [`crate::exec::resume`]).

use super::atomic::write_batch;
use crate::error::SweepError;
use arrow_array::builder::{BooleanBuilder, Float64Builder, Int64Builder, StringBuilder};
use arrow_array::{ArrayRef, RecordBatch};
use arrow_schema::{DataType, Field, Schema};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Kind of a column.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// Float64.
    F64,
    /// Int64.
    I64,
    /// Utf8.
    Str,
    /// Boolean.
    Bool,
}

/// One column declaration.
#[derive(Clone, Debug, PartialEq)]
pub struct Column {
    /// Name.
    pub name: String,
    /// Arrow kind.
    pub kind: Kind,
    /// SI unit ("" when dimensionless or not a quantity).
    pub unit: &'static str,
    /// One-line meaning (written to the field metadata as `doc`).
    pub doc: &'static str,
}

impl Column {
    /// Declares a column.
    pub fn new(name: &str, kind: Kind, unit: &'static str, doc: &'static str) -> Column {
        Column {
            name: name.to_string(),
            kind,
            unit,
            doc,
        }
    }
}

/// The columns as a Markdown table (column, type, unit, meaning): the
/// column tables of docs/results.md are this, checked by a test.
pub fn markdown(columns: &[Column]) -> String {
    let mut s = String::from("| column | type | unit | meaning |\n|---|---|---|---|\n");
    for c in columns {
        let kind = match c.kind {
            Kind::F64 => "float64",
            Kind::I64 => "int64",
            Kind::Str => "string",
            Kind::Bool => "bool",
        };
        let unit = if c.unit.is_empty() {
            String::new()
        } else {
            format!("`{}`", c.unit)
        };
        s.push_str(&format!(
            "| `{}` | {kind} | {unit} | {} |\n",
            c.name,
            c.doc.replace('|', "\\|")
        ));
    }
    s
}

/// A value in a row (all columns are nullable).
#[derive(Clone, Debug, PartialEq)]
pub enum Cell {
    /// Float.
    F64(Option<f64>),
    /// Integer.
    I64(Option<i64>),
    /// Text.
    Str(Option<String>),
    /// Boolean.
    Bool(Option<bool>),
}

/// Arrow schema of a column list.
pub fn schema(columns: &[Column]) -> Schema {
    Schema::new(
        columns
            .iter()
            .map(|c| {
                let dt = match c.kind {
                    Kind::F64 => DataType::Float64,
                    Kind::I64 => DataType::Int64,
                    Kind::Str => DataType::Utf8,
                    Kind::Bool => DataType::Boolean,
                };
                Field::new(&c.name, dt, true).with_metadata(HashMap::from([
                    ("unit".to_string(), c.unit.to_string()),
                    ("doc".to_string(), c.doc.to_string()),
                ]))
            })
            .collect::<Vec<_>>(),
    )
}

fn arrays(columns: &[Column], rows: &[Vec<Cell>]) -> Result<Vec<ArrayRef>, String> {
    let mut out: Vec<ArrayRef> = Vec::with_capacity(columns.len());
    for (ci, c) in columns.iter().enumerate() {
        let bad = |r: usize| format!("row {r}: column {} has a value of the wrong kind", c.name);
        let arr: ArrayRef = match c.kind {
            Kind::F64 => {
                let mut b = Float64Builder::with_capacity(rows.len());
                for (r, row) in rows.iter().enumerate() {
                    match &row[ci] {
                        Cell::F64(v) => b.append_option(*v),
                        _ => return Err(bad(r)),
                    }
                }
                Arc::new(b.finish())
            }
            Kind::I64 => {
                let mut b = Int64Builder::with_capacity(rows.len());
                for (r, row) in rows.iter().enumerate() {
                    match &row[ci] {
                        Cell::I64(v) => b.append_option(*v),
                        _ => return Err(bad(r)),
                    }
                }
                Arc::new(b.finish())
            }
            Kind::Str => {
                let mut b = StringBuilder::new();
                for (r, row) in rows.iter().enumerate() {
                    match &row[ci] {
                        Cell::Str(v) => b.append_option(v.as_deref()),
                        _ => return Err(bad(r)),
                    }
                }
                Arc::new(b.finish())
            }
            Kind::Bool => {
                let mut b = BooleanBuilder::with_capacity(rows.len());
                for (r, row) in rows.iter().enumerate() {
                    match &row[ci] {
                        Cell::Bool(v) => b.append_option(*v),
                        _ => return Err(bad(r)),
                    }
                }
                Arc::new(b.finish())
            }
        };
        out.push(arr);
    }
    Ok(out)
}

/// Rows per row group of a part. With history parts sorted by case id, a
/// reader filtering one `case_id` skips every row group whose min/max
/// statistics exclude it (`benches/readers.sh` measures this).
pub const PART_ROW_GROUP_ROWS: usize = 8_192;

/// Writes `rows` as the Parquet file `path`, atomically, with key-value
/// `metadata`, in row groups of [`PART_ROW_GROUP_ROWS`].
pub fn write_part(
    path: &Path,
    columns: &[Column],
    rows: &[Vec<Cell>],
    metadata: &[(String, String)],
) -> Result<(), SweepError> {
    let err = |m: String| SweepError::Write {
        path: path.display().to_string(),
        message: m,
    };
    let schema = Arc::new(schema(columns));
    let batch = RecordBatch::try_new(schema.clone(), arrays(columns, rows).map_err(err)?)
        .map_err(|e| err(e.to_string()))?;
    write_batch(path, &batch, metadata, PART_ROW_GROUP_ROWS)
}

/// The `*.parquet` files (not hidden) directly in `dir`, sorted
/// ([`flexlink_results::layout::part_files`]).
pub fn part_files(dir: &Path) -> Result<Vec<PathBuf>, SweepError> {
    Ok(flexlink_results::layout::part_files(dir)?)
}
