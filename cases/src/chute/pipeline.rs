//! The whole chute pipeline: DEM run ([`super::runner`]) -> dataset -> fit and diagnosis
//! ([`super::analysis`]) -> outputs in the run folder:
//!
//! ```text
//! OUT/fit.json         the source's model fitted (parameters, intervals, t_S)
//! OUT/diagnosis.json   the automatic diagnosis (every step, final model, verdict), and under
//!                      `seed_diagnosis` the full diagnosis of the source's model (candidates)
//! OUT/summary.json     the summary (flow, parameters, t_S three ways, DEM onsets, run facts)
//! OUT/summary.txt      the same in words
//! OUT/plots/*.svg      indices and onset fits, shear rate, c profiles DEM vs model
//! ```

use super::analysis::{self, Analysis, AnalysisError};
use super::case::ChuteCase;
use super::onset::Onset;
use super::plot::{Plot, Series, colour};
use super::record::Sample;
use super::runner::{self, RunError, RunOptions, RunRecord};
use crate::fsutil::write_atomic;
use serde::Serialize;
use std::path::Path;

/// Why the pipeline failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PipelineError {
    /// The DEM phase failed.
    #[error(transparent)]
    Run(#[from] RunError),
    /// The analysis failed.
    #[error(transparent)]
    Analysis(#[from] AnalysisError),
    /// Writing a result failed.
    #[error("writing {path}: {source}")]
    Write {
        /// The file.
        path: std::path::PathBuf,
        /// The cause.
        source: std::io::Error,
    },
}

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
}

/// Everything the pipeline produced.
#[derive(Debug, Clone, Serialize)]
pub struct PipelineOutput {
    /// Run facts.
    pub run: RunFacts,
    /// The analysis (`None` when `analysis.fit = false` or the run stopped early).
    pub analysis: Option<Analysis>,
}

fn write(path: &Path, bytes: &[u8]) -> Result<(), PipelineError> {
    write_atomic(path, bytes).map_err(|source| PipelineError::Write {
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

fn write_plots(
    out: &Path,
    rec: &RunRecord,
    a: Option<&Analysis>,
    model_c: Option<&[Vec<f64>]>,
) -> Result<(), PipelineError> {
    let dir = out.join("plots");
    std::fs::create_dir_all(&dir).map_err(|source| PipelineError::Write {
        path: dir.clone(),
        source,
    })?;
    let s = &rec.state.samples;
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
    // concentration profiles at up to five times
    if let Ok(pr) = rec.dataset.profiles() {
        let nt = pr.times.len();
        let picks: Vec<usize> = if nt <= 5 {
            (0..nt).collect()
        } else {
            (0..5).map(|k| k * (nt - 1) / 4).collect()
        };
        let mut series = Vec::new();
        for (k, &i) in picks.iter().enumerate() {
            series.push(Series {
                label: format!("DEM t = {:.1} s", pr.times[i]),
                points: pr.c[i].iter().zip(&pr.y).map(|(c, y)| (*c, *y)).collect(),
                colour: colour(k),
                dashed: false,
                markers: true,
            });
            if let Some(m) = model_c
                && i > 0
                && i - 1 < m.len()
            {
                series.push(Series {
                    label: "model".into(),
                    points: m[i - 1].iter().zip(&pr.y).map(|(c, y)| (*c, *y)).collect(),
                    colour: colour(k),
                    dashed: true,
                    markers: false,
                });
            }
        }
        let p = Plot {
            title: "small-species fraction c(y)".into(),
            x_label: "c".into(),
            y_label: "y above the base [m]".into(),
            series,
            vlines: Vec::new(),
        };
        write(&dir.join("profiles.svg"), p.svg().as_bytes())?;
    }
    Ok(())
}

/// Runs a case end to end into `opts.out` and writes every result file.
pub fn run_pipeline(
    case: &ChuteCase,
    case_text: &str,
    opts: &RunOptions,
    diagnose: &fitting::DiagnoseOptions,
) -> Result<PipelineOutput, PipelineError> {
    let rec = runner::run_dem(case, case_text, opts)?;
    let complete = runner::is_complete(case, &rec);
    let t0 = std::time::Instant::now();
    let out = &opts.out;
    let mut analysis = None;
    let mut model_c = None;
    if case.fit && complete {
        let (a, auto) = analysis::analyse(
            &rec.dataset,
            &rec.state.samples,
            &rec.state.binning,
            diagnose,
        )?;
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
        model_c = Some(auto.final_fit().model.clone());
        analysis = Some(a);
    }
    let analysis_wall_s = t0.elapsed().as_secs_f64();
    let facts = RunFacts {
        case: case.name.clone(),
        flowing: case.flowing_count(),
        particles: rec.particles,
        steps: rec.steps,
        dt: rec.state.dt,
        flow_time: rec.state.samples.last().map(|s| s.t).unwrap_or(0.0),
        dem_wall_s: rec.state.wall_s,
        analysis_wall_s,
        height: rec.state.binning.height,
        flowing_count: rec.flowing_count,
        flowing_volume: rec.flowing_volume,
        complete,
    };
    write_plots(out, &rec, analysis.as_ref(), model_c.as_deref())?;
    let output = PipelineOutput {
        run: facts,
        analysis,
    };
    write(
        &out.join("summary.json"),
        serde_json::to_string_pretty(&output)
            .expect("json")
            .as_bytes(),
    )?;
    write(&out.join("summary.txt"), summary_text(&output).as_bytes())?;
    Ok(output)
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
    match &o.analysis {
        Some(a) => {
            s.push('\n');
            s.push_str(&analysis::summary_text(a));
        }
        None if r.complete => s.push_str("no fit requested (analysis.fit = false)\n"),
        None => {}
    }
    s
}
