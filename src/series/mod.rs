//! Pole series: the local expansion at a pole in powers of `s` and `ln s`.
//!
//! [`logseries`] is the algebra (truncated series with honest accuracy bookkeeping),
//! [`scalar`] the number types it runs on (values, or values with exact derivatives), and
//! [`pole`] the expansion of the shape equations and the choice of the start offset `s0`.

pub mod logseries;
pub mod pole;
mod power;
mod recursion;
pub mod scalar;

pub use logseries::LogSeries;
pub use pole::{
    OffsetRule, PoleExpansion, PoleSeries, PoleStart, expand, expand_reference, pole_start,
    pole_start_value,
};
pub use scalar::{Dual, Scalar};
