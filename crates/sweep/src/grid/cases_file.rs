//! `[cases] file = "points.csv"` (or `.parquet`): explicit cases from a
//! table, one case per row, one parameter per column, each cell typed by
//! its parameter's declaration ([`super::params::declarations`]), not by
//! how it is written.
//!
//! * CSV: UTF-8, a header row of parameter names, comma-separated, fields
//!   may be quoted (`"a, b"`) and are trimmed; every row has every column
//!   and no cell is empty. A float cell is a finite number (`1e-3`, `2`),
//!   an integer cell a whole number written as one (`4`, not `4.0`), a text
//!   cell its text, a bool cell `true` or `false`.
//! * Parquet: one column per parameter, no nulls; float parameters take
//!   float or integer columns, integer parameters integer columns, text
//!   parameters string columns, bool parameters boolean columns.
//!
//! The file is read as scenarios are (at most 4 MiB,
//! [`flexlink_solver::scenario::MAX_INPUT_BYTES`]), holds at most
//! [`super::MAX_CASES`] rows, and a Parquet file at most
//! [`MAX_PARQUET_DATA`] bytes of uncompressed data.

use super::assign::Block;
use super::params::{self, Kind};
use super::MAX_CASES;
use arrow_array::cast::AsArray;
use arrow_array::types::{
    Float32Type, Float64Type, Int16Type, Int32Type, Int64Type, Int8Type, UInt16Type, UInt32Type,
    UInt64Type, UInt8Type,
};
use arrow_array::{Array, RecordBatch};
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use serde::Deserialize;
use std::path::Path;
use toml::Value;

/// Largest uncompressed data of a Parquet cases file (bytes, from its
/// metadata), so that 4 MiB of compressed input cannot expand without bound.
pub const MAX_PARQUET_DATA: i64 = 64 << 20;
/// Most problems reported for one cases file (each bad cell is one).
const MAX_CELL_PROBLEMS: usize = 16;

/// `[cases]`.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CasesSection {
    /// The table of cases, relative to the grid file: `.csv` or `.parquet`.
    pub file: String,
}

/// A cases file as read: what a results folder keeps of it
/// (`DIR/inputs/cases.<ext>`), so that `sweep rerun` needs nothing else.
#[derive(Debug, Clone, PartialEq)]
pub struct CasesInput {
    /// `csv` or `parquet`.
    pub ext: &'static str,
    /// The file's bytes (at most [`flexlink_solver::scenario::MAX_INPUT_BYTES`]).
    pub bytes: Vec<u8>,
}

impl CasesInput {
    /// Its path in a results folder, relative to the folder.
    pub fn stored_name(&self) -> String {
        format!("inputs/cases.{}", self.ext)
    }
}

/// Reads the cases file `section.file` (relative to `dir`): one block of
/// rows in column order and the file as read; or its problems, each a
/// message (the caller prefixes the file's path).
pub(super) fn read(
    section: &CasesSection,
    dir: &Path,
) -> Result<(Block, CasesInput), (String, Vec<String>)> {
    let path = dir.join(&section.file);
    let shown = path.display().to_string();
    let fail = |m: String| (shown.clone(), vec![m]);
    let lower = section.file.to_ascii_lowercase();
    let parquet = lower.ends_with(".parquet");
    if !parquet && !lower.ends_with(".csv") {
        return Err(fail("must end in .csv or .parquet".into()));
    }
    let bytes = flexlink_solver::scenario::read_input_bytes(&path).map_err(|e| {
        fail(match e {
            flexlink_solver::error::InputError::Io(m) => format!("cannot read: {m}"),
            other => format!("refused: {other}"),
        })
    })?;
    let input = CasesInput {
        ext: if parquet { "parquet" } else { "csv" },
        bytes: bytes.clone(),
    };
    let block = if parquet {
        read_parquet(bytes)
    } else {
        read_csv(&bytes)
    };
    let block = block.map_err(|ps| (shown.clone(), ps))?;
    if block.rows.is_empty() {
        return Err(fail(
            "has no rows: give one case per row below the header".into(),
        ));
    }
    Ok((block, input))
}

/// The kind of each column, or why a column name is refused.
fn kinds(names: &[String]) -> Result<Vec<Kind>, Vec<String>> {
    let mut problems = Vec::new();
    let mut kinds = Vec::new();
    if names.is_empty() {
        problems.push("is empty: the first row must name the parameters".to_string());
    }
    for (i, n) in names.iter().enumerate() {
        let shown = flexlink_solver::error::clip(n, 100);
        if names[..i].contains(n) {
            problems.push(format!("column {} `{shown}`: appears twice", i + 1));
        }
        match params::declaration(n) {
            Some(d) => kinds.push(d.kind),
            None => problems.push(format!(
                "column {} `{shown}`: unknown parameter (the header names grid parameters: \
                 see `sweep params`)",
                i + 1
            )),
        }
    }
    if problems.is_empty() {
        Ok(kinds)
    } else {
        Err(problems)
    }
}

/// The CSV's header and rows.
fn read_csv(bytes: &[u8]) -> Result<Block, Vec<String>> {
    let text = std::str::from_utf8(bytes).map_err(|e| {
        vec![format!(
            "not UTF-8 text (invalid byte at offset {}); a CSV cases file must be UTF-8",
            e.valid_up_to()
        )]
    })?;
    let mut rdr = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    let names: Vec<String> = match rdr.headers() {
        Ok(h) => h.iter().map(str::to_string).collect(),
        Err(e) => return Err(vec![csv_error(&e)]),
    };
    let names: Vec<String> = if names.len() == 1 && names[0].is_empty() {
        Vec::new()
    } else {
        names
    };
    let kinds = kinds(&names)?;
    let mut rows = Vec::new();
    let mut problems = Vec::new();
    for record in rdr.records() {
        let record = match record {
            Ok(r) => r,
            Err(e) => {
                problems.push(csv_error(&e));
                break;
            }
        };
        let line = record.position().map_or(0, |p| p.line());
        if rows.len() == MAX_CASES {
            return Err(vec![format!(
                "line {line}: more than {MAX_CASES} rows (at most {MAX_CASES} cases)"
            )]);
        }
        let mut row = Vec::with_capacity(names.len());
        for ((cell, name), &kind) in record.iter().zip(&names).zip(&kinds) {
            match csv_cell(cell, kind) {
                Ok(v) => row.push(v),
                Err(m) if problems.len() < MAX_CELL_PROBLEMS => {
                    let name = flexlink_solver::error::clip(name, 100);
                    problems.push(format!("line {line}, column `{name}`: {m}"));
                }
                Err(_) => {}
            }
        }
        rows.push(row);
    }
    if problems.is_empty() {
        Ok(Block { names, rows })
    } else {
        Err(problems)
    }
}

/// A CSV reading error (a row of the wrong width, a bad quote), by line.
fn csv_error(e: &csv::Error) -> String {
    let line = e.position().map_or(0, |p| p.line());
    match e.kind() {
        csv::ErrorKind::UnequalLengths {
            expected_len, len, ..
        } => format!(
            "line {line}: {len} value{} but the header has {expected_len} columns \
             (every row gives every column a value)",
            if *len == 1 { "" } else { "s" }
        ),
        _ => format!(
            "line {line}: {}",
            flexlink_solver::error::clip(&e.to_string(), 200)
        ),
    }
}

/// One CSV cell as a value of `kind`.
fn csv_cell(cell: &str, kind: Kind) -> Result<Value, String> {
    let got = || {
        format!(
            "(got \"{}\")",
            flexlink_solver::error::clip(cell, 60).escape_debug()
        )
    };
    if cell.is_empty() {
        return Err("empty cell (every case gives every column a value)".into());
    }
    match kind {
        Kind::Float => match cell.parse::<f64>() {
            Ok(x) if x.is_finite() => Ok(Value::Float(x)),
            _ => Err(format!(
                "must be a finite number, the parameter is a float {}",
                got()
            )),
        },
        Kind::Integer => cell.parse::<i64>().map(Value::Integer).map_err(|_| {
            format!(
                "must be a whole number such as 4, the parameter is an integer {}",
                got()
            )
        }),
        Kind::Text => Ok(Value::String(cell.to_string())),
        Kind::Bool => match cell {
            "true" => Ok(Value::Boolean(true)),
            "false" => Ok(Value::Boolean(false)),
            _ => Err(format!("must be true or false {}", got())),
        },
    }
}

/// The Parquet file's columns and rows.
fn read_parquet(bytes: Vec<u8>) -> Result<Block, Vec<String>> {
    let one = |m: String| vec![m];
    let builder = ParquetRecordBatchReaderBuilder::try_new(bytes::Bytes::from(bytes))
        .map_err(|e| one(format!("not a Parquet file: {}", short(&e.to_string()))))?;
    let meta = builder.metadata().file_metadata();
    let n_rows = meta.num_rows();
    if n_rows > MAX_CASES as i64 {
        return Err(one(format!(
            "has {n_rows} rows; at most {MAX_CASES} cases are allowed"
        )));
    }
    let data: i64 = builder
        .metadata()
        .row_groups()
        .iter()
        .map(|g| g.total_byte_size())
        .sum();
    if data > MAX_PARQUET_DATA {
        return Err(one(format!(
            "holds {data} bytes of uncompressed data; at most {MAX_PARQUET_DATA} are allowed"
        )));
    }
    let names: Vec<String> = builder
        .schema()
        .fields()
        .iter()
        .map(|f| f.name().clone())
        .collect();
    let kinds = kinds(&names)?;
    let reader = builder
        .build()
        .map_err(|e| one(format!("cannot read: {}", short(&e.to_string()))))?;
    let mut rows = Vec::with_capacity(n_rows.max(0) as usize);
    let mut problems = Vec::new();
    for batch in reader {
        let batch = batch.map_err(|e| one(format!("cannot read: {}", short(&e.to_string()))))?;
        batch_rows(&batch, &names, &kinds, &mut rows, &mut problems);
    }
    if problems.is_empty() {
        Ok(Block { names, rows })
    } else {
        Err(problems)
    }
}

/// Appends the rows of `batch`; a bad cell (the first per column) is a
/// problem.
fn batch_rows(
    batch: &RecordBatch,
    names: &[String],
    kinds: &[Kind],
    rows: &mut Vec<Vec<Value>>,
    problems: &mut Vec<String>,
) {
    let first = rows.len();
    rows.extend((0..batch.num_rows()).map(|_| Vec::with_capacity(names.len())));
    for ((col, name), &kind) in batch.columns().iter().zip(names).zip(kinds) {
        for i in 0..batch.num_rows() {
            match parquet_cell(col.as_ref(), i, kind) {
                Ok(v) => rows[first + i].push(v),
                Err(m) => {
                    if problems.len() < MAX_CELL_PROBLEMS {
                        let name = flexlink_solver::error::clip(name, 100);
                        problems.push(format!("row {}, column `{name}`: {m}", first + i + 1));
                    }
                    break;
                }
            }
        }
    }
}

/// Cell `i` of column `col` as a value of `kind`.
fn parquet_cell(col: &dyn Array, i: usize, kind: Kind) -> Result<Value, String> {
    if col.is_null(i) {
        return Err("null (every case gives every column a value)".into());
    }
    let wrong = || {
        format!(
            "a {} column, and the parameter is {} {} (write it as {})",
            col.data_type(),
            if kind == Kind::Integer { "an" } else { "a" },
            kind.name(),
            match kind {
                Kind::Float => "a float or integer column",
                Kind::Integer => "an integer column",
                Kind::Text => "a string column",
                Kind::Bool => "a boolean column",
            }
        )
    };
    match kind {
        Kind::Float => float_cell(col, i).ok_or_else(wrong).and_then(|x| {
            x.is_finite()
                .then_some(Value::Float(x))
                .ok_or_else(|| format!("must be a finite number (got {x})"))
        }),
        Kind::Integer => integer_cell(col, i)
            .ok_or_else(wrong)?
            .map(Value::Integer)
            .ok_or_else(|| "a whole number beyond ±9.2e18".to_string()),
        Kind::Text => col
            .as_string_opt::<i32>()
            .map(|a| a.value(i))
            .or_else(|| col.as_string_opt::<i64>().map(|a| a.value(i)))
            .map(|s| Value::String(s.to_string()))
            .ok_or_else(wrong),
        Kind::Bool => col
            .as_boolean_opt()
            .map(|a| Value::Boolean(a.value(i)))
            .ok_or_else(wrong),
    }
}

fn float_cell(col: &dyn Array, i: usize) -> Option<f64> {
    if let Some(a) = col.as_primitive_opt::<Float64Type>() {
        return Some(a.value(i));
    }
    if let Some(a) = col.as_primitive_opt::<Float32Type>() {
        return Some(a.value(i) as f64);
    }
    integer_cell(col, i).map(|v| v.map_or(f64::INFINITY, |v| v as f64))
}

/// An integer column's cell (`Some(None)` for a u64 beyond i64).
fn integer_cell(col: &dyn Array, i: usize) -> Option<Option<i64>> {
    macro_rules! try_type {
        ($($t:ty),*) => {
            $(if let Some(a) = col.as_primitive_opt::<$t>() {
                return Some(i64::try_from(a.value(i)).ok());
            })*
        };
    }
    try_type!(
        Int64Type, Int32Type, Int16Type, Int8Type, UInt32Type, UInt16Type, UInt8Type, UInt64Type
    );
    None
}

fn short(m: &str) -> String {
    flexlink_solver::error::clip(m, 200)
}
