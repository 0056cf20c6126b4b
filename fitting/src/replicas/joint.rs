//! The joint round of [`crate::replicas`] (step 4 of its module docs): the disputed
//! candidates refitted on the consensus in every replica, joined when every replica accepts
//! them or the pooled evidence supports them; and the refits from the other replicas'
//! optima where a parameter disagrees.

use crate::data::{Dataset, NoiseGrid, Profiles};
use crate::diagnose::DiagnoseOptions;
use crate::engine::Starts;
use crate::fit::{Fit, FitError, fit_with_starts};
use crate::problem::Measurement;
use continuum::Model;
use serde::Serialize;

/// A candidate the joint round added to the consensus.
#[derive(Debug, Clone, Serialize)]
pub struct Joined {
    /// Its name (an effect of the library or a measurement artefact).
    pub name: String,
    /// Whether it is a measurement artefact.
    pub artefact: bool,
    /// Its `delta AIC` on top of the consensus in each replica, by the options' rule.
    pub delta_aic: Vec<f64>,
    /// The refit's `chi2_red` in each replica.
    pub chi2_red: Vec<f64>,
    /// Its evidence pooled over the replicas (`accepted_by` of them accept it on their own).
    pub pooled: Pooled,
}

/// The evidence for a candidate on top of the consensus pooled over the independent
/// replicas: their log-likelihoods add, so the likelihood ratio is the sum of theirs (each by
/// the options' evidence rule, scaled where the rule scales it) on the sum of the parameters
/// added, and `delta AIC` is the sum of theirs. It is judged by the same rule as one
/// realisation (`delta AIC <= -10`, `p < 0.001` by default), which keeps its false-positive
/// rate for an absent effect at that of one realisation, and it must also hold without the
/// replica whose evidence is strongest: support that rests on one realisation alone is that
/// realisation's particular structure, not the case's physics (with two replicas this is
/// the same as both accepting it).
#[derive(Debug, Clone, Serialize)]
pub struct Pooled {
    /// The candidate.
    pub name: String,
    /// The number of replicas that accept it on their own.
    pub accepted_by: usize,
    /// Its `delta AIC` in each replica, by the options' rule.
    pub delta_aic_each: Vec<f64>,
    /// The summed `delta AIC`.
    pub delta_aic: f64,
    /// The pooled likelihood ratio.
    pub lr: f64,
    /// The parameters added over all replicas.
    pub df: usize,
    /// Upper tail of `lr` under `chi^2_df` (`None` with `df = 0`).
    pub p_value: Option<f64>,
    /// The summed `delta AIC` without the replica of the lowest (strongest) one.
    pub delta_aic_without_strongest: f64,
    /// Its p-value (`None` with no parameter left).
    pub p_value_without_strongest: Option<f64>,
    /// Whether the pooled evidence, and that without the strongest replica, meet the
    /// acceptance rule (and no replica refuses the candidate as not identified).
    pub supported: bool,
}

/// `(delta AIC, LR, df, p)` of candidates pooled.
fn pool(cands: &[&crate::diagnose::Candidate]) -> (f64, f64, usize, Option<f64>) {
    let delta_aic = cands.iter().map(|c| c.delta_aic).sum();
    let lr: f64 = cands
        .iter()
        .map(|c| {
            if c.scaled {
                c.evidence.lr_scaled
            } else {
                c.evidence.lr
            }
        })
        .sum();
    let df: usize = cands.iter().map(|c| c.df).sum();
    let p_value = (df > 0).then(|| crate::stats::chi2_sf(lr, df as f64));
    (delta_aic, lr, df, p_value)
}

impl Pooled {
    fn of(name: &str, cands: &[&crate::diagnose::Candidate], opts: &DiagnoseOptions) -> Pooled {
        let (delta_aic, lr, df, p_value) = pool(cands);
        let strongest =
            (0..cands.len()).min_by(|&a, &b| cands[a].delta_aic.total_cmp(&cands[b].delta_aic));
        let rest: Vec<&crate::diagnose::Candidate> = (0..cands.len())
            .filter(|&i| Some(i) != strongest)
            .map(|i| cands[i])
            .collect();
        let (without, _, _, p_without) = pool(&rest);
        let refused = cands.iter().any(|c| c.refused.is_some());
        Pooled {
            name: name.to_string(),
            accepted_by: cands
                .iter()
                .filter(|c| c.accepted && c.refused.is_none())
                .count(),
            delta_aic_each: cands.iter().map(|c| c.delta_aic).collect(),
            delta_aic,
            lr,
            df,
            p_value,
            delta_aic_without_strongest: without,
            p_value_without_strongest: p_without,
            supported: !refused
                && !rest.is_empty()
                && opts.accepts(delta_aic, p_value)
                && opts.accepts(without, p_without),
        }
    }
}

/// A consensus fit replaced by a refit from another replica's optimum.
#[derive(Debug, Clone, Serialize)]
pub struct Restart {
    /// The replica refitted.
    pub replica: usize,
    /// The replica whose optimum it started from.
    pub from: usize,
    /// `chi^2` before and after.
    pub chi2: [f64; 2],
}

/// The options of a consensus fit of one replica: the diagnosis's fit options with that
/// replica's noise against the others and the consensus measurement model.
fn consensus_fit_options(
    opts: &DiagnoseOptions,
    noise: &Option<std::sync::Arc<NoiseGrid>>,
    meas: Measurement,
) -> crate::fit::FitOptions {
    crate::fit::FitOptions {
        measurement: meas,
        noise: noise.clone(),
        ..opts.fit.clone()
    }
}

/// Refits every replica's consensus model from each other replica's optimum (the values of
/// the fits as they stood before this step) and keeps a refit whose `chi^2` is lower by more
/// than `1e-6` relative; returns the replacements, in replica order.
pub(super) fn cross_start(
    datasets: &[Dataset],
    profiles: &[Profiles],
    noise: &[Option<std::sync::Arc<NoiseGrid>>],
    model: &Model,
    meas: Measurement,
    fits: &mut [Fit],
    opts: &DiagnoseOptions,
) -> Result<Vec<Restart>, FitError> {
    let optima: Vec<Vec<f64>> = fits
        .iter()
        .map(|f| f.params.iter().map(|p| p.value).collect())
        .collect();
    let mut restarted = Vec::new();
    for i in 0..fits.len() {
        let o = consensus_fit_options(opts, &noise[i], meas);
        let before = fits[i].chi2;
        let mut best: Option<(usize, Fit)> = None;
        for (j, start) in optima.iter().enumerate().filter(|&(j, _)| j != i) {
            let starts = Starts {
                informed: vec![start.clone()],
                screen_only: Some(Vec::new()),
            };
            let f = fit_with_starts(&datasets[i], &profiles[i], model, &starts, &o)?;
            let bar = best.as_ref().map_or(before, |(_, b)| b.chi2);
            if f.chi2 < bar - 1e-6 * bar.abs() {
                best = Some((j, f));
            }
        }
        if let Some((j, f)) = best {
            restarted.push(Restart {
                replica: i,
                from: j,
                chi2: [before, f.chi2],
            });
            fits[i] = f;
        }
    }
    Ok(restarted)
}

/// The consensus after the joint round of [`diagnose_replicas`].
pub(super) struct Joint {
    pub(super) model: Model,
    pub(super) measurement: Measurement,
    pub(super) fits: Vec<Fit>,
    pub(super) joined: Vec<Joined>,
    pub(super) flagged: Vec<(String, usize)>,
    pub(super) resolved: Vec<String>,
    pub(super) left: Vec<Pooled>,
}

/// The joint round (step 4 of the module docs): starting from the consensus `names` under
/// `meas`, each replica with its `noise` against the others, adds the disputed candidate every replica accepts (lowest summed `delta AIC`)
/// until none is, and refits the consensus on every replica.
pub(super) fn join_disputed(
    datasets: &[Dataset],
    profiles: &[Profiles],
    noise: &[Option<std::sync::Arc<NoiseGrid>>],
    (mut names, mut meas): (Vec<String>, Measurement),
    disputed: &[String],
    opts: &DiagnoseOptions,
) -> Result<Joint, FitError> {
    let n = datasets.len();
    // Each replica's options: its own noise, every candidate refitted on the full model.
    let per_replica: Vec<DiagnoseOptions> = noise
        .iter()
        .map(|noise| {
            let mut o = opts.clone();
            o.fit.noise = noise.clone();
            o.refine_all = true;
            o
        })
        .collect();
    let mut joined = Vec::new();
    // The artefacts joined (the measurement carries them; the model takes the effects).
    let mut artefacts: Vec<String> = Vec::new();
    loop {
        let model = opts.library.model(&names)?;
        let fits: Vec<Fit> = (0..n)
            .map(|i| {
                let o = consensus_fit_options(opts, &noise[i], meas);
                fit_with_starts(&datasets[i], &profiles[i], &model, &Starts::default(), &o)
            })
            .collect::<Result<_, _>>()?;
        // The disputed candidates not yet in the consensus (artefacts already on are not
        // tried again by the diagnosis).
        let open: Vec<String> = disputed
            .iter()
            .filter(|d| !names.contains(d) && !artefacts.contains(d))
            .cloned()
            .collect();
        let finish = |fits: Vec<Fit>,
                      flagged: Vec<(String, usize)>,
                      resolved: Vec<String>,
                      left: Vec<Pooled>| {
            Ok::<Joint, FitError>(Joint {
                model: model.clone(),
                measurement: meas,
                fits,
                joined: joined.clone(),
                flagged,
                resolved,
                left,
            })
        };
        if open.is_empty() {
            return finish(fits, Vec::new(), Vec::new(), Vec::new());
        }
        // Every open candidate on top of the consensus, in every replica.
        let mut per_name: Vec<Vec<Option<crate::diagnose::Candidate>>> =
            vec![vec![None; n]; open.len()];
        for i in 0..n {
            let o = DiagnoseOptions {
                library: opts.library.only(&open),
                ..per_replica[i].clone()
            };
            let d = crate::diagnose::diagnose_fitted(
                &datasets[i],
                &profiles[i],
                &model,
                fits[i].clone(),
                &o,
            )?;
            for c in d.candidates {
                if let Some(k) = open.iter().position(|e| *e == c.effect) {
                    per_name[k][i] = Some(c);
                }
            }
        }
        // Each open candidate's evidence pooled over the replicas (where every replica
        // could refit it).
        let pooled: Vec<Option<Pooled>> = (0..open.len())
            .map(|k| {
                let cands: Option<Vec<&crate::diagnose::Candidate>> =
                    per_name[k].iter().map(Option::as_ref).collect();
                cands.map(|c| Pooled::of(&open[k], &c, opts))
            })
            .collect();
        // The candidate every replica accepts with the lowest summed delta AIC; where none
        // is accepted by all, the one the pooled evidence supports best.
        let by_sum = |ks: Vec<usize>| {
            ks.into_iter()
                .filter_map(|k| pooled[k].as_ref().map(|p| (k, p.delta_aic)))
                .min_by(|a, b| a.1.total_cmp(&b.1))
        };
        let unanimous = (0..open.len())
            .filter(|&k| pooled[k].as_ref().is_some_and(|p| p.accepted_by == n))
            .collect();
        let supported = (0..open.len())
            .filter(|&k| pooled[k].as_ref().is_some_and(|p| p.supported))
            .collect();
        let best = by_sum(unanimous).or_else(|| by_sum(supported));
        let Some((k, _)) = best else {
            let mut flagged: Vec<(String, usize)> = Vec::new();
            let mut resolved = Vec::new();
            let mut left = Vec::new();
            for (name, p) in open.iter().zip(pooled) {
                let takers = p.as_ref().map_or(0, |p| p.accepted_by);
                match takers {
                    0 => resolved.push(name.clone()),
                    m => flagged.push((name.clone(), m)),
                }
                left.extend(p);
            }
            flagged.sort_by(|a, b| b.1.cmp(&a.1).then_with(|| a.0.cmp(&b.0)));
            return finish(fits, flagged, resolved, left);
        };
        let cands: Vec<&crate::diagnose::Candidate> = per_name[k].iter().flatten().collect();
        joined.push(Joined {
            name: open[k].clone(),
            artefact: cands[0].artefact,
            delta_aic: cands.iter().map(|c| c.delta_aic).collect(),
            chi2_red: cands.iter().map(|c| c.fit.chi2_red).collect(),
            pooled: pooled[k].clone().expect("chosen among the pooled"),
        });
        if cands[0].artefact {
            meas = cands[0].measurement;
            artefacts.push(open[k].clone());
        } else {
            names.push(open[k].clone());
        }
    }
}
