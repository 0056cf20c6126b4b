//! Typed errors of the DEM engine.
//!
//! Every error carries the data that explains it: the particle (by its stable id), the step and
//! the simulated time for run-time guards, the field and the allowed range for bad set-up.

use std::path::PathBuf;

/// Errors of the DEM engine.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum DemError {
    /// A set-up value is out of its allowed range.
    #[error("invalid {field} = {value}: allowed {allowed}")]
    InvalidParameter {
        /// Name of the field (e.g. `material[0].poisson_ratio`).
        field: String,
        /// The offending value, formatted.
        value: String,
        /// The allowed range, in words.
        allowed: String,
    },
    /// The requested time step exceeds the stable limit (Rayleigh criterion times the safety
    /// factor) and was not forced.
    #[error(
        "time step {requested:e} s exceeds the limit {limit:e} s ({fraction} x Rayleigh time {rayleigh:e} s); \
         pass `force_time_step` to run anyway"
    )]
    TimeStepTooLarge {
        /// The requested time step [s].
        requested: f64,
        /// The largest allowed time step [s].
        limit: f64,
        /// The Rayleigh time of the stiffest/smallest particle [s].
        rayleigh: f64,
        /// The safety fraction applied to the Rayleigh time.
        fraction: f64,
    },
    /// Two settings of the contact law cannot be combined.
    #[error("incompatible contact law: {0}")]
    IncompatibleModel(String),
    /// A periodic axis is too short for the interaction range (a pair could see two images).
    #[error(
        "periodic axis {axis} has length {length:e} m, shorter than twice the cut-off {cutoff:e} m"
    )]
    BoxTooSmall {
        /// Axis index (0 = x, 1 = y, 2 = z).
        axis: usize,
        /// Length of the box along the axis [m].
        length: f64,
        /// Largest interaction distance (two radii plus skin) [m].
        cutoff: f64,
    },
    /// A position, velocity or force became NaN or infinite.
    #[error("particle {id} has a non-finite {quantity} at step {step} (t = {time:e} s)")]
    NonFinite {
        /// Stable id of the particle.
        id: u64,
        /// Which quantity (position, velocity, force).
        quantity: &'static str,
        /// Step number at which it was detected.
        step: u64,
        /// Simulated time [s].
        time: f64,
    },
    /// Two particles (or a particle and a plane) overlap by more than the allowed fraction of
    /// the smaller radius.
    #[error(
        "overlap of particles {id_a} and {id_b} is {ratio:.4} of the smaller radius (limit {limit}) \
         at step {step} (t = {time:e} s)"
    )]
    ExcessiveOverlap {
        /// Stable id of the first particle.
        id_a: u64,
        /// Stable id of the second particle, or `u64::MAX` for a plane wall.
        id_b: u64,
        /// Overlap divided by the smaller radius.
        ratio: f64,
        /// The configured limit of that ratio.
        limit: f64,
        /// Step number.
        step: u64,
        /// Simulated time [s].
        time: f64,
    },
    /// A free particle left the box along a non-periodic axis.
    #[error(
        "particle {id} left the box along axis {axis} (coordinate {coordinate:e} m, box [{lo:e}, {hi:e}] m) \
         at step {step} (t = {time:e} s)"
    )]
    LeftBox {
        /// Stable id of the particle.
        id: u64,
        /// Axis index (0 = x, 1 = y, 2 = z).
        axis: usize,
        /// The particle's coordinate along that axis [m].
        coordinate: f64,
        /// Lower box bound [m].
        lo: f64,
        /// Upper box bound [m].
        hi: f64,
        /// Step number.
        step: u64,
        /// Simulated time [s].
        time: f64,
    },
    /// Reading or writing a file failed.
    #[error("{action} {path}: {source}")]
    Io {
        /// What was being done ("writing checkpoint", "reading data file").
        action: &'static str,
        /// The file.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// A checkpoint file is not valid (wrong magic, version or truncated).
    #[error("checkpoint {path}: {reason}")]
    BadCheckpoint {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// A LAMMPS data file could not be parsed.
    #[error("{source_name}:{line}: {field}: {reason}")]
    DataFile {
        /// File name (or `<embedded>`).
        source_name: String,
        /// 1-based line number.
        line: usize,
        /// The field that is wrong.
        field: String,
        /// What is wrong and what is allowed.
        reason: String,
    },
    /// An STL mesh file could not be read.
    #[error("{path}: {location}: {reason}")]
    MeshFile {
        /// The file.
        path: PathBuf,
        /// Where: `line N` (ASCII), `facet N` (binary, 0-based) or `header`.
        location: String,
        /// What is wrong and what is allowed.
        reason: String,
    },
    /// The domain decomposition over ranks cannot be set up, or another rank failed (see
    /// `crate::parallel`).
    #[error("domain decomposition: {reason}")]
    Decomposition {
        /// What is wrong, with the allowed range.
        reason: String,
    },
    /// An observer reported a failure and stopped the run.
    #[error("observer failed at step {step}")]
    Observer {
        /// Step number.
        step: u64,
        /// The observer's error.
        source: Box<dyn std::error::Error + Send + Sync>,
    },
}

/// Result type of the DEM engine.
pub type Result<T> = std::result::Result<T, DemError>;

/// Shorthand to build [`DemError::InvalidParameter`].
pub(crate) fn invalid(
    field: impl Into<String>,
    value: impl std::fmt::Display,
    allowed: &str,
) -> DemError {
    DemError::InvalidParameter {
        field: field.into(),
        value: value.to_string(),
        allowed: allowed.to_string(),
    }
}
