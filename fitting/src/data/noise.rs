//! A realisation of the measurement noise alone on a dataset's grid ([`NoiseGrid`]): what a
//! replica diagnosis hands each realisation (`crate::replicas::noise_against_others`) so that
//! the evidence of a candidate measures the correlation of the noise, not of the misfit
//! ([`crate::evidence`]).

use super::Profiles;

/// A realisation of the measurement noise alone, `z[time][bin]` in units of the stated
/// errors, on the grid of a dataset's profiles (`times` those of the profiles, `z[0]` the
/// initial profile's, unused).
#[derive(Debug, Clone, PartialEq)]
pub struct NoiseGrid {
    /// The profile times (s).
    pub times: Vec<f64>,
    /// The standardised noise `[time][bin]`.
    pub z: Vec<Vec<f64>>,
}

impl NoiseGrid {
    /// The noise on the fitted values of `profiles` (the rows after the initial one, the bins
    /// `observe`, flattened `[time][bin]`), or `None` where the profiles are not on this grid
    /// (other times, as a fit on a subset of the times has, or other bins).
    pub fn on(&self, profiles: &Profiles, observe: &[usize]) -> Option<Vec<f64>> {
        if !profiles.same_times(&self.times)
            || self.z.iter().any(|row| row.len() != profiles.n_bins())
        {
            return None;
        }
        Some(
            self.z[1..]
                .iter()
                .flat_map(|row| observe.iter().map(move |&b| row[b]))
                .collect(),
        )
    }
}
