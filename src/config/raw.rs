//! The serde mirror of a TOML config: field names exactly as written, unknown keys refused,
//! every number kept with its location so that a later check can name the line.

use serde::Deserialize;
use std::collections::BTreeMap;
use toml::Spanned;

/// A whole config file.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawConfig {
    /// `[membrane]`
    pub membrane: Option<RawMembrane>,
    /// `[fixed]`
    pub fixed: Option<RawFixed>,
    /// `[shape]`
    pub shape: Option<RawShape>,
    /// `[guess]`
    pub guess: Option<RawGuess>,
    /// `[solver]`
    pub solver: Option<RawSolver>,
    /// `[branch]`
    pub branch: Option<RawBranch>,
    /// `[map]` (`spindle map` only)
    pub map: Option<RawMap>,
    /// `[spectral]` (`spindle spectral` and `spindle crossval`; checked, then ignored, by
    /// the other scene commands)
    pub spectral: Option<RawSpectral>,
}

/// `[spectral]`
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawSpectral {
    /// Chebyshev degree `N` (`N + 1` nodes, pole to pole).
    pub nodes: Option<Spanned<i64>>,
}

/// `[membrane]`
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawMembrane {
    /// `C0` in `1 / l_c`.
    pub spontaneous_curvature: Option<Spanned<f64>>,
}

/// `[fixed]`: exactly two of these.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawFixed {
    /// `nu` in `(0, 1]`.
    pub reduced_volume: Option<Spanned<f64>>,
    /// Tensile force `F l_c / (2 pi kappa)`.
    pub force: Option<Spanned<f64>>,
    /// Meridional length.
    pub length: Option<Spanned<f64>>,
    /// Pole-to-pole distance.
    pub height: Option<Spanned<f64>>,
    /// `P = p_ex - p_in`.
    pub pressure: Option<Spanned<f64>>,
    /// `Sigma`.
    pub tension: Option<Spanned<f64>>,
}

/// `[shape]`
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawShape {
    /// `"mirror"` or `"none"`.
    pub symmetry: Option<Spanned<String>>,
    /// `"prolate"` or `"oblate"`.
    pub family: Option<Spanned<String>>,
}

/// `[guess]`
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawGuess {
    /// North pole slope.
    pub pole_slope: Option<Spanned<f64>>,
    /// South pole slope.
    pub pole_slope_south: Option<Spanned<f64>>,
    /// `eta`.
    pub eta: Option<Spanned<f64>>,
    /// Tension.
    pub tension: Option<Spanned<f64>>,
    /// Pressure.
    pub pressure: Option<Spanned<f64>>,
    /// Length.
    pub length: Option<Spanned<f64>>,
    /// `"spheroid"`, `"shooting"` or `"previous"`.
    pub profile: Option<Spanned<String>>,
    /// An earlier run's `--out` directory to start from.
    pub from: Option<Spanned<String>>,
    /// `{ quantity = value }`: solve there first, then continue to the scene.
    pub continue_from: Option<Spanned<BTreeMap<String, f64>>>,
}

/// `[solver]`
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawSolver {
    /// Newton tolerance.
    pub tolerance: Option<Spanned<f64>>,
    /// Segments per chain.
    pub segments: Option<Spanned<i64>>,
    /// Newton iteration limit.
    pub max_iterations: Option<Spanned<i64>>,
    /// Highest power of `s` in the pole series.
    pub series_order: Option<Spanned<i64>>,
    /// Fixed pole offset.
    pub pole_offset: Option<Spanned<f64>>,
    /// Fixed integrator tolerance.
    pub integrator_tolerance: Option<Spanned<f64>>,
}

/// A number or a list of numbers.
#[derive(Debug, Deserialize)]
#[serde(untagged)]
pub enum OneOrMany {
    /// One number.
    One(f64),
    /// A list.
    Many(Vec<f64>),
}

impl OneOrMany {
    /// The numbers.
    pub fn values(&self) -> Vec<f64> {
        match self {
            OneOrMany::One(x) => vec![*x],
            OneOrMany::Many(v) => v.clone(),
        }
    }
}

/// `[branch]`
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawBranch {
    /// The quantity to continue in.
    pub parameter: Option<Spanned<String>>,
    /// Target value(s), one arm each.
    pub to: Option<Spanned<OneOrMany>>,
    /// Values to land on.
    pub stops: Option<Spanned<Vec<f64>>>,
    /// Most steps per arm.
    pub max_points: Option<Spanned<i64>>,
    /// Largest step.
    pub max_step: Option<Spanned<f64>>,
    /// Smallest step.
    pub min_step: Option<Spanned<f64>>,
}

/// `{ from = .., to = .., step = .. }`
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawRange {
    /// First value.
    pub from: f64,
    /// Last value (included when the steps land on it).
    pub to: f64,
    /// Step.
    pub step: f64,
}

/// `[map]`
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawMap {
    /// Reduced volumes of the free prolates.
    pub nu0: Option<Spanned<Vec<f64>>>,
    /// A range of them.
    pub nu0_range: Option<Spanned<RawRange>>,
    /// Pressure the inflating arms walk to.
    pub inflate_to: Option<Spanned<f64>>,
    /// Pressure rise of the deflating arms.
    pub deflate_by: Option<Spanned<f64>>,
    /// Tether radius.
    pub tether_radius: Option<Spanned<f64>>,
    /// End an inflating arm at its first tether.
    pub stop_at_tether: Option<Spanned<bool>>,
    /// Walk and classify the free family too.
    pub family: Option<Spanned<bool>>,
    /// Most steps per arm.
    pub max_points: Option<Spanned<i64>>,
    /// Largest step.
    pub max_step: Option<Spanned<f64>>,
    /// Smallest step.
    pub min_step: Option<Spanned<f64>>,
}
