#!/usr/bin/env bash
# Does Exudyn's model (benches/peer/exudyn_cantilever.py) agree with
# flexlink's? The tip deflection histories of both engines, sampled every
# 1 ms, for the peer benchmarks' two set-ups and a linear one:
#   rk4     EA = 1.8e7 N, RK4 at 2.5e-7 s to 0.05 s    (benches/peer.sh)
#   alpha   EA = 1.8e9 N, generalized-alpha, 1e-4 s, 0.5 s (benches/peer-alpha.sh)
#   alpha7  as alpha with EA = 1.8e7 N
#   linear  as alpha7 with a 0.01 N tip force (histories scaled by 100)
# and Exudyn's static tip deflection under 1 N against F·L³/(3·EI).
# flexlink runs `sweep simulate`; the comparison reads its Parquet with
# pyarrow, installed into target/peer-venv beside Exudyn.
#
#   bash benches/peer/check.sh
set -euo pipefail
cd "$(dirname "$0")/../.."
cargo build --release -q -p flexlink-sweep
PEER_EXTRA=pyarrow source benches/peer/venv.sh
dir=${CARGO_TARGET_DIR:-target}/peer-check
mkdir -p "$dir"
ex=benches/peer/exudyn_cantilever.py
scenario() { # name end dt integrator ea fy
  cat > "$dir/$1.toml" <<TOML
[simulation]
end_time = $2
time_step = $3
integrator = "$4"
sample_interval = 1e-3
[[link]]
length = 0.8
ea = $5
ei = 13.5
mass_per_length = 0.72
alpha = 0.1
beta = 1.6e-4
elements = 4
[[load]]
link = 1
fy = $6
TOML
  "${CARGO_TARGET_DIR:-target}/release/sweep" simulate -q "$dir/$1.toml" --out "$dir/$1.parquet"
}
scenario rk4 0.05 2.5e-7 rk4 1.8e7 1.0
"$py" $ex history --solver rk4 --every 1e-3 > "$dir/rk4.txt"
scenario alpha 0.5 1e-4 generalized_alpha 1.8e9 1.0
"$py" $ex history --solver alpha --every 1e-3 > "$dir/alpha.txt"
scenario alpha7 0.5 1e-4 generalized_alpha 1.8e7 1.0
"$py" $ex history --solver alpha --ea 1.8e7 --every 1e-3 > "$dir/alpha7.txt"
scenario linear 0.5 1e-4 generalized_alpha 1.8e7 0.01
"$py" $ex history --solver alpha --ea 1.8e7 --force 0.01 --tol 1e-7 --every 1e-3 > "$dir/linear.txt"
"$py" $ex static --ea 1.8e7
"$py" $ex static --ea 1.8e9
"$py" - "$dir" <<'PY'
import sys
import numpy as np, pyarrow.parquet as pq
d = sys.argv[1]
for name, scale in (("rk4", 1), ("alpha", 1), ("alpha7", 1), ("linear", 100)):
    f = pq.read_table(f"{d}/{name}.parquet", columns=["t", "link1_tip_y"]).to_pydict()
    t, yf = np.array(f["t"]), np.array(f["link1_tip_y"]) * scale
    e = np.loadtxt(f"{d}/{name}.txt")
    assert len(e) == len(t) and np.abs(e[:, 0] - t).max() < 1e-9, name
    ye = e[:, 1] * scale
    diff = np.abs(ye - yf).max()
    print(f"{name:7s} to t = {t[-1]:.3g} s: tip y at the end flexlink {yf[-1]:.6e} m, exudyn {ye[-1]:.6e} m; "
          f"largest difference {diff:.3e} m = {diff / np.abs(yf).max():.2e} of the peak {np.abs(yf).max():.4e} m")
PY
