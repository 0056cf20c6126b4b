//! The periodic chute of section 4.4.2.4 of the source, end to end on the case framework:
//! case file -> DEM run -> coarse-grained depth profiles (a dataset) -> fit of the continuum
//! model -> diagnosis -> predicted segregation time `t_S` against the DEM's own onset of
//! segregation. The pipeline stages, one file each:
//!
//! - [`case`]: the case file's raw and resolved types; [`resolve`]: its validation
//!   ([`parse_case`], [`load_case`]).
//! - [`build`]: the chute in the DEM engine (rough base, random placement, settling, tilt).
//! - [`record`]: what is kept of every sample ([`record::RecorderState`]); [`binning`] the
//!   depth bins and the sample itself, [`rows`] the dataset rows and error model.
//! - [`analyse`]: fit, diagnosis and `t_S`; [`replicas`] the replicas combined; [`report`]
//!   the result files, plots and the summary; [`onset`], [`plot`] helpers.
//!
//! [`PeriodicChute`] is the [`crate::framework::System`] that joins them.

pub mod analyse;
pub mod binning;
pub mod build;
pub mod case;
pub mod from_data;
pub mod onset;
pub mod plot;
pub mod record;
pub mod replicas;
pub mod report;
pub mod resolve;
pub mod rows;

pub use case::{CaseError, ChuteCase, DEMO_TOML, PERIODIC_CHUTE_TOML};
pub use onset::{Onset, OnsetError, onset_time};
pub use record::RecorderState;
pub use report::{PipelineOutput, summary_text};
pub use resolve::{load_case, parse_case};

use crate::framework::{self, Control, Ctx, Schedule, Sizes, budget};
use record::Plan;
use std::path::{Path, PathBuf};

/// Why a chute run failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ChuteError {
    /// Set-up failed.
    #[error(transparent)]
    Setup(#[from] build::SetupError),
    /// Recording failed.
    #[error(transparent)]
    Record(#[from] binning::RecordError),
    /// The dataset did not pass its checks.
    #[error("dataset: {0}")]
    Dataset(#[from] fitting::DataError),
    /// VTK output failed.
    #[error("VTK output: {0}")]
    Vtk(#[from] dem::io::vtk::VtkError),
    /// The analysis failed.
    #[error(transparent)]
    Analysis(#[from] analyse::AnalysisError),
    /// The replicas cannot be combined.
    #[error("replicas: {0}")]
    Replicas(String),
    /// The sampling does not fit the time step.
    #[error(
        "`output.sample_interval` = {sample_interval} s is below the time step {dt:.3e} s \
         (allowed: at least one step per sample)"
    )]
    SampleBelowStep {
        /// The sample interval [s].
        sample_interval: f64,
        /// The time step [s].
        dt: f64,
    },
    /// Writing a result failed.
    #[error("writing {path}: {source}")]
    Write {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
}

/// The periodic chute as a framework system.
#[derive(Debug)]
pub struct PeriodicChute;

/// The time step of a case as the engine will choose it: `time_step`, or the Rayleigh
/// fraction of the smallest Rayleigh time (flowing and base spheres).
pub fn expected_dt(case: &ChuteCase) -> f64 {
    let r_min = case
        .species
        .iter()
        .map(|s| 0.5 * s.diameter)
        .fold(0.5 * case.base_diameter, f64::min);
    case.time_step.unwrap_or_else(|| {
        case.materials
            .iter()
            .map(|m| {
                let g = m.youngs_modulus / (2.0 * (1.0 + m.poisson_ratio));
                std::f64::consts::PI * r_min / (0.1631 * m.poisson_ratio + 0.8766)
                    * (m.density / g).sqrt()
            })
            .fold(f64::INFINITY, f64::min)
            * case.rayleigh_fraction
    })
}

impl framework::System for PeriodicChute {
    const NAME: &'static str = "periodic_chute";
    const CHECKPOINT_VERSION: u32 = 1;
    const LAYOUT_FINGERPRINT: u64 = 0x6edc6359c543199e;
    type Engine = dem::System;
    type Case = ChuteCase;
    type Recorder = RecorderState;
    type Summary = PipelineOutput;
    type Error = ChuteError;

    fn parse(text: &str, path: &Path) -> Result<ChuteCase, CaseError> {
        parse_case(text, path)
    }

    fn name(case: &ChuteCase) -> &str {
        &case.name
    }

    fn sizes(case: &ChuteCase) -> Sizes {
        let rb = 0.5 * case.base_diameter;
        let base = case.base_coverage * case.length * case.width / (std::f64::consts::PI * rb * rb);
        let n = case.flowing_count() as f64 + base.ceil();
        let dt = expected_dt(case);
        let plan = Plan::new(case, dt);
        let samples = (plan.windows * plan.samples_per_window) as u64;
        let bins = case.bins.unwrap_or(64) as f64;
        let studies = if case.width_study { 3.0 } else { 0.0 };
        // Kept per sample: the index sample (80 B) and c of every bin (of every binning);
        // per window: its profiles (about 20 values per bin) and rows (80 B per bin).
        let per_sample = 80.0 + 8.0 * bins * (1.0 + studies);
        let window = plan.samples_per_window as f64 * 20.0 * 8.0 * bins * (1.0 + studies);
        let rows = plan.windows as f64 * bins * 80.0 * (1.0 + studies);
        let one = n * budget::BYTES_PER_SPHERE + samples as f64 * per_sample + window + rows;
        let steps = (case.settle_time / dt).ceil() + samples as f64 * plan.steps_per_sample as f64;
        Sizes {
            realisations: case.replicas as u64,
            particles: n as u64,
            samples,
            // Finished replicas keep their recorders (not their particles).
            bytes: one + (case.replicas as f64 - 1.0) * (one - n * budget::BYTES_PER_SPHERE),
            particle_steps: n * steps * case.replicas as f64,
            concurrent: 1,
        }
    }

    fn build(
        case: &ChuteCase,
        ctx: &Ctx<'_>,
        earlier: &[RecorderState],
        progress: &mut dyn FnMut(&str),
    ) -> Result<(dem::System, RecorderState), ChuteError> {
        let ck = ChuteCase {
            seed: case.seed + ctx.realisation as u64,
            ..case.clone()
        };
        let (sys, geo) = match &ck.from_data {
            Some(fd) => {
                progress("reading the initial state");
                from_data::build_from_data(&ck, fd)?
            }
            None => {
                progress("placing and settling");
                build::build_chute(&ck, |f| {
                    progress(&format!("settling {:.0} %", 100.0 * f));
                })?
            }
        };
        let mut rec = RecorderState::new(&ck, &sys, geo, earlier.first().map(|r| &r.binning))?;
        if Plan::new(case, sys.dt()).vtk_every > 0 {
            rec.write_vtk(case, &sys, ctx.dir)?;
        }
        Ok((sys, rec))
    }

    fn schedule(case: &ChuteCase, sys: &dem::System) -> Result<Schedule, ChuteError> {
        if case.sample_interval < sys.dt() {
            return Err(ChuteError::SampleBelowStep {
                sample_interval: case.sample_interval,
                dt: sys.dt(),
            });
        }
        let p = Plan::new(case, sys.dt());
        Ok(Schedule {
            steps_per_sample: p.steps_per_sample,
            samples: (p.windows * p.samples_per_window) as u64,
            checkpoint_every: (p.checkpoint_every * p.samples_per_window) as u64,
        })
    }

    fn begin(
        _case: &ChuteCase,
        rec: &mut RecorderState,
        sys: &dem::System,
    ) -> Result<(), ChuteError> {
        rec.open_window(sys);
        Ok(())
    }

    fn sample(
        case: &ChuteCase,
        rec: &mut RecorderState,
        sys: &mut dem::System,
        ctx: &Ctx<'_>,
    ) -> Result<Control, ChuteError> {
        rec.sample(case, sys, ctx.dir)?;
        Ok(Control::Continue)
    }

    fn last_sample_time(rec: &RecorderState) -> Option<f64> {
        rec.samples.last().map(|s| s.t)
    }

    fn can_checkpoint(_case: &ChuteCase, rec: &RecorderState) -> bool {
        rec.between_windows()
    }

    fn finish(
        _case: &ChuteCase,
        rec: &mut RecorderState,
        sys: &dem::System,
    ) -> Result<(), ChuteError> {
        rec.flowing_end = record::flowing_totals(sys);
        rec.particles = sys.particles().len();
        rec.steps = sys.step_count();
        Ok(())
    }

    fn save(
        case: &ChuteCase,
        rec: &RecorderState,
        ctx: &Ctx<'_>,
        finished: bool,
    ) -> Result<(), ChuteError> {
        record::write_outputs(case, rec, ctx.dir, finished).map(|_| ())
    }

    fn analyse(
        case: &ChuteCase,
        recs: &[RecorderState],
        dir: &Path,
        progress: bool,
    ) -> Result<PipelineOutput, ChuteError> {
        // The chute's diagnosis tries the literature's forms too (fan_schlick,
        // pressure_scaling).
        let mut diag = fitting::DiagnoseOptions {
            library: fitting::Library::literature(),
            ..fitting::DiagnoseOptions::default()
        };
        diag.fit.progress = framework::progress::observer("analysis", !progress);
        report::analyse_run(case, recs, dir, &diag)
    }

    fn summary_text(summary: &PipelineOutput) -> String {
        summary_text(summary)
    }

    fn layout_sample() -> RecorderState {
        record::layout_sample()
    }
}

/// Options of [`run_dem`].
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Output folder.
    pub out: PathBuf,
    /// Continue from the checkpoint.
    pub resume: bool,
    /// Show progress on stderr.
    pub progress: bool,
    /// Stop after this many profile windows of this call (to test resume); `None`: run on.
    pub stop_after_windows: Option<usize>,
}

/// What the DEM phase of a (first) realisation gave.
#[derive(Debug, Clone)]
pub struct RunRecord {
    /// The recorder state at the end (or where the run stopped).
    pub state: RecorderState,
    /// Its dataset (error model applied where enough samples are recorded).
    pub dataset: fitting::Dataset,
    /// Flowing spheres at the start and at the end (mass conservation).
    pub flowing_count: (usize, usize),
    /// Flowing solid volume at the start and at the end [m^3].
    pub flowing_volume: (f64, f64),
    /// Where the results are.
    pub dir: PathBuf,
}

/// The DEM phase of a case through the framework, without the fit (`analysis.fit = false`):
/// for tests and benchmarks that look at the recorded data. `resume` continues from the
/// checkpoint (a stopped run's `OUT.partial`, or a finished `OUT`).
pub fn run_dem(
    case: &ChuteCase,
    case_text: &str,
    opts: &RunOptions,
) -> Result<RunRecord, framework::RunError> {
    let case = ChuteCase {
        fit: false,
        ..case.clone()
    };
    let spw = Plan::new(&case, 1.0).samples_per_window as u64;
    let fopts = framework::RunOptions {
        out: opts.out.clone(),
        mode: if opts.resume {
            framework::Mode::Resume
        } else {
            framework::Mode::Fresh
        },
        progress: opts.progress,
        stop_after: opts.stop_after_windows.map(|w| w as u64 * spw),
    };
    let o = framework::run::<PeriodicChute>(&case, case_text, &fopts)?;
    let state = o
        .finished
        .into_iter()
        .next()
        .or(o.current)
        .expect("a run records at least one realisation");
    let finished = o.summary.is_some();
    let (dataset, _) = record::build_dataset(
        &case,
        &state.binning,
        &state.rows,
        &state.series,
        &state.samples,
        finished,
    )
    .map_err(|e| framework::RunError::System(Box::new(e)))?;
    Ok(RunRecord {
        flowing_count: (state.flowing_start.0, state.flowing_end.0),
        flowing_volume: (state.flowing_start.1, state.flowing_end.1),
        dataset,
        state,
        dir: o.dir,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn checkpoint_layout_has_its_version() {
        assert_eq!(
            framework::layout_fingerprint::<PeriodicChute>(),
            <PeriodicChute as framework::System>::LAYOUT_FINGERPRINT,
            "the chute's checkpoint layout changed: raise CHECKPOINT_VERSION and record the \
             new fingerprint"
        );
    }

    #[test]
    fn embedded_cases_resolve() {
        let c = parse_case(PERIODIC_CHUTE_TOML, Path::new("periodic_chute.toml")).unwrap();
        assert_eq!(c.species.len(), 3);
        assert_eq!(c.flowing_count(), 4641 + 1455 + 119);
        assert_eq!(c.small_species(), vec![0]);
        assert!((c.d_small / c.d_large - 0.4286).abs() < 1e-3);
        let d = parse_case(DEMO_TOML, Path::new("demo.toml")).unwrap();
        assert!(d.flowing_count() > 100);
    }
}
