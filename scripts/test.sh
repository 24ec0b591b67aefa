#!/usr/bin/env bash
# The whole test suite: Rust tests (release profile, the only profile the
# project builds), then Python checks that read a history file and a
# two-shard results folder back with pyarrow, the folder with pyarrow,
# pandas, polars and duckdb (the same table from each), and the polars
# comparison snippet of docs/model.md; then the SLURM workflow end to end on
# a local SLURM (scripts/slurm-test.sh). Installs pyarrow, pandas, polars and
# duckdb into target/pyenv. Ends with one "N passed, M failed" line.
set -euo pipefail
cd "$(dirname "$0")/.."

log=$(mktemp)
trap 'rm -f "$log"' EXIT
cargo test --release --workspace 2>&1 | tee "$log"
rust_passed=$(awk '/^test result:/ {s += $4} END {print s + 0}' "$log")
rust_failed=$(awk '/^test result:/ {s += $6} END {print s + 0}' "$log")

cargo build --release -p flexlink-sweep --bin sweep
if [ ! -x target/pyenv/bin/python ]; then
  python3 -m venv target/pyenv
fi
if ! target/pyenv/bin/python -c "import pyarrow, polars, pandas, duckdb" 2>/dev/null; then
  target/pyenv/bin/python -m pip install --quiet --disable-pip-version-check "pyarrow>=14" "polars>=1" "pandas>=2" "duckdb>=1"
fi
out=$(mktemp -d)
trap 'rm -rf "$out" "$log"' EXIT
./target/release/sweep simulate tests/data/short_cantilever.toml --out "$out/history.parquet"
target/pyenv/bin/python tests/python/read_history.py "$out/history.parquet"
./target/release/sweep run tests/data/small_grid.toml --out "$out/grid" --shard 1/2 -q
./target/release/sweep run tests/data/small_grid.toml --out "$out/grid" --shard 2/2 -q
target/pyenv/bin/python tests/python/read_grid.py "$out/grid"
./target/release/sweep run tests/data/small_stability.toml --out "$out/stab" -q > /dev/null
target/pyenv/bin/python tests/python/read_readers.py "$out/grid=6" "$out/stab=2"
./target/release/sweep run tests/data/small_compare.toml --out "$out/compare" -q
./target/release/sweep plot fig10 "$out/compare" --out "$out/figures" > "$out/fig10.txt"
target/pyenv/bin/python tests/python/compare.py "$out/compare" "$out/fig10.txt" 0.0625
# the SLURM workflow end to end on a local one-node SLURM (root and apt
# needed; exit 77 when SLURM cannot be started here, which is said plainly)
slurm_log=$(mktemp)
trap 'rm -rf "$out" "$log" "$slurm_log"' EXIT
set +e
bash scripts/slurm-test.sh 2>&1 | tee "$slurm_log"
slurm_code=${PIPESTATUS[0]}
set -e
slurm_passed=$(awk '/^slurm: [0-9]+ passed/ {print $2}' "$slurm_log" | tail -1)
slurm_failed=$(awk '/^slurm: [0-9]+ passed/ {print $4}' "$slurm_log" | tail -1)
if [ "$slurm_code" -eq 77 ]; then
  echo "slurm: not run: SLURM cannot be started on this machine (see above)"
  slurm_passed=0 slurm_failed=0
elif [ -z "$slurm_passed" ]; then
  slurm_passed=0 slurm_failed=1
fi
# one closing line for the whole suite (Rust tests + the four Python checks
# + the SLURM checks)
echo "flexlink: $((rust_passed + 4 + slurm_passed)) passed, $((rust_failed + slurm_failed)) failed"
[ "$((rust_failed + slurm_failed))" -eq 0 ]
