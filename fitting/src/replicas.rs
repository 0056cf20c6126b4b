//! Replica-aware diagnosis: the same case measured in independent realisations (other seeds,
//! other packings) must lead to the same model.
//!
//! One realisation's automatic diagnosis ([`diagnose_auto`]) accepts a candidate when it
//! improves that realisation's fit by `delta AIC <= -10` (and `p < 0.001`). Its errors are
//! that realisation's statistical precision; they do not contain the scatter between
//! realisations of a model that is not exactly the DEM's physics, so an effect that only
//! absorbs one realisation's particular structure can pass the threshold on one and fail on
//! another. [`diagnose_replicas`] therefore:
//!
//! 1. diagnoses every replica on its own ([`diagnose_auto`], the same options);
//! 2. takes the effects (and measurement artefacts) **selected by all** replicas as the
//!    reproducible model and **flags** those selected by some only, with how many;
//! 3. refits that consensus model on every replica (the consensus measurement: a component of
//!    the measurement model, flow, boundary bins or layering, changes from the start only where
//!    every replica's diagnosis changed it the same way);
//! 4. **joins** the disputed candidates (those selected by some) in a joint round: each is
//!    refitted on top of the consensus in every replica, on the full model and judged by the
//!    same rule; the one accepted by every replica with the lowest summed `delta AIC` joins
//!    the consensus, and the round repeats until none is accepted by all. Greedy paths that
//!    reach the same physics by different members of a family (one replica takes
//!    `measured_diffusion` first, the others `kinetic_diffusion`: two forms of the
//!    diffusivity, each of which makes the other redundant) leave neither in the intersection
//!    of step 2, although every replica would accept either on the consensus; the joint round
//!    puts one back. What some replicas still accept on the final consensus stays **flagged**
//!    (with how many), what none accepts there any more is listed as resolved;
//! 5. compares the fitted parameters across replicas: for every pair the difference over its
//!    standard error `z = (p_a - p_b) / sqrt(se_a^2 + se_b^2)` (the reported standard errors:
//!    correlation-robust, [`crate::robust`]; `|z|` with the model-based ones is kept beside it);
//!    the parameter **agrees** when every pair has `|z| <= 1.96` (the two 95 % intervals are
//!    consistent); a pair with one replica on a bound of the parameter (no interval: its
//!    data push past it) agrees when the other's interval reaches that bound. The spread ratio
//!    `sum_i (p_i - p_w)^2 / se_i^2 / (N - 1)` (`p_w` the inverse-variance mean) says how the
//!    across-replica scatter compares with the stated intervals (about 1 when they are honest).

use crate::data::{Dataset, NoiseGrid, Profiles};
use crate::diagnose::{AutoDiagnosis, DiagnoseOptions, diagnose_auto};
use crate::engine::Starts;
use crate::fit::{Fit, FitError, effect_list, fit_with_starts};
use crate::problem::Measurement;
use continuum::Model;
use serde::Serialize;

/// One parameter of the consensus model across the replicas.
#[derive(Debug, Clone, Serialize)]
pub struct ParamAgreement {
    /// Parameter name.
    pub name: String,
    /// Estimate per replica.
    pub values: Vec<f64>,
    /// Standard error per replica (`None` on a bound or undetermined).
    pub std_errs: Vec<Option<f64>>,
    /// Largest `|z|` over the pairs of replicas with standard errors.
    pub max_abs_z: Option<f64>,
    /// The same with the model-based standard errors (independent errors), for comparison.
    pub max_abs_z_model: Option<f64>,
    /// Every pair consistent at 95 %: `|z| <= 1.96` where both have standard errors; where
    /// one replica ended on a bound of the parameter (its data push past it, so it has no
    /// interval), the other's 95 % interval reaches that bound (both on the same bound
    /// agree); `false` where an error is missing otherwise (undetermined).
    pub agrees: bool,
    /// Pairs judged by the bound rule (one replica on a bound), with whether they agreed.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub bound_pairs: Vec<BoundPair>,
    /// Across-replica scatter over the stated errors (about 1 when they are honest).
    pub spread_ratio: Option<f64>,
}

/// One pair of replicas of which at least one ended on a bound of the parameter.
#[derive(Debug, Clone, Serialize)]
pub struct BoundPair {
    /// The replicas (indices into the datasets).
    pub replicas: [usize; 2],
    /// Whether the pair is consistent (see [`ParamAgreement::agrees`]).
    pub agrees: bool,
}

/// One replica's estimate of a parameter as the agreement needs it.
#[derive(Debug, Clone, Copy)]
pub struct Estimate {
    /// The value (the bound itself where it ended on one).
    pub value: f64,
    /// Reported standard error (`None` on a bound or undetermined).
    pub std_err: Option<f64>,
    /// Model-based standard error.
    pub std_err_model: Option<f64>,
    /// 95 % interval.
    pub ci95: Option<[f64; 2]>,
    /// The bound it ended on.
    pub at_bound: Option<crate::engine::Bound>,
}

impl Estimate {
    /// The estimate of parameter `i` of a fit.
    pub fn of(fit: &Fit, i: usize) -> Estimate {
        let p = &fit.params[i];
        Estimate {
            value: p.value,
            std_err: p.std_err,
            std_err_model: p.std_err_model,
            ci95: p.ci95,
            at_bound: p.at_bound,
        }
    }
}

/// Whether a pair with `a` on a bound is consistent: `b` on the same bound, or `b`'s 95 %
/// interval reaching `a`'s bound; `None` when `b` has neither (undetermined).
fn bound_pair(a: &Estimate, b: &Estimate) -> Option<bool> {
    use crate::engine::Bound;
    let bound = a.at_bound?;
    if let Some(other) = b.at_bound {
        return Some(other == bound && (a.value - b.value).abs() <= 1e-9 * a.value.abs().max(1.0));
    }
    let [lo, hi] = b.ci95?;
    Some(match bound {
        Bound::Lower => lo <= a.value,
        Bound::Upper => hi >= a.value,
    })
}

/// The outcome of [`diagnose_replicas`].
#[derive(Debug, Clone, Serialize)]
pub struct ReplicaDiagnosis {
    /// Dataset names, in order.
    pub datasets: Vec<String>,
    /// Each replica's own automatic diagnosis.
    pub runs: Vec<AutoDiagnosis>,
    /// Effects and artefacts that every replica's diagnosis selected (in the first replica's
    /// order of selection).
    pub selected_by_all: Vec<String>,
    /// Those selected by some replicas only, with the number that did.
    pub selected_by_some: Vec<(String, usize)>,
    /// The candidates the joint round added to the consensus (accepted on top of it by
    /// every replica), in order.
    pub joined: Vec<Joined>,
    /// The disputed candidates that some replicas, not all, still accept on top of the final
    /// consensus, with the number that do: the part of the diagnosis that is not reproducible.
    pub flagged: Vec<(String, usize)>,
    /// The disputed candidates that no replica accepts on top of the final consensus (another
    /// member of their family joined, or the consensus already carries what they absorbed).
    pub resolved: Vec<String>,
    /// The consensus model's effects (the start model, the effects selected by all and those
    /// joined).
    pub consensus_effects: Vec<String>,
    /// The consensus measurement model.
    pub consensus_measurement: Measurement,
    /// The consensus model fitted on every replica.
    pub fits: Vec<Fit>,
    /// Its parameters across the replicas.
    pub agreement: Vec<ParamAgreement>,
    /// Whether no candidate is flagged on the final consensus and every parameter agrees.
    pub reproducible: bool,
}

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
}

impl ReplicaDiagnosis {
    /// The JSON document: everything above except the full per-replica diagnoses, which are
    /// summarised as `runs` (`selected`, `chi2_red`, `rmse`, `verdict`).
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::json!({
            "datasets": self.datasets,
            "runs": self.runs.iter().map(|r| serde_json::json!({
                "selected": selected(r),
                "effects": r.final_fit().effects,
                "chi2_red": r.final_fit().chi2_red,
                "rmse": r.final_fit().rmse,
                "verdict": r.last().verdict.as_str(),
            })).collect::<Vec<_>>(),
            "selected_by_all": self.selected_by_all,
            "selected_by_some": self.selected_by_some,
            "joined": self.joined,
            "flagged": self.flagged,
            "resolved": self.resolved,
            "consensus_effects": self.consensus_effects,
            "consensus_measurement": self.consensus_measurement,
            "fits": self.fits.iter().map(Fit::to_json).collect::<Vec<_>>(),
            "agreement": self.agreement,
            "reproducible": self.reproducible,
        })
    }
}

/// The candidates (effects and artefacts) an automatic diagnosis added, in order.
pub fn selected(run: &AutoDiagnosis) -> Vec<String> {
    run.steps.iter().filter_map(|s| s.added.clone()).collect()
}

/// Splits the selections of several replicas into those made by all (in the order of the
/// first) and those made by some, with their counts (most frequent first, then by name).
pub fn consensus(selections: &[Vec<String>]) -> (Vec<String>, Vec<(String, usize)>) {
    let n = selections.len();
    let mut names: Vec<String> = Vec::new();
    for s in selections {
        for e in s {
            if !names.contains(e) {
                names.push(e.clone());
            }
        }
    }
    let count = |e: &String| selections.iter().filter(|s| s.contains(e)).count();
    let all: Vec<String> = names.iter().filter(|e| count(e) == n).cloned().collect();
    let mut some: Vec<(String, usize)> = names
        .iter()
        .filter(|e| count(e) < n)
        .map(|e| (e.clone(), count(e)))
        .collect();
    some.sort_by(|a, b| b.1.cmp(&a.1).then_with(|| a.0.cmp(&b.0)));
    (all, some)
}

/// `|z|` of replicas `a` and `b`, where both have standard errors.
fn pair_z(values: &[f64], std_errs: &[Option<f64>], a: usize, b: usize) -> Option<f64> {
    match (std_errs[a], std_errs[b]) {
        (Some(sa), Some(sb)) if sa > 0.0 && sb > 0.0 => {
            Some((values[a] - values[b]).abs() / (sa * sa + sb * sb).sqrt())
        }
        _ => None,
    }
}

/// The largest pairwise `|z|` of `values` with standard errors `std_errs`.
fn max_z(values: &[f64], std_errs: &[Option<f64>]) -> Option<f64> {
    let n = values.len();
    (0..n)
        .flat_map(|a| (a + 1..n).filter_map(move |b| pair_z(values, std_errs, a, b)))
        .reduce(f64::max)
}

/// Pairwise agreement of one parameter (see the module docs and [`ParamAgreement::agrees`]).
pub fn agreement(name: &str, est: &[Estimate]) -> ParamAgreement {
    let n = est.len();
    let values: Vec<f64> = est.iter().map(|e| e.value).collect();
    let std_errs: Vec<Option<f64>> = est.iter().map(|e| e.std_err).collect();
    let model_errs: Vec<Option<f64>> = est.iter().map(|e| e.std_err_model).collect();
    let mut all_consistent = n >= 2;
    let mut bound_pairs = Vec::new();
    for a in 0..n {
        for b in a + 1..n {
            let by_bound = if est[a].at_bound.is_some() {
                Some(bound_pair(&est[a], &est[b]))
            } else if est[b].at_bound.is_some() {
                Some(bound_pair(&est[b], &est[a]))
            } else {
                None
            };
            let ok = match by_bound {
                Some(r) => {
                    let ok = r.unwrap_or(false);
                    bound_pairs.push(BoundPair {
                        replicas: [a, b],
                        agrees: ok,
                    });
                    ok
                }
                None => pair_z(&values, &std_errs, a, b).is_some_and(|z| z <= 1.96),
            };
            all_consistent &= ok;
        }
    }
    let known: Vec<(f64, f64)> = values
        .iter()
        .zip(&std_errs)
        .filter_map(|(&v, s)| s.filter(|s| *s > 0.0).map(|s| (v, s)))
        .collect();
    let spread_ratio = if known.len() >= 2 {
        let w: f64 = known.iter().map(|(_, s)| 1.0 / (s * s)).sum();
        let mean = known.iter().map(|(v, s)| v / (s * s)).sum::<f64>() / w;
        Some(
            known
                .iter()
                .map(|(v, s)| ((v - mean) / s).powi(2))
                .sum::<f64>()
                / (known.len() - 1) as f64,
        )
    } else {
        None
    };
    ParamAgreement {
        name: name.to_string(),
        max_abs_z: max_z(&values, &std_errs),
        max_abs_z_model: max_z(&values, &model_errs),
        values,
        std_errs,
        agrees: all_consistent,
        bound_pairs,
        spread_ratio,
    }
}

/// The standardised noise of realisation `i` against the mean of the others,
/// `z = (c_i - mean_j c_j) / sqrt(e_i^2 + sum_j e_j^2 / (N - 1)^2)` at every time and bin
/// (`e` the stated errors): what the values of `i` scatter by, without any misfit of a model.
/// `None` where the realisations are not on one grid (the same times and bins) or there is
/// only one.
pub fn noise_against_others(all: &[Profiles], i: usize) -> Option<NoiseGrid> {
    let me = all.get(i)?;
    let others: Vec<&Profiles> = all
        .iter()
        .enumerate()
        .filter(|&(j, _)| j != i)
        .map(|(_, p)| p)
        .collect();
    let same_grid = |p: &Profiles| p.n_bins() == me.n_bins() && me.same_times(&p.times);
    if others.is_empty() || !others.iter().all(|p| same_grid(p)) {
        return None;
    }
    let m = others.len() as f64;
    let z = (0..me.times.len())
        .map(|t| {
            (0..me.n_bins())
                .map(|b| {
                    let mean = others.iter().map(|p| p.c[t][b]).sum::<f64>() / m;
                    let var_mean =
                        others.iter().map(|p| p.c_err[t][b].powi(2)).sum::<f64>() / (m * m);
                    let sd = (me.c_err[t][b].powi(2) + var_mean).sqrt();
                    if sd > 0.0 && sd.is_finite() {
                        (me.c[t][b] - mean) / sd
                    } else {
                        0.0
                    }
                })
                .collect()
        })
        .collect();
    Some(NoiseGrid {
        times: me.times.clone(),
        z,
    })
}

/// Diagnoses independent realisations of one case together (see the module docs). Needs at
/// least two datasets.
pub fn diagnose_replicas(
    datasets: &[Dataset],
    model: &Model,
    opts: &DiagnoseOptions,
) -> Result<ReplicaDiagnosis, FitError> {
    if datasets.len() < 2 {
        return Err(FitError::Model(format!(
            "a replica diagnosis needs at least 2 datasets, {} given",
            datasets.len()
        )));
    }
    // Each realisation's diagnosis is given the noise of its record against the others
    // (crate::evidence: the scaled evidence then measures the noise's correlation alone).
    let profiles: Vec<Profiles> = datasets
        .iter()
        .map(|d| d.profiles())
        .collect::<Result<_, _>>()?;
    let noise: Vec<Option<std::sync::Arc<NoiseGrid>>> = (0..datasets.len())
        .map(|i| noise_against_others(&profiles, i).map(std::sync::Arc::new))
        .collect();
    let runs: Vec<AutoDiagnosis> = datasets
        .iter()
        .zip(&noise)
        .map(|(d, noise)| {
            let mut o = opts.clone();
            o.fit.noise = noise.clone();
            diagnose_auto(d, model, &o)
        })
        .collect::<Result<_, _>>()?;
    let selections: Vec<Vec<String>> = runs.iter().map(selected).collect();
    let (by_all, by_some) = consensus(&selections);
    // The consensus model: the start model plus the effects selected by all.
    let mut names = effect_list(model);
    for e in &by_all {
        if opts.library.names().contains(e) && !names.contains(e) {
            names.push(e.clone());
        }
    }
    let start = opts.fit.measurement;
    let finals: Vec<Measurement> = runs.iter().map(|r| r.final_fit().measurement).collect();
    let same = |f: &dyn Fn(&Measurement) -> bool| finals.iter().all(f);
    let mut meas = start;
    if let Some(first) = finals.first() {
        if first.flow != start.flow && same(&|m| m.flow == first.flow) {
            meas.flow = first.flow;
        }
        if first.boundary != start.boundary && same(&|m| m.boundary == first.boundary) {
            meas.boundary = first.boundary;
        }
        if first.layering != start.layering && same(&|m| m.layering == first.layering) {
            meas.layering = first.layering;
        }
    }
    let disputed: Vec<String> = by_some.iter().map(|(n, _)| n.clone()).collect();
    let joint = join_disputed(datasets, &profiles, &noise, (names, meas), &disputed, opts)?;
    let (consensus_model, meas, fits) = (joint.model, joint.measurement, joint.fits);
    let agreement: Vec<ParamAgreement> = fits[0]
        .params
        .iter()
        .enumerate()
        .map(|(i, p0)| {
            let est: Vec<Estimate> = fits.iter().map(|f| Estimate::of(f, i)).collect();
            agreement(&p0.name, &est)
        })
        .collect();
    let reproducible = joint.flagged.is_empty() && agreement.iter().all(|a| a.agrees);
    Ok(ReplicaDiagnosis {
        datasets: datasets.iter().map(|d| d.name.clone()).collect(),
        runs,
        selected_by_all: by_all,
        selected_by_some: by_some,
        joined: joint.joined,
        flagged: joint.flagged,
        resolved: joint.resolved,
        consensus_effects: effect_list(&consensus_model),
        consensus_measurement: meas,
        fits,
        agreement,
        reproducible,
    })
}

/// The consensus after the joint round of [`diagnose_replicas`].
struct Joint {
    model: Model,
    measurement: Measurement,
    fits: Vec<Fit>,
    joined: Vec<Joined>,
    flagged: Vec<(String, usize)>,
    resolved: Vec<String>,
}

/// The joint round (step 4 of the module docs): starting from the consensus `names` under
/// `meas`, each replica with its `noise` against the others, adds the disputed candidate every replica accepts (lowest summed `delta AIC`)
/// until none is, and refits the consensus on every replica.
fn join_disputed(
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
                let o = crate::fit::FitOptions {
                    measurement: meas,
                    ..per_replica[i].fit.clone()
                };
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
        let finish = |fits: Vec<Fit>, flagged: Vec<(String, usize)>, resolved: Vec<String>| {
            Ok::<Joint, FitError>(Joint {
                model: model.clone(),
                measurement: meas,
                fits,
                joined: joined.clone(),
                flagged,
                resolved,
            })
        };
        if open.is_empty() {
            return finish(fits, Vec::new(), Vec::new());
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
        let takes = |c: &Option<crate::diagnose::Candidate>| {
            c.as_ref()
                .is_some_and(|c| c.accepted && c.refused.is_none())
        };
        let best = (0..open.len())
            .filter(|&k| per_name[k].iter().all(takes))
            .map(|k| {
                let sum: f64 = per_name[k].iter().flatten().map(|c| c.delta_aic).sum();
                (k, sum)
            })
            .min_by(|a, b| a.1.total_cmp(&b.1));
        let Some((k, _)) = best else {
            let mut flagged: Vec<(String, usize)> = Vec::new();
            let mut resolved = Vec::new();
            for (name, cands) in open.iter().zip(&per_name) {
                match cands.iter().filter(|c| takes(c)).count() {
                    0 => resolved.push(name.clone()),
                    m => flagged.push((name.clone(), m)),
                }
            }
            flagged.sort_by(|a, b| b.1.cmp(&a.1).then_with(|| a.0.cmp(&b.0)));
            return finish(fits, flagged, resolved);
        };
        let cands: Vec<&crate::diagnose::Candidate> = per_name[k].iter().flatten().collect();
        joined.push(Joined {
            name: open[k].clone(),
            artefact: cands[0].artefact,
            delta_aic: cands.iter().map(|c| c.delta_aic).collect(),
            chi2_red: cands.iter().map(|c| c.fit.chi2_red).collect(),
        });
        if cands[0].artefact {
            meas = cands[0].measurement;
            artefacts.push(open[k].clone());
        } else {
            names.push(open[k].clone());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: &[&str]) -> Vec<String> {
        x.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn consensus_keeps_what_all_selected_and_counts_the_rest() {
        let sel = vec![
            v(&["diffusion_scale", "spin_up", "saturation"]),
            v(&["diffusion_scale", "spin_up"]),
            v(&[
                "spin_up",
                "diffusion_scale",
                "mixture_diffusion",
                "saturation",
            ]),
        ];
        let (all, some) = consensus(&sel);
        assert_eq!(all, v(&["diffusion_scale", "spin_up"]));
        assert_eq!(
            some,
            vec![
                ("saturation".to_string(), 2),
                ("mixture_diffusion".to_string(), 1)
            ]
        );
    }

    fn est(value: f64, se: Option<f64>, model: Option<f64>) -> Estimate {
        Estimate {
            value,
            std_err: se,
            std_err_model: model,
            ci95: se.map(|s| [value - 1.96 * s, value + 1.96 * s]),
            at_bound: None,
        }
    }

    fn ests(values: &[f64], se: &[Option<f64>], model: &[Option<f64>]) -> Vec<Estimate> {
        (0..values.len())
            .map(|i| est(values[i], se[i], model[i]))
            .collect()
    }

    #[test]
    fn agreement_is_pairwise_at_95_percent() {
        // 1.0 +- 0.1 and 1.2 +- 0.1: z = 0.2 / 0.141 = 1.41 -> agree.
        let a = agreement(
            "beta",
            &ests(&[1.0, 1.2], &[Some(0.1), Some(0.1)], &[Some(0.05); 2]),
        );
        assert!(a.agrees && (a.max_abs_z.unwrap() - 0.2 / 0.02f64.sqrt()).abs() < 1e-12);
        // A third far off: z = 0.5 / 0.141 = 3.5 -> not.
        let b = agreement("beta", &ests(&[1.0, 1.2, 1.5], &[Some(0.1); 3], &[None; 3]));
        assert!(!b.agrees && b.max_abs_z.unwrap() > 3.0);
        // Spread ratio: values 1.0, 1.2 with errors 0.1: mean 1.1, (1 + 1) / 1 = 2.
        assert!((a.spread_ratio.unwrap() - 2.0).abs() < 1e-12);
        // A missing error (undetermined, not on a bound) cannot agree.
        assert!(!agreement("k_D", &ests(&[1.0, 1.0], &[Some(0.1), None], &[None; 2])).agrees);
        // The model-based errors give their own |z|: 0.2 / sqrt(2 * 0.05^2) = 2.83.
        assert!((a.max_abs_z_model.unwrap() - 0.2 / 0.005f64.sqrt()).abs() < 1e-12);
        assert!(b.max_abs_z_model.is_none());
    }

    #[test]
    fn a_replica_on_a_bound_agrees_when_the_other_interval_reaches_it() {
        use crate::engine::Bound;
        let on_lower = Estimate {
            value: 0.01,
            std_err: None,
            std_err_model: None,
            ci95: None,
            at_bound: Some(Bound::Lower),
        };
        // the other replica's interval reaches down past the bound: consistent
        let wide = Estimate {
            ci95: Some([0.005, 30.0]),
            ..est(4.0, Some(13.5), None)
        };
        let a = agreement("p_0", &[wide, on_lower]);
        assert!(
            a.agrees && a.bound_pairs.len() == 1 && a.bound_pairs[0].agrees,
            "{a:?}"
        );
        // an interval that stays well above it: the data of the two disagree
        let narrow = Estimate {
            ci95: Some([3.0, 5.0]),
            ..est(4.0, Some(0.5), None)
        };
        assert!(!agreement("p_0", &[on_lower, narrow]).agrees);
        // both on the same bound agree; on opposite bounds they do not
        assert!(agreement("p_0", &[on_lower, on_lower]).agrees);
        let on_upper = Estimate {
            value: 1e6,
            at_bound: Some(Bound::Upper),
            ..on_lower
        };
        assert!(!agreement("p_0", &[on_lower, on_upper]).agrees);
    }
}
