//! Validation of a solve's inputs and the finite-volume grid: cells, face sites, `D0`, `w0`
//! and the effects with their parameters ([`crate::flux::Discretisation`]).

use super::{Problem, SolveError, SolverOptions, invalid};
use crate::effect::Site;
use crate::flux::Discretisation;
use crate::model::{FlowProfile, Mixture, Model, ModelError};
use std::sync::Arc;

/// Validates the inputs and builds the discretisation.
pub(crate) fn discretise(
    model: &Model,
    params: &[f64],
    problem: &Problem,
    opts: &SolverOptions,
) -> Result<Discretisation, SolveError> {
    let specs = model.param_specs();
    if params.len() != specs.len() {
        return Err(SolveError::ParamCount {
            expected: specs.len(),
            names: specs
                .iter()
                .map(|s| s.name.as_str())
                .collect::<Vec<_>>()
                .join(", "),
            got: params.len(),
        });
    }
    for (s, &v) in specs.iter().zip(params) {
        if !s.admits(v) {
            return Err(SolveError::ParamOutOfRange {
                name: s.name.clone(),
                value: v,
                lower: s.lower,
                upper: s.upper,
            });
        }
    }
    problem.mixture.validate()?;
    problem.flow.validate()?;
    let flow = &problem.flow;
    let nb = flow.nbins();
    if problem.c_initial.len() != nb {
        return Err(ModelError::LengthMismatch {
            field: "c_initial".into(),
            expected: nb,
            got: problem.c_initial.len(),
        }
        .into());
    }
    for (j, &c) in problem.c_initial.iter().enumerate() {
        if !c.is_finite() {
            return Err(invalid(&format!("c_initial[{j}]"), c, "finite"));
        }
    }
    if flow.temperature.is_none()
        && let Some(e) = model.effects().iter().find(|e| e.needs_temperature())
    {
        return Err(SolveError::MissingTemperature {
            effect: e.name().to_string(),
        });
    }
    if flow.diffusivity.is_none()
        && let Some(e) = model.effects().iter().find(|e| e.needs_diffusivity())
    {
        return Err(SolveError::MissingDiffusivity {
            effect: e.name().to_string(),
        });
    }
    if flow.pressure.is_none()
        && let Some(e) = model.effects().iter().find(|e| e.needs_pressure())
    {
        return Err(SolveError::MissingPressure {
            effect: e.name().to_string(),
        });
    }
    if opts.cells_per_bin == 0 {
        return Err(invalid("cells_per_bin", 0.0, ">= 1"));
    }
    for (field, v) in [("rtol", opts.rtol), ("atol", opts.atol)] {
        if !(v.is_finite() && v > 0.0) {
            return Err(invalid(field, v, "finite and > 0"));
        }
    }
    if !(opts.newton_tol.is_finite() && opts.newton_tol > 0.0) {
        return Err(invalid("newton_tol", opts.newton_tol, "finite and > 0"));
    }
    if let Some(h) = opts.fixed_step
        && !(h.is_finite() && h > 0.0)
    {
        return Err(invalid("fixed_step", h, "finite and > 0 (s)"));
    }

    let (beta, eparams) = model.split_params(params);
    let k_d = resolve_k_d(model, params, problem)?;

    let n = nb * opts.cells_per_bin;
    let h = flow.height / n as f64;
    let (sites, d0, w0) = flow_sites(flow, problem.mixture, k_d, n);
    let effects = model
        .effects()
        .iter()
        .zip(eparams)
        .map(|(e, p)| (Arc::clone(e), p.to_vec()))
        .collect();
    Ok(Discretisation::new(
        n,
        h,
        sites,
        d0,
        w0,
        beta,
        effects,
        opts.scheme,
    ))
}

/// `k_D` of a model with its parameters: the problem's, unless an effect sets it
/// ([`Model::k_d`]).
pub(super) fn resolve_k_d(
    model: &Model,
    params: &[f64],
    problem: &Problem,
) -> Result<f64, SolveError> {
    Ok(model.k_d(params, problem.k_d)?)
}

/// The face sites of `n` equal cells for a flow profile, with `D0` and `w0`.
pub(crate) fn flow_sites(
    flow: &FlowProfile,
    mix: Mixture,
    k_d: f64,
    n: usize,
) -> (Vec<Site>, f64, f64) {
    let r1 = mix.r1();
    let dbar = mix.dbar();
    let gbar = flow.gbar();
    let d0 = k_d * r1 * r1 * gbar;
    let w0 = d0 / r1 * (1.0 - dbar);
    let h = flow.height / n as f64;
    let pressure_mean = flow.pressure_mean().unwrap_or(f64::NAN);
    let yc = |i: usize| (i as f64 + 0.5) * h;
    let sites: Vec<Site> = (0..n.saturating_sub(1))
        .map(|j| {
            let y = (j + 1) as f64 * h;
            let (temperature, dlnt_dy) = match &flow.temperature {
                Some(_) => {
                    let t = flow.temperature_at(y).unwrap_or(f64::NAN);
                    let lo = flow.temperature_at(yc(j)).unwrap_or(f64::NAN).ln();
                    let hi = flow.temperature_at(yc(j + 1)).unwrap_or(f64::NAN).ln();
                    (t, (hi - lo) / h)
                }
                None => (f64::NAN, 0.0),
            };
            Site {
                y,
                height: flow.height,
                gamma_dot: flow.gamma_dot_at(y),
                gbar,
                temperature,
                dlnt_dy,
                diffusivity: flow.diffusivity_at(y).unwrap_or(f64::NAN),
                pressure: flow.pressure_at(y).unwrap_or(f64::NAN),
                pressure_mean,
                d_small: mix.d_small,
                d_large: mix.d_large,
                r1,
                dbar,
                d0,
                w0,
            }
        })
        .collect();
    (sites, d0, w0)
}
