# Sourced by benches/peer.sh, benches/peer-alpha.sh and benches/peer/check.sh
# from the repository's root: a Python virtual environment in
# target/peer-venv holding Exudyn (EXUDYN_VERSION, default 1.13.6), NumPy and
# the packages named in PEER_EXTRA, made with `python3 -m venv` and pip on
# first use and reused after. Sets `py` to its interpreter.
peer_venv=${CARGO_TARGET_DIR:-target}/peer-venv
exudyn_version=${EXUDYN_VERSION:-1.13.6}
py=$peer_venv/bin/python
if ! "$py" -c "import sys, exudyn, numpy; sys.exit(exudyn.__version__ != '$exudyn_version')" 2>/dev/null; then
  echo "making $peer_venv: exudyn $exudyn_version and numpy from pip" >&2
  mkdir -p "$(dirname "$peer_venv")"
  python3 -m venv "$peer_venv"
  "$py" -m pip install -q --disable-pip-version-check "exudyn==$exudyn_version" numpy
fi
for pkg in ${PEER_EXTRA:-}; do
  "$py" -c "import $pkg" 2>/dev/null || "$py" -m pip install -q --disable-pip-version-check "$pkg"
done
