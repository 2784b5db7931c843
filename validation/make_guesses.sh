#!/usr/bin/env bash
# Rebuilds configs/guesses/, the Newton start that configs/asymmetric.toml takes from an
# earlier run (guess.from): an up-down asymmetric shape at C0 = 1.4, itself reached from a
# spheroid with unequal pole slopes at C0 = 1.5 on four segments, then continued to C0 = 1.4.
# (The Table 1 rows need no stored start: they start by continuation, guess.continue_from.)
# Usage: validation/make_guesses.sh   (from anywhere; takes a few seconds)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
cargo build --release -q
spindle=target/release/spindle
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

cat > "$work/asym.toml" <<TOML
[membrane]
spontaneous_curvature = 1.5
[fixed]
reduced_volume = 0.90
force = 0.0
[shape]
symmetry = "none"
[guess]
pole_slope = 0.5
pole_slope_south = 4.0
[solver]
segments = 4
TOML
$spindle solve "$work/asym.toml" --out "$work/asym15" > /dev/null
cat > "$work/asym.toml" <<TOML
[membrane]
spontaneous_curvature = 1.4
[fixed]
reduced_volume = 0.90
force = 0.0
[shape]
symmetry = "none"
[guess]
from = "$work/asym15"
TOML
$spindle solve "$work/asym.toml" --out "$work/asym14" > /dev/null
rm -rf configs/guesses/asymmetric-start && cp -r "$work/asym14" configs/guesses/asymmetric-start
echo "wrote configs/guesses/asymmetric-start (C0 = 1.4)"
