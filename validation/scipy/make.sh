#!/bin/sh
# scipy solve_bvp against spindle on the default shape (free prolate, nu = 0.9).
# Run from the repository root:   sh validation/scipy/make.sh
# Creates the venv if missing (VENV, default target/scipy-venv), installs numpy and scipy,
# builds spindle only if its release binary is missing, runs the script (about 15 minutes:
# the tol = 1e-12 and 1e-14 rows hit max_nodes after ~25 s per solve) and writes
# validation/scipy/results.txt.
set -eu
VENV=${VENV:-target/scipy-venv}
HERE=$(dirname "$0")
if [ ! -x "$VENV/bin/python" ]; then
    python3 -m venv "$VENV"
fi
"$VENV/bin/pip" install --quiet numpy scipy
if [ ! -x target/release/spindle ]; then
    cargo build --release
fi
"$VENV/bin/python" "$HERE/solve_bvp_prolate.py" "$@" > "$HERE/results.txt.tmp"
mv "$HERE/results.txt.tmp" "$HERE/results.txt"
cat "$HERE/results.txt"
