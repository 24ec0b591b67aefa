#!/usr/bin/env bash
# Peer comparison of the implicit solve: Exudyn's GeneralizedAlpha and
# flexlink's generalized_alpha on the same cantilever, in one run,
# alternating REPS times (default 3; the order of the two swaps at every
# alternation): Example 1's 4-element cantilever without rigid zones,
# EA = 1.8e9 N (Table I as printed), EI = 13.5 N·m², 0.72 kg/m, alpha = 0.1,
# beta = 1.6e-4, a unit tip step force; 0.5 s at a fixed dt = 1e-4 s
# (5 000 steps), spectral radius 0.9, modified Newton, no output during the
# run. Both times are the in-process solve only, each the median of five.
#
#   bash benches/peer-alpha.sh
#   REPS=5 bash benches/peer-alpha.sh
#   PEER_TOL=1e-7 bash benches/peer-alpha.sh
#
# PEER_TOL is Exudyn's Newton absoluteTolerance (N), default 1e-5. Exudyn
# runs at a fixed step (adaptiveStep off): with 1e-7 its Newton iteration
# does not converge within the first steps and the run stops with an error.
#
# Exudyn's side is benches/peer/exudyn_cantilever.py: ObjectANCFCable2D
# elements, 17 DOF; flexlink has 12 reduced DOF. The first run makes
# target/peer-venv and pip-installs Exudyn and NumPy into it
# (benches/peer/venv.sh; EXUDYN_VERSION picks another Exudyn).
set -euo pipefail
cd "$(dirname "$0")/.."
tol=${PEER_TOL:-1e-5}
cargo bench --bench implicit --no-run -q 2>/dev/null || cargo bench --bench implicit --no-run
source benches/peer/venv.sh
flexlink() { cargo bench -q --bench implicit -- --peer | tail -1; }
exudyn() { "$py" benches/peer/exudyn_cantilever.py alpha --tol "$tol" --reps 5 | tail -1; }
ours=() theirs=()
reps=${REPS:-3}
for rep in $(seq "$reps"); do
  if (( rep % 2 )); then o=$(flexlink); t=$(exudyn); else t=$(exudyn); o=$(flexlink); fi
  echo "$o"; echo "$t"
  ours+=("$(sed -E 's/.*median ([0-9.]+) ms.*/\1/' <<<"$o")")
  theirs+=("$(sed -E 's/.*median ([0-9.]+) ms.*/\1/' <<<"$t")")
done
"$py" - "${ours[@]}" -- "${theirs[@]}" <<'PY'
import sys, statistics as st
a = sys.argv[1:]; k = a.index('--'); o = list(map(float, a[:k])); t = list(map(float, a[k+1:]))
r = [b / a_ for a_, b in zip(o, t)]
print(f"exudyn / flexlink, in-process solve, median of pairs: {st.median(r):.1f} "
      f"(range {min(r):.1f}-{max(r):.1f}; runs {', '.join(f'{x:.1f}' for x in r)})")
print(f"ms: flexlink median {st.median(o):.2f} (min {min(o):.2f}, max {max(o):.2f}); "
      f"exudyn median {st.median(t):.2f} (min {min(t):.2f}, max {max(t):.2f}); "
      f"ratio of medians {st.median(t) / st.median(o):.1f}")
PY
