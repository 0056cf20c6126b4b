//! Diagnosis: where a fitted model fails, which effect is missing, and the verdict.
//!
//! 1. The model is fitted; its residuals are analysed ([`crate::residuals`]).
//! 2. Every effect of the candidate library that the model lacks is added in turn and the
//!    model refitted (starting from the current estimates, the new parameters screened over
//!    their range). Candidates are ranked by `delta AIC = AIC(model + effect) - AIC(model)`.
//!    Where the candidate adds `df > 0` parameters the models are nested and the
//!    likelihood-ratio statistic `LR = chi^2(model) - chi^2(model + effect)` has p-value
//!    `P(chi^2_df > LR)` (Wilks); where it adds none (a different functional form) no p-value
//!    is defined. A candidate is accepted when `delta AIC <= -10` and, where defined, `p < 0.001`.
//! 3. Candidates within 2 AIC units of the best are indistinguishable by these data; for each
//!    such pair the two fitted models are run under other conditions (a longer run, other mean
//!    compositions, another shear-rate profile) to find the measurement that separates them.
//! 4. Verdict: `add` (the best accepted candidate), else `adequate` when `chi^2_red <= 1.5`
//!    and the residuals show no systematic structure, else `unexplained` (with where).
//!
//! [`diagnose_auto`] repeats: add the suggested effect, diagnose again, until `adequate` or
//! `unexplained`, keeping the error history.

use crate::data::{Dataset, Profiles};
use crate::engine::Starts;
use crate::fit::{Fit, FitError, FitOptions, fit_with_starts};
use crate::problem::Measurement;
use crate::residuals::{ResidualAnalysis, analyse};
use continuum::Model;
use rayon::prelude::*;
use serde::Serialize;

mod artefacts;
mod auto;
pub mod identify;
mod library;
mod refine;

use artefacts::{artefact_tries, separating_measurement};
pub use auto::{AutoDiagnosis, Step, diagnose_auto};
pub use library::{EffectFactory, Library};
use refine::refine_competitors;

/// Settings of the diagnosis.
#[derive(Debug, Clone)]
pub struct DiagnoseOptions {
    /// Fit settings.
    pub fit: FitOptions,
    /// Candidate effects.
    pub library: Library,
    /// `delta AIC` at or below which a candidate can be accepted (default -10).
    pub accept_delta_aic: f64,
    /// Likelihood-ratio p-value below which a candidate can be accepted (default 1e-3).
    pub accept_p: f64,
    /// AIC window within which candidates are indistinguishable (default 2).
    pub indistinguishable_aic: f64,
    /// `chi^2_red` at or below which a model can be adequate (default 1.5).
    pub adequate_chi2_red: f64,
    /// Refuse a candidate whose parameters are not identified against the model's terms
    /// ([`identify`]: structurally, on any sampling of the times). Default `true`.
    pub refuse_unidentified: bool,
    /// The evidence a candidate is accepted by ([`crate::evidence`]); both are reported.
    pub evidence: crate::evidence::EvidenceRule,
    /// Fit every candidate on the full model (no coarse first stage that only the competitors
    /// of the best leave): every candidate's acceptance is then that of its full refit, as a
    /// comparison of candidates across datasets needs ([`crate::replicas`]). Default `false`.
    pub refine_all: bool,
}

impl DiagnoseOptions {
    /// The acceptance rule: `delta AIC <= accept_delta_aic` and, where the candidate adds a
    /// parameter, `p < accept_p`.
    pub fn accepts(&self, delta_aic: f64, p_value: Option<f64>) -> bool {
        delta_aic <= self.accept_delta_aic && p_value.is_none_or(|p| p < self.accept_p)
    }
}

impl Default for DiagnoseOptions {
    fn default() -> Self {
        Self {
            fit: FitOptions::default(),
            library: Library::standard(),
            accept_delta_aic: -10.0,
            accept_p: 1e-3,
            indistinguishable_aic: 2.0,
            adequate_chi2_red: 1.5,
            refuse_unidentified: true,
            evidence: crate::evidence::EvidenceRule::Independent,
            refine_all: false,
        }
    }
}

/// One candidate effect, refitted.
#[derive(Debug, Clone, Serialize)]
pub struct Candidate {
    /// The effect added.
    pub effect: String,
    /// One-line physical explanation.
    pub explanation: String,
    /// `AIC(model + effect) - AIC(model)` by the options' evidence rule
    /// ([`DiagnoseOptions::evidence`]).
    pub delta_aic: f64,
    /// Likelihood-ratio p-value by the evidence rule (`None` where the candidate adds no
    /// parameter).
    pub p_value: Option<f64>,
    /// Both readings of the evidence against the current model: the likelihood ratio, the
    /// parameters added, `delta AIC` and p-value counted independent and scaled for
    /// correlated residuals, and the scale ([`crate::evidence::Evidence`]).
    pub evidence: crate::evidence::Evidence,
    /// Whether the rule took the scaled evidence ([`crate::evidence::Evidence::scaled_by`]).
    pub scaled: bool,
    /// `LR = chi^2(model) - chi^2(model + effect)` (the evidence's `lr`).
    pub lr: f64,
    /// Parameters added (the evidence's `df`).
    pub df: usize,
    /// Whether the candidate meets the acceptance rule.
    pub accepted: bool,
    /// The refit.
    pub fit: Fit,
    /// The model refitted (the current model plus the effect).
    #[serde(skip)]
    pub model: Model,
    /// Whether the candidate is a measurement artefact (`spin_up`, `boundary_layer`,
    /// `layering`: the same physics, another measurement model) rather than an effect.
    pub artefact: bool,
    /// The measurement model of the refit.
    pub measurement: Measurement,
    /// Why the candidate is refused although its statistics meet the acceptance rule: its
    /// parameters are not identified against the model's current terms ([`identify`]);
    /// `None` when it is not refused.
    pub refused: Option<String>,
}

/// A verdict on a model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Verdict {
    /// No effect is missing and the fit is within the noise.
    Adequate,
    /// An effect should be added (`suggested`).
    Add,
    /// The misfit is real but no candidate explains it.
    Unexplained,
    /// The data cannot carry a verdict (no change in time, or random scatter far above
    /// `c_err`); the summary says what they cannot tell ([`crate::diagnose_guard`]).
    Undetermined,
}

impl Verdict {
    /// `adequate`, `add` or `unexplained`.
    pub fn as_str(&self) -> &'static str {
        match self {
            Verdict::Adequate => "adequate",
            Verdict::Add => "add",
            Verdict::Unexplained => "unexplained",
            Verdict::Undetermined => "undetermined",
        }
    }
}

/// The diagnosis of one model on one dataset.
#[derive(Debug, Clone, Serialize)]
pub struct Diagnosis {
    /// The fitted model.
    pub base: Fit,
    /// Its residual analysis.
    pub residuals: ResidualAnalysis,
    /// Candidates, best (lowest `delta AIC`) first.
    pub candidates: Vec<Candidate>,
    /// Effects skipped, with the reason (for example no temperature profile).
    pub skipped: Vec<(String, String)>,
    /// Names of the candidates within the AIC window of the best (the best included), when the
    /// best is accepted and at least one other is that close.
    pub indistinguishable: Vec<String>,
    /// For each indistinguishable pair, the measurement that would tell them apart.
    pub distinguish: Vec<String>,
    /// The verdict.
    pub verdict: Verdict,
    /// The suggested effect (with `add`).
    pub suggested: Option<String>,
    /// The verdict in words.
    pub summary: String,
    /// The evidence rule the candidates were accepted by.
    pub evidence: crate::evidence::EvidenceRule,
}

impl Diagnosis {
    /// The JSON document of the command-line contract (`base`, `candidates` with `effect`,
    /// `delta_aic`, `p_value`, `chi2_red`, `params`, `indistinguishable`, `regions`,
    /// `verdict`, `suggested`), with the extra keys `residuals`, `distinguish`, `skipped`,
    /// `summary`.
    pub fn to_json(&self) -> serde_json::Value {
        let cands: Vec<serde_json::Value> = self
            .candidates
            .iter()
            .map(|c| {
                let fj = c.fit.to_json();
                serde_json::json!({
                    "effect": c.effect,
                    "delta_aic": c.delta_aic,
                    "p_value": c.p_value,
                    "chi2_red": c.fit.chi2_red,
                    "params": fj["params"],
                    "rmse": c.fit.rmse,
                    "aic": c.fit.aic,
                    "lr": c.lr,
                    "lr_scale": c.evidence.scale,
                    "delta_aic_independent": c.evidence.delta_aic_independent,
                    "delta_aic_scaled": c.evidence.delta_aic,
                    "p_value_scaled": c.evidence.p_value,
                    "scaled": c.scaled,
                    "df": c.df,
                    "accepted": c.accepted,
                    "explanation": c.explanation,
                    "effects": c.fit.effects,
                    "artefact": c.artefact,
                    "refused": c.refused,
                    "refined": c.fit.refined,
                    "measurement": c.measurement,
                })
            })
            .collect();
        serde_json::json!({
            "base": self.base.to_json(),
            "candidates": cands,
            "indistinguishable": self.indistinguishable,
            "evidence": self.evidence,
            "distinguish": self.distinguish,
            "regions": self.residuals.regions,
            "verdict": self.verdict.as_str(),
            "suggested": self.suggested,
            "summary": self.summary,
            "skipped": self.skipped.iter().map(|(n, why)| serde_json::json!({"effect": n, "reason": why})).collect::<Vec<_>>(),
            "residuals": {
                "runs_y": self.residuals.runs_y,
                "runs_t": self.residuals.runs_t,
                "correlations": self.residuals.correlations,
                "leaves_unit_interval": self.base.leaves_unit_interval,
                "min_c": self.base.min_c,
                "max_c": self.base.max_c,
            },
        })
    }
}

/// Diagnoses `model` on `dataset`: fits it, then everything in the module documentation.
pub fn diagnose(
    dataset: &Dataset,
    model: &Model,
    opts: &DiagnoseOptions,
) -> Result<Diagnosis, FitError> {
    let profiles = dataset.profiles()?;
    crate::fit::announce_fit(model, &opts.fit);
    let base = fit_with_starts(dataset, &profiles, model, &Starts::default(), &opts.fit)?;
    diagnose_fitted(dataset, &profiles, model, base, opts)
}

/// Diagnoses a model whose fit is already known.
pub fn diagnose_fitted(
    dataset: &Dataset,
    profiles: &Profiles,
    model: &Model,
    base: Fit,
    opts: &DiagnoseOptions,
) -> Result<Diagnosis, FitError> {
    let view = profiles.select_bins(&base.observed_bins);
    let residuals = analyse(&view, &base.model, dataset.height);
    // Refits keep the measurement model of the fit being diagnosed.
    // Every candidate is first fitted on the coarse model only (its statistics the full
    // model's at the coarse minimum); only those that can still compete are refined on the
    // full model ([`refine_competitors`]).
    let staged = opts.fit.coarse_solver.is_some() && !opts.refine_all;
    let stage_opts = |o: &FitOptions| -> FitOptions {
        let mut o = o.clone();
        if staged {
            o.engine.stages = crate::engine::Stages::Coarse;
        }
        o
    };
    let fit_opts = stage_opts(&FitOptions {
        measurement: base.measurement,
        ..opts.fit.clone()
    });
    let present = model.effect_names();
    let mut skipped = Vec::new();
    let mut tries: Vec<(String, Model, String)> = Vec::new();
    for name in opts.library.names() {
        if present.contains(&name) {
            continue;
        }
        let Some(effect) = opts.library.make(&name) else {
            continue;
        };
        if effect.needs_temperature() && profiles.temperature.is_none() {
            skipped.push((
                name,
                "needs a granular-temperature profile (column T), which the dataset lacks".into(),
            ));
            continue;
        }
        if effect.needs_diffusivity() && profiles.diffusivity().is_none() {
            skipped.push((
                name,
                "needs a measured diffusivity profile (column D_msd), which the dataset lacks"
                    .into(),
            ));
            continue;
        }
        if effect.needs_pressure() && profiles.pressure().is_none() {
            skipped.push((
                name,
                "needs a measured pressure profile (column p), which the dataset lacks".into(),
            ));
            continue;
        }
        let explanation = effect.explanation().to_string();
        match model.clone().with_effect(effect) {
            Ok(m) => tries.push((name, m, explanation)),
            Err(e) => skipped.push((name, e.to_string())),
        }
    }
    // An effect without parameters that leaves the model unchanged on these data (a local
    // shear rate where the measured one is uniform) is no alternative: skip it.
    let inert: Vec<bool> = tries
        .par_iter()
        .map(|(_, m, _)| {
            if m.param_specs().len() != base.n_params {
                return false;
            }
            let f = crate::problem::ContinuumForward::with_measurement(
                m.clone(),
                dataset,
                profiles,
                opts.fit.solver.clone(),
                &base.measurement,
            );
            use crate::problem::Forward;
            f.evaluate(&base.values()).is_ok_and(|out| {
                out.c
                    .iter()
                    .flatten()
                    .zip(base.model.iter().flatten())
                    .all(|(a, b)| (a - b).abs() <= 1e-9)
            })
        })
        .collect();
    let tries: Vec<(String, Model, String)> = tries
        .into_iter()
        .zip(inert)
        .filter_map(|(t, inert)| {
            if inert {
                skipped.push((
                    t.0,
                    "leaves the model unchanged on these data (for example a local shear rate \
                     where the measured one is uniform)"
                        .into(),
                ));
                None
            } else {
                Some(t)
            }
        })
        .collect();
    let base_values = base.values();
    let arts = artefact_tries(profiles, &base.measurement, dataset.d_large);
    opts.fit.progress.stage(
        &format!(
            "refitting the candidates of {}",
            crate::fit::effect_list(model).join("+")
        ),
        Some(tries.len() + arts.len()),
        "candidates",
    );
    let results: Vec<Result<Candidate, FitError>> = tries
        .par_iter()
        .map(|(name, m, explanation)| {
            let specs = m.param_specs();
            // The model's own parameters keep their estimates; the new ones start at their
            // defaults and are screened.
            let mut start: Vec<f64> = Vec::with_capacity(specs.len());
            let mut new_dims = Vec::new();
            for (i, s) in specs.iter().enumerate() {
                if i < base_values.len() && base.params[i].name == s.name {
                    start.push(base_values[i]);
                } else {
                    start.push(s.default);
                    new_dims.push(i);
                }
            }
            let starts = Starts {
                informed: vec![start],
                screen_only: if new_dims.is_empty() {
                    None
                } else {
                    Some(new_dims)
                },
            };
            let fit = fit_with_starts(dataset, profiles, m, &starts, &fit_opts)?;
            let c = Candidate::judged(
                (name.clone(), explanation.clone()),
                fit,
                m.clone(),
                (false, base.measurement),
                &base,
                opts,
            );
            Ok(c)
        })
        .inspect(|_| opts.fit.progress.advance(1))
        .collect();
    let mut candidates = Vec::new();
    for (r, (name, _, _)) in results.into_iter().zip(&tries) {
        match r {
            Ok(c) => candidates.push(c),
            Err(e) => skipped.push((name.clone(), format!("refit failed: {e}"))),
        }
    }
    // Measurement artefacts: the same model under another measurement model, judged by the
    // same statistics.
    let art_results: Vec<Result<Option<Candidate>, FitError>> = arts
        .par_iter()
        .map(|(name, meas, explanation)| {
            let probe = crate::problem::ContinuumForward::with_measurement(
                model.clone(),
                dataset,
                profiles,
                opts.fit.solver.clone(),
                meas,
            );
            let extra = probe.n_measurement_params();
            if meas.layering && !base.measurement.layering && extra == 0 {
                return Ok(None);
            }
            let mut start = base_values.clone();
            let mut new_dims = Vec::new();
            let k_new = probe.params().len();
            use crate::problem::Forward;
            for i in start.len()..k_new {
                start.push(0.0);
                new_dims.push(i);
            }
            start.truncate(k_new);
            let starts = Starts {
                informed: vec![start],
                screen_only: if new_dims.is_empty() {
                    None
                } else {
                    Some(new_dims)
                },
            };
            let o = stage_opts(&FitOptions {
                measurement: *meas,
                ..opts.fit.clone()
            });
            let fit = fit_with_starts(dataset, profiles, model, &starts, &o)?;
            let c = Candidate::judged(
                (name.clone(), explanation.clone()),
                fit,
                model.clone(),
                (true, *meas),
                &base,
                opts,
            );
            Ok(Some(c))
        })
        .inspect(|_| opts.fit.progress.advance(1))
        .collect();
    for (r, (name, _, _)) in art_results.into_iter().zip(&arts) {
        match r {
            Ok(Some(c)) => candidates.push(c),
            Ok(None) => skipped.push((
                name.clone(),
                "the bins (one large diameter or a multiple) average the layering out".into(),
            )),
            Err(e) => skipped.push((name.clone(), format!("refit failed: {e}"))),
        }
    }
    if staged {
        refine_competitors(
            dataset,
            profiles,
            &base,
            &mut candidates,
            &mut skipped,
            opts,
        );
    }
    // A candidate the rule would take whose parameters are not identified against the
    // model's terms is refused (it duplicates one of them).
    let n_old = base.n_params;
    candidates
        .par_iter_mut()
        .filter(|c| opts.refuse_unidentified && c.accepted && !c.artefact)
        .for_each(|c| {
            // Where the check itself cannot run (the model fails next to its optimum) the
            // candidate keeps its verdict.
            if let Ok(Some(why)) = identify::check(dataset, profiles, c, n_old, &opts.fit) {
                c.accepted = false;
                c.refused = Some(why);
            }
        });
    candidates.sort_by(|a, b| a.delta_aic.total_cmp(&b.delta_aic));
    let mut indistinguishable = Vec::new();
    let mut distinguish = Vec::new();
    if let Some(best) = candidates.first().filter(|c| c.accepted) {
        let close: Vec<&Candidate> = candidates
            .iter()
            .filter(|c| c.delta_aic - best.delta_aic <= opts.indistinguishable_aic)
            .collect();
        if close.len() >= 2 {
            indistinguishable = close.iter().map(|c| c.effect.clone()).collect();
            for other in &close[1..] {
                distinguish.push(separating_measurement(
                    dataset, profiles, best, other, &opts.fit,
                ));
            }
        }
    }
    let best_accepted = candidates.iter().find(|c| c.accepted);
    let (verdict, suggested) = match best_accepted {
        Some(c) => (Verdict::Add, Some(c.effect.clone())),
        None if base.chi2_red <= opts.adequate_chi2_red && !residuals.systematic() => {
            (Verdict::Adequate, None)
        }
        None => (Verdict::Unexplained, None),
    };
    // Refused candidates that would have competed with the outcome (better AIC than it).
    let bar = best_accepted.map_or(f64::INFINITY, |c| c.delta_aic);
    let refused: Vec<&Candidate> = candidates
        .iter()
        .filter(|c| c.refused.is_some() && c.delta_aic < bar)
        .collect();
    let summary = summarise(&base, &residuals, verdict, best_accepted, &refused, opts);
    let best = best_accepted.or(candidates.first());
    let (verdict, suggested, summary) = crate::diagnose_guard::review(
        profiles,
        &base,
        &residuals,
        best,
        (verdict, suggested, summary),
    );
    Ok(Diagnosis {
        base,
        residuals,
        candidates,
        skipped,
        indistinguishable,
        distinguish,
        verdict,
        suggested,
        summary,
        evidence: opts.evidence,
    })
}

fn summarise(
    base: &Fit,
    res: &ResidualAnalysis,
    verdict: Verdict,
    best: Option<&Candidate>,
    refused: &[&Candidate],
    opts: &DiagnoseOptions,
) -> String {
    let model = base.effects.join(" + ");
    let mut s = match verdict {
        Verdict::Add => {
            let c = best.expect("add has a candidate");
            let e = &c.evidence;
            let scaled = match (e.scale > 1.0, c.scaled) {
                (false, _) => String::new(),
                (true, true) => format!(
                    " scaled for correlated residuals (LR / {:.2}; {:.1} counted independent)",
                    e.scale, e.delta_aic_independent
                ),
                (true, false) => format!(
                    " counted independent; {:.1} scaled for correlated residuals, LR / {:.2}",
                    e.delta_aic, e.scale
                ),
            };
            format!(
                "add `{}`: {} (delta AIC {:.1}{scaled}{}; chi2_red {:.3} -> {:.3})",
                c.effect,
                c.explanation,
                c.delta_aic,
                c.p_value
                    .map(|p| format!(", LR p = {p:.2e}"))
                    .unwrap_or_default(),
                base.chi2_red,
                c.fit.chi2_red
            )
        }
        Verdict::Adequate => format!(
            "adequate: `{model}` fits within the noise (chi2_red {:.3} <= {}), its residuals show \
             no systematic structure and no candidate effect is supported",
            base.chi2_red, opts.adequate_chi2_red
        ),
        // Only `diagnose_guard::review` gives this verdict, with its own summary.
        Verdict::Undetermined => "undetermined".to_string(),
        Verdict::Unexplained => format!(
            "unexplained: `{model}` misfits (chi2_red {:.3}{}) and no candidate effect explains it",
            base.chi2_red,
            if res.systematic() {
                ", systematic residuals"
            } else {
                ""
            }
        ),
    };
    if verdict != Verdict::Add && !res.regions.is_empty() {
        s.push_str("; where: ");
        let texts: Vec<&str> = res
            .regions
            .iter()
            .take(3)
            .map(|r| r.text.as_str())
            .collect();
        s.push_str(&texts.join("; "));
    }
    for c in refused {
        if let Some(why) = &c.refused {
            s.push_str(&format!("; `{}` refused: {why}", c.effect));
        }
    }
    if base.leaves_unit_interval {
        s.push_str(&format!(
            "; the profile of `{model}` leaves [0, 1] (c from {:.3} to {:.3})",
            base.min_c, base.max_c
        ));
    }
    s
}
