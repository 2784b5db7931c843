//! spindle: stationary shapes of axisymmetric lipid vesicles.

pub mod conventions;
pub mod integrate;
pub mod model;
pub mod series;
