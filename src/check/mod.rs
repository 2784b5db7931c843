//! `spindle check`: another solver's shape in, the verdict out.
//!
//! A contour `r, z` (optionally `s`), sampled however its solver sampled it, is
//!
//! 1. read ([`parse()`]) and prepared ([`prepare`]): turned so that the north pole (the end
//!    with the larger `z`) comes first, checked to be closed (both ends within
//!    [`AXIS_TOLERANCE`] of the largest radius from the axis; an end off the axis by less
//!    than that is joined to it by the parabola `z = z_pole + k r^2` through the last two
//!    points), checked not to cross itself, fitted ([`fit`]: local least-squares
//!    polynomials in the arclength, continued through the poles by the axis symmetry) and
//!    scaled to `l_c`: the file's lengths are divided by `--scale` when given, else by the
//!    `l_c = sqrt(A / 4 pi)` of the area the fit measures (the report says which);
//! 2. measured ([`measure`]): area, volume, reduced volume, length, height and energy by
//!    Gauss–Legendre on the fit; `P`, `Sigma` and `eta` by least squares of the first integral
//!    of the shape equation ([`crate::spectral::system::first_integral`]) being the constant
//!    `eta` on the middle of the meridian (`L/4 <= s <= 3L/4`, where the fit is good whatever
//!    the poles do); the pole force from the equator (the first integral at the largest
//!    radius, with those `P`, `Sigma`: the paper's estimate) and from the curvature near each
//!    pole (the fit `2H = A - eta ln t + B t^2` over the samples within `L/8` of it); the
//!    largest deviation of the first integral from `eta` (`hamiltonian_max`) and of the shape
//!    equation `S` from zero (`shape_residual_max`, with `shape_residual_relative`, the same
//!    divided by the largest of its terms) on `L/10 <= s <= 9L/10`;
//! 3. re-solved ([`resolve`]): spindle solves the scene of fixed reduced volume and height
//!    of the contour (and the given `C0`), started from the contour (its tilt, curvature and
//!    multiplier `gamma` from the fit, its scalars from step 2), mirror-symmetric when the
//!    contour is (to `1e-3`), and reports the distance between the two shapes (the largest
//!    distance between a sample and the re-solved meridian at the same fraction of the
//!    arclength) and the difference of every scalar. A contour within [`SPHERE_BAND`] of
//!    reduced volume 1 is a sphere, and that scene is degenerate there (the sphere is
//!    stationary at every tension with `P = -2 Sigma + 2 C0 - C0^2`, so its Jacobian is
//!    singular): it is re-solved at the fixed tension [`SPHERE_TENSION`] and the pressure
//!    that makes the unit sphere stationary ([`crate::conventions::sphere_pressure`]), where
//!    the sphere is an isolated solution, and its `P` and `Sigma` are not compared (the
//!    contour determines only that combination).
//!
//! # The verdict
//! A contour is `stationary` when the re-solve converges and lands within
//! [`DISTANCE_TOLERANCE`] of it, and its shape residual relative to its terms is at most
//! [`RESIDUAL_TOLERANCE`]. The distance is the decisive test: it is independent of how the
//! contour was sampled once the fit resolves the shape (measured: the spectral `N = 75` free
//! prolate without `s`, `1.9e-6`; Table 1 row c sampled at 66 points, `1.7e-6`; spindle's own
//! `contour.csv` of row c, whose ends stop `0.0074` short of the poles, `4.1e-5`), while a
//! perturbation of relative size `1e-3` in `r` gives `1.5e-3`. The
//! residual, built from fitted fourth derivatives, only guards against a contour whose fitted
//! curvatures are not those of any solution.
//!
//! # Which pole force to trust
//! The equator estimate uses third derivatives where the shape is smooth: it is the one to
//! trust for coarse or uniformly sampled contours, and it is what `force` reports. The pole
//! fits need samples well inside the `ln t` region (spacings far below `L/8` near the poles,
//! as a pole-clustered or adaptive solver gives); on a coarse contour they are rough (tens of
//! percent). The re-solve's force is exact for the scene the contour defines.

pub mod fit;
pub mod parse;

pub use fit::Fit;
pub use parse::{MIN_POINTS, RawContour, parse};

use crate::contact;
use crate::conventions::{AREA, force_from_eta, reduced_volume, sphere_pressure};
use crate::model::{Parameters, State, gamma_on_profile, hamiltonian, idx};
use crate::observables::ContourPoint;
use crate::poles::curvature_fit;
use crate::run::{Guess, PreviousShape, Run, Sample};
use crate::scene::{Quantity, Scene, Symmetry};
use crate::solve::SolveReport;
use crate::spectral::system::{curvatures_at, first_integral};
use nalgebra::{DMatrix, DVector};
use serde::Serialize;
use std::f64::consts::PI;
use std::sync::Arc;

/// An end counts as on the axis when its `r` is at most this times the largest `r`.
pub const AXIS_TOLERANCE: f64 = 0.02;
/// The largest distance (in `l_c`) between a stationary contour and its re-solve.
pub const DISTANCE_TOLERANCE: f64 = 1e-4;
/// The largest shape residual relative to its terms for a stationary contour.
pub const RESIDUAL_TOLERANCE: f64 = 1e-2;
/// A contour whose reduced volume is within this of 1 is re-solved as the sphere.
pub const SPHERE_BAND: f64 = 1e-6;
/// Within this below 1, a contour whose re-solve at its reduced volume and height fails is
/// re-solved as the sphere instead.
pub const SPHERE_FALLBACK: f64 = 1e-3;
/// The tension the sphere is re-solved at (that of `configs/sphere.toml`).
pub const SPHERE_TENSION: f64 = 3.0;

/// A contour that cannot be checked.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum CheckError {
    /// Not a CSV of numbers under a header naming `r` and `z`.
    #[error("line {line}: {message}")]
    Malformed {
        /// 1-based line.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// Fewer than [`MIN_POINTS`] rows.
    #[error(
        "the contour has {count} points, fewer than the {min} a check needs: write the contour with more samples"
    )]
    TooFewPoints {
        /// Rows read.
        count: usize,
        /// [`MIN_POINTS`].
        min: usize,
    },
    /// NaN or an infinity.
    #[error(
        "line {line}: {column} is not finite (NaN or infinite): the contour must be a converged shape, every value a finite number"
    )]
    NotFinite {
        /// 1-based line.
        line: usize,
        /// Column name.
        column: String,
    },
    /// An end off the axis.
    #[error(
        "the contour is open: its {end} end is at r = {r:.4e}, more than {tolerance:.4e} (2% of the largest r) from the axis; write the contour from pole to pole (r = 0 at both ends)"
    )]
    Open {
        /// "first" or "last" (in file order).
        end: &'static str,
        /// Its distance from the axis.
        r: f64,
        /// The tolerance.
        tolerance: f64,
    },
    /// Two pieces of the polyline cross.
    #[error(
        "the contour crosses itself: the piece between points {first} and {} crosses the one between points {second} and {} (counted in file order from 1); a vesicle's meridian does not",
        first + 1,
        second + 1
    )]
    SelfIntersecting {
        /// First point of one piece.
        first: usize,
        /// First point of the other.
        second: usize,
    },
    /// A negative `r`, or every point on the axis.
    #[error("{0}")]
    Geometry(String),
    /// `s` not increasing.
    #[error(
        "the s column does not increase strictly from one end to the other (point {point}): give the arclength from pole to pole, or leave the column out"
    )]
    Arclength {
        /// 1-based point where it fails.
        point: usize,
    },
    /// A bad `--scale` or `--c0`.
    #[error("{0}")]
    Argument(String),
}

/// How a check is run.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct CheckSettings {
    /// The contour's lengths are divided by this (its `l_c` in the file's units); `None`:
    /// `l_c = sqrt(A / 4 pi)` from the measured area.
    pub scale: Option<f64>,
    /// Spontaneous curvature of the re-solve and of the shape equation (in `1/l_c`).
    pub c0: f64,
}

/// A contour ready to measure: fitted, in units of `l_c`, north pole first, south pole at
/// `z = 0`.
#[derive(Clone, Debug)]
pub struct Prepared {
    /// The fit.
    pub fit: Fit,
    /// The factor the file's lengths were divided by.
    pub scale: f64,
    /// `"given"` (`--scale`) or `"area"` (detected).
    pub scale_source: &'static str,
    /// Whether the file had the south pole first.
    pub reversed: bool,
    /// Poles added at ends that were off the axis (within the tolerance).
    pub poles_added: usize,
    /// Samples dropped because they repeated the one before (as a solver writes the point
    /// where two mesh pieces meet twice).
    pub repeats_dropped: usize,
}

/// The contour without the samples that repeat the one before them exactly (`r`, `z` and `s`
/// whatever its `s` says), and the file's index (from 0) of each sample kept: a repeated
/// point has no arclength between it and its twin, which the fit and the re-solve's start
/// cannot use.
fn without_repeats(raw: &RawContour) -> (RawContour, Vec<usize>) {
    let n = raw.r.len();
    let keep: Vec<usize> = (0..n)
        .filter(|&k| k == 0 || raw.r[k] != raw.r[k - 1] || raw.z[k] != raw.z[k - 1])
        .collect();
    let pick = |v: &[f64]| keep.iter().map(|&k| v[k]).collect::<Vec<f64>>();
    let contour = RawContour {
        s: raw.s.as_deref().map(pick),
        r: pick(&raw.r),
        z: pick(&raw.z),
    };
    (contour, keep)
}

/// Prepares a contour (see the module doc, step 1).
pub fn prepare(raw: &RawContour, settings: &CheckSettings) -> Result<Prepared, CheckError> {
    let file_points = raw.r.len();
    let (raw, kept) = without_repeats(raw);
    let repeats_dropped = file_points - kept.len();
    let raw = &raw;
    // Messages count points as the file does, repeats included (1-based).
    let file_point = |k: usize| kept[k] + 1;
    if let Some(x) = settings.scale
        && !(x.is_finite() && x > 0.0)
    {
        return Err(CheckError::Argument(format!(
            "--scale {x}: the scale must be a positive number (the contour's l_c in its own units)"
        )));
    }
    let n = raw.r.len();
    if n < MIN_POINTS {
        return Err(CheckError::TooFewPoints {
            count: n,
            min: MIN_POINTS,
        });
    }
    let size = raw.r.iter().fold(0.0f64, |a, b| a.max(*b));
    if size <= 0.0 {
        return Err(CheckError::Geometry(
            "every point has r <= 0: the r column must be the distance from the axis".into(),
        ));
    }
    let tolerance = AXIS_TOLERANCE * size;
    if let Some(k) = raw.r.iter().position(|r| *r < -tolerance) {
        return Err(CheckError::Geometry(format!(
            "point {}: r = {} is negative: r must be the distance from the axis",
            file_point(k),
            raw.r[k]
        )));
    }
    for (end, r) in [("first", raw.r[0]), ("last", raw.r[n - 1])] {
        if r.abs() > tolerance {
            return Err(CheckError::Open { end, r, tolerance });
        }
    }
    if let Some(s) = &raw.s
        && let Some(k) = s.windows(2).position(|w| w[1] <= w[0])
    {
        return Err(CheckError::Arclength {
            point: file_point(k + 1),
        });
    }
    if let Some((first, second)) = crossing(&raw.r, &raw.z) {
        return Err(CheckError::SelfIntersecting {
            first: file_point(first - 1),
            second: file_point(second - 1),
        });
    }
    let reversed = raw.z[0] < raw.z[n - 1];
    let order: Vec<usize> = if reversed {
        (0..n).rev().collect()
    } else {
        (0..n).collect()
    };
    // In units of the largest radius from here on, whatever the file's units (values near
    // the ends of the f64 range would otherwise overflow the area and the fits).
    let unit = size;
    let mut r: Vec<f64> = order.iter().map(|&k| raw.r[k].max(0.0) / unit).collect();
    let mut z: Vec<f64> = order.iter().map(|&k| raw.z[k] / unit).collect();
    let mut s: Option<Vec<f64>> = raw.s.as_ref().map(|s| {
        let (a, b) = (s[0], s[n - 1]);
        order
            .iter()
            .map(|&k| (if reversed { a + b - s[k] } else { s[k] }) / unit)
            .collect()
    });
    let size = 1.0;
    // Join ends near the axis to it.
    let mut poles_added = 0;
    for north in [true, false] {
        let (e, f) = if north {
            (0, 1)
        } else {
            (r.len() - 1, r.len() - 2)
        };
        if r[e] <= 1e-12 * size {
            r[e] = 0.0;
            continue;
        }
        let rise = r[f] * r[f] - r[e] * r[e];
        if rise.is_nan() || rise <= 0.0 {
            return Err(CheckError::Geometry(format!(
                "the {} end stops {:.3e} from the axis and its neighbour is no farther from it: a contour must leave the axis at its poles (add the pole points)",
                if north { "first" } else { "last" },
                r[e] * unit
            )));
        }
        let k = (z[f] - z[e]) / rise;
        let z_pole = z[e] - k * r[e] * r[e];
        let s_pole = s.as_ref().map(|s| s[e] + if north { -r[e] } else { r[e] });
        if north {
            r.insert(0, 0.0);
            z.insert(0, z_pole);
            if let (Some(s), Some(p)) = (s.as_mut(), s_pole) {
                s.insert(0, p);
            }
        } else {
            r.push(0.0);
            z.push(z_pole);
            if let (Some(s), Some(p)) = (s.as_mut(), s_pole) {
                s.push(p);
            }
        }
        poles_added += 1;
    }
    let fit = match s {
        Some(s) => {
            let s0 = s[0];
            Fit::new(s.iter().map(|v| v - s0).collect(), r, z)
        }
        None => fit::by_arclength(r, z),
    };
    let area = 2.0 * PI * fit.integrate(|t| fit.at(t).0[0]);
    if !(area.is_finite() && area > 0.0) {
        return Err(CheckError::Geometry(format!(
            "the contour encloses no surface (its fitted area is {:.3e}): check the r and z columns",
            area * unit * unit
        )));
    }
    // `scale` is in the file's units; the fit is in units of `unit`.
    let (scale, scale_source) = match settings.scale {
        Some(x) => (x, "given"),
        None => ((area / AREA).sqrt() * unit, "area"),
    };
    let south = fit.z[fit.z.len() - 1];
    let factor = unit / scale;
    let scaled =
        |v: &[f64], shift: f64| -> Vec<f64> { v.iter().map(|x| (x - shift) * factor).collect() };
    let (s_l, r_l, z_l) = (
        scaled(&fit.s, 0.0),
        scaled(&fit.r, 0.0),
        scaled(&fit.z, south),
    );
    // A scale far from the contour's own size leaves numbers no fit can take.
    let usable = |v: &f64| v.is_finite() && v.abs() < 1e150;
    if !(factor.is_finite() && factor > 0.0 && s_l.iter().chain(&r_l).chain(&z_l).all(usable)) {
        return Err(CheckError::Geometry(format!(
            "the contour in units of l_c is out of range (its lengths divided by {scale:e}): check --scale"
        )));
    }
    let fit = Fit::new(s_l, r_l, z_l);
    let height = fit.z[0] - fit.z[fit.z.len() - 1];
    if height.is_nan() || height <= 0.0 {
        return Err(CheckError::Geometry(
            "the contour's poles are at the same height: it encloses no volume (a contour that goes out and back on itself?)".into(),
        ));
    }
    Ok(Prepared {
        fit,
        scale,
        scale_source,
        reversed,
        poles_added,
        repeats_dropped,
    })
}

/// The first pair of non-adjacent pieces of the polyline that cross, if any (by the first
/// piece, then the second; each as the index of its end point), among the pairs whose
/// bounding boxes overlap ([`contact::overlapping_pieces`]: 80k samples took 33 s when every
/// two pieces were tested).
fn crossing(r: &[f64], z: &[f64]) -> Option<(usize, usize)> {
    let cross = |o: usize, a: usize, b: usize| {
        (r[a] - r[o]) * (z[b] - z[o]) - (z[a] - z[o]) * (r[b] - r[o])
    };
    let crosses = |i: usize, j: usize| {
        let (d1, d2) = (cross(j, j + 1, i), cross(j, j + 1, i + 1));
        let (d3, d4) = (cross(i, i + 1, j), cross(i, i + 1, j + 1));
        d1 * d2 < 0.0 && d3 * d4 < 0.0
    };
    contact::overlapping_pieces(r.len(), |k| [r[k], z[k]], crosses)
        .first()
        .map(|&(i, j)| (i + 1, j + 1))
}

/// The fitted geometry at one arclength.
#[derive(Clone, Copy, Debug)]
struct Local {
    r: f64,
    rs: f64,
    zs: f64,
    c1: f64,
    c2: f64,
    h: f64,
    hs: f64,
    hss: f64,
    c1s: f64,
}

fn local(fit: &Fit, t: f64) -> Local {
    let (r, z) = fit.at(t);
    let (c1, c2, h, hs) = curvatures_at(1.0, r[0], r[1], r[2], r[3], z[1], z[2], z[3]);
    let c1ss = r[2] * z[3] + r[1] * z[4] - z[2] * r[3] - z[1] * r[4];
    let ri = r[0];
    let c2ss = z[3] / ri - (2.0 * z[2] * r[1] + z[1] * r[2]) / (ri * ri)
        + 2.0 * z[1] * r[1] * r[1] / ri.powi(3);
    Local {
        r: ri,
        rs: r[1],
        zs: z[1],
        c1,
        c2,
        h,
        hs,
        hss: -0.5 * (c1ss + c2ss),
        c1s: r[1] * z[3] - z[1] * r[3],
    }
}

/// The first integral at `l` without the pressure and tension terms, and the coefficients of
/// `P` and `Sigma` in it.
fn first_integral_parts(l: &Local, c0: f64) -> (f64, f64, f64) {
    let (base, g) = first_integral(l.r, l.rs, l.zs, l.h, l.hs, l.c1, l.c2, 0.0, 0.0, c0);
    (base, g[7], g[8])
}

/// The shape equation `S` at `l` and the magnitude of its largest term.
fn shape_equation(l: &Local, c0: f64, p: f64, sigma: f64) -> (f64, f64) {
    let laplace = 2.0 * (l.rs * l.hs / l.r + l.hss);
    let k = l.c1 * l.c2;
    let bend = (2.0 * l.h - c0) * (2.0 * l.h * l.h + c0 * l.h - 2.0 * k);
    let terms = [laplace, bend, -2.0 * sigma * l.h, -p];
    let largest = terms.iter().fold(0.0f64, |a, b| a.max(b.abs()));
    (terms.iter().sum(), largest)
}

/// What the contour alone gives.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ContourObservables {
    /// Samples in the file.
    pub points: usize,
    /// The factor the file's lengths were divided by.
    pub scale: f64,
    /// `"given"` (`--scale`) or `"area"`.
    pub scale_source: &'static str,
    /// Whether the file had the south pole first.
    pub reversed: bool,
    /// Poles added at ends near the axis.
    pub poles_added: usize,
    /// Samples dropped as exact repeats of the one before.
    pub repeats_dropped: usize,
    /// Area after scaling (`4 pi` when the scale comes from it).
    pub area: f64,
    /// Volume.
    pub volume: f64,
    /// `nu = 6 sqrt(pi) V / A^(3/2)`.
    pub reduced_volume: f64,
    /// Meridian length.
    pub length: f64,
    /// Pole-to-pole distance.
    pub height: f64,
    /// `E_b / (8 pi kappa)`.
    pub energy: f64,
    /// `P` from the first integral's least squares.
    pub pressure: f64,
    /// `Sigma` from the same.
    pub tension: f64,
    /// Tensile force from the equator (the first integral at the largest radius).
    pub force: f64,
    /// `eta` of the least squares.
    pub eta: f64,
    /// The force from the curvature near the north pole (`None`: fewer than 3 samples
    /// within `L/8`).
    pub force_pole_north: Option<f64>,
    /// The same at the south pole.
    pub force_pole_south: Option<f64>,
    /// `max |first integral - eta|` on `L/10 <= s <= 9L/10`.
    pub hamiltonian_max: f64,
    /// `max |S|` on `L/10 <= s <= 9L/10`.
    pub shape_residual_max: f64,
    /// `shape_residual_max` over the largest term of `S` there.
    pub shape_residual_relative: f64,
    /// The contour's smallest distance to itself or the axis ([`crate::contact`]).
    pub min_gap: f64,
    /// Up-down symmetric to `1e-3`.
    pub mirror_symmetric: bool,
}

/// Evenly spaced arclengths on `[lo L, hi L]`.
fn band(length: f64, lo: f64, hi: f64, count: usize) -> impl Iterator<Item = f64> {
    (0..count).map(move |k| length * (lo + (hi - lo) * k as f64 / (count - 1) as f64))
}

/// Measures a prepared contour (see the module doc, step 2).
pub fn measure(prepared: &Prepared, points: usize, c0: f64) -> ContourObservables {
    let fit = &prepared.fit;
    let length = fit.length();
    let area = 2.0 * PI * fit.integrate(|t| fit.at(t).0[0]);
    let volume = -PI
        * fit.integrate(|t| {
            let (r, z) = fit.at(t);
            r[0] * r[0] * z[1]
        });
    let energy = 0.125
        * fit.integrate(|t| {
            let l = local(fit, t);
            l.r * (2.0 * l.h - c0).powi(2)
        });
    let height = fit.z[0] - fit.z[fit.z.len() - 1];
    // P, Sigma, eta: the first integral equal to eta on the middle half, least squares.
    let rows: Vec<(f64, f64, f64)> = band(length, 0.25, 0.75, 201)
        .map(|t| first_integral_parts(&local(fit, t), c0))
        .collect();
    let a = DMatrix::from_fn(rows.len(), 3, |i, k| match k {
        0 => rows[i].1,
        1 => rows[i].2,
        _ => -1.0,
    });
    let b = DVector::from_fn(rows.len(), |i, _| -rows[i].0);
    let [pressure, tension, eta] = a
        .svd(true, true)
        .solve(&b, 1e-14)
        .map_or([f64::NAN; 3], |c| [c[0], c[1], c[2]]);
    let fi = |t: f64| {
        let (base, gp, gs) = first_integral_parts(&local(fit, t), c0);
        base + gp * pressure + gs * tension
    };
    let equator = band(length, 0.05, 0.95, 901)
        .max_by(|a, b| fit.at(*a).0[0].total_cmp(&fit.at(*b).0[0]))
        .unwrap_or(0.5 * length);
    let force = force_from_eta(fi(equator));
    let mut hamiltonian_max = 0.0f64;
    let mut shape_residual_max = 0.0f64;
    let mut largest = 0.0f64;
    for t in band(length, 0.1, 0.9, 401) {
        hamiltonian_max = hamiltonian_max.max((fi(t) - eta).abs());
        let (sv, big) = shape_equation(&local(fit, t), c0, pressure, tension);
        shape_residual_max = shape_residual_max.max(sv.abs());
        largest = largest.max(big);
    }
    let near = |north: bool| -> Vec<(f64, f64)> {
        fit.s
            .iter()
            .map(|&s| if north { s } else { length - s })
            .zip(fit.s.iter())
            .filter(|(t, _)| *t > 0.0 && *t <= length / 8.0)
            .map(|(t, &s)| (t, local(fit, s).h))
            .collect()
    };
    let force_pole_north = curvature_fit(&near(true)).map(|(_, e)| force_from_eta(e));
    let force_pole_south = curvature_fit(&near(false)).map(|(_, e)| force_from_eta(e));
    let mirror_symmetric = band(length, 0.0, 0.5, 41).all(|t| {
        let (a, b) = (fit.at(t), fit.at(length - t));
        (a.0[0] - b.0[0]).abs() < 1e-3 && (a.1[0] + b.1[0] - height).abs() < 1e-3
    });
    let gap = contact::gap(&contour_points(fit), length, height);
    ContourObservables {
        points,
        scale: prepared.scale,
        scale_source: prepared.scale_source,
        reversed: prepared.reversed,
        poles_added: prepared.poles_added,
        repeats_dropped: prepared.repeats_dropped,
        area,
        volume,
        reduced_volume: reduced_volume(area, volume),
        length,
        height,
        energy,
        pressure,
        tension,
        force,
        eta,
        force_pole_north,
        force_pole_south,
        hamiltonian_max,
        shape_residual_max,
        shape_residual_relative: shape_residual_max / largest,
        min_gap: gap.distance,
        mirror_symmetric,
    }
}

/// Tilt angle `atan2(-z_s, r_s)` at `t`, continued from `previous`.
fn tilt(fit: &Fit, t: f64, previous: f64) -> f64 {
    let (r, z) = fit.at(t);
    let psi = (-z[1]).atan2(r[1]);
    psi + 2.0 * PI * ((previous - psi) / (2.0 * PI)).round()
}

/// The interior samples as contour points (position and tilt), for [`crate::contact`].
fn contour_points(fit: &Fit) -> Vec<ContourPoint> {
    let mut psi = 0.0;
    let n = fit.s.len();
    (1..n - 1)
        .map(|k| {
            psi = tilt(fit, fit.s[k], psi);
            ContourPoint {
                s: fit.s[k],
                r: fit.r[k],
                z: fit.z[k],
                psi,
                psi_s: 0.0,
                gamma: 0.0,
                c1: 0.0,
                c2: 0.0,
                mean_curvature: 0.0,
            }
        })
        .collect()
}

/// The contour as a Newton start: tilt, curvature and `gamma` (from the `psi` equation,
/// [`gamma_on_profile`], where `|sin psi| >= 1/2`, else from the Hamiltonian being zero) at
/// 256 arclengths, the scalars of `o`.
pub fn previous_shape(fit: &Fit, o: &ContourObservables, c0: f64) -> PreviousShape {
    let length = fit.length();
    let params = Parameters {
        eta: o.eta,
        sigma: o.tension,
        pressure: o.pressure,
        c0,
    };
    let mut psi = 0.0;
    let count = 256;
    let samples: Vec<Sample> = (0..count)
        .map(|k| {
            let t = length * (k as f64 + 0.5) / count as f64;
            let l = local(fit, t);
            psi = tilt(fit, t, psi);
            let psi_s = -l.c1;
            let gamma = if psi.sin().abs() >= 0.5 {
                gamma_on_profile(psi, psi_s, -l.c1s, l.r, &params)
            } else {
                let mut y = State::zeros();
                y[idx::PSI] = psi;
                y[idx::PSI_S] = psi_s;
                y[idx::R] = l.r;
                -hamiltonian(&y, &params) / psi.cos()
            };
            Sample {
                s: t,
                psi,
                psi_s,
                gamma,
                r: l.r,
            }
        })
        .collect();
    // psi = a t - (eta/2) t ln t + ...: 2H = 2a - eta ln t - eta/2 at the first sample.
    let slope = |north: bool| {
        let n = fit.s.len();
        let t = if north {
            fit.s[1]
        } else {
            length - fit.s[n - 2]
        };
        let h = local(fit, if north { t } else { length - t }).h;
        h + 0.5 * o.eta * t.ln() + 0.25 * o.eta
    };
    PreviousShape {
        source: None,
        pole_slope: slope(true),
        pole_slope_south: (!o.mirror_symmetric).then(|| slope(false)),
        eta: o.eta,
        tension: o.tension,
        pressure: o.pressure,
        c0,
        length,
        samples,
        linearized: None,
    }
}

impl Resolve {
    /// Whether the contour was re-solved as the sphere (at fixed tension and pressure).
    pub fn as_sphere(&self) -> bool {
        self.fixed == [Quantity::Tension.key(), Quantity::Pressure.key()]
    }
}

/// The re-solve of a contour's scene.
#[derive(Clone, Debug)]
pub struct Resolve {
    /// The scene's fixed quantities, as `solve --json` names them.
    pub fixed: [&'static str; 2],
    /// The run solved.
    pub run: Run,
    /// Its report.
    pub report: SolveReport,
    /// The largest distance between a sample and the re-solved meridian (when converged).
    pub distance: Option<f64>,
    /// `re-solved - contour` for each scalar, by the key names of `solve --json`.
    pub differences: Vec<(&'static str, f64)>,
}

/// Re-solves the scene of fixed reduced volume and height of the contour from the contour
/// (see the module doc, step 3). `Err`: the scene itself is out of spindle's range.
pub fn resolve(fit: &Fit, o: &ContourObservables, c0: f64) -> Result<Resolve, String> {
    let sphere = (1.0 - o.reduced_volume).abs() <= SPHERE_BAND;
    let first = resolve_as(fit, o, c0, sphere)?;
    // A coarsely sampled sphere measures a reduced volume a little below 1 (17 samples:
    // `1 - 1e-6`), where the scene of fixed reduced volume and height is nearly degenerate:
    // if it fails that close to 1, the sphere's scene decides.
    if !sphere && !first.report.converged() && 1.0 - o.reduced_volume <= SPHERE_FALLBACK {
        return resolve_as(fit, o, c0, true);
    }
    Ok(first)
}

/// [`resolve`] at the sphere's scene if `sphere`, else at the contour's reduced volume and
/// height.
fn resolve_as(fit: &Fit, o: &ContourObservables, c0: f64, sphere: bool) -> Result<Resolve, String> {
    let symmetry = if o.mirror_symmetric {
        Symmetry::Mirror
    } else {
        Symmetry::None
    };
    let fixed = if sphere {
        [
            (Quantity::Tension, SPHERE_TENSION),
            (Quantity::Pressure, sphere_pressure(SPHERE_TENSION, c0)),
        ]
    } else {
        [
            (Quantity::ReducedVolume, o.reduced_volume),
            (Quantity::Height, o.height),
        ]
    };
    let scene = Scene::new(&fixed, c0, symmetry).map_err(|e| e.to_string())?;
    let mut run = Run::new(scene);
    // The sphere's start carries the multipliers it is solved at: `gamma` along the contour
    // is built from them.
    let start = if sphere {
        let (tension, pressure) = (fixed[0].1, fixed[1].1);
        &ContourObservables {
            tension,
            pressure,
            ..o.clone()
        }
    } else {
        o
    };
    run.guess = Guess::from_previous(Arc::new(previous_shape(fit, start, c0)));
    let report = crate::solve::solve(&run);
    let (distance, differences) = match report.converged_shape() {
        Some(shape) => {
            let q = &shape.observables;
            let mut differences = vec![
                ("area", q.area - o.area),
                ("reduced_volume", q.reduced_volume - o.reduced_volume),
                ("length", q.length - o.length),
                ("height", q.height - o.height),
                ("energy", q.energy - o.energy),
                ("pressure", q.pressure - o.pressure),
                ("tension", q.tension - o.tension),
                ("force", q.force - o.force),
            ];
            if sphere {
                differences.retain(|(k, _)| *k != "pressure" && *k != "tension");
            }
            (Some(distance(fit, shape)), differences)
        }
        None => (None, Vec::new()),
    };
    Ok(Resolve {
        fixed: fixed.map(|(q, _)| q.key()),
        run,
        report,
        distance,
        differences,
    })
}

/// The largest distance between a sample of `fit` and `shape`'s meridian at the same
/// fraction of the arclength (cubic Hermite in the tilt between the shape's samples).
pub fn distance(fit: &Fit, shape: &crate::observables::Shape) -> f64 {
    let o = &shape.observables;
    let mut nodes: Vec<(f64, f64, f64, f64)> = vec![(0.0, 0.0, o.height, 0.0)];
    nodes.extend(shape.contour.iter().map(|p| (p.s, p.r, p.z, p.psi)));
    nodes.push((o.length, 0.0, 0.0, PI));
    let ratio = o.length / fit.length();
    let at = |t: f64| {
        let k = nodes
            .partition_point(|p| p.0 <= t)
            .saturating_sub(1)
            .min(nodes.len() - 2);
        let (a, b) = (nodes[k], nodes[k + 1]);
        let h = b.0 - a.0;
        let u = ((t - a.0) / h).clamp(0.0, 1.0);
        let (h00, h10, h01, h11) = (
            (1.0 + 2.0 * u) * (1.0 - u).powi(2),
            u * (1.0 - u).powi(2),
            u * u * (3.0 - 2.0 * u),
            u * u * (u - 1.0),
        );
        let r = h00 * a.1 + h10 * h * a.3.cos() + h01 * b.1 + h11 * h * b.3.cos();
        let z = h00 * a.2 - h10 * h * a.3.sin() + h01 * b.2 - h11 * h * b.3.sin();
        (r, z)
    };
    fit.s
        .iter()
        .zip(fit.r.iter().zip(&fit.z))
        .map(|(&s, (&r, &z))| {
            let (rr, zz) = at(s * ratio);
            (rr - r).hypot(zz - z)
        })
        .fold(0.0, f64::max)
}

/// A whole check.
#[derive(Clone, Debug)]
pub struct CheckReport {
    /// What the contour gives.
    pub contour: ContourObservables,
    /// The re-solve, or why there is none.
    pub resolve: Result<Resolve, String>,
    /// The verdict ([`CheckReport::stationary`]).
    pub stationary: bool,
    /// Why not stationary (empty when it is).
    pub reasons: Vec<String>,
}

/// Checks a contour read from CSV `text`.
pub fn check(text: &str, settings: &CheckSettings) -> Result<CheckReport, CheckError> {
    if !settings.c0.is_finite() || settings.c0.abs() > crate::scene::C0_LIMIT {
        return Err(CheckError::Argument(format!(
            "--c0 {}: the spontaneous curvature must be a finite number of magnitude at most {}",
            settings.c0,
            crate::scene::C0_LIMIT
        )));
    }
    let raw = parse(text)?;
    let prepared = prepare(&raw, settings)?;
    let contour = measure(&prepared, raw.r.len(), settings.c0);
    let resolve = resolve(&prepared.fit, &contour, settings.c0);
    let mut reasons = Vec::new();
    match &resolve {
        Err(e) => reasons.push(format!("the contour's scene cannot be solved: {e}")),
        Ok(r) => match r.distance {
            None => reasons.push(format!(
                "the re-solve from the contour did not converge ({})",
                r.report.status.describe()
            )),
            Some(d) if d.is_nan() || d > DISTANCE_TOLERANCE => reasons.push(format!(
                "the re-solved shape is {d:.2e} from the contour (more than {DISTANCE_TOLERANCE:.0e})"
            )),
            Some(_) => {}
        },
    }
    let residual = contour.shape_residual_relative;
    if residual.is_nan() || residual > RESIDUAL_TOLERANCE {
        reasons.push(format!(
            "the shape equation's residual is {:.2e} of its largest term (more than {RESIDUAL_TOLERANCE:.0e})",
            contour.shape_residual_relative
        ));
    }
    Ok(CheckReport {
        contour,
        resolve,
        stationary: reasons.is_empty(),
        reasons,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// [`crossing`] as every two pieces tested in order (what it replaced).
    fn crossing_by_pairs(r: &[f64], z: &[f64]) -> Option<(usize, usize)> {
        let n = r.len();
        let cross = |o: usize, a: usize, b: usize| {
            (r[a] - r[o]) * (z[b] - z[o]) - (z[a] - z[o]) * (r[b] - r[o])
        };
        for i in 0..n.saturating_sub(1) {
            for j in i + 2..n - 1 {
                let (d1, d2) = (cross(j, j + 1, i), cross(j, j + 1, i + 1));
                let (d3, d4) = (cross(i, i + 1, j), cross(i, i + 1, j + 1));
                if d1 * d2 < 0.0 && d3 * d4 < 0.0 {
                    return Some((i + 1, j + 1));
                }
            }
        }
        None
    }

    #[test]
    fn the_sweep_finds_the_first_crossing_of_every_pair_test() {
        // Random walks (a linear congruential generator: no dependence on a seed crate), some
        // crossing themselves many times, and closed smooth meridians, which do not.
        let mut state = 12345u64;
        let mut next = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for n in [4usize, 5, 9, 30, 120] {
            for _ in 0..40 {
                let (mut r, mut z) = (vec![0.0], vec![0.0]);
                for _ in 1..n {
                    r.push(r.last().unwrap() + next());
                    z.push(z.last().unwrap() + next());
                }
                assert_eq!(crossing(&r, &z), crossing_by_pairs(&r, &z), "{r:?} {z:?}");
            }
        }
        let m = 2000;
        let (r, z): (Vec<f64>, Vec<f64>) = (0..m)
            .map(|i| {
                let t = PI * i as f64 / (m - 1) as f64;
                (1.1 * t.sin(), 0.9 * t.cos())
            })
            .unzip();
        assert_eq!(crossing(&r, &z), None);
        // A figure eight's crossing.
        let (r, z): (Vec<f64>, Vec<f64>) = (0..200)
            .map(|i| {
                let t = 2.0 * PI * i as f64 / 199.0;
                (2.0 + t.sin(), (2.0 * t).sin())
            })
            .unzip();
        assert_eq!(crossing(&r, &z), crossing_by_pairs(&r, &z));
        assert!(crossing(&r, &z).is_some());
    }
}
