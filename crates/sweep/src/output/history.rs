//! The history table: one row per output sample of one run.
//!
//! Columns (all `Float64`, not nullable, unit in the field metadata under
//! `unit`): `t` (s), then the signals of [`flexlink_solver::observe`]:
//! `node{i}_x`, `node{i}_y` (m), `node{i}_theta` (rad) for nodes i = 0.. along
//! the chain; `link{k}_tip_x`, `link{k}_tip_y` (m), `link{k}_tip_theta` (rad),
//! `link{k}_tip_deflection` (m) for links k = 1..; `joint{k}_angle` (rad) for
//! k = 0 (the base) and each joint; actuator torques and the rigid
//! equivalents where the model has them; `kinetic_energy`, `strain_energy`,
//! `external_work`, `dissipated_energy`, `neglected_inertia_work` (J); and in
//! the conventional formulation `constraint_violation` (m).
//!
//! Key-value metadata: `flexlink.scenario` (the scenario file's text),
//! `flexlink.scenario_path`, `flexlink.version`, `flexlink.created` (UTC, RFC
//! 3339), `flexlink.outcome` (`completed` or `unstable at t = … s: …`),
//! `flexlink.steps`, `flexlink.time_step` (s).

use super::atomic::write_batch;
use crate::error::SweepError;
use arrow_array::{ArrayRef, Float64Array, RecordBatch};
use arrow_schema::{DataType, Field, Schema};
use flexlink_solver::observe::Signal;
use flexlink_solver::History;
use std::collections::HashMap;
use std::path::Path;
use std::sync::Arc;

/// Rows per Parquet row group.
pub const ROW_GROUP_ROWS: usize = 65_536;

/// The history schema for a model's signals.
pub fn history_schema(signals: &[Signal]) -> Schema {
    let field = |name: &str, unit: &str| {
        Field::new(name, DataType::Float64, false)
            .with_metadata(HashMap::from([("unit".to_string(), unit.to_string())]))
    };
    let mut fields = vec![field("t", "s")];
    fields.extend(signals.iter().map(|s| field(&s.name, s.unit)));
    Schema::new(fields)
}

/// Writes `history` to `path` atomically, with key-value `metadata`.
pub fn write_history(
    path: &Path,
    history: &History,
    metadata: &[(String, String)],
) -> Result<(), SweepError> {
    let err = |e: &dyn std::fmt::Display| SweepError::Write {
        path: path.display().to_string(),
        message: e.to_string(),
    };
    let schema = Arc::new(history_schema(&history.signals));
    let mut cols: Vec<ArrayRef> = vec![Arc::new(Float64Array::from(history.t.clone()))];
    cols.extend(
        history
            .columns
            .iter()
            .map(|c| Arc::new(Float64Array::from(c.clone())) as ArrayRef),
    );
    let batch = RecordBatch::try_new(schema.clone(), cols).map_err(|e| err(&e))?;
    write_batch(path, &batch, metadata, ROW_GROUP_ROWS)
}

impl From<std::io::Error> for SweepError {
    fn from(e: std::io::Error) -> Self {
        SweepError::Write {
            path: String::new(),
            message: e.to_string(),
        }
    }
}

/// Current UTC time as RFC 3339 (`YYYY-MM-DDThh:mm:ssZ`).
pub fn utc_now() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs() as i64)
        .unwrap_or(0);
    let (days, rem) = (secs.div_euclid(86_400), secs.rem_euclid(86_400));
    // Civil date from days since 1970-01-01 (H. Hinnant's algorithm).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + if m <= 2 { 1 } else { 0 };
    format!(
        "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}Z",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60
    )
}
