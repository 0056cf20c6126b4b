//! Discovering a missing flux term from the data, when no library effect explains the misfit.
//!
//! Starting from a fitted base model, [`discover`] searches a library of candidate terms
//! ([`library`]: flux corrections `F_x = theta w0 c (1 - c) phi` and diffusivity factors
//! `exp(theta phi)`, `phi` products of at most two features built from the dataset's
//! coordinates and columns; [`terms`]) with forward stepwise selection:
//!
//! 1. The fitted times are split: every `hold_out_every`-th fitted time is held out, the
//!    others are fitted. Every fit below uses the fitted times only.
//! 2. Linearise around the current fit: the weighted residuals and their derivatives with
//!    respect to the model's own parameters and to every candidate's coefficient (one solve
//!    each, forward differences).
//! 3. Rank the candidates by the drop of `chi^2` on the linearised problem with the model's
//!    parameters refitted ([`select`]); a candidate whose column lies in the span of the
//!    model's parameters (for example the constant flux term when `saturation` is on, which is
//!    `beta`) is skipped and listed.
//! 4. Refit the best few with the full nonlinear solver (the multi-start Levenberg-Marquardt of
//!    [`crate::engine`], from the current estimates and the linearised coefficient). The one
//!    of lowest AIC is accepted when `delta AIC <= -10` and its likelihood-ratio p-value is
//!    below `family_p / K` (`K` candidates: a family-wise false-selection rate of about
//!    `family_p`). Refitted candidates within 2 AIC of it, and candidates not refitted whose
//!    linearised drop is within 2 of its own, are reported as indistinguishable from it;
//!    candidates whose linearised columns correlate with its column by `|r| >= 0.95` once the
//!    model's parameters are removed are listed as correlated (the AIC differences say
//!    whether the data still tell them apart).
//! 5. Repeat from 2 with the accepted term in the model, up to `max_terms`.
//!
//! The report: the error history (`chi2_red`, RMSE on the fitted and on the held-out times per
//! step), the selected terms refitted on all times with standard errors and 95 % intervals,
//! the selection frequency of each term over time-block resamples of the linearised problem
//! around the final fit (the same forward selection and thresholds), and the found terms as a
//! term file ([`FoundTerms::to_toml`]) that `segflow fit --effects` reads.

mod context;
pub mod library;
pub(crate) mod select;
mod stability;
pub mod terms;

pub use library::{TermLibrary, build as build_library};
pub use terms::{Column, FoundTerms, Kind, Term};

use crate::data::{Dataset, Profiles};
use crate::engine::Starts;
use crate::fit::{Fit, FitError, FitOptions, effect_list, fit_with_starts};
use crate::problem::{BoundaryUse, ContinuumForward, Forward, Measurement};
use context::Ctx;
use continuum::Model;
use rand::{Rng, SeedableRng};
use rayon::prelude::*;
use select::{Basis, partial_correlation, scores};
use serde::Serialize;
use stability::Found;
use statrs::distribution::{ChiSquared, ContinuousCDF};

/// The name of the effect that carries the found terms.
pub const EFFECT_NAME: &str = "discovered";

/// Settings of the discovery.
#[derive(Debug, Clone)]
pub struct DiscoverOptions {
    /// Settings of every nonlinear fit.
    pub fit: FitOptions,
    /// Most terms added (default 3).
    pub max_terms: usize,
    /// Candidates refitted nonlinearly per step, best linearised first (default 4).
    pub refits_per_step: usize,
    /// Largest `delta AIC` that accepts a term (default -10).
    pub accept_delta_aic: f64,
    /// Family-wise level: a term needs a likelihood-ratio p-value below `family_p / K`
    /// (default 0.01).
    pub family_p: f64,
    /// Every `hold_out_every`-th fitted time is held out (default 3; 0: none).
    pub hold_out_every: usize,
    /// Time-block resamples of the stability check (default 200; 0: none).
    pub resamples: usize,
    /// Seed of the resampling.
    pub seed: u64,
    /// Include the time features (default true).
    pub with_time: bool,
    /// Coefficient step of the candidates' finite differences (default 0.02).
    pub fd_theta: f64,
    /// The evidence a term is accepted by ([`crate::evidence`], default independent).
    pub evidence: crate::evidence::EvidenceRule,
}

impl Default for DiscoverOptions {
    fn default() -> Self {
        DiscoverOptions {
            fit: FitOptions::default(),
            max_terms: 3,
            refits_per_step: 4,
            accept_delta_aic: -10.0,
            family_p: 0.01,
            hold_out_every: 3,
            resamples: 200,
            seed: 1,
            with_time: true,
            fd_theta: 0.02,
            evidence: crate::evidence::EvidenceRule::Independent,
        }
    }
}

/// One candidate refitted with the full solver.
#[derive(Debug, Clone, Serialize)]
pub struct Tried {
    /// The term.
    pub term: String,
    /// Drop of `chi^2` on the linearised problem.
    pub linear_drop: f64,
    /// `AIC(with) - AIC(without)` on the fitted times (null where the fit failed).
    pub delta_aic: Option<f64>,
    /// Likelihood-ratio p-value (one added parameter).
    pub p_value: Option<f64>,
    /// `chi2_red` of the refit.
    pub chi2_red: Option<f64>,
    /// Why the fit failed, if it did.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
}

/// One step of the error history.
#[derive(Debug, Clone, Serialize)]
pub struct DiscoveryStep {
    /// The found terms in the model at this step (empty: the base model).
    pub terms: Vec<String>,
    /// The term added at this step.
    pub added: Option<String>,
    /// `chi2_red` on the fitted times.
    pub chi2_red: f64,
    /// RMSE on the fitted times.
    pub rmse: f64,
    /// AIC on the fitted times.
    pub aic: f64,
    /// `chi^2 / n` on the held-out times (no parameter is fitted there).
    pub chi2_red_held_out: Option<f64>,
    /// RMSE on the held-out times.
    pub rmse_held_out: Option<f64>,
    /// The candidates refitted to choose the term of this step.
    pub tried: Vec<Tried>,
    /// Candidates within 2 AIC of the added one (refitted), or within 2 of its linearised
    /// drop (not refitted).
    pub indistinguishable: Vec<String>,
    /// Candidates whose linearised columns correlate with the added one's (`|r| >= 0.95`).
    pub correlated: Vec<(String, f64)>,
}

/// A selected term with its estimate on all times.
#[derive(Debug, Clone, Serialize)]
pub struct SelectedTerm {
    /// Readable form.
    pub term: String,
    /// Flux or diffusivity.
    pub kind: Kind,
    /// The features of `phi`.
    pub features: Vec<String>,
    /// Parameter name.
    pub param: String,
    /// Estimate (fit on all times).
    pub value: f64,
    /// Standard error.
    pub std_err: Option<f64>,
    /// 95 % interval.
    pub ci95: Option<[f64; 2]>,
    /// Fraction of the resamples that select it.
    pub frequency: Option<f64>,
}

/// What the discovery found.
#[derive(Debug, Clone, Serialize)]
pub struct Discovery {
    /// Dataset name.
    pub dataset: String,
    /// The base model's effects.
    pub base_effects: Vec<String>,
    /// The measurement model of every fit of the discovery ([`discovery_measurement`] of
    /// the options' one).
    pub measurement: Measurement,
    /// Variables of the library.
    pub variables: Vec<String>,
    /// Number of candidate terms.
    pub n_candidates: usize,
    /// Columns present but not used, and why.
    pub skipped_columns: Vec<(String, String)>,
    /// Candidates skipped because the base model's parameters already make that change.
    pub in_span_of_base: Vec<String>,
    /// Times fitted (s, after the initial profile).
    pub fitted_times: Vec<f64>,
    /// Times held out (s).
    pub held_out_times: Vec<f64>,
    /// Acceptance: `delta AIC` at most this.
    pub accept_delta_aic: f64,
    /// Acceptance: LR p-value below this (`family_p / K`).
    pub accept_p: f64,
    /// Error history: the base model, then each added term.
    pub steps: Vec<DiscoveryStep>,
    /// The last search, which added nothing (empty when `max_terms` was reached).
    pub rejected: Vec<Tried>,
    /// The selected terms, estimated on all times.
    pub selected: Vec<SelectedTerm>,
    /// The base model fitted on all times.
    pub base_fit: Fit,
    /// The base model plus the selected terms, fitted on all times (None: nothing selected).
    pub final_fit: Option<Fit>,
    /// Resamples of the stability check.
    pub resamples: usize,
    /// Fraction of resamples selecting exactly the selected set (in any order).
    pub set_frequency: Option<f64>,
    /// Terms selected in at least 5 % of the resamples, most frequent first.
    pub resample_frequency: Vec<(String, f64)>,
    /// The found terms as a term file (TOML), when any was selected.
    pub term_file: Option<String>,
    /// One paragraph in words.
    pub summary: String,
}

impl Discovery {
    /// The JSON document of `segflow discover --json`.
    pub fn to_json(&self) -> serde_json::Value {
        let mut v = serde_json::to_value(self).expect("discovery serialises");
        v["base_fit"] = self.base_fit.to_json();
        v["final_fit"] = self
            .final_fit
            .as_ref()
            .map(|f| f.to_json())
            .unwrap_or(serde_json::Value::Null);
        v
    }
}

/// The dataset restricted to the initial profile and the fitted times `keep` (indices into
/// the fitted times).
fn subset(dataset: &Dataset, profiles: &Profiles, keep: &[usize]) -> Dataset {
    let mut rows = Vec::new();
    for i in std::iter::once(0).chain(keep.iter().map(|k| k + 1)) {
        for &r in &profiles.row[i] {
            rows.push(dataset.rows[r].clone());
        }
    }
    Dataset {
        rows,
        ..dataset.clone()
    }
}

/// The measurement model the discovery uses for `requested`: its flow (time mean or
/// measured in time) and its boundary-layer bins (left out or compared); the additive
/// measurement terms (`--layering`, `--boundary offsets`) are not carried into the search,
/// whose candidate coefficients follow the model's parameters: offsets become left-out bins
/// and the layering term is dropped (a term file found with it refits with it).
pub fn discovery_measurement(requested: &Measurement) -> Measurement {
    Measurement {
        boundary: match requested.boundary {
            BoundaryUse::Offsets => BoundaryUse::Exclude,
            b => b,
        },
        layering: false,
        ..*requested
    }
}

/// The name of the found terms' effect in a model: `discovered`, or `discovered_2`, ... when
/// the base model already has one (a discovery on top of an earlier one).
pub fn effect_name_for(base: &Model) -> String {
    let names = base.effect_names();
    std::iter::once(EFFECT_NAME.to_string())
        .chain((2..).map(|i| format!("{EFFECT_NAME}_{i}")))
        .find(|n| !names.contains(n))
        .expect("an unused name exists")
}

/// The base model plus the effect carrying `terms` (the base model alone when empty).
pub fn model_with_terms(
    base: &Model,
    lib: &TermLibrary,
    terms: &[Term],
) -> Result<Model, FitError> {
    if terms.is_empty() {
        return Ok(base.clone());
    }
    let ft = FoundTerms::new(
        &effect_name_for(base),
        lib.t_scale,
        lib.columns.clone(),
        terms.to_vec(),
    )
    .map_err(FitError::Model)?;
    base.clone()
        .with_effect(Box::new(ft))
        .map_err(|e| FitError::Model(e.to_string()))
}

/// Searches the term library for what `base` misses on `dataset` (see the module
/// documentation). Deterministic for a given seed whatever the thread count.
pub fn discover(
    dataset: &Dataset,
    base: &Model,
    opts: &DiscoverOptions,
) -> Result<Discovery, FitError> {
    let full_prof = dataset.profiles()?;
    let n_fit = full_prof.times.len() - 1;
    let every = opts.hold_out_every;
    let held: Vec<usize> = if every >= 2 && n_fit >= every {
        (0..n_fit).filter(|i| i % every == every - 1).collect()
    } else {
        Vec::new()
    };
    let keep: Vec<usize> = (0..n_fit).filter(|i| !held.contains(i)).collect();
    let train = subset(dataset, &full_prof, &keep);
    let train_prof = train.profiles()?;
    let mut lib = library::build(dataset, &full_prof, opts.with_time);
    // A term the base model already carries (an earlier discovery's) is not a candidate.
    let taken: Vec<String> = base.param_specs().into_iter().map(|p| p.name).collect();
    lib.terms.retain(|t| !taken.contains(&t.param));
    let k_all = lib.terms.len();
    let accept_p = opts.family_p / k_all as f64;
    let min_drop = (2.0 - opts.accept_delta_aic).max(
        ChiSquared::new(1.0)
            .map(|d| d.inverse_cdf(1.0 - accept_p))
            .unwrap_or(f64::INFINITY),
    );
    let t0 = full_prof.times[0];
    let measurement = discovery_measurement(&opts.fit.measurement);
    let observe: Vec<usize> = if measurement.boundary == BoundaryUse::Exclude {
        let flagged = full_prof.boundary_bins();
        (0..full_prof.n_bins())
            .filter(|k| !flagged.contains(k))
            .collect()
    } else {
        (0..full_prof.n_bins()).collect()
    };
    let ctx = Ctx {
        base,
        lib,
        opts,
        fit: FitOptions {
            measurement,
            ..opts.fit.clone()
        },
        observe,
        train,
        train_prof,
        full: dataset,
        full_prof,
        held,
    };

    let base_train = fit_with_starts(
        &ctx.train,
        &ctx.train_prof,
        base,
        &Starts::default(),
        &ctx.fit,
    )?;
    let n_base = base_train.n_params;
    let base_values = base_train.values();
    let mut cur_fit = base_train;
    let mut cur_terms: Vec<Term> = Vec::new();
    let mut chosen: Vec<usize> = Vec::new();
    let mut steps = vec![ctx.step_record(&cur_terms, &cur_fit)];
    let mut in_span_of_base = Vec::new();
    let mut rejected = Vec::new();
    let labels: Vec<String> = ctx.lib.terms.iter().map(Term::label).collect();

    while chosen.len() < opts.max_terms {
        let want: Vec<bool> = (0..k_all).map(|k| !chosen.contains(&k)).collect();
        let lin = ctx.linearise(&cur_terms, &cur_fit.values(), &want)?;
        let mut basis = Basis::default();
        for c in &lin.params {
            basis.push(c);
        }
        let r_s = basis.residual(&lin.r);
        let mut ranked: Vec<(usize, select::Score)> = Vec::new();
        for k in 0..k_all {
            let Some(c) = &lin.cand[k] else { continue };
            let s = scores(&basis, &r_s, std::slice::from_ref(c))[0];
            if s.in_span {
                if chosen.is_empty() {
                    in_span_of_base.push(labels[k].clone());
                }
                continue;
            }
            ranked.push((k, s));
        }
        ranked.sort_by(|a, b| b.1.drop.total_cmp(&a.1.drop).then(a.0.cmp(&b.0)));
        let top: Vec<(usize, select::Score)> = ranked
            .iter()
            .copied()
            .take(opts.refits_per_step)
            .filter(|(_, s)| s.drop > 0.0)
            .collect();
        let n_cur = cur_fit.n_params;
        let fits: Vec<Result<Fit, FitError>> = top
            .par_iter()
            .map(|&(k, s)| {
                let mut t = cur_terms.clone();
                let mut term = ctx.lib.terms[k].clone();
                term.value = s.coef;
                t.push(term);
                let mut start = cur_fit.values();
                start.push(s.coef);
                ctx.refit(false, &t, start, vec![n_cur])
            })
            .collect();
        let mut tried: Vec<Tried> = Vec::new();
        let mut best: Option<(usize, usize, f64)> = None; // (position in top, k, delta AIC)
        for (pos, ((k, s), f)) in top.iter().zip(&fits).enumerate() {
            match f {
                Ok(fit) => {
                    // By the evidence rule, as the diagnosis judges its candidates
                    // (crate::evidence).
                    let (delta, p) = crate::evidence::compare(&cur_fit, fit).by(opts.evidence);
                    tried.push(Tried {
                        term: labels[*k].clone(),
                        linear_drop: s.drop,
                        delta_aic: Some(delta),
                        p_value: p,
                        chi2_red: Some(fit.chi2_red),
                        error: None,
                    });
                    if best.is_none_or(|b| delta < b.2) {
                        best = Some((pos, *k, delta));
                    }
                }
                Err(e) => tried.push(Tried {
                    term: labels[*k].clone(),
                    linear_drop: s.drop,
                    delta_aic: None,
                    p_value: None,
                    chi2_red: None,
                    error: Some(e.to_string()),
                }),
            }
        }
        let accepted = best.filter(|&(pos, _, _)| {
            let t = &tried[pos];
            t.delta_aic.is_some_and(|d| d <= opts.accept_delta_aic)
                && t.p_value.is_some_and(|p| p < accept_p)
        });
        let Some((pos, k, best_delta)) = accepted else {
            rejected = tried;
            break;
        };
        let fit = fits[pos].as_ref().expect("accepted fit exists").clone();
        let mut indistinguishable: Vec<String> = tried
            .iter()
            .enumerate()
            .filter(|(i, t)| *i != pos && t.delta_aic.is_some_and(|d| d - best_delta <= 2.0))
            .map(|(_, t)| t.term.clone())
            .collect();
        // Candidates not refitted whose linearised drop is within 2 of the added one's.
        let best_drop = top[pos].1.drop;
        indistinguishable.extend(
            ranked
                .iter()
                .skip(top.len())
                .filter(|(_, s)| best_drop - s.drop <= 2.0)
                .map(|(j, _)| labels[*j].clone()),
        );
        let ck = lin.cand[k].as_ref().expect("ranked candidate has a column");
        let mut correlated: Vec<(String, f64)> = (0..k_all)
            .filter(|&j| j != k)
            .filter_map(|j| {
                let cj = lin.cand[j].as_ref()?;
                let r = partial_correlation(&basis, ck, cj)?;
                (r.abs() >= 0.95).then(|| (labels[j].clone(), r))
            })
            .collect();
        correlated.sort_by(|a, b| b.1.abs().total_cmp(&a.1.abs()));
        let mut term = ctx.lib.terms[k].clone();
        term.value = *fit.values().last().expect("the new parameter");
        cur_terms.push(term);
        chosen.push(k);
        // Keep every found term's value in the terms (defaults of the next model).
        let vals = fit.values();
        for (i, t) in cur_terms.iter_mut().enumerate() {
            t.value = vals[n_base + i];
        }
        let mut rec = ctx.step_record(&cur_terms, &fit);
        rec.added = Some(labels[k].clone());
        rec.tried = tried;
        rec.indistinguishable = indistinguishable;
        rec.correlated = correlated;
        steps.push(rec);
        cur_fit = fit;
    }

    // Stability: time-block resamples of the problem linearised around the final fit.
    let (set_frequency, resample_frequency, term_freq) = if opts.resamples > 0 {
        let found = Found {
            terms: &cur_terms,
            values: &cur_fit.values(),
            chosen: &chosen,
            labels: &labels,
            n_base,
        };
        stability::resample(&ctx, opts, &found, min_drop)?
    } else {
        (None, Vec::new(), None)
    };

    // Final estimates on all times.
    let base_fit = ctx.refit(true, &[], base_values, Vec::new())?;
    let final_fit = if cur_terms.is_empty() {
        None
    } else {
        Some(ctx.refit(true, &cur_terms, cur_fit.values(), Vec::new())?)
    };
    let mut selected = Vec::new();
    let mut term_file = None;
    if let Some(f) = &final_fit {
        let mut found = Vec::new();
        for (i, t) in cur_terms.iter().enumerate() {
            let p = &f.params[n_base + i];
            let mut t = t.clone();
            t.value = p.value;
            t.std_err = p.std_err;
            t.ci95 = p.ci95;
            selected.push(SelectedTerm {
                term: t.label(),
                kind: t.kind,
                features: t.features.clone(),
                param: t.param.clone(),
                value: p.value,
                std_err: p.std_err,
                ci95: p.ci95,
                frequency: term_freq.as_ref().map(|v| v[i]),
            });
            found.push(t);
        }
        let used: Vec<Column> = ctx
            .lib
            .columns
            .iter()
            .filter(|c| found.iter().any(|t| t.features.contains(&c.name)))
            .cloned()
            .collect();
        let ft = FoundTerms::new(&effect_name_for(base), ctx.lib.t_scale, used, found)
            .map_err(FitError::Model)?;
        term_file = Some(ft.to_toml());
    }
    let summary = summarise(&steps, &selected, &rejected, set_frequency);
    Ok(Discovery {
        dataset: dataset.name.clone(),
        base_effects: effect_list(base),
        measurement,
        variables: ctx.lib.variables.clone(),
        n_candidates: k_all,
        skipped_columns: ctx.lib.skipped_columns.clone(),
        in_span_of_base,
        fitted_times: keep
            .iter()
            .map(|&i| ctx.full_prof.times[i + 1] - t0)
            .collect(),
        held_out_times: ctx
            .held
            .iter()
            .map(|&i| ctx.full_prof.times[i + 1] - t0)
            .collect(),
        accept_delta_aic: opts.accept_delta_aic,
        accept_p,
        steps,
        rejected,
        selected,
        base_fit,
        final_fit,
        resamples: opts.resamples,
        set_frequency,
        resample_frequency,
        term_file,
        summary,
    })
}

fn summarise(
    steps: &[DiscoveryStep],
    selected: &[SelectedTerm],
    rejected: &[Tried],
    set_frequency: Option<f64>,
) -> String {
    let first = &steps[0];
    let last = steps.last().expect("the base step");
    let held = |s: &DiscoveryStep| {
        s.chi2_red_held_out
            .map(|h| format!(", held-out chi2/n {h:.3}"))
            .unwrap_or_default()
    };
    if selected.is_empty() {
        let best = rejected
            .first()
            .map(|t| {
                format!(
                    "; the best candidate, {}, gives delta AIC {}",
                    t.term,
                    t.delta_aic
                        .map(|d| format!("{d:.1}"))
                        .unwrap_or_else(|| "-".into())
                )
            })
            .unwrap_or_default();
        return format!(
            "nothing found: no candidate term passes the acceptance (chi2_red {:.3}{}{best})",
            first.chi2_red,
            held(first)
        );
    }
    let terms: Vec<String> = selected
        .iter()
        .map(|t| {
            let ci = t
                .ci95
                .map(|[a, b]| format!(" [{a:.3}, {b:.3}]"))
                .unwrap_or_default();
            let fr = t
                .frequency
                .map(|f| format!(", selected in {:.0} % of resamples", 100.0 * f))
                .unwrap_or_default();
            format!("{} with theta = {:.4}{ci}{fr}", t.term, t.value)
        })
        .collect();
    let held_change = match (first.chi2_red_held_out, last.chi2_red_held_out) {
        (Some(a), Some(b)) => format!(", held-out chi2/n {a:.3} -> {b:.3}"),
        _ => String::new(),
    };
    format!(
        "found {}; chi2_red {:.3} -> {:.3}{held_change}{}",
        terms.join("; "),
        first.chi2_red,
        last.chi2_red,
        set_frequency
            .map(|f| format!("; the same set in {:.0} % of resamples", 100.0 * f))
            .unwrap_or_default()
    )
}
