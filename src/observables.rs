//! What a solved shape reports: the scalar observables and the whole contour, from one
//! recorded integration of the converged unknowns. Units and signs are those of
//! [`crate::conventions`].

use crate::conventions::{force_from_eta, reduced_volume};
use crate::model::{State, hamiltonian, idx, principal_curvatures, reflect};
use crate::scene::Symmetry;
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
}

/// Observables and contour of a recorded shape.
pub fn shape(recorded: &Recorded, symmetry: Symmetry) -> Shape {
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
    let mut contour: Vec<ContourPoint> = north
        .s
        .iter()
        .zip(&north.states)
        .map(|(s, y)| ContourPoint::new(*s, height + y[idx::Z], y))
        .collect();
    // South half: the mirror image of the north chain, or the south chain, in s = L - sigma.
    let south = match symmetry {
        Symmetry::Mirror => north,
        Symmetry::None => &recorded.chains[1].path,
    };
    let mut back: Vec<ContourPoint> = south
        .s
        .iter()
        .zip(&south.states)
        .rev()
        .skip(1) // the matching point is already there
        .map(|(sigma, y)| ContourPoint::new(length - sigma, -y[idx::Z], &reflect(y)))
        .collect();
    contour.append(&mut back);

    let south_chain = (symmetry == Symmetry::None).then(|| recorded.chains[1].s0);
    let truncation = recorded
        .chains
        .iter()
        .map(|c| c.truncation)
        .fold(0.0f64, f64::max);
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
        },
        contour,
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
    ]
    .iter()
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
