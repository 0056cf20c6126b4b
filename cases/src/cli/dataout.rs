//! `--out DIR` of `segflow fit` and `segflow diagnose`: the JSON document, each model's
//! profile and residuals as CSV ([`fitting::export`]) and the pictures in one folder, which
//! `segflow report DIR` turns into a page (docs/fitting.md, "Data out"):
//!
//! ```text
//! DIR/fit.json | DIR/diagnosis.json   the document `--json` prints
//! DIR/model_fit.csv                   segflow fit: the fitted model against the data
//! DIR/model_start.csv                 segflow diagnose: the model it started from
//! DIR/model_final.csv                 --auto: the final model (with the effects it added)
//! DIR/model_suggested.csv             without --auto: the accepted best candidate, if any
//! DIR/model_discovered.csv            --discover: the model with the discovered terms
//! DIR/plots/*.svg                     profiles, residual maps (and history.svg with --auto)
//! ```

use crate::fsutil::write_atomic;
use anyhow::Context;
use fitting::{Fit, Profiles};
use std::path::Path;

/// Writes `value` as pretty JSON to `path` (atomically).
pub(crate) fn write_json(path: &Path, value: &serde_json::Value) -> anyhow::Result<()> {
    let text = serde_json::to_string_pretty(value)?;
    write_atomic(path, format!("{text}\n").as_bytes())
        .with_context(|| format!("writing {}", path.display()))
}

/// Creates `dir` and its parents, naming it in the error.
pub(crate) fn make_dir(dir: &Path) -> anyhow::Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating folder {}", dir.display()))
}

/// Writes `DIR/NAME` as the model CSV of `fit`.
pub(crate) fn write_model(
    dir: &Path,
    name: &str,
    profiles: &Profiles,
    fit: &Fit,
) -> anyhow::Result<()> {
    let path = dir.join(name);
    fitting::export::write_model_csv(&path, profiles, fit)
        .with_context(|| format!("writing {}", path.display()))
}

/// The folder of `segflow fit --out DIR`.
pub(crate) fn write_fit(
    dir: &Path,
    profiles: &Profiles,
    height: f64,
    fit: &Fit,
) -> anyhow::Result<()> {
    make_dir(dir)?;
    write_json(&dir.join("fit.json"), &fit.to_json())?;
    write_model(dir, "model_fit.csv", profiles, fit)?;
    let plots = dir.join("plots");
    fitting::plot::write_fit_plots(&plots, profiles, height, fit)
        .with_context(|| format!("writing pictures into {}", plots.display()))?;
    Ok(())
}

/// The models of a diagnosis folder, each written as `model_<name>.csv`.
pub(crate) struct DiagnosisModels<'a> {
    /// The model the diagnosis started from.
    pub start: &'a Fit,
    /// The final model of `--auto`.
    pub final_fit: Option<&'a Fit>,
    /// The accepted best candidate of a single diagnosis.
    pub suggested: Option<&'a Fit>,
    /// The model with the terms `--discover` found.
    pub discovered: Option<&'a Fit>,
}

/// The data files of `segflow diagnose --out DIR` (the pictures are written by the caller).
pub(crate) fn write_diagnosis(
    dir: &Path,
    profiles: &Profiles,
    json: &serde_json::Value,
    models: &DiagnosisModels<'_>,
) -> anyhow::Result<()> {
    make_dir(dir)?;
    write_json(&dir.join("diagnosis.json"), json)?;
    write_model(dir, "model_start.csv", profiles, models.start)?;
    for (name, fit) in [
        ("model_final.csv", models.final_fit),
        ("model_suggested.csv", models.suggested),
        ("model_discovered.csv", models.discovered),
    ] {
        if let Some(f) = fit {
            write_model(dir, name, profiles, f)?;
        }
    }
    Ok(())
}
