#!/bin/sh
# Regenerates validation/spectral/: the paper's Table 1 at its N = 75 (table1_n75.md) and
# the spectral error against N for a smooth shape (the free prolate at nu = 0.90) and a
# point-force shape (Table 1 row c): prolate-0.90.txt / table1-c.txt (spindle crossval's
# tables) and the --out sets prolate-0.90/ and table1-c/ (crossval.csv, crossval.svg,
# crossval.json). Run from anywhere; takes about a minute.
set -eu
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
cd "$root"
cargo build --release --quiet
cargo run --release --quiet --example spectral_table1 > "$here/table1_n75.md.tmp"
{
  echo "# The paper's Table 1 at its N = 75"
  echo
  echo "Written by validation/spectral/make.sh (cargo run --release --example spectral_table1)."
  echo "Shooting: spindle solve configs/table1-<row>.toml; spectral: spindle's Chebyshev"
  echo "collocation at N = 75 (default settings) started from the shooting shape. u is the"
  echo "unit of the paper's last printed digit. Verdict: \`=\` both round to the printed value;"
  echo "\`=s\` shooting does, N = 75 does not; \`N75\` only N = 75 does (its error explains the"
  echo "printed digit); \`no\` neither does (towards/away: the sign of N = 75's error against"
  echo "paper - shooting). The pressure is an input of every row and is not listed."
  echo
  cat "$here/table1_n75.md.tmp"
} > "$here/table1_n75.md"
rm "$here/table1_n75.md.tmp"
# The accuracy at the poles of point-force shapes: plain against pole-clustered nodes.
cargo run --release --quiet --example spectral_poles > "$here/poles.md"
for case in prolate-0.90 table1-c; do
  # crossval exits 1 on a disagreement; the tables are kept either way.
  target/release/spindle crossval "configs/$case.toml" --out "$here/$case" > "$here/$case.txt" || true
done
echo "wrote $here/table1_n75.md, poles.md, prolate-0.90.txt, table1-c.txt and their --out directories"
