//! What every file flexlink writes says about where it came from, as
//! key-value metadata (in the Parquet footer and in the Arrow schema, so
//! that `pq.read_table(f).schema.metadata` in pyarrow shows it):
//!
//! | key | value |
//! |---|---|
//! | `flexlink.schema_version` | [`SCHEMA_VERSION`] of the tables' layout |
//! | `flexlink.version` | the crate version |
//! | `flexlink.model_version` | [`flexlink_solver::MODEL_VERSION`]: rows of two model versions are never resumed into one folder |
//! | `flexlink.git_commit`, `flexlink.git_dirty` | the commit the binary was built from, and whether tracked files differed from it (`unknown` outside git) |
//! | `flexlink.rustc`, `flexlink.target`, `flexlink.target_features` | the compiler and the instruction set the binary was built for |
//! | `flexlink.host` | the host that wrote the file |
//! | `flexlink.created` | UTC time of writing (RFC 3339) |
//!
//! The Arrow schema also holds them as one JSON object under
//! [`PANDAS_ATTRS_KEY`], which pandas 2.1 and later restores as
//! `DataFrame.attrs`.

/// Version of the results' layout and tables; bumped when a folder's
/// subfolders or a column's meaning change (2: one subfolder per table,
/// [`crate::output::layout`]).
pub const SCHEMA_VERSION: &str = "2";

/// The build's and the host's entries (not `flexlink.created`, which the
/// writer adds per file).
pub fn build_metadata() -> Vec<(String, String)> {
    [
        ("flexlink.schema_version", SCHEMA_VERSION),
        ("flexlink.version", env!("CARGO_PKG_VERSION")),
        ("flexlink.git_commit", env!("FLEXLINK_GIT_COMMIT")),
        ("flexlink.git_dirty", env!("FLEXLINK_GIT_DIRTY")),
        ("flexlink.rustc", env!("FLEXLINK_RUSTC")),
        ("flexlink.target", env!("FLEXLINK_TARGET")),
        ("flexlink.target_features", env!("FLEXLINK_TARGET_FEATURES")),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_string(), v.to_string()))
    .chain([
        (
            "flexlink.model_version".to_string(),
            flexlink_solver::MODEL_VERSION.to_string(),
        ),
        ("flexlink.host".to_string(), super::lock::host_name()),
    ])
    .collect()
}

/// The Arrow schema key pandas reads `DataFrame.attrs` from.
pub const PANDAS_ATTRS_KEY: &str = "PANDAS_ATTRS";

/// The `flexlink.*` entries of `metadata` as one JSON object.
pub fn pandas_attrs(metadata: &[(String, String)]) -> String {
    let attrs: serde_json::Map<String, serde_json::Value> = metadata
        .iter()
        .filter(|(k, _)| k.starts_with("flexlink."))
        .map(|(k, v)| (k.clone(), serde_json::Value::String(v.clone())))
        .collect();
    serde_json::Value::Object(attrs).to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pandas_attrs_is_json_with_every_flexlink_key_and_escapes_text() {
        let meta = vec![
            ("flexlink.grid".to_string(), "a = \"b\"\n\\ µ".to_string()),
            ("flexlink.shard".to_string(), "1/2".to_string()),
            ("ARROW:schema".to_string(), "x".to_string()),
        ];
        let v: serde_json::Value = serde_json::from_str(&pandas_attrs(&meta)).unwrap();
        let o = v.as_object().unwrap();
        assert_eq!(o.len(), 2);
        assert_eq!(o["flexlink.grid"], "a = \"b\"\n\\ µ");
        assert_eq!(o["flexlink.shard"], "1/2");
    }
}
