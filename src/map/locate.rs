//! Where a map's branch crosses a class boundary, and where `Sigma(nu)` and `P(nu)` change
//! concavity: located on the branch, each trial a point solved on it
//! ([`crate::continuation::Section`]), not interpolated between two points.
//!
//! * **Class boundaries** are sign changes of a scalar of the shape ([`Indicator`]): `max c1`
//!   (convexity), `c1_ss` at the equator (the paper's concavity of `c1` there), the force
//!   (pulled or pushed), `c1` at the pole (a dimple), and the tip radius less the tether
//!   radius. A sign change between two consecutive points is located by regula falsi with
//!   the Illinois modification on the pseudo-arclength ([`crate::continuation::fold::locate`]),
//!   until the indicator is within its noise of zero (`100 tolerance`; for the force
//!   `1e3 tolerance`, the threshold of a pull) or the bracket is `1e-10` of the step. Values
//!   within the noise carry no sign: between two points of opposite signs with such points
//!   in between, the one nearest zero is the boundary.
//! * **Inflections**: `d^2 Sigma / d nu^2` changes sign where `h = dSigma/dnu` is extremal
//!   along the branch (between folds in `nu`, where `h` passes through infinity and the sign
//!   change is no inflection). At every point `h = Sigma'/nu'` is exact, both slopes from the
//!   tangent (`Sigma` an unknown, `nu` the gradient of its quadrature). A discrete extremum of
//!   `h` is refined by successive parabolic interpolation in the arclength until the vertex
//!   moves by less than `1e-6` of the bracket (else it is reported unlocated, at the middle
//!   point). `h` carries the tangent's accuracy, about `1e3 tolerance (1 + |h|) / |nu'|`, and
//!   differences of `h` below that, or a turn that the points beyond do not confirm, are no
//!   extremum. Refining the tolerance to `1e-12` or the steps to a quarter moves the located
//!   inflections of the paper's map by about `1e-8` in `nu` (`validation/map`). The same for
//!   `P(nu)`.
//! * **Folds** in `nu`, `h` or `F` and self-contact are located by the continuation itself.

use super::classify::{Classification, classify};
use super::{ArmKind, MapPoint, MapSettings};
use crate::branch::Point;
use crate::continuation::fold::{Monitored, locate};
use crate::continuation::{BranchPoint, PointKind, Section};
use crate::shooting::Unknown;
use crate::solve::ContactWatch;
use serde::Serialize;

/// A scalar of a shape whose sign change is a class boundary.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Indicator {
    /// `max c1`: negative when convex.
    Convex,
    /// `c1_ss` at the equator: positive on a spindle.
    EquatorConcavity,
    /// The force: positive when pulled.
    Force,
    /// `c1` at the pole: positive when dimpled.
    PoleCurvature,
    /// The tip radius less the tether radius, where the pole is the top of its half:
    /// negative on a tether.
    Tether,
}

impl Indicator {
    /// Every indicator.
    pub const ALL: [Indicator; 5] = [
        Indicator::Convex,
        Indicator::EquatorConcavity,
        Indicator::Force,
        Indicator::PoleCurvature,
        Indicator::Tether,
    ];

    /// The indicator's value for a shape. A shape without a tip that could be a tether (no
    /// inflection past a convex tip, or a pole that is not the top of its half) counts as a
    /// tip as wide as the vesicle, radius 1.
    pub fn value(self, c: &Classification, force: f64, tether_radius: f64) -> f64 {
        match self {
            Indicator::Convex => c.c1_max,
            Indicator::EquatorConcavity => c.c1_ss_equator,
            Indicator::Force => force,
            Indicator::PoleCurvature => c.c1_pole,
            Indicator::Tether => {
                c.tip_radius.filter(|_| c.tip_descends).unwrap_or(1.0) - tether_radius
            }
        }
    }

    /// Values within this of zero carry no sign (for the force, classify's threshold of a
    /// pull).
    pub fn noise(self, tolerance: f64) -> f64 {
        match self {
            // (classify's own threshold for a pull)
            Indicator::Force => 1e3 * tolerance,
            _ => 1e2 * tolerance,
        }
    }
}

/// What a boundary is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum BoundaryKind {
    /// A sign change of an indicator.
    Crossing(Indicator),
    /// `d^2 Sigma / d nu^2` changes sign.
    TensionInflection,
    /// `d^2 P / d nu^2` changes sign.
    PressureInflection,
    /// A fold the continuation located.
    Fold(Monitored),
    /// The last point before the shape touches itself.
    SelfContact,
}

impl BoundaryKind {
    /// Its name in outputs.
    pub fn key(self) -> String {
        match self {
            BoundaryKind::Crossing(i) => match i {
                Indicator::Convex => "convex".into(),
                Indicator::EquatorConcavity => "equator_concavity".into(),
                Indicator::Force => "force_sign".into(),
                Indicator::PoleCurvature => "pole_curvature".into(),
                Indicator::Tether => "tether".into(),
            },
            BoundaryKind::TensionInflection => "tension_inflection".into(),
            BoundaryKind::PressureInflection => "pressure_inflection".into(),
            BoundaryKind::Fold(q) => format!("fold_{}", q.key()),
            BoundaryKind::SelfContact => "self_contact".into(),
        }
    }
}

/// A located boundary.
#[derive(Clone, Debug)]
pub struct Boundary {
    /// What it is.
    pub kind: BoundaryKind,
    /// The sign after it, in walk order: of the indicator for a crossing, of the second
    /// derivative for an inflection, of `dq/ds` for a fold; 0 for self-contact.
    pub after: f64,
    /// Whether it was located (else it is reported at the nearer of its bracket's ends).
    pub located: bool,
    /// The width of the last bracket in the pseudo-arclength (0 when the indicator fell
    /// within its noise).
    pub width: f64,
    /// The shape there.
    pub point: MapPoint,
}

/// Every boundary of an arm, in walk order. `walked` are the arm's branch points from its
/// start and `points` their classifications.
pub fn boundaries(
    walked: &[&Point],
    points: &[MapPoint],
    arm: ArmKind,
    settings: &MapSettings,
) -> Vec<Boundary> {
    let mut found: Vec<(f64, Boundary)> = Vec::new();
    for (p, m) in walked.iter().zip(points) {
        let kind = match p.kind {
            PointKind::Fold(q) => BoundaryKind::Fold(q),
            PointKind::Contact => BoundaryKind::SelfContact,
            _ => continue,
        };
        let after = match kind {
            BoundaryKind::Fold(q) => p.reading(q).map_or(0.0, |r| r.slope.signum()),
            _ => 0.0,
        };
        found.push((
            m.arclength,
            Boundary {
                kind,
                after,
                located: true,
                width: 0.0,
                point: m.clone(),
            },
        ));
    }
    let locator = Locator { settings };
    let tolerance = settings.solver.tolerance;
    for indicator in Indicator::ALL {
        let noise = indicator.noise(tolerance);
        let g: Vec<f64> = points
            .iter()
            .map(|m| locator.indicator(indicator, m))
            .collect();
        // Between two points whose values carry opposite signs: located between them if they
        // are neighbours; else the points between lie within the noise of zero, and the one
        // nearest zero is the boundary (a point of the branch already).
        let mut last: Option<usize> = None;
        for i in 0..points.len() {
            if g[i].abs() <= noise {
                continue;
            }
            if let Some(j) = last
                && g[j] * g[i] < 0.0
            {
                let b = if i == j + 1 {
                    locator.crossing(
                        indicator,
                        (walked[j], walked[i]),
                        (&points[j], &points[i]),
                        (g[j], g[i]),
                    )
                } else {
                    let k = (j + 1..i)
                        .min_by(|&x, &y| g[x].abs().total_cmp(&g[y].abs()))
                        .expect("points between");
                    Boundary {
                        kind: BoundaryKind::Crossing(indicator),
                        after: g[i].signum(),
                        located: true,
                        width: 0.0,
                        point: points[k].clone(),
                    }
                };
                found.push((b.point.arclength, b));
            }
            last = Some(i);
        }
    }
    if arm != ArmKind::Family {
        for (kind, quantity) in [
            (BoundaryKind::TensionInflection, Unknown::Tension),
            (BoundaryKind::PressureInflection, Unknown::Pressure),
        ] {
            for b in locator.inflections((walked, points), kind, quantity) {
                found.push((b.point.arclength, b));
            }
        }
    }
    found.sort_by(|a, b| a.0.total_cmp(&b.0));
    found.into_iter().map(|(_, b)| b).collect()
}

struct Locator<'a> {
    settings: &'a MapSettings,
}

impl Locator<'_> {
    fn classified(&self, p: &BranchPoint) -> Option<MapPoint> {
        let s = &self.settings;
        let shape = ContactWatch::new(s.solver.tolerance).shape_of(p)?;
        let class = classify(&shape, s.c0, s.solver.tolerance, s.tether_radius);
        Some(MapPoint {
            kind: PointKind::Step,
            arclength: p.arclength,
            slopes: slopes(p),
            curvatures: None,
            shape,
            class,
        })
    }

    fn indicator(&self, i: Indicator, m: &MapPoint) -> f64 {
        i.value(
            &m.class,
            m.shape.observables.force,
            self.settings.tether_radius,
        )
    }

    /// The crossing of `indicator` between two consecutive points where it has the values
    /// `(ga, gb)` of opposite signs.
    fn crossing(
        &self,
        indicator: Indicator,
        (a, b): (&Point, &Point),
        (ma, mb): (&MapPoint, &MapPoint),
        (ga, gb): (f64, f64),
    ) -> Boundary {
        let noise = indicator.noise(self.settings.solver.tolerance);
        let nearer = || {
            if ga.abs() <= gb.abs() {
                ma.clone()
            } else {
                mb.clone()
            }
        };
        let unlocated = |point: MapPoint| Boundary {
            kind: BoundaryKind::Crossing(indicator),
            after: gb.signum(),
            located: false,
            width: (b.arclength - a.arclength).abs(),
            point,
        };
        let Ok(section) = Section::new(&a.on_branch, &b.on_branch, &self.settings.solver) else {
            return unlocated(nearer());
        };
        let mut trials: Vec<(f64, MapPoint)> = Vec::new();
        let located = locate(
            |sigma| {
                let point = section.at(sigma)?;
                let m = self
                    .classified(&point)
                    .ok_or("the shape could not be recorded")?;
                let g = self.indicator(indicator, &m);
                trials.push((sigma, m));
                Ok::<f64, String>(g)
            },
            (ga, gb),
            section.span(),
            noise,
        );
        match located {
            Ok((sigma, width)) => {
                let point = trials.into_iter().find(|(s, _)| *s == sigma).map(|t| t.1);
                match point {
                    Some(mut m) => {
                        m.kind = PointKind::Step;
                        Boundary {
                            kind: BoundaryKind::Crossing(indicator),
                            after: gb.signum(),
                            located: true,
                            width,
                            point: m,
                        }
                    }
                    None => unlocated(nearer()),
                }
            }
            Err(_) => unlocated(nearer()),
        }
    }

    /// The inflections of `quantity(nu)` along the arm (`points` the walked points'
    /// classifications).
    fn inflections(
        &self,
        (walked, points): (&[&Point], &[MapPoint]),
        kind: BoundaryKind,
        quantity: Unknown,
    ) -> Vec<Boundary> {
        let h: Vec<Option<f64>> = walked
            .iter()
            .map(|p| ratio(&p.on_branch, quantity))
            .collect();
        // The tangent's entries carry about `1e3 tolerance` absolutely, so `h = q'/nu'`
        // carries about that times `(1 + |h|) / |nu'|`: differences of `h` below it are noise.
        let delta = 1e3 * self.settings.solver.tolerance;
        let floor = |i: usize| -> f64 {
            let nu = nu_slope(&walked[i].on_branch).map_or(0.0, f64::abs);
            delta * (1.0 + h[i].map_or(0.0, f64::abs)) / nu
        };
        let nu_sign = |i: usize| nu_slope(&walked[i].on_branch).map(f64::signum);
        let mut out = Vec::new();
        // On each piece between folds in nu (where h passes through infinity), follow the
        // trend of h through its significant moves; where it turns, the extremum is the most
        // extreme point since the last significant move.
        let mut i = 0;
        while i < walked.len() {
            let piece_sign = nu_sign(i);
            let mut end = i;
            while end < walked.len() && nu_sign(end) == piece_sign && h[end].is_some() {
                end += 1;
            }
            if piece_sign.is_none() || end == i {
                i += 1;
                continue;
            }
            let value = |k: usize| h[k].expect("within the piece");
            let mut anchor = i;
            let mut trend = 0.0;
            for j in i + 1..end {
                let d = value(j) - value(anchor);
                if d.abs() <= floor(j).max(floor(anchor)) {
                    continue;
                }
                if trend * d < 0.0 {
                    // The turn: the most extreme point from the anchor up to j.
                    let extreme = (anchor..j)
                        .max_by(|&x, &y| (trend * value(x)).total_cmp(&(trend * value(y))))
                        .expect("points");
                    if extreme > i
                        && extreme + 1 < end
                        && let Some(b) = self.extremum(
                            (walked[extreme - 1], walked[extreme], walked[extreme + 1]),
                            &points[extreme],
                            quantity,
                            kind,
                        )
                    {
                        out.push(b);
                    }
                }
                trend = d.signum();
                anchor = j;
            }
            i = end;
        }
        out
    }

    /// The extremum of `dq/dnu` near the middle of three points where it is discretely
    /// extremal (`m1` the middle one's classification), by successive parabolic interpolation
    /// on the branch; if that fails or does not settle, reported unlocated at the middle point.
    fn extremum(
        &self,
        (p0, p1, p2): (&Point, &Point, &Point),
        m1: &MapPoint,
        quantity: Unknown,
        kind: BoundaryKind,
    ) -> Option<Boundary> {
        let value = |p: &BranchPoint| ratio(p, quantity);
        let (h0, h1) = (value(&p0.on_branch)?, value(&p1.on_branch)?);
        let maximum = h1 > h0;
        // The sign of d^2 q / d nu^2 after the extremum, in walk order: dh/ds over dnu/ds.
        let after_at = |p: &BranchPoint| {
            (if maximum { -1.0 } else { 1.0 }) * nu_slope(p).map_or(1.0, f64::signum)
        };
        let unlocated = Boundary {
            kind,
            after: after_at(&p1.on_branch),
            located: false,
            width: p2.arclength - p0.arclength,
            point: m1.clone(),
        };
        let (Ok(first), Ok(second)) = (
            Section::new(&p0.on_branch, &p1.on_branch, &self.settings.solver),
            Section::new(&p1.on_branch, &p2.on_branch, &self.settings.solver),
        ) else {
            return Some(unlocated);
        };
        let sections = [first, second];
        let s_mid = p1.arclength;
        let at = |s: f64| -> Option<BranchPoint> {
            if s <= s_mid {
                let ds = s - p0.arclength;
                sections[0]
                    .at(ds * sections[0].span() / (s_mid - p0.arclength))
                    .ok()
            } else {
                let ds = s - s_mid;
                sections[1]
                    .at(ds * sections[1].span() / (p2.arclength - s_mid))
                    .ok()
            }
        };
        let mut pts: [(f64, f64, Option<BranchPoint>); 3] = [
            (p0.arclength, h0, None),
            (p1.arclength, h1, Some(p1.on_branch.clone())),
            (p2.arclength, value(&p2.on_branch)?, None),
        ];
        let better = |a: f64, b: f64| if maximum { a > b } else { a < b };
        let bracket = pts[2].0 - pts[0].0;
        let mut width = bracket;
        let mut settled = false;
        // A shallow extremum takes more steps to settle than a sharp one (the pressure's
        // at nu = 0.827 on the deflating arm from the free prolate at 0.9 needs more than 12).
        for _ in 0..40 {
            let [(a, fa, _), (b, fb, _), (c, fc, _)] = &pts;
            let (a, fa, b, fb, c, fc) = (*a, *fa, *b, *fb, *c, *fc);
            let num = (b - a).powi(2) * (fb - fc) - (b - c).powi(2) * (fb - fa);
            let den = (b - a) * (fb - fc) - (b - c) * (fb - fa);
            let mut s = if den != 0.0 {
                b - 0.5 * num / den
            } else {
                0.5 * (a + c)
            };
            if !(s > a && s < c) || s == b {
                // A golden-section step into the larger part instead.
                s = if b - a > c - b {
                    b - 0.382 * (b - a)
                } else {
                    b + 0.382 * (c - b)
                };
            }
            let moved = (s - b).abs();
            let Some(point) = at(s) else {
                return Some(unlocated);
            };
            let Some(fs) = value(&point) else {
                return Some(unlocated);
            };
            if better(fs, fb) {
                pts = if s < b {
                    [pts[0].clone(), (s, fs, Some(point)), pts[1].clone()]
                } else {
                    [pts[1].clone(), (s, fs, Some(point)), pts[2].clone()]
                };
            } else if s < b {
                pts[0] = (s, fs, None);
            } else {
                pts[2] = (s, fs, None);
            }
            width = pts[2].0 - pts[0].0;
            if moved <= 1e-6 * bracket {
                settled = true;
                break;
            }
        }
        let Some(best) = pts[1].2.clone().filter(|_| settled) else {
            return Some(unlocated);
        };
        let Some(mut m) = self.classified(&best) else {
            return Some(unlocated);
        };
        m.kind = PointKind::Step;
        Some(Boundary {
            kind,
            after: after_at(&best),
            located: true,
            width,
            point: m,
        })
    }
}

/// `dnu/ds` at a branch point.
fn nu_slope(p: &BranchPoint) -> Option<f64> {
    if p.problem.layout.column(Unknown::ReducedVolume) == Some(p.unknowns.len() - 1) {
        return Some(p.tangent[p.tangent.len() - 1]);
    }
    p.reading(Monitored::ReducedVolume).map(|r| r.slope)
}

/// `(dSigma/dnu, dP/dnu)` at a branch point, where both are unknowns and `nu` moves.
pub fn slopes(p: &BranchPoint) -> Option<(f64, f64)> {
    Some((ratio(p, Unknown::Tension)?, ratio(p, Unknown::Pressure)?))
}

/// `dq/dnu = q'/nu'` at a branch point, for an unknown `q` (tension or pressure).
fn ratio(p: &BranchPoint, quantity: Unknown) -> Option<f64> {
    let column = p.problem.layout.column(quantity)?;
    let nu = nu_slope(p)?;
    (nu.abs() > 1e-10).then(|| p.tangent[column] / nu)
}
