//! What a run fixes, and therefore what it solves for.
//!
//! The area is always fixed: it is the unit of length (see [`crate::conventions`]). Of the six
//! quantities `reduced_volume, force, length, height, pressure, tension` a run fixes exactly
//! two. Fixing `force`, `length`, `pressure` or `tension` removes the corresponding multiplier
//! (`eta`, `L`, `P`, `Sigma`) from the unknowns; fixing `reduced_volume` or `height` adds an
//! equation. Either way the count balances (see [`crate::shooting::Layout`]), and nothing that
//! the run does not need is solved for.
//!
//! | scene | fixed |
//! |---|---|
//! | free vesicle | `reduced_volume`, `force = 0` |
//! | the paper's Table 1 branch | `length`, `pressure` |
//! | fixed height (a pulled or pushed vesicle) | `reduced_volume`, `height` |
//! | fixed force | `reduced_volume`, `force` |
//! | a sphere of given tension | `tension`, `pressure` |

use serde::Serialize;
use std::fmt;

/// A quantity a run may fix.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Quantity {
    /// `nu = V / (4 pi / 3)`, in `(0, 1]`.
    ReducedVolume,
    /// Tensile pole force `F l_c / (2 pi kappa)` (equal to `eta`).
    Force,
    /// Meridional length `L` (pole to pole along the contour).
    Length,
    /// Pole-to-pole distance along the axis.
    Height,
    /// `P = p_ex - p_in`.
    Pressure,
    /// Tension `Sigma`.
    Tension,
}

impl Quantity {
    /// All six, in the order of the config file.
    pub const ALL: [Quantity; 6] = [
        Quantity::ReducedVolume,
        Quantity::Force,
        Quantity::Length,
        Quantity::Height,
        Quantity::Pressure,
        Quantity::Tension,
    ];

    /// The largest magnitude spindle accepts for the quantity. These are limits of the
    /// arithmetic, not of the physics: a force of `1e4` pulls a tether of radius `1e-4` (of
    /// the vesicle's size, `l_c`) under a tension `5e7`, and the pressure that balances such
    /// a tension is of order `1e12`; far beyond what the largest mesh resolves, but the pole
    /// series and the integrator still compute in double precision. Larger values are refused
    /// as input, not attempted.
    pub fn limit(self) -> f64 {
        match self {
            Quantity::ReducedVolume => 1.0,
            Quantity::Force | Quantity::Length | Quantity::Height => 1e4,
            Quantity::Tension => 1e8,
            Quantity::Pressure => 1e12,
        }
    }

    /// The config key.
    pub fn key(self) -> &'static str {
        match self {
            Quantity::ReducedVolume => "reduced_volume",
            Quantity::Force => "force",
            Quantity::Length => "length",
            Quantity::Height => "height",
            Quantity::Pressure => "pressure",
            Quantity::Tension => "tension",
        }
    }
}

impl fmt::Display for Quantity {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.key())
    }
}

/// A quantity a branch can be continued in: one of the scene's fixed quantities, or the
/// spontaneous curvature. Written as its config key.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Parameter {
    /// One of the two fixed quantities.
    Fixed(Quantity),
    /// The spontaneous curvature `C0`.
    SpontaneousCurvature,
}

impl Parameter {
    /// The config key (`spontaneous_curvature` or the quantity's).
    pub fn key(self) -> &'static str {
        match self {
            Parameter::Fixed(q) => q.key(),
            Parameter::SpontaneousCurvature => "spontaneous_curvature",
        }
    }

    /// The parameter's value in `scene` (`None` if it is a quantity the scene does not fix).
    pub fn value_in(self, scene: &Scene) -> Option<f64> {
        match self {
            Parameter::Fixed(q) => scene.get(q),
            Parameter::SpontaneousCurvature => Some(scene.c0),
        }
    }
}

impl Serialize for Parameter {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_str(self.key())
    }
}

impl Parameter {
    /// The parameter with config key `key`.
    pub fn from_key(key: &str) -> Option<Self> {
        if key == "spontaneous_curvature" {
            return Some(Parameter::SpontaneousCurvature);
        }
        Quantity::ALL
            .into_iter()
            .find(|q| q.key() == key)
            .map(Parameter::Fixed)
    }
}

impl fmt::Display for Parameter {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.key())
    }
}

/// Up-down symmetry imposed on the contour.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Symmetry {
    /// Two-fold symmetric: integrate north pole to equator, where `psi = pi/2`, `gamma = 0`.
    Mirror,
    /// No symmetry: series at both poles, matched at mid-arclength.
    None,
}

impl Symmetry {
    /// How many times the integrated chains cover the contour: a mirror chain is half of it.
    pub fn copies(self) -> f64 {
        match self {
            Symmetry::Mirror => 2.0,
            Symmetry::None => 1.0,
        }
    }
}

/// The largest magnitude of a pole slope spindle accepts as a guess (the curvature at a pole:
/// `1e6`, far beyond a tether at the largest force, [`Quantity::limit`]).
pub const MAX_POLE_SLOPE: f64 = 1e6;

/// The largest magnitude of the spontaneous curvature spindle accepts (a radius of curvature
/// of `1e-4`, as for [`Quantity::limit`]).
pub const C0_LIMIT: f64 = 1e4;

/// A rejected scene, with the field to change.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SceneError {
    /// Not exactly two quantities fixed.
    #[error(
        "[fixed] sets {count} {noun} ({given}); set exactly two of reduced_volume, force, length, height, pressure, tension", noun = if *count == 1 { "quantity" } else { "quantities" }
    )]
    WrongCount {
        /// How many were set.
        count: usize,
        /// Which.
        given: String,
    },
    /// A value that is not a finite number.
    #[error("{field} = {shown} is not a finite number", shown = crate::display::show(*value))]
    NotFinite {
        /// The offending field.
        field: String,
        /// Its value.
        value: f64,
    },
    /// `nu` outside `(0, 1]`.
    #[error(
        "reduced_volume = {0} is impossible: it must lie in (0, 1] (1 is the sphere, smaller is more deflated)"
    )]
    ReducedVolume(f64),
    /// A magnitude beyond [`Quantity::limit`] (or [`C0_LIMIT`]).
    #[error(
        "{field} = {shown} is out of range: spindle accepts magnitudes up to {limit} (see README, input limits)", shown = crate::display::show(*value), limit = crate::display::show(*limit)
    )]
    OutOfRange {
        /// The offending field.
        field: String,
        /// Its value.
        value: f64,
        /// The largest magnitude accepted.
        limit: f64,
    },
    /// A non-positive length or height.
    #[error("{field} = {shown} must be positive", shown = crate::display::show(*value))]
    NotPositive {
        /// The offending field.
        field: &'static str,
        /// Its value.
        value: f64,
    },
    /// A scene with a continuum of solutions.
    #[error("{0}")]
    Degenerate(String),
    /// A scene with no solution at all.
    #[error("{0}")]
    Impossible(String),
    /// A length no closed shape of area `4 pi` can have.
    #[error(
        "length = {0} is too short: a closed shape of area 4 pi has a meridian of at least 2 sqrt 2 = 2.828427 (the flat double disc); raise length"
    )]
    TooShort(f64),
    /// The same quantity given twice.
    #[error("{0} is given twice")]
    Duplicate(Quantity),
}

/// The fixed quantities and material of a run, checked.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Scene {
    fixed: Vec<(Quantity, f64)>,
    /// Spontaneous curvature `C0` in `1 / l_c`.
    pub c0: f64,
    /// Imposed symmetry.
    pub symmetry: Symmetry,
}

impl Scene {
    /// Checks a set of fixed quantities: exactly two, finite, in range, not degenerate.
    pub fn new(fixed: &[(Quantity, f64)], c0: f64, symmetry: Symmetry) -> Result<Self, SceneError> {
        let mut fixed = fixed.to_vec();
        fixed.sort_by_key(|(q, _)| *q);
        if let Some(w) = fixed.windows(2).find(|w| w[0].0 == w[1].0) {
            return Err(SceneError::Duplicate(w[0].0));
        }
        if fixed.len() != 2 {
            let given: Vec<&str> = fixed.iter().map(|(q, _)| q.key()).collect();
            return Err(SceneError::WrongCount {
                count: fixed.len(),
                given: if given.is_empty() {
                    "none".to_string()
                } else {
                    given.join(", ")
                },
            });
        }
        for (q, v) in &mut fixed {
            if !v.is_finite() {
                return Err(SceneError::NotFinite {
                    field: format!("fixed.{q}"),
                    value: *v,
                });
            }
            *v += 0.0; // -0.0 is 0
            if v.abs() > q.limit() && *q != Quantity::ReducedVolume {
                return Err(SceneError::OutOfRange {
                    field: format!("fixed.{q}"),
                    value: *v,
                    limit: q.limit(),
                });
            }
        }
        if !c0.is_finite() {
            return Err(SceneError::NotFinite {
                field: "membrane.spontaneous_curvature".into(),
                value: c0,
            });
        }
        let c0 = c0 + 0.0;
        if c0.abs() > C0_LIMIT {
            return Err(SceneError::OutOfRange {
                field: "membrane.spontaneous_curvature".into(),
                value: c0,
                limit: C0_LIMIT,
            });
        }
        let scene = Scene {
            fixed,
            c0,
            symmetry,
        };
        if let Some(nu) = scene.get(Quantity::ReducedVolume)
            && !(nu > 0.0 && nu <= 1.0)
        {
            return Err(SceneError::ReducedVolume(nu));
        }
        for q in [Quantity::Length, Quantity::Height] {
            if let Some(v) = scene.get(q)
                && v <= 0.0
            {
                return Err(SceneError::NotPositive {
                    field: q.key(),
                    value: v,
                });
            }
        }
        if let Some(length) = scene.get(Quantity::Length) {
            if length <= crate::conventions::MIN_LENGTH {
                return Err(SceneError::TooShort(length));
            }
            // |z_s| = |sin psi| <= 1 along the meridian, and = 1 throughout only on a segment.
            if let Some(height) = scene.get(Quantity::Height)
                && height >= length
            {
                return Err(SceneError::Impossible(format!(
                    "height = {height} is not below length = {length}: the pole-to-pole distance of a closed shape is shorter than its meridian; lower height or raise length"
                )));
            }
        }
        scene.check_sphere()?;
        Ok(scene)
    }

    /// `nu = 1` admits only the sphere: its length is `pi`, its height 2, its force 0, and it
    /// is stationary for every tension (with `P = -2 Sigma + 2 C0 - C0^2`). So `nu = 1` with
    /// force, length or height fixed is either degenerate or impossible; with tension or
    /// pressure fixed it is the sphere, which spindle computes with both multipliers fixed:
    /// the volume row is quadratic in the deformation at the sphere, so solving for `nu = 1`
    /// would hold the shape only to the square root of the tolerance.
    fn check_sphere(&self) -> Result<(), SceneError> {
        let Some(nu) = self.get(Quantity::ReducedVolume) else {
            return Ok(());
        };
        if nu < 1.0 {
            return Ok(());
        }
        let (other, value) = self
            .fixed
            .iter()
            .copied()
            .find(|(q, _)| *q != Quantity::ReducedVolume)
            .expect("two fixed quantities");
        let sphere_value = match other {
            Quantity::Force => 0.0,
            Quantity::Length => std::f64::consts::PI,
            Quantity::Height => 2.0,
            Quantity::Tension => {
                let pressure = crate::conventions::sphere_pressure(value, self.c0);
                return Err(SceneError::Degenerate(format!(
                    "reduced_volume = 1 admits only the unit sphere: fix tension = {value} with pressure = {pressure} (P = -2 Sigma + 2 C0 - C0^2) instead of reduced_volume, which computes it exactly"
                )));
            }
            Quantity::Pressure => {
                let tension = crate::conventions::sphere_tension(value, self.c0);
                return Err(SceneError::Degenerate(format!(
                    "reduced_volume = 1 admits only the unit sphere: fix pressure = {value} with tension = {tension} (P = -2 Sigma + 2 C0 - C0^2) instead of reduced_volume, which computes it exactly"
                )));
            }
            Quantity::ReducedVolume => unreachable!("deduplicated"),
        };
        if (value - sphere_value).abs() <= 1e-12 * sphere_value.abs().max(1.0) {
            Err(SceneError::Degenerate(format!(
                "reduced_volume = 1 with {other} = {value} is degenerate: the unit sphere is stationary for every tension. Fix tension or pressure instead of {other} (e.g. tension = 1 with pressure = -2)"
            )))
        } else {
            Err(SceneError::Impossible(format!(
                "reduced_volume = 1 admits only the unit sphere, whose {other} is {sphere_value}, not {value}: lower reduced_volume or set {other} = {sphere_value}"
            )))
        }
    }

    /// The same scene with `parameter` set to `value`, checked like any scene (so a value the
    /// scene cannot have is an error, not a shape).
    pub fn with(&self, parameter: Parameter, value: f64) -> Result<Scene, SceneError> {
        match parameter {
            Parameter::Fixed(q) => {
                let fixed: Vec<(Quantity, f64)> = self
                    .fixed
                    .iter()
                    .map(|&(p, v)| (p, if p == q { value } else { v }))
                    .collect();
                Scene::new(&fixed, self.c0, self.symmetry)
            }
            Parameter::SpontaneousCurvature => Scene::new(&self.fixed, value, self.symmetry),
        }
    }

    /// The value of `q` if it is fixed.
    pub fn get(&self, q: Quantity) -> Option<f64> {
        self.fixed.iter().find(|(p, _)| *p == q).map(|(_, v)| *v)
    }

    /// The two fixed quantities with their values.
    pub fn fixed(&self) -> &[(Quantity, f64)] {
        &self.fixed
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scene(fixed: &[(Quantity, f64)]) -> Result<Scene, SceneError> {
        Scene::new(fixed, 0.0, Symmetry::Mirror)
    }

    #[test]
    fn exactly_two_quantities() {
        assert!(matches!(
            scene(&[(Quantity::ReducedVolume, 0.9)]),
            Err(SceneError::WrongCount { count: 1, .. })
        ));
        assert!(matches!(
            scene(&[
                (Quantity::ReducedVolume, 0.9),
                (Quantity::Force, 0.0),
                (Quantity::Length, 3.0)
            ]),
            Err(SceneError::WrongCount { count: 3, .. })
        ));
        assert!(scene(&[(Quantity::ReducedVolume, 0.9), (Quantity::Force, 0.0)]).is_ok());
    }

    #[test]
    fn ranges_are_checked() {
        for nu in [0.0, -0.2, 1.01, f64::NAN] {
            assert!(scene(&[(Quantity::ReducedVolume, nu), (Quantity::Force, 0.0)]).is_err());
        }
        assert!(matches!(
            scene(&[(Quantity::Length, -1.0), (Quantity::Pressure, 1.0)]),
            Err(SceneError::NotPositive {
                field: "length",
                ..
            })
        ));
    }

    #[test]
    fn unit_reduced_volume_is_degenerate_or_impossible() {
        let degenerate = scene(&[(Quantity::ReducedVolume, 1.0), (Quantity::Force, 0.0)]);
        assert!(matches!(degenerate, Err(SceneError::Degenerate(_))));
        let impossible = scene(&[(Quantity::ReducedVolume, 1.0), (Quantity::Force, 2.0)]);
        assert!(matches!(impossible, Err(SceneError::Impossible(_))));
        // With a multiplier fixed, the message gives the other one of the sphere.
        match scene(&[(Quantity::ReducedVolume, 1.0), (Quantity::Tension, 2.0)]) {
            Err(SceneError::Degenerate(m)) => assert!(m.contains("pressure = -4"), "{m}"),
            other => panic!("{other:?}"),
        }
        match Scene::new(
            &[(Quantity::ReducedVolume, 1.0), (Quantity::Pressure, 1.0)],
            0.5,
            Symmetry::Mirror,
        ) {
            // 2 C0 - C0^2 = 0.75, so Sigma = (0.75 - 1) / 2.
            Err(SceneError::Degenerate(m)) => assert!(m.contains("tension = -0.125"), "{m}"),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn lengths_and_heights_a_closed_shape_cannot_have() {
        let shortest = crate::conventions::MIN_LENGTH;
        assert!(matches!(
            scene(&[(Quantity::Length, shortest), (Quantity::Pressure, 1.0)]),
            Err(SceneError::TooShort(_))
        ));
        assert!(
            scene(&[
                (Quantity::Length, shortest * 1.01),
                (Quantity::Pressure, 1.0)
            ])
            .is_ok()
        );
        assert!(matches!(
            scene(&[(Quantity::Length, 3.6), (Quantity::Height, 3.6)]),
            Err(SceneError::Impossible(_))
        ));
        assert!(scene(&[(Quantity::Length, 3.6), (Quantity::Height, 3.0)]).is_ok());
    }
}
