#!/bin/bash
# One shard of a grid as one task of a SLURM job array:
#
#   sbatch --array=1-N [--cpus-per-task=T] [--time=...] \
#          scripts/slurm/sweep-array.sbatch GRID OUT N
#
# Task i runs `sweep run GRID --out OUT --shard i/N --resume
# --threads $SLURM_CPUS_PER_TASK -q` (1 thread when --cpus-per-task is not
# given). N must equal the array's size; the array indices must lie in 1..N
# (a subset is fine: `--array=3,7` runs shards 3 and 7 again). All tasks
# write into OUT, which must be on a file system every node sees, with
# working flock. `scripts/slurm/submit.sh` submits this array together with
# the merge step that checks OUT when every task has succeeded.
#
# The sweep binary: $SWEEP if set, else `sweep` on PATH, else
# $SLURM_SUBMIT_DIR/target/release/sweep. Relative GRID and OUT are taken
# from the submission directory (sbatch's default working directory).
#
# Stopping and requeueing. `sweep run` is a child of this script (not an
# srun step), so every stop reaches it exactly once as one SIGTERM:
# - scancel, `scontrol requeue`, preemption: SLURM sends SIGTERM to every
#   process of the task, sweep included; sweep writes its finished cases
#   and exits 6 within milliseconds, well before the SIGKILL that follows
#   KillWait seconds later. This script then exits 6 too. A requeued or
#   preempted-and-requeued task starts again and --resume skips what is
#   written (SLURM holds a requeued task for about 2 minutes first:
#   `scontrol update JobId=A_i StartTime=now` starts it at once).
# - the time limit: --signal=B:USR1@60 sends SIGUSR1 to this script (only
#   to it) about 60 s before the limit; the script passes it on to sweep as
#   SIGTERM and, if this attempt wrote at least one part file, requeues the
#   task itself, so that the grid goes on where it stopped. An attempt that
#   wrote nothing (a single case longer than the time limit) is not
#   requeued: raise --time.
# - SIGINT (`scancel --signal=INT --full`): sweep exits 4; no requeue.
# The usual `--signal=TERM@60` is not used because it signals job steps
# only (srun), and srun, on the SIGTERM that scancel or a requeue also
# sends to it, kills its step with SIGKILL, racing sweep's final write.
#
# Exit code: sweep's (0 done, 2 input refused or shard locked, 4/6 stopped
# by SIGINT/SIGTERM, see docs/results.md); 64 for a wrong command line.
# Each attempt appends to the same log (--open-mode=append): a start line
# and an end line with sweep's exit code.
#SBATCH --job-name=flexlink-sweep
#SBATCH --requeue
#SBATCH --signal=B:USR1@60
#SBATCH --open-mode=append
set -u

if [ $# -ne 3 ]; then
  echo "usage: sbatch --array=1-N sweep-array.sbatch GRID OUT N" >&2
  exit 64
fi
grid=$1 out=$2 n=$3
i=${SLURM_ARRAY_TASK_ID:-}
case "$n" in '' | *[!0-9]* | 0*) echo "sweep-array: N must be a positive integer, got '$n'" >&2; exit 64 ;; esac
case "$i" in '' | *[!0-9]*) echo "sweep-array: not an array task (submit with --array=1-$n)" >&2; exit 64 ;; esac
if [ "$i" -lt 1 ] || [ "$i" -gt "$n" ]; then
  echo "sweep-array: array index $i outside 1..$n" >&2
  exit 64
fi

if [ -n "${SWEEP:-}" ]; then
  sweep=$SWEEP
elif command -v sweep > /dev/null 2>&1; then
  sweep=$(command -v sweep)
else
  sweep=${SLURM_SUBMIT_DIR:-.}/target/release/sweep
fi
threads=${SLURM_CPUS_PER_TASK:-1}
task="${SLURM_ARRAY_JOB_ID}_${i}"   # not $SLURM_JOB_ID: for the last task that is the whole array's id

# part files this shard has written so far (of every attempt)
parts() {
  local d c=0 f
  for d in "$out/cases" "$out/stability"; do
    for f in "$d"/part-"${i}of${n}"-*.parquet; do
      [ -e "$f" ] && c=$((c + 1))
    done
  done
  echo "$c"
}

before=$(parts)
echo "sweep-array: task $task shard $i/$n attempt $((${SLURM_RESTART_COUNT:-0} + 1)) on $(hostname -s) at $(date -u +%FT%TZ), $threads thread(s), $before part(s) already written"

time_limit=0
pid=
trap 'time_limit=1; [ -n "$pid" ] && kill -TERM "$pid" 2> /dev/null' USR1
# SIGTERM and SIGINT from SLURM reach sweep directly; this script only
# waits for it
trap ':' TERM INT
"$sweep" run "$grid" --out "$out" --shard "$i/$n" --resume --threads "$threads" -q &
pid=$!
[ "$time_limit" = 1 ] && kill -TERM "$pid"   # USR1 came before sweep started
rc=0
wait "$pid" || rc=$?
# a trapped signal interrupts wait (status > 128) while sweep still runs
while [ "$rc" -gt 128 ] && kill -0 "$pid" 2> /dev/null; do
  rc=0
  wait "$pid" || rc=$?
done
after=$(parts)
echo "sweep-array: task $task: sweep exited $rc at $(date -u +%FT%TZ), $((after - before)) part(s) written by this attempt"

if [ "$time_limit" = 1 ] && [ "$rc" = 6 ]; then
  if [ "$after" -gt "$before" ]; then
    echo "sweep-array: task $task: time limit near, requeueing to resume"
    scontrol requeue "$task"
  else
    echo "sweep-array: task $task: time limit near and no case finished in this attempt; not requeued (raise --time)" >&2
  fi
fi
exit "$rc"
