//! What a solved shape reports: the scalar observables and the whole contour, from one
//! recorded integration of the converged unknowns. Units and signs are those of
//! [`crate::conventions`].

use crate::conventions::{force_from_eta, reduced_volume};
use crate::model::{State, hamiltonian, idx, principal_curvatures, reflect};
use crate::scene::{Quantity, Symmetry};
use crate::shooting::Recorded;
use serde::Serialize;

/// Scalar observables of a shape.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Observables {
    /// `nu = 3 V / (4 pi)` at area `4 pi` (computed as `6 sqrt(pi) V / A^(3/2)`).
    pub reduced_volume: f64,
    /// Meridional length `L`.
    pub length: f64,
    /// Pole-to-pole distance.
    pub height: f64,
    /// `P = p_ex - p_in`.
    pub pressure: f64,
    /// Tension `Sigma`.
    pub tension: f64,
    /// Tensile pole force `F l_c / (2 pi kappa)` (the paper's `2 Fbar`).
    pub force: f64,
    /// The multiplier `eta` (equal to `force`).
    pub eta: f64,
    /// North pole slope `a` (`psi = a s - (eta/2) s ln s + ...`).
    pub pole_slope: f64,
    /// South pole slope, for `symmetry = "none"`.
    pub pole_slope_south: Option<f64>,
    /// `E_b / (8 pi kappa)`.
    pub energy: f64,
    /// Area (4 pi at convergence).
    pub area: f64,
    /// Largest `|Ham|` over every integration step.
    pub hamiltonian_max: f64,
    /// Arclength offset at which the north pole series hands over to the integrator.
    pub pole_offset: f64,
    /// The same at the south pole, for `symmetry = "none"`.
    pub pole_offset_south: Option<f64>,
    /// The pole series' truncation estimate at the offset (the larger of the two poles);
    /// a solve counts as converged only if it is within the tolerance.
    pub pole_truncation: f64,
    /// For `symmetry = "none"`: the south chain's tension offset, zero at a solution (a
    /// diagnostic of the matching; see `shooting::Unknown::TensionSplit`).
    pub tension_split: Option<f64>,
    /// The smallest distance of the meridian to itself or to the axis away from the poles
    /// ([`crate::contact`]); for a convex shape the height.
    pub min_gap: f64,
    /// Whether `min_gap` is within the tolerance: the surface touches or passes through itself,
    /// so the shape solves the equations but is no vesicle.
    pub self_contact: bool,
    /// The smallest meridional curvature `c1 = -psi_s` over the contour (from `s0` to
    /// `L - s0`: with a pole force `c1` diverges like `(eta/2) ln s` at the poles).
    pub c1_min: f64,
    /// The largest `c1` over the contour.
    pub c1_max: f64,
}

impl Observables {
    /// The value of a quantity a run may fix.
    pub fn value(&self, q: Quantity) -> f64 {
        match q {
            Quantity::ReducedVolume => self.reduced_volume,
            Quantity::Force => self.force,
            Quantity::Length => self.length,
            Quantity::Height => self.height,
            Quantity::Pressure => self.pressure,
            Quantity::Tension => self.tension,
        }
    }

    /// The scalar named `name` (its JSON key), for the studies that compare shapes
    /// quantity by quantity (`spindle bench`, `spindle crossval`); `None` for another name.
    pub fn named(&self, name: &str) -> Option<f64> {
        Some(match name {
            "reduced_volume" => self.reduced_volume,
            "length" => self.length,
            "height" => self.height,
            "pressure" => self.pressure,
            "tension" => self.tension,
            "force" => self.force,
            "energy" => self.energy,
            "area" => self.area,
            "pole_slope" => self.pole_slope,
            _ => return None,
        })
    }
}

/// `|a - b| / max(|b|, 1)`: the error of `a` against the reference `b`, relative where `b`
/// is large and absolute where it is small (the measure of `spindle bench` and `crossval`).
pub fn relative_error(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1.0)
}

/// One point of the contour.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ContourPoint {
    /// Arclength from the north pole.
    pub s: f64,
    /// Distance from the axis.
    pub r: f64,
    /// Height above the south pole.
    pub z: f64,
    /// Tilt angle.
    pub psi: f64,
    /// `d psi / ds`.
    pub psi_s: f64,
    /// The multiplier function `gamma`.
    pub gamma: f64,
    /// Meridional curvature `c1 = -psi_s`.
    pub c1: f64,
    /// Azimuthal curvature `c2 = -sin psi / r`.
    pub c2: f64,
    /// Mean curvature `H = -(c1 + c2) / 2`.
    pub mean_curvature: f64,
}

impl ContourPoint {
    fn new(s: f64, z: f64, y: &State) -> Self {
        let (c1, c2) = principal_curvatures(y);
        Self {
            s,
            r: y[idx::R],
            z,
            psi: y[idx::PSI],
            psi_s: y[idx::PSI_S],
            gamma: y[idx::GAMMA],
            c1,
            c2,
            mean_curvature: -0.5 * (c1 + c2),
        }
    }
}

/// A solved shape.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Shape {
    /// Scalars.
    pub observables: Observables,
    /// The whole contour, north pole to south pole, from `s0` to `L - s0`.
    pub contour: Vec<ContourPoint>,
    /// The stretches between the poles and the contour's ends, north then south, where the
    /// pole series holds (`None` where the contour reaches the poles itself, as the spectral
    /// solver's does): sampled for output ([`Self::closed_contour`]), not for the observables.
    #[serde(skip)]
    pub caps: Option<[PoleCap; 2]>,
}

/// The stretch of a shooting meridian between a pole and its chain's first sample, at the
/// pole offset `s0`, where the pole series the chain started from holds to the tolerance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PoleCap {
    /// The series.
    pub series: crate::series::PoleSeries,
    /// The pole offset.
    pub s0: f64,
}

impl PoleCap {
    /// The arclengths from the pole at which the cap is sampled, and the series' states there.
    fn samples(&self) -> (Vec<f64>, Vec<State>) {
        let at: Vec<f64> = (1..CAP_SAMPLES)
            .map(|k| self.s0 * k as f64 / CAP_SAMPLES as f64)
            .collect();
        let states = self.series.states_at(&at);
        (at, states)
    }
}

/// Samples of a pole cap in [`Shape::closed_contour`], the pole offset divided evenly: the
/// contour then comes within `s0 / CAP_SAMPLES` of the axis (within `6e-3` of it at the
/// largest offset spindle chooses, `0.1`), where `spindle check` joins it to the pole.
pub const CAP_SAMPLES: usize = 16;

impl Shape {
    /// The number of points of [`Self::closed_contour`] (`contour_points` in outputs).
    pub fn closed_contour_len(&self) -> usize {
        self.contour.len() + self.caps.map_or(0, |_| 2 * (CAP_SAMPLES - 1))
    }

    /// The contour with its pole caps sampled ([`CAP_SAMPLES`] per pole, from the series):
    /// from within `s0 / CAP_SAMPLES` of the north pole to as near the south pole. What
    /// `contour.csv` holds. (The pole itself is left out: its azimuthal curvature is a limit,
    /// and under a pole force the curvature diverges there like `ln s`.)
    pub fn closed_contour(&self) -> Vec<ContourPoint> {
        let Some([north, south]) = &self.caps else {
            return self.contour.clone();
        };
        let (length, height) = (self.observables.length, self.observables.height);
        let mut out = Vec::with_capacity(self.closed_contour_len());
        let (at, states) = north.samples();
        out.extend(
            at.iter()
                .zip(&states)
                .map(|(s, y)| ContourPoint::new(*s, height + y[idx::Z], y)),
        );
        out.extend_from_slice(&self.contour);
        // The south cap as the south half is placed: `s = L - sigma`, reflected.
        let (at, states) = south.samples();
        out.extend(
            at.iter()
                .zip(&states)
                .rev()
                .map(|(sigma, y)| ContourPoint::new(length - sigma, -y[idx::Z], &reflect(y))),
        );
        out
    }
}

/// Observables and contour of a recorded shape; `tolerance` is the distance below which the
/// meridian counts as touching itself.
pub fn shape(recorded: &Recorded, symmetry: Symmetry, tolerance: f64) -> Shape {
    let point = &recorded.point;
    let ends: Vec<&State> = recorded
        .chains
        .iter()
        .map(|c| c.path.states.last().expect("recorded chains have samples"))
        .collect();
    let halves = symmetry.copies();
    let total = |c: usize| halves * ends.iter().map(|e| e[c]).sum::<f64>();
    let area = total(idx::AREA);
    let volume = total(idx::VOLUME);
    let height = -total(idx::Z);
    let hamiltonian_max = recorded
        .chains
        .iter()
        .flat_map(|c| c.path.states.iter())
        .map(|y| hamiltonian(y, &point.params).abs())
        .fold(0.0f64, f64::max);
    let length = point.length;

    // North half: z measured from the south pole is height + z_rel.
    let north = &recorded.chains[0].path;
    // South half: the mirror image of the north chain, or the south chain, in s = L - sigma.
    let south = match symmetry {
        Symmetry::Mirror => north,
        Symmetry::None => &recorded.chains[1].path,
    };
    let mut contour = Vec::with_capacity(north.s.len() + south.s.len());
    contour.extend(
        north
            .s
            .iter()
            .zip(&north.states)
            .map(|(s, y)| ContourPoint::new(*s, height + y[idx::Z], y)),
    );
    contour.extend(
        south
            .s
            .iter()
            .zip(&south.states)
            .rev()
            .skip(1) // the matching point is already there
            .map(|(sigma, y)| ContourPoint::new(length - sigma, -y[idx::Z], &reflect(y))),
    );

    let south_chain = (symmetry == Symmetry::None).then(|| recorded.chains[1].s0);
    let cap = |c: &crate::shooting::chain::Recording| PoleCap {
        series: c.series,
        s0: c.s0,
    };
    let south_recording = match symmetry {
        Symmetry::Mirror => &recorded.chains[0],
        Symmetry::None => &recorded.chains[1],
    };
    let caps = Some([cap(&recorded.chains[0]), cap(south_recording)]);
    let truncation = recorded
        .chains
        .iter()
        .map(|c| c.truncation)
        .fold(0.0f64, f64::max);
    let gap = crate::contact::gap(&contour, length, height);
    let (c1_min, c1_max) = contour
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
            (lo.min(p.c1), hi.max(p.c1))
        });
    Shape {
        observables: Observables {
            reduced_volume: reduced_volume(area, volume),
            length,
            height,
            pressure: point.params.pressure,
            tension: point.params.sigma,
            force: force_from_eta(point.params.eta),
            eta: point.params.eta,
            pole_slope: point.slope,
            pole_slope_south: south_chain.map(|_| point.slope_south),
            energy: total(idx::ENERGY),
            area,
            hamiltonian_max,
            pole_offset: recorded.chains[0].s0,
            pole_truncation: truncation,
            pole_offset_south: south_chain,
            tension_split: south_chain.map(|_| point.tension_split),
            min_gap: gap.distance,
            self_contact: gap.distance <= tolerance,
            c1_min,
            c1_max,
        },
        contour,
        caps,
    }
}

/// `true` if every reported number is finite (a report never carries NaN).
pub fn all_finite(shape: &Shape) -> bool {
    let o = &shape.observables;
    [
        o.reduced_volume,
        o.length,
        o.height,
        o.pressure,
        o.tension,
        o.force,
        o.pole_slope,
        o.energy,
        o.area,
        o.hamiltonian_max,
        o.pole_offset,
        o.pole_truncation,
        o.eta,
        o.min_gap,
        o.c1_min,
        o.c1_max,
    ]
    .iter()
    .chain(
        [o.pole_slope_south, o.pole_offset_south, o.tension_split]
            .iter()
            .flatten(),
    )
    .all(|v| v.is_finite())
        && shape.contour.iter().all(|p| {
            [
                p.s,
                p.r,
                p.z,
                p.psi,
                p.psi_s,
                p.gamma,
                p.c1,
                p.c2,
                p.mean_curvature,
            ]
            .iter()
            .all(|v| v.is_finite())
        })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solve::{SolveReport, solve};
    use std::f64::consts::PI;

    /// configs/sphere.toml: tension and pressure fixed at Sigma and -2 Sigma, Newton started
    /// away from the answer; the only closed stationary shape is the unit sphere.
    const SPHERE: &str = "[fixed]\ntension = 3.0\npressure = -6.0\n\
        [guess]\npole_slope = 0.8\nlength = 3.4\n[solver]\ntolerance = 1e-12\n";
    const SIGMA: f64 = 3.0;

    fn solved(text: &str) -> SolveReport {
        let run = crate::config::parse(text, "test").expect("a valid config");
        let report = solve(&run);
        assert!(report.converged(), "{:?}: {:?}", report.status, report.hint);
        report
    }

    fn sphere() -> Shape {
        solved(SPHERE).converged_shape().unwrap().clone()
    }

    /// Checks what every contour must satisfy: strictly increasing `s` from the north pole's
    /// offset to `L` minus the south pole's, `z` from `height` to 0 and `r` from 0 to 0 up to
    /// those offsets (`|r_s|, |z_s| <= 1`), and curvatures consistent with the state.
    fn assert_whole_contour(shape: &Shape) {
        let o = &shape.observables;
        let c = &shape.contour;
        let s0 = o.pole_offset;
        let s0_south = o.pole_offset_south.unwrap_or(s0);
        assert!(c.len() >= 4);
        assert!(
            c.windows(2).all(|w| w[1].s > w[0].s),
            "sorted in s, no repeats"
        );
        let (first, last) = (c[0], c[c.len() - 1]);
        assert_eq!(first.s, s0);
        assert!((last.s - (o.length - s0_south)).abs() <= 1e-15 * o.length);
        assert!(
            (first.z - o.height).abs() <= s0,
            "z = {} at s0, height {}",
            first.z,
            o.height
        );
        assert!(last.z.abs() <= s0_south, "z = {} at L - s0", last.z);
        assert!(first.r > 0.0 && first.r <= s0);
        assert!(last.r > 0.0 && last.r <= s0_south);
        for p in c {
            assert_eq!(p.c1, -p.psi_s);
            assert!((p.c2 + p.psi.sin() / p.r).abs() <= 1e-15 * p.c2.abs().max(1.0));
            assert!(
                (p.mean_curvature + 0.5 * (p.c1 + p.c2)).abs()
                    <= 1e-15 * p.mean_curvature.abs().max(1.0)
            );
        }
    }

    #[test]
    fn unit_sphere_scalars_are_exact() {
        let shape = sphere();
        let o = &shape.observables;
        // Newton stops at 1e-12 and the integrator runs at 1e-13; 1e-10 leaves room for the
        // accumulation over the contour and is still far below any slip in a convention (a
        // missing factor 2 for the mirror half, a sign of the height: O(1)).
        let tol = 1e-10;
        for (name, value, exact) in [
            ("energy", o.energy, 1.0),
            ("reduced volume", o.reduced_volume, 1.0),
            ("height", o.height, 2.0),
            ("length", o.length, PI),
            ("area", o.area, 4.0 * PI),
            ("pole slope", o.pole_slope, 1.0),
            ("force", o.force, 0.0),
        ] {
            assert!((value - exact).abs() < tol, "{name}: {value} vs {exact}");
        }
        // Fixed quantities are reported as given.
        assert_eq!(o.tension, SIGMA);
        assert_eq!(o.pressure, -2.0 * SIGMA);
        assert_eq!(o.force, o.eta);
        assert!(o.hamiltonian_max < tol, "{}", o.hamiltonian_max);
        assert!(o.pole_truncation <= 1e-12);
        // Mirror symmetry: no south pole quantities, no tension split.
        assert_eq!(o.pole_slope_south, None);
        assert_eq!(o.pole_offset_south, None);
        assert_eq!(o.tension_split, None);
        assert!(all_finite(&shape));
    }

    #[test]
    fn unit_sphere_contour_is_the_exact_profile() {
        // psi = s, r = sin s, z = 1 + cos s (south pole at z = 0), gamma = (Sigma/2) sin 2s,
        // c1 = c2 = -1 and H = 1 everywhere, on both the integrated (north) half and the
        // mirrored (south) half.
        let shape = sphere();
        assert_whole_contour(&shape);
        let c = &shape.contour;
        let length = shape.observables.length;
        let tol = 1e-10;
        let mut south_half = 0;
        for p in c {
            let s = p.s;
            south_half += usize::from(s > length / 2.0);
            for (name, value, exact) in [
                ("psi", p.psi, s),
                ("psi_s", p.psi_s, 1.0),
                ("r", p.r, s.sin()),
                ("z", p.z, 1.0 + s.cos()),
                ("gamma", p.gamma, 0.5 * SIGMA * (2.0 * s).sin()),
                ("c1", p.c1, -1.0),
                ("c2", p.c2, -1.0),
                ("H", p.mean_curvature, 1.0),
            ] {
                assert!(
                    (value - exact).abs() < tol,
                    "s = {s}: {name} = {value} vs {exact}"
                );
            }
        }
        // The mirrored half is as long as the integrated one, without the equator twice.
        assert_eq!(2 * south_half + 1, c.len(), "{} of {}", south_half, c.len());
    }

    #[test]
    fn mirror_contour_is_symmetric_about_the_equator() {
        // The free prolate at nu = 0.9: the south half is the reflected north half, point by
        // point: s -> L - s, z -> height - z, psi -> pi - psi, gamma -> -gamma.
        let report = solved("[fixed]\nreduced_volume = 0.9\nforce = 0.0\n");
        let shape = report.converged_shape().unwrap();
        assert_whole_contour(shape);
        let o = &shape.observables;
        let c = &shape.contour;
        let n = c.len();
        assert_eq!(n % 2, 1, "the equator once, the rest in pairs");
        // Pairs (i, n - 1 - i) away from the equator, which is its own mirror image.
        for (p, q) in c.iter().zip(c.iter().rev()).take(n / 2) {
            let eps = 1e-13;
            assert!((p.s + q.s - o.length).abs() < eps);
            assert!((p.z + q.z - o.height).abs() < eps);
            assert!((p.psi + q.psi - PI).abs() < eps);
            assert_eq!(p.r, q.r);
            assert_eq!(p.psi_s, q.psi_s);
            assert_eq!(p.gamma, -q.gamma);
            assert_eq!(p.c1, q.c1);
            assert!(
                (p.mean_curvature - q.mean_curvature).abs() < eps * p.mean_curvature.abs().max(1.0)
            );
        }
        // The equator: psi = pi/2 (to the tolerance) at s = L/2, the widest point.
        let equator = c[n / 2];
        assert!((equator.s - o.length / 2.0).abs() < 1e-13);
        assert!((equator.psi - PI / 2.0).abs() < 1e-8);
        assert!(equator.gamma.abs() < 1e-8);
        assert_eq!(equator.z, o.height / 2.0);
        assert!(c.iter().all(|p| p.r <= equator.r + 1e-12));
        assert_eq!(o.tension_split, None);
        assert!(all_finite(shape));
    }

    #[test]
    fn asymmetric_shape_reports_a_small_tension_split() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/asymmetric.toml");
        let run = crate::config::load(&path).expect("configs/asymmetric.toml");
        assert_eq!(run.scene.symmetry, Symmetry::None);
        let report = solve(&run);
        assert!(report.converged(), "{:?}", report.hint);
        let shape = report.converged_shape().unwrap();
        let o = &shape.observables;
        // lambda is forced to zero by a residual row held to the tolerance 1e-10; 1e-8 allows
        // for that row's scaling and is still far below any physical tension (O(1)).
        let split = o.tension_split.expect("symmetry = none reports the split");
        assert!(split.abs() < 1e-8, "tension_split = {split}");
        assert!(o.pole_slope_south.is_some());
        assert!(o.pole_offset_south.is_some());
        assert!(
            o.pole_slope_south != Some(o.pole_slope),
            "an asymmetric shape"
        );
        assert_whole_contour(shape);
        assert!(all_finite(shape));
        // Both chains together cover the area 4 pi once (not twice, as a mirror half would).
        assert!((o.area - 4.0 * PI).abs() < 1e-8, "{}", o.area);
        assert!(o.reduced_volume > 0.0 && (o.reduced_volume - 0.9).abs() < 1e-8);
    }

    #[test]
    fn all_finite_rejects_any_non_finite_reported_number() {
        let shape = sphere();
        assert!(all_finite(&shape));
        type Scalar = fn(&mut Observables) -> &mut f64;
        let scalars: [(&str, Scalar); 12] = [
            ("reduced_volume", |o| &mut o.reduced_volume),
            ("length", |o| &mut o.length),
            ("height", |o| &mut o.height),
            ("pressure", |o| &mut o.pressure),
            ("tension", |o| &mut o.tension),
            ("force", |o| &mut o.force),
            ("pole_slope", |o| &mut o.pole_slope),
            ("energy", |o| &mut o.energy),
            ("area", |o| &mut o.area),
            ("hamiltonian_max", |o| &mut o.hamiltonian_max),
            ("pole_offset", |o| &mut o.pole_offset),
            ("pole_truncation", |o| &mut o.pole_truncation),
        ];
        for (name, field) in scalars {
            for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                let mut s = shape.clone();
                *field(&mut s.observables) = bad;
                assert!(!all_finite(&s), "{name} = {bad}");
            }
        }
        type Column = fn(&mut ContourPoint) -> &mut f64;
        let columns: [(&str, Column); 9] = [
            ("s", |p| &mut p.s),
            ("r", |p| &mut p.r),
            ("z", |p| &mut p.z),
            ("psi", |p| &mut p.psi),
            ("psi_s", |p| &mut p.psi_s),
            ("gamma", |p| &mut p.gamma),
            ("c1", |p| &mut p.c1),
            ("c2", |p| &mut p.c2),
            ("mean_curvature", |p| &mut p.mean_curvature),
        ];
        let middle = shape.contour.len() / 2;
        for (name, field) in columns {
            for at in [0, middle, shape.contour.len() - 1] {
                let mut s = shape.clone();
                *field(&mut s.contour[at]) = f64::NAN;
                assert!(!all_finite(&s), "contour[{at}].{name} = NaN");
            }
        }
    }

    #[test]
    fn all_finite_checks_every_reported_number() {
        // The documentation says "every reported number"; eta, pole_slope_south,
        // pole_offset_south and tension_split are reported too.
        let shape = sphere();
        type Field = fn(&mut Observables);
        let fields: [(&str, Field); 4] = [
            ("eta", |o| o.eta = f64::NAN),
            ("pole_slope_south", |o| o.pole_slope_south = Some(f64::NAN)),
            ("pole_offset_south", |o| {
                o.pole_offset_south = Some(f64::NAN)
            }),
            ("tension_split", |o| o.tension_split = Some(f64::NAN)),
        ];
        for (name, set) in fields {
            let mut s = shape.clone();
            set(&mut s.observables);
            assert!(!all_finite(&s), "{name} = NaN passes all_finite");
        }
    }
}
