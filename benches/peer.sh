#!/usr/bin/env bash
# Peer comparison: Exudyn's explicit RK4 and flexlink on the same model, in
# one run, alternating REPS times (default 3; the order of the two swaps at
# every alternation): Example 1's 4-element cantilever without rigid zones
# (EA = 1.8e7 N, alpha = 0.1, beta = 1.6e-4, unit tip step force), fixed step
# 2.5e-7 s, 200 000 steps, no output during the run. Each side reports the
# median of three in-process solves.
#
#   bash benches/peer.sh
#   REPS=7 bash benches/peer.sh          # more alternations on a noisy machine
#
# Exudyn's side is benches/peer/exudyn_cantilever.py: ObjectANCFCable2D
# elements, 17 DOF; flexlink has 12 reduced DOF, so the ratio is reported
# per step and per step and degree of freedom. The first run makes
# target/peer-venv and pip-installs Exudyn and NumPy into it
# (benches/peer/venv.sh; EXUDYN_VERSION picks another Exudyn).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo bench --bench step --no-run -q 2>/dev/null || cargo bench --bench step --no-run
source benches/peer/venv.sh
flexlink() { cargo bench -q --bench step -- --peer | tail -1; }
exudyn() { "$py" benches/peer/exudyn_cantilever.py rk4 --reps 3 | tail -1; }
ours=() theirs=()
reps=${REPS:-3}
for rep in $(seq "$reps"); do
  if (( rep % 2 )); then o=$(flexlink); t=$(exudyn); else t=$(exudyn); o=$(flexlink); fi
  echo "$o"; echo "$t"
  ours+=("$(sed -E 's/.*median ([0-9.]+) us\/step, ([0-9.]+) ns.*/\1 \2/' <<<"$o")")
  theirs+=("$(sed -E 's/.*median ([0-9.]+) us\/step, ([0-9.]+) ns.*/\1 \2/' <<<"$t")")
done
"$py" - "${ours[@]}" -- "${theirs[@]}" <<'PY'
import sys, statistics as st
a = sys.argv[1:]; k = a.index('--')
o = [tuple(map(float, s.split())) for s in a[:k]]; t = [tuple(map(float, s.split())) for s in a[k+1:]]
r_step = [b[0] / a_[0] for a_, b in zip(o, t)]; r_dof = [b[1] / a_[1] for a_, b in zip(o, t)]
fo, fe = [x[0] for x in o], [x[0] for x in t]
print(f"exudyn / flexlink per step, median of pairs: {st.median(r_step):.2f} "
      f"(range {min(r_step):.2f}-{max(r_step):.2f}; runs {', '.join(f'{r:.2f}' for r in r_step)})")
print(f"exudyn / flexlink per step and DOF, median of pairs: {st.median(r_dof):.2f}")
print(f"us/step: flexlink median {st.median(fo):.3f} (min {min(fo):.3f}, max {max(fo):.3f}); "
      f"exudyn median {st.median(fe):.3f} (min {min(fe):.3f}, max {max(fe):.3f}); "
      f"ratio of medians {st.median(fe) / st.median(fo):.2f}, of minima {min(fe) / min(fo):.2f}")
PY
