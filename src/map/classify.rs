//! What kind of shape a solved shape is, for the spindle map (the paper's Section
//! "Numerical mapping of spindle shapes").
//!
//! # Signs
//! spindle's meridional curvature is the paper's own `c1 = -psi_s` (Eq. `eq principal
//! curvatures tilt angle`), negative on a sphere (`c1 = -1`). The paper's Section IV calls a
//! meridian "with positive meridional curvature only (`c1 > 0` for all `s`)" what is convex, so
//! that section uses the opposite sign (one of the paper's slips, README). Here, in spindle's
//! sign:
//!
//! * **convex**: `c1 < 0` on the whole contour (`max c1 < 0`);
//! * the paper's "concavity of `c1` at the equator" is the sign of `d^2 c1 / ds^2` at
//!   `s = L/2`: negative for a prolate (its meridian flattest at the equator: row d has
//!   `-3.08`), positive for a spindle (a lemon: curvature largest at the equator, flanks
//!   straighter towards the pointed poles: row c has `+0.35`).
//!
//! # Classes
//! * `convex`: as above.
//! * `spindle`: convex, pulled (`force` above the solve's noise: `> 1e3 * tolerance`) and
//!   `d^2 c1/ds^2 > 0` at the equator. The paper: "spindle shapes occur beyond or at points where
//!   the concavity of the meridional curvature `c1` changes sign at the equator", on convex
//!   branches of tensile pole force.
//! * `dimpled`: concave (`c1 > 0`) at a pole and convex everywhere else on its half (the
//!   paper's "dimpled regions at the poles only").
//! * `tether`: pulled, not convex, with a thin tip: the meridian's inflection nearest a pole
//!   (where the pointed tip's convex curvature gives way to the concave flare into the body)
//!   lies at a radius below `tether_radius`, and the pole is the top of its half (the meridian
//!   descends from it all the way to the equator, `0 < psi < pi`): a tube, not the small
//!   pointed nub a pull raises at the bottom of a dimple. On a tube that radius is the tube's
//!   (row b: `0.047`, against `1 / sqrt(2 Sigma) = 0.048`); with a neck (row a), the neck's.
//! * `self_contact`: the meridian touches itself or the axis ([`crate::contact`]).
//!
//! The curvature is examined on the computed contour, from the pole offset `s0` to `L - s0`:
//! with a pole force `c1` diverges like `(eta/2) ln s` at the poles, so a compressive force
//! makes a dimple of arclength about `exp(2 a / eta - 1)`, below `s0` and below any physical
//! scale unless `|eta|` is of order one. Between samples `c1` is the cubic Hermite curve through
//! the samples' `c1` and `c1_s = -psi_ss` (from the shape equation, exact at each sample), so
//! its extrema and sign changes are located, not read off the samples.

use crate::model::{Parameters, State, idx, rhs, variational::state_jacobian};
use crate::observables::{ContourPoint, Shape};
use serde::Serialize;

/// The class a shape is reported under: the first of these that applies.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Class {
    /// The meridian touches itself.
    SelfContact,
    /// A thin tube at the poles.
    Tether,
    /// Convex, pulled, curvature largest at the equator.
    Spindle,
    /// Convex.
    Convex,
    /// Concave at the poles only.
    Dimpled,
    /// Anything else (lobes, waists).
    Other,
}

impl Class {
    /// Every class, in order of precedence.
    pub const ALL: [Class; 6] = [
        Class::SelfContact,
        Class::Tether,
        Class::Spindle,
        Class::Convex,
        Class::Dimpled,
        Class::Other,
    ];

    /// Its name in outputs.
    pub fn key(self) -> &'static str {
        match self {
            Class::SelfContact => "self_contact",
            Class::Tether => "tether",
            Class::Spindle => "spindle",
            Class::Convex => "convex",
            Class::Dimpled => "dimpled",
            Class::Other => "other",
        }
    }

    /// The class named `key`.
    pub fn from_key(key: &str) -> Option<Class> {
        Class::ALL.into_iter().find(|c| c.key() == key)
    }
}

/// What the map needs to know of a shape.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Classification {
    /// The reported class.
    pub class: Class,
    /// `max c1 < 0`.
    pub convex: bool,
    /// Concave at a pole only.
    pub dimpled: bool,
    /// Convex, pulled, `c1_ss > 0` at the equator.
    pub spindle: bool,
    /// Pulled with a thin tip.
    pub tether: bool,
    /// Touches itself.
    pub self_contact: bool,
    /// The smallest `c1` on the contour (located between samples).
    pub c1_min: f64,
    /// The largest `c1` (located between samples): negative for a convex shape.
    pub c1_max: f64,
    /// `d^2 c1 / ds^2` at `s = L/2`.
    pub c1_ss_equator: f64,
    /// `c1` at the pole offset (the larger of the two poles').
    pub c1_pole: f64,
    /// The radius of the inflection nearest a pole (the smaller of the two poles'), where the
    /// contour has one past a convex tip; else `None`.
    pub tip_radius: Option<f64>,
    /// The tilt `psi` of the meridian at that inflection (measured from the pole's own
    /// horizontal: `pi/2` along the axis).
    pub tip_tilt: Option<f64>,
    /// Whether the meridian descends from that tip's pole all the way to the equator (the pole
    /// is the top of its half: no dimple around it).
    pub tip_descends: bool,
}

/// The force above which a pole counts as pulled: `1e3` times the solve's tolerance.
pub fn pulled(force: f64, tolerance: f64) -> bool {
    force > 1e3 * tolerance
}

/// Classifies `shape` (solved with spontaneous curvature `c0` to `tolerance`), with tethers
/// thinner than `tether_radius`.
pub fn classify(shape: &Shape, c0: f64, tolerance: f64, tether_radius: f64) -> Classification {
    let o = &shape.observables;
    let params = Parameters {
        eta: o.eta,
        sigma: o.tension,
        pressure: o.pressure,
        c0,
    };
    let samples: Vec<Sampled> = shape
        .contour
        .iter()
        .map(|p| Sampled::new(p, &params))
        .collect();
    let (mut c1_min, mut c1_max) = (f64::INFINITY, f64::NEG_INFINITY);
    for w in samples.windows(2) {
        let (lo, hi) = cubic_range(&w[0], &w[1]);
        c1_min = c1_min.min(lo);
        c1_max = c1_max.max(hi);
    }
    let convex = c1_max < 0.0;
    let half = o.length / 2.0;
    let equator = samples
        .iter()
        .min_by(|a, b| (a.s - half).abs().total_cmp(&(b.s - half).abs()))
        .map_or(0.0, |p| p.c1_ss);
    // Each pole's half, from the pole outwards.
    let north: Vec<&Sampled> = samples.iter().take_while(|p| p.s <= half).collect();
    let south: Vec<&Sampled> = samples.iter().rev().take_while(|p| p.s >= half).collect();
    let poles = [north, south];
    let c1_pole = poles
        .iter()
        .filter_map(|h| h.first().map(|p| p.c1))
        .fold(f64::NEG_INFINITY, f64::max);
    let dimpled = !convex && poles.iter().any(|h| dimpled_half(h));
    let is_pulled = pulled(o.force, tolerance);
    let tip = poles
        .iter()
        .filter_map(|h| Some((tip_inflection(h)?, descends(h))))
        .reduce(|a, b| if b.0.0 < a.0.0 { b } else { a });
    let (tip_radius, tip_tilt) = (tip.map(|t| t.0.0), tip.map(|t| t.0.1));
    let tip_descends = tip.is_some_and(|t| t.1);
    let tether =
        !convex && is_pulled && tip_descends && tip_radius.is_some_and(|r| r < tether_radius);
    let spindle = convex && is_pulled && equator > 0.0;
    let self_contact = o.self_contact;
    let class = if self_contact {
        Class::SelfContact
    } else if tether {
        Class::Tether
    } else if spindle {
        Class::Spindle
    } else if convex {
        Class::Convex
    } else if dimpled {
        Class::Dimpled
    } else {
        Class::Other
    };
    Classification {
        class,
        convex,
        dimpled,
        spindle,
        tether,
        self_contact,
        c1_min,
        c1_max,
        c1_ss_equator: equator,
        c1_pole,
        tip_radius,
        tip_tilt,
        tip_descends,
    }
}

/// Whether the meridian of a half (samples from its pole) descends from the pole all the
/// way: its tilt, measured from that pole, stays in `(0, pi)` (between samples too: the
/// Hermite cubic of `psi` with `psi_s`).
fn descends(half: &[&Sampled]) -> bool {
    let south = half.len() > 1 && half[1].s < half[0].s;
    let tilt = |p: &Sampled| {
        if south {
            (std::f64::consts::PI - p.psi, p.psi_s)
        } else {
            (p.psi, p.psi_s)
        }
    };
    half.windows(2).all(|w| {
        let (a, b) = (tilt(w[0]), tilt(w[1]));
        let h = (w[1].s - w[0].s).abs();
        (0..=16).all(|k| {
            let v = hermite(a, b, h, k as f64 / 16.0);
            v > 0.0 && v < std::f64::consts::PI
        })
    })
}

/// A contour sample with the derivatives of `c1` the shape equation gives.
#[derive(Clone, Copy, Debug)]
struct Sampled {
    s: f64,
    r: f64,
    /// `psi`, tilt measured from the pole's horizontal (the south half reflected).
    psi: f64,
    psi_s: f64,
    /// `r_s = cos psi`.
    r_s: f64,
    c1: f64,
    /// `c1_s = -psi_ss`.
    c1_s: f64,
    /// `c1_ss = -psi_sss = -(df/dy . y')_psi_s`.
    c1_ss: f64,
}

impl Sampled {
    fn new(p: &ContourPoint, params: &Parameters) -> Self {
        let mut y = State::zeros();
        y[idx::PSI] = p.psi;
        y[idx::PSI_S] = p.psi_s;
        y[idx::GAMMA] = p.gamma;
        y[idx::R] = p.r;
        let dy = rhs(&y, params);
        let j = state_jacobian(&y, params);
        let psi_sss: f64 = (0..idx::DYNAMIC).map(|k| j[(idx::PSI_S, k)] * dy[k]).sum();
        Self {
            s: p.s,
            r: p.r,
            psi: p.psi,
            psi_s: p.psi_s,
            r_s: p.psi.cos(),
            c1: -p.psi_s,
            c1_s: -dy[idx::PSI_S],
            c1_ss: -psi_sss,
        }
    }
}

/// The cubic Hermite curve of `(value, slope)` at two ends a distance `h` apart, at `u` in
/// `[0, 1]`.
fn hermite((f0, d0): (f64, f64), (f1, d1): (f64, f64), h: f64, u: f64) -> f64 {
    let (h00, h10, h01, h11) = (
        (1.0 + 2.0 * u) * (1.0 - u).powi(2),
        u * (1.0 - u).powi(2),
        u * u * (3.0 - 2.0 * u),
        u * u * (u - 1.0),
    );
    h00 * f0 + h10 * h * d0 + h01 * f1 + h11 * h * d1
}

/// The parameters `u` in `(0, 1)` where the Hermite cubic of `c1` between `a` and `b` is
/// stationary.
fn stationary(a: &Sampled, b: &Sampled) -> Vec<f64> {
    // p(u) = c3 u^3 + c2 u^2 + c1 u + c0 with the Hermite coefficients; p'(u) = 0.
    let h = b.s - a.s;
    let (f0, d0, f1, d1) = (a.c1, a.c1_s * h, b.c1, b.c1_s * h);
    let c3 = 2.0 * f0 + d0 - 2.0 * f1 + d1;
    let c2 = -3.0 * f0 - 2.0 * d0 + 3.0 * f1 - d1;
    let c1 = d0;
    let (qa, qb, qc) = (3.0 * c3, 2.0 * c2, c1);
    let mut roots = Vec::new();
    if qa.abs() < 1e-300 {
        if qb != 0.0 {
            roots.push(-qc / qb);
        }
    } else {
        let disc = qb * qb - 4.0 * qa * qc;
        if disc >= 0.0 {
            let sq = disc.sqrt();
            roots.push((-qb + sq) / (2.0 * qa));
            roots.push((-qb - sq) / (2.0 * qa));
        }
    }
    roots.retain(|u| *u > 0.0 && *u < 1.0);
    roots
}

/// The range of `c1` over `[a.s, b.s]`.
fn cubic_range(a: &Sampled, b: &Sampled) -> (f64, f64) {
    let h = b.s - a.s;
    let mut lo = a.c1.min(b.c1);
    let mut hi = a.c1.max(b.c1);
    for u in stationary(a, b) {
        let v = hermite((a.c1, a.c1_s), (b.c1, b.c1_s), h, u);
        lo = lo.min(v);
        hi = hi.max(v);
    }
    (lo, hi)
}

/// Where the Hermite cubic of `c1` first changes sign on `[a.s, b.s]`, as `u` in `[0, 1]`.
fn first_sign_change(a: &Sampled, b: &Sampled) -> Option<f64> {
    let h = b.s - a.s;
    let f = |u: f64| hermite((a.c1, a.c1_s), (b.c1, b.c1_s), h, u);
    let mut knots = stationary(a, b);
    knots.sort_by(f64::total_cmp);
    let mut edges = vec![0.0];
    edges.extend(knots);
    edges.push(1.0);
    edges.windows(2).find_map(|w| {
        let (mut lo, mut hi) = (w[0], w[1]);
        let (flo, fhi) = (f(lo), f(hi));
        if flo * fhi > 0.0 || flo == 0.0 && fhi == 0.0 {
            return None;
        }
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if f(mid) * flo > 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        Some(0.5 * (lo + hi))
    })
}

/// Whether a half (samples from the pole to the equator) is concave at the pole and convex
/// from its first inflection on.
fn dimpled_half(half: &[&Sampled]) -> bool {
    let Some(first) = half.first() else {
        return false;
    };
    if first.c1 <= 0.0 {
        return false;
    }
    let Some(k) = half
        .windows(2)
        .position(|w| first_sign_change(w[0], w[1]).is_some())
    else {
        return false;
    };
    half[k + 1..]
        .windows(2)
        .all(|w| cubic_range(w[0], w[1]).1 < 0.0)
}

/// The radius and tilt of the first inflection of a half (from the pole) that starts convex;
/// the tilt measured from the half's own pole (for the south half, `pi - psi`).
fn tip_inflection(half: &[&Sampled]) -> Option<(f64, f64)> {
    let first = half.first()?;
    if first.c1 >= 0.0 {
        return None;
    }
    let south = half.len() > 1 && half[1].s < first.s;
    half.windows(2).find_map(|w| {
        let (a, b) = (w[0], w[1]);
        let u = first_sign_change(a, b)?;
        let h = b.s - a.s;
        let r = hermite((a.r, a.r_s), (b.r, b.r_s), h, u);
        let psi = hermite((a.psi, a.psi_s), (b.psi, b.psi_s), h, u);
        Some((
            r,
            if south {
                std::f64::consts::PI - psi
            } else {
                psi
            },
        ))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(s: f64, c1: f64, c1_s: f64) -> Sampled {
        Sampled {
            s,
            r: s,
            psi: 0.0,
            psi_s: 0.0,
            r_s: 1.0,
            c1,
            c1_s,
            c1_ss: 0.0,
        }
    }

    #[test]
    fn the_hermite_cubic_finds_an_extremum_between_samples() {
        // c1 = (s - 0.3)^2 - 0.01 on [0, 1]: a cubic reproduces it exactly, minimum -0.01 at
        // 0.3, sign changes at 0.2 and 0.4, though both samples are positive.
        let f = |s: f64| (s - 0.3f64).powi(2) - 0.01;
        let d = |s: f64| 2.0 * (s - 0.3);
        let (a, b) = (sample(0.0, f(0.0), d(0.0)), sample(1.0, f(1.0), d(1.0)));
        let (lo, hi) = cubic_range(&a, &b);
        assert!((lo + 0.01).abs() < 1e-14, "{lo}");
        assert_eq!(hi, f(1.0));
        let u = first_sign_change(&a, &b).unwrap();
        assert!((u - 0.2).abs() < 1e-12, "{u}");
        // The inflection's radius is r = s there.
        let half = [&a, &b];
        assert!(
            tip_inflection(&half).is_none(),
            "starts concave: no convex tip"
        );
        let convex_tip = sample(0.0, -f(0.0), -d(0.0));
        let flare = sample(1.0, -f(1.0), -d(1.0));
        let (r, tilt) = tip_inflection(&[&convex_tip, &flare]).unwrap();
        assert!((r - 0.2).abs() < 1e-12, "{r}");
        assert_eq!(tilt, 0.0);
    }

    #[test]
    fn class_keys_round_trip() {
        for c in Class::ALL {
            assert_eq!(Class::from_key(c.key()), Some(c));
        }
        assert_eq!(Class::from_key("lobed"), None);
    }
}
