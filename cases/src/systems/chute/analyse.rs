//! After the run: fit of the continuum model to the DEM dataset, the diagnosis with `--auto`,
//! and the segregation time three ways.
//!
//! 1. The source's model (section 4.2, eq. 4.7: `w ~ [beta + (1 - c) alpha]`, the library's
//!    `asymmetric` effect) is fitted to the DEM dataset and diagnosed with the automatic loop
//!    of [`fitting::diagnose_auto`], which adds missing effects until the verdict is
//!    `adequate` or `unexplained`.
//! 2. `t_S = R1 / v_S` asked of each fitted model (its own flux at the mixed state, any
//!    effects; [`fitting::fit::Predictions`]) with its propagated interval, and beside it the
//!    closed form (eqs. 4.8/4.9, `t_S = 1 / (k_D [beta + (1 - c) alpha] (1 - dbar) gbar)`)
//!    where the model lies inside it; also the closed form with the source's own Table 8
//!    values (`beta = 2.0`, `alpha = 2.1`, `k_D = 0.01`) at this flow's `c` and `gbar`.
//! 3. The onset from the 1D solver: the final model with its fitted parameters is solved from
//!    the DEM's initial profile, its IS(t) computed on the same bins and tracer as the DEM's,
//!    and the same saturating-exponential onset ([`super::onset`]) taken.
//! 4. The DEM's own onset from IS, RSD and 1 - M_L.

use super::binning::{Binning, Sample};
use super::onset::{ComparedOnsets, Onset, compared_onsets, model_onset, onset_time};
use continuum::Model;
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

/// A parameter with its error and interval, in the one shape of `fit.json` (see
/// [`fitting::fit::params_json`]).
pub type Param = fitting::fit::ParamEstimate;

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
    /// The source's model (`asymmetric`) fitted: parameters (by name, as in `fit.json`).
    #[serde(serialize_with = "fitting::fit::serialize_params")]
    pub seed_params: Vec<Param>,
    /// Its reduced chi^2.
    pub seed_chi2_red: f64,
    /// Its `t_S = R1 / v_S` [s] with interval (for the source's model the closed form).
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
    /// Final model's parameters (by name, as in `fit.json`).
    #[serde(serialize_with = "fitting::fit::serialize_params")]
    pub final_params: Vec<Param>,
    /// Final model's reduced chi^2.
    pub final_chi2_red: f64,
    /// Final verdict.
    pub final_verdict: String,
    /// Final diagnosis summary.
    pub final_summary: String,
    /// `t_S = R1 / v_S` of the final model, asked of the model itself [s].
    pub final_t_s: fitting::fit::Prediction,
    /// The source's closed form with the final model's parameters, where the model lies
    /// inside it (`None`: an effect outside eqs. 4.8/4.9).
    pub final_t_s_closed_form: Option<fitting::fit::Prediction>,
    /// `t_S` from the source's Table 8 parameters at this flow [s].
    pub table8_t_s: f64,
    /// Onset of the source's fitted model's IS(t) from the 1D solver.
    pub seed_model_onset: Option<Onset>,
    /// Onset of the final model's IS(t) from the 1D solver.
    pub model_onset: Option<Onset>,
    /// The DEM's onsets.
    pub dem_onset: DemOnsets,
    /// The DEM's and the final model's onsets on the bins and times the final fit compared.
    pub compared_onset: Option<ComparedOnsets>,
    /// `k_D` implied by the data (fitted by `diffusion_scale`, if added).
    pub k_d: Option<Param>,
    /// The measurement model of the final fit (flow used, boundary bins, layering term).
    pub measurement: fitting::Measurement,
    /// Bins compared with the data / all bins.
    pub bins_compared: (usize, usize),
    /// The error history of the automatic diagnosis (one step per model).
    pub steps: Vec<fitting::diagnose::Step>,
    /// RMSE of `c` of the final model.
    pub final_rmse: f64,
    /// Root mean square of the stated errors over the values it compares: the RMSE a model
    /// within the noise reaches.
    pub final_rms_err: f64,
    /// Measurement artefacts the diagnosis named (accepted or not), with `delta AIC`.
    pub artefacts: Vec<(String, f64, bool)>,
    /// Like-for-like onset: DEM `t_95` of IS over the model's `t_95` (1D solver).
    pub onset_ratio: Option<f64>,
    /// The final model's `t_S = R1 / v_S` over the DEM's `t_95` of IS (the field keeps its
    /// name; for a model inside eqs. 4.8/4.9 it is the closed form).
    pub closed_form_over_dem: Option<f64>,
    /// The width study: the final model refitted on each width's dataset.
    pub width_study: Vec<WidthFit>,
    /// Direct measurements against the fitted model.
    pub direct: Option<DirectCompare>,
}

/// Direct measurements (dataset columns `w_s`, `D_msd`, `p`, `I`), averaged over the compared
/// bins and the last two thirds of the record, against the fitted model.
#[derive(Debug, Clone, Serialize)]
pub struct DirectCompare {
    /// Measured segregation velocity of the small species [m/s, positive downward].
    pub w_s: f64,
    /// Its standard error from the scatter of the rows averaged [m/s].
    pub w_s_err: f64,
    /// The final model's segregation-velocity scale at `c_mean`, `R1 / t_S` [m/s].
    pub w_fit: Option<f64>,
    /// Measured diffusivity from the mean-square displacement [m^2/s].
    pub d_msd: f64,
    /// The final model's `D0 = k_D R1^2 gbar` [m^2/s].
    pub d_fit: f64,
    /// Mean pressure [Pa] and inertial number.
    pub p: f64,
    /// Mean inertial number.
    pub inertial: f64,
}

fn direct_compare(
    dataset: &fitting::Dataset,
    fit: &fitting::Fit,
    gbar: f64,
) -> Option<DirectCompare> {
    let t_end = dataset.rows.iter().map(|r| r.t).fold(0.0, f64::max);
    let nb = dataset.profiles().ok()?.n_bins();
    let w = dataset.height / nb as f64;
    let rows: Vec<&fitting::Row> = dataset
        .rows
        .iter()
        .filter(|r| {
            let k = ((r.y / w) as usize).min(nb - 1);
            r.t >= t_end / 3.0 && fit.observed_bins.contains(&k)
        })
        .collect();
    let col = |name: &str| -> Option<Vec<f64>> { rows.iter().map(|r| r.get(name)).collect() };
    let ws = col("w_s")?;
    let dm = col("D_msd")?;
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
    let w_s = mean(&ws);
    let w_s_err = (ws.iter().map(|x| (x - w_s).powi(2)).sum::<f64>()
        / (ws.len().max(2) - 1) as f64
        / ws.len().max(1) as f64)
        .sqrt();
    let r1 = 0.5 * dataset.d_small;
    let k_d = fit.k_d().ok()?;
    Some(DirectCompare {
        w_s,
        w_s_err,
        w_fit: fit.predictions.t_S.value.map(|t| r1 / t),
        d_msd: mean(&dm),
        d_fit: k_d * r1 * r1 * gbar,
        p: col("p").map(|v| mean(&v)).unwrap_or(f64::NAN),
        inertial: col("I").map(|v| mean(&v)).unwrap_or(f64::NAN),
    })
}

/// One width of the width study.
#[derive(Debug, Clone, Serialize)]
pub struct WidthFit {
    /// Bin width in large diameters (nominal).
    pub width: f64,
    /// Bins.
    pub bins: usize,
    /// Bins compared (boundary layers left out).
    pub compared: usize,
    /// Median `c_err` of the fitted rows.
    pub median_c_err: f64,
    /// `chi2_red` of the final model refitted.
    pub chi2_red: Option<f64>,
    /// Its RMSE.
    pub rmse: Option<f64>,
    /// Why the refit failed, if it did.
    pub error: Option<String>,
}

fn params_of(fit: &fitting::Fit) -> Vec<Param> {
    fit.params.clone()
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
    study: &[(f64, fitting::Dataset)],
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
        &final_fit.measurement,
    )
    .ok();
    let seed_model_onset = model_onset(
        dataset,
        &seed_model(),
        &seed_fit.values(),
        binning,
        t_end.max(1e-3),
        &seed_fit.measurement,
    )
    .ok();
    // The width study: the final model (effects and measurement) refitted on each width.
    let width_study: Vec<WidthFit> = study
        .iter()
        .map(|(w, ds)| {
            let pr = ds.profiles().ok();
            let bins = pr.as_ref().map(|p| p.n_bins()).unwrap_or(0);
            let median_c_err = {
                let mut e: Vec<f64> = ds
                    .rows
                    .iter()
                    .filter(|r| r.t > 0.0)
                    .map(|r| r.c_err)
                    .collect();
                e.sort_by(f64::total_cmp);
                e.get(e.len() / 2).copied().unwrap_or(f64::NAN)
            };
            let mut fo = opts.fit.clone();
            fo.measurement = final_fit.measurement;
            match fitting::fit_model(ds, &final_model, &fo) {
                Ok(f) => WidthFit {
                    width: *w,
                    bins,
                    compared: f.observed_bins.len(),
                    median_c_err,
                    chi2_red: Some(f.chi2_red),
                    rmse: Some(f.rmse),
                    error: None,
                },
                Err(e) => WidthFit {
                    width: *w,
                    bins,
                    compared: 0,
                    median_c_err,
                    chi2_red: None,
                    rmse: None,
                    error: Some(e.to_string()),
                },
            }
        })
        .collect();
    let dem_on = dem_onsets(samples);
    let onset_ratio = match (&dem_on.is, &final_onset) {
        (Some(d), Some(m)) if m.t95 > 0.0 => Some(d.t95 / m.t95),
        _ => None,
    };
    let closed_form_over_dem = match (&dem_on.is, final_fit.predictions.t_S.value) {
        (Some(d), Some(t)) if d.t95 > 0.0 => Some(t / d.t95),
        _ => None,
    };
    // Artefacts: those added on the way (with the delta AIC that added them), then the final
    // diagnosis's artefact candidates.
    let mut artefacts: Vec<(String, f64, bool)> = Vec::new();
    for (d, next) in auto.history.iter().zip(auto.steps.iter().skip(1)) {
        if let Some(name) = &next.added
            && let Some(c) = d
                .candidates
                .iter()
                .find(|c| &c.effect == name && c.artefact)
        {
            artefacts.push((format!("{name} (added)"), c.delta_aic, true));
        }
    }
    for c in auto.last().candidates.iter().filter(|c| c.artefact) {
        artefacts.push((
            format!("{} (final candidate)", c.effect),
            c.delta_aic,
            c.accepted,
        ));
    }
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
    let k_d = final_fit.param("k_D").cloned();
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
        final_t_s_closed_form: final_fit
            .predictions
            .closed_form
            .as_ref()
            .map(|c| c.t_S.clone()),
        table8_t_s,
        seed_model_onset,
        model_onset: final_onset,
        dem_onset: dem_on,
        compared_onset: dataset
            .profiles()
            .ok()
            .map(|p| compared_onsets(&p, final_fit, binning.tracer_small, binning.tracer_mean)),
        k_d,
        measurement: final_fit.measurement,
        bins_compared: (final_fit.observed_bins.len(), binning.bins),
        steps: auto.steps.clone(),
        final_rmse: final_fit.rmse,
        final_rms_err: final_fit.rms_err,
        artefacts,
        onset_ratio,
        closed_form_over_dem,
        width_study,
        direct: direct_compare(dataset, final_fit, gbar),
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
    s.push_str(&format!("  {}\n", a.final_summary));
    s.push_str(&format!(
        "  measurement: {} flow, boundary-layer bins {} ({} of {} bins compared){}; RMSE of c = {:.4}\n",
        match a.measurement.flow {
            fitting::FlowUse::Mean => "time-mean",
            fitting::FlowUse::Measured => "measured time-dependent",
        },
        match a.measurement.boundary {
            fitting::BoundaryUse::Exclude => "left out",
            fitting::BoundaryUse::Include => "compared",
            fitting::BoundaryUse::Offsets => "compared with free offsets",
        },
        a.bins_compared.0,
        a.bins_compared.1,
        if a.measurement.layering { ", layering term" } else { "" },
        a.final_rmse
    ));
    s.push_str(&format!(
        "  the stated errors over the compared values: RMS {:.4}, the RMSE a model within the \
         noise reaches{}\n",
        a.final_rms_err,
        if a.final_rmse <= 1.1 * a.final_rms_err {
            " (this RMSE is at that floor: lower it with less noise (wider bins, replicas), \
             not with another effect)"
        } else {
            ""
        }
    ));
    s.push_str("  error history (diagnose --auto):\n");
    for (i, st) in a.steps.iter().enumerate() {
        s.push_str(&format!(
            "    step {i}: [{}]{}{} chi2_red = {:.2}, RMSE = {:.4}, AIC = {:.1}{}\n",
            st.effects.join(", "),
            if st.measurement.flow == fitting::FlowUse::Measured {
                " measured flow"
            } else {
                ""
            },
            if st.measurement.layering {
                " +layering"
            } else {
                ""
            },
            st.chi2_red,
            st.rmse,
            st.aic,
            st.added
                .as_ref()
                .map(|a| format!("  (added {a})"))
                .unwrap_or_default()
        ));
    }
    if !a.artefacts.is_empty() {
        s.push_str("  measurement artefacts tried:\n");
        for (n, d, acc) in &a.artefacts {
            s.push_str(&format!(
                "    {n}: delta AIC {d:.1}{}\n",
                if *acc {
                    ", meets the acceptance rule"
                } else {
                    ""
                }
            ));
        }
    }
    if !a.width_study.is_empty() {
        s.push_str("  width study (final model refitted):\n");
        for w in &a.width_study {
            match (w.chi2_red, w.rmse) {
                (Some(c), Some(r)) => s.push_str(&format!(
                    "    {:.2} d_l: {} bins ({} compared), median c_err {:.4}: chi2_red = {c:.2}, RMSE = {r:.4}\n",
                    w.width, w.bins, w.compared, w.median_c_err
                )),
                _ => s.push_str(&format!(
                    "    {:.2} d_l: {} bins: refit failed ({})\n",
                    w.width,
                    w.bins,
                    w.error.as_deref().unwrap_or("?")
                )),
            }
        }
    }
    if let Some(d) = &a.direct {
        s.push_str(&format!(
            "  direct measurements (compared bins, last two thirds of the record):\n    \
             segregation velocity of the small spheres w_s = {:.2e} +- {:.1e} m/s, the final \
             model's scale R1 / t_S = {}\n    diffusivity from the mean-square displacement \
             D_msd = {:.2e} m^2/s, the final model's D0 = k_D R1^2 gbar = {:.2e} m^2/s \
             (ratio {:.2})\n    pressure {:.0} Pa, inertial number I = {:.3}\n",
            d.w_s,
            d.w_s_err,
            d.w_fit
                .map(|w| format!("{w:.2e} m/s"))
                .unwrap_or_else(|| "undefined".into()),
            d.d_msd,
            d.d_fit,
            d.d_msd / d.d_fit,
            d.p,
            d.inertial
        ));
    }
    s.push('\n');
    s.push_str("segregation time:\n");
    s.push_str(&format!(
        "  t_S closed form, source's model fitted : {}\n",
        pred(&a.seed_t_s)
    ));
    s.push_str(&format!(
        "  t_S = R1/v_S of the final model        : {}\n",
        pred(&a.final_t_s)
    ));
    s.push_str(&format!(
        "  t_S closed form, final model           : {}\n",
        a.final_t_s_closed_form
            .as_ref()
            .map(pred)
            .unwrap_or_else(|| "does not apply (an effect outside eqs. 4.8/4.9)".into())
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
    if let Some(r) = a.onset_ratio {
        s.push_str(&format!(
            "  like for like (t_95 of IS on both sides): DEM / final model = {r:.2}\n"
        ));
    }
    if let Some(c) = &a.compared_onset {
        s.push_str(&format!(
            "  on the {} compared bins and {} profile times (boundary layers left out, both from the profiles): DEM {}, final model {}",
            c.bins,
            c.times,
            onset(&c.dem),
            onset(&c.model)
        ));
        if let (Some(m), Some(d)) = (&c.model, &c.dem) {
            s.push_str(&format!(", model / DEM = {:.2}", m.t95 / d.t95));
        }
        s.push('\n');
    }
    if let Some(r) = a.closed_form_over_dem {
        s.push_str(&format!(
            "  t_S (R1/v_S) of the final model / DEM t_95 = {r:.3}: t_S is the time for the \
             segregation velocity to carry a sphere one small radius, not an onset, so the \
             ratio is not 1; the 1D solver's t_95 is the like-for-like number\n"
        ));
    }
    s.push_str("  (the source: 6.0 s DEM against 7.2 s theory)\n");
    s
}
