//! # segflow-fitting: fit, diagnose, improve
//!
//! Fits the continuum segregation model to measured or simulated profiles, shows where it
//! fails and which physical effect is missing.
//!
//! - [`data`]: datasets (`dataset.toml` + profile CSV), loaded and checked.

// Dense numerical kernels index several arrays with the same loop variable.
#![allow(clippy::needless_range_loop)]

pub mod data;

pub use data::{DataError, Dataset, Profiles, Row};
pub mod engine;
pub mod fit;
mod linalg;
pub mod lm;
pub mod problem;
pub mod residuals;
pub mod stats;

pub use fit::{Fit, FitError, FitOptions, fit_model};
pub use problem::ContinuumForward;
pub mod diagnose;

pub use diagnose::{
    AutoDiagnosis, DiagnoseOptions, Diagnosis, Library, Verdict, diagnose, diagnose_auto,
};
pub mod plot;
pub mod synth;
