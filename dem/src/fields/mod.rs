//! From particles to fields: coarse-graining of particle snapshots into depth profiles and
//! 2D maps, time averaging with block errors, and the mixing and segregation measures of the
//! source (sections 2.3, 3.4.4, 4.4 and 5.1.3 of the 2011 dissertation).
//!
//! Everything works on [`Snapshot`]s, so our own runs and imported dumps
//! ([`crate::io::dump`]) go through the same code.
//!
//! - [`profile()`] one snapshot to a depth [`Profile`] (solid fraction, per-species fractions,
//!   `c`, velocity, shear rate, granular temperature); [`Kernel`] picks exact binning or a
//!   Gaussian kernel.
//! - [`average()`] a window of profiles to an [`AveragedProfile`] with block-average errors
//!   (time blocks); [`profile_strips`] and [`average_blocks`] give spatial block errors for a
//!   single snapshot.
//! - [`field2d()`] one snapshot to a 2D [`Field2d`] (for the layer-pass analysis of drums).
//! - [`measures`]: IS, Lacey, Poole, RSD, mass-fraction distributions with peak and FWHM,
//!   degree of mixing R, centroid separation, exit times, extent of separation E_s,
//!   (the two-sample Kolmogorov-Smirnov test of sample distributions is in the `fitting`
//!   crate's `stats`, the workspace's one statistics module).
//! - [`layer_pass`]: layer passes per rotation from a vorticity look-up table.
//! - [`correlation`]: detrending, integrated autocorrelation times and the standard error of
//!   a window mean of correlated samples.
//!
//! ```
//! use dem::fields::{Axis, ProfileSpec, Snapshot, profile};
//! // One sphere of radius 1 mm in a 1 cm box, profile along z in 4 bins.
//! let snap = Snapshot {
//!     id: vec![1], position: vec![[0.005, 0.005, 0.005]], velocity: vec![[1.0, 0.0, 0.0]],
//!     angular_velocity: vec![[0.0; 3]], radius: vec![0.001], species: vec![0],
//!     is_wall: vec![false], box_lo: [0.0; 3], box_hi: [0.01; 3], periodic: [true, true, false],
//!     time: 0.0,
//! };
//! let p = profile(&snap, &ProfileSpec::new(Axis::Z, 0.0, 0.01, 4)).unwrap();
//! let total: f64 = p.solid_fraction.iter().sum::<f64>() * 0.01 * 0.01 * 0.0025;
//! assert!((total - 4.0 / 3.0 * std::f64::consts::PI * 1e-9).abs() < 1e-20);
//! ```

mod average;
mod bin_mean;
pub mod correlation;
mod error;
mod field2d;
mod geometry;
pub mod layer_pass;
pub mod measures;
mod profile;
mod snapshot;
mod surface;

pub use average::{
    AveragedProfile, Estimate, average, average_blocks, block_ranges, block_standard_error,
    default_blocks,
};
pub use bin_mean::bin_mean_vectors;
pub use error::{FieldsError, Result};
pub use field2d::{Field2d, Field2dSpec, field2d};
pub use geometry::{Axis, sphere_column_volume, sphere_slab_volume, sphere_volume_below};
pub use profile::{Kernel, Profile, ProfileSpec, derivative, profile, profile_strips};
pub use snapshot::Snapshot;
pub use surface::SurfaceSearch;
