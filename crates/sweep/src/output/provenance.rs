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

/// Version of the results' table layout; bumped when columns change meaning.
pub const SCHEMA_VERSION: &str = "1";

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
