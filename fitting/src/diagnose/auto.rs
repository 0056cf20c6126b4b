//! The `--auto` loop: add the suggested effect, diagnose again, until `adequate` or
//! `unexplained`, keeping the error history.

use super::{DiagnoseOptions, Diagnosis, Verdict, diagnose_fitted};
use crate::data::Dataset;
use crate::engine::Starts;
use crate::fit::{Fit, FitError, effect_list, fit_with_starts};
use crate::problem::Measurement;
use continuum::Model;
use serde::Serialize;

/// One step of the `--auto` loop.
#[derive(Debug, Clone, Serialize)]
pub struct Step {
    /// The model's effects.
    pub effects: Vec<String>,
    /// Its `chi^2_red`.
    pub chi2_red: f64,
    /// Its RMSE.
    pub rmse: f64,
    /// Its AIC.
    pub aic: f64,
    /// The measurement model of its fit (flow used, boundary bins, layering).
    pub measurement: Measurement,
    /// The candidate added to reach this step (`None` for the first).
    pub added: Option<String>,
}

/// The `--auto` loop's outcome.
#[derive(Debug, Clone, Serialize)]
pub struct AutoDiagnosis {
    /// The error history, one step per model.
    pub steps: Vec<Step>,
    /// The diagnosis at each step.
    pub history: Vec<Diagnosis>,
}

impl AutoDiagnosis {
    /// The last diagnosis (its verdict is the final one).
    pub fn last(&self) -> &Diagnosis {
        self.history.last().expect("at least one step")
    }

    /// The final model's fit.
    pub fn final_fit(&self) -> &Fit {
        &self.last().base
    }

    /// The JSON document: the last diagnosis (see [`Diagnosis::to_json`]; `verdict` is the
    /// final one) with `steps` (`effects`, `chi2_red`, `rmse`, `aic`), `final` (the final fit)
    /// and `history` (the diagnosis at every step).
    pub fn to_json(&self) -> serde_json::Value {
        let mut v = self.last().to_json();
        v["steps"] = serde_json::to_value(&self.steps).unwrap_or_default();
        v["final"] = self.final_fit().to_json();
        v["history"] = serde_json::Value::Array(
            self.history
                .iter()
                .map(|d| {
                    serde_json::json!({
                        "effects": d.base.effects,
                        "verdict": d.verdict.as_str(),
                        "suggested": d.suggested,
                        "summary": d.summary,
                        "regions": d.residuals.regions,
                    })
                })
                .collect(),
        );
        v
    }
}

/// Diagnoses, adds the suggested effect, and repeats until the verdict is `adequate` or
/// `unexplained` (or the library is exhausted).
pub fn diagnose_auto(
    dataset: &Dataset,
    model: &Model,
    opts: &DiagnoseOptions,
) -> Result<AutoDiagnosis, FitError> {
    let profiles = dataset.profiles()?;
    let mut model = model.clone();
    crate::fit::announce_fit(&model, &opts.fit);
    let mut fit = fit_with_starts(dataset, &profiles, &model, &Starts::default(), &opts.fit)?;
    let mut steps = Vec::new();
    let mut history: Vec<Diagnosis> = Vec::new();
    let mut added: Option<String> = None;
    loop {
        steps.push(Step {
            effects: effect_list(&model),
            chi2_red: fit.chi2_red,
            rmse: fit.rmse,
            aic: fit.aic,
            measurement: fit.measurement,
            added: added.take(),
        });
        let d = diagnose_fitted(dataset, &profiles, &model, fit, opts)?;
        let next = match (&d.verdict, &d.suggested) {
            (Verdict::Add, Some(name)) => d.candidates.iter().find(|c| &c.effect == name).cloned(),
            _ => None,
        };
        history.push(d);
        let Some(c) = next else { break };
        added = Some(c.effect.clone());
        model = c.model;
        fit = c.fit;
    }
    Ok(AutoDiagnosis { steps, history })
}
