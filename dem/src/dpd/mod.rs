//! Dissipative particle dynamics (seed appendix A, eqs. A.1-A.6).
//!
//! Soft beads of unit mass in a fully periodic box interact within the cut-off `r_c = 1`
//! through the Groot-Warren conservative, dissipative and random forces ([`forces`]), with a
//! repulsion `a_ij` per pair of bead types; charged beads also feel a screened Coulomb force
//! ([`coulomb`]). The random numbers come from a counter-based stream keyed by the pair and the
//! step ([`random`]); the beads are advanced with the Groot-Warren modified velocity Verlet
//! ([`integrate`]); [`checkpoint`] stores and restores the full state bitwise. Every bead sums its own pair forces in a fixed order (ascending cell,
//! ascending bead index), so results are bitwise identical for any number of rayon threads.
//!
//! Units are the DPD ones: length `r_c`, mass of a bead, energy `k_B T` of the target (which
//! may be set to another value). See `docs/models.md`, section "Dissipative particle dynamics".
//!
//! ```
//! use dem::dpd::DpdBuilder;
//!
//! let mut b = DpdBuilder::new([6.0, 6.0, 6.0]);
//! let water = b.bead_type("water");
//! b.repulsion(water, water, 25.0).seed(3);
//! b.fill_random(648, water); // density 3
//! let mut sys = b.build().unwrap();
//! sys.run(200).unwrap();
//! assert!(sys.momentum().norm() < 1e-9);
//! ```

pub mod cells;
pub mod checkpoint;
pub mod coulomb;
pub mod forces;
pub mod integrate;
pub mod random;
pub mod system;

pub use coulomb::Coulomb;
pub use system::{DpdBuilder, DpdSystem, TemperatureGuard};

/// Errors of the DPD engine.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum DpdError {
    /// A set-up value is out of its allowed range.
    #[error("invalid {field} = {value}: allowed {allowed}")]
    InvalidParameter {
        /// Name of the field.
        field: String,
        /// The offending value, formatted.
        value: String,
        /// The allowed range, in words.
        allowed: String,
    },
    /// The time step is too large for the repulsions and the noise amplitude.
    #[error(
        "time step {dt} too large for a_max = {a_max} and sigma = {sigma}: {reason}; largest allowed {limit}"
    )]
    TimeStepTooLarge {
        /// The requested time step.
        dt: f64,
        /// The largest allowed time step.
        limit: f64,
        /// Largest repulsion `a_ij`.
        a_max: f64,
        /// Noise amplitude.
        sigma: f64,
        /// Which criterion failed.
        reason: &'static str,
    },
    /// A cell of the cell list holds far more beads than a DPD fluid can.
    #[error(
        "cell {cell:?} holds {count} beads (local density {local_density:.1}, limit {limit} beads per cell) \
         at step {step}: the beads collapsed (time step too large or attraction) or the density is too high"
    )]
    CellOverflow {
        /// Cell indices per axis.
        cell: [usize; 3],
        /// Beads in it.
        count: usize,
        /// Beads per unit volume in it.
        local_density: f64,
        /// Largest number of beads allowed in a cell.
        limit: usize,
        /// Step.
        step: u64,
    },
    /// The kinetic temperature drifted from the target: the time step is too large for the
    /// chosen `a_ij` and `sigma` (or the integrator's `lambda` is badly chosen).
    #[error(
        "kinetic temperature {measured:.4} averaged over steps {from}..{to} is {deviation:.1} % away from the \
         target {target} (tolerance {tolerance_percent} %): the time step {dt} is too large for a_ij and sigma"
    )]
    TemperatureDrift {
        /// Mean kinetic temperature over the window.
        measured: f64,
        /// Target `k_B T`.
        target: f64,
        /// Relative deviation in percent.
        deviation: f64,
        /// Allowed relative deviation in percent.
        tolerance_percent: f64,
        /// First step of the window.
        from: u64,
        /// Step after the window.
        to: u64,
        /// The time step.
        dt: f64,
    },
    /// A checkpoint cannot be read.
    #[error("DPD checkpoint {path}: {reason}")]
    Checkpoint {
        /// The file.
        path: std::path::PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// A position, velocity or force became NaN or infinite.
    #[error("bead {bead} has a non-finite {quantity} at step {step}")]
    NonFinite {
        /// Bead index.
        bead: usize,
        /// Which quantity.
        quantity: &'static str,
        /// Step.
        step: u64,
    },
}

impl DpdError {
    pub(crate) fn invalid(
        field: impl Into<String>,
        value: impl std::fmt::Display,
        allowed: &str,
    ) -> Self {
        Self::InvalidParameter {
            field: field.into(),
            value: value.to_string(),
            allowed: allowed.to_string(),
        }
    }
}
