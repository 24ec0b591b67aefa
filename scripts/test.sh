#!/usr/bin/env bash
# The whole test suite: Rust tests (release profile, the only profile the
# project builds), then a Python check that reads a history file back with
# pyarrow, as pandas and polars users do. Installs pyarrow into target/pyenv.
set -euo pipefail
cd "$(dirname "$0")/.."

cargo test --release --workspace

cargo build --release -p flexlink-sweep --bin sweep
if [ ! -x target/pyenv/bin/python ]; then
  python3 -m venv target/pyenv
  target/pyenv/bin/python -m pip install --quiet --disable-pip-version-check "pyarrow>=14"
fi
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
./target/release/sweep simulate tests/data/short_cantilever.toml --out "$out/history.parquet"
target/pyenv/bin/python tests/python/read_history.py "$out/history.parquet"
./target/release/sweep run tests/data/small_grid.toml --out "$out/grid" --shard 1/2 -q
./target/release/sweep run tests/data/small_grid.toml --out "$out/grid" --shard 2/2 -q
target/pyenv/bin/python tests/python/read_grid.py "$out/grid"
