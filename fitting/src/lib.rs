//! # segflow-fitting: fit, diagnose, improve
//!
//! Fits the continuum segregation model to measured or simulated profiles, shows where it
//! fails and which physical effect is missing.
