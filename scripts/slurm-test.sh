#!/usr/bin/env bash
# End-to-end test of the SLURM workflow (scripts/slurm/) on a real one-node
# SLURM cluster started here. Needs root and Debian's packages slurmctld,
# slurmd, slurm-client and munge (22.05), which it installs with apt-get
# when they are missing.
#
#   bash scripts/slurm-test.sh
#
# 1. writes a munge key and a one-node slurm.conf into a temporary folder
#    (nothing in /etc: munged gets --key-file/--socket, the daemons -f and
#    the clients SLURM_CONF; the daemons listen on two free ports from
#    16817 on, so a system SLURM, if any, is not disturbed) and starts munged, slurmctld
#    and slurmd; an EXIT trap cancels the test's jobs and stops the three
#    daemons by their PIDs, also on failure;
# 2. builds target/release/sweep if missing, writes a grid of 64 short
#    cantilever cases (tests/data/short_cantilever.toml, 8 rigid-zone ratios
#    × 8 tip loads, 0.6 s each, one part file per case) and submits it with
#    scripts/slurm/submit.sh as a 4-task array plus the merge step;
# 3. when a task is running and has written 4 or more parts, requeues it
#    (`scontrol requeue`, which sends SIGTERM), lifts the 2-minute hold
#    SLURM puts on a requeued task, and waits for the array and the merge;
# 4. runs the same grid locally without shards and checks: every task
#    COMPLETED with exit 0, the requeued task stopped by SIGTERM (exit 6)
#    and then finished, the merge step passed, `sweep verify` is clean, no
#    temporary file is left under the folder, and (tests/python/same_rows.py,
#    pyarrow in target/pyenv as scripts/test.sh installs it) every case is
#    there exactly once with values bit-identical to the local run,
#    wall_time aside.
#
# Ends with "slurm: N passed, M failed" and exits 0 when nothing failed, 1
# otherwise. When SLURM cannot be started here (not root, no apt-get, the
# install fails, no two free ports, a daemon exits or the node is not up
# within 30 s) it says why on stderr, prints no pass/fail line and exits 77.
# SLURM_TEST_KEEP=1 keeps the temporary folder (configuration, daemon logs,
# job logs, results) and prints its path.
set -uo pipefail
cd "$(dirname "$0")/.."
repo=$(pwd)
export PATH=$PATH:/usr/sbin:/sbin
CANNOT=77
t0=$(date +%s.%N)
now() { date +%s.%N; }
since() { awk -v a="$1" -v b="$(now)" 'BEGIN { printf "%.1f", b - a }'; }

cannot() {
  echo "slurm-test: SLURM cannot be started here: $*" >&2
  exit "$CANNOT"
}

[ "$(id -u)" = 0 ] || cannot "needs root (it installs packages and runs slurmctld, slurmd and munged)"

# ---- packages ---------------------------------------------------------------
t_install=$(now)
have_all() {
  local c
  for c in munged munge unmunge slurmctld slurmd sbatch squeue scontrol sinfo; do
    command -v "$c" > /dev/null 2>&1 || return 1
  done
}
if ! have_all; then
  command -v apt-get > /dev/null 2>&1 || cannot "the SLURM packages are missing and there is no apt-get"
  apt_log=$(mktemp)
  export DEBIAN_FRONTEND=noninteractive
  pkgs="slurmctld slurmd slurm-client munge"
  if ! apt-get install -y -qq --no-install-recommends -o Dpkg::Use-Pty=0 $pkgs > "$apt_log" 2>&1; then
    apt-get update -qq >> "$apt_log" 2>&1
    if ! apt-get install -y -qq --no-install-recommends -o Dpkg::Use-Pty=0 $pkgs >> "$apt_log" 2>&1; then
      tail -n 20 "$apt_log" >&2
      rm -f "$apt_log"
      cannot "apt-get install $pkgs failed"
    fi
  fi
  rm -f "$apt_log"
  have_all || cannot "installed $pkgs, but a SLURM or munge command is still missing"
fi
install_s=$(since "$t_install")

# ---- temporary cluster --------------------------------------------------------
tmp=$(mktemp -d "${TMPDIR:-/tmp}/flexlink-slurm.XXXXXX")
chmod 755 "$tmp"   # munged wants its socket's folder searchable by all
mkdir -p "$tmp/munge" "$tmp/run" "$tmp/state" "$tmp/spool" "$tmp/log" "$tmp/jobs" "$tmp/grid"
chmod 700 "$tmp/munge"
chmod 755 "$tmp/run"
munged_pid= ctld_pid= slurmd_pid= jobs=

stop_pid() { # stop_pid PID NAME: SIGTERM, up to 10 s, then SIGKILL
  local pid=$1 k
  [ -n "$pid" ] || return 0
  kill -0 "$pid" 2> /dev/null || { wait "$pid" 2> /dev/null; return 0; }
  kill -TERM "$pid" 2> /dev/null
  for k in $(seq 100); do
    kill -0 "$pid" 2> /dev/null || break
    sleep 0.1
  done
  if kill -0 "$pid" 2> /dev/null; then
    echo "slurm-test: $2 (pid $pid) did not stop on SIGTERM; SIGKILL" >&2
    kill -KILL "$pid" 2> /dev/null
  fi
  wait "$pid" 2> /dev/null
}
cleanup() {
  local k
  if [ -n "$jobs" ] && [ -n "$ctld_pid" ] && kill -0 "$ctld_pid" 2> /dev/null; then
    scancel $jobs 2> /dev/null
    for k in $(seq 100); do
      [ -z "$(squeue -h -j "${jobs// /,}" 2> /dev/null)" ] && break
      sleep 0.2
    done
  fi
  stop_pid "$slurmd_pid" slurmd
  stop_pid "$ctld_pid" slurmctld
  stop_pid "$munged_pid" munged
  if [ "${SLURM_TEST_KEEP:-0}" = 1 ]; then
    echo "slurm-test: kept $tmp" >&2
  else
    rm -rf "$tmp"
  fi
}
trap cleanup EXIT
trap 'exit 130' INT
trap 'exit 143' TERM

t_daemons=$(now)
dd if=/dev/urandom of="$tmp/munge/munge.key" bs=1024 count=1 status=none
chmod 400 "$tmp/munge/munge.key"
sock=$tmp/run/munge.socket
munged -F --socket="$sock" --key-file="$tmp/munge/munge.key" \
  --pid-file="$tmp/run/munged.pid" --seed-file="$tmp/munge/munged.seed" \
  --log-file="$tmp/log/munged.log" > "$tmp/log/munged.out" 2>&1 &
munged_pid=$!
ok=
for k in $(seq 50); do
  kill -0 "$munged_pid" 2> /dev/null || break
  if munge -S "$sock" -n 2> /dev/null | unmunge -S "$sock" > /dev/null 2>&1; then ok=1; break; fi
  sleep 0.2
done
if [ -z "$ok" ]; then
  tail -n 5 "$tmp/log/munged.out" >&2
  cannot "munged did not come up"
fi

# two free TCP ports for slurmctld and slurmd (nothing answering on them)
free() { ! (exec 3<> "/dev/tcp/127.0.0.1/$1") 2> /dev/null; }
ctld_port=
for p in $(seq 16817 2 16899); do
  if free "$p" && free $((p + 1)); then ctld_port=$p; break; fi
done
[ -n "$ctld_port" ] || cannot "no two free TCP ports in 16817-16900"
slurmd_port=$((ctld_port + 1))

host=$(hostname -s)
export SLURM_CONF=$tmp/slurm.conf
touch "$tmp/plugstack.conf"
cat > "$SLURM_CONF" << EOF
# one-node test cluster of scripts/slurm-test.sh
ClusterName=flexlink-test
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$sock
StateSaveLocation=$tmp/state
SlurmdSpoolDir=$tmp/spool
SlurmctldPidFile=$tmp/run/slurmctld.pid
SlurmdPidFile=$tmp/run/slurmd.pid
SlurmctldLogFile=$tmp/log/slurmctld.log
SlurmdLogFile=$tmp/log/slurmd.log
PlugStackConfig=$tmp/plugstack.conf
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
MpiDefault=none
ReturnToService=2
JobRequeue=1
KillWait=10
MinJobAge=600
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/none
NodeName=$host NodeAddr=127.0.0.1 $(slurmd -C | head -n 1 | grep -o 'CPUs=[0-9]* .*ThreadsPerCore=[0-9]*') RealMemory=1000 State=UNKNOWN
PartitionName=test Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
slurmctld -D -f "$SLURM_CONF" > "$tmp/log/slurmctld.out" 2>&1 &
ctld_pid=$!
slurmd -D -f "$SLURM_CONF" -N "$host" > "$tmp/log/slurmd.out" 2>&1 &
slurmd_pid=$!
ok= why="the node was not idle within 30 s"
for k in $(seq 150); do
  kill -0 "$ctld_pid" 2> /dev/null || { why="slurmctld exited"; break; }
  kill -0 "$slurmd_pid" 2> /dev/null || { why="slurmd exited"; break; }
  if [ "$(sinfo -h -n "$host" -o %T 2> /dev/null)" = idle ]; then ok=1; break; fi
  sleep 0.2
done
if [ -z "$ok" ]; then
  tail -n 5 "$tmp/log/slurmctld.out" "$tmp/log/slurmd.out" >&2
  cannot "$why (logs above)"
fi
daemons_s=$(since "$t_daemons")
cpus=$(sinfo -h -n "$host" -o %c)
echo "slurm-test: one-node SLURM $(sinfo -V | awk '{print $2}') up on $host ($cpus CPUs) in ${daemons_s} s (packages: ${install_s} s)"

# ---- from here on, failures are test failures ---------------------------------
passed=0 failed=0
check() { # check CONDITION_STATUS DESCRIPTION
  if [ "$1" = 0 ]; then
    echo "ok - $2"
    passed=$((passed + 1))
  else
    echo "FAIL - $2"
    failed=$((failed + 1))
  fi
}
finish() {
  echo "slurm-test: took $(since "$t0") s in all"
  echo "slurm: $passed passed, $failed failed"
  [ "$failed" = 0 ]
  exit $?
}

sweep=$repo/target/release/sweep
if [ ! -x "$sweep" ]; then
  cargo build --release -p flexlink-sweep --bin sweep || { check 1 "cargo build of sweep"; finish; }
fi
if [ ! -x target/pyenv/bin/python ]; then
  python3 -m venv target/pyenv
fi
if ! target/pyenv/bin/python -c "import pyarrow" 2> /dev/null; then
  target/pyenv/bin/python -m pip install --quiet --disable-pip-version-check "pyarrow>=14" \
    || { check 1 "pyarrow in target/pyenv"; finish; }
fi

cp tests/data/short_cantilever.toml "$tmp/grid/"
cat > "$tmp/grid/grid.toml" << 'EOF'
# 64 cases of about 1 s each: long enough that a task is still running
# when it is requeued, short enough for the whole test to take 2 minutes
[grid]
name = "slurm-test"
base = "short_cantilever.toml"
flush_rows = 1

[overrides]
end_time = 0.6

[[axis]]
parameter = "rigid_ratio"
values = { linspace = [0.0, 0.0625, 8] }

[[axis]]
parameter = "load1.fy"
values = { linspace = [0.25, 2.0, 8] }
EOF
grid=$tmp/grid/grid.toml out=$tmp/out local=$tmp/local
ncases=64 shards=4 per_shard=$((64 / 4))

t_run=$(now)
sub=$(LOG_DIR="$tmp/jobs" SWEEP="$sweep" scripts/slurm/submit.sh "$grid" "$out" "$shards")
rc=$?
array=$(awk '$1 == "array" {print $2}' <<< "$sub")
merge=$(awk '$1 == "merge" {print $2}' <<< "$sub")
jobs="$array $merge"
check $([ "$rc" = 0 ] && [ -n "$array" ] && [ -n "$merge" ]; echo $?) "submit.sh submitted the array ($array) and the merge step ($merge)"
[ "$rc" = 0 ] || finish

state() { squeue -h -j "$1" -o %T 2> /dev/null | head -n 1; }
parts() { find "$out/cases" -maxdepth 1 -name "part-$1of$shards-*.parquet" 2> /dev/null | wc -l; }

# a task running, partway through its shard
victim= done_before=0
deadline=$(($(date +%s) + 120))
while [ -z "$victim" ] && [ "$(date +%s)" -lt "$deadline" ]; do
  for t in $(seq "$shards"); do
    p=$(parts "$t")
    if [ "$p" -ge 4 ] && [ "$p" -le $((per_shard - 4)) ] && [ "$(state "${array}_$t")" = RUNNING ]; then
      victim=$t done_before=$p
      break
    fi
  done
  [ -n "$victim" ] || sleep 0.1
done
if [ -z "$victim" ]; then
  check 1 "a task running with 4 to $((per_shard - 4)) of its $per_shard cases written, within 120 s"
  squeue >&2
  finish
fi
scontrol requeue "${array}_$victim"
check $? "scontrol requeue ${array}_$victim after $done_before of its $per_shard cases ($(since "$t_run") s after submission)"
# a requeued task is held for 2 minutes (BeginTime); start it as soon as it is pending
for k in $(seq 150); do
  [ "$(state "${array}_$victim")" = PENDING ] && break
  sleep 0.2
done
scontrol update JobId="${array}_$victim" StartTime=now

deadline=$(($(date +%s) + 240))
while [ -n "$(squeue -h -j "$array,$merge" 2> /dev/null)" ] && [ "$(date +%s)" -lt "$deadline" ]; do
  sleep 0.5
done
left=$(squeue -h -j "$array,$merge" 2> /dev/null)
check $([ -z "$left" ]; echo $?) "the array and the merge step ended within 240 s ($(since "$t_run") s after submission)"
run_s=$(since "$t_run")

field() { scontrol show job -o "$1" 2> /dev/null | tr ' ' '\n' | awk -F= -v k="$2" '$1 == k {print $2; exit}'; }
bad=
for t in $(seq "$shards"); do
  s=$(field "${array}_$t" JobState) e=$(field "${array}_$t" ExitCode)
  [ "$s" = COMPLETED ] && [ "$e" = 0:0 ] || bad="$bad ${array}_$t:$s:$e"
done
check $([ -z "$bad" ]; echo $?) "every array task COMPLETED with exit 0${bad:+ (not:$bad)}"
vlog=$tmp/jobs/flexlink-sweep-${array}_$victim.out
restarts=$(field "${array}_$victim" Restarts)
ends=$(grep -o 'sweep exited [0-9]*' "$vlog" 2> /dev/null | awk '{print $3}' | tr '\n' ' ')
check $([ "$restarts" = 1 ] && [ "$ends" = "6 0 " ]; echo $?) \
  "the requeued task ran twice (restarts: $restarts), sweep exiting 6 on the SIGTERM then 0 (exits: ${ends:-none})"
abandoned=$(grep -o '[0-9]* running case(s) abandoned' "$vlog" 2> /dev/null | awk '{print $1}' | head -n 1)
s=$(field "$merge" JobState) e=$(field "$merge" ExitCode)
mlog=$tmp/jobs/flexlink-merge-$merge.out
mdone=1
grep -q '^sweep-merge: done' "$mlog" 2> /dev/null && mdone=0
check $([ "$s" = COMPLETED ] && [ "$e" = 0:0 ] && [ "$mdone" = 0 ]; echo $?) "the merge step ran after the array and passed (state $s, exit $e)"
sed 's/^/  merge: /' "$mlog" 2> /dev/null

vout=$("$sweep" verify "$out" 2>&1)
check $? "sweep verify: $vout"
tmps=$(find "$out" \( -name '.*.tmp-*' -o -name '*.damaged' \) | wc -l)
check $([ "$tmps" = 0 ]; echo $?) "no temporary or set-aside file under the results folder ($tmps found)"

t_local=$(now)
"$sweep" run "$grid" --out "$local" -q
check $? "the same grid run locally without shards"
local_s=$(since "$t_local")
target/pyenv/bin/python tests/python/same_rows.py "$local" "$out" "$ncases" "${victim}of$shards" > "$tmp/same_rows.txt"
rc=$?
grep -v '^shard ' "$tmp/same_rows.txt"
passed=$((passed + $(grep -c '^ok - ' "$tmp/same_rows.txt")))
failed=$((failed + $(grep -c '^FAIL - ' "$tmp/same_rows.txt")))
[ "$rc" -lt 100 ] && [ "$(grep -c '^\(ok\|FAIL\) - ' "$tmp/same_rows.txt")" -ge 3 ] || check 1 "same_rows.py ran (exit $rc)"

echo "slurm-test: requeued task $victim: $done_before parts on disk at the requeue; $(grep '^shard ' "$tmp/same_rows.txt" | sed 's/^shard [^:]*: //'); ${abandoned:-?} case(s) abandoned by the SIGTERM and run again"
echo "slurm-test: array + merge ${run_s} s, local run ${local_s} s"
finish
