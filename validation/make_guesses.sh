#!/usr/bin/env bash
# Rebuilds configs/guesses/, the Newton start that configs/asymmetric.toml takes from an
# earlier run (guess.from): an up-down asymmetric shape at C0 = 1.4, reached on eight segments
# from nodes made by single shooting from the north pole (guess.profile = "shooting") with a
# dimpled north pole (slope -0.5) and a pointed south one (slope 2.5). The spheroid profile
# would lead Newton to the symmetric prolate of the same nu and C0 instead.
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
spontaneous_curvature = 1.4
[fixed]
reduced_volume = 0.90
force = 0.0
[shape]
symmetry = "none"
[guess]
pole_slope = -0.5
pole_slope_south = 2.5
profile = "shooting"
[solver]
segments = 8
TOML
$spindle solve "$work/asym.toml" --out "$work/asym14" > /dev/null
rm -rf configs/guesses/asymmetric-start && cp -r "$work/asym14" configs/guesses/asymmetric-start
echo "wrote configs/guesses/asymmetric-start (C0 = 1.4)"
