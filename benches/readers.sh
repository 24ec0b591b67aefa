#!/usr/bin/env bash
# Reads of a results folder's histories by case_id, flat (as flexlink writes
# them) against a hive-partitioned copy: a grid of N cases (default 1000) of
# the short cantilever with histories (500 samples each), then
# benches/readers/history_reads.py with polars, duckdb and pyarrow
# (installed into target/pyenv, as the test script does).
#
#   bash benches/readers.sh [N]
set -euo pipefail
cd "$(dirname "$0")/.."
n=${1:-1000}
cargo build --release -q -p flexlink-sweep --bin sweep
[ -x target/pyenv/bin/python ] || python3 -m venv target/pyenv
target/pyenv/bin/python -c "import pyarrow, polars, duckdb" 2>/dev/null ||
  target/pyenv/bin/python -m pip install --quiet "pyarrow>=14" "polars>=1" "duckdb>=1"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
values=$(python3 -c "print(', '.join(f'{1.0 + i / $n:.6f}' for i in range($n)))")
cat > "$work/g.toml" <<TOML
[grid]
name = "history-reads"
base = "$PWD/tests/data/short_cantilever.toml"
histories = true

[overrides]
end_time = 0.05
sample_interval = 1.0e-4

[[axis]]
parameter = "load1.fy"
values = [$values]
TOML
./target/release/sweep run "$work/g.toml" --out "$work/out" -q
target/pyenv/bin/python benches/readers/history_reads.py "$work/out" "${REPS:-7}"
