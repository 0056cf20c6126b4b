//! The least-squares problem: a forward model, its parameters in the coordinates the optimiser
//! works in, and the weighted residuals as an argmin [`Operator`] with a finite-difference
//! [`Jacobian`].
//!
//! Residual `i` is `r_i = (m_i(p) - c_i) / c_err_i`, so `chi^2 = sum r_i^2`. Positive parameters
//! declared `log_scale` are optimised as `u = ln p` (their ranges span decades: k_D can be 100x
//! the seed's value and beta in the hundreds); the others as `u = p`. Bounds are boxes in `u`.

use argmin::core::{Error as ArgminError, Jacobian, Operator};
use rayon::prelude::*;

/// One free parameter as the optimiser sees it.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ParamInfo {
    /// Name (`beta`, `alpha`, `k_D`, ...).
    pub name: String,
    /// Starting value in natural units.
    pub default: f64,
    /// Lower bound in natural units.
    pub lower: f64,
    /// Upper bound in natural units.
    pub upper: f64,
    /// Optimise `ln p` instead of `p` (requires `lower > 0`).
    pub log_scale: bool,
}

impl ParamInfo {
    /// Natural value -> optimiser coordinate.
    pub fn to_internal(&self, p: f64) -> f64 {
        if self.log_scale { p.ln() } else { p }
    }

    /// Optimiser coordinate -> natural value.
    pub fn to_natural(&self, u: f64) -> f64 {
        if self.log_scale { u.exp() } else { u }
    }

    /// Bounds in optimiser coordinates.
    pub fn internal_bounds(&self) -> (f64, f64) {
        (self.to_internal(self.lower), self.to_internal(self.upper))
    }
}

/// What a forward model returns for one parameter vector.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelOutput {
    /// Model bin averages `c[time][bin]` at the fitted times (every time after the initial one).
    pub c: Vec<Vec<f64>>,
    /// Smallest concentration anywhere in the solution (cells and time steps).
    pub min_c: f64,
    /// Largest concentration anywhere in the solution.
    pub max_c: f64,
}

/// A model that predicts the fitted profiles from a parameter vector (natural units).
///
/// [`crate::ContinuumForward`] implements it with the continuum solver; tests use analytic
/// stand-ins.
pub trait Forward: Sync {
    /// The free parameters, in the order of the parameter vector.
    fn params(&self) -> &[ParamInfo];
    /// The model values at the fitted times, or why the model cannot be evaluated there.
    fn evaluate(&self, params: &[f64]) -> Result<ModelOutput, String>;
}

/// The weighted residuals of a forward model against observed values, in optimiser coordinates.
pub struct Residuals<'a, F: Forward> {
    /// The forward model.
    pub forward: &'a F,
    /// Observed values, flattened `[time][bin]` over the fitted times.
    pub observed: &'a [f64],
    /// Their standard deviations, same layout.
    pub sigma: &'a [f64],
    /// Finite-difference step in optimiser coordinates.
    pub fd_step: f64,
    /// Model evaluations made through this object.
    pub evaluations: std::sync::atomic::AtomicUsize,
}

/// Residual value used when the model cannot be evaluated (keeps the optimiser away).
pub(crate) const FAILED_RESIDUAL: f64 = 1e6;

impl<F: Forward> Residuals<'_, F> {
    /// Natural parameter values of an optimiser-coordinate vector.
    pub fn natural(&self, u: &[f64]) -> Vec<f64> {
        self.forward
            .params()
            .iter()
            .zip(u)
            .map(|(p, &x)| p.to_natural(x))
            .collect()
    }

    /// The model output and the weighted residuals at `u` (one evaluation); an error where
    /// the model fails or a residual is not finite.
    pub fn output_and_residuals(&self, u: &[f64]) -> Result<(ModelOutput, Vec<f64>), String> {
        self.evaluations
            .fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let out = self.forward.evaluate(&self.natural(u))?;
        let r = self
            .weigh(&out)
            .ok_or_else(|| "the weighted residuals are not finite".to_string())?;
        Ok((out, r))
    }

    /// Weighted residuals at optimiser coordinates `u`, or `None` when the model fails there.
    pub fn residuals(&self, u: &[f64]) -> Option<Vec<f64>> {
        self.evaluations
            .fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let out = self.forward.evaluate(&self.natural(u)).ok()?;
        self.weigh(&out)
    }

    fn weigh(&self, out: &ModelOutput) -> Option<Vec<f64>> {
        let r: Vec<f64> = out
            .c
            .iter()
            .flatten()
            .zip(self.observed)
            .zip(self.sigma)
            .map(|((m, o), s)| (m - o) / s)
            .collect();
        (r.len() == self.observed.len() && r.iter().all(|x| x.is_finite())).then_some(r)
    }

    /// `chi^2` at `u` (infinite when the model fails).
    pub fn chi2(&self, u: &[f64]) -> f64 {
        self.residuals(u)
            .map(|r| r.iter().map(|x| x * x).sum())
            .unwrap_or(f64::INFINITY)
    }
}

impl<F: Forward> Operator for &Residuals<'_, F> {
    type Param = Vec<f64>;
    type Output = Vec<f64>;

    fn apply(&self, u: &Self::Param) -> Result<Self::Output, ArgminError> {
        Ok(self
            .residuals(u)
            .unwrap_or_else(|| vec![FAILED_RESIDUAL; self.observed.len()]))
    }
}

impl<F: Forward> Jacobian for &Residuals<'_, F> {
    type Param = Vec<f64>;
    /// `J[i][j] = d r_i / d u_j`, by rows.
    type Jacobian = Vec<Vec<f64>>;

    /// Forward differences of step `fd_step` in optimiser coordinates (backward where the step
    /// would cross the upper bound); the columns are evaluated in parallel and assembled in
    /// order.
    fn jacobian(&self, u: &Self::Param) -> Result<Self::Jacobian, ArgminError> {
        let r0 = self
            .residuals(u)
            .ok_or_else(|| argmin::core::ArgminError::PotentialBug {
                text: "Jacobian requested where the model fails".into(),
            })?;
        self.jacobian_from(u, &r0)
    }
}

impl<F: Forward> Residuals<'_, F> {
    /// The Jacobian at `u` whose residuals `r0` are known (one evaluation fewer than
    /// [`Jacobian::jacobian`]).
    pub fn jacobian_from(&self, u: &[f64], r0: &[f64]) -> Result<Vec<Vec<f64>>, ArgminError> {
        let params = self.forward.params();
        let cols: Vec<Option<Vec<f64>>> = (0..u.len())
            .into_par_iter()
            .map(|j| {
                let (_, hi) = params[j].internal_bounds();
                let h = if u[j] + self.fd_step > hi {
                    -self.fd_step
                } else {
                    self.fd_step
                };
                let mut v = u.to_vec();
                v[j] += h;
                self.residuals(&v)
                    .map(|r| r.iter().zip(r0).map(|(a, b)| (a - b) / h).collect())
            })
            .collect();
        let n = r0.len();
        let mut jac = vec![vec![0.0; u.len()]; n];
        for (j, col) in cols.into_iter().enumerate() {
            let col = col.ok_or_else(|| argmin::core::ArgminError::PotentialBug {
                text: format!("model fails next to the current point (parameter {j})"),
            })?;
            for i in 0..n {
                jac[i][j] = col[i];
            }
        }
        Ok(jac)
    }
}

/// Which flow profile the model sees.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FlowUse {
    /// The time mean of each bin's measured `gamma_dot` (and `T`): one flow at all times.
    #[default]
    Mean,
    /// The measured profiles as a function of time, interpolated in `t` and `y`
    /// ([`continuum::FlowHistory`]): a spin-up or a drifting flow is followed.
    Measured,
}

/// What the fit does with the bins flagged as boundary layers (column `boundary`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum BoundaryUse {
    /// Left out of the comparison (the model still spans the whole depth).
    #[default]
    Exclude,
    /// Compared like every other bin.
    Include,
    /// Compared with a free offset of `c` for the flagged bins at the base and one for those
    /// at the surface (constant in time): the coarse-graining's boundary layer as an explicit
    /// measurement model.
    Offsets,
}

/// How the model is compared with the measurement: the flow it sees, the bins it is compared
/// on, and the measurement terms added to its bin averages.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Measurement {
    /// Time-mean or measured (time-dependent) flow.
    pub flow: FlowUse,
    /// Boundary-layer bins.
    pub boundary: BoundaryUse,
    /// A layering term: `a1 <cos(2 pi y / d_large)>_bin + a2 <sin(2 pi y / d_large)>_bin`
    /// (bin averages, phase from the base, constant in time) added to every compared bin.
    pub layering: bool,
    /// Piecewise-constant pieces per interval between measured times for [`FlowUse::Measured`].
    pub pieces: usize,
}

impl Default for Measurement {
    fn default() -> Self {
        Measurement {
            flow: FlowUse::Mean,
            boundary: BoundaryUse::Exclude,
            layering: false,
            pieces: 4,
        }
    }
}

/// The continuum model as a [`Forward`] model of a dataset: one transient solve from the
/// measured initial profile, model values as bin averages at the fitted times.
///
/// The flow profile is the dataset's: bin centres, the shear rate of each bin (its mean over
/// the times, or the measured history with [`FlowUse::Measured`]) and the granular temperature
/// where measured; `k_D = 0.01` unless the model fits it (`diffusion_scale`). Times are counted
/// from the initial profile. The output holds the compared bins ([`ContinuumForward::observe`])
/// with the measurement terms of [`Measurement`] added; their parameters follow the model's.
#[derive(Debug, Clone)]
pub struct ContinuumForward {
    /// The model.
    pub model: continuum::Model,
    /// Mixture, flow and initial profile.
    pub problem: continuum::Problem,
    /// Fitted times minus the initial time (s).
    pub times: Vec<f64>,
    /// Solver settings.
    pub options: continuum::SolverOptions,
    /// Bins compared with the data (all by default), ascending.
    pub observe: Vec<usize>,
    /// The measurement model.
    pub measurement: Measurement,
    params: Vec<ParamInfo>,
    n_model: usize,
    /// Additive measurement terms: one basis vector over the compared bins per extra
    /// parameter.
    basis: Vec<Vec<f64>>,
    /// Told of every evaluation (silent by default).
    pub progress: crate::progress::Progress,
}

/// Bin average of `cos(2 pi y / l)` (or `sin`) over `[a, b]`.
fn wave_average(a: f64, b: f64, l: f64, cos: bool) -> f64 {
    let k = std::f64::consts::TAU / l;
    if cos {
        ((k * b).sin() - (k * a).sin()) / (k * (b - a))
    } else {
        ((k * a).cos() - (k * b).cos()) / (k * (b - a))
    }
}

impl ContinuumForward {
    /// The forward model of `model` on a dataset's profiles (time-mean flow, every bin).
    pub fn new(
        model: continuum::Model,
        dataset: &crate::data::Dataset,
        profiles: &crate::data::Profiles,
        options: continuum::SolverOptions,
    ) -> ContinuumForward {
        let measurement = Measurement {
            boundary: BoundaryUse::Include,
            ..Measurement::default()
        };
        Self::with_measurement(model, dataset, profiles, options, &measurement)
    }

    /// The forward model with a measurement model (flow used, compared bins, terms).
    pub fn with_measurement(
        model: continuum::Model,
        dataset: &crate::data::Dataset,
        profiles: &crate::data::Profiles,
        options: continuum::SolverOptions,
        measurement: &Measurement,
    ) -> ContinuumForward {
        let flow = continuum::FlowProfile {
            height: dataset.height,
            y: profiles.y.clone(),
            gamma_dot: profiles.gamma_dot.clone(),
            temperature: profiles.temperature.clone(),
            diffusivity: profiles.diffusivity(),
            pressure: profiles.pressure(),
        };
        let mixture = continuum::Mixture {
            d_small: dataset.d_small,
            d_large: dataset.d_large,
        };
        let mut problem = continuum::Problem::new(mixture, flow, profiles.c[0].clone());
        let t0 = profiles.times[0];
        if measurement.flow == FlowUse::Measured {
            // The solver needs a positive shear rate: a bin at rest in some window is given
            // 1e-3 of the overall mean (the flux there is then negligible, as measured).
            let gbar = profiles.gamma_dot.iter().sum::<f64>() / profiles.gamma_dot.len() as f64;
            let floor = 1e-3 * gbar.max(1e-12);
            let tfloor = profiles
                .temperature
                .as_ref()
                .map(|t| 1e-3 * t.iter().fold(0.0f64, |a, &b| a.max(b)).max(1e-30));
            problem.flow_history = Some(continuum::FlowHistory {
                times: profiles.times.iter().map(|t| t - t0).collect(),
                gamma_dot: profiles
                    .gamma_dot_t
                    .iter()
                    .map(|r| r.iter().map(|g| g.max(floor)).collect())
                    .collect(),
                temperature: profiles.temperature_t.as_ref().map(|tt| {
                    tt.iter()
                        .map(|r| r.iter().map(|v| v.max(tfloor.unwrap_or(0.0))).collect())
                        .collect()
                }),
                diffusivity: profiles.diffusivity_t(),
                pressure: profiles.pressure_t(),
                pieces: measurement.pieces.max(1),
            });
        }
        let nb = profiles.n_bins();
        let flagged = profiles.boundary_bins();
        let observe: Vec<usize> = match measurement.boundary {
            BoundaryUse::Exclude => (0..nb).filter(|k| !flagged.contains(k)).collect(),
            _ => (0..nb).collect(),
        };
        let mut params: Vec<ParamInfo> = model
            .param_specs()
            .into_iter()
            .map(|s| ParamInfo {
                name: s.name,
                default: s.default,
                lower: s.lower,
                upper: s.upper,
                log_scale: s.log_scale && s.lower > 0.0,
            })
            .collect();
        let n_model = params.len();
        let mut basis = Vec::new();
        let extra = |name: &str| ParamInfo {
            name: name.to_string(),
            default: 0.0,
            lower: -1.0,
            upper: 1.0,
            log_scale: false,
        };
        if measurement.boundary == BoundaryUse::Offsets {
            let half = 0.5 * dataset.height;
            for (name, low) in [("c_base_offset", true), ("c_surface_offset", false)] {
                let v: Vec<f64> = observe
                    .iter()
                    .map(|&k| {
                        let on = flagged.contains(&k) && ((profiles.y[k] < half) == low);
                        if on { 1.0 } else { 0.0 }
                    })
                    .collect();
                if v.iter().any(|&x| x != 0.0) {
                    params.push(extra(name));
                    basis.push(v);
                }
            }
        }
        if measurement.layering {
            let w = dataset.height / nb as f64;
            for (name, cos) in [("layer_cos", true), ("layer_sin", false)] {
                let v: Vec<f64> = observe
                    .iter()
                    .map(|&k| {
                        let a = k as f64 * w;
                        wave_average(a, a + w, dataset.d_large, cos)
                    })
                    .collect();
                // Bins of one large diameter (or a multiple) average the wave out.
                if v.iter().any(|x| x.abs() > 1e-6) {
                    params.push(extra(name));
                    basis.push(v);
                }
            }
        }
        ContinuumForward {
            model,
            problem,
            times: profiles.times[1..].iter().map(|t| t - t0).collect(),
            options,
            observe,
            measurement: *measurement,
            params,
            n_model,
            basis,
            progress: crate::progress::Progress::default(),
        }
    }

    /// Number of measurement-term parameters (after the model's).
    pub fn n_measurement_params(&self) -> usize {
        self.basis.len()
    }
}

impl Forward for ContinuumForward {
    fn params(&self) -> &[ParamInfo] {
        &self.params
    }

    fn evaluate(&self, params: &[f64]) -> Result<ModelOutput, String> {
        self.progress.evaluation();
        let sol = continuum::solve_bins(
            &self.model,
            &params[..self.n_model.min(params.len())],
            &self.problem,
            &self.times,
            &self.options,
        )
        .map_err(|e| e.to_string())?;
        let all = self.observe.len() == self.problem.c_initial.len() && self.basis.is_empty();
        let c = if all {
            sol.c
        } else {
            sol.c
                .iter()
                .map(|row| {
                    self.observe
                        .iter()
                        .enumerate()
                        .map(|(i, &k)| {
                            let mut v = row[k];
                            for (b, &a) in self.basis.iter().zip(&params[self.n_model..]) {
                                v += a * b[i];
                            }
                            v
                        })
                        .collect()
                })
                .collect()
        };
        Ok(ModelOutput {
            c,
            min_c: sol.min_c,
            max_c: sol.max_c,
        })
    }
}
