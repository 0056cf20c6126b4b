//! The periodic chute of section 4.4.2.4 of the source, end to end: case file -> DEM run ->
//! coarse-grained depth profiles (a dataset) -> fit of the continuum model -> diagnosis ->
//! predicted segregation time `t_S` against the DEM's own onset of segregation.
//!
//! - [`case`]: the versioned TOML case file and its validation ([`load_case`],
//!   [`parse_case`], [`ChuteCase`]).
//! - [`onset`]: the onset time of segregation from an index time series (saturating
//!   exponential, 95 % of the change).

pub mod case;
pub mod onset;

pub use case::{CaseError, ChuteCase, DEMO_TOML, PERIODIC_CHUTE_TOML, load_case, parse_case};
pub use onset::{Onset, OnsetError, onset_time};
