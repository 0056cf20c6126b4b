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
//!    the consensus, and where none is accepted by all, the one best supported by the
//!    evidence **pooled** over the replicas ([`Pooled`]: the independent realisations'
//!    likelihoods multiply, so their likelihood ratios and `delta AIC` add, judged by the same
//!    rule). The round repeats until none joins. Greedy paths that reach the same physics by
//!    different members of a family (one replica takes `measured_diffusion` first, the others
//!    `kinetic_diffusion`: two forms of the diffusivity, each of which makes the other
//!    redundant) leave neither in the intersection of step 2, although every replica would
//!    accept either on the consensus; the joint round puts one back. A weak real effect,
//!    which one realisation's threshold detects only sometimes, joins on the pooled
//!    evidence; whether its parameters are then the same in every realisation is step 5's
//!    test. What some replicas still accept on the final consensus without the pooled
//!    evidence's support stays **flagged** (with how many): it lives on one realisation's
//!    particular structure. What none accepts there any more is listed as resolved;
//! 5. compares the fitted parameters across replicas (the reported standard errors:
//!    correlation-robust, [`crate::robust`]; on the logarithm for a log-scaled parameter): per
//!    parameter the homogeneity test of meta-analysis, Cochran's
//!    `Q = sum_i (p_i - p_w)^2 / se_i^2` (`p_w` the inverse-variance mean) against
//!    `chi^2_{N-1}`, and for a replica on a bound of the parameter (no interval: its data push
//!    past it) how far each other replica's estimate lies from that bound. The p-values of all
//!    consensus parameters are adjusted together (Holm) and a parameter **agrees** when its
//!    adjusted p exceeds 5 %: an exactly reproducible case is then called discrepant in at most
//!    5 % of replica sets. Requiring every pair of every parameter to be within its own 95 %
//!    (the reading kept beside it as `pairs_within_95`, with the largest pairwise `|z|`) calls
//!    most reproducible sets discrepant once there are a few replicas and parameters
//!    (`tests/replica_agreement.rs` measures both). `Q / (N - 1)` is the spread ratio (about 1
//!    when the errors are honest).

mod agreement;
mod joint;

use agreement::agreement_of;
pub use agreement::{BoundPair, Estimate, FAMILY_ALPHA, ParamAgreement, adjust_family, agreement};
pub use joint::{Joined, Pooled, Restart};
use joint::{cross_start, join_disputed};

use crate::data::{Dataset, NoiseGrid, Profiles};
use crate::diagnose::{AutoDiagnosis, DiagnoseOptions, diagnose_auto};
use crate::fit::{Fit, FitError, effect_list};
use crate::problem::Measurement;
use continuum::Model;
use serde::Serialize;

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
    /// every replica, or supported by the evidence pooled over them), in order.
    pub joined: Vec<Joined>,
    /// The disputed candidates that some replicas, not all, still accept on top of the final
    /// consensus although the evidence pooled over the replicas does not support them, with
    /// the number that do: what one realisation's particular structure carries, the part of
    /// the diagnosis that is not reproducible.
    pub flagged: Vec<(String, usize)>,
    /// The disputed candidates that no replica accepts on top of the final consensus and the
    /// pooled evidence does not support (another member of their family joined, or the
    /// consensus already carries what they absorbed).
    pub resolved: Vec<String>,
    /// The pooled evidence of the flagged and resolved candidates on the final consensus.
    pub not_joined: Vec<Pooled>,
    /// The consensus model's effects (the start model, the effects selected by all and those
    /// joined).
    pub consensus_effects: Vec<String>,
    /// The consensus measurement model.
    pub consensus_measurement: Measurement,
    /// The consensus model fitted on every replica.
    pub fits: Vec<Fit>,
    /// Consensus fits replaced by a refit from another replica's optimum, which reached a
    /// lower `chi^2` (tried where a parameter disagreed).
    pub restarted: Vec<Restart>,
    /// Its parameters across the replicas.
    pub agreement: Vec<ParamAgreement>,
    /// Whether no candidate is flagged on the final consensus and every parameter agrees
    /// (at the family-wise level, [`FAMILY_ALPHA`]).
    pub reproducible: bool,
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
            "not_joined": self.not_joined,
            "consensus_effects": self.consensus_effects,
            "consensus_measurement": self.consensus_measurement,
            "fits": self.fits.iter().map(Fit::to_json).collect::<Vec<_>>(),
            "restarted": self.restarted,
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
    let (consensus_model, meas, mut fits) = (joint.model, joint.measurement, joint.fits);
    let mut agreement = agreement_of(&fits);
    // A disagreement may be one realisation's fit in another basin of the same model (a
    // parametrisation with a ridge or a second minimum): before it is reported, every
    // realisation is refitted from the others' optima and keeps the lowest chi^2.
    let mut restarted = Vec::new();
    if !agreement.iter().all(|a| a.agrees) {
        restarted = cross_start(
            datasets,
            &profiles,
            &noise,
            &consensus_model,
            meas,
            &mut fits,
            opts,
        )?;
        if !restarted.is_empty() {
            agreement = agreement_of(&fits);
        }
    }
    let reproducible = joint.flagged.is_empty() && agreement.iter().all(|a| a.agrees);
    Ok(ReplicaDiagnosis {
        datasets: datasets.iter().map(|d| d.name.clone()).collect(),
        runs,
        selected_by_all: by_all,
        selected_by_some: by_some,
        joined: joint.joined,
        flagged: joint.flagged,
        resolved: joint.resolved,
        not_joined: joint.left,
        consensus_effects: effect_list(&consensus_model),
        consensus_measurement: meas,
        fits,
        restarted,
        agreement,
        reproducible,
    })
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
}
