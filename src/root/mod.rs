//! Root finding for the shooting system: a damped Newton method run by argmin's executor.

pub mod newton;

pub use newton::{Accuracy, DampedNewton, NewtonSettings, NewtonState, StopReason};
