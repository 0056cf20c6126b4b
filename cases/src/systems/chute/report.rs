//! The end of a chute run: the realisations' datasets (replicas combined) -> fit and
//! diagnosis ([`super::analyse`]) -> result files and the summary:
//!
//! ```text
//! OUT/fit.json         the source's model fitted (parameters, intervals, t_S)
//! OUT/diagnosis.json   the automatic diagnosis (every step, final model, verdict), and under
//!                      `seed_diagnosis` the full diagnosis of the source's model (candidates)
//! OUT/model_source.csv the source's model against the DEM profiles, and its residuals
//! OUT/model_final.csv  the same for the final model (with the effects the diagnosis added);
//!                      columns t_s, y_m, c, c_err, c_model, residual, ... (fitting::export)
//! OUT/plots/*.svg      indices and onset fits, shear rate; c profiles DEM vs both models,
//!                      the residual maps of both, the error history (fitting::plot)
//! OUT/summary.json     the summary (flow, parameters, t_S three ways, DEM onsets, run facts;
//! OUT/summary.txt      written by the framework)
//! ```

use super::ChuteError;
use super::analyse::{self, Analysis};
use super::binning::Sample;
use super::case::ChuteCase;
use super::onset::Onset;
use super::plot::{Plot, Series, colour};
use super::record::{RecorderState, build_dataset};
use super::replicas::{self, MIN_REPLICAS_FOR_SCATTER, combine_replicas, held_out_chi2, median};
use crate::fsutil::write_atomic;
use serde::Serialize;
use std::path::Path;

/// Facts of the DEM run for the summary.
#[derive(Debug, Clone, Serialize)]
pub struct RunFacts {
    /// Case name.
    pub case: String,
    /// Flowing spheres.
    pub flowing: usize,
    /// All spheres (with the base).
    pub particles: usize,
    /// Steps of the flow phase.
    pub steps: u64,
    /// Time step [s].
    pub dt: f64,
    /// Simulated flow time [s].
    pub flow_time: f64,
    /// Wall time of the DEM phase [s].
    pub dem_wall_s: f64,
    /// Wall time of the analysis [s].
    pub analysis_wall_s: f64,
    /// Depth of the bed [m].
    pub height: f64,
    /// Flowing spheres at the start and the end.
    pub flowing_count: (usize, usize),
    /// Flowing volume at the start and the end [m^3].
    pub flowing_volume: (f64, f64),
    /// Whether all profile windows were recorded.
    pub complete: bool,
    /// Independent realisations run (seeds `seed .. seed + replicas - 1`).
    pub replicas: usize,
    /// The error model of `c_err` and its check against the replicas.
    pub errors: ErrorFacts,
}

/// What the stated errors of `c` are and how they were checked.
#[derive(Debug, Clone, Serialize)]
pub struct ErrorFacts {
    /// How `c_err` was obtained, in words.
    pub method: String,
    /// Integrated autocorrelation time of the bin fractions [s] (first replica).
    pub tau_int_s: Option<f64>,
    /// Median `c_err` of the fitted rows.
    pub median_c_err: f64,
    /// Held-out check: for each replica, the mean of `z^2` of its rows against the mean of the
    /// others, `z = (c_k - mean_others) / sqrt(c_err_k^2 + err(mean_others)^2)`; 1 when the
    /// stated errors are honest.
    pub held_out_chi2_red: Vec<f64>,
}

/// Everything the pipeline produced.
#[derive(Debug, Clone, Serialize)]
pub struct PipelineOutput {
    /// Run facts.
    pub run: RunFacts,
    /// The analysis (`None` when `analysis.fit = false` or the run stopped early).
    pub analysis: Option<Analysis>,
    /// With two or more replicas and a fit: each replica diagnosed on its own and the
    /// consensus ([`fitting::diagnose_replicas`]; the whole of it in `replicas.json`).
    pub replicas: Option<ReplicaFacts>,
}

/// The replica diagnosis in brief: is the diagnosed model reproducible across realisations?
#[derive(Debug, Clone, Serialize)]
pub struct ReplicaFacts {
    /// Effects and artefacts every replica's diagnosis selected.
    pub selected_by_all: Vec<String>,
    /// Those selected by some replicas only, with how many.
    pub selected_by_some: Vec<(String, usize)>,
    /// Those the joint round added to the consensus (accepted on it by every replica, or
    /// supported by the evidence pooled over them).
    pub joined: Vec<String>,
    /// Those some replicas, not all, still accept on top of the final consensus without the
    /// pooled evidence's support.
    pub flagged: Vec<(String, usize)>,
    /// Per replica: what its own diagnosis selected, its final `chi2_red` and verdict.
    pub per_replica: Vec<(Vec<String>, f64, String)>,
    /// The consensus model's parameters across the replicas.
    pub agreement: Vec<fitting::replicas::ParamAgreement>,
    /// Nothing flagged on the final consensus and every parameter agreeing (family-wise).
    pub reproducible: bool,
}

impl ReplicaFacts {
    fn of(r: &fitting::ReplicaDiagnosis) -> Self {
        ReplicaFacts {
            selected_by_all: r.selected_by_all.clone(),
            selected_by_some: r.selected_by_some.clone(),
            joined: r.joined.iter().map(|j| j.name.clone()).collect(),
            flagged: r.flagged.clone(),
            per_replica: r
                .runs
                .iter()
                .map(|a| {
                    (
                        fitting::replicas::selected(a),
                        a.final_fit().chi2_red,
                        a.last().verdict.as_str().to_string(),
                    )
                })
                .collect(),
            agreement: r.agreement.clone(),
            reproducible: r.reproducible,
        }
    }

    fn text(&self) -> String {
        let list = |v: &[String]| {
            if v.is_empty() {
                "none".to_string()
            } else {
                v.join(", ")
            }
        };
        let n = self.per_replica.len();
        let counted = |v: &[(String, usize)]| -> String {
            let v: Vec<String> = v.iter().map(|(e, k)| format!("{e} ({k} of {n})")).collect();
            v.join(", ")
        };
        let mut s = format!(
            "replica diagnosis ({n} realisations, each on its own): selected by all: {}",
            list(&self.selected_by_all)
        );
        if self.selected_by_some.is_empty() {
            s.push('\n');
        } else {
            s.push_str(&format!(
                "; by some only: {}\n",
                counted(&self.selected_by_some)
            ));
            s.push_str(&format!(
                "  joined the consensus (accepted on it by all {n}, or on the pooled evidence): \
                 {}; still accepted by some only, without the pooled evidence: {}\n",
                list(&self.joined),
                if self.flagged.is_empty() {
                    "none".to_string()
                } else {
                    counted(&self.flagged)
                }
            ));
        }
        for p in &self.agreement {
            s.push_str(&format!(
                "  {}: {} across the replicas{}\n",
                p.name,
                if p.agrees {
                    "agrees (family-wise 5 %)"
                } else {
                    "does not agree"
                },
                match (p.p_adjusted, p.max_abs_z) {
                    (Some(q), Some(z)) => format!(" (Holm p = {q:.3}, largest pair |z| = {z:.2})"),
                    (None, Some(z)) => format!(" (largest pair |z| = {z:.2})"),
                    (Some(q), None) => format!(" (Holm p = {q:.3})"),
                    (None, None) => String::new(),
                }
            ));
        }
        s.push_str(if self.reproducible {
            "  the diagnosis is reproducible across the realisations\n"
        } else {
            "  the diagnosis is NOT reproducible across the realisations: trust only the \
             consensus (replicas.json)\n"
        });
        s
    }
}

fn write(path: &Path, bytes: &[u8]) -> Result<(), ChuteError> {
    write_atomic(path, bytes).map_err(|source| ChuteError::Write {
        path: path.to_path_buf(),
        source,
    })
}

fn onset_curve(o: &Onset, t_end: f64) -> Vec<(f64, f64)> {
    (0..=100)
        .map(|k| {
            let t = t_end * k as f64 / 100.0;
            (t, o.i_inf + (o.i0 - o.i_inf) * (-t / o.tau).exp())
        })
        .collect()
}

fn index_plot(samples: &[Sample], name: &str, f: fn(&Sample) -> f64, o: &Option<Onset>) -> Plot {
    let t_end = samples.last().map(|s| s.t).unwrap_or(1.0);
    let mut series = vec![Series {
        label: format!("DEM {name}"),
        points: samples.iter().map(|s| (s.t, f(s))).collect(),
        colour: colour(0),
        dashed: false,
        markers: true,
    }];
    let mut vlines = Vec::new();
    if let Some(o) = o {
        series.push(Series {
            label: "saturating exp.".into(),
            points: onset_curve(o, t_end),
            colour: colour(1),
            dashed: false,
            markers: false,
        });
        vlines.push((o.t95, format!("t95 = {:.2} s", o.t95)));
    }
    Plot {
        title: format!("{name} against time"),
        x_label: "t [s]".into(),
        y_label: name.into(),
        series,
        vlines,
    }
}

fn write_plots(out: &Path, s: &[Sample], a: Option<&Analysis>) -> Result<(), ChuteError> {
    let dir = out.join("plots");
    std::fs::create_dir_all(&dir).map_err(|source| ChuteError::Write {
        path: dir.clone(),
        source,
    })?;
    let on = a.map(|a| a.dem_onset.clone());
    let plots = [
        (
            "is.svg",
            index_plot(s, "IS", |x| x.is, &on.as_ref().and_then(|o| o.is)),
        ),
        (
            "rsd.svg",
            index_plot(s, "RSD", |x| x.rsd, &on.as_ref().and_then(|o| o.rsd)),
        ),
        (
            "one_minus_lacey.svg",
            index_plot(
                s,
                "1 - M_L",
                |x| x.one_minus_lacey,
                &on.as_ref().and_then(|o| o.one_minus_lacey),
            ),
        ),
        (
            "shear_rate.svg",
            Plot {
                title: "depth-averaged shear rate against time".into(),
                x_label: "t [s]".into(),
                y_label: "gamma_dot [1/s]".into(),
                series: vec![Series {
                    label: "DEM".into(),
                    points: s.iter().map(|x| (x.t, x.gamma_dot)).collect(),
                    colour: colour(0),
                    dashed: false,
                    markers: false,
                }],
                vlines: Vec::new(),
            },
        ),
    ];
    for (name, p) in plots {
        write(&dir.join(name), p.svg().as_bytes())?;
    }
    Ok(())
}

/// The summary in words: run facts, then the analysis.
pub fn summary_text(o: &PipelineOutput) -> String {
    let r = &o.run;
    let mut s = format!(
        "case {}: {} flowing spheres ({} with the base), {} steps of dt = {:.3e} s, {:.2} s of flow, \
         bed depth {:.4} m; DEM {:.1} s, analysis {:.1} s wall time\n",
        r.case,
        r.flowing,
        r.particles,
        r.steps,
        r.dt,
        r.flow_time,
        r.height,
        r.dem_wall_s,
        r.analysis_wall_s
    );
    if !r.complete {
        s.push_str("run stopped before the end: continue it with --resume\n");
    }
    let e = &r.errors;
    s.push_str(&format!(
        "errors of c: {}; median c_err = {:.4}{}\n",
        e.method,
        e.median_c_err,
        e.tau_int_s
            .map(|t| format!(", integrated autocorrelation time {t:.3} s"))
            .unwrap_or_default()
    ));
    if !e.held_out_chi2_red.is_empty() {
        let v: Vec<String> = e
            .held_out_chi2_red
            .iter()
            .map(|x| format!("{x:.2}"))
            .collect();
        s.push_str(&format!(
            "  held-out check, each replica against the mean of the others: mean z^2 = {} \
             (1 when the stated errors are honest)\n",
            v.join(", ")
        ));
    }
    match &o.analysis {
        Some(a) => {
            s.push('\n');
            s.push_str(&analyse::summary_text(a));
            if let Some(r) = &o.replicas {
                s.push('\n');
                s.push_str(&r.text());
            }
        }
        None if r.complete => s.push_str("no fit requested (analysis.fit = false)\n"),
        None => {}
    }
    s
}

/// The analysis of a finished run: the dataset (replicas combined), fit and diagnosis,
/// plots; returns the summary.
pub fn analyse_run(
    case: &ChuteCase,
    recs: &[RecorderState],
    out: &Path,
    diagnose: &fitting::DiagnoseOptions,
) -> Result<PipelineOutput, ChuteError> {
    let t0 = std::time::Instant::now();
    let first = recs
        .first()
        .ok_or_else(|| ChuteError::Replicas("no realisation".into()))?;
    let built = recs
        .iter()
        .map(|r| build_dataset(case, &r.binning, &r.rows, &r.series, &r.samples, true))
        .collect::<Result<Vec<_>, _>>()?;
    let study = first
        .study
        .iter()
        .map(|x| {
            build_dataset(case, &x.binning, &x.rows, &x.series, &first.samples, true)
                .map(|(d, _)| (x.width, d))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let n = recs.len();
    let sets: Vec<fitting::Dataset> = built.iter().map(|(d, _)| d.clone()).collect();
    let tau_int_s = built[0].1.map(|e| e.tau_s);
    let (dataset, samples, held) = if n == 1 {
        (sets[0].clone(), first.samples.clone(), Vec::new())
    } else {
        let combined = combine_replicas(&sets)?;
        combined.write(&out.join("dataset"))?;
        let series: Vec<&[Sample]> = recs.iter().map(|r| r.samples.as_slice()).collect();
        (
            combined,
            replicas::mean_samples(&series),
            held_out_chi2(&sets),
        )
    };
    let method = if n == 1 {
        "time-correlated errors of one realisation (detrended series, integrated \
         autocorrelation time)"
            .to_string()
    } else if n >= MIN_REPLICAS_FOR_SCATTER {
        format!("across-replica standard error of {n} independent realisations")
    } else {
        format!(
            "time-correlated errors of {n} independent realisations, propagated to their mean \
             (fewer than {MIN_REPLICAS_FOR_SCATTER} replicas: their scatter is kept as column \
             c_err_rep)"
        )
    };
    let errors = ErrorFacts {
        method,
        tau_int_s,
        median_c_err: median(
            dataset
                .rows
                .iter()
                .filter(|r| r.t > 0.0)
                .map(|r| r.c_err)
                .collect(),
        ),
        held_out_chi2_red: held,
    };
    let mut analysis = None;
    if case.fit {
        let (a, auto) = analyse::analyse(&dataset, &samples, &first.binning, diagnose, &study)?;
        write(
            &out.join("fit.json"),
            serde_json::to_string_pretty(&auto.history[0].base.to_json())
                .expect("json")
                .as_bytes(),
        )?;
        write(
            &out.join("diagnosis.json"),
            serde_json::to_string_pretty(&{
                let mut v = auto.to_json();
                v["seed_diagnosis"] = auto.history[0].to_json();
                v
            })
            .expect("json")
            .as_bytes(),
        )?;
        // Data out: both models against the profiles, as CSV and as pictures.
        let profiles = dataset.profiles()?;
        fitting::export::write_model_csv(
            &out.join("model_source.csv"),
            &profiles,
            &auto.history[0].base,
        )?;
        fitting::export::write_model_csv(
            &out.join("model_final.csv"),
            &profiles,
            auto.final_fit(),
        )?;
        fitting::plot::write_plots_named(
            &out.join("plots"),
            &profiles,
            dataset.height,
            &auto,
            "source's model",
        )?;
        analysis = Some(a);
    }
    let mut replica_facts = None;
    if case.fit && n >= 2 {
        let r = fitting::diagnose_replicas(&sets, &analyse::seed_model(), diagnose)
            .map_err(analyse::AnalysisError::from)?;
        write(
            &out.join("replicas.json"),
            serde_json::to_string_pretty(&r.to_json())
                .expect("json")
                .as_bytes(),
        )?;
        replica_facts = Some(ReplicaFacts::of(&r));
    }
    write_plots(out, &samples, analysis.as_ref())?;
    let run = RunFacts {
        case: case.name.clone(),
        flowing: case.flowing_count(),
        particles: first.particles,
        steps: recs.iter().map(|r| r.steps).sum(),
        dt: first.dt,
        flow_time: samples.last().map(|s| s.t).unwrap_or(0.0),
        dem_wall_s: recs.iter().map(|r| r.wall_s).sum(),
        analysis_wall_s: t0.elapsed().as_secs_f64(),
        height: first.binning.height,
        flowing_count: (first.flowing_start.0, first.flowing_end.0),
        flowing_volume: (first.flowing_start.1, first.flowing_end.1),
        complete: true,
        replicas: case.replicas,
        errors,
    };
    Ok(PipelineOutput {
        run,
        analysis,
        replicas: replica_facts,
    })
}
