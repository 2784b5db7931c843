#!/usr/bin/env bash
# Rebuilds configs/guesses/, the Newton starts that some configs take from earlier runs
# (guess.from):
# * table1-b-start, table1-a-start: the tether rows of the paper's fixed-length branch are
#   reached by continuation in the pressure from row (c), each solve starting from the
#   previous one's --out directory;
# * asymmetric-start: an up-down asymmetric shape at C0 = 1.4, itself reached from a spheroid
#   with unequal pole slopes at C0 = 1.5 on four segments, then continued to C0 = 1.4.
# Usage: validation/make_guesses.sh   (from anywhere; takes a few seconds)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
cargo build --release -q
spindle=target/release/spindle
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
length=3.619846757804   # the free prolate at nu = 0.90 (configs/prolate-0.90.toml)

$spindle solve configs/table1-c.toml --out "$work/start" > /dev/null
prev="$work/start"
step() { # pressure segments
  cat > "$work/step.toml" <<TOML
[fixed]
length = $length
pressure = $1
[guess]
from = "$prev"
[solver]
segments = $2
TOML
  $spindle solve "$work/step.toml" --out "$work/p$1" > /dev/null
  prev="$work/p$1"
  echo "converged at P = $1"
}
for p in -60 -85 -115 -150 -190 -235 -285; do step "$p" 8; done
rm -rf configs/guesses/table1-b-start && mkdir -p configs/guesses && cp -r "$prev" configs/guesses/table1-b-start
for p in -340 -400 -500 -650 -850 -1100 -1400 -1600 -1800 -2000 -2200; do step "$p" 16; done
rm -rf configs/guesses/table1-a-start && cp -r "$prev" configs/guesses/table1-a-start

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
echo "wrote configs/guesses/table1-b-start (P = -285), table1-a-start (P = -2200), asymmetric-start (C0 = 1.4)"
