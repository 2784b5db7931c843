//! Where a map's branch crosses a class boundary, and where `Sigma(nu)` and `P(nu)` change
//! concavity: located on the branch, each trial a point solved on it
//! ([`crate::continuation::Section`]), not interpolated between two points.
//!
//! * **Class boundaries** are sign changes of a scalar of the shape ([`Indicator`]): `max c1`
//!   (convexity), `c1_ss` at the equator (the paper's concavity of `c1` there), the force
//!   (pulled or pushed), `c1` at the pole (a dimple), and the tip radius less the tether
//!   radius. A sign change between two consecutive points is located by regula falsi with
//!   the Illinois modification on the pseudo-arclength ([`crate::continuation::fold::locate`]).
//! * **Inflections**: `d^2 Sigma / d nu^2` changes sign where `h = dSigma/dnu` is extremal
//!   along the branch (between folds in `nu`, where `h` passes through infinity and the sign
//!   change is no inflection). At every point `h = Sigma'/nu'` is exact, both slopes from the
//!   tangent (`Sigma` an unknown, `nu` the gradient of its quadrature). A discrete extremum of
//!   `h` is refined by successive parabolic interpolation in the arclength until the vertex
//!   moves by less than `1e-6` of the bracket. `h` carries the tangent's accuracy (about the
//!   solver's tolerance), so the vertex is located to about the square root of that relative
//!   to the bracket: four to five digits of `nu`. The same for `P(nu)`.
//! * **Folds** in `nu`, `h` or `F` and self-contact are located by the continuation itself.

use super::classify::{Classification, classify, pulled};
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

    /// The indicator's value for a shape, if it has one (a tip radius needs a convex tip).
    pub fn value(self, c: &Classification, force: f64, tether_radius: f64) -> Option<f64> {
        match self {
            Indicator::Convex => Some(c.c1_max),
            Indicator::EquatorConcavity => Some(c.c1_ss_equator),
            Indicator::Force => Some(force),
            Indicator::PoleCurvature => Some(c.c1_pole),
            Indicator::Tether => c
                .tip_radius
                .filter(|_| c.tip_descends)
                .map(|r| r - tether_radius),
        }
    }

    /// Values within this of zero carry no sign.
    fn noise(self, tolerance: f64) -> f64 {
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
    for indicator in Indicator::ALL {
        for i in 0..walked.len().saturating_sub(1) {
            if let Some(b) = locator.crossing(
                indicator,
                (walked[i], walked[i + 1]),
                (&points[i], &points[i + 1]),
            ) {
                found.push((b.point.arclength, b));
            }
        }
    }
    if arm != ArmKind::Family {
        for (kind, quantity) in [
            (BoundaryKind::TensionInflection, Unknown::Tension),
            (BoundaryKind::PressureInflection, Unknown::Pressure),
        ] {
            for b in locator.inflections(walked, kind, quantity) {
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

    fn indicator(&self, i: Indicator, m: &MapPoint) -> Option<f64> {
        i.value(
            &m.class,
            m.shape.observables.force,
            self.settings.tether_radius,
        )
    }

    /// The crossing of `indicator` between two consecutive points, if its sign changes.
    fn crossing(
        &self,
        indicator: Indicator,
        (a, b): (&Point, &Point),
        (ma, mb): (&MapPoint, &MapPoint),
    ) -> Option<Boundary> {
        let noise = indicator.noise(self.settings.solver.tolerance);
        let (ga, gb) = (
            self.indicator(indicator, ma)?,
            self.indicator(indicator, mb)?,
        );
        if ga * gb >= 0.0 || ga.abs() <= noise || gb.abs() <= noise {
            return None;
        }
        // A pull is a pull only beyond the noise, so the force's sign is classify's.
        if indicator == Indicator::Force
            && pulled(ma.shape.observables.force, self.settings.solver.tolerance)
                == pulled(mb.shape.observables.force, self.settings.solver.tolerance)
        {
            return None;
        }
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
            return Some(unlocated(nearer()));
        };
        let mut trials: Vec<(f64, MapPoint)> = Vec::new();
        let located = locate(
            |sigma| {
                let point = section.at(sigma)?;
                let m = self
                    .classified(&point)
                    .ok_or("the shape could not be recorded")?;
                // Beyond the indicator's domain (a tip radius that vanished) the trial is
                // taken as being on the far side.
                let g = self.indicator(indicator, &m).unwrap_or(gb);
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
                Some(match point {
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
                })
            }
            Err(_) => Some(unlocated(nearer())),
        }
    }

    /// The inflections of `quantity(nu)` along the arm.
    fn inflections(
        &self,
        walked: &[&Point],
        kind: BoundaryKind,
        quantity: Unknown,
    ) -> Vec<Boundary> {
        let h: Vec<Option<f64>> = walked
            .iter()
            .map(|p| ratio(&p.on_branch, quantity))
            .collect();
        let mut out = Vec::new();
        for i in 1..walked.len().saturating_sub(1) {
            let (Some(h0), Some(h1), Some(h2)) = (h[i - 1], h[i], h[i + 1]) else {
                continue;
            };
            let (d0, d1) = (h1 - h0, h2 - h1);
            let floor = 1e-9 * (h1.abs() + 1.0);
            if d0 * d1 >= 0.0 || d0.abs() <= floor || d1.abs() <= floor {
                continue;
            }
            // No nu-fold inside the three points (h would pass through infinity there).
            let nu_slope = |p: &Point| nu_slope(&p.on_branch);
            let slopes = [
                nu_slope(walked[i - 1]),
                nu_slope(walked[i]),
                nu_slope(walked[i + 1]),
            ];
            if slopes.iter().any(|s| s.is_none())
                || slopes
                    .windows(2)
                    .any(|w| w[0].unwrap() * w[1].unwrap() <= 0.0)
            {
                continue;
            }
            if let Some(b) =
                self.extremum((walked[i - 1], walked[i], walked[i + 1]), quantity, kind)
            {
                out.push(b);
            }
        }
        out
    }

    /// The extremum of `dq/dnu` near the middle of three points where it is discretely
    /// extremal, by successive parabolic interpolation on the branch.
    fn extremum(
        &self,
        (p0, p1, p2): (&Point, &Point, &Point),
        quantity: Unknown,
        kind: BoundaryKind,
    ) -> Option<Boundary> {
        let sections = [
            Section::new(&p0.on_branch, &p1.on_branch, &self.settings.solver).ok()?,
            Section::new(&p1.on_branch, &p2.on_branch, &self.settings.solver).ok()?,
        ];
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
        let value = |p: &BranchPoint| ratio(p, quantity);
        let mut pts: [(f64, f64, Option<BranchPoint>); 3] = [
            (p0.arclength, value(&p0.on_branch)?, None),
            (
                p1.arclength,
                value(&p1.on_branch)?,
                Some(p1.on_branch.clone()),
            ),
            (p2.arclength, value(&p2.on_branch)?, None),
        ];
        let maximum = pts[1].1 > pts[0].1;
        let better = |a: f64, b: f64| if maximum { a > b } else { a < b };
        let bracket = pts[2].0 - pts[0].0;
        let mut width = bracket;
        for _ in 0..12 {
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
            let point = at(s)?;
            let fs = value(&point)?;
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
                break;
            }
        }
        let best = pts[1].2.clone()?;
        let mut m = self.classified(&best)?;
        m.kind = PointKind::Step;
        // The sign of d^2 q / d nu^2 after the extremum, in walk order: dh/ds over dnu/ds.
        let after_dh = if maximum { -1.0 } else { 1.0 };
        let after = after_dh * nu_slope(&best).map_or(1.0, f64::signum);
        Some(Boundary {
            kind,
            after,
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
