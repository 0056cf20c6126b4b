//! The walk against the DEM: two-sample K-S statistics of the scaled exit-time
//! distributions, DEM samples as fit targets, and bootstrap intervals of fitted effects.

use super::dem_case::{DemPegCase, DemTrial};
use super::effects::{Reading, WalkEffect, WalkEffects};
use super::error::PegsError;
use super::fit::{EffectFit, FitSpec, Target, fit_effects};
use super::stats::{KsTest, ks_two_sample, wasserstein1};
use super::walk::WalkModel;
use rand::Rng;
use serde::Serialize;

/// Resolution (in units of the unhindered time) to which scaled exit times are rounded
/// before a K-S test of walk against DEM. Both distributions hold an atom at the unhindered
/// time (particles in a free lane); the DEM's sits 3.8e-5 above the walk's (the Hertz
/// overlap with the base), and without rounding `D` would measure that offset (0.52 at
/// d_eff = 0.2, where half the trials are free) instead of the distributions.
pub const KS_RESOLUTION: f64 = 1e-3;

/// Rounds `values` to multiples of `resolution`.
pub fn quantize(values: &[f64], resolution: f64) -> Vec<f64> {
    values
        .iter()
        .map(|v| (v / resolution).round() * resolution)
        .collect()
}

/// The DEM trials that exited, as a fit target (scaled exit times, the DEM's release point).
pub fn dem_target(case: &DemPegCase, trials: &[DemTrial]) -> Result<Target, PegsError> {
    let tu = case.unhindered_time();
    let scaled: Vec<f64> = trials
        .iter()
        .filter_map(|t| t.exit_time)
        .map(|t| t / tu)
        .collect();
    if scaled.is_empty() {
        return Err(PegsError::Empty {
            what: "DEM target (no trial exited)",
        });
    }
    Ok(Target::Distribution {
        geometry: case.config.geometry,
        scaled_exit_times: scaled,
        x_release: Some(case.x_release),
    })
}

/// How the walk's scaled exit times compare with one DEM sample.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WalkDemComparison {
    /// `d_eff` of the device.
    pub d_eff: f64,
    /// Two-sample K-S test, walk against DEM, on times rounded to [`KS_RESOLUTION`].
    pub ks: KsTest,
    /// First Wasserstein distance of the scaled exit times.
    pub wasserstein: f64,
    /// The walk's mean scaled exit time.
    pub walk_mean_scaled_exit_time: f64,
    /// The DEM's mean scaled exit time.
    pub dem_mean_scaled_exit_time: f64,
}

/// Compares the walk (with `effects`, started at the DEM's release point) with a DEM sample.
pub fn walk_against_dem(
    case: &DemPegCase,
    trials: &[DemTrial],
    reading: Reading,
    effects: WalkEffects,
    walk_trials: usize,
    seed: u64,
) -> Result<WalkDemComparison, PegsError> {
    let Target::Distribution {
        scaled_exit_times, ..
    } = dem_target(case, trials)?
    else {
        unreachable!("dem_target returns a distribution")
    };
    let mut walk = WalkModel::new(case.config.geometry, reading, effects)?;
    walk.x_release = case.x_release;
    let tu = walk.unhindered_time();
    let scaled: Vec<f64> = walk
        .run(walk_trials, seed)?
        .iter()
        .map(|o| o.exit_time / tu)
        .collect();
    let n = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    Ok(WalkDemComparison {
        d_eff: case.lattice.d_eff(),
        ks: ks_two_sample(
            &quantize(&scaled, KS_RESOLUTION),
            &quantize(&scaled_exit_times, KS_RESOLUTION),
        )?,
        wasserstein: wasserstein1(&scaled, &scaled_exit_times)?,
        walk_mean_scaled_exit_time: n(&scaled),
        dem_mean_scaled_exit_time: n(&scaled_exit_times),
    })
}

/// A fitted effect parameter with its bootstrap interval.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ParameterInterval {
    /// The effect.
    pub effect: WalkEffect,
    /// Best-fit value on the full targets.
    pub value: f64,
    /// 2.5% quantile of the bootstrap fits.
    pub lower: f64,
    /// 97.5% quantile of the bootstrap fits.
    pub upper: f64,
    /// Standard deviation of the bootstrap fits.
    pub std: f64,
    /// Number of bootstrap resamples (below about 20 the 2.5% and 97.5% quantiles are
    /// interpolated between the two smallest and the two largest refits, and the range is
    /// only indicative).
    pub resamples: usize,
    /// Every refitted value, sorted (shows when the refits split between basins of the
    /// objective, which the quantiles alone hide).
    pub values: Vec<f64>,
}

/// Bootstrap of an effect fit: every [`Target::Distribution`] sample is resampled with
/// replacement (`resamples` times, resample `b` drawn from ChaCha8 stream `b` of `seed`) and
/// refitted with the same common random numbers; the intervals are the 2.5% and 97.5%
/// quantiles (linear interpolation) of the refitted values. Mean targets are kept as they
/// are. The interval covers the sampling error of the targets, not that of the walk.
pub fn bootstrap_intervals(
    targets: &[Target],
    spec: &FitSpec,
    fit: &EffectFit,
    resamples: usize,
    seed: u64,
) -> Result<Vec<ParameterInterval>, PegsError> {
    if resamples < 2 {
        return Err(PegsError::OutOfRange {
            field: "bootstrap",
            value: resamples as f64,
            allowed: "at least 2".into(),
        });
    }
    let mut values: Vec<Vec<f64>> = vec![Vec::with_capacity(resamples); spec.free.len()];
    for b in 0..resamples {
        let mut rng = WalkModel::trial_rng(seed, b as u64);
        let resampled: Vec<Target> = targets
            .iter()
            .map(|t| match t {
                Target::Distribution {
                    geometry,
                    scaled_exit_times,
                    x_release,
                } => {
                    let n = scaled_exit_times.len();
                    Target::Distribution {
                        geometry: *geometry,
                        scaled_exit_times: (0..n)
                            .map(|_| scaled_exit_times[rng.random_range(0..n)])
                            .collect(),
                        x_release: *x_release,
                    }
                }
                other => other.clone(),
            })
            .collect();
        let refit = fit_effects(&resampled, spec)?;
        for (slot, (_, v)) in values.iter_mut().zip(&refit.parameters) {
            slot.push(*v);
        }
    }
    Ok(spec
        .free
        .iter()
        .zip(values)
        .zip(&fit.parameters)
        .map(|((&effect, mut v), &(_, value))| {
            v.sort_by(f64::total_cmp);
            let q = |p: f64| {
                let h = p * (v.len() - 1) as f64;
                let (i, f) = (h.floor() as usize, h - h.floor());
                if i + 1 < v.len() {
                    v[i] + f * (v[i + 1] - v[i])
                } else {
                    v[i]
                }
            };
            let m = v.iter().sum::<f64>() / v.len() as f64;
            let sd = (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64).sqrt();
            ParameterInterval {
                effect,
                value,
                lower: q(0.025),
                upper: q(0.975),
                std: sd,
                resamples,
                values: v,
            }
        })
        .collect())
}
