#!/usr/bin/env python3
"""Independent symbolic derivation of the pole series of the axisymmetric
vesicle shape equations (kappa = 1), with reference numbers for a Rust test.

Run from the repository root:

    python3 validation/series_reference/pole_series.py

(needs sympy >= 1.12 + mpmath; about 9 minutes on one core).  It writes
``validation/series_reference/pole_series_reference.json`` next to itself and
prints the symbolic coefficients, the log-power table and the residual checks.

System (arclength s >= 0 from the pole, L = ln s):

    psi_ss  = sin(psi)cos(psi)/r^2 - psi_s cos(psi)/r + (P/2) r cos(psi)
              + gamma sin(psi)/r - eta cos(psi)/r                         (E1)
    gamma_s = (psi_s - C0)^2/2 - sin(psi)^2/(2 r^2) + Sigma + P r sin(psi) (E2)
    r_s = cos(psi),  z_s = -sin(psi)                                       (E3)

with psi(0) = gamma(0) = r(0) = z(0) = 0, and the quadratures
A = int 2 pi r,  V = int pi r^2 sin(psi),  E = (1/8) int r (psi_s + sin(psi)/r - C0)^2.

Method
------
Every quantity is a finite sum  sum_{k,j} c_{kj} s^k L^j.  Such a series is
stored as a dict {(k, j): c} together with ``prec``: every term with k <= prec
is exact, nothing is claimed about k > prec.  Products, sin/cos, 1/(1+rho),
d/ds (s^k L^j -> s^(k-1)(k L^j + j L^(j-1))) and int_0^s propagate ``prec``
rigorously, so every coefficient the script uses is known to be complete.

For every order k = 1, 2, ..., 7 (even orders included, to *test* the parity
claim rather than assume it):
  * r  = int_0^s cos(psi)                         (needs psi through k-2)
  * gamma = int_0^s [RHS of E2]                   (needs psi through k-2 here)
  * psi_k(L) = sum_{j<=k+3} c_j L^j  with unknown c_j; the coefficient of s^k
    in s^2*(E1) must vanish identically in L -> linear system for c_j (checked
    to be linear, consistent and of full rank; at k = 1 the L^0 coefficient is
    the free constant a, which is the only kernel direction).
(At k = 1, r = s + O(s^3) is used; r_1 = 1 is forced because d/ds[s p(L)] =
p + p' = cos(0) = 1 has p = 1 as its only polynomial solution.)
After psi through s^7 is known, gamma, r, z, A, V, E are obtained by the
quadratures to the maximal order fixed by psi through s^7.

Checks: dHam/ds = 0 identically under E1-E3; the truncated series are
substituted back into E1, E2, E3 and Ham (as exact finite sums) and the
leading non-vanishing order of every residual is reported; finally, for each
parameter set the ODE is integrated numerically (mpmath Taylor integrator)
from s0 = 1e-3 and compared with the series at s = 0.01 and 0.05 (and the
symbolic coefficients evaluated at each parameter set are checked to equal,
exactly, those of the same recursion run with numbers through s^13).
"""

import json
import math
import os
import sys
import time

import mpmath as mp
import sympy as sp

a, eta, Sigma, P, C0 = sp.symbols("a eta Sigma P C0", real=True)
PARAMS = (a, eta, Sigma, P, C0)

K_PSI = 7          # psi is derived through s^7 (by definition of the task)
JEXTRA = 3         # ansatz for psi_k allows L powers up to k + JEXTRA
CHECK_PREC = 11    # truncated series are regarded as exact through s^CHECK_PREC
                   # when substituted back (enough to expose every leading residual)


# --------------------------------------------------------------------------
# Coefficient domain.  The order-by-order solve uses plain sympy expressions
# (it needs the unknowns c_j); the back-substitution checks, which multiply
# large polynomials, switch to the sparse polynomial ring
# QQ[a, eta, Sigma, P, C0, pi] (pi treated as an indeterminate, which is
# stronger than needed).  Both are exact.
# --------------------------------------------------------------------------
RING = None


def use_ring(on):
    global RING
    RING = sp.ring(list(PARAMS) + [sp.pi], sp.QQ)[0] if on else None


def cf(x):
    """a constant converted into the current coefficient domain."""
    return sp.sympify(x) if RING is None else RING(sp.sympify(x))


def to_ring(series):
    return LS({key: RING(c) for key, c in series.t.items()}, series.prec)


def as_expr(c):
    return c.as_expr() if RING is not None and not isinstance(c, sp.Basic) else c


# --------------------------------------------------------------------------
# Truncated log-power series
# --------------------------------------------------------------------------
class LS:
    """sum_{(k,j)} c[(k,j)] s^k (ln s)^j, exact for all k <= prec."""

    def __init__(self, terms, prec):
        d = {}
        for (k, j), c in terms.items():
            if k <= prec:
                c = sp.expand(c) if RING is None else c
                if c != 0:
                    d[(k, j)] = c
        self.t = d
        self.prec = prec

    # lower bound on the valuation (lowest power of s actually present)
    def val(self):
        ks = [k for (k, _) in self.t]
        return min(ks) if ks else self.prec + 1

    def __add__(self, o):
        if not isinstance(o, LS):
            o = const(o, self.prec)
        p = min(self.prec, o.prec)
        d = dict()
        for src in (self.t, o.t):
            for key, c in src.items():
                d[key] = d.get(key, 0) + c
        return LS(d, p)

    __radd__ = __add__

    def __neg__(self):
        return LS({key: -c for key, c in self.t.items()}, self.prec)

    def __sub__(self, o):
        return self + (-o)

    def __rsub__(self, o):
        return (-self) + o

    def __mul__(self, o):
        if not isinstance(o, LS):  # constant factor
            o = cf(o)
            return LS({key: o * c for key, c in self.t.items()}, self.prec)
        p = min(self.prec + o.val(), o.prec + self.val())
        acc = {}
        for (k1, j1), c1 in self.t.items():
            for (k2, j2), c2 in o.t.items():
                if k1 + k2 <= p:
                    acc.setdefault((k1 + k2, j1 + j2), []).append(c1 * c2)
        if RING is None:
            return LS({key: sp.Add(*v) for key, v in acc.items()}, p)
        return LS({key: sum(v[1:], v[0]) for key, v in acc.items()}, p)

    __rmul__ = __mul__

    def shift(self, n):
        """multiply by s^n (exact)."""
        return LS({(k + n, j): c for (k, j), c in self.t.items()}, self.prec + n)

    def deriv(self):
        acc = {}
        for (k, j), c in self.t.items():
            if k != 0:
                acc[(k - 1, j)] = acc.get((k - 1, j), 0) + k * c
            if j != 0:
                acc[(k - 1, j - 1)] = acc.get((k - 1, j - 1), 0) + j * c
        return LS(acc, self.prec - 1)

    def integ(self):
        """int_0^s; needs every power k >= 0 so that the lower limit vanishes."""
        acc = {}
        for (m, j), c in self.t.items():
            assert m >= 0, "int_0^s of s^%d L^%d diverges" % (m, j)
            n = m + 1
            # int_0^s t^m ln(t)^j dt = s^n sum_i (-1)^i j!/(j-i)! L^(j-i) / n^(i+1)
            for i in range(j + 1):
                coef = sp.Integer(-1) ** i * sp.factorial(j) / sp.factorial(j - i)
                coef = cf(coef / sp.Integer(n) ** (i + 1))
                acc[(n, j - i)] = acc.get((n, j - i), 0) + coef * c
        return LS(acc, self.prec + 1)

    def subs(self, rep):
        return LS({key: c.subs(rep) for key, c in self.t.items()}, self.prec)

    def coeff_poly(self, k, Lsym):
        """coefficient of s^k as a polynomial in the symbol Lsym."""
        assert k <= self.prec, "order %d not exact (prec %d)" % (k, self.prec)
        return sp.expand(sum(c * Lsym ** j for (kk, j), c in self.t.items() if kk == k))

    def truncated(self, kmax, prec):
        """the finite sum of terms with k <= kmax, regarded as an exact function
        (terms above kmax are exactly zero) and carried to order prec."""
        assert kmax <= self.prec
        return LS({key: c for key, c in self.t.items() if key[0] <= kmax}, prec)

    def orders(self):
        return sorted({k for (k, _) in self.t})

    def maxlog(self, k):
        js = [j for (kk, j) in self.t if kk == k]
        return max(js) if js else None


def const(c, prec):
    return LS({(0, 0): cf(c)}, prec)


def _power_series(f, coeffs, target):
    """sum_n coeffs[n] f^n for f of valuation v >= 1 (coeffs: dict n -> number),
    claimed exact through s^target.  All powers with n*v <= target are kept;
    the dropped ones have valuation > target."""
    v = f.val()
    assert v >= 1, "composition needs f(0) = 0"
    res = const(sp.Integer(0), 10 ** 6)
    fn = const(sp.Integer(1), 10 ** 6)  # f^0, exact
    n = 0
    while n * v <= target:
        if coeffs.get(n, 0) != 0:
            res = res + fn * coeffs[n]
        n += 1
        fn = fn * f
    assert res.prec >= target, (res.prec, target)
    return LS(res.t, target)


_CACHE = {}


def _cached(fun):
    """memoise sin/cos/1/(1+x) per series object (the object is kept alive in
    the cache, so its id cannot be reused)."""
    def wrapper(f):
        key = (fun.__name__, id(f), RING is None)
        if key not in _CACHE:
            _CACHE[key] = (f, fun(f))
        return _CACHE[key][1]
    wrapper.__name__ = fun.__name__
    return wrapper


@_cached
def ls_sin(f, nmax=60):
    return _power_series(f, {n: sp.Integer(-1) ** ((n - 1) // 2) / sp.factorial(n)
                             for n in range(1, nmax, 2)}, f.prec)


@_cached
def ls_cos(f, nmax=60):
    # cos f = 1 - f^2/2 + ...: exact through f.prec + val(f)
    return _power_series(f, {n: sp.Integer(-1) ** (n // 2) / sp.factorial(n)
                             for n in range(0, nmax, 2)}, f.prec + f.val())


@_cached
def ls_inv1p(rho, nmax=60):
    """1/(1+rho), val(rho) >= 1."""
    return _power_series(rho, {n: sp.Integer(-1) ** n for n in range(0, nmax)}, rho.prec)


# --------------------------------------------------------------------------
# The equations
# --------------------------------------------------------------------------
def r_from_psi(psi):
    return ls_cos(psi).integ()


def z_from_psi(psi):
    return (-ls_sin(psi)).integ()


def u_from_r(r):
    """r = s (1 + rho);  returns u = s / r = 1/(1+rho)."""
    rho = r.shift(-1) - 1
    assert rho.val() >= 1
    return ls_inv1p(rho)


def gamma_rhs(psi, r):
    """RHS of E2."""
    sn = ls_sin(psi)
    u = u_from_r(r)
    sin_over_r = (sn * u).shift(-1)
    dpsi = psi.deriv()
    return (dpsi - C0) * (dpsi - C0) * sp.Rational(1, 2) \
        - sin_over_r * sin_over_r * sp.Rational(1, 2) + Sigma + P * r * sn


def gamma_from(psi, r):
    return gamma_rhs(psi, r).integ()


def E1_times_s2(psi, gamma, r):
    """s^2 * (psi_ss - RHS(E1)), written without negative powers of s."""
    sn, cs = ls_sin(psi), ls_cos(psi)
    u = u_from_r(r)
    d1 = psi.deriv()
    d2 = d1.deriv()
    return d2.shift(2) + (u * cs * d1).shift(1) - u * u * sn * cs \
        - (P / 2) * (r * cs).shift(2) - (u * gamma * sn).shift(1) \
        + eta * (u * cs).shift(1)


def E1_residual(psi, gamma, r):
    """psi_ss - RHS(E1) itself."""
    return E1_times_s2(psi, gamma, r).shift(-2)


def E2_residual(psi, gamma, r):
    return gamma.deriv() - gamma_rhs(psi, r)


def E3r_residual(psi, r):
    return r.deriv() - ls_cos(psi)


def E3z_residual(psi, z):
    return z.deriv() + ls_sin(psi)


def hamiltonian(psi, gamma, r):
    sn, cs = ls_sin(psi), ls_cos(psi)
    u = u_from_r(r)
    d1 = psi.deriv()
    sin_over_r = (sn * u).shift(-1)
    return r * (d1 * d1 - sin_over_r * sin_over_r) * sp.Rational(1, 2) \
        - (C0 ** 2 / 2) * r + C0 * sn - Sigma * r - (P / 2) * r * r * sn \
        + gamma * cs + eta * sn


def quadratures(psi, r):
    sn = ls_sin(psi)
    u = u_from_r(r)
    area = (2 * sp.pi * r).integ()
    volume = (sp.pi * r * r * sn).integ()
    energy = energy_integrand(psi, r).integ()
    return area, volume, energy


def energy_integrand(psi, r):
    bracket = psi.deriv() + (ls_sin(psi) * u_from_r(r)).shift(-1) - C0
    return sp.Rational(1, 8) * r * bracket * bracket


def check_hamiltonian_conservation():
    """dHam/ds with psi_ss, gamma_s, r_s from E1-E3 (symbols, no series)."""
    ps, pss, g, rr = sp.symbols("psi psi_s gamma r")
    H = rr / 2 * (pss ** 2 - sp.sin(ps) ** 2 / rr ** 2) - C0 ** 2 * rr / 2 \
        + C0 * sp.sin(ps) - Sigma * rr - P / 2 * rr ** 2 * sp.sin(ps) \
        + g * sp.cos(ps) + eta * sp.sin(ps)
    psi_ss = sp.sin(ps) * sp.cos(ps) / rr ** 2 - pss * sp.cos(ps) / rr \
        + P / 2 * rr * sp.cos(ps) + g * sp.sin(ps) / rr - eta * sp.cos(ps) / rr
    gamma_s = (pss - C0) ** 2 / 2 - sp.sin(ps) ** 2 / (2 * rr ** 2) + Sigma \
        + P * rr * sp.sin(ps)
    r_s = sp.cos(ps)
    dH = sp.diff(H, ps) * pss + sp.diff(H, pss) * psi_ss + sp.diff(H, g) * gamma_s \
        + sp.diff(H, rr) * r_s
    return sp.simplify(sp.expand(dH))


# --------------------------------------------------------------------------
# Order-by-order solution for psi
# --------------------------------------------------------------------------
def solve_psi(kmax, params=None, verbose=True):
    """psi through s^kmax.  params: optional dict substituting numbers."""
    Lsym = sp.Symbol("L")
    psi = LS({}, 0)  # psi(0) = 0, nothing else known yet
    log = []
    for k in range(1, kmax + 1):
        J = k + JEXTRA
        cs = sp.symbols("c0:%d" % (J + 1))
        unknowns = list(cs)
        ans = {(k, j): cs[j] for j in range(J + 1)}
        if k == 1:  # normalisation: coefficient of s^1 L^0 is a
            a_val = a if params is None else params[a]
            ans[(1, 0)] = a_val
            unknowns = list(cs[1:])
        trial = LS(dict(list(psi.t.items()) + list(ans.items())), k)
        r = r_from_psi(psi) if k > 1 else LS({(1, 0): 1}, 2)
        gam = gamma_from(psi, r) if k > 1 else LS({}, 0)
        res = E1_times_s2(trial, gam, r)
        if params is not None:
            res = res.subs(params)
        assert res.prec >= k, (k, res.prec)
        for m in range(-5, k):          # lower orders were solved before
            assert res.coeff_poly(m, Lsym) == 0, ("lower order residual", m)
        poly = sp.Poly(res.coeff_poly(k, Lsym), Lsym)
        eqs = [c for c in poly.all_coeffs() if c != 0]
        if eqs:
            A, b = sp.linear_eq_to_matrix(eqs, unknowns)   # raises if nonlinear
            aug = A.row_join(b)
            rank_A = A.rank()
            assert rank_A == aug.rank(), "inconsistent: raise JEXTRA"
            assert rank_A == len(unknowns), "non-unique solution at order %d" % k
            sol = sp.solve(eqs, unknowns, dict=True)
            assert len(sol) == 1
            sol = sol[0]
        else:
            sol = {}
        for c in unknowns:
            sol.setdefault(c, sp.Integer(0))
        newterms = {key: sp.expand(sp.sympify(v).subs(sol)) for key, v in ans.items()}
        for (kk, j), v in newterms.items():
            if v != 0 and j >= J:
                raise RuntimeError("log-power bound reached at order %d" % k)
        psi = LS(dict(list(psi.t.items()) + list(newterms.items())), k)
        if params is not None:
            psi = psi.subs(params)
        log.append((k, psi.maxlog(k)))
        if verbose:
            print("  psi_%d: max ln-power %s" % (k, psi.maxlog(k)), flush=True)
    return psi


def all_series(psi):
    r = r_from_psi(psi)
    gam = gamma_from(psi, r)
    z = z_from_psi(psi)
    area, volume, energy = quadratures(psi, r)
    return dict(psi=psi, gamma=gam, r=r, z=z, area=area, volume=volume, energy=energy)


def leading(series):
    """(k, max L power j, factored coefficient of s^k L^j) for the lowest
    non-zero order k of a residual."""
    ks = series.orders()
    if not ks:
        return None
    k = ks[0]
    j = series.maxlog(k)
    return k, j, sp.factor(as_expr(series.t[(k, j)]))


# --------------------------------------------------------------------------
# Numerics
# --------------------------------------------------------------------------
NAMES = ["psi", "gamma", "r", "z", "area", "volume", "energy"]

CASES = [
    {"a": "1.3", "eta": "0.0", "sigma": "-5.1", "pressure": "11.3", "c0": "0.0"},
    {"a": "0.7", "eta": "2.5", "sigma": "8.0", "pressure": "-20.0", "c0": "0.0"},
    {"a": "1.1", "eta": "-1.2", "sigma": "-3.0", "pressure": "6.0", "c0": "1.5"},
    {"a": "2.0", "eta": "5.26", "sigma": "23.6", "pressure": "-42.11", "c0": "-0.8"},
]


def case_subs(case):
    return {a: sp.Rational(case["a"]), eta: sp.Rational(case["eta"]),
            Sigma: sp.Rational(case["sigma"]), P: sp.Rational(case["pressure"]),
            C0: sp.Rational(case["c0"])}


def num17(x):
    """nearest binary64 (17 significant digits identify it exactly)."""
    return float(mp.mpf(x))


def eval_series(terms, s, kmax):
    L = mp.log(s)
    return sum((mp.mpf(c) * s ** k * L ** j for (k, j), c in terms.items()
                if k <= kmax), mp.mpf(0))


def coef_num(c):
    if c.is_Rational:
        return mp.mpf(c.p) / mp.mpf(c.q)
    return mp.mpf(str(sp.N(c, 70)))


def ode_check(case, series_num, s0, s_list, dps=30):
    """integrate E1-E3 + quadratures numerically from s0 with series data."""
    mp.mp.dps = dps
    sub = case_subs(case)
    av, ev, sv, pv, cv = [mp.mpf(sub[x].p) / sub[x].q for x in PARAMS]

    def val(name, s, kmax=99, deriv=False):
        t = series_num[name]
        L = mp.log(s)
        if not deriv:
            return sum(coef_num(c) * s ** k * L ** j for (k, j), c in t.items() if k <= kmax)
        return sum(coef_num(c) * (k * s ** (k - 1) * L ** j +
                                  (j * s ** (k - 1) * L ** (j - 1) if j else 0))
                   for (k, j), c in t.items() if k <= kmax)

    y0 = [val("psi", s0), val("psi", s0, deriv=True), val("gamma", s0), val("r", s0),
          val("z", s0), val("area", s0), val("volume", s0), val("energy", s0)]

    def f(s, y):
        ps, dps_, g, r, z, A, V, E = y
        sn, cs = mp.sin(ps), mp.cos(ps)
        pss = sn * cs / r ** 2 - dps_ * cs / r + pv / 2 * r * cs + g * sn / r - ev * cs / r
        gs = (dps_ - cv) ** 2 / 2 - sn ** 2 / (2 * r ** 2) + sv + pv * r * sn
        return [dps_, pss, gs, cs, -sn, 2 * mp.pi * r, mp.pi * r ** 2 * sn,
                r * (dps_ + sn / r - cv) ** 2 / 8]

    sol = mp.odefun(f, mp.mpf(s0), y0, tol=mp.mpf(10) ** (-25), degree=20)
    return {s: sol(mp.mpf(s)) for s in s_list}


# --------------------------------------------------------------------------
def main():
    here = os.path.dirname(os.path.abspath(__file__))
    t0 = time.time()
    Lsym = sp.Symbol("L")

    print("dHam/ds under E1-E3 =", check_hamiltonian_conservation())

    print("solving for psi order by order (symbolic) ...", flush=True)
    psi = solve_psi(K_PSI)
    S = all_series(psi)
    precs = {n: S[n].prec for n in NAMES}
    print("orders known exactly from psi through s^%d:" % K_PSI, precs)

    # parity and log-power table
    print("\nnon-zero orders and max ln-power per order:")
    table = {}
    for n in NAMES:
        table[n] = {k: S[n].maxlog(k) for k in S[n].orders()}
        print("  %-7s %s" % (n, table[n]))
    parity = {"psi": 1, "gamma": 1, "r": 1, "z": 0, "area": 0, "volume": 0, "energy": 0}
    for n, par in parity.items():
        assert all(k % 2 == par for k in S[n].orders()), ("parity", n)
    print("parity claims verified (psi, gamma, r odd; z, A, V, E even)")

    leading_sym = {}
    for n, k in [("psi", 1), ("psi", 3), ("gamma", 1), ("gamma", 3), ("r", 3), ("z", 2),
                 ("area", 2), ("volume", 4), ("energy", 2)]:
        poly = sp.Poly(S[n].coeff_poly(k, Lsym), Lsym)
        leading_sym["%s_%d" % (n, k)] = {
            "L^%d" % m[0]: str(sp.factor(c)) for m, c in zip(poly.monoms(), poly.coeffs())}
    print("\nsymbolic coefficients (polynomials in L = ln s):")
    sym_out = {}
    for n in NAMES:
        sym_out[n] = {}
        for k in S[n].orders():
            cpoly = S[n].coeff_poly(k, Lsym)
            sym_out[n][k] = str(sp.collect(cpoly, Lsym))
            if k <= 3:
                print("  %s_%d = %s" % (n, k, sp.collect(cpoly, Lsym, sp.factor)))

    # ------------------------------------------------------------------
    # Residual checks with the truncated finite sums regarded as exact.
    # Two truncation schemes are checked: "brief" and "maximal".
    schemes = {
        "brief": dict(psi=7, gamma=7, r=7, z=8, area=8, volume=9, energy=8),
        "maximal": dict(psi=7, gamma=7, r=9, z=8, area=10, volume=10, energy=8),
    }
    residuals = {}
    use_ring(True)
    for sch, tr in schemes.items():
        T = {n: to_ring(S[n].truncated(tr[n], CHECK_PREC)) for n in NAMES}
        R = {
            "E1 (psi_ss - rhs)": E1_residual(T["psi"], T["gamma"], T["r"]),
            "E2 (gamma_s - rhs)": E2_residual(T["psi"], T["gamma"], T["r"]),
            "E3 (r_s - cos psi)": E3r_residual(T["psi"], T["r"]),
            "E3 (z_s + sin psi)": E3z_residual(T["psi"], T["z"]),
            "Ham": hamiltonian(T["psi"], T["gamma"], T["r"]),
            "A_s - 2 pi r": T["area"].deriv() - 2 * sp.pi * T["r"],
            "V_s - pi r^2 sin psi": T["volume"].deriv() - sp.pi * T["r"] * T["r"] * ls_sin(T["psi"]),
            "E_s - integrand": T["energy"].deriv() - energy_integrand(T["psi"], T["r"]),
        }
        residuals[sch] = {}
        print("\nresiduals, truncation scheme '%s' %s:" % (sch, tr))
        for name, res in R.items():
            ld = leading(res)
            if ld is None:
                txt = "zero through s^%d" % res.prec
                residuals[sch][name] = {"leading_k": None, "exact_through": res.prec}
            else:
                k, j, c = ld
                txt = "O(s^%d ln^%d s), coefficient of s^%d ln^%d s: %s" % (k, j, k, j, c)
                residuals[sch][name] = {"leading_k": k, "max_log_power": j,
                                        "exact_through": res.prec,
                                        "coefficient_of_top_log_power": str(c)}
            print("  %-22s %s" % (name, txt), flush=True)

    use_ring(False)

    # ------------------------------------------------------------------
    # Numbers
    out = {
        "description": (
            "Pole series of the axisymmetric shape equations (kappa=1), derived "
            "independently with sympy by validation/series_reference/pole_series.py. "
            "Entry {k, j, c} means c * s^k * (ln s)^j. psi_s is d/ds of the truncated psi series."),
        "equations": {
            "E1": "psi_ss = sin(psi)cos(psi)/r^2 - psi_s cos(psi)/r + (P/2) r cos(psi) + gamma sin(psi)/r - eta cos(psi)/r",
            "E2": "gamma_s = (psi_s - C0)^2/2 - sin(psi)^2/(2 r^2) + Sigma + P r sin(psi)",
            "E3": "r_s = cos(psi), z_s = -sin(psi)",
            "quadratures": "area = int 2 pi r, volume = int pi r^2 sin(psi), energy = (1/8) int r (psi_s + sin(psi)/r - C0)^2",
            "initial": "psi = gamma = r = z = area = volume = energy = 0 at s = 0; coefficient of s^1 (ln s)^0 in psi is a",
        },
        "truncation_schemes": {
            "brief": schemes["brief"],
            "maximal": schemes["maximal"],
            "note": ("'coefficients' lists every term through the maximal scheme (all are "
                     "fixed by psi through s^7). The 'brief' scheme drops r_9, area_10, volume_10; "
                     "filter by k to get it. 'values_brief' and 'values_maximal' evaluate the two."),
        },
        "exact_orders_available": precs,
        "max_log_power": {n: {str(k): j for k, j in table[n].items()} for n in NAMES},
        "residual_leading_orders": residuals,
        "leading_symbolic": leading_sym,
        "symbolic_coefficients": {n: {str(k): v for k, v in sym_out[n].items()} for n in NAMES},
        "cases": [],
    }
    mp.mp.dps = 50
    for case in CASES:
        sub = case_subs(case)
        entry = {"params": {k: float(v) for k, v in case.items()}, "coefficients": {}}
        exact = {}
        for n in NAMES:
            lst = []
            exact[n] = {}
            for (k, j) in sorted(S[n].t):
                if k > schemes["maximal"][n]:
                    continue
                c = sp.expand(S[n].t[(k, j)].subs(sub))
                if c == 0:
                    continue
                exact[n][(k, j)] = c
                lst.append({"k": k, "j": j, "c": num17(coef_num(c))})
            entry["coefficients"][n] = lst
        for sch in ("brief", "maximal"):
            vals = {}
            for s_str in ("0.01", "0.05"):
                s = mp.mpf(s_str)
                L = mp.log(s)
                v = {}
                for n in NAMES:
                    v[n] = num17(sum((coef_num(c) * s ** k * L ** j
                                      for (k, j), c in exact[n].items()
                                      if k <= schemes[sch][n]), mp.mpf(0)))
                v["psi_s"] = num17(sum((coef_num(c) * (k * s ** (k - 1) * L ** j +
                                                       j * s ** (k - 1) * L ** (j - 1))
                                        for (k, j), c in exact["psi"].items()), mp.mpf(0)))
                vals[s_str] = {key: v[key] for key in
                               ["psi", "psi_s", "gamma", "r", "z", "area", "volume", "energy"]}
            entry["values_" + sch] = vals
        out["cases"].append(entry)
        exact_by_case = exact
        case["_exact"] = exact_by_case

    # ------------------------------------------------------------------
    # Independent numerical cross-check: high-order numeric series from the
    # same recursion (parameters substituted first) -> initial data at s0,
    # then a high-precision ODE integration out to 0.01 and 0.05.
    print("\nnumerical ODE cross-check (series at s0=1e-3 -> mpmath odefun):", flush=True)
    xcheck = []
    for idx, case in enumerate(CASES):
        sub = case_subs(case)
        kx = 13
        psi_hi = solve_psi(kx, params=sub, verbose=False)
        Shi = {n: ser.subs(sub) for n, ser in all_series(psi_hi).items()}
        hi = {n: Shi[n].t for n in NAMES}
        # the symbolic coefficients, evaluated at this parameter set, must
        # coincide exactly with the ones of the numeric recursion
        for n in NAMES:
            kmax = schemes["maximal"][n]
            lo = {key: c for key, c in hi[n].items() if key[0] <= kmax}
            assert set(lo) == set(case["_exact"][n]), (idx, n)
            for key, c in lo.items():
                assert sp.simplify(c - case["_exact"][n][key]) == 0, (idx, n, key)
        print("  case %d: symbolic coefficients == numeric recursion (exact)" % idx)
        sols = ode_check(case, hi, 1e-3, [0.01, 0.05])
        mp.mp.dps = 30
        row = {"case": idx}
        for s, y in sols.items():
            names8 = ["psi", "psi_s", "gamma", "r", "z", "area", "volume", "energy"]
            ser = out["cases"][idx]["values_maximal"]["%.2f" % s]
            diffs = {nm: float(abs(y[i] - mp.mpf(ser[nm]))) for i, nm in enumerate(names8)}
            # also the high-order series itself (k <= 13) vs ODE
            L = mp.log(mp.mpf(s))
            hi_vals = {}
            for nm in NAMES:
                hi_vals[nm] = sum(coef_num(c) * mp.mpf(s) ** k * L ** j
                                  for (k, j), c in hi[nm].items() if k <= Shi[nm].prec)
            hi_vals["psi_s"] = sum(coef_num(c) * (k * mp.mpf(s) ** (k - 1) * L ** j +
                                                  j * mp.mpf(s) ** (k - 1) * L ** (j - 1))
                                   for (k, j), c in hi["psi"].items()
                                   if k <= Shi["psi"].prec)
            diffs_hi = {nm: float(abs(y[i] - hi_vals[nm])) for i, nm in enumerate(names8)
                        if nm in hi_vals}
            row["s=%g" % s] = {"ode_values": {nm: float(y[i]) for i, nm in enumerate(names8)},
                               "|ode - series(maximal)|": diffs,
                               "|ode - series(order %d psi)|" % kx: diffs_hi}
            print("  case %d s=%g  max|ode-series7| = %.3e   max|ode-series13| = %.3e"
                  % (idx, s, max(diffs.values()), max(diffs_hi.values())), flush=True)
        xcheck.append(row)
    out["ode_crosscheck"] = {
        "method": ("numeric series with psi through s^13 (same recursion, parameters "
                   "substituted) gives initial data at s0 = 1e-3; mpmath.odefun (Taylor, "
                   "tol 1e-25, 30 digits) integrates E1-E3 + quadratures to s = 0.01, 0.05; "
                   "'ode_values' is that numerical solution (accurate to ~1e-20, it is the TRUE "
                   "solution, not a truncated series); differences from the s^7 series "
                   "(maximal scheme) and from the s^13 series are listed"),
        "results": xcheck,
    }
    for case in CASES:
        case.pop("_exact", None)

    path = os.path.join(here, "pole_series_reference.json")
    with open(path, "w") as fh:
        json.dump(out, fh, indent=1)
    print("\nwrote", path, "in %.1f s" % (time.time() - t0))


if __name__ == "__main__":
    sys.setrecursionlimit(10000)
    main()
