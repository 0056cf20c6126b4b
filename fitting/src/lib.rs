//! # segflow-fitting: fit, diagnose, improve
//!
//! Fits the continuum segregation model (crate `continuum`) to measured or simulated depth
//! profiles `c(y, t)`, shows where the fit fails and which physical effect is missing, adds
//! it and shows the error fall. Method and statistics: docs/fitting.md.
//!
//! - [`data`]: [`Dataset`] (`dataset.toml` + profile CSV), loaded and checked with located
//!   errors ([`DataError`]), written atomically; [`Profiles`] is the gridded view.
//! - [`fit`]: [`fit_model`] gives a [`Fit`]: estimates with standard errors and 95 %
//!   intervals, correlations, chi^2, AIC, BIC, and t_S, f_crit, L_crit with uncertainty.
//! - [`mod@diagnose`]: [`diagnose()`] gives a [`Diagnosis`] (residual analysis, candidate effects
//!   ranked by delta AIC with likelihood-ratio tests, verdict); [`diagnose_auto`] loops until
//!   `adequate` or `unexplained`. [`Library`] holds the candidates, user effects included.
//! - [`replicas`]: [`diagnose_replicas`] diagnoses independent realisations of one case
//!   together: the effects selected by all, those selected by some, and whether the
//!   consensus model's parameters agree across the replicas within their intervals.
//! - [`residuals`], [`stats`]: systematic regions in words, runs tests, correlations;
//!   [`robust`]: the parameter covariance that holds for residuals correlated in time and depth;
//!   [`evidence`]: the likelihood ratio and delta AIC of an added term scaled for that correlation.
//! - [`engine`], [`lm`], [`problem`]: the multi-start bounded Levenberg-Marquardt (an argmin
//!   `Solver`) behind the fits, independent of the physics ([`problem::Forward`]);
//!   [`simplex`]: its derivative-free mode (argmin's Nelder-Mead on a box transform, with
//!   curvature errors) for objectives that are not least squares, such as the peg walk's.
//! - [`export`]: a fit's model profile and residuals as CSV; [`plot`]: the one SVG writer of
//!   the project and its pictures; [`synth`]: seeded synthetic datasets.
//!
//! ```no_run
//! use fitting::{Dataset, DiagnoseOptions, diagnose};
//! let data = Dataset::load(std::path::Path::new("tests/data/shared-asymmetric")).unwrap();
//! let d = diagnose(&data, &continuum::Model::linear(), &DiagnoseOptions::default()).unwrap();
//! println!("{}", d.summary); // add `asymmetric`: ...
//! for region in &d.residuals.regions {
//!     println!("{}", region.text); // near the base (y < 0.35 H ...), the model has too few ...
//! }
//! ```

// Dense numerical kernels index several arrays with the same loop variable.
#![allow(clippy::needless_range_loop)]

pub mod data;
pub mod diagnose;
pub mod diagnose_guard;
pub mod discover;
pub mod engine;
pub mod evidence;
pub mod export;
pub mod fit;
mod linalg;
pub mod lm;
pub mod plot;
pub mod problem;
pub mod progress;
pub mod replicas;
pub mod residuals;
pub mod robust;
pub mod simplex;
pub mod stats;
pub mod synth;

pub use data::{DataError, Dataset, Profiles, Row};
pub use diagnose::{
    AutoDiagnosis, DiagnoseOptions, Diagnosis, Library, Verdict, diagnose, diagnose_auto,
};
pub use fit::{Fit, FitError, FitOptions, fit_model};
pub use linalg::spd_inverse_diagonal;
pub use problem::{BoundaryUse, ContinuumForward, FlowUse, Measurement};
pub use replicas::{ReplicaDiagnosis, diagnose_replicas};
