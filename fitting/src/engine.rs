//! The multi-start weighted least-squares engine, independent of the physics.
//!
//! 1. Screening: `chi^2` at the caller's informed starts, the parameters' defaults and a Halton
//!    low-discrepancy set over the whole box (optimiser coordinates, so log-scaled parameters
//!    are sampled uniformly in decades). One model evaluation per point, in parallel.
//! 2. Polishing: bounded Levenberg-Marquardt ([`crate::lm`]) from the most promising starts
//!    (informed starts first, then the best screened points that are not near an earlier
//!    one), in order; it stops early once two runs agree on the minimum.
//!    With a coarse model (a cheaper discretisation of the same physics) steps 1-2 run on it
//!    and a final Levenberg-Marquardt run on the full model refines the best coarse minimum
//!    (and a second one within reach): most iterations then cost a fraction of a full solve,
//!    while the reported minimum and its statistics are those of the full model.
//! 3. Uncertainty at the best minimum: the Jacobian `J` of the weighted residuals,
//!    `Cov(u) = s (J^T J)^{-1}` with `s = max(1, chi^2_red)` (see [`RawFit::cov_scale`]); a
//!    parameter on a bound is held fixed and gets no variance. Where the values form
//!    profiles ([`EngineOptions::grid_bins`]) also the sandwich covariance of
//!    [`crate::robust`], which holds for residuals correlated in time and depth, and the
//!    reported covariance is the one of [`Covariance::Robust`].

use crate::lm::BoundedLevenbergMarquardt;
use crate::problem::{Forward, ModelOutput, Residuals};
use argmin::core::{Executor, State};
use rayon::prelude::*;

/// Which stages of the engine run (with a coarse model).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Stages {
    /// Screening and polishing on the coarse model, refinement on the full model.
    #[default]
    All,
    /// Screening and polishing on the coarse model only: the fit is reported at the best
    /// coarse minimum, evaluated on the full model with its covariance there, and
    /// [`RawFit::seeds`] holds the minima the refinement would start from (refine them later
    /// with [`Stages::Refine`]). Without a coarse model it is [`Stages::All`].
    Coarse,
    /// Only the refinement on the full model, from the informed starts (a
    /// [`Stages::Coarse`] fit's seeds): no screening, no polishing.
    Refine,
}

/// The Gauss-Newton predicted decrease of `chi^2`, `g^T (J^T J)^+ g`, over the parameters a
/// refinement can move: the free ones and those on a bound whose descent direction points
/// into the box (the active set of the Levenberg-Marquardt runs). Directions the data do not
/// determine (no curvature, hence no gradient) are left out (pseudo-inverse). `jtj` is
/// `J^T J` and `g` is `J^T r` over all parameters (internal coordinates).
fn gauss_newton_decrease(jtj: &[Vec<f64>], g: &[f64], at_bound: &[Option<Bound>]) -> f64 {
    let movable: Vec<usize> = (0..g.len())
        .filter(|&i| match at_bound[i] {
            None => true,
            Some(Bound::Lower) => g[i] < 0.0,
            Some(Bound::Upper) => g[i] > 0.0,
        })
        .collect();
    let a: Vec<Vec<f64>> = movable
        .iter()
        .map(|&i| movable.iter().map(|&j| jtj[i][j]).collect())
        .collect();
    let (pinv, _) = crate::linalg::spd_inverse(&a, 1e-12);
    let d: f64 = (0..movable.len())
        .map(|a| {
            (0..movable.len())
                .map(|b| g[movable[a]] * pinv[a][b] * g[movable[b]])
                .sum::<f64>()
        })
        .sum();
    if d.is_finite() {
        d.max(0.0)
    } else {
        f64::INFINITY
    }
}

/// Settings of the multi-start least-squares engine.
#[derive(Debug, Clone, PartialEq)]
pub struct EngineOptions {
    /// Screened Halton points per free parameter (default 8).
    pub screen_per_param: usize,
    /// Most Levenberg-Marquardt runs (default 4).
    pub max_polish: usize,
    /// Iteration limit of each run (default 60).
    pub max_iters: u64,
    /// Finite-difference step in optimiser coordinates (default 1e-4: about 0.01 % of a
    /// log-scaled parameter; well above the solver's own error, so derivatives are not noise).
    pub fd_step: f64,
    /// Two minima whose `chi^2` agree to this relative tolerance are the same (default 1e-6).
    pub agree_rtol: f64,
    /// Statistical convergence of the refinement on the full model after a coarse model's
    /// polishing (runs without a coarse model keep the strict tests): stop once the
    /// Gauss-Newton predicted decrease of `chi^2` is below `refine_chi2_tol *
    /// chi^2_red`, i.e. the point is within `sqrt(refine_chi2_tol)` standard errors of the
    /// local minimum ([`crate::lm::BoundedLevenbergMarquardt::chi2_tol`]). Default 1e-3
    /// (0.03 standard errors); 0 leaves only the relative `chi^2` and step tests.
    pub refine_chi2_tol: f64,
    /// Which stages run (default all).
    pub stages: Stages,
    /// The fitted values form profiles of this many bins (flattened `[time][bin]`): the fit
    /// then also gets the correlation-robust covariance of [`crate::robust`], and reports the
    /// covariance of [`Covariance`] (default `None`: values without a grid, model-based only).
    pub grid_bins: Option<usize>,
    /// A realisation of the measurement noise alone on the fitted values, in units of their
    /// stated errors and in their order (for example the difference of two realisations of
    /// the same case, scaled to unit variance): with a grid the fit also gets the sandwich
    /// of this noise ([`RawFit::cov_noise_u`]), a covariance that holds no misfit. Default
    /// `None`.
    pub noise: Option<std::sync::Arc<Vec<f64>>>,
}

impl Default for EngineOptions {
    fn default() -> Self {
        Self {
            screen_per_param: 8,
            max_polish: 4,
            max_iters: 60,
            fd_step: 1e-4,
            agree_rtol: 1e-6,
            refine_chi2_tol: 1e-3,
            stages: Stages::All,
            grid_bins: None,
            noise: None,
        }
    }
}

/// Which covariance a fit reports as its standard errors and intervals.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Covariance {
    /// `s (J^T J)^{-1}`, `s = max(1, chi^2_red)`: independent errors of the stated size.
    #[default]
    Model,
    /// The sandwich of [`crate::robust`], with each parameter's variance at least the
    /// model-based one ([`crate::robust::at_least`]).
    Robust,
}

/// Where a parameter ended relative to its box.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Bound {
    /// On the lower bound.
    Lower,
    /// On the upper bound.
    Upper,
}

/// The best minimum found, in optimiser coordinates, with its local uncertainty.
#[derive(Debug, Clone)]
pub struct RawFit {
    /// Optimiser coordinates of the minimum.
    pub u: Vec<f64>,
    /// Natural parameter values.
    pub params: Vec<f64>,
    /// `chi^2` at the minimum.
    pub chi2: f64,
    /// Weighted residuals `(model - data) / c_err`, flattened `[time][bin]`.
    pub residuals: Vec<f64>,
    /// Model output at the minimum.
    pub output: ModelOutput,
    /// Which parameters ended on a bound.
    pub at_bound: Vec<Option<Bound>>,
    /// Which parameters the data do not determine (a null direction of `J^T J`).
    pub undetermined: Vec<bool>,
    /// The reported covariance in optimiser coordinates (zero rows/columns for parameters on
    /// a bound): [`RawFit::cov_model_u`] without a grid, else the combination of
    /// [`Covariance::Robust`].
    pub cov_u: Vec<Vec<f64>>,
    /// The model-based covariance `s (J^T J)^{-1}` (independent errors).
    pub cov_model_u: Vec<Vec<f64>>,
    /// The sandwich covariance of [`crate::robust`] (with a grid and free parameters).
    pub cov_robust_u: Option<Vec<Vec<f64>>>,
    /// Its bandwidths.
    pub bandwidths: Option<crate::robust::Bandwidths>,
    /// The sandwich of [`EngineOptions::noise`] in place of the residuals (with a grid, free
    /// parameters and a noise of the values' length), with its bandwidths.
    pub cov_noise_u: Option<(Vec<Vec<f64>>, crate::robust::Bandwidths)>,
    /// Which covariance [`RawFit::cov_u`] is.
    pub covariance: Covariance,
    /// The factor `s = max(1, chi^2_red)` applied to `(J^T J)^{-1}`: with trusted `c_err` and an
    /// adequate model `s = 1`; when the model misfits, the intervals widen with it instead of
    /// pretending a precision the misfit denies.
    pub cov_scale: f64,
    /// Evaluations of the full model.
    pub evaluations: usize,
    /// Evaluations of the coarse model (screening and first polishing).
    pub coarse_evaluations: usize,
    /// Levenberg-Marquardt runs made.
    pub polish_runs: usize,
    /// Whether the best run ended by its convergence test (not the iteration limit).
    pub converged: bool,
    /// The starting points (natural units) of the refinement on the full model: the coarse
    /// minima within reach of the best one ([`Stages::Refine`] starts from them).
    pub seeds: Vec<Vec<f64>>,
    /// The Gauss-Newton predicted decrease of `chi^2` from the reported point,
    /// `g^T (J^T J)^+ g` over the parameters a refinement can move (free, or on a bound with
    /// the descent pointing into the box; the pseudo-inverse leaves out directions the data
    /// do not determine): how much further the minimum of the local quadratic model lies.
    pub predicted_decrease: f64,
}

/// Why a fit failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum EngineError {
    /// The model could not be evaluated at any start.
    #[error(
        "the model could not be evaluated at any of the {tried} starting points (first failure: {first})"
    )]
    NoFeasibleStart {
        /// Starting points tried.
        tried: usize,
        /// The first failure message.
        first: String,
    },
    /// The optimiser failed.
    #[error("the optimiser failed: {0}")]
    Optimiser(String),
    /// More parameters than fitted values.
    #[error("{params} parameters cannot be fitted to {points} values")]
    TooFewPoints {
        /// Number of parameters.
        params: usize,
        /// Number of fitted values.
        points: usize,
    },
}

/// One Levenberg-Marquardt run from `u0`: the best point, its `chi^2`, and whether the
/// convergence test (not the iteration limit) ended it.
fn lm_run<F: Forward>(
    res: &Residuals<'_, F>,
    u0: &[f64],
    lower: &[f64],
    upper: &[f64],
    max_iters: u64,
    chi2_tol: f64,
) -> Result<(Vec<f64>, f64, bool), EngineError> {
    let mut solver = BoundedLevenbergMarquardt::new(lower.to_vec(), upper.to_vec());
    if chi2_tol > 0.0 {
        let dof = res.observed.len().saturating_sub(u0.len()) as f64;
        solver.chi2_tol = Some((chi2_tol, dof));
    }
    let run = Executor::new(res, solver)
        .configure(|s| s.param(u0.to_vec()).max_iters(max_iters))
        .run()
        .map_err(|e| EngineError::Optimiser(e.to_string()))?;
    let state = run.state();
    let converged = matches!(
        state.get_termination_reason(),
        Some(argmin::core::TerminationReason::SolverConverged)
    );
    let u = state
        .get_best_param()
        .cloned()
        .unwrap_or_else(|| u0.to_vec());
    Ok((u, state.get_best_cost(), converged))
}

/// The `k`-th Halton point (k >= 1) in `dim` dimensions, components in (0, 1).
fn halton(k: usize, dim: usize) -> Vec<f64> {
    const PRIMES: [usize; 12] = [2, 3, 5, 7, 11, 13, 17, 19, 23, 29, 31, 37];
    (0..dim)
        .map(|d| {
            let b = PRIMES[d % PRIMES.len()];
            let (mut f, mut r, mut i) = (1.0, 0.0, k);
            while i > 0 {
                f /= b as f64;
                r += f * (i % b) as f64;
                i /= b;
            }
            r
        })
        .collect()
}

/// Maps `x` in (0, 1) to a screening point (optimiser coordinates) of parameter `s`.
///
/// A log-scaled parameter is sampled uniformly in `ln p` over its bounds. A signed parameter
/// with a wide range (`beta` in `[-1e4, 1e4]`) is sampled uniformly in `asinh(p / scale)`,
/// `scale = |default|` (or a millionth of the range when the default is 0): linear near zero,
/// logarithmic in the tails, so values of 1, 10 and 1000 are all visited.
fn screen_point(s: &crate::problem::ParamInfo, x: f64) -> f64 {
    if s.log_scale {
        let (lo, hi) = s.internal_bounds();
        return lo + x * (hi - lo);
    }
    let scale = signed_scale(s);
    let (zl, zh) = ((s.lower / scale).asinh(), (s.upper / scale).asinh());
    (scale * (zl + x * (zh - zl)).sinh()).clamp(s.lower, s.upper)
}

/// The inverse of [`screen_point`]: where optimiser coordinate `u` lies in (0, 1).
fn screen_fraction(s: &crate::problem::ParamInfo, u: f64) -> f64 {
    let (lo, hi) = s.internal_bounds();
    if s.log_scale {
        return (u - lo) / (hi - lo).max(f64::MIN_POSITIVE);
    }
    let scale = signed_scale(s);
    let (zl, zh) = ((s.lower / scale).asinh(), (s.upper / scale).asinh());
    ((u / scale).asinh() - zl) / (zh - zl).max(f64::MIN_POSITIVE)
}

fn signed_scale(s: &crate::problem::ParamInfo) -> f64 {
    s.default
        .abs()
        .max(1e-6 * (s.upper - s.lower).abs())
        .max(f64::MIN_POSITIVE)
}

/// Where the optimiser starts.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Starts {
    /// Starting points in natural units (for example a simpler model's estimates extended by
    /// the new parameters' defaults); polished first.
    pub informed: Vec<Vec<f64>>,
    /// Screen only these parameters (the others held at the first informed start, or at
    /// their defaults); `None` screens them all.
    pub screen_only: Option<Vec<usize>>,
}

/// Fits `forward` to `observed +- sigma` (flattened over the fitted times and bins).
pub fn fit<F: Forward>(
    forward: &F,
    coarse: Option<&F>,
    observed: &[f64],
    sigma: &[f64],
    starts_in: &Starts,
    opts: &EngineOptions,
) -> Result<RawFit, EngineError> {
    let informed = &starts_in.informed;
    let specs = forward.params();
    let p = specs.len();
    if p >= observed.len() {
        return Err(EngineError::TooFewPoints {
            params: p,
            points: observed.len(),
        });
    }
    let (lower, upper): (Vec<f64>, Vec<f64>) = specs.iter().map(|s| s.internal_bounds()).unzip();
    let clamp = |u: Vec<f64>| -> Vec<f64> {
        u.into_iter()
            .enumerate()
            .map(|(i, x)| x.clamp(lower[i], upper[i]))
            .collect()
    };
    let res = Residuals {
        forward,
        observed,
        sigma,
        fd_step: opts.fd_step,
        evaluations: std::sync::atomic::AtomicUsize::new(0),
    };
    let res_coarse = coarse.map(|c| Residuals {
        forward: c,
        observed,
        sigma,
        fd_step: opts.fd_step,
        evaluations: std::sync::atomic::AtomicUsize::new(0),
    });
    let screen_res = res_coarse.as_ref().unwrap_or(&res);
    // Starts: informed, default, Halton.
    let mut starts: Vec<Vec<f64>> = informed
        .iter()
        .filter(|v| v.len() == p)
        .map(|v| {
            clamp(
                specs
                    .iter()
                    .zip(v)
                    .map(|(s, &x)| s.to_internal(x))
                    .collect(),
            )
        })
        .collect();
    let default_u = clamp(specs.iter().map(|s| s.to_internal(s.default)).collect());
    let anchor = starts.first().cloned().unwrap_or_else(|| default_u.clone());
    let n_informed = starts.len() + 1;
    starts.push(default_u);
    let dims: Vec<usize> = match &starts_in.screen_only {
        Some(d) => d.iter().copied().filter(|&i| i < p).collect(),
        None => (0..p).collect(),
    };
    for k in 1..=opts.screen_per_param * dims.len() {
        let h = halton(k, dims.len());
        let mut u = anchor.clone();
        for (&i, &x) in dims.iter().zip(&h) {
            u[i] = screen_point(&specs[i], x);
        }
        starts.push(u);
    }
    let refine_only = opts.stages == Stages::Refine;
    if refine_only {
        // Only the informed starts, refined on the full model.
        starts.truncate(n_informed - 1);
        if starts.is_empty() {
            return Err(EngineError::Optimiser(
                "refinement without a starting point".into(),
            ));
        }
    }
    let screened: Vec<f64> = if refine_only {
        Vec::new()
    } else {
        starts.par_iter().map(|u| screen_res.chi2(u)).collect()
    };
    if !refine_only && screened.iter().all(|c| !c.is_finite()) {
        let first = match forward.evaluate(&res.natural(&starts[0])) {
            Err(e) => e,
            // The model evaluates but chi^2 is not finite: the weighted residuals overflow
            // (or the model has as many values as observed ones but some are not finite).
            Ok(_) => {
                let smallest = screen_res
                    .sigma
                    .iter()
                    .copied()
                    .fold(f64::INFINITY, f64::min);
                format!(
                    "the model evaluates, but chi^2 = sum((model - c) / c_err)^2 is not finite; \
                     the smallest c_err is {smallest:e}: c_err far below any residual makes \
                     (model - c) / c_err overflow (give c_err of the real scatter)"
                )
            }
        };
        return Err(EngineError::NoFeasibleStart {
            tried: starts.len(),
            first,
        });
    }
    // Polishing order: informed starts and the default first, then screened points by chi^2.
    let n_screened = screened.len();
    let mut order: Vec<usize> = (0..n_informed.min(n_screened))
        .filter(|&i| screened[i].is_finite())
        .collect();
    let mut rest: Vec<usize> = (n_informed.min(n_screened)..n_screened)
        .filter(|&i| screened[i].is_finite())
        .collect();
    rest.sort_by(|&a, &b| screened[a].total_cmp(&screened[b]).then(a.cmp(&b)));
    let span: Vec<f64> = (0..p).map(|i| (upper[i] - lower[i]).max(1e-300)).collect();
    let near = |a: &[f64], b: &[f64]| {
        (0..p).all(|i| {
            (screen_fraction(&specs[i], a[i]) - screen_fraction(&specs[i], b[i])).abs() < 0.05
        })
    };
    for i in rest {
        if !order.iter().any(|&j| near(&starts[i], &starts[j])) {
            order.push(i);
        }
    }
    let mut best: Option<(Vec<f64>, f64, bool)> = None;
    let mut minima: Vec<(Vec<f64>, f64)> = Vec::new();
    let mut polish_runs = 0;
    for &i in order.iter() {
        if polish_runs >= opts.max_polish {
            break;
        }
        // Skip screened points far worse than the best minimum already found.
        if let Some((_, bc, _)) = &best
            && i >= n_informed
            && screened[i] > 4.0 * bc + 100.0
        {
            continue;
        }
        polish_runs += 1;
        // The polishing runs keep the strict tests (their minima are compared).
        let (u, cost, converged) =
            lm_run(screen_res, &starts[i], &lower, &upper, opts.max_iters, 0.0)?;
        let agrees = minima
            .iter()
            .any(|(_, m)| (m - cost).abs() <= opts.agree_rtol * m.max(1.0));
        minima.push((u.clone(), cost));
        if best.as_ref().is_none_or(|(_, bc, _)| cost < *bc) {
            best = Some((u, cost, converged));
        }
        let best_cost = best.as_ref().map(|b| b.1).unwrap_or(f64::INFINITY);
        if agrees && (cost - best_cost).abs() <= opts.agree_rtol * best_cost.max(1.0) {
            break;
        }
    }
    let mut seeds: Vec<Vec<f64>> = Vec::new();
    if refine_only {
        seeds = starts.clone();
    } else if coarse.is_some() {
        // Refine on the full model from the coarse minima within reach of the best one (a
        // near-degenerate pair of minima may swap order on the finer grid).
        minima.sort_by(|a, b| a.1.total_cmp(&b.1));
        let reach = minima.first().map(|m| m.1).unwrap_or(0.0);
        for (u, c) in &minima {
            if seeds.len() < 2 && *c <= reach * 1.01 + 4.0 && !seeds.iter().any(|v| near(v, u)) {
                seeds.push(u.clone());
            }
        }
    }
    if coarse.is_some() && opts.stages == Stages::Coarse {
        // Reported at the best coarse minimum (the first seed); refined later if at all.
        let conv = best.as_ref().is_some_and(|b| b.2);
        best = seeds.first().map(|u| (u.clone(), f64::NAN, conv));
    } else if refine_only || coarse.is_some() {
        let mut fine: Option<(Vec<f64>, f64, bool)> = None;
        for u0 in seeds.clone() {
            let (u, cost, converged) = lm_run(
                &res,
                &u0,
                &lower,
                &upper,
                opts.max_iters,
                opts.refine_chi2_tol,
            )?;
            polish_runs += 1;
            if fine.as_ref().is_none_or(|(_, bc, _)| cost < *bc) {
                fine = Some((u, cost, converged));
            }
        }
        best = fine;
    }
    let (u, _, converged) = best.ok_or_else(|| EngineError::Optimiser("no run made".into()))?;
    let params = res.natural(&u);
    let (output, residuals) = res
        .output_and_residuals(&u)
        .map_err(|e| EngineError::Optimiser(format!("the model fails at the minimum: {e}")))?;
    let chi2: f64 = residuals.iter().map(|r| r * r).sum();
    let at_bound: Vec<Option<Bound>> = (0..p)
        .map(|i| {
            let tol = 1e-8 * span[i];
            if u[i] <= lower[i] + tol {
                Some(Bound::Lower)
            } else if u[i] >= upper[i] - tol {
                Some(Bound::Upper)
            } else {
                None
            }
        })
        .collect();
    let dof = (observed.len() - p) as f64;
    let cov_scale = (chi2 / dof).max(1.0);
    let free: Vec<usize> = (0..p).filter(|&i| at_bound[i].is_none()).collect();
    let mut cov_u = vec![vec![0.0; p]; p];
    let mut undetermined = vec![false; p];
    let mut predicted_decrease = 0.0;
    let mut cov_robust_u = None;
    let mut bandwidths = None;
    let mut cov_noise_u = None;
    if !free.is_empty() {
        let jac = res
            .jacobian_from(&u, &residuals)
            .map_err(|e| EngineError::Optimiser(e.to_string()))?;
        // J^T J once; the predicted decrease and the covariance take their sub-matrices.
        let jtj: Vec<Vec<f64>> = (0..p)
            .map(|i| {
                (0..p)
                    .map(|j| jac.iter().map(|row| row[i] * row[j]).sum())
                    .collect()
            })
            .collect();
        let g: Vec<f64> = (0..p)
            .map(|i| jac.iter().zip(&residuals).map(|(row, r)| row[i] * r).sum())
            .collect();
        predicted_decrease = gauss_newton_decrease(&jtj, &g, &at_bound);
        let a: Vec<Vec<f64>> = free
            .iter()
            .map(|&i| free.iter().map(|&j| jtj[i][j]).collect())
            .collect();
        let (inv, und) = crate::linalg::spd_inverse(&a, 1e-12);
        for (a_, &i) in free.iter().enumerate() {
            undetermined[i] = und[a_];
            for (b_, &j) in free.iter().enumerate() {
                cov_u[i][j] = cov_scale * inv[a_][b_];
            }
        }
        // A covariance over the free parameters, embedded in the full p x p.
        let embed = |rob: &Vec<Vec<f64>>| {
            let mut full = vec![vec![0.0; p]; p];
            for (a_, &i) in free.iter().enumerate() {
                for (b_, &j) in free.iter().enumerate() {
                    full[i][j] = rob[a_][b_];
                }
            }
            full
        };
        if let Some((rob, bw)) = opts
            .grid_bins
            .and_then(|nb| crate::robust::sandwich(&jac, &residuals, nb, &free, &inv, p))
        {
            cov_robust_u = Some(embed(&rob));
            bandwidths = Some(bw);
        }
        if let (Some(nb), Some(e)) = (opts.grid_bins, opts.noise.as_ref())
            && e.len() == residuals.len()
            && let Some((rob, bw)) = crate::robust::sandwich(&jac, e, nb, &free, &inv, p)
        {
            cov_noise_u = Some((embed(&rob), bw));
        }
    }
    let cov_model_u = cov_u.clone();
    let covariance = match &cov_robust_u {
        Some(rob) => {
            cov_u = crate::robust::at_least(rob, &cov_model_u);
            Covariance::Robust
        }
        None => Covariance::Model,
    };
    let load = |r: &Residuals<'_, F>| r.evaluations.load(std::sync::atomic::Ordering::Relaxed);
    let evaluations = load(&res);
    let coarse_evaluations = res_coarse.as_ref().map(load).unwrap_or(0);
    Ok(RawFit {
        u,
        params,
        chi2,
        residuals,
        output,
        at_bound,
        undetermined,
        cov_u,
        cov_model_u,
        cov_robust_u,
        bandwidths,
        cov_noise_u,
        covariance,
        cov_scale,
        evaluations,
        coarse_evaluations,
        polish_runs,
        converged,
        seeds: seeds.iter().map(|u| res.natural(u)).collect(),
        predicted_decrease,
    })
}

#[cfg(test)]
mod tests;
