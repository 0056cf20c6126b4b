//! The run loop of every system: output folder, realisations, samples, checkpoints,
//! resume, analysis, summary files.
//!
//! Sequential realisations (the chute's replicas) run one after the other; realisation `k`
//! of several writes into `replica_K/`. A checkpoint holds the recorders of the finished
//! realisations and the engine state and recorder of the one in progress; it is written every
//! `checkpoint_every` samples (where the system says it can be) and at the end of every
//! realisation. Parallel realisations ([`System::PARALLEL`], the peg trials) run in batches
//! on the thread pool, each to its end; the checkpoint after each batch holds the finished
//! ones. Results never depend on the thread count or on where a run was interrupted.

use super::budget::{self, Sizes, TooLarge};
use super::casefile::CaseError;
use super::checkpoint::{self, Clock};
use super::outdir::{CHECKPOINT_FILE, FolderError, Mode, RunDir};
use super::progress::Progress;
use super::{Control, Ctx, Engine, System};
use rayon::prelude::*;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// Options of a run.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// The output folder.
    pub out: PathBuf,
    /// Fresh, force or resume.
    pub mode: Mode,
    /// Show progress on stderr.
    pub progress: bool,
    /// Stop (with a checkpoint) after this many samples of this call (parallel systems:
    /// this many realisations), to test resume; `None`: run to the end.
    pub stop_after: Option<u64>,
}

/// Why a run failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RunError {
    /// The case file.
    #[error(transparent)]
    Case(#[from] CaseError),
    /// The output folder cannot be used.
    #[error(transparent)]
    Folder(#[from] FolderError),
    /// The run would not fit in memory.
    #[error(transparent)]
    TooLarge(#[from] TooLarge),
    /// The engine failed.
    #[error("{engine} engine at t = {time:.4} {unit} (realisation {realisation}): {source}")]
    Engine {
        /// The engine ([`Engine::LABEL`]: `DEM`, `DPD`).
        engine: &'static str,
        /// Realisation.
        realisation: usize,
        /// Simulated time.
        time: f64,
        /// Its unit ([`Engine::TIME_UNIT`]).
        unit: &'static str,
        /// The engine's error.
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    /// Writing a file failed.
    #[error("writing {path}: {source}")]
    Write {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The checkpoint cannot be resumed from.
    #[error("resume from {path}: {reason}")]
    Resume {
        /// The checkpoint file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// The system failed.
    #[error(transparent)]
    System(Box<dyn std::error::Error + Send + Sync>),
}

impl RunError {
    /// Whether the error is the user's to fix by other options (exit code 2): an output
    /// folder that cannot be used.
    pub fn is_usage(&self) -> bool {
        matches!(self, RunError::Folder(e) if !matches!(e, FolderError::Io { .. }))
    }
}

fn sys_err<E: std::error::Error + Send + Sync + 'static>(e: E) -> RunError {
    RunError::System(Box::new(e))
}

/// What a run gave.
#[derive(Debug)]
pub struct Outcome<S: System> {
    /// Recorders of the finished realisations.
    pub finished: Vec<S::Recorder>,
    /// The recorder of the realisation in progress (a stopped run).
    pub current: Option<S::Recorder>,
    /// The analysis (`None` when the run stopped before the end).
    pub summary: Option<S::Summary>,
    /// Where the results are: `OUT` for a complete run, `OUT.partial` otherwise.
    pub dir: PathBuf,
    /// The size estimate of the run.
    pub sizes: Sizes,
    /// The size and time estimate printed before the run.
    pub estimate: budget::Estimate,
}

impl<S: System> Outcome<S> {
    /// Whether every realisation ran to its end.
    pub fn complete(&self) -> bool {
        self.summary.is_some()
    }
}

#[derive(Serialize)]
struct SavedRef<'a, R> {
    system: &'a str,
    case_json: &'a str,
    finished: &'a [R],
    current: Option<(&'a R, Clock)>,
}

fn write_ckp<S: System>(
    work: &Path,
    case_json: &str,
    finished: &[S::Recorder],
    current: Option<(&S::Recorder, Clock, &S::Engine)>,
) -> Result<(), RunError> {
    let path = work.join(CHECKPOINT_FILE);
    let saved = SavedRef {
        system: S::NAME,
        case_json,
        finished,
        current: current.map(|(r, c, _)| (r, c)),
    };
    checkpoint::write::<S>(&path, &saved, current.map(|(_, _, s)| s))
        .map_err(|source| RunError::Write { path, source })
}

fn engine_err<E: Engine>(realisation: usize, sys: &E, source: E::Error) -> RunError {
    RunError::Engine {
        engine: E::LABEL,
        realisation,
        time: sys.time(),
        unit: E::TIME_UNIT,
        source: Box::new(source),
    }
}

/// Advances realisation `k` by `steps`: over the MPI ranks of a `segflow run` under `mpirun`
/// for the DEM engine (feature `mpi`; rank 0 runs this loop, the other ranks follow, see
/// `cli::run`), here otherwise.
fn advance<E: Engine>(sys: &mut E, steps: u64, k: usize) -> Result<(), RunError> {
    #[cfg(feature = "mpi")]
    if let Some(d) = (sys as &mut dyn std::any::Any).downcast_mut::<dem::System>()
        && let Some(r) =
            dem::parallel::with_world(|w| dem::parallel::lead_advance(d, steps, w, None))
    {
        return r.map_err(|source| RunError::Engine {
            engine: E::LABEL,
            realisation: k,
            time: sys.time(),
            unit: E::TIME_UNIT,
            source: Box::new(source),
        });
    }
    sys.advance(steps).map_err(|e| engine_err(k, sys, e))
}

fn clock_of<E: Engine>(sys: &E, start_step: u64, samples: u64) -> Clock {
    Clock {
        step: sys.step_count(),
        time: sys.time(),
        start_step,
        samples,
    }
}

/// Runs case `case` (its file text `text`) of system `S` with `opts`.
pub fn run<S: System>(
    case: &S::Case,
    text: &str,
    opts: &RunOptions,
) -> Result<Outcome<S>, RunError> {
    let sizes = S::sizes(case);
    let estimate = budget::check(S::name(case), &sizes, budget::available_memory())?;
    if estimate.large || opts.progress {
        eprintln!("{}", estimate.line);
    }
    let dir = RunDir::open(&opts.out, opts.mode)?;
    let work = dir.work.clone();
    let case_json = serde_json::to_string(case).expect("case serialises");
    let (mut finished, mut current) = match &dir.resume_from {
        Some(path) => {
            let (saved, sys) = checkpoint::read::<S>(path).map_err(|e| RunError::Resume {
                path: e.path.clone(),
                reason: e.reason,
            })?;
            if saved.case_json != case_json {
                let which = crate::fsutil::first_json_difference(&saved.case_json, &case_json)
                    .unwrap_or_else(|| "the case".into());
                return Err(RunError::Resume {
                    path: path.clone(),
                    reason: format!(
                        "the checkpoint was written for a different case: {which} (run without \
                         --resume into a new folder, or restore the case file it was written \
                         with)"
                    ),
                });
            }
            dir.materialise()?;
            let current = match (saved.current, sys) {
                (Some((r, c)), Some(s)) => Some((r, c, s)),
                _ => None,
            };
            (saved.finished, current)
        }
        None => {
            let p = work.join("case.toml");
            crate::fsutil::write_atomic(&p, text.as_bytes())
                .map_err(|source| RunError::Write { path: p, source })?;
            (Vec::new(), None)
        }
    };
    let n = sizes.realisations as usize;
    if finished.len() > n {
        return Err(RunError::Resume {
            path: work.join(CHECKPOINT_FILE),
            reason: format!("{} realisations finished, the case has {n}", finished.len()),
        });
    }
    let units = if S::PARALLEL {
        sizes.realisations
    } else {
        sizes.realisations * sizes.samples
    };
    let mut bar = Progress::new(opts.progress, units, S::name(case));
    let mut this_call = 0u64;
    let stopped = if S::PARALLEL {
        run_parallel::<S>(case, &case_json, &work, &mut finished, opts, &mut bar)?
    } else {
        let mut stopped = false;
        while finished.len() < n {
            let k = finished.len();
            let rdir = if n > 1 {
                work.join(format!("replica_{k}"))
            } else {
                work.clone()
            };
            std::fs::create_dir_all(&rdir).map_err(|source| RunError::Write {
                path: rdir.clone(),
                source,
            })?;
            let ctx = Ctx {
                realisation: k,
                realisations: n,
                dir: &rdir,
            };
            let (mut sys, mut rec, mut clock) = match current.take() {
                Some((rec, clock, sys)) => {
                    check_clock::<S>(&rec, clock, &sys, &work)?;
                    (sys, rec, clock)
                }
                None => {
                    let (sys, rec) = S::build(case, &ctx, &finished, &mut |m| bar.message(m))
                        .map_err(sys_err)?;
                    let clock = clock_of(&sys, sys.step_count(), 0);
                    (sys, rec, clock)
                }
            };
            let sch = S::schedule(case, &sys).map_err(sys_err)?;
            if clock.step != clock.start_step + clock.samples * sch.steps_per_sample {
                return Err(RunError::Resume {
                    path: work.join(CHECKPOINT_FILE),
                    reason: format!(
                        "the engine is at step {}, {} samples of {} steps from step {} give {}",
                        clock.step,
                        clock.samples,
                        sch.steps_per_sample,
                        clock.start_step,
                        clock.start_step + clock.samples * sch.steps_per_sample
                    ),
                });
            }
            S::begin(case, &mut rec, &sys).map_err(sys_err)?;
            bar.set(k as u64 * sizes.samples + clock.samples);
            while clock.samples < sch.samples {
                if opts.stop_after.is_some_and(|s| this_call >= s) && S::can_checkpoint(case, &rec)
                {
                    stopped = true;
                    break;
                }
                advance(&mut sys, sch.steps_per_sample, k)?;
                let ctl = S::sample(case, &mut rec, &mut sys, &ctx).map_err(sys_err)?;
                clock = clock_of(&sys, clock.start_step, clock.samples + 1);
                this_call += 1;
                bar.inc(1, || {
                    format!(
                        "realisation {}/{n}, t = {:.3} {}",
                        k + 1,
                        sys.time(),
                        <S::Engine as Engine>::TIME_UNIT
                    )
                });
                if ctl == Control::Done {
                    break;
                }
                if sch.checkpoint_every > 0
                    && clock.samples.is_multiple_of(sch.checkpoint_every)
                    && clock.samples < sch.samples
                    && S::can_checkpoint(case, &rec)
                {
                    S::save(case, &rec, &ctx, false).map_err(sys_err)?;
                    write_ckp::<S>(&work, &case_json, &finished, Some((&rec, clock, &sys)))?;
                }
            }
            if stopped {
                S::save(case, &rec, &ctx, false).map_err(sys_err)?;
                write_ckp::<S>(&work, &case_json, &finished, Some((&rec, clock, &sys)))?;
                current = Some((rec, clock, sys));
                break;
            }
            S::finish(case, &mut rec, &sys).map_err(sys_err)?;
            S::save(case, &rec, &ctx, true).map_err(sys_err)?;
            finished.push(rec);
            write_ckp::<S>(&work, &case_json, &finished, None)?;
        }
        stopped
    };
    bar.finish();
    if stopped {
        return Ok(Outcome {
            finished,
            current: current.map(|(r, _, _)| r),
            summary: None,
            dir: work,
            sizes,
            estimate,
        });
    }
    let summary = S::analyse(case, &finished, &work, opts.progress).map_err(sys_err)?;
    for (name, bytes) in [
        (
            "summary.json",
            serde_json::to_string_pretty(&summary).expect("summary serialises"),
        ),
        ("summary.txt", S::summary_text(&summary)),
    ] {
        let p = work.join(name);
        crate::fsutil::write_atomic(&p, bytes.as_bytes())
            .map_err(|source| RunError::Write { path: p, source })?;
    }
    let out = dir.commit()?;
    Ok(Outcome {
        finished,
        current: None,
        summary: Some(summary),
        dir: out,
        sizes,
        estimate,
    })
}

/// The recorder and the engine must be at the same moment.
fn check_clock<S: System>(
    rec: &S::Recorder,
    clock: Clock,
    sys: &S::Engine,
    work: &Path,
) -> Result<(), RunError> {
    let bad = |reason: String| RunError::Resume {
        path: work.join(CHECKPOINT_FILE),
        reason,
    };
    let u = <S::Engine as Engine>::TIME_UNIT;
    if sys.step_count() != clock.step || sys.time().to_bits() != clock.time.to_bits() {
        return Err(bad(format!(
            "the engine state is at step {} (t = {} {u}), the recorder at step {} (t = {} {u})",
            sys.step_count(),
            sys.time(),
            clock.step,
            clock.time
        )));
    }
    if let Some(t) = S::last_sample_time(rec)
        && clock.samples > 0
        && t.to_bits() != sys.time().to_bits()
    {
        return Err(bad(format!(
            "the recorder's last sample is at t = {t} {u}, the engine at t = {} {u}",
            sys.time()
        )));
    }
    Ok(())
}

/// Batches of whole realisations on the thread pool (in order; each independent).
fn run_parallel<S: System>(
    case: &S::Case,
    case_json: &str,
    work: &Path,
    finished: &mut Vec<S::Recorder>,
    opts: &RunOptions,
    bar: &mut Progress,
) -> Result<bool, RunError> {
    let n = S::sizes(case).realisations as usize;
    let batch = (8 * rayon::current_num_threads()).max(16);
    let mut this_call = 0u64;
    bar.set(finished.len() as u64);
    while finished.len() < n {
        if opts.stop_after.is_some_and(|s| this_call >= s) {
            return Ok(true);
        }
        let lo = finished.len();
        let mut hi = (lo + batch).min(n);
        if let Some(s) = opts.stop_after {
            hi = hi.min(lo + (s - this_call) as usize);
        }
        let recs: Vec<S::Recorder> = (lo..hi)
            .into_par_iter()
            .map(|k| one_realisation::<S>(case, k, n, work, finished))
            .collect::<Result<_, _>>()?;
        this_call += recs.len() as u64;
        bar.inc(recs.len() as u64, || format!("{hi} of {n} realisations"));
        finished.extend(recs);
        write_ckp::<S>(work, case_json, finished, None)?;
    }
    Ok(false)
}

fn one_realisation<S: System>(
    case: &S::Case,
    k: usize,
    n: usize,
    work: &Path,
    earlier: &[S::Recorder],
) -> Result<S::Recorder, RunError> {
    let ctx = Ctx {
        realisation: k,
        realisations: n,
        dir: work,
    };
    let (mut sys, mut rec) = S::build(case, &ctx, earlier, &mut |_| {}).map_err(sys_err)?;
    let sch = S::schedule(case, &sys).map_err(sys_err)?;
    S::begin(case, &mut rec, &sys).map_err(sys_err)?;
    for _ in 0..sch.samples {
        sys.advance(sch.steps_per_sample)
            .map_err(|e| engine_err(k, &sys, e))?;
        if S::sample(case, &mut rec, &mut sys, &ctx).map_err(sys_err)? == Control::Done {
            break;
        }
    }
    S::finish(case, &mut rec, &sys).map_err(sys_err)?;
    S::save(case, &rec, &ctx, true).map_err(sys_err)?;
    Ok(rec)
}
