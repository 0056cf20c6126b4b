//! The charged-stabiliser droplet of appendix A of the source (Fig. 75) on the case
//! framework, run by the DPD engine ([`dem::dpd`]): a droplet of beads in a matrix of solvent
//! beads, with eight stabiliser beads at the corners of a cube around it whose screened
//! Coulomb repulsion (eq. A.6) is to deform the droplet away from the sphere. The pipeline
//! stages:
//!
//! - [`case`]: the case file ([`case::parse`]; [`DROPLET_TOML`] the source's numbers,
//!   [`DROPLET_REDUCED_TOML`] a box that runs in minutes);
//! - [`build`]: the periodic box, the spherical droplet, the solvent, the stabilisers;
//! - [`record`]: the gyration tensor and shape descriptors against time, VTK frames;
//! - [`analyse`]: late-window shape per replica, mean and scatter across replicas.

pub mod analyse;
pub mod build;
pub mod case;
pub mod record;

pub use analyse::DropletSummary;
pub use case::{DROPLET_REDUCED_TOML, DROPLET_TOML, DropletCase};
pub use record::DropletRecorder;

use crate::framework::{self, CaseError, Control, Ctx, Schedule, Sizes};
use dem::dpd::DpdSystem;
use std::path::{Path, PathBuf};

/// DPD bead-steps per second and thread for the time estimate: the lower end of what the
/// droplet cases gave on this project's shared 2-core machines (docs/performance.md, "DPD
/// droplet": 7.1e4 per wall second at the source's 112,648 beads, 2.1e5 at 7,048), so the
/// estimate errs long. A bead-step counts as this many DEM particle-steps
/// ([`framework::budget::PARTICLE_STEPS_PER_THREAD`]) in the framework's estimate.
pub const BEAD_STEPS_PER_THREAD: f64 = 7.0e4;

/// Memory per bead [bytes]: position, velocity, predicted velocity, force (96 B), type and
/// charge, the cell list's entries, the per-bead force results of a step, and the
/// checkpoint being written.
pub const BYTES_PER_BEAD: f64 = 400.0;

/// Why a droplet run failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum DropletError {
    /// Set-up of the DPD system failed.
    #[error("set-up of replica {replica}: {source}")]
    Setup {
        /// Replica.
        replica: usize,
        /// The engine's error.
        source: dem::dpd::DpdError,
    },
    /// VTK output failed.
    #[error("VTK output: {0}")]
    Vtk(#[from] dem::io::vtk::VtkError),
    /// Writing a result failed.
    #[error("writing {path}: {source}")]
    Write {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
}

/// The DPD droplet as a framework system.
#[derive(Debug)]
pub struct Droplet;

impl framework::System for Droplet {
    const NAME: &'static str = "droplet";
    const CHECKPOINT_VERSION: u32 = 1;
    const LAYOUT_FINGERPRINT: u64 = 0x4cf24b58c19ca072;
    type Engine = DpdSystem;
    type Case = DropletCase;
    type Recorder = DropletRecorder;
    type Summary = DropletSummary;
    type Error = DropletError;

    fn parse(text: &str, path: &Path) -> Result<DropletCase, CaseError> {
        case::parse(text, path)
    }

    fn name(case: &DropletCase) -> &str {
        &case.name
    }

    fn sizes(case: &DropletCase) -> Sizes {
        let n = case.beads() as f64;
        let bead_steps = n * case.steps() as f64 * case.replicas as f64;
        Sizes {
            realisations: case.replicas as u64,
            particles: n as u64,
            samples: case.samples,
            bytes: n * BYTES_PER_BEAD + case.replicas as f64 * (case.samples as f64 + 1.0) * 120.0,
            particle_steps: bead_steps
                * (framework::budget::PARTICLE_STEPS_PER_THREAD / BEAD_STEPS_PER_THREAD),
            concurrent: 1,
        }
    }

    fn build(
        case: &DropletCase,
        ctx: &Ctx<'_>,
        _earlier: &[DropletRecorder],
        progress: &mut dyn FnMut(&str),
    ) -> Result<(DpdSystem, DropletRecorder), DropletError> {
        if ctx.realisation == 0 {
            for w in &case.warnings {
                eprintln!("warning: {w}");
            }
        }
        progress("placing beads");
        let k = ctx.realisation;
        let sys =
            build::build(case, k).map_err(|source| DropletError::Setup { replica: k, source })?;
        let mut rec = DropletRecorder::new(k, build::replica_seed(case, k));
        rec.sample(case, &sys, ctx.dir)?;
        Ok((sys, rec))
    }

    fn schedule(case: &DropletCase, _sys: &DpdSystem) -> Result<Schedule, DropletError> {
        Ok(Schedule {
            steps_per_sample: case.steps_per_sample,
            samples: case.samples,
            // about every 5 % of a replica
            checkpoint_every: (case.samples / 20).max(1),
        })
    }

    fn sample(
        case: &DropletCase,
        rec: &mut DropletRecorder,
        sys: &mut DpdSystem,
        ctx: &Ctx<'_>,
    ) -> Result<Control, DropletError> {
        rec.sample(case, sys, ctx.dir)?;
        Ok(Control::Continue)
    }

    fn last_sample_time(rec: &DropletRecorder) -> Option<f64> {
        rec.shapes.last().map(|s| s.t)
    }

    fn finish(
        _case: &DropletCase,
        rec: &mut DropletRecorder,
        sys: &DpdSystem,
    ) -> Result<(), DropletError> {
        rec.steps = sys.steps();
        Ok(())
    }

    fn save(
        _case: &DropletCase,
        rec: &DropletRecorder,
        ctx: &Ctx<'_>,
        _finished: bool,
    ) -> Result<(), DropletError> {
        rec.write(ctx.dir)
    }

    fn analyse(
        case: &DropletCase,
        recs: &[DropletRecorder],
        dir: &Path,
        _progress: bool,
    ) -> Result<DropletSummary, DropletError> {
        let p = dir.join("asphericity.csv");
        crate::fsutil::write_atomic(&p, analyse::asphericity_csv(recs).as_bytes())
            .map_err(|source| DropletError::Write { path: p, source })?;
        Ok(analyse::analyse(case, recs))
    }

    fn summary_text(s: &DropletSummary) -> String {
        analyse::summary_text(s)
    }

    fn layout_sample() -> DropletRecorder {
        record::layout_sample()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use framework::System as _;

    #[test]
    fn checkpoint_layout_has_its_version() {
        assert_eq!(
            framework::layout_fingerprint::<Droplet>(),
            Droplet::LAYOUT_FINGERPRINT,
            "the droplet's checkpoint layout changed: raise CHECKPOINT_VERSION and record the \
             new fingerprint"
        );
    }

    #[test]
    fn embedded_case_is_the_source_set_up() {
        let c = Droplet::parse(DROPLET_TOML, Path::new("droplet.toml")).unwrap();
        assert_eq!(
            (c.droplet, c.solvent, case::STABILISERS),
            (22_528, 90_112, 8)
        );
        assert_eq!(c.density, 3.0);
        assert!((c.box_edge - (112_648.0f64 / 3.0).cbrt()).abs() < 1e-9);
        // the source's droplet fills 20 % of the box: beyond the sphere-cylinder limit
        assert!(
            c.warnings.len() == 1 && c.warnings[0].contains("4 pi/81"),
            "{:?}",
            c.warnings
        );
        let r = Droplet::parse(DROPLET_REDUCED_TOML, Path::new("r.toml")).unwrap();
        assert_eq!(r.droplet * 4, r.solvent);
        assert!(r.beads() < 10_000);
    }
}
