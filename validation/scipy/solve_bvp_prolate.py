#!/usr/bin/env python3
"""scipy.integrate.solve_bvp on spindle's default shape, timed against spindle.

Run from the repository root with the venv that make.sh creates:

    target/scipy-venv/bin/python validation/scipy/solve_bvp_prolate.py [--quick] [--no-spindle]

(``sh validation/scipy/make.sh`` does that and writes validation/scipy/results.txt).

The shape
---------
spindle's default: the free prolate, reduced volume nu = 0.9, no pole force (eta = 0),
C0 = 0, mirror symmetry.  Units kappa = 1, area A = 4 pi (the sphere has radius 1).
Arclength s runs from the north pole (s = 0) to the equator (s = L/2); by the mirror
symmetry only that half contour is solved.  State y = (psi, psi_s, gamma, r, z, area,
volume, energy) with the ODEs (d/ds)

    psi'    = psi_s
    psi_s'  = sin psi cos psi / r^2 - psi_s cos psi / r + (P/2) r cos psi + gamma sin psi / r
    gamma'  = psi_s^2 / 2 - sin^2 psi / (2 r^2) + Sigma + P r sin psi
    r'      = cos psi
    z'      = -sin psi
    area'   = 2 pi r
    volume' = pi r^2 sin psi
    energy' = (1/8) r (psi_s + sin psi / r)^2     (E_b / (8 pi), half contour)

and the unknown parameters p = (Sigma, P, L).  Boundary conditions (8 + 3 = 11):
  pole (s = 0):        psi = 0, gamma = 0, r = 0, z = 0, area = volume = energy = 0   (7)
  equator (s = L/2):   psi = pi/2, gamma = 0 (mirror), 2 area = 4 pi,
                       2 volume = 0.9 (4 pi / 3)                                     (4)
Reported: Sigma, P, L, height = -2 z(L/2), pole slope a = psi_s(0), energy = 2 energy(L/2).

The pole treatment (what we chose, and why)
-------------------------------------------
solve_bvp needs a fixed interval, so s = (L/2) t with t in [0, 1] and dy/dt = (L/2) f(y).
The pole is a regular singular point: sin psi / r, sin^2 psi / r^2 etc. are 0/0 there.
solve_bvp's ``S`` argument only covers a *linear* singular term S y / t, which these
nonlinear quotients of two state components (psi, r) are not, and rewriting the system so
that they become S y / t would need new variables.  Instead we keep t = 0 as a mesh node
and give the right-hand side its exact limit there, along the regular solution
psi = a s + O(s^3), r = s + O(s^3), gamma = Sigma s + O(s^3):

    psi_s' -> 0   (psi is odd in s),   gamma' -> Sigma,   energy' -> 0,

the other components being regular.  This has no truncation error (unlike starting at an
offset t0 with a truncated pole series, whose error one must balance against the mesh),
and every other collocation point (mesh nodes t > 0 and interval midpoints) uses the full
formulas; the solution is analytic in s, so the 4th-order collocation keeps its order (the
script prints the observed order, about 4, from the main table).  The limit is selected by t == 0 (not
r == 0), so that a finite-difference Jacobian is consistent with it too.

An expert would supply the analytic Jacobian (fun_jac, bc_jac), and we do: it is the
headline setting.  The same runs with scipy's default finite-difference Jacobian are shown
for comparison.

The start (identical for every solve)
-------------------------------------
The prolate spheroid of area 4 pi and reduced volume 0.9: semi-axes b (equatorial) and
c (polar) with b^2 c = 0.9 and area 4 pi (b = 0.77120..., c = 1.51323...).  Its meridian
r = b sin theta, z = c cos theta - c gives psi = atan2(c sin theta, b cos theta),
psi_s = b c / (b^2 cos^2 theta + c^2 sin^2 theta)^(3/2), and area, volume, energy of the
cap from the pole by quadrature; all are evaluated at the initial mesh nodes, which are
uniform in arclength (t).  gamma = 0, Sigma = -6, P = 12, L = the spheroid's meridian
length (3.68368...).  The start is built once, outside the timing.

What is timed
-------------
One call of solve_bvp (from the start above to the returned solution), in a warm
process: one untimed warm-up call, then the median of REPEATS calls timed with
time.perf_counter.  Options: tol (bc_tol = tol), max_nodes = MAX_NODES, the initial mesh of
M0 uniform nodes.  solve_bvp refuses tol < 100 eps = 2.2e-14 (it warns and raises tol to
that), so the row "1e-14" runs at 2.2e-14.

The error
---------
max over (Sigma, P, L, height, a, energy) of |x - ref| / max(|ref|, 1), against spindle's
own reference: tolerance 1e-13 on 16 segments (exactly what ``spindle bench`` uses as its
reference for this case).  spindle's 1e-13 solves on 8 and 16 segments agree to ~1e-14;
its 1e-12 solve is ~4e-13 from them, so errors below ~1e-13 cannot be resolved by the
reference better than that.
"""

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time
import warnings

import numpy as np
import scipy
from scipy.integrate import cumulative_simpson, solve_bvp
from scipy.optimize import brentq

NU = 0.9                      # reduced volume
AREA = 4 * math.pi            # total area (the unit)
VOLUME = NU * 4 * math.pi / 3  # total volume
TOLS = [1e-4, 1e-6, 1e-8, 1e-10, 1e-12, 1e-14]
M0 = 20                       # initial mesh nodes of the main table (uniform in t)
MAX_NODES = 100_000           # "large": beyond this SuperLU runs out of memory here
REPEATS = 5
THRESHOLDS = (1e-10, 1e-13, 1e-14)   # 1e-14 is at the reference's own accuracy

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
SPINDLE = os.path.join(ROOT, "target", "release", "spindle")

# spindle's reference (tolerance 1e-13, 16 segments), used if the binary is absent.
FALLBACK_REF = dict(tension=-5.105367638722102, pressure=11.34526141938243,
                    length=3.6198467578039413, height=2.858567951069491,
                    pole_slope=1.6303109701839822, energy=1.1896440328488815)
QUANTITIES = ["tension", "pressure", "length", "height", "pole_slope", "energy"]


# ---------------------------------------------------------------- the start (spheroid)
def spheroid_axes():
    """b (equatorial), c (polar) of the prolate spheroid with area 4 pi, b^2 c = NU."""
    def area(b):
        c = NU / b**2
        e = math.sqrt(1 - (b / c) ** 2)
        return 2 * math.pi * b * b * (1 + c / (b * e) * math.asin(e))
    b = brentq(lambda b: area(b) - AREA, 0.6, NU ** (1 / 3) - 1e-9, xtol=1e-15)
    return b, NU / b**2


def spheroid_start(m):
    """Initial mesh (m nodes, uniform in t = 2 s / L), state guess and parameters."""
    b, c = spheroid_axes()
    th = np.linspace(0, math.pi / 2, 4001)           # fine grid in the polar angle
    ds = np.sqrt((b * np.cos(th)) ** 2 + (c * np.sin(th)) ** 2)   # ds / dtheta
    s = cumulative_simpson(ds, x=th, initial=0)
    half = s[-1]
    r = b * np.sin(th)
    psi = np.arctan2(c * np.sin(th), b * np.cos(th))
    curv = b * c / ds**3                              # psi_s
    sin_over_r = np.where(th == 0, curv[0], np.sin(psi) / np.where(r == 0, 1, r))
    area = cumulative_simpson(2 * math.pi * r * ds, x=th, initial=0)
    vol = cumulative_simpson(math.pi * r**2 * np.sin(psi) * ds, x=th, initial=0)
    en = cumulative_simpson(0.125 * r * (curv + sin_over_r) ** 2 * ds, x=th, initial=0)
    t = np.linspace(0, 1, m)
    T = np.interp(t * half, s, th)                    # polar angle at the mesh nodes
    y = np.vstack([
        np.arctan2(c * np.sin(T), b * np.cos(T)),                       # psi
        b * c / ((b * np.cos(T)) ** 2 + (c * np.sin(T)) ** 2) ** 1.5,   # psi_s
        np.zeros(m),                                                    # gamma
        b * np.sin(T),                                                  # r
        c * np.cos(T) - c,                                              # z
        np.interp(T, th, area), np.interp(T, th, vol), np.interp(T, th, en),
    ])
    return t, y, np.array([-6.0, 12.0, 2 * half])


# ---------------------------------------------------------------- the BVP
def fun(x, y, p):
    """dy/dt = (L/2) f(y); at t = 0 the singular components take their limits."""
    sig, pr, length = p
    h = 0.5 * length
    psi, q, g, r, _z, _a, _v, _e = y
    sn, cs = np.sin(psi), np.cos(psi)
    pole = x == 0
    rr = np.where(pole, 1.0, r)      # keeps 0/0 out of the discarded pole values
    f1 = np.where(pole, 0.0, sn * cs / rr**2 - q * cs / rr + 0.5 * pr * r * cs + g * sn / rr)
    f2 = np.where(pole, sig, 0.5 * q * q - sn * sn / (2 * rr**2) + sig + pr * r * sn)
    f7 = np.where(pole, 0.0, 0.125 * r * (q + sn / rr) ** 2)
    return h * np.vstack([q, f1, f2, cs, -sn, 2 * math.pi * r, math.pi * r * r * sn, f7])


def fun_jac(x, y, p):
    """Analytic d(dy/dt)/dy (8, 8, m) and d(dy/dt)/dp (8, 3, m); pole limits at t = 0."""
    sig, pr, length = p
    h = 0.5 * length
    psi, q, g, r, _z, _a, _v, _e = y
    m = x.size
    sn, cs = np.sin(psi), np.cos(psi)
    pole = x == 0
    reg = ~pole
    rr = np.where(pole, 1.0, r)
    w = q + sn / rr
    J = np.zeros((8, 8, m))
    J[0, 1] = 1.0
    J[1, 0] = (cs * cs - sn * sn) / rr**2 + q * sn / rr - 0.5 * pr * r * sn + g * cs / rr
    J[1, 1] = -cs / rr
    J[1, 2] = sn / rr
    J[1, 3] = -2 * sn * cs / rr**3 + q * cs / rr**2 + 0.5 * pr * cs - g * sn / rr**2
    J[2, 0] = -sn * cs / rr**2 + pr * r * cs
    J[2, 1] = q
    J[2, 3] = sn * sn / rr**3 + pr * sn
    J[3, 0] = -sn
    J[4, 0] = -cs
    J[5, 3] = 2 * math.pi
    J[6, 0] = math.pi * r * r * cs
    J[6, 3] = 2 * math.pi * r * sn
    J[7, 0] = 0.25 * w * cs
    J[7, 1] = 0.25 * r * w
    J[7, 3] = 0.125 * w * w - 0.25 * w * sn / rr
    for i in (1, 2, 7):              # the limits are constants (gamma' -> Sigma) at t = 0
        J[i, :, pole] = 0.0
    J *= h
    f = fun(x, y, p)
    Jp = np.zeros((8, 3, m))
    Jp[1, 1] = h * np.where(reg, 0.5 * r * cs, 0.0)
    Jp[2, 0] = h
    Jp[2, 1] = h * np.where(reg, r * sn, 0.0)
    Jp[:, 2] = f / length            # d/dL of (L/2) f
    return J, Jp


def bc(ya, yb, p):
    return np.array([ya[0], ya[2], ya[3], ya[4], ya[5], ya[6], ya[7],
                     yb[0] - math.pi / 2, yb[2], 2 * yb[5] - AREA, 2 * yb[6] - VOLUME])


def bc_jac(ya, yb, p):
    Ja, Jb, Jp = np.zeros((11, 8)), np.zeros((11, 8)), np.zeros((11, 3))
    for row, col in enumerate((0, 2, 3, 4, 5, 6, 7)):
        Ja[row, col] = 1.0
    Jb[7, 0] = Jb[8, 2] = 1.0
    Jb[9, 5] = Jb[10, 6] = 2.0
    return Ja, Jb, Jp


def observables(sol):
    sig, pr, length = sol.p
    return dict(tension=sig, pressure=pr, length=length, height=-2 * sol.y[4, -1],
                pole_slope=sol.y[1, 0], energy=2 * sol.y[7, -1])


def error(obs, ref):
    e = {k: abs(obs[k] - ref[k]) / max(abs(ref[k]), 1.0) for k in QUANTITIES}
    worst = max(e, key=e.get)
    return e[worst], worst


# ---------------------------------------------------------------- running and timing
def solve(tol, m0, analytic, start_cache={}):
    if m0 not in start_cache:
        start_cache[m0] = spheroid_start(m0)
    x, y, p = start_cache[m0]
    kw = dict(fun_jac=fun_jac, bc_jac=bc_jac) if analytic else {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")   # tol < 100 eps warning; overflow in bad iterates
        with np.errstate(all="ignore"):
            return solve_bvp(fun, bc, x, y.copy(), p.copy(), tol=tol, bc_tol=tol,
                             max_nodes=MAX_NODES, **kw)


def measure(tol, m0, analytic, ref, repeats):
    """Warm-up solve, then the median wall time of `repeats` solves."""
    sol = solve(tol, m0, analytic)
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        sol = solve(tol, m0, analytic)
        times.append(time.perf_counter() - t0)
    err, worst = error(observables(sol), ref)
    return dict(tol=tol, m0=m0, analytic=analytic, nodes=sol.x.size, status=sol.status,
                converged=bool(sol.success), niter=sol.niter, seconds=float(np.median(times)),
                error=err, worst=worst)


def row(d):
    return (f"{d['tol']:8.0e} {d['m0']:5d} {d['nodes']:7d} {str(d['converged']):>9} "
            f"{d['status']:6d} {d['seconds']:11.3e} {d['error']:10.2e}  {d['worst']}")


HEADER = (f"{'tol':>8} {'m0':>5} {'nodes':>7} {'converged':>9} {'status':>6} "
          f"{'seconds':>11} {'error':>10}  worst")


# ---------------------------------------------------------------- spindle
def spindle_solve(tol, segments=None):
    cfg = f"[fixed]\nreduced_volume = {NU}\nforce = 0\n[solver]\ntolerance = {tol:g}\n"
    if segments:
        cfg += f"segments = {segments}\n"
    with tempfile.NamedTemporaryFile("w", suffix=".toml", delete=False) as f:
        f.write(cfg)
    try:
        out = subprocess.run([SPINDLE, "solve", f.name, "--json"], capture_output=True,
                             text=True, check=True).stdout
    finally:
        os.unlink(f.name)
    return json.loads(out)


def reference():
    if not os.access(SPINDLE, os.X_OK):
        print(f"# {SPINDLE} not found: using the stored reference values")
        return FALLBACK_REF
    ref = spindle_solve(1e-13, segments=16)
    assert ref["converged"]
    return {k: ref[k] for k in QUANTITIES}


def spindle_section(ref, scipy_best):
    print("\n== spindle on the same machine ==")
    cmd = [SPINDLE, "bench", "--quick", "--json"]
    runs = []
    for i in range(3):
        print(f"$ {' '.join(['target/release/spindle'] + cmd[1:])}   # run {i + 1}, case prolate-0.90")
        rows = [r for r in json.loads(subprocess.run(cmd, capture_output=True, text=True,
                                                     check=True).stdout)
                if r["case"] == "prolate-0.90"]
        for r in rows:
            print(f"  tolerance {r['tolerance']:6.0e}  seconds {r['seconds']:.3e}  "
                  f"error {r['error']:.2e} ({r['worst']})  converged {r['converged']}")
        runs.append(rows)
    # spindle's bench error is over (reduced_volume, length, height, pressure, tension,
    # force, energy); recompute it over this script's quantities (with the pole slope).
    print("\nspindle's error over this script's quantities (same reference), per tolerance:")
    ours = {}
    for r in runs[0]:
        e, w = error({k: spindle_solve(r["tolerance"])[k] for k in QUANTITIES}, ref)
        ours[r["tolerance"]] = e
        med = float(np.median([rr["seconds"] for run in runs for rr in run
                               if rr["tolerance"] == r["tolerance"]]))
        print(f"  tolerance {r['tolerance']:6.0e}  error {e:.2e} ({w})  "
              f"median seconds over the 3 benches {med:.3e}")
    # spindle at its smallest tolerance, 1e-13 (not in the bench): the solve's own
    # wall_seconds, median of 5 fresh processes (so colder than the bench's warm loop).
    walls = [spindle_solve(1e-13)["wall_seconds"] for _ in range(5)]
    e13, w13 = error({k: spindle_solve(1e-13)[k] for k in QUANTITIES}, ref)
    ours[1e-13] = e13
    print(f"  tolerance  1e-13  error {e13:.2e} ({w13}; the reference is this tolerance on 16 "
          f"segments)  spindle solve wall_seconds median of 5 processes {np.median(walls):.3e}")
    runs[0].append(dict(tolerance=1e-13, seconds=float(np.median(walls))))
    print()
    for thr, best in scipy_best.items():
        cands = [t for t, e in ours.items() if e <= thr]
        if not cands or best is None:
            print(f"error <= {thr:.0e}: not reached by "
                  f"{'spindle' if not cands else 'scipy'}; no ratio")
            continue
        t = max(cands)
        sec = float(np.median([rr["seconds"] for run in runs for rr in run
                               if rr["tolerance"] == t]))
        print(f"error <= {thr:.0e}: spindle tolerance {t:.0e}, {sec:.3e} s; scipy "
              f"{best['seconds']:.3e} s (tol {best['tol']:.0e}, m0 {best['m0']}); "
              f"ratio scipy/spindle = {best['seconds'] / sec:.0f}")


# ---------------------------------------------------------------- main
def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="fewer search points")
    ap.add_argument("--no-spindle", action="store_true", help="skip spindle's bench")
    args = ap.parse_args()

    print(f"python {sys.version.split()[0]}, numpy {np.__version__}, scipy {scipy.__version__}")
    ref = reference()
    print("reference (spindle, tolerance 1e-13, 16 segments):",
          ", ".join(f"{k} {v:.16g}" for k, v in ref.items()))
    b, c = spheroid_axes()
    x, y, p = spheroid_start(M0)
    t0 = time.perf_counter()
    for _ in range(20):
        spheroid_start(M0)
    t_start = (time.perf_counter() - t0) / 20
    print(f"start: spheroid b = {b:.12f}, c = {c:.12f}, L = {p[2]:.12f}, Sigma = -6, P = 12, "
          f"gamma = 0; building it takes {t_start:.1e} s (not timed below)")
    print(f"timing: warm-up call, then median of {REPEATS} solve_bvp calls; bc_tol = tol, "
          f"max_nodes = {MAX_NODES}; status 0 = converged, 1 = max_nodes exceeded, "
          f"2 = singular Jacobian")

    tables = {}
    for analytic in (True, False):
        name = "analytic fun_jac/bc_jac" if analytic else "finite-difference Jacobian (default)"
        print(f"\n== solve_bvp, {name}, initial mesh {M0} uniform nodes ==")
        print(HEADER)
        tables[analytic] = []
        for tol in TOLS:
            d = measure(tol, M0, analytic, ref, REPEATS)
            tables[analytic].append(d)
            print(row(d), flush=True)

    # The collocation order, from the main table: error ~ nodes^-order between the
    # converged rows (solve_bvp's collocation is 4th order; an order near 4 says the pole
    # limits cost no accuracy).
    rows = [d for d in tables[True] if d["converged"]]
    orders = [math.log(d0["error"] / d1["error"]) / math.log(d1["nodes"] / d0["nodes"])
              for d0, d1 in zip(rows, rows[1:])]
    print("observed order (error ~ nodes^-k) between successive converged rows: "
          + ", ".join(f"{k:.1f}" for k in orders))
    print("note: the rows that stop on max_nodes (status 1) are accurate anyway: solve_bvp's "
          "residual estimate has a round-off floor of ~1e-11 here (eps / h), so tol <= 1e-12 "
          "cannot be met however fine the mesh")

    # The cheapest settings: a grid over tol, the initial mesh and the Jacobian. One solve
    # each to find the error; the ones that reach error <= 1e-10 are then timed (warm-up +
    # median of REPEATS). tol below 1e-10 is not searched: the main table shows it only
    # costs more (and fails on max_nodes at 1e-12).
    print("\n== search for the cheapest settings (rows reaching error <= 1e-10, timed) ==")
    search_tols = [1e-5, 3e-6, 1e-6, 3e-7, 1e-7, 3e-8, 1e-8, 3e-9, 1e-9, 3e-10, 1e-10]
    search_m0 = [10, 20, 50, 100, 200, 400] if not args.quick else [20, 100]
    print(HEADER + "  jacobian")
    found = []
    for analytic in (True, False):
        for m0 in search_m0:
            for tol in search_tols:
                sol = solve(tol, m0, analytic)
                err, _ = error(observables(sol), ref)
                if sol.success and err <= 1e-10:
                    d = measure(tol, m0, analytic, ref, REPEATS)
                    found.append(d)
                    print(row(d) + ("  analytic" if analytic else "  fd"), flush=True)
    best = {}
    for thr in THRESHOLDS:
        ok = [d for d in found if d["converged"] and d["error"] <= thr]
        best[thr] = min(ok, key=lambda d: d["seconds"]) if ok else None
    # Also from the main table: the loosest tol that reaches the threshold (what a user
    # sweeping tol by decades from the default mesh would find).
    print()
    for thr in THRESHOLDS:
        main_ok = [d for d in tables[True] if d["converged"] and d["error"] <= thr]
        if main_ok:
            d = main_ok[0]
            print(f"main table, error <= {thr:.0e}: tol {d['tol']:.0e}, {d['nodes']} nodes, "
                  f"{d['seconds']:.3e} s (error {d['error']:.2e})")
        else:
            print(f"main table, error <= {thr:.0e}: not reached")
        d = best[thr]
        if d:
            print(f"CHEAPEST to error <= {thr:.0e}: {d['seconds']:.3e} s "
                  f"(tol {d['tol']:.0e}, initial mesh {d['m0']}, "
                  f"{'analytic' if d['analytic'] else 'fd'} Jacobian, {d['nodes']} nodes, "
                  f"error {d['error']:.2e} in {d['worst']})")
        else:
            print(f"CHEAPEST to error <= {thr:.0e}: not reached by any setting searched")
    print("(CHEAPEST is the minimum over the search grid, chosen knowing the error: a user "
          "cannot pick it in advance; at tol ~1e-10 the time also depends on how many Newton "
          "Jacobians solve_bvp happens to need on the final mesh near round-off, 1 to 4)")

    if not args.no_spindle and os.access(SPINDLE, os.X_OK):
        spindle_section(ref, best)


if __name__ == "__main__":
    main()
