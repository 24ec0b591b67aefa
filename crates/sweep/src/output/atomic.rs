//! The one Parquet writer of the history and table outputs, on top of the
//! atomic-write protocol of [`flexlink_results::atomic`] (re-exported here).

pub use flexlink_results::atomic::{temp_name, write_atomically};
use std::path::Path;

/// Writes one Arrow record batch to the Parquet file `path` atomically
/// (Snappy, row groups of at most `row_group_rows` rows, key-value
/// `metadata`, the build's provenance ([`super::provenance`]) and the
/// content hash, [`super::integrity`], in the footer and in the Arrow
/// schema): the one Parquet writer of the history and table outputs.
pub fn write_batch(
    path: &Path,
    batch: &arrow_array::RecordBatch,
    metadata: &[(String, String)],
    row_group_rows: usize,
) -> Result<(), crate::error::SweepError> {
    use parquet::file::properties::WriterProperties;
    let err = |m: String| crate::error::SweepError::Write {
        path: path.display().to_string(),
        message: m,
    };
    // the caller's entries, then the build's and the host's it lacks
    let mut metadata = metadata.to_vec();
    for (k, v) in super::provenance::build_metadata() {
        if !metadata.iter().any(|(m, _)| *m == k) {
            metadata.push((k, v));
        }
    }
    let metadata = &metadata[..];
    let mut hash = super::integrity::ContentHash::new(metadata);
    hash.add(batch).map_err(err)?;
    // the metadata also in the Arrow schema, where pyarrow, polars and
    // duckdb users look for it (`schema.metadata`), and as the JSON object
    // pandas (2.1 and later) restores as `DataFrame.attrs`
    let mut arrow_meta: std::collections::HashMap<String, String> =
        metadata.iter().cloned().collect();
    arrow_meta.insert(
        super::provenance::PANDAS_ATTRS_KEY.to_string(),
        super::provenance::pandas_attrs(metadata),
    );
    let schema = batch.schema().as_ref().clone().with_metadata(arrow_meta);
    let batch = &batch
        .clone()
        .with_schema(std::sync::Arc::new(schema))
        .map_err(|e| err(e.to_string()))?;
    let kv = metadata
        .iter()
        .map(|(k, v)| parquet::file::metadata::KeyValue::new(k.clone(), v.clone()))
        .chain(std::iter::once(parquet::file::metadata::KeyValue::new(
            super::integrity::CONTENT_HASH_KEY.to_string(),
            hash.finish(),
        )))
        .collect();
    let props = WriterProperties::builder()
        .set_compression(parquet::basic::Compression::SNAPPY)
        .set_max_row_group_row_count(Some(row_group_rows))
        .set_key_value_metadata(Some(kv))
        .build();
    write_atomically(
        path,
        |e| err(e.to_string()),
        |file| {
            let mut w = parquet::arrow::ArrowWriter::try_new(file, batch.schema(), Some(props))
                .map_err(|e| err(e.to_string()))?;
            w.write(batch).map_err(|e| err(e.to_string()))?;
            w.into_inner().map_err(|e| err(e.to_string()))
        },
    )
}
