//! The inputs of `sweep plot`, read into [`Run`]s: a grid results folder
//! (its cases table, `DIR/cases/*.parquet`, and its long-form histories,
//! `DIR/histories/*.parquet`; [`flexlink_results::layout`]) or a history file of `sweep simulate` (wide,
//! with the scenario text in `flexlink.scenario`). A stability folder is read
//! as [`Table`] rows for Table III.

use super::PlotError;
use arrow_array::cast::AsArray;
use arrow_array::types::{Float64Type, Int64Type};
use arrow_array::{Array, ArrayRef};
use arrow_schema::DataType;
use flexlink_results::layout::Table as Layout;
use flexlink_results::FolderError;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// One cell of a table (every column is nullable).
#[derive(Clone, Debug, PartialEq)]
pub enum Val {
    /// Float.
    Num(f64),
    /// Integer.
    Int(i64),
    /// Text.
    Text(String),
    /// Boolean.
    Bool(bool),
    /// Null, or a kind the plots do not read.
    Null,
}

impl Val {
    /// The value as a number (integers too).
    pub fn num(&self) -> Option<f64> {
        match self {
            Val::Num(x) => Some(*x),
            Val::Int(i) => Some(*i as f64),
            _ => None,
        }
    }
    /// The value as text.
    pub fn text(&self) -> Option<&str> {
        match self {
            Val::Text(s) => Some(s),
            _ => None,
        }
    }
    /// The value as a boolean.
    pub fn boolean(&self) -> Option<bool> {
        match self {
            Val::Bool(b) => Some(*b),
            _ => None,
        }
    }
    /// Text that two equal values share (integers and floats alike).
    pub fn key(&self) -> String {
        match self {
            Val::Num(x) => format!("{x:e}"),
            Val::Int(i) => format!("{:e}", *i as f64),
            Val::Text(s) => format!("{s:?}"),
            Val::Bool(b) => b.to_string(),
            Val::Null => "null".into(),
        }
    }
    /// The value as printed in a legend.
    pub fn show(&self) -> String {
        match self {
            Val::Num(x) => format!("{x}"),
            Val::Int(i) => i.to_string(),
            Val::Text(s) => s.clone(),
            Val::Bool(b) => b.to_string(),
            Val::Null => "null".into(),
        }
    }
}

/// A table read from one or more Parquet files: named columns of equal
/// length, the field `doc` metadata of each and the key-value metadata of
/// the first file.
#[derive(Debug, Default)]
pub struct Table {
    /// What was read (a file or a folder), for messages.
    pub origin: String,
    /// Column names in first-seen order.
    pub names: Vec<String>,
    /// Field metadata `doc` of each column ("" when absent).
    pub docs: BTreeMap<String, String>,
    /// Columns by name.
    pub columns: BTreeMap<String, Vec<Val>>,
    /// Rows.
    pub rows: usize,
    /// Key-value metadata of the first file.
    pub metadata: BTreeMap<String, String>,
}

impl Table {
    /// The column `name`, or an error naming it and the table.
    pub fn column(&self, name: &str, figure: &str) -> Result<&[Val], PlotError> {
        self.columns
            .get(name)
            .map(|v| v.as_slice())
            .ok_or_else(|| PlotError::MissingColumn {
                figure: figure.to_string(),
                column: name.to_string(),
                path: self.origin.clone(),
            })
    }

    /// Row `i` as column → value.
    pub fn row(&self, i: usize) -> BTreeMap<String, Val> {
        self.names
            .iter()
            .map(|n| (n.clone(), self.columns[n][i].clone()))
            .collect()
    }

    fn append(&mut self, path: &Path) -> Result<(), PlotError> {
        let bad = |m: String| PlotError::Unreadable {
            path: path.display().to_string(),
            message: m,
        };
        let f = std::fs::File::open(path).map_err(|e| bad(e.to_string()))?;
        let b = ParquetRecordBatchReaderBuilder::try_new(f)
            .map_err(|e| bad(format!("not a readable Parquet file: {e}")))?;
        if self.metadata.is_empty() {
            if let Some(kv) = b.metadata().file_metadata().key_value_metadata() {
                for k in kv {
                    self.metadata
                        .insert(k.key.clone(), k.value.clone().unwrap_or_default());
                }
            }
        }
        for field in b.schema().fields() {
            if !self.columns.contains_key(field.name()) {
                self.names.push(field.name().clone());
                self.docs.insert(
                    field.name().clone(),
                    field.metadata().get("doc").cloned().unwrap_or_default(),
                );
                self.columns
                    .insert(field.name().clone(), vec![Val::Null; self.rows]);
            }
        }
        for batch in b.build().map_err(|e| bad(e.to_string()))? {
            let batch = batch.map_err(|e| bad(e.to_string()))?;
            let n = batch.num_rows();
            for (field, col) in batch.schema().fields().iter().zip(batch.columns()) {
                let dst = self
                    .columns
                    .entry(field.name().clone())
                    .or_insert_with(|| vec![Val::Null; self.rows]);
                push_values(dst, col);
            }
            self.rows += n;
            for col in self.columns.values_mut() {
                col.resize(self.rows, Val::Null);
            }
        }
        Ok(())
    }
}

fn push_values(dst: &mut Vec<Val>, col: &ArrayRef) {
    let n = col.len();
    match col.data_type() {
        DataType::Float64 => {
            let a = col.as_primitive::<Float64Type>();
            dst.extend((0..n).map(|i| {
                if a.is_null(i) {
                    Val::Null
                } else {
                    Val::Num(a.value(i))
                }
            }));
        }
        DataType::Int64 => {
            let a = col.as_primitive::<Int64Type>();
            dst.extend((0..n).map(|i| {
                if a.is_null(i) {
                    Val::Null
                } else {
                    Val::Int(a.value(i))
                }
            }));
        }
        DataType::Utf8 => {
            let a = col.as_string::<i32>();
            dst.extend((0..n).map(|i| {
                if a.is_null(i) {
                    Val::Null
                } else {
                    Val::Text(a.value(i).to_string())
                }
            }));
        }
        DataType::Boolean => {
            let a = col.as_boolean();
            dst.extend((0..n).map(|i| {
                if a.is_null(i) {
                    Val::Null
                } else {
                    Val::Bool(a.value(i))
                }
            }));
        }
        _ => dst.extend(std::iter::repeat_n(Val::Null, n)),
    }
}

/// Reads and concatenates `files` (columns missing from a file are null).
pub fn read_table(origin: &Path, files: &[PathBuf]) -> Result<Table, PlotError> {
    let mut t = Table {
        origin: origin.display().to_string(),
        ..Default::default()
    };
    for f in files {
        t.append(f)?;
    }
    Ok(t)
}

/// A sampled history: times and named signals (all `Float64`).
#[derive(Clone, Debug, Default)]
pub struct History {
    /// Sample times (s).
    pub t: Vec<f64>,
    /// Signals by column name.
    pub signals: BTreeMap<String, Vec<f64>>,
}

/// Where a run came from.
#[derive(Clone, Debug)]
pub enum Source {
    /// A case of a grid results folder.
    Case {
        /// The results folder.
        dir: PathBuf,
        /// Its case id.
        case_id: String,
    },
    /// A history file of `sweep simulate`.
    File(PathBuf),
}

impl Source {
    /// Where its history signals are read from, for messages.
    pub fn history_origin(&self) -> String {
        match self {
            Source::Case { dir, case_id } => {
                format!("{} (case {case_id})", Layout::Histories.dir(dir).display())
            }
            Source::File(p) => p.display().to_string(),
        }
    }
    /// A short name (file stem or case id).
    pub fn short(&self) -> String {
        match self {
            Source::Case { case_id, .. } => case_id.clone(),
            Source::File(p) => p
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default(),
        }
    }
}

/// One simulated case: its parameters, its resolved scenario fields and
/// (when read) its history.
#[derive(Clone, Debug)]
pub struct Run {
    /// Origin.
    pub source: Source,
    /// The columns that identify it among its peers: the grid parameters
    /// (fields documented "grid parameter"), or, for a history file, the
    /// flattened scenario.
    pub params: BTreeMap<String, Val>,
    /// Resolved scenario fields flattened as in the cases table
    /// (`link1_rigid_left`, `simulation_time_step`, …).
    pub resolved: BTreeMap<String, Val>,
    /// Its sampled history (None until read).
    pub history: Option<History>,
    /// The cases table's other columns (outcome, wall_time,
    /// reference_diff_max, …); empty for a history file.
    pub metrics: BTreeMap<String, Val>,
}

impl Run {
    /// Resolved field `resolved`, else the first of the grid parameters
    /// `params` (non-null).
    pub fn field(&self, resolved: &str, params: &[&str]) -> Option<&Val> {
        self.resolved
            .get(resolved)
            .filter(|v| **v != Val::Null)
            .or_else(|| {
                params
                    .iter()
                    .find_map(|p| self.params.get(*p).filter(|v| **v != Val::Null))
            })
    }

    /// `"proposed"` or `"conventional"` (null or missing is proposed: the
    /// default is not serialised).
    pub fn formulation(&self) -> String {
        self.field("formulation", &["formulation"])
            .and_then(|v| v.text())
            .unwrap_or("proposed")
            .to_string()
    }

    /// Rigid zone of link 1 as a fraction of its length
    /// (`link1_rigid_left / link1_length`, else the `rigid_ratio` parameter).
    pub fn rigid_ratio(&self) -> Option<f64> {
        let a = self.resolved.get("link1_rigid_left").and_then(Val::num);
        let l = self.resolved.get("link1_length").and_then(Val::num);
        match (a, l) {
            (Some(a), Some(l)) if l > 0.0 => Some(a / l),
            (None, Some(_)) if self.is_file() => Some(0.0), // the default
            _ => self.params.get("rigid_ratio").and_then(Val::num),
        }
    }

    /// Elements of link 1.
    pub fn elements(&self) -> Option<i64> {
        self.field("link1_elements", &["elements_per_link", "elements"])
            .and_then(Val::num)
            .map(|x| x.round() as i64)
    }

    /// Rayleigh α of link 1 (1/s).
    pub fn alpha(&self) -> Option<f64> {
        self.field("link1_alpha", &["alpha"])
            .and_then(Val::num)
            .or(if self.is_file() { Some(0.0) } else { None })
    }

    fn is_file(&self) -> bool {
        matches!(self.source, Source::File(_))
    }

    /// Rayleigh β of link 1 (s).
    pub fn beta(&self) -> Option<f64> {
        self.field("link1_beta", &["beta"])
            .and_then(Val::num)
            .or(if self.is_file() { Some(0.0) } else { None })
    }

    /// The history, or an error saying it was not read.
    pub fn history(&self, figure: &str) -> Result<&History, PlotError> {
        self.history.as_ref().ok_or_else(|| PlotError::NoMatch {
            figure: figure.to_string(),
            message: format!(
                "needs the history of {}, which is not there (run the grid with histories = true)",
                self.source.history_origin()
            ),
        })
    }

    /// Signal `name` of its history (with the times), or an error naming the
    /// column and where it was looked for.
    pub fn signal(&self, name: &str, figure: &str) -> Result<(&[f64], &[f64]), PlotError> {
        let h = self.history(figure)?;
        if name == "t" {
            return Ok((&h.t, &h.t));
        }
        h.signals
            .get(name)
            .map(|v| (h.t.as_slice(), v.as_slice()))
            .ok_or_else(|| PlotError::MissingColumn {
                figure: figure.to_string(),
                column: name.to_string(),
                path: self.source.history_origin(),
            })
    }

    /// Key of its parameters, leaving out the columns `skip` selects.
    pub fn key(&self, skip: &dyn Fn(&str) -> bool) -> String {
        self.params
            .iter()
            .filter(|(k, _)| !skip(k))
            .map(|(k, v)| format!("{k}={};", v.key()))
            .collect()
    }
}

/// What the inputs hold.
#[derive(Debug, Default)]
pub struct Inputs {
    /// Simulated cases (grid folders and history files).
    pub runs: Vec<Run>,
    /// Stability tables (folders whose parts say `flexlink.table = stability`).
    pub stability: Vec<Table>,
}

/// Reads every input. `histories`: also read the histories of grid folders
/// (history files are always read whole).
pub fn read_inputs(inputs: &[PathBuf], histories: bool) -> Result<Inputs, PlotError> {
    if inputs.is_empty() {
        return Err(PlotError::NoInput);
    }
    let mut out = Inputs::default();
    for p in inputs {
        if p.is_dir() {
            read_folder(p, histories, &mut out)?;
        } else if p.is_file() {
            out.runs.push(read_history_file(p)?);
        } else {
            return Err(PlotError::NotFound {
                path: p.display().to_string(),
            });
        }
    }
    Ok(out)
}

/// The parts of `table` in results folder `dir`.
fn table_parts(dir: &Path, table: Layout) -> Result<Vec<PathBuf>, PlotError> {
    let sub = table.dir(dir);
    flexlink_results::layout::part_files(&sub).map_err(|e| PlotError::Unreadable {
        path: sub.display().to_string(),
        message: e.to_string(),
    })
}

fn read_folder(dir: &Path, histories: bool, out: &mut Inputs) -> Result<(), PlotError> {
    flexlink_results::layout::refuse_old_layout(dir).map_err(|e| match e {
        FolderError::OldLayout { path, message } | FolderError::Io { path, message } => {
            PlotError::Unreadable { path, message }
        }
    })?;
    let mut parts = table_parts(dir, Layout::Stability)?;
    let mut origin = Layout::Stability.dir(dir);
    if parts.is_empty() {
        parts = table_parts(dir, Layout::Cases)?;
        origin = Layout::Cases.dir(dir);
    }
    if parts.is_empty() {
        return Err(PlotError::NoCasesTable {
            dir: dir.display().to_string(),
        });
    }
    let table = read_table(&origin, &parts)?;
    let kind = table
        .metadata
        .get("flexlink.table")
        .cloned()
        .unwrap_or_default();
    if kind == "stability" {
        out.stability.push(table);
        return Ok(());
    }
    if kind == "histories" || !table.columns.contains_key("case_index") {
        return Err(PlotError::NoCasesTable {
            dir: dir.display().to_string(),
        });
    }
    let ids = table.column("case_id", "plot")?;
    let param_cols: Vec<&String> = table
        .names
        .iter()
        .filter(|n| table.docs.get(*n).is_some_and(|d| d == "grid parameter"))
        .collect();
    let resolved_cols: Vec<&String> = table
        .names
        .iter()
        .filter(|n| {
            table
                .docs
                .get(*n)
                .is_some_and(|d| d.starts_with("resolved scenario field"))
        })
        .collect();
    let mut runs = Vec::with_capacity(table.rows);
    let mut seen = std::collections::HashSet::with_capacity(table.rows);
    for (i, id) in ids.iter().enumerate() {
        let case_id = id
            .text()
            .map(str::to_string)
            .ok_or_else(|| PlotError::Unreadable {
                path: dir.display().to_string(),
                message: format!("row {i} has no case_id"),
            })?;
        if !seen.insert(case_id.clone()) {
            return Err(PlotError::Unreadable {
                path: dir.display().to_string(),
                message: format!(
                    "case {case_id} has two rows; run `sweep verify {}`",
                    dir.display()
                ),
            });
        }
        let pick = |cols: &[&String]| -> BTreeMap<String, Val> {
            cols.iter()
                .map(|c| ((*c).clone(), table.columns[*c][i].clone()))
                .collect()
        };
        let resolved = pick(&resolved_cols);
        let metrics = table
            .names
            .iter()
            .filter(|n| !param_cols.contains(n) && !resolved_cols.contains(n))
            .map(|c| (c.clone(), table.columns[c][i].clone()))
            .collect();
        // without parameter columns (a grid of explicit cases only), the
        // resolved fields identify a case
        let params = if param_cols.is_empty() {
            resolved.clone()
        } else {
            pick(&param_cols)
        };
        runs.push(Run {
            source: Source::Case {
                dir: dir.to_path_buf(),
                case_id,
            },
            params,
            resolved,
            history: None,
            metrics,
        });
    }
    if histories {
        let hdir = Layout::Histories.dir(dir);
        let hparts = table_parts(dir, Layout::Histories)?;
        if hparts.is_empty() {
            return Err(PlotError::NoHistories {
                dir: dir.display().to_string(),
            });
        }
        let mut by_case = long_histories(&hdir, &hparts)?;
        for r in &mut runs {
            if let Source::Case { case_id, .. } = &r.source {
                r.history = by_case.remove(case_id);
            }
        }
    }
    out.runs.extend(runs);
    Ok(())
}

/// Long-form histories (`case_id`, `t`, signals) grouped by case, sorted by
/// time.
fn long_histories(hdir: &Path, parts: &[PathBuf]) -> Result<BTreeMap<String, History>, PlotError> {
    let t = read_table(hdir, parts)?;
    let ids = t.column("case_id", "plot")?;
    let times = t.column("t", "plot")?;
    let signals: Vec<&String> = t
        .names
        .iter()
        .filter(|n| *n != "case_id" && *n != "t")
        .collect();
    let mut rows: BTreeMap<String, Vec<usize>> = BTreeMap::new();
    for (i, id) in ids.iter().enumerate() {
        if let Some(id) = id.text() {
            rows.entry(id.to_string()).or_default().push(i);
        }
    }
    let mut out = BTreeMap::new();
    for (id, mut idx) in rows {
        idx.retain(|&i| times[i].num().is_some());
        idx.sort_by(|&a, &b| {
            let (x, y) = (times[a].num().unwrap_or(0.0), times[b].num().unwrap_or(0.0));
            x.total_cmp(&y)
        });
        let mut h = History {
            t: idx.iter().filter_map(|&i| times[i].num()).collect(),
            signals: BTreeMap::new(),
        };
        for s in &signals {
            let col = &t.columns[*s];
            h.signals.insert(
                (*s).clone(),
                idx.iter()
                    .map(|&i| col[i].num().unwrap_or(f64::NAN))
                    .collect(),
            );
        }
        out.insert(id, h);
    }
    Ok(out)
}

/// Flattens a TOML table as the cases table names resolved fields
/// (`link1_rigid_left`, `simulation_time_step`, `base_x`).
pub fn flatten_toml(v: &toml::Value, prefix: &str, out: &mut BTreeMap<String, Val>) {
    match v {
        toml::Value::Table(t) => {
            for (k, x) in t {
                let p = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}_{k}")
                };
                flatten_toml(x, &p, out);
            }
        }
        toml::Value::Array(a) if a.iter().all(|x| x.is_table()) => {
            for (i, x) in a.iter().enumerate() {
                flatten_toml(x, &format!("{prefix}{}", i + 1), out);
            }
        }
        toml::Value::Array(_) => {}
        toml::Value::Float(x) => {
            out.insert(prefix.to_string(), Val::Num(*x));
        }
        toml::Value::Integer(i) => {
            out.insert(prefix.to_string(), Val::Int(*i));
        }
        toml::Value::Boolean(b) => {
            out.insert(prefix.to_string(), Val::Bool(*b));
        }
        toml::Value::String(s) => {
            out.insert(prefix.to_string(), Val::Text(s.clone()));
        }
        toml::Value::Datetime(d) => {
            out.insert(prefix.to_string(), Val::Text(d.to_string()));
        }
    }
}

/// Reads a wide history file of `sweep simulate`.
pub fn read_history_file(path: &Path) -> Result<Run, PlotError> {
    let t = read_table(path, &[path.to_path_buf()])?;
    if let Some(kind) = t.metadata.get("flexlink.table") {
        return Err(PlotError::Unreadable {
            path: path.display().to_string(),
            message: format!(
                "is a part of a grid's {kind} table, not a history file of sweep simulate; pass its folder"
            ),
        });
    }
    let times = t.column("t", "plot")?;
    let mut h = History {
        t: times.iter().map(|v| v.num().unwrap_or(f64::NAN)).collect(),
        signals: BTreeMap::new(),
    };
    for n in t.names.iter().filter(|n| *n != "t") {
        h.signals.insert(
            n.clone(),
            t.columns[n]
                .iter()
                .map(|v| v.num().unwrap_or(f64::NAN))
                .collect(),
        );
    }
    let mut resolved = BTreeMap::new();
    if let Some(text) = t.metadata.get("flexlink.scenario") {
        match toml::from_str::<toml::Table>(text) {
            Ok(table) => flatten_toml(&toml::Value::Table(table), "", &mut resolved),
            Err(e) => {
                return Err(PlotError::Unreadable {
                    path: path.display().to_string(),
                    message: format!("its flexlink.scenario metadata is not TOML: {e}"),
                })
            }
        }
    }
    resolved.remove("title");
    Ok(Run {
        source: Source::File(path.to_path_buf()),
        params: resolved.clone(),
        resolved,
        history: Some(h),
        metrics: BTreeMap::new(),
    })
}
