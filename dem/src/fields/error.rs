//! Errors of the field and measure code.

/// What went wrong while coarse-graining a snapshot or computing a measure.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum FieldsError {
    /// A configuration value is outside its allowed range.
    #[error("{field} = {value} is out of range (allowed: {allowed})")]
    OutOfRange {
        /// The parameter name.
        field: &'static str,
        /// The offending value, as text.
        value: String,
        /// The allowed range, in words.
        allowed: &'static str,
    },
    /// A per-particle vector of a snapshot has the wrong length.
    #[error("snapshot field `{field}` has {found} entries, expected {expected} (one per particle)")]
    LengthMismatch {
        /// The snapshot field.
        field: &'static str,
        /// Number of particles (length of `position`).
        expected: usize,
        /// Length found.
        found: usize,
    },
    /// A particle has a non-finite or non-positive value where one is required.
    #[error("particle {index} (id {id}): {field} = {value} is invalid (allowed: {allowed})")]
    BadParticle {
        /// Index of the particle in the snapshot.
        index: usize,
        /// Its identifier.
        id: u64,
        /// The field.
        field: &'static str,
        /// The offending value, as text.
        value: String,
        /// The allowed range.
        allowed: &'static str,
    },
    /// Two inputs that must agree do not (bins, grids, sample counts).
    #[error("inconsistent input: {0}")]
    Inconsistent(String),
    /// Not enough data for the requested statistic.
    #[error("not enough data: {0}")]
    NotEnoughData(String),
}

/// Shorthand for results of this module.
pub type Result<T> = std::result::Result<T, FieldsError>;

pub(crate) fn out_of_range(
    field: &'static str,
    value: impl std::fmt::Display,
    allowed: &'static str,
) -> FieldsError {
    FieldsError::OutOfRange {
        field,
        value: value.to_string(),
        allowed,
    }
}
