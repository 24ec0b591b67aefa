#!/usr/bin/env bash
# Submits a grid to SLURM as N shard tasks plus the merge step:
#
#   scripts/slurm/submit.sh GRID OUT N [SBATCH_OPTION...]
#
# e.g. scripts/slurm/submit.sh sweeps/table3.toml results/table3 16 \
#          --cpus-per-task=4 --time=02:00:00 --partition=compute
#
# 1. checks GRID with `sweep check` (a refused grid submits nothing);
# 2. submits sweep-array.sbatch as the array 1-N (task i runs shard i/N);
# 3. submits sweep-merge.sbatch OUT with --dependency=afterok on the whole
#    array and --kill-on-invalid-dep=yes: it runs once every task has
#    succeeded (requeued tasks included) and is cancelled, not left pending
#    forever, when a task fails for good.
# The SBATCH_OPTIONs go to both jobs (partition, account, time limit, CPUs;
# not --array, --dependency or --output). Logs: $LOG_DIR (default: the
# current directory), one per task (flexlink-sweep-<array>_<i>.out, every
# attempt appended) and flexlink-merge-<job>.out.
#
# The sweep binary: $SWEEP if set, else `sweep` on PATH, else this
# repository's target/release/sweep; its absolute path is passed to the
# jobs, as are GRID and OUT made absolute. GRID, OUT and the binary must be
# visible on the compute nodes at the same paths.
#
# Prints "array <id>" and "merge <id>" on stdout. Exit code: 64 for a wrong
# command line, sweep check's when the grid is refused, sbatch's when a
# submission fails.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)

if [ $# -lt 3 ]; then
  echo "usage: $0 GRID OUT N [SBATCH_OPTION...]" >&2
  exit 64
fi
grid=$1 out=$2 n=$3
shift 3
case "$n" in '' | *[!0-9]* | 0*) echo "submit: N must be a positive integer, got '$n'" >&2; exit 64 ;; esac
if [ ! -f "$grid" ]; then
  echo "submit: no grid file $grid" >&2
  exit 64
fi

if [ -n "${SWEEP:-}" ]; then
  sweep=$SWEEP
elif command -v sweep > /dev/null 2>&1; then
  sweep=$(command -v sweep)
else
  sweep=$here/../../target/release/sweep
fi
if [ ! -x "$sweep" ]; then
  echo "submit: no sweep binary at $sweep (build with: cargo build --release -p flexlink-sweep --bin sweep, or set SWEEP)" >&2
  exit 64
fi
sweep=$(realpath "$sweep")
grid=$(realpath "$grid")
out=$(realpath -m "$out")
log_dir=$(realpath -m "${LOG_DIR:-.}")
mkdir -p "$log_dir"

"$sweep" check "$grid" > /dev/null

export SWEEP=$sweep
array=$(sbatch --parsable --array="1-$n" --output="$log_dir/%x-%A_%a.out" "$@" \
  "$here/sweep-array.sbatch" "$grid" "$out" "$n")
array=${array%%;*}
merge=$(sbatch --parsable --dependency="afterok:$array" --kill-on-invalid-dep=yes \
  --output="$log_dir/%x-%j.out" "$@" "$here/sweep-merge.sbatch" "$out")
merge=${merge%%;*}
echo "array $array"
echo "merge $merge"
