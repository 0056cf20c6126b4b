//! Fitting the continuum model to a dataset: estimates with standard errors and 95 %
//! intervals, the correlation matrix, goodness of fit, information criteria and the
//! closed-form predictions with propagated uncertainty.
//!
//! Statistics (n fitted values, k parameters, `r_i = (m_i - c_i) / c_err_i`):
//! - `chi^2 = sum r_i^2`, `chi^2_red = chi^2 / (n - k)`, `RMSE = sqrt(mean (m_i - c_i)^2)`
//!   (in units of `c`).
//! - Gaussian log-likelihood with the given `c_err`:
//!   `-2 ln L = chi^2 + sum ln(2 pi c_err_i^2)`; `AIC = -2 ln L + 2k`, `BIC = -2 ln L + k ln n`.
//!   `k` counts every parameter of the model, also one that ends on a bound.
//! - Covariance in optimiser coordinates `Cov(u) = s (J^T J)^{-1}`, `s = max(1, chi^2_red)`
//!   (see [`crate::engine::RawFit::cov_scale`]). A log-scaled parameter `p = e^u` gets
//!   `std_err = p sd(u)` and the interval `p exp(+-t sd(u))`; a linear one `p +- t sd(p)`;
//!   `t` is Student's 0.975 quantile with `n - k` degrees of freedom. A parameter on a bound
//!   has no standard error and no interval (`at_bound` says which bound).
//! - Predictions are asked of the fitted model itself ([`continuum::predict`]): `t_S = R1 / v_S`
//!   with `v_S` the model's mean sinking velocity of the small species in the well-mixed state
//!   at the dataset's `c_mean`, from the solver's discretised flux on the dataset's time-mean
//!   flow, so a model with any set of effects gives its own prediction; `f_crit = 1 / t_S`;
//!   `L_crit = U_avg t_S` with `U_avg` the depth mean of the dataset's `vx` where present, else
//!   the source's `U_avg = gbar H / 2`. Where every effect lies inside the source's closed forms
//!   (eqs. 4.8, 4.9: the base model with `asymmetric` and `diffusion_scale`), they are reported
//!   beside it ([`Predictions::closed_form`]):
//!   `t_S = 1 / (k_D [beta + (1 - c) alpha] (1 - dbar) gbar)` (with `k_D = 0.01` the source's
//!   `100 / (...)`), `L_crit = U_avg t_S` or `H / (2 k_D [...] (1 - dbar))` (the source's
//!   `50 H / [...]`); for those models the two agree to rounding (the flux is uniform).
//!   `k_D` is the model's own ([`continuum::Model::k_d`]). Uncertainty by the delta method
//!   through the covariance of the free parameters; the interval of a positive prediction is
//!   taken on its log (`value exp(+-t sd(ln value))`), so it stays positive.

mod predictions;

pub use predictions::{ClosedFormPredictions, Prediction, Predictions};

use crate::data::{DataError, Dataset, Profiles};
use crate::engine::{self, Bound, EngineError, EngineOptions, RawFit, Starts};
use crate::problem::{ContinuumForward, Forward, Measurement};
use crate::stats::{chi2_sf, student_t_quantile};
use continuum::{Model, SolverOptions};
use serde::Serialize;

/// Settings of a fit.
#[derive(Debug, Clone)]
pub struct FitOptions {
    /// Continuum solver settings (the reported fit and its statistics use these).
    pub solver: SolverOptions,
    /// Solver settings of the coarse model used for screening and the first polishing
    /// (default: about 24 cells over the depth, `rtol = 1e-3`, no Richardson extrapolation);
    /// `None` uses `solver` throughout.
    pub coarse_solver: Option<SolverOptions>,
    /// Pieces per interval of a measured flow history on the coarse model (at most the
    /// measurement's own [`Measurement::pieces`]): fewer solver stops where only a seed for
    /// the full model is sought.
    pub coarse_pieces: usize,
    /// Multi-start least-squares settings.
    pub engine: EngineOptions,
    /// How the model meets the measurement (flow used, boundary-layer bins, layering term).
    pub measurement: Measurement,
    /// Told of every model evaluation and, in a diagnosis, of each refitted candidate.
    pub progress: crate::progress::Progress,
    /// A realisation of the measurement noise alone on the dataset's grid (a replica
    /// diagnosis sets it from the other realisations): the evidence of a candidate then
    /// measures the correlation of the noise, not of the misfit ([`crate::evidence`]).
    pub noise: Option<std::sync::Arc<crate::data::NoiseGrid>>,
}

impl Default for FitOptions {
    fn default() -> Self {
        Self {
            solver: SolverOptions::default(),
            coarse_solver: Some(SolverOptions {
                cells_per_bin: 0,
                rtol: 1e-3,
                atol: 1e-5,
                extrapolate: false,
                ..SolverOptions::default()
            }),
            coarse_pieces: 1,
            engine: EngineOptions::default(),
            measurement: Measurement::default(),
            progress: crate::progress::Progress::default(),
            noise: None,
        }
    }
}

/// The coarse solver settings for `nbins` bins: `cells_per_bin = 0` means "about 24 cells".
fn coarse_for(opts: &SolverOptions, nbins: usize) -> SolverOptions {
    let mut o = opts.clone();
    if o.cells_per_bin == 0 {
        o.cells_per_bin = 24_usize.div_ceil(nbins.max(1)).max(1);
    }
    o
}

/// Why a fit failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FitError {
    /// The dataset is not valid.
    #[error(transparent)]
    Data(#[from] DataError),
    /// The model cannot be built or does not suit the data.
    #[error("model: {0}")]
    Model(String),
    /// The least-squares problem failed.
    #[error("fitting {effects}: {source}")]
    Engine {
        /// The model's effects (`linear` for the base model).
        effects: String,
        /// What failed.
        source: EngineError,
    },
}

/// One parameter's estimate.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ParamEstimate {
    /// Name.
    pub name: String,
    /// Estimate (natural units).
    pub value: f64,
    /// Standard error; `None` on a bound or where the data do not determine it. From the
    /// reported covariance ([`Fit::covariance`]).
    pub std_err: Option<f64>,
    /// The model-based standard error (`s (J^T J)^{-1}`: independent errors), for comparison.
    pub std_err_model: Option<f64>,
    /// The sandwich standard error alone ([`crate::robust`]), where computed.
    pub std_err_robust: Option<f64>,
    /// 95 % confidence interval; `None` on a bound or where undetermined.
    pub ci95: Option<[f64; 2]>,
    /// The bound it ended on.
    pub at_bound: Option<Bound>,
    /// Whether the data leave it undetermined (a flat direction of chi^2).
    pub undetermined: bool,
    /// Fitted on a log scale.
    pub log_scale: bool,
    /// Unit (`"1"`: dimensionless); `None` where the model does not say.
    pub unit: Option<String>,
}

/// The unit of a parameter from its model description: `"1"` where it says `dimensionless`,
/// and for the measurement terms (offsets and layering amplitudes, which add to `c`).
fn unit_of(name: &str, model: &Model) -> Option<String> {
    match model.param_specs().into_iter().find(|s| s.name == name) {
        Some(s) => s
            .description
            .contains("dimensionless")
            .then(|| "1".to_string()),
        None => Some("1".to_string()),
    }
}

/// Parameters in the one JSON shape of every file the project writes (`fit.json`,
/// `diagnosis.json`, `summary.json`): an object by name, each entry
/// `{"name", "value", "std_err", "ci95", "unit", "at_bound", "undetermined", "log_scale"}`
/// (`std_err` and `ci95` null where the parameter is on a bound or undetermined).
pub fn params_json(params: &[ParamEstimate]) -> serde_json::Value {
    let mut m = serde_json::Map::new();
    for p in params {
        m.insert(
            p.name.clone(),
            serde_json::to_value(p).expect("a parameter serialises"),
        );
    }
    serde_json::Value::Object(m)
}

/// `serialize_with` for a `Vec<ParamEstimate>` field: the shape of [`params_json`].
pub fn serialize_params<S: serde::Serializer>(
    params: &[ParamEstimate],
    s: S,
) -> Result<S::Ok, S::Error> {
    use serde::ser::SerializeMap;
    let mut m = s.serialize_map(Some(params.len()))?;
    for p in params {
        m.serialize_entry(&p.name, p)?;
    }
    m.end()
}

/// A fitted model.
#[derive(Debug, Clone, Serialize)]
pub struct Fit {
    /// The effects (`["linear"]` for the base model).
    pub effects: Vec<String>,
    /// Estimates, in the model's parameter order (`beta` first).
    pub params: Vec<ParamEstimate>,
    /// `chi^2`.
    pub chi2: f64,
    /// `chi^2 / (n - k)`.
    pub chi2_red: f64,
    /// Upper-tail probability of `chi^2` with `n - k` degrees of freedom.
    pub chi2_p_value: f64,
    /// Root-mean-square misfit in units of `c`.
    pub rmse: f64,
    /// Root mean square of the stated errors `c_err` over the fitted values: the RMSE a model
    /// that is exactly right reaches in expectation, the floor under `rmse` on these data.
    pub rms_err: f64,
    /// Akaike information criterion.
    pub aic: f64,
    /// Bayesian information criterion.
    pub bic: f64,
    /// Fitted values `n`.
    pub n_points: usize,
    /// Parameters `k`.
    pub n_params: usize,
    /// Factor applied to `(J^T J)^{-1}` in the model-based covariance.
    pub cov_scale: f64,
    /// Which covariance gives `std_err`, the intervals, the correlations and the
    /// predictions' uncertainty.
    pub covariance: engine::Covariance,
    /// The robust covariance's bandwidths (profiles, bins), where computed.
    pub bandwidths: Option<crate::robust::Bandwidths>,
    /// The smallest and largest spacing of consecutive fitted profiles (s): the robust
    /// covariance counts its lags in profiles, which are lags in time only where the two are
    /// close ([`Fit::evenly_spaced`]). `None` with fewer than two fitted profiles.
    pub profile_spacing: Option<[f64; 2]>,
    /// Correlation matrix of the estimates (`None` where a parameter has no variance).
    pub correlation: Vec<Vec<Option<f64>>>,
    /// Closed-form predictions.
    pub predictions: Predictions,
    /// Smallest concentration in the solution.
    pub min_c: f64,
    /// Largest concentration in the solution.
    pub max_c: f64,
    /// Whether the prediction leaves `[0, 1]` (by more than 1e-6).
    pub leaves_unit_interval: bool,
    /// Full-model evaluations (solver runs) spent.
    pub evaluations: usize,
    /// Coarse-model evaluations spent.
    pub coarse_evaluations: usize,
    /// Whether the optimiser met its convergence test.
    pub converged: bool,
    /// Model bin averages at the fitted times, `[time][bin]`.
    #[serde(skip)]
    pub model: Vec<Vec<f64>>,
    /// Covariance in optimiser coordinates.
    #[serde(skip)]
    pub cov_u: Vec<Vec<f64>>,
    /// The model-based covariance in optimiser coordinates, `cov_scale (J^T J)^{-1}`.
    #[serde(skip)]
    pub cov_model_u: Vec<Vec<f64>>,
    /// The robust (sandwich) covariance in optimiser coordinates, where computed.
    #[serde(skip)]
    pub cov_robust_u: Option<Vec<Vec<f64>>>,
    /// The sandwich of the noise alone ([`FitOptions::noise`]) and its bandwidths, where
    /// given.
    #[serde(skip)]
    pub cov_noise_u: Option<(Vec<Vec<f64>>, crate::robust::Bandwidths)>,
    /// The measurement model the fit used (flow, boundary bins, layering).
    pub measurement: Measurement,
    /// The bins compared with the data (`model` holds these, in order).
    pub observed_bins: Vec<usize>,
    /// The fitted model (its effects; the values are [`Fit::params`]).
    #[serde(skip)]
    pub fitted_model: Model,
    /// `k_D` the model was fitted with unless an effect fits it (the problem's).
    #[serde(skip)]
    pub base_k_d: f64,
    /// Whether the reported minimum is the full model's own (refined on it): `false` for a
    /// fit stopped at the coarse model's minimum ([`crate::engine::Stages::Coarse`]), whose
    /// statistics are the full model's at that point (its `chi2` an upper bound of the
    /// refined one).
    pub refined: bool,
    /// The Gauss-Newton predicted decrease of `chi2` from the reported point (see
    /// [`crate::engine::RawFit::predicted_decrease`]).
    #[serde(skip)]
    pub predicted_decrease: f64,
    /// The starting points of the refinement (natural units, see
    /// [`crate::engine::RawFit::seeds`]).
    #[serde(skip)]
    pub seeds: Vec<Vec<f64>>,
}

impl Fit {
    /// Whether the fitted profiles are evenly spaced in time (largest spacing within 5 % of
    /// the smallest), so that the robust covariance's lags in profiles are lags in time; the
    /// lag-`S_t` bandwidth then spans `S_t` times the spacing. `true` with fewer than two
    /// fitted profiles (no lag in time).
    pub fn evenly_spaced(&self) -> bool {
        evenly(self.profile_spacing)
    }

    /// The fitted values of the model's own parameters (without the measurement terms), in
    /// the order of [`continuum::Model::param_specs`].
    pub fn model_values(&self) -> Vec<f64> {
        let n = self.fitted_model.param_specs().len();
        self.params.iter().take(n).map(|p| p.value).collect()
    }

    /// The fitted model's `k_D` ([`continuum::Model::k_d`]).
    pub fn k_d(&self) -> Result<f64, continuum::ModelError> {
        self.fitted_model.k_d(&self.model_values(), self.base_k_d)
    }

    /// The fitted model's predictions for another flow, mixture or composition
    /// ([`continuum::predict`]; `u_avg` in m/s or `gbar H / 2` without it).
    pub fn predict(
        &self,
        problem: &continuum::Problem,
        u_avg: Option<f64>,
        opts: &SolverOptions,
    ) -> Result<continuum::ModelPrediction, continuum::SolveError> {
        continuum::predict(
            &self.fitted_model,
            &self.model_values(),
            problem,
            u_avg,
            opts,
        )
    }

    /// The estimate of the parameter `name`.
    pub fn param(&self, name: &str) -> Option<&ParamEstimate> {
        self.params.iter().find(|p| p.name == name)
    }

    /// The parameter values in order.
    pub fn values(&self) -> Vec<f64> {
        self.params.iter().map(|p| p.value).collect()
    }

    /// The JSON document of the command-line contract: `effects`, `params` (by name, each with
    /// `name`, `value`, `std_err`, `ci95`, `unit`, `at_bound`, `undetermined`, `log_scale`:
    /// [`params_json`]), `chi2`, `chi2_red`, `rmse`, `aic`, `bic`,
    /// `predictions` (`t_S`, `f_crit`, `L_crit`, each with `value`, `std_err`, `ci95`), and the
    /// extra keys `n_points`, `n_params`, `chi2_p_value`, `correlation`, `leaves_unit_interval`.
    pub fn to_json(&self) -> serde_json::Value {
        let params = params_json(&self.params);
        serde_json::json!({
            "effects": self.effects,
            "params": params,
            "chi2": self.chi2,
            "chi2_red": self.chi2_red,
            "rmse": self.rmse,
            "rms_err": self.rms_err,
            "aic": self.aic,
            "bic": self.bic,
            "predictions": self.predictions,
            "k_D": self.k_d().ok(),
            "n_points": self.n_points,
            "n_params": self.n_params,
            "chi2_p_value": self.chi2_p_value,
            "correlation": {
                "names": self.params.iter().map(|p| p.name.clone()).collect::<Vec<_>>(),
                "matrix": self.correlation,
            },
            "leaves_unit_interval": self.leaves_unit_interval,
            "covariance": self.covariance,
            "bandwidths": self.bandwidths,
            "profile_spacing": self.profile_spacing,
            "cov_scale": self.cov_scale,
            "min_c": self.min_c,
            "max_c": self.max_c,
            "flow": self.measurement.flow,
            "measurement": self.measurement,
            "observed_bins": self.observed_bins,
        })
    }
}

/// Effect names of a model for reports (`["linear"]` for the base model).
pub fn effect_list(model: &Model) -> Vec<String> {
    let names = model.effect_names();
    if names.is_empty() {
        vec!["linear".to_string()]
    } else {
        names
    }
}

/// Checks that the model can run on the dataset (temperature, measured diffusivity and
/// measured pressure where an effect needs them).
fn check_model(model: &Model, profiles: &Profiles, dataset: &Dataset) -> Result<(), FitError> {
    if model.needs_temperature() && profiles.temperature.is_none() {
        return Err(FitError::Model(format!(
            "{} needs a granular-temperature profile (CSV column `T`), which the dataset lacks",
            effect_list(model).join(", ")
        )));
    }
    if let Some(e) = model.effects().iter().find(|e| e.needs_diffusivity())
        && profiles.diffusivity().is_none()
    {
        return Err(FitError::Model(format!(
            "{} needs a measured diffusivity profile (CSV column `D_msd`, m^2/s, > 0 somewhere), \
             which the dataset lacks (the coarse-graining writes it when the dumps carry \
             particle ids and at least two flow snapshots)",
            e.name()
        )));
    }
    if let Some(e) = model.effects().iter().find(|e| e.needs_pressure())
        && profiles.pressure().is_none()
    {
        return Err(FitError::Model(format!(
            "{} needs a measured pressure profile (column `p` of profiles.csv, Pa, >= 0), which              dataset `{}` lacks (segflow coarse-grain writes it from per-atom stress columns              with --density, or from the overburden of the measured bed with --overburden)",
            e.name(),
            dataset.name
        )));
    }
    Ok(())
}

/// Fits `model` to `dataset` from the default starts (see [`crate::engine`]).
pub fn fit_model(dataset: &Dataset, model: &Model, opts: &FitOptions) -> Result<Fit, FitError> {
    let profiles = dataset.profiles()?;
    announce_fit(model, opts);
    fit_with_starts(dataset, &profiles, model, &Starts::default(), opts)
}

/// Tells the progress observer that a fit of `model` (of unknown length) begins.
pub(crate) fn announce_fit(model: &Model, opts: &FitOptions) {
    opts.progress.stage(
        &format!("fitting {}", effect_list(model).join("+")),
        None,
        "model evaluations",
    );
}

/// Fits `model` with the given starting points.
pub fn fit_with_starts(
    dataset: &Dataset,
    profiles: &Profiles,
    model: &Model,
    starts: &Starts,
    opts: &FitOptions,
) -> Result<Fit, FitError> {
    check_model(model, profiles, dataset)?;
    let mut forward = ContinuumForward::with_measurement(
        model.clone(),
        dataset,
        profiles,
        opts.solver.clone(),
        &opts.measurement,
    );
    forward.progress = opts.progress.clone();
    let coarse = opts.coarse_solver.as_ref().map(|c| {
        let coarse_measurement = Measurement {
            pieces: opts.measurement.pieces.min(opts.coarse_pieces.max(1)),
            ..opts.measurement
        };
        let mut f = ContinuumForward::with_measurement(
            model.clone(),
            dataset,
            profiles,
            coarse_for(c, profiles.n_bins()),
            &coarse_measurement,
        );
        f.progress = opts.progress.clone();
        f
    });
    if forward.observe.len() < 2 {
        return Err(FitError::Model(format!(
            "only {} of the {} bins are outside the boundary layers: use narrower bins or \
             compare the boundary bins too",
            forward.observe.len(),
            profiles.n_bins()
        )));
    }
    let view = profiles.select_bins(&forward.observe);
    let observed: Vec<f64> = view.c[1..].concat();
    let sigma: Vec<f64> = view.c_err[1..].concat();
    // The values are profiles of the observed bins: the robust covariance knows the grid.
    let engine_opts = EngineOptions {
        grid_bins: Some(view.n_bins()),
        noise: opts
            .noise
            .as_ref()
            .and_then(|g| g.on(profiles, &forward.observe))
            .map(std::sync::Arc::new),
        ..opts.engine.clone()
    };
    let raw = engine::fit(
        &forward,
        coarse.as_ref(),
        &observed,
        &sigma,
        starts,
        &engine_opts,
    )
    .map_err(|source| FitError::Engine {
        effects: effect_list(model).join(","),
        source,
    })?;
    let mut fit = summarise(dataset, profiles, &view, model, &forward, &raw, &sigma);
    fit.refined = !(coarse.is_some() && opts.engine.stages == engine::Stages::Coarse);
    fit.measurement = opts.measurement;
    fit.observed_bins = forward.observe.clone();
    Ok(fit)
}

/// Whether a spacing `[smallest, largest]` is even (see [`Fit::evenly_spaced`]).
fn evenly(spacing: Option<[f64; 2]>) -> bool {
    spacing.is_none_or(|[lo, hi]| lo > 0.0 && hi <= 1.05 * lo)
}

/// The smallest and largest difference of consecutive `times`.
fn spacing(times: &[f64]) -> Option<[f64; 2]> {
    let d: Vec<f64> = times.windows(2).map(|w| w[1] - w[0]).collect();
    let lo = d.iter().copied().reduce(f64::min)?;
    let hi = d.iter().copied().reduce(f64::max)?;
    Some([lo, hi])
}

fn summarise(
    dataset: &Dataset,
    profiles: &Profiles,
    view: &Profiles,
    model: &Model,
    forward: &ContinuumForward,
    raw: &RawFit,
    sigma: &[f64],
) -> Fit {
    let n = sigma.len();
    let k = raw.params.len();
    let dof = (n - k) as f64;
    let t = student_t_quantile(0.975, dof);
    let specs = forward.params();
    let params: Vec<ParamEstimate> = specs
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let value = raw.params[i];
            let interval = |var: f64| -> (Option<f64>, Option<[f64; 2]>) {
                let ok = raw.at_bound[i].is_none() && !raw.undetermined[i] && var > 0.0;
                let sd = var.sqrt();
                if !ok {
                    (None, None)
                } else if s.log_scale {
                    (
                        Some(value * sd),
                        Some([value * (-t * sd).exp(), value * (t * sd).exp()]),
                    )
                } else {
                    (Some(sd), Some([value - t * sd, value + t * sd]))
                }
            };
            let (std_err, ci95) = interval(raw.cov_u[i][i]);
            let std_err_model = interval(raw.cov_model_u[i][i]).0;
            let std_err_robust = raw.cov_robust_u.as_ref().and_then(|c| interval(c[i][i]).0);
            ParamEstimate {
                name: s.name.clone(),
                value,
                std_err,
                std_err_model,
                std_err_robust,
                ci95,
                at_bound: raw.at_bound[i],
                undetermined: raw.undetermined[i],
                log_scale: s.log_scale,
                unit: unit_of(&s.name, model),
            }
        })
        .collect();
    let correlation = (0..k)
        .map(|i| {
            (0..k)
                .map(|j| {
                    let (a, b) = (raw.cov_u[i][i], raw.cov_u[j][j]);
                    let ok = |m: usize| {
                        raw.at_bound[m].is_none() && !raw.undetermined[m] && raw.cov_u[m][m] > 0.0
                    };
                    (ok(i) && ok(j)).then(|| raw.cov_u[i][j] / (a * b).sqrt())
                })
                .collect()
        })
        .collect();
    let model_c = raw.output.c.clone();
    let sq: f64 = model_c
        .iter()
        .flatten()
        .zip(view.c[1..].iter().flatten())
        .map(|(m, c)| (m - c) * (m - c))
        .sum();
    let log_norm: f64 = sigma
        .iter()
        .map(|s| (std::f64::consts::TAU * s * s).ln())
        .sum();
    let m2ll = raw.chi2 + log_norm;
    let predictions = predictions::predictions(dataset, profiles, model, forward, raw, t);
    Fit {
        effects: effect_list(model),
        params,
        chi2: raw.chi2,
        chi2_red: raw.chi2 / dof,
        chi2_p_value: chi2_sf(raw.chi2, dof),
        rmse: (sq / n as f64).sqrt(),
        rms_err: (sigma.iter().map(|s| s * s).sum::<f64>() / sigma.len().max(1) as f64).sqrt(),
        aic: m2ll + 2.0 * k as f64,
        bic: m2ll + k as f64 * (n as f64).ln(),
        n_points: n,
        n_params: k,
        cov_scale: raw.cov_scale,
        covariance: raw.covariance,
        bandwidths: raw.bandwidths,
        profile_spacing: spacing(&view.times[1.min(view.times.len())..]),
        correlation,
        predictions,
        min_c: raw.output.min_c,
        max_c: raw.output.max_c,
        leaves_unit_interval: raw.output.min_c < -1e-6 || raw.output.max_c > 1.0 + 1e-6,
        evaluations: raw.evaluations,
        coarse_evaluations: raw.coarse_evaluations,
        converged: raw.converged,
        model: model_c,
        cov_u: raw.cov_u.clone(),
        cov_model_u: raw.cov_model_u.clone(),
        cov_robust_u: raw.cov_robust_u.clone(),
        cov_noise_u: raw.cov_noise_u.clone(),
        measurement: Measurement::default(),
        observed_bins: (0..profiles.n_bins()).collect(),
        fitted_model: model.clone(),
        base_k_d: forward.problem.k_d,
        refined: true,
        predicted_decrease: raw.predicted_decrease,
        seeds: raw.seeds.clone(),
    }
}

#[cfg(test)]
mod tests {
    use super::{evenly, spacing};

    #[test]
    fn the_profile_spacing_tells_lags_in_profiles_from_lags_in_time() {
        // A simulation's record: every 0.2 s (with rounding in the dump times).
        let even = spacing(&[0.2, 0.4, 0.6000001, 0.8]).unwrap();
        assert!((even[0] - 0.2).abs() < 1e-6 && (even[1] - 0.2).abs() < 1e-6);
        assert!(evenly(Some(even)));
        // Two series merged, the second written twice as often.
        let merged = spacing(&[1.0, 2.0, 3.0, 3.5, 4.0]).unwrap();
        assert_eq!(merged, [0.5, 1.0]);
        assert!(!evenly(Some(merged)));
        // One fitted profile: no lag in time at all.
        assert!(spacing(&[1.0]).is_none() && evenly(None));
    }
}
