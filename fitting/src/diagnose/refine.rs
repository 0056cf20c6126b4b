//! The staged refinement of the candidates: every candidate is fitted on the coarse model,
//! and only those that can still compete are refined on the full model.

use super::{Candidate, DiagnoseOptions};
use crate::data::{Dataset, Profiles};
use crate::engine::Starts;
use crate::fit::{Fit, FitError, FitOptions, fit_with_starts};
use rayon::prelude::*;

impl Candidate {
    /// The candidate `(effect, explanation)` refitted as `fit` of `model`, `(artefact,
    /// measurement)`, judged against the base fit ([`judge`]).
    pub(super) fn judged(
        (effect, explanation): (String, String),
        fit: Fit,
        model: continuum::Model,
        (artefact, measurement): (bool, crate::problem::Measurement),
        base: &Fit,
        opts: &DiagnoseOptions,
    ) -> Candidate {
        let evidence = crate::evidence::compare(base, &fit);
        let mut c = Candidate {
            effect,
            explanation,
            delta_aic: f64::NAN,
            p_value: None,
            evidence,
            scaled: false,
            lr: evidence.lr,
            df: evidence.df,
            accepted: false,
            fit,
            model,
            artefact,
            measurement,
            refused: None,
        };
        apply_rule(&mut c, evidence, opts);
        c
    }
}

/// Sets a candidate's statistics from its fit: its evidence against the base fit (both
/// readings, [`crate::evidence`]), the `delta AIC` and p-value by the rule and the acceptance
/// rule (for the first refits and after a refinement).
pub(super) fn judge(c: &mut Candidate, base: &Fit, opts: &DiagnoseOptions) {
    apply_rule(c, crate::evidence::compare(base, &c.fit), opts);
}

/// The candidate's statistics from its evidence `e` by the options' rule.
fn apply_rule(c: &mut Candidate, e: crate::evidence::Evidence, opts: &DiagnoseOptions) {
    (c.delta_aic, c.p_value) = e.by(opts.evidence);
    c.scaled = e.scaled_by(opts.evidence);
    (c.lr, c.df) = (e.lr, e.df);
    c.evidence = e;
    c.accepted = opts.accepts(c.delta_aic, c.p_value);
}

/// Refines on the full model the candidates (fitted on the coarse model only) that can still
/// matter, and leaves the others at their coarse minimum.
///
/// A candidate at its coarse minimum has `chi2_0`, the full model's `chi^2` there: refining
/// only lowers it (Levenberg-Marquardt accepts descending steps only), and by about the
/// Gauss-Newton predicted decrease `g` ([`Fit::predicted_decrease`]). Its refined `delta AIC`
/// is then at most `delta AIC_0` and taken to be at least the optimistic
/// `delta AIC_0 - 5 g - 4` (the nonlinearity: on the LIGGGHTS datasets the actual decrease
/// was up to 4.3 times `g` where the coarse minimum lies far from the full one). A candidate is
/// refined when its optimistic value is within the indistinguishability window of the
/// smallest `delta AIC_0` (so the best candidate, those within the window of it and their
/// order are those of refining them all); and, where the best refined candidate is not
/// accepted, every candidate whose optimistic value passes the acceptance threshold (so the
/// first accepted one is the same). The others keep their statistics at the coarse minimum:
/// an upper bound of their `delta AIC`, reported with `refined = false`.
pub(super) fn refine_competitors(
    dataset: &Dataset,
    profiles: &Profiles,
    base: &Fit,
    candidates: &mut Vec<Candidate>,
    skipped: &mut Vec<(String, String)>,
    opts: &DiagnoseOptions,
) {
    // The predicted decrease is of chi^2: it scales as the likelihood ratio does.
    let scale = |c: &Candidate| if c.scaled { c.evidence.scale } else { 1.0 };
    let optimistic = |c: &Candidate| c.delta_aic - 5.0 * c.fit.predicted_decrease / scale(c) - 4.0;
    let mut failed: Vec<usize> = Vec::new();
    loop {
        let best_upper = candidates
            .iter()
            .enumerate()
            .filter(|(i, _)| !failed.contains(i))
            .map(|(_, c)| c.delta_aic)
            .fold(f64::INFINITY, f64::min);
        let first_refined_accepted = candidates
            .iter()
            .enumerate()
            .filter(|(i, c)| c.fit.refined && !failed.contains(i))
            .min_by(|a, b| a.1.delta_aic.total_cmp(&b.1.delta_aic))
            .map(|(_, c)| c.accepted);
        let todo: Vec<usize> = candidates
            .iter()
            .enumerate()
            .filter(|(i, c)| {
                !c.fit.refined
                    && !failed.contains(i)
                    && (optimistic(c) <= best_upper + opts.indistinguishable_aic
                        || (first_refined_accepted == Some(false)
                            && optimistic(c) <= opts.accept_delta_aic))
            })
            .map(|(i, _)| i)
            .collect();
        if todo.is_empty() {
            break;
        }
        let refits: Vec<Result<Fit, FitError>> = todo
            .par_iter()
            .map(|&i| {
                let c = &candidates[i];
                let mut o = FitOptions {
                    measurement: c.measurement,
                    ..opts.fit.clone()
                };
                o.engine.stages = crate::engine::Stages::Refine;
                let starts = Starts {
                    informed: c.fit.seeds.clone(),
                    screen_only: None,
                };
                fit_with_starts(dataset, profiles, &c.model, &starts, &o).map(|mut f| {
                    // The refinement's cost adds to the coarse stage's.
                    f.evaluations += c.fit.evaluations;
                    f.coarse_evaluations += c.fit.coarse_evaluations;
                    f
                })
            })
            .collect();
        for (&i, r) in todo.iter().zip(refits) {
            match r {
                Ok(f) => {
                    candidates[i].fit = f;
                    judge(&mut candidates[i], base, opts);
                }
                Err(e) => {
                    skipped.push((candidates[i].effect.clone(), format!("refit failed: {e}")));
                    failed.push(i);
                }
            }
        }
    }
    // A failed refinement is reported as skipped, as a failed fit is.
    let mut i = 0;
    candidates.retain(|_| {
        i += 1;
        !failed.contains(&(i - 1))
    });
}
