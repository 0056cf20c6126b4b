//! # segflow-continuum: the segregation model
//!
//! Finite-volume solvers for the convective-diffusion segregation equation and the seed's
//! closed-form theory (t_S, f_crit, L_crit, tumbler relations).
//!
//! - [`model`]: [`Mixture`], [`FlowProfile`], [`ParamSpec`], [`Model`] (base `linear` plus
//!   effects by name, [`library_effect_names`]).
//! - [`effect`]: the [`Effect`] trait users implement to add their own terms, and the seven
//!   library effects.
//! - [`jones`]: the asymmetric quadratic segregation velocity of Jones et al. (2018).
//! - [`solve`]: the 1D transient solver [`solve_bins`] (TR-BDF2 + Newton, exponentially
//!   fitted finite volumes) and [`solve_steady`].
//! - [`theory`]: closed-form `t_S`, `f_crit` (eq. 4.8), `L_crit` (eq. 4.9) and the tumbler
//!   relations (eqs. 3.1-3.6).
//! - [`chute`]: the steady 2D chute, `c(x, y)` marched from a mixed inflow, and `L_crit`
//!   from the model.
//! - [`predict`]: `t_S`, `f_crit`, `L_crit` asked of a model with any effects (from its
//!   discretised flux), with the closed forms of eqs. 4.8 and 4.9 beside them where they apply.
//! - [`periodic`]: periodic flow inversion and the frequency that suppresses segregation.
//! - [`measure`]: segregation measures (intensity of segregation, RSD).
//!
//! ```
//! use continuum::{FlowProfile, Mixture, Model, Problem, SolverOptions, solve_bins};
//! let model = Model::from_names(&["saturation"]).unwrap();
//! let mixture = Mixture { d_small: 0.002, d_large: 0.004 };
//! let flow = FlowProfile::uniform(0.03, 20, 20.0);
//! let problem = Problem::well_mixed(mixture, flow, 0.6);
//! let sol = solve_bins(&model, &[3.0], &problem, &[0.0, 60.0, 240.0], &SolverOptions::default())
//!     .unwrap();
//! assert!(sol.c[2][0] > 0.99 && sol.c[2][19] < 1e-3); // small particles at the base
//! ```

pub mod chute;
pub mod effect;
pub mod flux;
pub mod jones;
pub mod measure;
pub mod model;
pub mod periodic;
pub mod predict;
pub mod solve;
pub mod theory;
pub mod tridiag;

pub use effect::{Effect, FaceTerms, Site};
pub use flux::FluxScheme;
pub use measure::SegregationMeasure;
pub use model::{
    ClosedFormParams, ClosedFormRole, FlowProfile, Mixture, Model, ModelError, ParamSpec,
    interp_clamped, library_effect, library_effect_names, literature_effect_names,
    measured_effect_names,
};
pub use predict::{ClosedFormPrediction, ModelPrediction, predict};
pub use solve::{
    BinSolution, CellSolution, FlowHistory, Problem, SolveError, SolverOptions, SteadySolution,
    TimeScheme, solve_bins, solve_cells, solve_steady,
};
