#!/usr/bin/env bash
# Peer comparison: Exudyn's explicit RK4 and flexlink on the same model, in
# one session, alternating REPS times (default 3): Example 1's 4-element cantilever
# without rigid zones (EA = 1.8e7 N, alpha = 0.1, beta = 1.6e-4, unit tip
# step force), fixed step 2.5e-7 s, 200 000 steps, no output during the run.
#
#   bash benches/peer.sh [PEER_DIR]     # PEER_DIR defaults to ../shared/peers/exudyn
#   REPS=7 bash benches/peer.sh          # more alternations on a noisy machine
#
# Exudyn's script (not part of this repository) builds its model with
# ObjectANCFCable2D elements (17 DOF); flexlink has 12 reduced DOF. The
# ratio is reported per step and per step and degree of freedom.
set -euo pipefail
cd "$(dirname "$0")/.."
peer=${1:-../shared/peers/exudyn}
[ -f "$peer/cantilever_rk4.py" ] || { echo "no peer script in $peer" >&2; exit 2; }
python3 -c 'import exudyn' 2>/dev/null || python3 -m pip install -q exudyn numpy
cargo bench --bench step --no-run -q 2>/dev/null || cargo bench --bench step --no-run
ours=() theirs=()
reps=${REPS:-3}
for rep in $(seq "$reps"); do
  o=$(cargo bench -q --bench step -- --peer | tail -1)
  t=$(cd "$peer" && python3 cantilever_rk4.py --reps 1 | tail -1)
  echo "$o"; echo "$t"
  ours+=("$(sed -E 's/.*median ([0-9.]+) us\/step, ([0-9.]+) ns.*/\1 \2/' <<<"$o")")
  theirs+=("$(sed -E 's/.*median ([0-9.]+) us\/step, ([0-9.]+) ns.*/\1 \2/' <<<"$t")")
done
python3 - "${ours[@]}" -- "${theirs[@]}" <<'PY'
import sys, statistics
a = sys.argv[1:]; k = a.index('--'); o = [tuple(map(float, s.split())) for s in a[:k]]; t = [tuple(map(float, s.split())) for s in a[k+1:]]
r_step = [b[0] / a_[0] for a_, b in zip(o, t)]; r_dof = [b[1] / a_[1] for a_, b in zip(o, t)]
print(f"exudyn / flexlink per step: {statistics.median(r_step):.2f} (runs {', '.join(f'{r:.2f}' for r in r_step)})")
print(f"exudyn / flexlink per step and DOF: {statistics.median(r_dof):.2f}")
print(f"us/step: flexlink min {min(x[0] for x in o):.3f} median {statistics.median(x[0] for x in o):.3f}; "
      f"exudyn min {min(x[0] for x in t):.3f} median {statistics.median(x[0] for x in t):.3f}; "
      f"ratio of minima {min(x[0] for x in t) / min(x[0] for x in o):.2f}")
PY
