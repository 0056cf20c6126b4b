//! # The case framework: one shape for every system
//!
//! A *system* (the periodic chute, the peg separator, the finite chute, the rotating drum
//! and the vibrating ratchet, in [`crate::systems`]) is a type that implements [`System`]: how its case file is
//! parsed and validated, how the DEM system is built, what is recorded at each sample (a
//! system may change the DEM system between samples: remove particles, move walls), what
//! is written as the run goes and what the analysis at the end gives. The engine is the
//! system's choice ([`System::Engine`], see [`engine`]): the DEM engine for the granular
//! systems, the DPD engine for the droplet. Everything else is
//! the framework's, once for all systems:
//!
//! - the versioned TOML case file with file/line/field errors ([`casefile`]): `version` and
//!   `system` keys; `segflow run CASE` dispatches on `system` ([`crate::systems::run_case`]);
//! - the `[materials.NAME]` and `[contact]` tables of the DEM systems ([`materials`]);
//! - `[[mesh]]` triangle-mesh walls from STL files ([`mesh`]; a system names the motions it
//!   offers, the ratchet `vibration`);
//! - counts checked before anything is allocated, with the memory and time estimate
//!   ([`budget`]);
//! - the output folder: refuse earlier results unless `--force`/`--resume`, work in a
//!   sibling folder renamed into place at the end, a lock file ([`outdir`]);
//! - the progress display ([`progress`]);
//! - the run loop over realisations and samples, checkpoints (engine state and recorders, one
//!   checksum, one format version, the recorder checked against the engine clock) and
//!   `--resume` ([`run`], [`checkpoint`]);
//! - the summary files `summary.json` and `summary.txt` (written atomically);
//! - `--set KEY=VALUE` edits of the case file ([`overrides`]) and sweeps over one field
//!   with the system's analysis across the points ([`sweep`]).
//!
//! How to add a system: docs/architecture.md, "The case framework".

pub mod budget;
pub mod casefile;
pub mod checkpoint;
pub mod engine;
pub mod materials;
pub mod mesh;
pub mod outdir;
pub mod overrides;
pub mod progress;
pub mod run;
pub mod sweep;

pub use budget::Sizes;
pub use casefile::{CaseError, Fields};
pub use checkpoint::layout_fingerprint;
pub use engine::Engine;
pub use outdir::{FolderError, Mode};
pub use run::{Outcome, RunError, RunOptions, run};
pub use sweep::{SweepOptions, SweepOutcome, SweepPoint, sweep};

use serde::Serialize;
use serde::de::DeserializeOwned;
use std::path::Path;

/// When the framework takes samples of a realisation, from its built DEM system.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Schedule {
    /// Engine steps between two samples (>= 1).
    pub steps_per_sample: u64,
    /// Samples of the realisation (it may end earlier, [`Control::Done`]).
    pub samples: u64,
    /// Samples between two checkpoints (0: only at the end of each realisation).
    pub checkpoint_every: u64,
}

/// What the run loop does after a sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Control {
    /// Go on sampling.
    Continue,
    /// The realisation is over (e.g. the particle left the device).
    Done,
}

/// Where a hook of a realisation is called.
#[derive(Debug, Clone, Copy)]
pub struct Ctx<'a> {
    /// Index of the realisation (replica, trial).
    pub realisation: usize,
    /// Number of realisations.
    pub realisations: usize,
    /// The folder the realisation writes its outputs to: the run's working folder, or
    /// `replica_K/` in it when there are several sequential realisations.
    pub dir: &'a Path,
}

/// A system of the seed, run by the framework. See the module documentation.
pub trait System: Sized + 'static {
    /// The case file's `system` value.
    const NAME: &'static str;
    /// Format version of this system's checkpoint; bump it when the recorder's layout
    /// changes (a test compares [`layout_fingerprint`] with [`Self::LAYOUT_FINGERPRINT`]).
    const CHECKPOINT_VERSION: u32;
    /// The layout fingerprint recorded for [`Self::CHECKPOINT_VERSION`].
    const LAYOUT_FINGERPRINT: u64;
    /// Whether the realisations are small and independent enough to run in parallel (then
    /// checkpoints fall between batches of whole realisations and hold no DEM state).
    const PARALLEL: bool = false;

    /// The engine a realisation runs on ([`dem::System`] for the DEM systems,
    /// [`dem::dpd::DpdSystem`] for the DPD droplet).
    type Engine: Engine;
    /// The resolved, validated case.
    type Case: Serialize + Clone + Send + Sync;
    /// What is recorded of one realisation (checkpointed as JSON).
    type Recorder: Serialize + DeserializeOwned + Clone + Send + Sync;
    /// The result of the analysis (written as `summary.json`).
    type Summary: Serialize;
    /// The system's own errors.
    type Error: std::error::Error + Send + Sync + 'static;

    /// Parses and validates the case file text (`path` names it in errors).
    fn parse(text: &str, path: &Path) -> Result<Self::Case, CaseError>;
    /// The case's name (default output folder `segflow-out/NAME`).
    fn name(case: &Self::Case) -> &str;
    /// The size of the run from the case alone, before anything is allocated.
    fn sizes(case: &Self::Case) -> Sizes;
    /// Builds the engine (DEM or DPD system) of a realisation and its empty recorder; `earlier` holds the
    /// recorders of the realisations before it; `progress` takes short messages.
    fn build(
        case: &Self::Case,
        ctx: &Ctx<'_>,
        earlier: &[Self::Recorder],
        progress: &mut dyn FnMut(&str),
    ) -> Result<(Self::Engine, Self::Recorder), Self::Error>;
    /// The sampling of a realisation (called after build and after a resume).
    fn schedule(case: &Self::Case, sys: &Self::Engine) -> Result<Schedule, Self::Error>;
    /// Restores what a recorder does not checkpoint (called after build and after resume,
    /// before the first steps).
    fn begin(
        _case: &Self::Case,
        _rec: &mut Self::Recorder,
        _sys: &Self::Engine,
    ) -> Result<(), Self::Error> {
        Ok(())
    }
    /// Records one sample; may change the DEM system (remove particles, move walls).
    fn sample(
        case: &Self::Case,
        rec: &mut Self::Recorder,
        sys: &mut Self::Engine,
        ctx: &Ctx<'_>,
    ) -> Result<Control, Self::Error>;
    /// The simulated time of the last sample the recorder holds (checked against the
    /// DEM clock on resume); `None` when it keeps none.
    fn last_sample_time(_rec: &Self::Recorder) -> Option<f64> {
        None
    }
    /// Whether the recorder can be checkpointed now (e.g. at the end of a profile window).
    fn can_checkpoint(_case: &Self::Case, _rec: &Self::Recorder) -> bool {
        true
    }
    /// End of a realisation: final facts from the DEM system.
    fn finish(
        _case: &Self::Case,
        _rec: &mut Self::Recorder,
        _sys: &Self::Engine,
    ) -> Result<(), Self::Error> {
        Ok(())
    }
    /// Writes a realisation's outputs as they stand (at each checkpoint, and with
    /// `finished` at its end).
    fn save(
        _case: &Self::Case,
        _rec: &Self::Recorder,
        _ctx: &Ctx<'_>,
        _finished: bool,
    ) -> Result<(), Self::Error> {
        Ok(())
    }
    /// The analysis of all realisations; writes its own files into `dir`. `progress`: whether
    /// a long analysis may report on stderr (see [`progress::observer`]).
    fn analyse(
        case: &Self::Case,
        recs: &[Self::Recorder],
        dir: &Path,
        progress: bool,
    ) -> Result<Self::Summary, Self::Error>;
    /// The summary in words (`summary.txt`, and the command line's output).
    fn summary_text(summary: &Self::Summary) -> String;
    /// A recorder with every field filled (no empty list, no `None`), for the layout
    /// fingerprint of the checkpoint.
    fn layout_sample() -> Self::Recorder;
    /// The analysis across the points of a sweep over one case field (`segflow sweep`), in
    /// the order the values were given; writes its own files into `dir` (the sweep folder)
    /// and returns its findings in words. The default: none beyond the points' summaries.
    fn sweep_analysis(
        _points: &[SweepPoint<'_, Self>],
        _dir: &Path,
        _progress: bool,
    ) -> Result<Option<String>, Self::Error> {
        Ok(None)
    }
}
