//! Self-contact: how close the meridian comes to itself, or to the axis away from the poles.
//!
//! A converged shape solves the equations whether or not its surface passes through itself:
//! the shooting never looks at the shape as a whole, so a meridian can cross itself (a negative
//! reduced volume is the extreme case), two dimpled poles can meet and pass, and a neck can
//! close onto the axis. None of those is a vesicle. This module measures the **gap**, the
//! smallest of
//!
//! * the distance of the meridian to the axis at an interior local minimum of `r` (a neck;
//!   near the poles `r` falls to zero by construction and does not count), and
//! * the distance between two parts of the meridian that face each other: the two poles (their
//!   distance is the height: for a convex shape the only such pair, for a dimpled one where it
//!   closes first), or a local minimum of `|p(s) - p(s')|` away from `s = s'` (a *double
//!   normal*: the chord is perpendicular to the meridian at both ends); zero where the meridian
//!   crosses itself.
//!
//! Between its samples (one per integration step, with the tangent `(cos psi, -sin psi)`) the
//! meridian is taken as the cubic Hermite curve through them, so the gap is resolved far below
//! the sample spacing. The search compares every pair of samples (`O(N^2)` distances), on a
//! meridian decimated to at most 128 of them when it has more (a fraction of a millisecond), and
//! refines each discrete local minimum, and each crossing, among the full-resolution samples and
//! cubic pieces around it.

use crate::observables::ContourPoint;
use serde::Serialize;

/// Where the gap of a shape is.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum GapKind {
    /// A neck: the meridian's distance to the axis at an interior minimum of `r`, at `s`.
    Axis {
        /// Arclength of the neck.
        s: f64,
    },
    /// Two parts of the meridian facing each other, at arclengths `s1 < s2`.
    Itself {
        /// The first arclength.
        s1: f64,
        /// The second arclength.
        s2: f64,
    },
    /// Nothing found (a meridian of fewer than two samples).
    None,
}

/// The gap of a shape.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Gap {
    /// The smallest distance found (infinite when there is none).
    pub distance: f64,
    /// Where.
    pub at: GapKind,
}

/// A sample of the meridian: arclength, position and unit tangent.
#[derive(Clone, Copy, Debug)]
struct Node {
    s: f64,
    p: [f64; 2],
    t: [f64; 2],
}

fn node(s: f64, r: f64, z: f64, psi: f64) -> Node {
    Node {
        s,
        p: [r, z],
        t: [psi.cos(), -psi.sin()],
    }
}

/// The point at `u` in `[0, 1]` of the cubic Hermite piece from `a` to `b`.
fn hermite(a: &Node, b: &Node, u: f64) -> [f64; 2] {
    let h = b.s - a.s;
    let (h00, h10, h01, h11) = (
        (1.0 + 2.0 * u) * (1.0 - u).powi(2),
        u * (1.0 - u).powi(2),
        u * u * (3.0 - 2.0 * u),
        u * u * (u - 1.0),
    );
    [0, 1].map(|c| h00 * a.p[c] + h10 * h * a.t[c] + h01 * b.p[c] + h11 * h * b.t[c])
}

fn distance(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

/// The smallest of `f` over `[lo, hi]` by golden-section search (`f` unimodal there), and
/// where.
fn golden(f: impl Fn(f64) -> f64, lo: f64, hi: f64) -> (f64, f64) {
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let (mut a, mut b) = (lo, hi);
    let mut c = b - g * (b - a);
    let mut d = a + g * (b - a);
    let (mut fc, mut fd) = (f(c), f(d));
    for _ in 0..40 {
        if fc < fd {
            b = d;
            (d, fd) = (c, fc);
            c = b - g * (b - a);
            fc = f(c);
        } else {
            a = c;
            (c, fc) = (d, fd);
            d = a + g * (b - a);
            fd = f(d);
        }
    }
    let x = 0.5 * (a + b);
    (f(x), x)
}

/// The meridian from pole to pole: the contour with the two poles added.
fn meridian(contour: &[ContourPoint], length: f64, height: f64) -> Vec<Node> {
    let mut nodes = Vec::with_capacity(contour.len() + 2);
    nodes.push(node(0.0, 0.0, height, 0.0));
    nodes.extend(contour.iter().map(|p| node(p.s, p.r, p.z, p.psi)));
    nodes.push(node(length, 0.0, 0.0, std::f64::consts::PI));
    nodes
}

/// A position on the meridian: piece `k` (from node `k` to `k + 1`) at `u`.
fn at(nodes: &[Node], k: usize, u: f64) -> [f64; 2] {
    hermite(&nodes[k], &nodes[k + 1], u)
}

fn arclength(nodes: &[Node], k: usize, u: f64) -> f64 {
    nodes[k].s + u * (nodes[k + 1].s - nodes[k].s)
}

/// The neck gap: the smallest `r` at an interior local minimum.
fn axis_gap(nodes: &[Node]) -> Gap {
    let mut best = Gap {
        distance: f64::INFINITY,
        at: GapKind::None,
    };
    for i in 2..nodes.len().saturating_sub(2) {
        let r = |k: usize| nodes[k].p[0];
        if !(r(i) <= r(i - 1) && r(i) <= r(i + 1)) {
            continue;
        }
        // The minimum lies on one of the two pieces around sample i.
        for k in [i - 1, i] {
            let (value, u) = golden(|u| at(nodes, k, u)[0], 0.0, 1.0);
            if value < best.distance {
                best = Gap {
                    distance: value.max(0.0),
                    at: GapKind::Axis {
                        s: arclength(nodes, k, u),
                    },
                };
            }
        }
    }
    best
}

/// The most samples the search compares pairwise; longer meridians are decimated for the
/// search and refined at full resolution around what it finds.
const SEARCH_SAMPLES: usize = 128;

fn distance2(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)
}

/// The gap between two facing parts: zero if two pieces cross; else the smallest of the two
/// poles' distance (a double normal of every meridian: both tangents are horizontal, the chord
/// vertical) and the discrete local minima of the sample distance that are double normals (the
/// chord within 30 degrees of perpendicular to both tangents, which rules out neighbours along
/// the meridian, whose chord runs along it), each refined on the cubic pieces around it.
///
/// The pairwise search runs on every `stride`-th sample (at most [`SEARCH_SAMPLES`] of them);
/// a crossing or minimum found there is looked for again among the full-resolution samples
/// within a stride of it.
fn facing_gap(nodes: &[Node]) -> Gap {
    let n = nodes.len();
    let (first, last) = (nodes[0], nodes[n - 1]);
    let mut best = Gap {
        distance: distance(first.p, last.p),
        at: GapKind::Itself {
            s1: first.s,
            s2: last.s,
        },
    };
    if n < 5 {
        return best;
    }
    let stride = n.div_ceil(SEARCH_SAMPLES);
    let mut coarse: Vec<usize> = (0..n).step_by(stride).collect();
    if coarse.last() != Some(&(n - 1)) {
        coarse.push(n - 1);
    }
    let c = coarse.len();
    let window = |k: usize| {
        let lo = coarse[k.saturating_sub(1)];
        let hi = coarse[(k + 1).min(c - 1)];
        lo..hi
    };
    // Crossings of coarse chords, confirmed among the fine pieces they cover.
    let sampled: Vec<Node> = coarse.iter().map(|&i| nodes[i]).collect();
    for (a, b) in crossings(&sampled) {
        for fa in window(a).chain([coarse[a]]) {
            for fb in window(b).chain([coarse[b]]) {
                if fb >= fa + 2 && fb + 1 < n && fa + 1 < n && crosses(nodes, fa, fb) {
                    return Gap {
                        distance: 0.0,
                        at: GapKind::Itself {
                            s1: nodes[fa].s,
                            s2: nodes[fb].s,
                        },
                    };
                }
            }
        }
    }
    for (i, j) in facing_minima(&sampled) {
        // The closest full-resolution pair near the coarse one, refined on its pieces.
        let (mut fi, mut fj, mut closest) = (coarse[i], coarse[j], f64::INFINITY);
        for a in window(i).chain([coarse[i]]) {
            for b in window(j).chain([coarse[j]]) {
                let d = distance2(nodes[a].p, nodes[b].p);
                if b >= a + 3 && d < closest {
                    (fi, fj, closest) = (a, b, d);
                }
            }
        }
        let refined = refine(nodes, fi, fj);
        if refined.distance < best.distance {
            best = refined;
        }
    }
    best
}

/// The pairs `(i, j)`, `j >= i + 3`, whose squared distance no valid neighbouring pair
/// `(i +- 1, j +- 1)` undercuts and whose chord faces both tangents ([`facing`]): the
/// discrete double normals, in order (by `i`, then `j`).
fn facing_minima(sampled: &[Node]) -> Vec<(usize, usize)> {
    let c = sampled.len();
    // Squared distances one row at a time, each computed once, from coordinates stored apart
    // (so a row is a vectorised loop); the test below compares every pair with its eight
    // neighbours, in the rows before and after as well as its own, so three rows are held.
    let xs: Vec<f64> = sampled.iter().map(|n| n.p[0]).collect();
    let zs: Vec<f64> = sampled.iter().map(|n| n.p[1]).collect();
    let fill = |row: &mut [f64], i: usize| {
        if i + 3 < c {
            let (x, z) = (xs[i], zs[i]);
            let (row, xr, zr) = (&mut row[i + 3..c], &xs[i + 3..c], &zs[i + 3..c]);
            for k in 0..row.len() {
                row[k] = (x - xr[k]).powi(2) + (z - zr[k]).powi(2);
            }
        }
    };
    // Row `i` holds `|p_i - p_j|^2` for `j >= i + 3`; the rows before and after, when there
    // are, in `before` and `after`.
    let (mut before, mut row, mut after) = (vec![0.0; c], vec![0.0; c], vec![0.0; c]);
    fill(&mut row, 0);
    fill(&mut after, 1);
    let (mut minima, mut found) = (Vec::new(), Vec::new());
    for i in 0..c.saturating_sub(3) {
        if i > 0 {
            // Shift: the row before is this one's, this one is the next, the next is new.
            std::mem::swap(&mut before, &mut row);
            std::mem::swap(&mut row, &mut after);
            fill(&mut after, i + 1);
        }
        // A minimum along the row first (cheap), then against every valid neighbour:
        // `(a, b)` for `a` in `i - 1..=i + 1` and `b` in `j - 1..=j + 1`, other than `(i, j)`,
        // with `b < c` and `b > a + 2` (so `b >= a + 3`, where row `a` is set).
        row_minima(&row[i + 3..c], &mut minima);
        for j in minima.iter().map(|k| k + i + 3) {
            let here = row[j];
            let lower =
                |r: &[f64], a: usize| (j - 1..=j + 1).any(|b| b < c && b > a + 2 && r[b] < here);
            // (Along the row itself, the test above has just found none lower.)
            let lower_neighbour = (i > 0 && lower(&before, i - 1)) || lower(&after, i + 1);
            if !lower_neighbour && facing(&sampled[i], &sampled[j]) {
                found.push((i, j));
            }
        }
    }
    found
}

/// The positions `k` in `row` where no neighbour `row[k - 1]`, `row[k + 1]` (where there is
/// one) is smaller, in increasing order, into `out` (cleared first). Eight at a time, without
/// a branch until a chunk has one.
// `!(a < b)` rather than `a >= b`: a NaN distance is then a minimum, as in the search this
// replaced (the tests hold the two equal).
#[allow(clippy::neg_cmp_op_on_partial_ord)]
fn row_minima(row: &[f64], out: &mut Vec<usize>) {
    out.clear();
    let m = row.len();
    if m < 2 {
        out.extend(0..m);
        return;
    }
    if !(row[1] < row[0]) {
        out.push(0);
    }
    // Interior positions k = 1..m - 1, the window row[k - 1..=k + 1] at once.
    let interior = m - 2;
    let mut start = 0;
    while start + 8 <= interior {
        let w = &row[start..start + 10];
        let mut mask = 0u32;
        for l in 0..8 {
            let (left, here, right) = (w[l], w[l + 1], w[l + 2]);
            mask |= u32::from(!(right < here) & !(left < here)) << l;
        }
        while mask != 0 {
            out.push(start + 1 + mask.trailing_zeros() as usize);
            mask &= mask - 1;
        }
        start += 8;
    }
    for k in start + 1..m - 1 {
        if !(row[k + 1] < row[k]) && !(row[k - 1] < row[k]) {
            out.push(k);
        }
    }
    if !(row[m - 2] < row[m - 1]) {
        out.push(m - 1);
    }
}

/// Whether the chord between two samples is within 30 degrees of perpendicular to both
/// tangents (more than 60 degrees from each).
fn facing(a: &Node, b: &Node) -> bool {
    let c = [b.p[0] - a.p[0], b.p[1] - a.p[1]];
    let length = c[0].hypot(c[1]);
    if length == 0.0 {
        return true;
    }
    let along = |t: [f64; 2]| (c[0] * t[0] + c[1] * t[1]).abs() / length;
    along(a.t) < 0.5 && along(b.t) < 0.5
}

/// Every two pieces, not neighbours, whose chords cross, in order (by the first piece, then
/// the second).
fn crossings(nodes: &[Node]) -> Vec<(usize, usize)> {
    overlapping_pieces(nodes.len(), |k| nodes[k].p, |lo, hi| crosses(nodes, lo, hi))
}

/// The pairs `(lo, hi)`, `hi >= lo + 2`, of pieces of the polyline through the `n` points
/// `at(0), ..., at(n - 1)` (piece `k` from point `k` to `k + 1`) whose bounding boxes overlap
/// and for which `keep(lo, hi)` holds, in order (by `lo`, then `hi`).
///
/// Only pieces whose bounding boxes overlap can cross: a sweep over the pieces sorted by the
/// bottom of their boxes pairs each with those that start below its top, and keeps those that
/// overlap in the first coordinate as well (the same pairs as a test of every two boxes:
/// `O(n log n)` on a meridian whose height is monotone between its turns, instead of
/// `O(n^2)`). A box with a NaN side overlaps nothing.
pub fn overlapping_pieces(
    n: usize,
    at: impl Fn(usize) -> [f64; 2],
    mut keep: impl FnMut(usize, usize) -> bool,
) -> Vec<(usize, usize)> {
    if n < 2 {
        return Vec::new();
    }
    let boxes: Vec<[f64; 4]> = (0..n - 1)
        .map(|k| {
            let (p, q) = (at(k), at(k + 1));
            [
                p[0].min(q[0]),
                p[0].max(q[0]),
                p[1].min(q[1]),
                p[1].max(q[1]),
            ]
        })
        .collect();
    let mut order: Vec<usize> = (0..n - 1)
        .filter(|&k| boxes[k].iter().all(|v| !v.is_nan()))
        .collect();
    order.sort_unstable_by(|&a, &b| boxes[a][2].total_cmp(&boxes[b][2]));
    let mut found = Vec::new();
    for (rank, &a) in order.iter().enumerate() {
        let x = boxes[a];
        for &b in &order[rank + 1..] {
            let y = boxes[b];
            // Sorted by the bottom: y starts no lower than x, so they overlap in z exactly
            // when y starts no higher than x's top, and no later box does if y does not.
            if y[2] > x[3] {
                break;
            }
            let (lo, hi) = (a.min(b), a.max(b));
            if hi >= lo + 2 && x[0] <= y[1] && y[0] <= x[1] && keep(lo, hi) {
                found.push((lo, hi));
            }
        }
    }
    found.sort_unstable();
    found
}

/// The smallest distance between the pieces around samples `i` and `j`.
fn refine(nodes: &[Node], i: usize, j: usize) -> Gap {
    let n = nodes.len();
    let pieces = |c: usize| {
        [c.saturating_sub(1), c]
            .into_iter()
            .filter(move |k| k + 1 < n)
    };
    let mut best = Gap {
        distance: distance(nodes[i].p, nodes[j].p),
        at: GapKind::Itself {
            s1: nodes[i].s,
            s2: nodes[j].s,
        },
    };
    for a in pieces(i) {
        for b in pieces(j) {
            if b <= a + 1 {
                continue;
            }
            let (mut u, mut v) = (0.5, 0.5);
            let mut value = f64::INFINITY;
            for _ in 0..20 {
                let q = at(nodes, b, v);
                (_, u) = golden(|x| distance(at(nodes, a, x), q), 0.0, 1.0);
                let p = at(nodes, a, u);
                let (dist, vv) = golden(|x| distance(p, at(nodes, b, x)), 0.0, 1.0);
                v = vv;
                if (value - dist).abs() <= 1e-15 * (1.0 + dist) {
                    value = dist;
                    break;
                }
                value = dist;
            }
            if value < best.distance {
                best = Gap {
                    distance: value,
                    at: GapKind::Itself {
                        s1: arclength(nodes, a, u),
                        s2: arclength(nodes, b, v),
                    },
                };
            }
        }
    }
    best
}

/// Whether the straight chords of pieces `a` and `b` cross (the meridian passed through itself
/// between those samples).
fn crosses(nodes: &[Node], a: usize, b: usize) -> bool {
    let (p, p2, q, q2) = (nodes[a].p, nodes[a + 1].p, nodes[b].p, nodes[b + 1].p);
    let cross = |o: [f64; 2], x: [f64; 2], y: [f64; 2]| {
        (x[0] - o[0]) * (y[1] - o[1]) - (x[1] - o[1]) * (y[0] - o[0])
    };
    let d1 = cross(q, q2, p);
    let d2 = cross(q, q2, p2);
    let d3 = cross(p, p2, q);
    let d4 = cross(p, p2, q2);
    d1 * d2 < 0.0 && d3 * d4 < 0.0
}

/// The gap of the shape with `contour` (north pole first), meridional `length` and `height`.
///
/// A meridian whose tilt rises monotonically from `0` to at most `pi` (`convex`) is known
/// without a search: `z_s = -sin psi <= 0` makes it a graph over `z`, which cannot cross
/// itself; `r_s = cos psi` changes sign once, so `r` has no interior minimum (no neck); and a
/// double normal needs the tangents at its ends to turn by `pi` between them (the chord's
/// direction lies between the two tangents' on a convex arc, and is perpendicular to both),
/// which only the poles do. Its gap is the height, where the search starts
/// (`facing_gap`); the search, a third of the observables' work on the default shape
/// (35k instructions of the default solve's 1.02M before this path), is left to shapes that
/// need it
/// (`a_convex_meridian_s_gap_is_the_full_search_s`).
pub fn gap(contour: &[ContourPoint], length: f64, height: f64) -> Gap {
    if convex(contour) {
        return Gap {
            distance: height.abs(),
            at: GapKind::Itself {
                s1: 0.0,
                s2: length,
            },
        };
    }
    searched_gap(contour, length, height)
}

/// Whether the sampled tilt is non-decreasing along the meridian and within `[0, pi]` (a
/// convex meridian; a NaN is not).
fn convex(contour: &[ContourPoint]) -> bool {
    let within = |psi: f64| (0.0..=std::f64::consts::PI).contains(&psi);
    contour.iter().all(|p| within(p.psi)) && contour.windows(2).all(|w| w[0].psi <= w[1].psi)
}

/// [`gap`] by the search, for any meridian.
fn searched_gap(contour: &[ContourPoint], length: f64, height: f64) -> Gap {
    let nodes = meridian(contour, length, height);
    let (axis, facing) = (axis_gap(&nodes), facing_gap(&nodes));
    if axis.distance <= facing.distance {
        axis
    } else {
        facing
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// The meridian of tilt `psi(s)` over `[0, length]` (so `r_s = cos psi`, `z_s = -sin psi`,
    /// the south pole at `z = 0`), integrated finely, sampled at `n - 1` interior points; and
    /// the dense polyline for reference.
    fn meridian_of(
        psi: impl Fn(f64) -> f64,
        length: f64,
        n: usize,
    ) -> (Vec<ContourPoint>, f64, Vec<[f64; 3]>) {
        let fine = 20_000;
        let h = length / fine as f64;
        let mut dense = vec![[0.0, 0.0, 0.0]]; // (s, r, z - h0)
        for k in 0..fine {
            let s = k as f64 * h;
            // Simpson on each step: exact enough for a test.
            let (a, m, b) = (psi(s), psi(s + 0.5 * h), psi(s + h));
            let dr = h / 6.0 * (a.cos() + 4.0 * m.cos() + b.cos());
            let dz = -h / 6.0 * (a.sin() + 4.0 * m.sin() + b.sin());
            let [_, r, z] = dense[k];
            dense.push([s + h, r + dr, z + dz]);
        }
        let height = -dense[fine][2];
        for p in &mut dense {
            p[2] += height;
        }
        let contour = (1..n)
            .map(|k| {
                let index = k * fine / n;
                let [s, r, z] = dense[index];
                ContourPoint {
                    s,
                    r,
                    z,
                    psi: psi(s),
                    psi_s: 0.0,
                    gamma: 0.0,
                    c1: 0.0,
                    c2: 0.0,
                    mean_curvature: 0.0,
                }
            })
            .collect();
        (contour, height, dense)
    }

    #[test]
    fn a_sphere_has_only_its_poles_facing_each_other() {
        // The unit sphere: no neck; its poles face each other across the diameter, 2 apart.
        let (c, height, _) = meridian_of(|s| s, PI, 40);
        assert!((height - 2.0).abs() < 1e-9);
        let g = gap(&c, PI, height);
        assert!((g.distance - 2.0).abs() < 1e-9, "{g:?}");
        match g.at {
            GapKind::Itself { s1, s2 } => assert!(s1 < 1e-6 && (s2 - PI).abs() < 1e-6),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn a_convex_meridian_s_gap_is_the_full_search_s() {
        // Prolate, spherical and oblate ellipse-like tilts, coarsely and finely sampled: the
        // shortcut gives the search's answer exactly; a dimpled one is left to the search.
        type Tilt = fn(f64) -> f64;
        let shapes: [(Tilt, f64); 4] = [
            (|s| s, PI),
            (
                |s| PI * (s / 3.0 + 0.15 * (2.0 * PI * s / 3.0).sin() / PI),
                3.0,
            ),
            (
                |s| PI * (s / 2.5 - 0.12 * (2.0 * PI * s / 2.5).sin() / PI),
                2.5,
            ),
            (|s| 0.5 * PI * (1.0 - (PI * s / 2.0).cos()), 2.0),
        ];
        for (psi, length) in shapes {
            for n in [8, 40, 300] {
                let (c, height, _) = meridian_of(psi, length, n);
                assert!(convex(&c), "n = {n}");
                assert_eq!(
                    gap(&c, length, height),
                    searched_gap(&c, length, height),
                    "n = {n}"
                );
            }
        }
        let dimpled = |s: f64| PI * s / 3.0 - 0.9 * (2.0 * PI * s / 3.0).sin();
        let (c, _, _) = meridian_of(dimpled, 3.0, 40);
        assert!(!convex(&c));
    }

    #[test]
    fn a_neck_is_its_distance_to_the_axis_resolved_between_samples() {
        // psi = pi s / L - 0.4 sin(4 pi s / L): psi = pi/2 at s = L/2 with psi_s < 0 there, so
        // r has an interior minimum, a neck, at the equator. Sampled at 40 points (a neck
        // about as coarse as spindle's own steps), the gap is the neck radius of the dense
        // curve to a small fraction of the sample spacing.
        let length = 4.0;
        let psi = |s: f64| PI * s / length - 0.4 * (4.0 * PI * s / length).sin();
        let (c, height, dense) = meridian_of(psi, length, 40);
        let g = gap(&c, length, height);
        let neck = dense
            .iter()
            .filter(|p| (p[0] - 2.0).abs() < 0.5)
            .map(|p| p[1])
            .fold(f64::INFINITY, f64::min);
        assert!(neck > 0.01, "the test shape has a real neck ({neck})");
        match g.at {
            GapKind::Axis { s } => assert!((s - 2.0).abs() < 1e-3, "{s}"),
            other => panic!("{other:?}"),
        }
        assert!((g.distance - neck).abs() < 1e-5, "{} vs {neck}", g.distance);
    }

    /// The figure eight `(2 + sin(2u)/2, sin u)` for `u` in `[-pi/2, 3pi/2]` in `n` samples:
    /// it passes `(2, 0)` twice, at `u = 0` and `u = pi`, crossing itself there.
    fn figure_eight(n: usize) -> Vec<Node> {
        let mut s = 0.0;
        let mut nodes: Vec<Node> = Vec::new();
        for k in 0..n {
            let u = -PI / 2.0 + 2.0 * PI * k as f64 / (n - 1) as f64;
            let p = [2.0 + (2.0 * u).sin() / 2.0, u.sin()];
            let d = [(2.0 * u).cos(), u.cos()];
            let norm = d[0].hypot(d[1]);
            if k > 0 {
                s += distance(nodes[k - 1].p, p);
            }
            nodes.push(Node {
                s,
                p,
                t: [d[0] / norm, d[1] / norm],
            });
        }
        nodes
    }

    #[test]
    fn a_meridian_that_crosses_itself_has_no_gap() {
        // Searched at full resolution (81 samples) and decimated (801 samples, every seventh
        // compared pairwise, the crossing confirmed among the fine pieces).
        for n in [81, 801] {
            let nodes = figure_eight(n);
            assert!(!crossings(&nodes).is_empty());
            assert_eq!(facing_gap(&nodes).distance, 0.0, "{n} samples");
            // Half of it does not cross.
            assert!(crossings(&nodes[..n / 2]).is_empty());
            assert!(facing_gap(&nodes[..n / 2]).distance > 0.0);
        }
    }

    /// The searches as they were, comparing every two samples and every two boxes, for the
    /// tests that the faster ones find the same pairs.
    mod brute {
        use super::super::*;

        /// Every two pieces, not neighbours, whose chords cross.
        pub(super) fn crossings(nodes: &[Node]) -> Vec<(usize, usize)> {
            let n = nodes.len();
            let boxes: Vec<[f64; 4]> = (0..n - 1)
                .map(|k| {
                    let (p, q) = (nodes[k].p, nodes[k + 1].p);
                    [
                        p[0].min(q[0]),
                        p[0].max(q[0]),
                        p[1].min(q[1]),
                        p[1].max(q[1]),
                    ]
                })
                .collect();
            let mut found = Vec::new();
            for a in 0..n - 1 {
                for b in (a + 2)..n - 1 {
                    let (x, y) = (boxes[a], boxes[b]);
                    let overlap = x[0] <= y[1] && y[0] <= x[1] && x[2] <= y[3] && y[2] <= x[3];
                    if overlap && crosses(nodes, a, b) {
                        found.push((a, b));
                    }
                }
            }
            found
        }

        /// The discrete double normals, every pair against every valid neighbour.
        pub(super) fn facing_minima(sampled: &[Node]) -> Vec<(usize, usize)> {
            let c = sampled.len();
            let d2 = |i: usize, j: usize| distance2(sampled[i].p, sampled[j].p);
            let mut found = Vec::new();
            for i in 0..c {
                for j in (i + 3)..c {
                    let here = d2(i, j);
                    let lower_neighbour = (-1i64..=1).any(|di| {
                        (-1i64..=1).any(|dj| {
                            let (a, b) = (i as i64 + di, j as i64 + dj);
                            (di, dj) != (0, 0)
                                && a >= 0
                                && (b as usize) < c
                                && b > a + 2
                                && d2(a as usize, b as usize) < here
                        })
                    });
                    if !lower_neighbour && facing(&sampled[i], &sampled[j]) {
                        found.push((i, j));
                    }
                }
            }
            found
        }
    }

    /// The sweep and the three-row search find the pairs the exhaustive searches find.
    fn same_pairs(nodes: &[Node]) -> Result<(), String> {
        if nodes.len() >= 2 && crossings(nodes) != brute::crossings(nodes) {
            return Err(format!("crossings of {} nodes differ", nodes.len()));
        }
        if facing_minima(nodes) != brute::facing_minima(nodes) {
            return Err(format!("facing minima of {} nodes differ", nodes.len()));
        }
        Ok(())
    }

    /// A polyline of `steps.len() + 1` nodes: each step turns the heading by `turn` and then
    /// goes `length` along it; the node's tangent is the heading, off by `skew`. With `grid`,
    /// positions are rounded to quarters (exact ties between distances).
    fn polyline(steps: &[(f64, f64, f64)], grid: bool) -> Vec<Node> {
        let (mut p, mut heading, mut s) = ([1.0, 0.0], 0.0f64, 0.0);
        let mut nodes = vec![Node {
            s,
            p,
            t: [1.0, 0.0],
        }];
        for &(turn, length, skew) in steps {
            heading += turn;
            let next = [p[0] + length * heading.cos(), p[1] - length * heading.sin()];
            let next = if grid {
                next.map(|v| (v * 4.0).round() / 4.0)
            } else {
                next
            };
            s += distance(p, next).max(1e-9);
            p = next;
            let psi = heading + skew;
            nodes.push(Node {
                s,
                p,
                t: [psi.cos(), -psi.sin()],
            });
        }
        nodes
    }

    proptest::proptest! {
        #![proptest_config(proptest::test_runner::Config {
            cases: 256,
            failure_persistence: None,
            rng_seed: proptest::test_runner::RngSeed::Fixed(4_711),
            ..proptest::test_runner::Config::default()
        })]
        /// Random polylines, from a few samples to several hundred, smooth or winding,
        /// crossing themselves or not, on a grid (ties) or not: the sweep and the three-row
        /// search find the pairs the exhaustive searches find.
        #[test]
        fn the_pruned_search_finds_the_exhaustive_pairs(
            steps in proptest::collection::vec((-1.0f64..1.0, 0.05f64..1.0, -0.3f64..0.3), 4..400),
            bend in 0.02f64..1.0,
            grid in proptest::bool::weighted(0.3),
        ) {
            let steps: Vec<_> = steps.iter().map(|&(t, l, k)| (t * bend, l, k)).collect();
            let nodes = polyline(&steps, grid);
            proptest::prop_assert_eq!(same_pairs(&nodes), Ok(()));
        }
    }

    #[test]
    fn the_pruned_search_finds_the_exhaustive_pairs_of_meridians() {
        // Convex, necked, dimpled and nearly touching meridians, at several resolutions, and
        // the figure eight.
        let shapes: [(&dyn Fn(f64) -> f64, f64); 5] = [
            (&|s: f64| s, PI),
            (&|s: f64| PI * s / 4.0 - 0.4 * (PI * s).sin(), 4.0),
            (&|s: f64| PI * s / 4.0 - 0.9 * (PI * s).sin(), 4.0),
            // A dimple at each pole (psi < 0 near the north pole, > pi near the south).
            (
                &|s: f64| PI * s / 5.0 - 1.2 * (2.0 * PI * s / 5.0).sin(),
                5.0,
            ),
            (
                &|s: f64| PI * s / 5.0 - 1.6 * (2.0 * PI * s / 5.0).sin(),
                5.0,
            ),
        ];
        let (mut checked, mut minima) = (0, 0);
        for (psi, length) in shapes {
            for n in [12, 40, 127, 129, 300, 1000] {
                let (contour, height, _) = meridian_of(psi, length, n);
                let nodes = meridian(&contour, length, height);
                assert_eq!(same_pairs(&nodes), Ok(()), "n = {n}");
                checked += 1;
                minima += facing_minima(&nodes).len();
            }
        }
        for n in [81, 801] {
            let nodes = figure_eight(n);
            for part in [&nodes[..], &nodes[..n / 2]] {
                assert_eq!(same_pairs(part), Ok(()));
            }
        }
        assert_eq!(checked, 30);
        // Not vacuous: the necked and dimpled ones have double normals.
        assert!(minima > 0);
    }
}
