//! Peg-array static separator (seed section 5.1): the random-walk model of a single particle
//! falling through a triangular lattice of pegs on an incline.
//!
//! - [`geometry`]: the lattice ([`PegGeometry`] raw values, [`PegLattice`] validated).
//! - [`walk`]: the Monte Carlo walk of eqs. 5.1-5.2 ([`WalkModel`], [`WalkSummary`], the
//!   S-curve [`s_curve`] and [`compare_readings`]).
//! - [`dem_case`]: the DEM case, single particles through pegs built from wall spheres
//!   ([`DemPegCase`]).
//! - [`compare`]: the walk against DEM samples (K-S), DEM samples as fit targets, bootstrap
//!   intervals of fitted effects.
//! - [`monolayer`]: the binary monolayer (velocities per species, positions, `E_s`).
//! - [`effects`]: the effects that relax the seed's assumptions ([`WalkEffect`]) and the
//!   readings of its ambiguous text ([`Reading`]).
//! - [`fit`]: fitting effects to measured means or exit-time distributions
//!   ([`fit_effects`], [`Target`]); [`curvature`]: standard errors of the fitted effects
//!   ([`curvature_errors`]).
//! - [`stats`]: moments, histograms, the first Wasserstein distance and the two-sample
//!   Kolmogorov-Smirnov test.
//!
//! ```
//! use cases::pegs::{PegGeometry, WalkModel};
//! let model = WalkModel::seed_walk(PegGeometry::table9_experiment(4.88e-3)).unwrap();
//! let s = model.simulate(2000, 7, 0.1).unwrap();
//! assert!(s.mean_exit_time > s.unhindered_time);
//! ```

pub mod compare;
pub mod curvature;
pub mod dem_case;
pub mod effects;
pub mod error;
pub mod fit;
pub mod geometry;
pub mod monolayer;
pub mod stats;
pub mod walk;

pub use curvature::{CurvatureErrors, curvature_errors};
pub use dem_case::{DemMaterial, DemPegCase, DemPegConfig, DemSummary, DemTrial, default_material};
pub use effects::{CollisionTest, Reading, Release, ReplacementGap, WalkEffect, WalkEffects};
pub use error::PegsError;
pub use fit::{EffectFit, FitSpec, Target, fit_effects, fit_effects_reporting};
pub use geometry::{PegGeometry, PegLattice};
pub use monolayer::{MonolayerConfig, MonolayerEnsemble, run_monolayer, run_repeats};
pub use stats::{Histogram, KsTest, ks_two_sample};
pub use walk::{SCurvePoint, TrialOutcome, WalkModel, WalkSummary, compare_readings, s_curve};
