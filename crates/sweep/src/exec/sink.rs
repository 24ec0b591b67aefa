//! The sink: finished rows buffered and written as part files, the main
//! table's `DIR/cases/part-<i>of<n>-<run>-<seq>.parquet` (or
//! `DIR/stability/…`) and, with histories, its twin of the same name in
//! `DIR/histories/` ([`crate::output::layout`]). A part is written when
//! `grid.flush_rows` rows wait, when rows have waited 10 s, and at the end;
//! each appears atomically ([`crate::output::atomic`]), the history twin
//! first, so a main-table row is never without its history.

use super::RunOptions;
use crate::error::SweepError;
use crate::grid::Plan;
use crate::output::history::utc_now;
use crate::output::layout::Table;
use crate::output::table::{write_part, Cell, Column};
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// Rows wait at most this long before they are written.
pub const FLUSH_INTERVAL: Duration = Duration::from_secs(10);

/// Buffers and writes the rows of one run.
pub struct Sink<'p> {
    plan: &'p Plan,
    main_dir: PathBuf,
    hist_dir: PathBuf,
    table: Table,
    cols: Vec<Column>,
    hist_cols: Vec<Column>,
    keep_hist: bool,
    metadata: Vec<(String, String)>,
    prefix: String,
    seq: usize,
    rows: Vec<Vec<Cell>>,
    hist_rows: Vec<Vec<Cell>>,
    last_flush: Instant,
    /// Parts written.
    pub parts: usize,
}

impl<'p> Sink<'p> {
    /// A sink for `plan`'s run described by `opts` (`split`: the
    /// fingerprint of its shard split), writing tables `cols`
    /// and (when `keep_hist`) `hist_cols`.
    pub fn new(
        plan: &'p Plan,
        opts: &RunOptions,
        split: &str,
        cols: Vec<Column>,
        hist_cols: Vec<Column>,
        keep_hist: bool,
    ) -> Sink<'p> {
        let run_token = crate::grid::fnv1a(
            format!("{}-{:?}", std::process::id(), std::time::SystemTime::now()).as_bytes(),
        );
        Sink {
            plan,
            main_dir: main_table(plan).dir(&opts.out),
            hist_dir: Table::Histories.dir(&opts.out),
            table: main_table(plan),
            cols,
            hist_cols,
            keep_hist,
            metadata: metadata(plan, opts, split),
            prefix: format!("part-{}-{}", opts.shard.tag(), &run_token[..8]),
            seq: 0,
            rows: Vec::new(),
            hist_rows: Vec::new(),
            last_flush: Instant::now(),
            parts: 0,
        }
    }

    /// Adds a finished case's row and its history rows.
    pub fn push(&mut self, row: Vec<Cell>, history: Vec<Vec<Cell>>) {
        debug_assert_eq!(row.len(), self.cols.len());
        self.rows.push(row);
        if self.keep_hist {
            self.hist_rows.extend(history);
        }
    }

    /// Writes a part when it is due (full buffer, or rows waiting too long).
    pub fn flush_if_due(&mut self) -> Result<(), SweepError> {
        let full = self.rows.len() >= self.plan.grid.grid.flush_rows;
        let old = !self.rows.is_empty() && self.last_flush.elapsed() > FLUSH_INTERVAL;
        if full || old {
            self.flush()?;
        }
        Ok(())
    }

    /// Writes the waiting rows as one part (and its history twin).
    pub fn flush(&mut self) -> Result<(), SweepError> {
        self.last_flush = Instant::now();
        if self.rows.is_empty() {
            return Ok(());
        }
        let name = format!("{}-{:05}.parquet", self.prefix, self.seq);
        if self.keep_hist && !self.hist_rows.is_empty() {
            // by case id (stable: each case's rows stay in time order), so
            // that row-group statistics let readers skip other cases
            self.hist_rows.sort_by(|a, b| case_key(a).cmp(&case_key(b)));
            let meta = self.with_table(Table::Histories);
            write_part(
                &self.hist_dir.join(&name),
                &self.hist_cols,
                &self.hist_rows,
                &meta,
            )?;
        }
        let meta = self.with_table(self.table);
        write_part(&self.main_dir.join(&name), &self.cols, &self.rows, &meta)?;
        self.seq += 1;
        self.parts += 1;
        self.rows.clear();
        self.hist_rows.clear();
        Ok(())
    }

    fn with_table(&self, table: Table) -> Vec<(String, String)> {
        let mut m = vec![("flexlink.table".to_string(), table.name().to_string())];
        m.extend(self.metadata.iter().cloned());
        m.push(("flexlink.created".into(), utc_now()));
        m
    }
}

/// A history row's case id (its first cell).
fn case_key(row: &[Cell]) -> Option<&str> {
    match row.first() {
        Some(Cell::Str(s)) => s.as_deref(),
        _ => None,
    }
}

/// The table a plan's rows go to.
pub fn main_table(plan: &Plan) -> Table {
    if plan.is_stability() {
        Table::Stability
    } else {
        Table::Cases
    }
}

fn metadata(plan: &Plan, opts: &RunOptions, split: &str) -> Vec<(String, String)> {
    let cases_file = plan
        .cases_input
        .as_ref()
        .map(|c| ("flexlink.cases_file".to_string(), c.stored_name()));
    vec![
        ("flexlink.grid".into(), plan.text.clone()),
        ("flexlink.grid_path".into(), plan.file.clone()),
        ("flexlink.grid_hash".into(), plan.hash.clone()),
        ("flexlink.base_scenario".into(), plan.base_text()),
        ("flexlink.shard".into(), opts.shard.to_string()),
        ("flexlink.split".into(), split.to_string()),
    ]
    .into_iter()
    .chain(cases_file)
    .collect()
}
