//! After the run: fit of the continuum model to the DEM dataset, the diagnosis with `--auto`,
//! and the segregation time three ways.
//!
//! 1. The source's model (section 4.2, eq. 4.7: `w ~ [beta + (1 - c) alpha]`, the library's
//!    `asymmetric` effect) is fitted to the DEM dataset and diagnosed with the automatic loop
//!    of [`fitting::diagnose_auto`], which adds missing effects until the verdict is
//!    `adequate` or `unexplained`.
//! 2. `t_S` from the closed form (eqs. 4.8/4.9, `t_S = 1 / (k_D [beta + (1 - c) alpha]
//!    (1 - dbar) gbar)`) with the fitted parameters and their propagated interval
//!    ([`fitting::fit::Predictions`]); also with the source's own Table 8 values
//!    (`beta = 2.0`, `alpha = 2.1`) at this flow's `c` and `gbar`.
//! 3. The onset from the 1D solver: the final model with its fitted parameters is solved from
//!    the DEM's initial profile, its IS(t) computed on the same bins and tracer as the DEM's,
//!    and the same saturating-exponential onset ([`super::onset`]) taken.
//! 4. The DEM's own onset from IS, RSD and 1 - M_L.

use super::onset::{Onset, onset_time};
use super::record::{Binning, Sample};
use continuum::Model;
use fitting::problem::Forward;
use fitting::{AutoDiagnosis, DiagnoseOptions};
use serde::Serialize;

/// The source's fitted parameters of Tables 7 and 8.
pub const SEED_BETA: f64 = 2.0;
/// The source's `alpha` of Tables 7 and 8.
pub const SEED_ALPHA: f64 = 2.1;

/// Why the analysis failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum AnalysisError {
    /// Fitting or diagnosis failed.
    #[error("fit/diagnosis: {0}")]
    Fit(#[from] fitting::FitError),
    /// The model could not be built.
    #[error("model: {0}")]
    Model(#[from] continuum::ModelError),
    /// The dataset is not valid.
    #[error("dataset: {0}")]
    Data(#[from] fitting::DataError),
    /// The 1D solver failed.
    #[error("1D solver: {0}")]
    Solve(String),
}

/// Onset times of the DEM indices.
#[derive(Debug, Clone, Serialize)]
pub struct DemOnsets {
    /// From IS.
    pub is: Option<Onset>,
    /// From RSD.
    pub rsd: Option<Onset>,
    /// From 1 - M_L.
    pub one_minus_lacey: Option<Onset>,
}

/// A parameter with its interval, for the summary.
#[derive(Debug, Clone, Serialize)]
pub struct Param {
    /// Name.
    pub name: String,
    /// Value.
    pub value: f64,
    /// 95 % interval.
    pub ci95: Option<[f64; 2]>,
}

/// The whole post-run analysis.
#[derive(Debug, Clone, Serialize)]
pub struct Analysis {
    /// Depth- and time-averaged shear rate of the flow phase after spin-up [1/s].
    pub gbar: f64,
    /// Mean streamwise velocity after spin-up [m/s].
    pub u_avg: f64,
    /// Small-species volume fraction `c` used in `t_S`.
    pub c_mean: f64,
    /// Size ratio `dbar = d_small / d_large`.
    pub dbar: f64,
    /// The source's model (`asymmetric`) fitted: parameters.
    pub seed_params: Vec<Param>,
    /// Its reduced chi^2.
    pub seed_chi2_red: f64,
    /// Its closed-form `t_S` [s] with interval.
    pub seed_t_s: fitting::fit::Prediction,
    /// The diagnosis verdict on the source's model.
    pub seed_verdict: String,
    /// Where the source's model fails (residual regions, in words).
    pub seed_failures: Vec<String>,
    /// The summary sentence of the diagnosis of the source's model.
    pub seed_summary: String,
    /// Effects the automatic diagnosis added.
    pub added_effects: Vec<String>,
    /// Final model's effects.
    pub final_effects: Vec<String>,
    /// Final model's parameters.
    pub final_params: Vec<Param>,
    /// Final model's reduced chi^2.
    pub final_chi2_red: f64,
    /// Final verdict.
    pub final_verdict: String,
    /// Final diagnosis summary.
    pub final_summary: String,
    /// Closed-form `t_S` of the final model [s].
    pub final_t_s: fitting::fit::Prediction,
    /// `t_S` from the source's Table 8 parameters at this flow [s].
    pub table8_t_s: f64,
    /// Onset of the source's fitted model's IS(t) from the 1D solver.
    pub seed_model_onset: Option<Onset>,
    /// Onset of the final model's IS(t) from the 1D solver.
    pub model_onset: Option<Onset>,
    /// The DEM's onsets.
    pub dem_onset: DemOnsets,
    /// `k_D` implied by the data (fitted by `diffusion_scale`, if added).
    pub k_d: Option<Param>,
}

fn params_of(fit: &fitting::Fit) -> Vec<Param> {
    fit.params
        .iter()
        .map(|p| Param {
            name: p.name.clone(),
            value: p.value,
            ci95: p.ci95,
        })
        .collect()
}

/// The seed's model: `linear` plus `asymmetric` (`w ~ beta + alpha (1 - c)`).
pub fn seed_model() -> Model {
    Model::from_names(&["asymmetric"]).expect("library effect")
}

/// Onsets of the DEM indices.
pub fn dem_onsets(samples: &[Sample]) -> DemOnsets {
    let t: Vec<f64> = samples.iter().map(|s| s.t).collect();
    let of = |f: fn(&Sample) -> f64| {
        let y: Vec<f64> = samples.iter().map(f).collect();
        onset_time(&t, &y).ok()
    };
    DemOnsets {
        is: of(|s| s.is),
        rsd: of(|s| s.rsd),
        one_minus_lacey: of(|s| s.one_minus_lacey),
    }
}

/// IS of bin values `c` for the binning's tracer.
fn index_of(c: &[f64], tracer_small: bool, tracer_mean: f64) -> f64 {
    let tr: Vec<f64> = if tracer_small {
        c.to_vec()
    } else {
        c.iter().map(|v| 1.0 - v).collect()
    };
    dem::fields::measures::intensity_of_segregation(&tr, tracer_mean).unwrap_or(f64::NAN)
}

/// Onset of the model's IS(t) from the 1D solver, on the dataset's bins and initial profile.
pub fn model_onset(
    dataset: &fitting::Dataset,
    model: &Model,
    params: &[f64],
    binning: &Binning,
    t_end: f64,
) -> Result<Onset, AnalysisError> {
    let profiles = dataset.profiles()?;
    let mut fw = fitting::ContinuumForward::new(
        model.clone(),
        dataset,
        &profiles,
        continuum::SolverOptions::default(),
    );
    let n = 200;
    fw.times = (1..=n).map(|k| t_end * k as f64 / n as f64).collect();
    let out = fw.evaluate(params).map_err(AnalysisError::Solve)?;
    let mut t = vec![0.0];
    t.extend(fw.times.iter().copied());
    let mut is = vec![index_of(
        &profiles.c[0],
        binning.tracer_small,
        binning.tracer_mean,
    )];
    is.extend(
        out.c
            .iter()
            .map(|c| index_of(c, binning.tracer_small, binning.tracer_mean)),
    );
    onset_time(&t, &is).map_err(|e| AnalysisError::Solve(e.to_string()))
}

/// Mean shear rate and velocity after spin-up: the samples after the first third of the run
/// (Fig. 42 of the source averages the fluctuating shear rate in the same way).
pub fn flow_means(samples: &[Sample]) -> (f64, f64) {
    let t_end = samples.last().map(|s| s.t).unwrap_or(0.0);
    let late: Vec<&Sample> = samples.iter().filter(|s| s.t >= t_end / 3.0).collect();
    let n = late.len().max(1) as f64;
    (
        late.iter().map(|s| s.gamma_dot).sum::<f64>() / n,
        late.iter().map(|s| s.u_mean).sum::<f64>() / n,
    )
}

/// Runs the whole analysis; returns it with the diagnosis (for its JSON).
pub fn analyse(
    dataset: &fitting::Dataset,
    samples: &[Sample],
    binning: &Binning,
    opts: &DiagnoseOptions,
) -> Result<(Analysis, AutoDiagnosis), AnalysisError> {
    let auto = fitting::diagnose_auto(dataset, &seed_model(), opts)?;
    let first = &auto.history[0];
    let seed_fit = &first.base;
    let final_fit = auto.final_fit();
    let final_names: Vec<&str> = final_fit
        .effects
        .iter()
        .map(|s| s.as_str())
        .filter(|s| *s != "linear")
        .collect();
    let final_model = Model::from_names(&final_names)?;
    let t_end = samples.last().map(|s| s.t).unwrap_or(1.0);
    let final_onset = model_onset(
        dataset,
        &final_model,
        &final_fit.values(),
        binning,
        t_end.max(1e-3),
    )
    .ok();
    let seed_model_onset = model_onset(
        dataset,
        &seed_model(),
        &seed_fit.values(),
        binning,
        t_end.max(1e-3),
    )
    .ok();
    let (gbar, u_avg) = flow_means(samples);
    let dbar = dataset.d_small / dataset.d_large;
    let c = dataset.c_mean;
    let table8_t_s = 1.0
        / (continuum::model::DEFAULT_K_D
            * (SEED_BETA + (1.0 - c) * SEED_ALPHA)
            * (1.0 - dbar)
            * gbar);
    let seed_names: Vec<String> = seed_fit.effects.clone();
    let added: Vec<String> = final_fit
        .effects
        .iter()
        .filter(|e| !seed_names.contains(e))
        .cloned()
        .collect();
    let k_d = final_fit.param("k_D").map(|p| Param {
        name: p.name.clone(),
        value: p.value,
        ci95: p.ci95,
    });
    let analysis = Analysis {
        gbar,
        u_avg,
        c_mean: c,
        dbar,
        seed_params: params_of(seed_fit),
        seed_chi2_red: seed_fit.chi2_red,
        seed_t_s: seed_fit.predictions.t_S.clone(),
        seed_verdict: first.verdict.as_str().to_string(),
        seed_failures: first
            .residuals
            .regions
            .iter()
            .map(|r| r.text.clone())
            .collect(),
        seed_summary: first.summary.clone(),
        added_effects: added,
        final_effects: final_fit.effects.clone(),
        final_params: params_of(final_fit),
        final_chi2_red: final_fit.chi2_red,
        final_verdict: auto.last().verdict.as_str().to_string(),
        final_summary: auto.last().summary.clone(),
        final_t_s: final_fit.predictions.t_S.clone(),
        table8_t_s,
        seed_model_onset,
        model_onset: final_onset,
        dem_onset: dem_onsets(samples),
        k_d,
    };
    Ok((analysis, auto))
}

/// A readable summary of the run and its analysis.
pub fn summary_text(a: &Analysis) -> String {
    let mut s = String::new();
    let ci = |c: &Option<[f64; 2]>| match c {
        Some([lo, hi]) => format!("[{lo:.3}, {hi:.3}]"),
        None => "(no interval)".to_string(),
    };
    let pred = |p: &fitting::fit::Prediction| match (p.value, p.ci95) {
        (Some(v), Some([lo, hi])) => format!("{v:.2} s  (95 %: {lo:.2} .. {hi:.2} s)"),
        (Some(v), None) => format!("{v:.2} s"),
        _ => "undefined (no net segregation)".to_string(),
    };
    let onset = |o: &Option<Onset>| match o {
        Some(o) => format!(
            "{:.2} +- {:.2} s{}{}",
            o.t95,
            o.t95_err,
            if o.within_record {
                ""
            } else {
                "  (beyond the record: extrapolated)"
            },
            if o.significant {
                ""
            } else {
                "  (change not significant)"
            }
        ),
        None => "not fitted".to_string(),
    };
    s.push_str(&format!(
        "flow after spin-up: gbar = {:.2} 1/s, U_avg = {:.3} m/s, c = {:.3}, dbar = {:.3}\n\n",
        a.gbar, a.u_avg, a.c_mean, a.dbar
    ));
    s.push_str("the source's model (beta + alpha (1 - c)) fitted to the DEM profiles:\n");
    for p in &a.seed_params {
        s.push_str(&format!(
            "  {:<8} = {:>9.3}  95 % {}\n",
            p.name,
            p.value,
            ci(&p.ci95)
        ));
    }
    s.push_str(&format!(
        "  chi2_red = {:.2}, verdict: {}\n",
        a.seed_chi2_red, a.seed_verdict
    ));
    if a.seed_failures.is_empty() {
        s.push_str("  no region of systematic misfit\n");
    } else {
        s.push_str("  where it fails:\n");
        for f in &a.seed_failures {
            s.push_str(&format!("    - {f}\n"));
        }
    }
    s.push_str(&format!("  {}\n\n", a.seed_summary));
    if a.added_effects.is_empty() {
        s.push_str("the diagnosis added no effect\n");
    } else {
        s.push_str(&format!(
            "the diagnosis added: {}\n",
            a.added_effects.join(", ")
        ));
    }
    s.push_str(&format!(
        "final model [{}]: chi2_red = {:.2}, verdict: {}\n",
        a.final_effects.join(", "),
        a.final_chi2_red,
        a.final_verdict
    ));
    for p in &a.final_params {
        s.push_str(&format!(
            "  {:<8} = {:>9.4}  95 % {}\n",
            p.name,
            p.value,
            ci(&p.ci95)
        ));
    }
    s.push_str(&format!("  {}\n\n", a.final_summary));
    s.push_str("segregation time:\n");
    s.push_str(&format!(
        "  t_S closed form, source's model fitted : {}\n",
        pred(&a.seed_t_s)
    ));
    s.push_str(&format!(
        "  t_S closed form, final model           : {}\n",
        pred(&a.final_t_s)
    ));
    s.push_str(&format!(
        "  t_S closed form, Table 8 beta, alpha   : {:.2} s\n",
        a.table8_t_s
    ));
    s.push_str(&format!(
        "  onset of IS, 1D solver (source's model): {}\n",
        onset(&a.seed_model_onset)
    ));
    s.push_str(&format!(
        "  onset of IS, 1D solver (final model)   : {}\n",
        onset(&a.model_onset)
    ));
    s.push_str(&format!(
        "  onset of IS, DEM                       : {}\n",
        onset(&a.dem_onset.is)
    ));
    s.push_str(&format!(
        "  onset of RSD, DEM                      : {}\n",
        onset(&a.dem_onset.rsd)
    ));
    s.push_str(&format!(
        "  onset of 1 - M_L, DEM                  : {}\n",
        onset(&a.dem_onset.one_minus_lacey)
    ));
    s.push_str("  (the source: 6.0 s DEM against 7.2 s theory)\n");
    s
}
