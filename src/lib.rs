//! Root package: holds the workspace integration tests and benchmarks.
