#!/bin/sh
# What the integrator's accuracy buys: `spindle bench` with Dop853 at K times each point's
# tolerance (K = 0.1 is spindle's own choice: validation/bench/table.txt), for K = 0.01 and 1.
# About a minute per K on a 2-core machine. Run from the repository root:
#   sh validation/bench/integrator/make.sh
set -e
cargo build --release --quiet
for k in 0.01 1; do
    target/release/spindle bench --integrator-factor "$k" > "validation/bench/integrator/k$k.txt" || true
done
