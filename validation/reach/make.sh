#!/bin/sh
# Rebuilds validation/reach/reach.csv and summary.txt: which scenes that fix the reduced volume
# and one other quantity `spindle solve` reaches from its own start (no [guess]), and how:
# directly from the spheroid, or by the walk from the free vesicle's value of the quantity
# (solve::by_walk), or not (with the reason's first words). Five reduced volumes times
# 21 values of force, height, length, pressure and tension. Run from the repository root:
#   sh validation/reach/make.sh
set -eu
spindle=${SPINDLE:-target/release/spindle}
[ -x "$spindle" ] || cargo build --release
here=validation/reach
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

for nu in 0.95 0.85 0.75 0.65 0.55; do
    for q in force=-3 force=3 force=12 force=25 force=40 height=1.0 height=1.5 height=4 \
        height=6 length=3 length=4 length=6 length=9 pressure=-100 pressure=-20 pressure=30 \
        pressure=100 tension=-30 tension=-10 tension=20 tension=60; do
        key=${q%%=*}
        value=${q#*=}
        name="$nu,$key,$value"
        printf '[fixed]\nreduced_volume = %s\n%s = %s\n' "$nu" "$key" "$value" > "$work/scene.toml"
        # A scene that is not reached exits 1: its JSON summary says why.
        "$spindle" solve "$work/scene.toml" --json > "$work/$name.json" 2> "$work/$name.err" || true
    done
done

python3 - "$work" "$here" <<'PY'
import json, os, sys
work, here = sys.argv[1], sys.argv[2]
rows, counts = [], {"direct": 0, "walk": 0, "not reached": 0}
for name in sorted(f[:-5] for f in os.listdir(work) if f.endswith(".json")):
    nu, key, value = name.split(",")
    d = json.load(open(f"{work}/{name}.json"))
    if d["converged"]:
        how = "walk" if d["continuation_parameter"] is not None else "direct"
    else:
        how = "not reached"
    counts[how] += 1
    err = open(f"{work}/{name}.err").read().strip().splitlines()
    why = ""
    if how == "not reached" and err:
        text = err[-1]
        # The first cause the message names, as a label.
        for cause, label in (("segments, the most spindle takes", "segment cap"),
                             ("ends by self-contact", "self-contact"),
                             ("the step fell below its minimum", "min step")):
            if cause in text:
                why = label
                break
        why = why or "other"
    folds = " ".join(f"{v:.4f}" for v in d.get("continuation_folds", []))
    rows.append(f"{nu},{key},{value},{how},{d['continuation_steps']},{len(d.get('continuation_folds', []))},{folds},{d['rhs_evaluations']},{why}")
with open(f"{here}/reach.csv", "w") as f:
    f.write("reduced_volume,quantity,value,how,continuation_steps,folds,fold_values,rhs_evaluations,why_not\n")
    f.write("\n".join(rows) + "\n")
with open(f"{here}/summary.txt", "w") as f:
    total = sum(counts.values())
    f.write(f"{total} scenes: {counts['direct']} solved directly, {counts['walk']} by the walk from the free vesicle, {counts['not reached']} not reached\n")
    for why, said in (("self-contact", "the branch ends by self-contact first"),
                      ("segment cap", "the walk stopped on the most segments spindle takes"),
                      ("min step", "the walk's step fell below its minimum"),
                      ("other", "other")):
        n = sum(1 for r in rows if r.split(",")[3] == "not reached" and r.split(",")[-1] == why)
        f.write(f"  not reached, {said}: {n}\n")
    n = sum(1 for r in rows if r.split(",")[3] == "walk" and int(r.split(",")[5]) > 0)
    f.write(f"  reached by a walk through folds in the quantity: {n}\n")
print(open(f"{here}/summary.txt").read(), end="")
PY
