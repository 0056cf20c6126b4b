//! Standard errors of fitted walk effects from the curvature of the fit objective at the
//! optimum ([`curvature_errors`]); intervals from refits to resampled targets are in
//! [`super::compare::bootstrap_intervals`].

use super::effects::WalkEffect;
use super::error::PegsError;
use super::fit::{EffectFit, FitSpec, Target, WalkObjective};
use serde::Serialize;

/// Standard errors of fitted effects from the curvature of the objective at the optimum.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CurvatureErrors {
    /// The free effects, in order.
    pub effects: Vec<WalkEffect>,
    /// Finite-difference step of each parameter (natural units).
    pub steps: Vec<f64>,
    /// Hessian of the objective in natural units over the parameters away from their bounds
    /// (rows and columns in the order of `effects`, zero for a parameter at a bound).
    pub hessian: Vec<Vec<f64>>,
    /// `sqrt(2 [H^-1]_ii)` for each parameter: the change that raises the objective by one
    /// (a standard error where the objective is a chi^2, [`Target::Mean`]); `None` where the
    /// parameter is within a step of a bound or `H` is not positive definite.
    pub standard_errors: Vec<Option<f64>>,
    /// Why some or all standard errors are missing.
    pub note: Option<String>,
}

/// Curvature errors of `fit` ([`fitting::simplex::curvature`]): the Hessian of the objective
/// at the optimum by central differences with common random numbers (step `relative_step` times the width of each
/// parameter's box; `1 + 2n + 2n(n-1)` evaluations), inverted by Cholesky over the
/// parameters that lie more than one step inside their bounds (the others are held at the
/// optimum; a minimum on a bound has no curvature error). The covariance is `2 H^-1`, exact
/// for a chi^2 objective. For [`Target::Distribution`] the objective `n_e (W1/m)^2` is not a
/// log-likelihood, and where the walk cannot reproduce the target (an objective far above
/// the number of targets) its curvature says how sharply the misfit is defined, not how
/// well the data fix the parameter: use the bootstrap there
/// ([`super::compare::bootstrap_intervals`]).
pub fn curvature_errors(
    targets: &[Target],
    spec: &FitSpec,
    fit: &EffectFit,
    relative_step: f64,
) -> Result<CurvatureErrors, PegsError> {
    if !(relative_step > 0.0 && relative_step <= 0.25) {
        return Err(PegsError::OutOfRange {
            field: "relative_step",
            value: relative_step,
            allowed: "(0, 0.25]".into(),
        });
    }
    let objective = WalkObjective::new(targets, spec);
    let n = spec.free.len();
    let p0: Vec<f64> = fit.parameters.iter().map(|&(_, v)| v).collect();
    let c = fitting::simplex::curvature(&objective, &p0, relative_step)?;
    let mut notes = Vec::new();
    let at_bound: Vec<&str> = (0..n)
        .filter(|&i| !c.inside[i])
        .map(|i| spec.free[i].name())
        .collect();
    if !at_bound.is_empty() {
        notes.push(format!(
            "{} within one step of a bound (minimum on the boundary: no curvature error)",
            at_bound.join(", ")
        ));
    }
    if !c.positive_definite && c.inside.iter().any(|&i| i) {
        notes.push(
            "Hessian not positive definite at this step (the common-random-number objective \
             is piecewise flat on this scale)"
                .into(),
        );
    }
    Ok(CurvatureErrors {
        effects: spec.free.clone(),
        steps: c.steps,
        hessian: c.hessian,
        standard_errors: c.standard_errors,
        note: (!notes.is_empty()).then(|| notes.join("; ")),
    })
}
