//! The `[spectral]` table: the settings of the spectral solver (`spindle spectral`,
//! `spindle crossval`). Every command that reads a scene config checks it, so a bad value is
//! the same error whichever command reads the file; only those two use it (`spindle solve`
//! and `spindle branch` ignore a valid one). A `spindle map` config may not have it.

use super::raw::RawSpectral;
use super::{Checker, ConfigError};
use crate::spectral::SpectralSettings;

/// The smallest and largest Chebyshev degree a config may ask for (those of
/// [`SpectralSettings::validate`]).
pub const NODES_RANGE: std::ops::RangeInclusive<i64> = 8..=400;

impl Checker<'_> {
    /// `[spectral]`: the degree `nodes` (default 75, the paper's).
    pub(super) fn spectral(
        &self,
        spectral: Option<&RawSpectral>,
    ) -> Result<SpectralSettings, ConfigError> {
        let mut settings = SpectralSettings::default();
        let Some(s) = spectral else {
            return Ok(settings);
        };
        if let Some(n) = self.integer("spectral.nodes", &s.nodes, |n| {
            (!NODES_RANGE.contains(&n)).then(|| {
                format!(
                    "{n} is out of range: the Chebyshev degree N (N + 1 nodes from pole to pole) must lie in {}..={} (default 75, the paper's; the dense Newton matrix has (2N + 6)^2 entries)",
                    NODES_RANGE.start(),
                    NODES_RANGE.end()
                )
            })
        })? {
            settings.nodes = n as usize;
        }
        Ok(settings)
    }
}
