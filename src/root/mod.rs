//! Root finding for the shooting system: a damped Newton method run by argmin's executor.

pub mod newton;

pub use newton::{DampedNewton, NewtonSettings, NewtonState, StopReason};
