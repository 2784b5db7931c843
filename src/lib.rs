//! spindle: stationary shapes of axisymmetric lipid vesicles.

pub mod config;
pub mod conventions;
pub mod guess;
pub mod integrate;
pub mod model;
pub mod observables;
pub mod output;
pub mod root;
pub mod scene;
pub mod series;
pub mod shooting;
pub mod solve;
