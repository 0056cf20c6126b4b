//! The peg separator's DEM case (seed section 5.1.2.2) on the case framework: single
//! particles rolling down an incline through a lattice of pegs, one independent DEM system
//! per trial (a realisation of the framework; trials run in parallel). The pipeline stages:
//!
//! - [`case`]: the case file ([`case::parse_pegs`], [`PEGS_TOML`]);
//! - [`build`]: the device in the DEM engine ([`DemPegCase`]);
//! - [`record`]: one trial followed step by step ([`record::TrialRecorder`], [`DemTrial`]);
//! - [`analyse`]: statistics and the walk against the DEM ([`DemSummary`],
//!   [`analyse::PegsReport`]).
//!
//! `segflow pegs dem` runs the same stages from command-line flags, without an output
//! folder.

pub mod analyse;
pub mod build;
pub mod case;
pub mod record;

pub use analyse::{DemSummary, PegsReport};
pub use build::{DemPegCase, DemPegConfig};
pub use case::{PEGS_TOML, PegsRun, parse_pegs};
pub use record::{DemTrial, TrialRecorder};

use crate::framework::{self, CaseError, Control, Ctx, Schedule, Sizes, budget};
use crate::pegs::PegsError;
use std::path::Path;

/// The peg separator as a framework system.
#[derive(Debug)]
pub struct PegSeparator;

impl framework::System for PegSeparator {
    const NAME: &'static str = "pegs";
    const CHECKPOINT_VERSION: u32 = 1;
    const LAYOUT_FINGERPRINT: u64 = 0xbcd4d3b76a486c8e;
    const PARALLEL: bool = true;
    type Engine = dem::System;
    type Case = PegsRun;
    type Recorder = TrialRecorder;
    type Summary = PegsReport;
    type Error = PegsError;

    fn parse(text: &str, path: &Path) -> Result<PegsRun, CaseError> {
        parse_pegs(text, path)
    }

    fn name(case: &PegsRun) -> &str {
        &case.name
    }

    fn sizes(run: &PegsRun) -> Sizes {
        let c = &run.case;
        let cfg = &c.config;
        let (rp, rg) = (c.lattice.particle_radius, c.lattice.peg_radius);
        let dz = cfg.peg_sphere_spacing * rg;
        let per_column = ((cfg.lid_factor * 2.0 * rp - rp) / dz).ceil() + (rp / dz).floor() + 1.0;
        let walls = 2.0 * c.periods_along as f64 * c.columns_used as f64 * per_column;
        let particles = walls + 1.0;
        let samples = max_steps(c);
        let threads = rayon::current_num_threads().max(1) as f64;
        Sizes {
            realisations: run.trials as u64,
            particles: particles as u64,
            samples,
            bytes: threads * particles * budget::BYTES_PER_SPHERE + run.trials as f64 * 200.0,
            particle_steps: run.trials as f64 * particles * samples as f64,
            concurrent: threads as u64,
        }
    }

    fn build(
        run: &PegsRun,
        ctx: &Ctx<'_>,
        _earlier: &[TrialRecorder],
        _progress: &mut dyn FnMut(&str),
    ) -> Result<(dem::System, TrialRecorder), PegsError> {
        let y0 = record::release_y(&run.case, ctx.realisation, run.seed);
        let (sys, id, first_row) = run.case.build(y0, ctx.realisation)?;
        let rec = TrialRecorder::new(&run.case, &sys, id, first_row);
        Ok((sys, rec))
    }

    fn schedule(run: &PegsRun, _sys: &dem::System) -> Result<Schedule, PegsError> {
        Ok(Schedule {
            steps_per_sample: 1,
            samples: max_steps(&run.case),
            checkpoint_every: 0,
        })
    }

    fn sample(
        run: &PegsRun,
        rec: &mut TrialRecorder,
        sys: &mut dem::System,
        _ctx: &Ctx<'_>,
    ) -> Result<Control, PegsError> {
        Ok(if rec.step(&run.case, sys) {
            Control::Done
        } else {
            Control::Continue
        })
    }

    fn analyse(
        run: &PegsRun,
        recs: &[TrialRecorder],
        _dir: &Path,
        _progress: bool,
    ) -> Result<PegsReport, PegsError> {
        let trials = recs
            .iter()
            .map(|r| {
                r.result.ok_or(PegsError::Empty {
                    what: "DEM trial without a result",
                })
            })
            .collect::<Result<Vec<_>, _>>()?;
        analyse::report(&run.case, trials, run.seed, run.bin_width, run.walk_trials)
    }

    fn summary_text(r: &PegsReport) -> String {
        analyse::report_text(r)
    }

    fn layout_sample() -> TrialRecorder {
        TrialRecorder {
            id: 1,
            first_row: 0.5,
            start: [0.5; 3],
            x_prev: 0.5,
            t_prev: 0.5,
            in_contact: true,
            collisions: 1,
            max_height: 0.5,
            t_max: 0.5,
            result: Some(DemTrial {
                exit_time: Some(0.5),
                collisions: 1,
                lateral_displacement: 0.5,
                max_height: 0.5,
            }),
        }
    }
}

/// Steps after which a trial is over for certain: the time limit, plus two.
fn max_steps(c: &DemPegCase) -> u64 {
    (c.config.max_scaled_time * c.unhindered_time() / c.dt).ceil() as u64 + 2
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn checkpoint_layout_has_its_version() {
        assert_eq!(
            framework::layout_fingerprint::<PegSeparator>(),
            <PegSeparator as framework::System>::LAYOUT_FINGERPRINT,
            "the peg trials' checkpoint layout changed: raise CHECKPOINT_VERSION and record \
             the new fingerprint"
        );
    }
}
