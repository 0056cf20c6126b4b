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

use crate::data::{Dataset, NoiseGrid, Profiles};
use crate::diagnose::{AutoDiagnosis, DiagnoseOptions, diagnose_auto};
use crate::engine::Starts;
use crate::fit::{Fit, FitError, effect_list, fit_with_starts};
use crate::problem::Measurement;
use continuum::Model;
use serde::Serialize;

/// The family-wise level of the agreement: the consensus parameters are judged together, so
/// that an exactly reproducible case is called "not reproducible" in at most 5 % of the
/// replica sets, however many parameters the model has.
pub const FAMILY_ALPHA: f64 = 0.05;

/// One parameter of the consensus model across the replicas.
#[derive(Debug, Clone, Serialize)]
pub struct ParamAgreement {
    /// Parameter name.
    pub name: String,
    /// Estimate per replica.
    pub values: Vec<f64>,
    /// Standard error per replica (`None` on a bound or undetermined).
    pub std_errs: Vec<Option<f64>>,
    /// Whether the comparison is made on the logarithm (a log-scaled parameter: its
    /// intervals are symmetric there).
    pub log_scale: bool,
    /// Largest `|z|` over the pairs of replicas with standard errors (on the log for a
    /// log-scaled parameter).
    pub max_abs_z: Option<f64>,
    /// The same with the model-based standard errors (independent errors), for comparison.
    pub max_abs_z_model: Option<f64>,
    /// Homogeneity p-value of this parameter across the replicas: Cochran's `Q` of the
    /// replicas with standard errors against `chi^2_{N-1}`, and for every pair with a replica
    /// on a bound the two-sided p of the other's estimate against that bound (both on the
    /// same bound: 1, on opposite bounds: 0), the smallest of these times their number
    /// (Bonferroni within the parameter). `None` where an error is missing otherwise
    /// (undetermined).
    pub p_value: Option<f64>,
    /// `p_value` adjusted over all the consensus parameters (Holm): the parameter agrees
    /// when it exceeds [`FAMILY_ALPHA`].
    pub p_adjusted: Option<f64>,
    /// The verdict: consistent across the replicas at the family-wise 5 % level
    /// (`p_adjusted > 0.05`); `false` where an error is missing (undetermined).
    pub agrees: bool,
    /// The stricter reading, kept for comparison: every pair on its own within 95 %
    /// (`|z| <= 1.96`, or the other's 95 % interval reaching a replica's bound). Its rate
    /// of false disagreement grows with the number of pairs and parameters (docs/fitting.md).
    pub pairs_within_95: bool,
    /// Pairs judged by the bound rule (one replica on a bound), with whether they agreed at
    /// 95 % on their own.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub bound_pairs: Vec<BoundPair>,
    /// Across-replica scatter over the stated errors, `Q / (N - 1)` (about 1 when they are
    /// honest).
    pub spread_ratio: Option<f64>,
}

/// One pair of replicas of which at least one ended on a bound of the parameter.
#[derive(Debug, Clone, Serialize)]
pub struct BoundPair {
    /// The replicas (indices into the datasets).
    pub replicas: [usize; 2],
    /// Whether the pair is consistent at 95 % on its own.
    pub agrees: bool,
    /// Its two-sided p-value (see [`ParamAgreement::p_value`]).
    pub p_value: Option<f64>,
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
    /// The bound it ended on.
    pub at_bound: Option<crate::engine::Bound>,
    /// Whether the parameter is fitted on its logarithm.
    pub log_scale: bool,
}

impl Estimate {
    /// The estimate of parameter `i` of a fit.
    pub fn of(fit: &Fit, i: usize) -> Estimate {
        let p = &fit.params[i];
        Estimate {
            value: p.value,
            std_err: p.std_err,
            std_err_model: p.std_err_model,
            at_bound: p.at_bound,
            log_scale: p.log_scale,
        }
    }

    /// The value and a standard error on the scale of the comparison (the log for a
    /// log-scaled parameter, where `se / value` is the standard error of `ln value`).
    fn scaled(&self, se: Option<f64>) -> (f64, Option<f64>) {
        let se = se.filter(|s| *s > 0.0 && s.is_finite());
        if self.log_scale && self.value > 0.0 {
            (self.value.ln(), se.map(|s| s / self.value))
        } else {
            (self.value, se)
        }
    }

    fn bound_value(&self) -> f64 {
        self.scaled(None).0
    }
}

/// The two-sided p-value of a pair with `a` on a bound: `b` on the same bound (1) or on the
/// other (0), else how far `b`'s estimate lies from `a`'s bound, on the side the bound
/// allows, in its standard errors (`2 P(Z > s)`); `None` when `b` has no error (undetermined).
fn bound_pair_p(a: &Estimate, b: &Estimate) -> Option<f64> {
    use crate::engine::Bound;
    let bound = a.at_bound?;
    if let Some(other) = b.at_bound {
        let same = other == bound && (a.value - b.value).abs() <= 1e-9 * a.value.abs().max(1.0);
        return Some(if same { 1.0 } else { 0.0 });
    }
    let (x, se) = b.scaled(b.std_err);
    let s = match bound {
        Bound::Lower => (x - a.bound_value()) / se?,
        Bound::Upper => (a.bound_value() - x) / se?,
    };
    Some((2.0 * (1.0 - crate::stats::normal_cdf(s))).min(1.0))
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
        let meets = |d: f64, p: Option<f64>| {
            d <= opts.accept_delta_aic && p.is_none_or(|p| p < opts.accept_p)
        };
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
                && meets(delta_aic, p_value)
                && meets(without, p_without),
        }
    }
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

/// `|z|` of replicas `a` and `b` on the scale of the comparison, where both have errors.
fn pair_z(v: &[(f64, Option<f64>)], a: usize, b: usize) -> Option<f64> {
    match (v[a].1, v[b].1) {
        (Some(sa), Some(sb)) => Some((v[a].0 - v[b].0).abs() / (sa * sa + sb * sb).sqrt()),
        _ => None,
    }
}

/// The largest pairwise `|z|`.
fn max_z(v: &[(f64, Option<f64>)]) -> Option<f64> {
    let n = v.len();
    (0..n)
        .flat_map(|a| (a + 1..n).filter_map(move |b| pair_z(v, a, b)))
        .reduce(f64::max)
}

/// Cochran's `Q = sum_i (x_i - x_w)^2 / se_i^2` of the values with errors (`x_w` their
/// inverse-variance mean) and the number of them; `None` with fewer than two.
fn cochran_q(v: &[(f64, Option<f64>)]) -> Option<(f64, usize)> {
    let known: Vec<(f64, f64)> = v.iter().filter_map(|&(x, s)| s.map(|s| (x, s))).collect();
    if known.len() < 2 {
        return None;
    }
    let w: f64 = known.iter().map(|(_, s)| 1.0 / (s * s)).sum();
    let mean = known.iter().map(|(x, s)| x / (s * s)).sum::<f64>() / w;
    let q = known.iter().map(|(x, s)| ((x - mean) / s).powi(2)).sum();
    Some((q, known.len()))
}

/// The agreement of one parameter across the replicas, before the adjustment over the
/// parameters ([`adjust_family`] sets `p_adjusted` and `agrees`). See
/// [`ParamAgreement::p_value`] for the test.
pub fn agreement(name: &str, est: &[Estimate]) -> ParamAgreement {
    let n = est.len();
    let reported: Vec<(f64, Option<f64>)> = est.iter().map(|e| e.scaled(e.std_err)).collect();
    let model: Vec<(f64, Option<f64>)> = est.iter().map(|e| e.scaled(e.std_err_model)).collect();
    // The replicas on no bound enter Q; each pair with one on a bound is its own test.
    let free: Vec<(f64, Option<f64>)> = est
        .iter()
        .zip(&reported)
        .filter(|(e, _)| e.at_bound.is_none())
        .map(|(_, v)| *v)
        .collect();
    let undetermined = free.iter().any(|(_, s)| s.is_none());
    let mut pairs_within_95 = n >= 2 && !undetermined;
    let mut tests: Vec<Option<f64>> = Vec::new();
    let mut bound_pairs = Vec::new();
    for a in 0..n {
        for b in a + 1..n {
            let p = if est[a].at_bound.is_some() {
                bound_pair_p(&est[a], &est[b])
            } else if est[b].at_bound.is_some() {
                bound_pair_p(&est[b], &est[a])
            } else {
                let within = pair_z(&reported, a, b).is_some_and(|z| z <= 1.96);
                pairs_within_95 &= within;
                continue;
            };
            let ok = p.is_some_and(|p| p >= 0.05);
            pairs_within_95 &= ok;
            bound_pairs.push(BoundPair {
                replicas: [a, b],
                agrees: ok,
                p_value: p,
            });
            tests.push(p);
        }
    }
    let q = if undetermined { None } else { cochran_q(&free) };
    if let Some((q, k)) = q {
        tests.push(Some(crate::stats::chi2_sf(q, (k - 1) as f64)));
    }
    let p_value = if undetermined || tests.is_empty() || tests.iter().any(Option::is_none) {
        None
    } else {
        let k = tests.len() as f64;
        let min = tests.iter().flatten().fold(1.0f64, |m, &p| m.min(p));
        Some((k * min).min(1.0))
    };
    ParamAgreement {
        name: name.to_string(),
        max_abs_z: max_z(&reported),
        max_abs_z_model: max_z(&model),
        values: est.iter().map(|e| e.value).collect(),
        std_errs: est.iter().map(|e| e.std_err).collect(),
        log_scale: est.first().is_some_and(|e| e.log_scale),
        p_adjusted: p_value,
        agrees: p_value.is_some_and(|p| p > FAMILY_ALPHA),
        p_value,
        pairs_within_95,
        bound_pairs,
        spread_ratio: q.map(|(q, k)| q / (k - 1) as f64),
    }
}

/// Holm's adjustment of the parameters' homogeneity p-values over the family (every
/// consensus parameter): the `r`-th smallest becomes `max_{s <= r} (m - s) p_(s)` (capped at
/// 1), which keeps the chance of calling any parameter of a reproducible case discrepant at
/// [`FAMILY_ALPHA`] under any dependence between them. A parameter without a p-value
/// (undetermined) counts in `m` and never agrees.
pub fn adjust_family(params: &mut [ParamAgreement]) {
    let m = params.len();
    let mut order: Vec<usize> = (0..m).filter(|&i| params[i].p_value.is_some()).collect();
    order.sort_by(|&a, &b| {
        params[a]
            .p_value
            .unwrap()
            .total_cmp(&params[b].p_value.unwrap())
    });
    let mut running = 0.0f64;
    for (r, &i) in order.iter().enumerate() {
        let p = params[i].p_value.unwrap();
        running = running.max(((m - r) as f64 * p).min(1.0));
        params[i].p_adjusted = Some(running);
        params[i].agrees = running > FAMILY_ALPHA;
    }
    for p in params.iter_mut().filter(|p| p.p_value.is_none()) {
        p.p_adjusted = None;
        p.agrees = false;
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

/// The agreement of every consensus parameter across `fits`, adjusted over the family.
fn agreement_of(fits: &[Fit]) -> Vec<ParamAgreement> {
    let mut a: Vec<ParamAgreement> = fits[0]
        .params
        .iter()
        .enumerate()
        .map(|(i, p0)| {
            let est: Vec<Estimate> = fits.iter().map(|f| Estimate::of(f, i)).collect();
            agreement(&p0.name, &est)
        })
        .collect();
    adjust_family(&mut a);
    a
}

/// Refits every replica's consensus model from each other replica's optimum (the values of
/// the fits as they stood before this step) and keeps a refit whose `chi^2` is lower by more
/// than `1e-6` relative; returns the replacements, in replica order.
fn cross_start(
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
        let o = crate::fit::FitOptions {
            measurement: meas,
            noise: noise[i].clone(),
            ..opts.fit.clone()
        };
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
struct Joint {
    model: Model,
    measurement: Measurement,
    fits: Vec<Fit>,
    joined: Vec<Joined>,
    flagged: Vec<(String, usize)>,
    resolved: Vec<String>,
    left: Vec<Pooled>,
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
            at_bound: None,
            log_scale: false,
        }
    }

    fn ests(values: &[f64], se: &[Option<f64>], model: &[Option<f64>]) -> Vec<Estimate> {
        (0..values.len())
            .map(|i| est(values[i], se[i], model[i]))
            .collect()
    }

    #[test]
    fn agreement_is_cochrans_q_with_the_pairwise_reading_beside_it() {
        // 1.0 +- 0.1 and 1.2 +- 0.1: z = 0.2 / 0.141 = 1.41, Q = z^2 = 2 on 1 dof, p = 0.157.
        let a = agreement(
            "beta",
            &ests(&[1.0, 1.2], &[Some(0.1), Some(0.1)], &[Some(0.05); 2]),
        );
        assert!(a.agrees && a.pairs_within_95);
        assert!((a.max_abs_z.unwrap() - 0.2 / 0.02f64.sqrt()).abs() < 1e-12);
        assert!((a.p_value.unwrap() - 0.157_299_207).abs() < 1e-6, "{a:?}");
        // Spread ratio: values 1.0, 1.2 with errors 0.1: mean 1.1, (1 + 1) / 1 = 2.
        assert!((a.spread_ratio.unwrap() - 2.0).abs() < 1e-12);
        // A third far off: Q = 12.67 on 2 dof, p = 0.0018.
        let b = agreement("beta", &ests(&[1.0, 1.2, 1.5], &[Some(0.1); 3], &[None; 3]));
        assert!(!b.agrees && !b.pairs_within_95 && b.max_abs_z.unwrap() > 3.0);
        assert!((b.p_value.unwrap() - (-12.666_666_7f64 / 2.0).exp()).abs() < 1e-6);
        // Four values whose largest pair is at |z| 2.12 but whose scatter is what four
        // honest estimates give (Q = 5.0 on 3 dof, p = 0.17): the pairwise reading says no,
        // the test of the four together yes.
        let c = agreement(
            "alpha",
            &ests(&[0.0, 1.0, 2.0, 3.0], &[Some(1.0); 4], &[None; 4]),
        );
        assert!(c.agrees && !c.pairs_within_95, "{c:?}");
        assert!((c.spread_ratio.unwrap() - 5.0 / 3.0).abs() < 1e-12);
        // A missing error (undetermined, not on a bound) cannot agree.
        let d = agreement("k_D", &ests(&[1.0, 1.0], &[Some(0.1), None], &[None; 2]));
        assert!(!d.agrees && d.p_value.is_none());
        // The model-based errors give their own |z|: 0.2 / sqrt(2 * 0.05^2) = 2.83.
        assert!((a.max_abs_z_model.unwrap() - 0.2 / 0.005f64.sqrt()).abs() < 1e-12);
        assert!(b.max_abs_z_model.is_none());
    }

    #[test]
    fn a_log_scaled_parameter_is_compared_on_its_logarithm() {
        // 1 +- 0.5 and 3 +- 1.5: the relative errors are 0.5 each, ln 3 / sqrt(0.5) = 1.55.
        let e = |v: f64, s: f64| Estimate {
            log_scale: true,
            ..est(v, Some(s), None)
        };
        let a = agreement("k_K", &[e(1.0, 0.5), e(3.0, 1.5)]);
        assert!(a.log_scale && (a.max_abs_z.unwrap() - 3f64.ln() / 0.5f64.sqrt()).abs() < 1e-12);
    }

    #[test]
    fn holm_keeps_the_family_wise_level_over_the_parameters() {
        let with_p = |name: &str, p: Option<f64>| {
            let mut a = agreement(name, &ests(&[1.0, 1.0], &[Some(0.1); 2], &[None; 2]));
            a.p_value = p;
            a
        };
        // p = 0.02, 0.03, 0.5 over three parameters: Holm gives 0.06, 0.06, 0.5; none is
        // discrepant at 5 %, although two are below 0.05 on their own.
        let mut f = vec![
            with_p("a", Some(0.03)),
            with_p("b", Some(0.5)),
            with_p("c", Some(0.02)),
        ];
        adjust_family(&mut f);
        let adj: Vec<f64> = f.iter().map(|a| a.p_adjusted.unwrap()).collect();
        for (got, want) in adj.iter().zip([0.06, 0.5, 0.06]) {
            assert!((got - want).abs() < 1e-12, "{adj:?}");
        }
        assert!(f.iter().all(|a| a.agrees));
        // 0.001 times 3 is still discrepant; an undetermined one never agrees.
        let mut g = vec![
            with_p("a", Some(0.001)),
            with_p("b", Some(0.9)),
            with_p("c", None),
        ];
        adjust_family(&mut g);
        assert!(!g[0].agrees && g[1].agrees && !g[2].agrees);
        assert!((g[0].p_adjusted.unwrap() - 0.003).abs() < 1e-12);
    }

    #[test]
    fn a_replica_on_a_bound_agrees_when_the_other_interval_reaches_it() {
        use crate::engine::Bound;
        let on_lower = Estimate {
            value: 0.01,
            std_err: None,
            std_err_model: None,
            at_bound: Some(Bound::Lower),
            log_scale: false,
        };
        // the other replica's estimate 4.0 +- 13.5 lies 0.3 se above the bound: consistent
        let wide = est(4.0, Some(13.5), None);
        let a = agreement("p_0", &[wide, on_lower]);
        assert!(
            a.agrees && a.bound_pairs.len() == 1 && a.bound_pairs[0].agrees,
            "{a:?}"
        );
        // 4.0 +- 0.5 lies 8 se above it: the data of the two disagree
        let narrow = est(4.0, Some(0.5), None);
        let b = agreement("p_0", &[on_lower, narrow]);
        assert!(!b.agrees && b.p_value.unwrap() < 1e-10, "{b:?}");
        // both on the same bound agree; on opposite bounds they do not
        assert!(agreement("p_0", &[on_lower, on_lower]).agrees);
        let on_upper = Estimate {
            value: 1e6,
            at_bound: Some(Bound::Upper),
            ..on_lower
        };
        assert!(!agreement("p_0", &[on_lower, on_upper]).agrees);
        // Two free replicas and one on the bound: Q of the free ones and the two bound
        // pairs, the smallest p times three.
        let c = agreement("p_0", &[wide, est(3.0, Some(10.0), None), on_lower]);
        assert_eq!(c.bound_pairs.len(), 2);
        let ps: Vec<f64> = c.bound_pairs.iter().map(|b| b.p_value.unwrap()).collect();
        let q_p = crate::stats::chi2_sf((1.0f64 / (13.5f64.powi(2) + 100.0).sqrt()).powi(2), 1.0);
        let want = 3.0 * ps.iter().fold(q_p, |m, &p| m.min(p));
        assert!((c.p_value.unwrap() - want.min(1.0)).abs() < 1e-9, "{c:?}");
    }
}
