//! The periodic chute of section 4.4.2.4 of the source, end to end: case file -> DEM run ->
//! coarse-grained depth profiles (a dataset) -> fit of the continuum model -> diagnosis ->
//! predicted segregation time `t_S` against the DEM's own onset of segregation.
//!
//! - [`case`]: the versioned TOML case file and its validation ([`load_case`],
//!   [`parse_case`], [`ChuteCase`]).
//! - [`analysis`]: fit, diagnosis and `t_S` after the run.
//! - [`pipeline`]: the whole run and its result files ([`run_pipeline`]).
//! - [`plot`]: small SVG plots.
//! - [`onset`]: the onset time of segregation from an index time series (saturating
//!   exponential, 95 % of the change).
//! - [`record`]: depth profiles, mixing indices and shear rate recorded during the run.
//! - [`runner`]: the DEM phase with VTK output, checkpoints and resume ([`run_dem`]).
//! - [`setup`]: the chute in the DEM engine (rough base, random placement, settling, tilt).

pub mod analysis;
pub mod case;
pub mod onset;
pub mod pipeline;
pub mod plot;
pub mod record;
pub mod runner;
pub mod setup;

pub use case::{CaseError, ChuteCase, DEMO_TOML, PERIODIC_CHUTE_TOML, load_case, parse_case};
pub use onset::{Onset, OnsetError, onset_time};
pub use pipeline::{PipelineError, PipelineOutput, run_pipeline};
pub use runner::{RunError, RunOptions, RunRecord, run_dem};
