#!/bin/sh
# Rebuilds validation/map: the spindle map of configs/map.toml (its figures, summary and
# boundaries), the same map refined (tolerance 1e-12; branch steps a quarter as long), and the
# onsets' concavity change resolved in nu0 between 0.70 and 0.72. Run from the repository root:
#   sh validation/map/make.sh
set -eu
spindle=${SPINDLE:-target/release/spindle}
[ -x "$spindle" ] || cargo build --release
here=validation/map
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

"$spindle" map configs/map.toml --out "$work/base" > "$here/summary.txt"
for f in energy.svg pressure_tension.svg shapes.svg boundaries.csv map.json; do
    cp "$work/base/$f" "$here/$f"
done

sed 's/^tolerance = 1e-10/tolerance = 1e-12/' configs/map.toml > "$work/tolerance.toml"
sed 's/^stop_at_tether = true/stop_at_tether = true\nmax_step = 0.025/' configs/map.toml > "$work/step.toml"
"$spindle" map "$work/tolerance.toml" --json > "$work/tolerance.json"
"$spindle" map "$work/step.toml" --json > "$work/step.json"
printf '[map]\nnu0_range = { from = 0.70, to = 0.72, step = 0.0025 }\nfamily = false\n' > "$work/fine.toml"
"$spindle" map "$work/fine.toml" --json > "$work/fine.json"

python3 - "$work" "$here" <<'PY'
import json, sys
work, here = sys.argv[1], sys.argv[2]
base = json.load(open(f"{here}/map.json"))["summary"]
runs = {k: json.load(open(f"{work}/{k}.json"))["summary"] for k in ("tolerance", "step")}
out = []
out.append("| nu0 | onset nu | onset Sigma | onset P | d2Sigma/dnu2, d2P/dnu2 at the onset | change, tolerance 1e-12 (nu, Sigma) | change, steps / 4 (nu, Sigma) |")
out.append("|---|---|---|---|---|---|---|")
for i, b in enumerate(base["branches"]):
    o = b["spindle_onset"]
    cells = []
    for k in ("tolerance", "step"):
        r = runs[k]["branches"][i]["spindle_onset"]
        cells.append("not located" if r is None else "%.1e, %.1e" % (abs(r["reduced_volume"] - o["reduced_volume"]), abs(r["tension"] - o["tension"])))
    out.append("| %g | %.6f | %.4f | %.4f | %+.3g, %+.3g | %s | %s |" % (
        b["nu0"], o["reduced_volume"], o["tension"], o["pressure"], o["d2tension_dnu2"], o["d2pressure_dnu2"], cells[0], cells[1]))
out.append("")
for key in ("mean_tension_at_marked_onsets", "free_family_convex_boundary_nu", "onset_concavity_changes_between_nu0", "spindle_nu_marked_branches"):
    out.append("- `%s`: %s; tolerance 1e-12: %s; steps / 4: %s" % (key, base[key], runs["tolerance"][key], runs["step"][key]))
out.append("")
fine = json.load(open(f"{work}/fine.json"))["summary"]
out.append("| nu0 | onset nu | d2Sigma/dnu2 | d2P/dnu2 | Sigma(nu) inflections at nu | P(nu) inflections at nu |")
out.append("|---|---|---|---|---|---|")
for b in fine["branches"]:
    o = b["spindle_onset"]
    f = lambda v: " ".join("%.5f" % x for x in v) or "-"
    out.append("| %g | %.5f | %+.3g | %+.3g | %s | %s |" % (b["nu0"], o["reduced_volume"], o["d2tension_dnu2"], o["d2pressure_dnu2"], f(b["tension_inflections_nu"]), f(b["pressure_inflections_nu"])))
open(f"{here}/refinement.md", "w").write("\n".join(out) + "\n")
PY
echo "validation/map rebuilt"
