#!/bin/bash
# The merge step of a sharded grid, run once every array task has succeeded
# (`scripts/slurm/submit.sh` submits it with --dependency=afterok on the
# array):
#
#   sbatch --dependency=afterok:ARRAY_JOB_ID scripts/slurm/sweep-merge.sbatch OUT
#
# 1. `sweep verify --complete OUT`: every part intact, every case id once,
#    every case of the grid with a row, no stale temporary file (exit 7
#    otherwise, and the step stops there);
# 2. when the binary has the `compact` subcommand (`sweep compact --help`
#    succeeds), `sweep compact OUT`, which merges the many small part files
#    into a few large ones, then `sweep verify OUT` again.
#
# The sweep binary is found as in sweep-array.sbatch ($SWEEP, `sweep` on
# PATH, $SLURM_SUBMIT_DIR/target/release/sweep). Exit code: the first
# failing command's, 0 when all passed.
#SBATCH --job-name=flexlink-merge
#SBATCH --cpus-per-task=1
set -u

if [ $# -ne 1 ]; then
  echo "usage: sbatch sweep-merge.sbatch OUT" >&2
  exit 64
fi
out=$1
if [ -n "${SWEEP:-}" ]; then
  sweep=$SWEEP
elif command -v sweep > /dev/null 2>&1; then
  sweep=$(command -v sweep)
else
  sweep=${SLURM_SUBMIT_DIR:-.}/target/release/sweep
fi

echo "sweep-merge: $out on $(hostname -s) at $(date -u +%FT%TZ)"
"$sweep" verify --complete "$out" || exit $?
if "$sweep" compact --help > /dev/null 2>&1; then
  "$sweep" compact "$out" || exit $?
  "$sweep" verify --complete "$out" || exit $?
else
  echo "sweep-merge: this sweep has no compact subcommand; parts left as written"
fi
echo "sweep-merge: done at $(date -u +%FT%TZ)"
