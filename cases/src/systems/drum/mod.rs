//! The rotating drum with baffles of chapter 3 of the source on the case framework: a
//! quasi-2D drum of wall particles turning at a prescribed rate, baffles of wall particles
//! turning with it, a mono- or bidisperse fill started segregated (the divider) or mixed;
//! IS, Lacey and RSD against revolutions, the phase-averaged velocity field and its
//! vorticity, the layer passes of every particle, the flowing layer at its midpoint and the
//! tumbler relations of eqs. 3.1-3.6 beside it. The pipeline stages, one file each:
//!
//! - [`case`]: the case file's raw and resolved types ([`DRUM_TOML`]); `resolve`: the raw
//!   file checked field by field into them ([`case::parse`]);
//! - [`build`]: the drum in the DEM engine (wall, baffles, fill);
//! - [`record`]: what is kept of every sample ([`DrumRecorder`]);
//! - [`analyse`]: the measures, the files and the summary ([`DrumSummary`]), and the
//!   comparison of the points of a sweep ([`report::sweep_table`]).

pub mod analyse;
pub mod build;
pub mod case;
pub mod record;
pub mod report;
mod resolve;

pub use analyse::DrumSummary;
pub use case::{DRUM_TOML, DrumCase};
pub use record::DrumRecorder;

use crate::framework::{self, CaseError, Control, Ctx, Schedule, Sizes, budget};
use std::path::{Path, PathBuf};

/// Why a drum run failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum DrumError {
    /// Set-up failed.
    #[error(transparent)]
    Setup(#[from] build::SetupError),
    /// A field computation failed.
    #[error("fields: {0}")]
    Fields(#[from] dem::fields::FieldsError),
    /// VTK output failed.
    #[error("VTK output: {0}")]
    Vtk(#[from] dem::io::vtk::VtkError),
    /// The record does not fit the run.
    #[error("{0}")]
    Inconsistent(String),
    /// Writing a result failed.
    #[error("writing {path}: {source}")]
    Write {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
}

/// The rotating drum as a framework system.
#[derive(Debug)]
pub struct Drum;

impl framework::System for Drum {
    const NAME: &'static str = "drum";
    const CHECKPOINT_VERSION: u32 = 1;
    const LAYOUT_FINGERPRINT: u64 = 0xc6022bf0e91f2854;
    type Engine = dem::System;
    type Case = DrumCase;
    type Recorder = DrumRecorder;
    type Summary = DrumSummary;
    type Error = DrumError;

    fn parse(text: &str, path: &Path) -> Result<DrumCase, CaseError> {
        case::parse(text, path)
    }

    fn name(case: &DrumCase) -> &str {
        &case.name
    }

    fn sizes(case: &DrumCase) -> Sizes {
        let free: usize = case.counts().iter().sum();
        let n = (free + build::wall_count(case)) as f64;
        let samples = case.samples();
        let dt = case.expected_dt();
        let steps = samples as f64 * case.steps_per_sample(dt) as f64;
        let cells = (case.grid_cells * case.grid_cells) as f64;
        let rec = case.phases as f64 * cells * 32.0 + samples as f64 * 48.0 + free as f64 * 100.0;
        Sizes {
            realisations: case.replicas as u64,
            particles: n as u64,
            samples,
            bytes: n * budget::BYTES_PER_SPHERE + case.replicas as f64 * rec,
            particle_steps: n * steps * case.replicas as f64,
            concurrent: 1,
        }
    }

    fn build(
        case: &DrumCase,
        ctx: &Ctx<'_>,
        _earlier: &[DrumRecorder],
        progress: &mut dyn FnMut(&str),
    ) -> Result<(dem::System, DrumRecorder), DrumError> {
        progress("placing the fill");
        let sys = build::build_drum(case, ctx.realisation)?;
        let rec = DrumRecorder::new(case, &sys);
        Ok((sys, rec))
    }

    fn schedule(case: &DrumCase, sys: &dem::System) -> Result<Schedule, DrumError> {
        let every = (case.checkpoint_every * case.samples_per_revolution as f64).round() as u64;
        Ok(Schedule {
            steps_per_sample: case.steps_per_sample(sys.dt()),
            samples: case.samples(),
            checkpoint_every: every,
        })
    }

    fn begin(case: &DrumCase, rec: &mut DrumRecorder, sys: &dem::System) -> Result<(), DrumError> {
        rec.begin(case, sys);
        Ok(())
    }

    fn sample(
        case: &DrumCase,
        rec: &mut DrumRecorder,
        sys: &mut dem::System,
        ctx: &Ctx<'_>,
    ) -> Result<Control, DrumError> {
        let index = rec.series.len() as u64;
        rec.sample(case, sys, ctx.dir, index)?;
        Ok(Control::Continue)
    }

    fn last_sample_time(rec: &DrumRecorder) -> Option<f64> {
        rec.series.last().map(|m| m.t)
    }

    fn finish(
        _case: &DrumCase,
        rec: &mut DrumRecorder,
        sys: &dem::System,
    ) -> Result<(), DrumError> {
        rec.steps = sys.step_count();
        Ok(())
    }

    fn analyse(
        case: &DrumCase,
        recs: &[DrumRecorder],
        dir: &Path,
        _progress: bool,
    ) -> Result<DrumSummary, DrumError> {
        analyse::analyse(case, recs, dir)
    }

    fn summary_text(s: &DrumSummary) -> String {
        report::summary_text(s)
    }

    fn sweep_analysis(
        points: &[framework::SweepPoint<'_, Self>],
        dir: &Path,
        _progress: bool,
    ) -> Result<Option<String>, DrumError> {
        let rows: Vec<(String, &DrumSummary)> = points
            .iter()
            .map(|p| (format!("{}={}", p.key, p.label), p.summary))
            .collect();
        let (text, _) = report::sweep_table(&rows);
        let path = dir.join("drum_sweep.txt");
        crate::fsutil::write_atomic(&path, text.as_bytes())
            .map_err(|source| DrumError::Write { path, source })?;
        Ok(Some(text))
    }

    fn layout_sample() -> DrumRecorder {
        DrumRecorder {
            series: vec![record::MixSample {
                t: 0.5,
                is: 0.5,
                lacey: 0.5,
                rsd: 0.5,
                cells: 1,
                in_layer: 0.5,
            }],
            phases: vec![record::PhaseSums {
                count: 1,
                mass: vec![0.5],
                momentum: vec![[0.5; 2]],
                flow_fraction: vec![0.5],
            }],
            ids: vec![1],
            species: vec![1],
            passes: vec![1],
            counted_time: 0.5,
            last_entry: vec![0.5],
            intervals: vec![1],
            vtk: vec![(0.5, "a".into())],
            vtk_layer: vec![(0.5, "a".into())],
            counts: (1, 1),
            steps: 1,
            table: None,
            prev: None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A recorder holding `NaN` (particles not yet in a layer, IS before the table) survives
    /// the checkpoint: a finished drum run could not be resumed (`--resume` to redo its
    /// analysis) while `serde_json` wrote its `NaN` as `null` and refused to read it back.
    #[test]
    fn a_recorder_with_nan_survives_the_checkpoint() {
        let mut r = <Drum as framework::System>::layout_sample();
        r.last_entry = vec![f64::NAN, 0.25];
        r.series[0].in_layer = f64::NAN;
        r.series[0].lacey = f64::NAN;
        let saved = framework::checkpoint::Saved {
            system: <Drum as framework::System>::NAME.into(),
            case_json: String::new(),
            finished: vec![r.clone()],
            current: None,
        };
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("checkpoint.bin");
        framework::checkpoint::write::<Drum>(&path, &saved, None).unwrap();
        let (back, engine) = framework::checkpoint::read::<Drum>(&path).unwrap();
        assert!(engine.is_none());
        let b = &back.finished[0];
        assert!(b.last_entry[0].is_nan() && b.last_entry[1] == 0.25);
        assert!(b.series[0].in_layer.is_nan() && b.series[0].lacey.is_nan());
        assert_eq!(b.series[0].is, r.series[0].is);
        assert_eq!(b.passes, r.passes);
    }

    #[test]
    fn checkpoint_layout_has_its_version() {
        assert_eq!(
            framework::layout_fingerprint::<Drum>(),
            <Drum as framework::System>::LAYOUT_FINGERPRINT,
            "the drum's checkpoint layout changed: raise CHECKPOINT_VERSION and record the \
             new fingerprint"
        );
    }

    #[test]
    fn embedded_case_is_the_source_drum() {
        let c = case::parse(DRUM_TOML, Path::new("drum.toml")).unwrap();
        assert!((c.radius - 0.069).abs() < 1e-12 && (c.depth - 0.015).abs() < 1e-12);
        assert!((c.omega - 0.2 * std::f64::consts::PI).abs() < 1e-12);
        assert_eq!(c.species.len(), 2);
        assert!((c.material.youngs_modulus - 3e7).abs() < 1.0);
    }

    #[test]
    fn bad_input_names_the_field() {
        let p = Path::new("d.toml");
        let e = case::parse(&DRUM_TOML.replace("fill = 0.5", "fill = 1.0"), p)
            .unwrap_err()
            .to_string();
        assert!(e.contains("drum.fill") && e.contains("(0, 1)"), "{e}");
        let e = case::parse(&DRUM_TOML.replace("rpm = 6.0", "rpm = 200.0"), p)
            .unwrap_err()
            .to_string();
        assert!(e.contains("drum.rpm") && e.contains("Froude"), "{e}");
        let text = DRUM_TOML
            .replace("shape = \"none\"", "shape = \"flat\"")
            .replace("length = 0.5", "length = 0.9")
            .replace("offset = [0.0, 0.0]", "offset = [0.2, 0.0]");
        let e = case::parse(&text, p).unwrap_err().to_string();
        assert!(
            e.contains("baffle.length") && e.contains("drum wall"),
            "{e}"
        );
        let text = DRUM_TOML
            .replace("shape = \"none\"", "shape = \"wall\"")
            .replace("length = 0.5", "length = 0.6");
        let e = case::parse(&text, p).unwrap_err().to_string();
        assert!(
            e.contains("baffle.length") && e.contains("does not fit"),
            "{e}"
        );
    }

    #[test]
    fn baffles_lie_where_their_shape_says() {
        let c = case::parse(
            &DRUM_TOML.replace("shape = \"none\"", "shape = \"S\""),
            Path::new("d.toml"),
        )
        .unwrap();
        let pts: Vec<[f64; 2]> = build::baffle_points(&c.baffle, c.radius)
            .into_iter()
            .flatten()
            .collect();
        let l = c.baffle.length;
        let a = c.baffle.amplitude;
        assert!(
            pts.iter().all(
                |p| (p[1] - a * (2.0 * std::f64::consts::PI * p[0] / l).sin()).abs() < 1e-3 * l
            )
        );
        let xs = pts.iter().map(|p| p[0]);
        let (lo, hi) = (
            xs.clone().fold(f64::INFINITY, f64::min),
            xs.fold(f64::NEG_INFINITY, f64::max),
        );
        assert!((hi - lo - l).abs() < 1e-9);
        let w = case::parse(
            &DRUM_TOML
                .replace("shape = \"none\"", "shape = \"wall\"")
                .replace("length = 0.5", "length = 0.25")
                .replace("count = 0", "count = 4"),
            Path::new("d.toml"),
        )
        .unwrap();
        assert_eq!(build::baffle_points(&w.baffle, w.radius).len(), 4);
    }
}
