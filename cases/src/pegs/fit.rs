//! Fitting walk-model effects to target exit times: measured means (the seed's Table 10) or
//! whole exit-time distributions (DEM runs, or any sample of scaled exit times).
//!
//! The objective is evaluated with common random numbers: every evaluation runs the same
//! trials on the same ChaCha streams, so a change of a parameter changes each trial's
//! outcome continuously (or flips one of its discrete choices) and never re-draws the noise.
//! It is minimised by the fitting engine's derivative-free mode ([`fitting::simplex`]:
//! argmin's Nelder-Mead on MINUIT's box transform, multi-start within one evaluation
//! budget), since the walk's objective is only piecewise smooth and finite differences, and
//! with them the engine's Levenberg-Marquardt, see its steps. The same module gives the
//! curvature errors ([`super::curvature::curvature_errors`]);
//! [`super::compare::bootstrap_intervals`] gives intervals from refits to resampled targets.
//!
//! - [`Target::Mean`]: `((m_walk - m) / sigma)^2`, with `m_walk` the walk's mean exit time.
//! - [`Target::Distribution`]: `n_e (W1 / m)^2`, with `W1` the first Wasserstein distance
//!   between the walk's scaled exit times and the target sample, `m` the target's mean
//!   scaled exit time (a relative distance; the target's variance would not do, it nearly
//!   vanishes when every row is struck) and `n_e = n_walk n_target / (n_walk + n_target)` (targets with more samples
//!   weigh more). The K-S statistic `D` is reported before and after; it is not minimised
//!   itself because the walk's exit times have atoms (restarts from rest give the same time
//!   to many trials), so `D` jumps as the atoms pass the target's points and the simplex
//!   stalls, while `W1` moves continuously.

use super::effects::{Reading, WalkEffect, WalkEffects};
use super::error::PegsError;
use super::geometry::PegGeometry;
use super::stats::{ks_two_sample, mean_std, wasserstein1};
use super::walk::WalkModel;
use fitting::simplex::{self, Objective, SimplexError};
use serde::Serialize;

/// One thing the walk should reproduce.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Target {
    /// A measured mean exit time (s) with its standard deviation (s).
    Mean {
        /// Device and particle.
        geometry: PegGeometry,
        /// Target mean exit time (s).
        mean_exit_time: f64,
        /// Its uncertainty (s), > 0.
        sigma: f64,
    },
    /// A sample of exit times scaled by the unhindered time of eq. 5.1 (as the walk scales
    /// its own, [`WalkModel::unhindered_time`]).
    Distribution {
        /// Device and particle.
        geometry: PegGeometry,
        /// Scaled exit times.
        scaled_exit_times: Vec<f64>,
        /// Release position of the target's trials relative to the first row (m), when it
        /// differs from the walk's reading (the DEM case releases `R_p + R_peg` downstream
        /// of the walk's release); the walk then starts there and scales by its own `t_u`.
        x_release: Option<f64>,
    },
}

impl Target {
    /// The target's geometry.
    pub fn geometry(&self) -> &PegGeometry {
        match self {
            Target::Mean { geometry, .. } | Target::Distribution { geometry, .. } => geometry,
        }
    }
}

/// What to fit and how.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FitSpec {
    /// The effects whose parameters are free, in order.
    pub free: Vec<WalkEffect>,
    /// Effects held at fixed values (not in `free`).
    pub fixed: WalkEffects,
    /// The reading of the seed's text.
    pub reading: Reading,
    /// Walk trials per target and evaluation.
    pub trials: usize,
    /// Seed of the common random numbers.
    pub seed: u64,
    /// Largest number of objective evaluations.
    pub max_evaluations: usize,
}

/// How the walk compares with one target.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TargetComparison {
    /// The walk's mean exit time (s).
    pub walk_mean_exit_time: f64,
    /// The target's mean exit time (s).
    pub target_mean_exit_time: f64,
    /// Relative difference `(walk - target) / target` of the means.
    pub relative_difference: f64,
    /// Two-sample K-S statistic against a [`Target::Distribution`] (None for a mean), on
    /// times rounded to [`super::compare::KS_RESOLUTION`].
    pub ks_statistic: Option<f64>,
    /// Its asymptotic p-value.
    pub ks_p_value: Option<f64>,
    /// First Wasserstein distance of the scaled exit times (None for a mean).
    pub wasserstein: Option<f64>,
    /// This target's term of the objective.
    pub objective: f64,
}

/// Result of [`fit_effects`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EffectFit {
    /// The fitted effects (free ones at their best values, fixed ones as given).
    pub effects: WalkEffects,
    /// The free parameters `(effect, value)` at the optimum.
    pub parameters: Vec<(WalkEffect, f64)>,
    /// Objective at the start (every free effect at its neutral value, the seed's walk).
    pub start_objective: f64,
    /// Objective at the optimum.
    pub objective: f64,
    /// Best objective after each simplex iteration of the winning start, restarts included
    /// (never rises).
    pub history: Vec<f64>,
    /// Objective evaluations used.
    pub evaluations: usize,
    /// Comparison with each target at the start.
    pub before: Vec<TargetComparison>,
    /// Comparison with each target at the optimum.
    pub after: Vec<TargetComparison>,
}

/// Compares the walk with `effects` against every target.
pub fn compare(
    targets: &[Target],
    reading: Reading,
    effects: WalkEffects,
    trials: usize,
    seed: u64,
) -> Result<Vec<TargetComparison>, PegsError> {
    targets
        .iter()
        .map(|target| {
            let mut model = WalkModel::new(*target.geometry(), reading, effects)?;
            if let Target::Distribution {
                x_release: Some(x), ..
            } = target
            {
                model.x_release = *x;
            }
            let out = model.run(trials, seed)?;
            let n = out.len() as f64;
            let walk_mean = out.iter().map(|o| o.exit_time).sum::<f64>() / n;
            match target {
                Target::Mean {
                    mean_exit_time,
                    sigma,
                    ..
                } => {
                    if !(sigma.is_finite() && *sigma > 0.0) {
                        return Err(PegsError::OutOfRange {
                            field: "sigma",
                            value: *sigma,
                            allowed: "(0, inf) s".into(),
                        });
                    }
                    let r = (walk_mean - mean_exit_time) / sigma;
                    Ok(TargetComparison {
                        walk_mean_exit_time: walk_mean,
                        target_mean_exit_time: *mean_exit_time,
                        relative_difference: (walk_mean - mean_exit_time) / mean_exit_time,
                        ks_statistic: None,
                        ks_p_value: None,
                        wasserstein: None,
                        objective: r * r,
                    })
                }
                Target::Distribution {
                    scaled_exit_times, ..
                } => {
                    let tu = model.unhindered_time();
                    let scaled: Vec<f64> = out.iter().map(|o| o.exit_time / tu).collect();
                    let q = |v: &[f64]| super::compare::quantize(v, super::compare::KS_RESOLUTION);
                    let ks = ks_two_sample(&q(&scaled), &q(scaled_exit_times))?;
                    let w1 = wasserstein1(&scaled, scaled_exit_times)?;
                    let nt = scaled_exit_times.len() as f64;
                    let (target_scaled_mean, _) = mean_std(scaled_exit_times);
                    let target_mean = target_scaled_mean * tu;
                    let ne = n * nt / (n + nt);
                    let rel = w1 / target_scaled_mean;
                    Ok(TargetComparison {
                        walk_mean_exit_time: walk_mean,
                        target_mean_exit_time: target_mean,
                        relative_difference: (walk_mean - target_mean) / target_mean,
                        ks_statistic: Some(ks.statistic),
                        ks_p_value: Some(ks.p_value),
                        wasserstein: Some(w1),
                        objective: ne * rel * rel,
                    })
                }
            }
        })
        .collect()
}

/// The walk objective of natural parameters with common random numbers: every evaluation
/// runs the walk on the same `spec.trials` streams of `spec.seed`.
pub struct WalkObjective<'a> {
    targets: &'a [Target],
    spec: &'a FitSpec,
    /// The box of each free parameter (natural units).
    pub(super) bounds: Vec<(f64, f64)>,
    /// Called after each evaluation (see [`fit_effects_reporting`]).
    progress: Option<&'a (dyn Fn() + Sync)>,
}

impl<'a> WalkObjective<'a> {
    /// The objective of `spec` against `targets`.
    pub fn new(targets: &'a [Target], spec: &'a FitSpec) -> Self {
        Self {
            targets,
            spec,
            bounds: spec.free.iter().map(|e| e.bounds()).collect(),
            progress: None,
        }
    }

    /// The effects with the free parameters at `p` (natural units), the fixed ones as given.
    pub fn effects_at(&self, p: &[f64]) -> WalkEffects {
        self.spec
            .free
            .iter()
            .zip(p)
            .fold(self.spec.fixed, |acc, (&e, &pi)| acc.with(e, Some(pi)))
    }
}

impl Objective for WalkObjective<'_> {
    type Error = PegsError;

    fn bounds(&self) -> &[(f64, f64)] {
        &self.bounds
    }

    fn value(&self, p: &[f64]) -> Result<f64, PegsError> {
        let v = compare(
            self.targets,
            self.spec.reading,
            self.effects_at(p),
            self.spec.trials,
            self.spec.seed,
        )?
        .iter()
        .map(|c| c.objective)
        .sum();
        if let Some(report) = self.progress {
            report();
        }
        Ok(v)
    }
}

/// Fits the free effects of `spec` to `targets` with the engine's derivative-free mode
/// ([`fitting::simplex::minimise`]) from the seed's walk (every free effect at its neutral
/// value), within `max_evaluations`: the objective has several basins (a rebound with
/// re-placement near the struck peg, or a slight rebound with lateral diffusion), so the
/// two best points of a screening grid are further starts where the budget allows.
pub fn fit_effects(targets: &[Target], spec: &FitSpec) -> Result<EffectFit, PegsError> {
    fit_effects_reporting(targets, spec, None)
}

/// [`fit_effects`], calling `progress` after each objective evaluation (at most
/// `spec.max_evaluations` of them, plus the two comparisons before and after).
pub fn fit_effects_reporting(
    targets: &[Target],
    spec: &FitSpec,
    progress: Option<&(dyn Fn() + Sync)>,
) -> Result<EffectFit, PegsError> {
    if targets.is_empty() {
        return Err(PegsError::Empty { what: "effect fit" });
    }
    if spec.free.is_empty() {
        return Err(PegsError::Empty {
            what: "effect fit (no free effect)",
        });
    }
    let mut objective = WalkObjective::new(targets, spec);
    objective.progress = progress;
    let neutral: Vec<f64> = spec.free.iter().map(|e| e.neutral()).collect();
    let before = compare(
        targets,
        spec.reading,
        objective.effects_at(&neutral),
        spec.trials,
        spec.seed,
    )?;
    let start_objective = before.iter().map(|c| c.objective).sum();
    let run =
        simplex::minimise(&objective, &neutral, spec.max_evaluations).map_err(|e| match e {
            SimplexError::Objective(e) => e,
            SimplexError::Optimiser(message) => PegsError::Optimiser { message },
            SimplexError::Budget { given, needed } => PegsError::OutOfRange {
                field: "max_evaluations",
                value: given as f64,
                allowed: format!("at least {needed}"),
            },
        })?;
    let effects = objective.effects_at(&run.p);
    let after = compare(targets, spec.reading, effects, spec.trials, spec.seed)?;
    Ok(EffectFit {
        parameters: spec
            .free
            .iter()
            .map(|&e| (e, effects.value_or_neutral(e)))
            .collect(),
        effects,
        start_objective,
        objective: run.f,
        history: run.history,
        evaluations: run.evaluations,
        before,
        after,
    })
}

/// The seed's Table 10 measurements on the Table 9 experiment (mean of 30 trials each):
/// 4.88 mm particles exit after 4.97 s, 6.9 mm particles after 5.76 s. The seed gives no
/// scatter; `relative_sigma` sets `sigma = relative_sigma * mean`.
pub fn table10_experiment(relative_sigma: f64) -> Vec<Target> {
    [(4.88e-3, 4.97), (6.9e-3, 5.76)]
        .into_iter()
        .map(|(d, t)| Target::Mean {
            geometry: PegGeometry::table9_experiment(d),
            mean_exit_time: t,
            sigma: relative_sigma * t,
        })
        .collect()
}

/// The seed's Table 10 random-walk ("Theory") values: 0.96 s (4.88 mm) and 3.84 s (6.9 mm).
pub const TABLE10_THEORY: [(f64, f64); 2] = [(4.88e-3, 0.96), (6.9e-3, 3.84)];
