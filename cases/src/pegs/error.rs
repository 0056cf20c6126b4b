//! Typed errors of the peg-separator models.

/// Why a peg-separator configuration or computation was rejected.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PegsError {
    /// A numeric parameter lies outside its allowed range.
    #[error("{field} = {value} is out of range: allowed {allowed}")]
    OutOfRange {
        /// The parameter, as a snake_case name (`particle_diameter`, `angle`, `trials`, ...;
        /// the command-line flag is the same name with dashes).
        field: &'static str,
        /// The value that was given.
        value: f64,
        /// The allowed range, written out (e.g. "(0, 90) degrees").
        allowed: String,
    },
    /// The particle is too large to pass between two pegs of a row: the edge-to-edge gap
    /// `2S - 2 R_peg` must exceed the particle diameter `2 R_p`, i.e. `d_eff < 1`.
    #[error(
        "particle diameter {particle_diameter} m does not fit the edge-to-edge peg gap \
         {gap} m (2S - peg diameter); d_eff = {d_eff} must be < 1"
    )]
    ParticleDoesNotFit {
        /// Particle diameter `2 R_p` (m).
        particle_diameter: f64,
        /// Edge-to-edge gap `2S - 2 R_peg` (m).
        gap: f64,
        /// `d_eff = R_p / (S - R_peg)`.
        d_eff: f64,
    },
    /// The DEM engine refused the set-up or failed during a run.
    #[error("DEM peg case, trial {trial}: {source}")]
    Dem {
        /// The trial (or monolayer run) that failed.
        trial: usize,
        /// The engine's error.
        #[source]
        source: dem::DemError,
    },
    /// The optimiser (argmin) failed in a way that is not an error of the objective.
    #[error("effect fit: optimiser failed: {message}")]
    Optimiser {
        /// The optimiser's message.
        message: String,
    },
    /// A statistic needs at least one sample on each side.
    #[error("{what} needs at least one sample, got none")]
    Empty {
        /// What was being computed.
        what: &'static str,
    },
}

impl PegsError {
    /// The snake_case name of the offending parameter, when one parameter is at fault.
    pub fn field(&self) -> Option<&'static str> {
        match self {
            PegsError::OutOfRange { field, .. } => Some(field),
            PegsError::ParticleDoesNotFit { .. } => Some("particle_diameter"),
            PegsError::Empty { .. } | PegsError::Dem { .. } | PegsError::Optimiser { .. } => None,
        }
    }
}

/// Checks `min < value < max` (open interval; `value` must be finite).
pub(crate) fn check_open(
    field: &'static str,
    value: f64,
    min: f64,
    max: f64,
    unit: &str,
) -> Result<(), PegsError> {
    if value.is_finite() && value > min && value < max {
        Ok(())
    } else {
        Err(PegsError::OutOfRange {
            field,
            value,
            allowed: format!("({min}, {max}){unit}"),
        })
    }
}

/// Checks `min <= value <= max` (closed interval; `value` must be finite).
pub(crate) fn check_closed(
    field: &'static str,
    value: f64,
    min: f64,
    max: f64,
    unit: &str,
) -> Result<(), PegsError> {
    if value.is_finite() && value >= min && value <= max {
        Ok(())
    } else {
        Err(PegsError::OutOfRange {
            field,
            value,
            allowed: format!("[{min}, {max}]{unit}"),
        })
    }
}
