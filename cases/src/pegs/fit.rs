//! Fitting walk-model effects to target exit times: measured means (the seed's Table 10) or
//! whole exit-time distributions (DEM runs, or any sample of scaled exit times).
//!
//! The objective is evaluated with common random numbers: every evaluation runs the same
//! trials on the same ChaCha streams, so a change of a parameter changes each trial's
//! outcome continuously (or flips one of its discrete choices) and never re-draws the noise.
//! It is minimised by a bounded Nelder-Mead simplex ([`nelder_mead`]) in box-normalised
//! coordinates, which needs no derivatives (the walk's objective is only piecewise smooth).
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

/// Fits the free effects of `spec` to `targets`. Two starts (the seed's walk, every free
/// effect at its neutral value, and the centre of the parameter box) share
/// `max_evaluations`; each restarts its simplex up to three times from its best point.
pub fn fit_effects(targets: &[Target], spec: &FitSpec) -> Result<EffectFit, PegsError> {
    if targets.is_empty() {
        return Err(PegsError::Empty { what: "effect fit" });
    }
    if spec.free.is_empty() {
        return Err(PegsError::Empty {
            what: "effect fit (no free effect)",
        });
    }
    let bounds: Vec<(f64, f64)> = spec.free.iter().map(|e| e.bounds()).collect();
    let effects_at = |s: &[f64]| {
        spec.free
            .iter()
            .zip(s)
            .zip(&bounds)
            .fold(spec.fixed, |acc, ((&e, &si), &(lo, hi))| {
                acc.with(e, Some(lo + (hi - lo) * si))
            })
    };
    let objective = |s: &[f64]| -> Result<f64, PegsError> {
        Ok(
            compare(targets, spec.reading, effects_at(s), spec.trials, spec.seed)?
                .iter()
                .map(|c| c.objective)
                .sum(),
        )
    };
    let start: Vec<f64> = spec
        .free
        .iter()
        .zip(&bounds)
        .map(|(e, &(lo, hi))| (e.neutral() - lo) / (hi - lo))
        .collect();
    let before = compare(
        targets,
        spec.reading,
        effects_at(&start),
        spec.trials,
        spec.seed,
    )?;
    let start_objective = before.iter().map(|c| c.objective).sum();
    // Two starts, the seed's walk and the centre of the box, each with up to three restarts
    // from its best point (a fresh, smaller simplex: the walk's objective is only piecewise
    // smooth and a collapsed simplex can stall short of the minimum); the better one wins.
    let centre = vec![0.5; start.len()];
    let mut best: Option<Minimum> = None;
    let mut used = 0usize;
    for x0 in [&start, &centre] {
        let budget = spec.max_evaluations.saturating_sub(used) / if best.is_none() { 2 } else { 1 };
        if budget < 2 * (start.len() + 1) {
            break;
        }
        let mut nm = nelder_mead(&objective, x0, 0.25, budget, 1e-9)?;
        for _ in 0..3 {
            let left = budget.saturating_sub(nm.evaluations);
            if left < 2 * (start.len() + 1) {
                break;
            }
            let again = nelder_mead(&objective, &nm.x, 0.1, left, 1e-9)?;
            let improved = again.f < nm.f - 1e-12 * nm.f.abs().max(1e-300);
            nm.evaluations += again.evaluations;
            if !improved {
                break;
            }
            nm.history.extend(again.history);
            nm.x = again.x;
            nm.f = again.f;
        }
        used += nm.evaluations;
        best = match best {
            Some(b) if b.f <= nm.f => Some(Minimum {
                evaluations: b.evaluations + nm.evaluations,
                ..b
            }),
            _ => {
                let mut nm = nm;
                nm.evaluations = used;
                Some(nm)
            }
        };
    }
    let nm = best.ok_or(PegsError::OutOfRange {
        field: "max_evaluations",
        value: spec.max_evaluations as f64,
        allowed: format!("at least {}", 4 * (start.len() + 1)),
    })?;
    let effects = effects_at(&nm.x);
    let after = compare(targets, spec.reading, effects, spec.trials, spec.seed)?;
    Ok(EffectFit {
        parameters: spec
            .free
            .iter()
            .map(|&e| (e, effects.value_or_neutral(e)))
            .collect(),
        effects,
        start_objective,
        objective: nm.f,
        history: nm.history,
        evaluations: nm.evaluations,
        before,
        after,
    })
}

/// Result of [`nelder_mead`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Minimum {
    /// Best point found (in [0, 1]^n).
    pub x: Vec<f64>,
    /// Objective there.
    pub f: f64,
    /// Best objective after each iteration.
    pub history: Vec<f64>,
    /// Objective evaluations used.
    pub evaluations: usize,
}

/// Minimises `f` over the unit box `[0, 1]^n` with the Nelder-Mead simplex (reflection 1,
/// expansion 2, contraction 1/2, shrink 1/2; Lagarias et al., SIAM J. Optim. 9, 1998), every
/// trial point clamped into the box. The initial simplex is `x0` plus a step of `step` along
/// each axis (towards the box interior). Stops after `max_evaluations` evaluations or when
/// the objective values of the simplex differ by less than `ftol` (absolute) and the simplex
/// is smaller than `1e-6`.
pub fn nelder_mead<F>(
    mut f: F,
    x0: &[f64],
    step: f64,
    max_evaluations: usize,
    ftol: f64,
) -> Result<Minimum, PegsError>
where
    F: FnMut(&[f64]) -> Result<f64, PegsError>,
{
    let n = x0.len();
    let clamp = |x: Vec<f64>| -> Vec<f64> { x.into_iter().map(|v| v.clamp(0.0, 1.0)).collect() };
    let mut evaluations = 0usize;
    let mut eval = |x: &[f64], evaluations: &mut usize| -> Result<f64, PegsError> {
        *evaluations += 1;
        let v = f(x)?;
        Ok(if v.is_finite() { v } else { f64::INFINITY })
    };
    let mut simplex: Vec<(Vec<f64>, f64)> = Vec::with_capacity(n + 1);
    let x0 = clamp(x0.to_vec());
    let f0 = eval(&x0, &mut evaluations)?;
    simplex.push((x0.clone(), f0));
    for i in 0..n {
        let mut x = x0.clone();
        x[i] = if x[i] + step <= 1.0 {
            x[i] + step
        } else {
            x[i] - step
        };
        let fx = eval(&x, &mut evaluations)?;
        simplex.push((x, fx));
    }
    let mut history = Vec::new();
    while evaluations < max_evaluations {
        simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
        history.push(simplex[0].1);
        let size = simplex
            .iter()
            .skip(1)
            .map(|(x, _)| {
                x.iter()
                    .zip(&simplex[0].0)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max)
            })
            .fold(0.0, f64::max);
        if (simplex[n].1 - simplex[0].1).abs() < ftol && size < 1e-6 {
            break;
        }
        if size < 1e-9 {
            break;
        }
        let centroid: Vec<f64> = (0..n)
            .map(|j| simplex[..n].iter().map(|(x, _)| x[j]).sum::<f64>() / n as f64)
            .collect();
        let toward = |t: f64| -> Vec<f64> {
            clamp(
                centroid
                    .iter()
                    .zip(&simplex[n].0)
                    .map(|(c, w)| c + t * (c - w))
                    .collect(),
            )
        };
        let xr = toward(1.0);
        let fr = eval(&xr, &mut evaluations)?;
        if fr < simplex[0].1 {
            let xe = toward(2.0);
            let fe = eval(&xe, &mut evaluations)?;
            simplex[n] = if fe < fr { (xe, fe) } else { (xr, fr) };
        } else if fr < simplex[n - 1].1 {
            simplex[n] = (xr, fr);
        } else {
            let (xc, fc) = if fr < simplex[n].1 {
                let xc = toward(0.5);
                let fc = eval(&xc, &mut evaluations)?;
                (xc, fc)
            } else {
                let xc = toward(-0.5);
                let fc = eval(&xc, &mut evaluations)?;
                (xc, fc)
            };
            if fc < simplex[n].1.min(fr) {
                simplex[n] = (xc, fc);
            } else {
                let best = simplex[0].0.clone();
                for item in simplex.iter_mut().skip(1) {
                    let xs: Vec<f64> = best
                        .iter()
                        .zip(&item.0)
                        .map(|(b, x)| b + 0.5 * (x - b))
                        .collect();
                    let fs = eval(&xs, &mut evaluations)?;
                    *item = (xs, fs);
                }
            }
        }
    }
    simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
    history.push(simplex[0].1);
    let (x, f) = simplex.swap_remove(0);
    Ok(Minimum {
        x,
        f,
        history,
        evaluations,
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nelder_mead_finds_a_quadratic_minimum_and_a_bound() {
        let m = nelder_mead(
            |x| Ok((x[0] - 0.3).powi(2) + 10.0 * (x[1] - 0.7).powi(2)),
            &[0.9, 0.1],
            0.25,
            500,
            1e-14,
        )
        .unwrap();
        assert!(
            (m.x[0] - 0.3).abs() < 1e-4 && (m.x[1] - 0.7).abs() < 1e-4,
            "{m:?}"
        );
        assert!(m.history.windows(2).all(|w| w[1] <= w[0]));
        // Minimum outside the box: ends on the bound.
        let m = nelder_mead(|x| Ok((x[0] + 1.0).powi(2)), &[0.5], 0.25, 200, 1e-14).unwrap();
        assert!(m.x[0] < 1e-6, "{m:?}");
    }
}
