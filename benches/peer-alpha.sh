#!/usr/bin/env bash
# Peer comparison of the implicit solve: Exudyn's GeneralizedAlpha and
# flexlink's generalized_alpha on the same cantilever, in one session,
# alternating REPS times (default 3): Example 1's 4-element cantilever without
# rigid zones, EA = 1.8e9 N (Table I as printed), EI = 13.5 N·m², 0.72 kg/m,
# alpha = 0.1, beta = 1.6e-4, a unit tip step force; 0.5 s at dt = 1e-4 s
# (5 000 steps), spectral radius 0.9, modified Newton, no output during the
# run. Both times are the in-process solve only.
#
#   bash benches/peer-alpha.sh [PEER_DIR]   # PEER_DIR defaults to ../shared/peers/exudyn
#   REPS=7 bash benches/peer-alpha.sh
#   PEER_TOL=1e-7 bash benches/peer-alpha.sh
#
# PEER_TOL is Exudyn's Newton absoluteTolerance (N), default 1e-5. With the
# peer's own 1e-7 its Newton iteration stalls at the rounding of the residual
# with EA = 1.8e9 N and the solve takes about 100 times longer (measured 26 s
# against 0.25 s); its tip position at 0.5 s moves by 1.6 % between the two.
#
# The peer's model (model.py in PEER_DIR, not part of this repository) is
# built with ObjectANCFCable2D elements (17 DOF); flexlink has 12 reduced DOF.
set -euo pipefail
cd "$(dirname "$0")/.."
peer=${1:-../shared/peers/exudyn}
[ -f "$peer/model.py" ] || { echo "no peer model in $peer" >&2; exit 2; }
python3 -c 'import exudyn' 2>/dev/null || python3 -m pip install -q exudyn numpy
tol=${PEER_TOL:-1e-5}
cargo bench --bench implicit --no-run -q 2>/dev/null || cargo bench --bench implicit --no-run
peer_py=$(mktemp --suffix=.py)
trap 'rm -f "$peer_py"' EXIT
cat > "$peer_py" <<'PY'
import sys, statistics, time
sys.path.insert(0, sys.argv[1])
import exudyn as exu
from model import build_cantilever, make_settings, tip_history
walls = []
for rep in range(3):
    m = build_cantilever(4, 'ancf', EA=1.8e9)
    s = make_settings(0.5, 1e-4, sensorPeriod=1e-3, explicit=False)
    ti = s.timeIntegration
    ti.generalizedAlpha.spectralRadius = 0.9
    ti.newton.useModifiedNewton = True
    ti.newton.absoluteTolerance = float(sys.argv[2])
    t0 = time.perf_counter()
    ok = m['mbs'].SolveDynamic(s, solverType=exu.DynamicSolverType.GeneralizedAlpha)
    walls.append(time.perf_counter() - t0)
    assert ok
t, x, y = tip_history(m)
print(f"exudyn {exu.__version__} GeneralizedAlpha ancf elements=4 dof={m['nDOF']} dt=1e-4 steps=5000 tol={sys.argv[2]}: "
      f"median {statistics.median(walls) * 1e3:.3f} ms, tip y at t={t[-1]:.4g} s: {y[-1]:.6e} m")
PY
ours=() theirs=()
reps=${REPS:-3}
for rep in $(seq "$reps"); do
  o=$(cargo bench -q --bench implicit -- --peer | tail -1)
  t=$(python3 "$peer_py" "$peer" "$tol" | tail -1)
  echo "$o"; echo "$t"
  ours+=("$(sed -E 's/.*median ([0-9.]+) ms.*/\1/' <<<"$o")")
  theirs+=("$(sed -E 's/.*median ([0-9.]+) ms.*/\1/' <<<"$t")")
done
python3 - "${ours[@]}" -- "${theirs[@]}" <<'PY'
import sys, statistics
a = sys.argv[1:]; k = a.index('--'); o = list(map(float, a[:k])); t = list(map(float, a[k+1:]))
r = [b / a_ for a_, b in zip(o, t)]
print(f"exudyn / flexlink, in-process solve: {statistics.median(r):.1f} (runs {', '.join(f'{x:.1f}' for x in r)}); "
      f"flexlink median {statistics.median(o):.2f} ms, exudyn median {statistics.median(t):.2f} ms")
PY
