//! The finite chute of sections 4.3-4.4 of the source on the case framework: a hopper of
//! wall spheres whose gate opens at a given time, a chute of length L and angle theta with a
//! rough base of wall spheres, and a tray of bins below the chute exit. Spheres that settle
//! in a bin are counted (per bin and species) and removed from the engine
//! ([`dem::System::remove_particles`]), so the run does not pay for them; it ends when no
//! flowing sphere is left or at the time limit.
//!
//! - [`case`]: the case file and its validation; [`build`]: the engine set-up;
//! - [`record`]: the recorder of a realisation; [`analyse`]: deposit, profile, X_c, K-S,
//!   eq. 4.9; [`sweep`]: the chute-length sweep and the DEM L_crit rule; [`tune`]: one
//!   number of the case (the yield stress) tuned to a measured deposit over a sweep.

pub mod analyse;
pub mod build;
pub mod case;
pub mod compare;
pub mod periodic_fit;
pub mod record;
pub mod sweep;
pub mod tune;
pub mod width;

pub use analyse::Summary;
pub use case::{FINITE_CHUTE_TOML, FiniteChuteCase, parse_case};
pub use record::Recorder;

use crate::framework::{self, CaseError, Control, Ctx, Schedule, Sizes, SweepPoint, budget};
use std::path::Path;

/// The case file's `system` value.
pub const NAME: &str = "finite_chute";

/// Why a finite-chute run failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FiniteChuteError {
    /// Set-up failed.
    #[error(transparent)]
    Setup(#[from] build::SetupError),
    /// The engine failed.
    #[error("DEM engine: {0}")]
    Dem(#[from] dem::DemError),
    /// VTK output failed.
    #[error("VTK output: {0}")]
    Vtk(#[from] dem::io::vtk::VtkError),
    /// The analysis failed.
    #[error(transparent)]
    Analysis(#[from] analyse::AnalysisError),
}

/// The finite chute as a framework system.
#[derive(Debug)]
pub struct FiniteChute;

fn steps_per_sample(case: &FiniteChuteCase, dt: f64) -> u64 {
    ((case.sample_interval / dt).round() as u64).max(1)
}

fn samples(case: &FiniteChuteCase, dt: f64) -> u64 {
    let per = steps_per_sample(case, dt) as f64 * dt;
    (case.time_limit / per).ceil() as u64
}

/// Samples between VTK frames (0: none).
fn vtk_every(case: &FiniteChuteCase, dt: f64) -> u64 {
    if case.vtk_interval <= 0.0 {
        return 0;
    }
    let per = steps_per_sample(case, dt) as f64 * dt;
    ((case.vtk_interval / per).round() as u64).max(1)
}

impl framework::System for FiniteChute {
    const NAME: &'static str = NAME;
    const CHECKPOINT_VERSION: u32 = 1;
    const LAYOUT_FINGERPRINT: u64 = 0x069c_e793_06d2_64f2;
    type Engine = dem::System;
    type Case = FiniteChuteCase;
    type Recorder = Recorder;
    type Summary = Summary;
    type Error = FiniteChuteError;

    fn parse(text: &str, path: &Path) -> Result<FiniteChuteCase, CaseError> {
        parse_case(text, path)
    }

    fn name(case: &FiniteChuteCase) -> &str {
        &case.name
    }

    fn sizes(case: &FiniteChuteCase) -> Sizes {
        let n = (case.flowing_count() + build::wall_count(case)) as f64;
        let dt = case.expected_dt();
        let samples = samples(case, dt);
        // kept per sample: one mid-chute slice (50 bins x 12 B) and a centroid row
        let one = n * budget::BYTES_PER_SPHERE + samples as f64 * 700.0;
        let steps = samples as f64 * steps_per_sample(case, dt) as f64;
        Sizes {
            realisations: case.replicas as u64,
            particles: n as u64,
            samples,
            bytes: one + (case.replicas as f64 - 1.0) * samples as f64 * 700.0,
            // an upper bound: settled spheres leave the integration
            particle_steps: n * steps * case.replicas as f64,
            concurrent: 1,
        }
    }

    fn build(
        case: &FiniteChuteCase,
        ctx: &Ctx<'_>,
        _earlier: &[Recorder],
        progress: &mut dyn FnMut(&str),
    ) -> Result<(dem::System, Recorder), FiniteChuteError> {
        progress("placing the charge in the hopper");
        let (sys, geo) = build::build(case, ctx.realisation)?;
        let mut rec = Recorder::new(case, geo);
        if vtk_every(case, sys.dt()) > 0 {
            rec.write_vtk(&sys, ctx.dir)?;
        }
        Ok((sys, rec))
    }

    fn schedule(case: &FiniteChuteCase, sys: &dem::System) -> Result<Schedule, FiniteChuteError> {
        let samples = samples(case, sys.dt());
        Ok(Schedule {
            steps_per_sample: steps_per_sample(case, sys.dt()),
            samples,
            checkpoint_every: (samples / 10).max(1),
        })
    }

    fn sample(
        case: &FiniteChuteCase,
        rec: &mut Recorder,
        sys: &mut dem::System,
        ctx: &Ctx<'_>,
    ) -> Result<Control, FiniteChuteError> {
        let done = rec.sample(case, sys)?;
        let every = vtk_every(case, sys.dt());
        if every > 0 && (sys.step_count() / steps_per_sample(case, sys.dt())).is_multiple_of(every)
        {
            rec.write_vtk(sys, ctx.dir)?;
        }
        Ok(if done {
            Control::Done
        } else {
            Control::Continue
        })
    }

    fn last_sample_time(rec: &Recorder) -> Option<f64> {
        rec.last_t
    }

    fn finish(
        case: &FiniteChuteCase,
        rec: &mut Recorder,
        sys: &dem::System,
    ) -> Result<(), FiniteChuteError> {
        rec.finish(case, sys);
        Ok(())
    }

    fn save(
        case: &FiniteChuteCase,
        rec: &Recorder,
        ctx: &Ctx<'_>,
        finished: bool,
    ) -> Result<(), FiniteChuteError> {
        if finished && !rec.vtk.is_empty() {
            let pvd = dem::io::vtk::pvd_string(
                &rec.vtk
                    .iter()
                    .map(|(t, f)| (*t, format!("vtk/{f}")))
                    .collect::<Vec<_>>(),
            );
            let path = ctx.dir.join("particles.pvd");
            crate::fsutil::write_atomic(&path, pvd.as_bytes())
                .map_err(|source| analyse::AnalysisError::Write { path, source })?;
        }
        let _ = case;
        Ok(())
    }

    fn analyse(
        case: &FiniteChuteCase,
        recs: &[Recorder],
        dir: &Path,
        _progress: bool,
    ) -> Result<Summary, FiniteChuteError> {
        Ok(analyse::analyse(case, recs, dir)?)
    }

    fn summary_text(summary: &Summary) -> String {
        analyse::summary_text(summary)
    }

    fn sweep_analysis(
        points: &[SweepPoint<'_, Self>],
        dir: &Path,
        _progress: bool,
    ) -> Result<Option<String>, FiniteChuteError> {
        // any other numeric key with a measured deposit: tune it to the measurement
        if let Some(first) = points.first()
            && first.key != "chute.length"
        {
            let Some(path) = &first.case.measured else {
                return Ok(None);
            };
            let Some(pts) = points
                .iter()
                .map(|p| p.value.map(|v| (v, p.summary)))
                .collect::<Option<Vec<_>>>()
            else {
                return Ok(None);
            };
            let measured = compare::read_measured(first.case, path)?;
            let names: Vec<String> = first.case.species.iter().map(|s| s.name.clone()).collect();
            let Some(r) = tune::tune(first.key, &pts, &measured, &names) else {
                return Ok(None);
            };
            let path = dir.join("tune.json");
            let json = serde_json::to_string_pretty(&r).expect("a tuning result serialises");
            crate::fsutil::write_atomic(&path, json.as_bytes())
                .map_err(|source| analyse::AnalysisError::Write { path, source })?;
            return Ok(Some(tune::tune_text(&r)));
        }
        // the L_crit rule reads peak heights against the chute length
        let pts: Vec<(f64, &Summary)> = points
            .iter()
            .filter(|p| p.key == "chute.length")
            .map(|p| (p.case.length, p.summary))
            .collect();
        let Some(r) = sweep::analyse_lengths(&pts) else {
            return Ok(None);
        };
        let path = dir.join("length_sweep.json");
        let json = serde_json::to_string_pretty(&r).expect("a sweep result serialises");
        crate::fsutil::write_atomic(&path, json.as_bytes())
            .map_err(|source| analyse::AnalysisError::Write { path, source })?;
        Ok(Some(sweep::sweep_text(&r)))
    }

    fn layout_sample() -> Recorder {
        Recorder {
            geo: build::Geometry {
                gate: vec![7],
                flowing: 1,
                walls: 1,
                x_range: [0.0, 1.0],
            },
            t_open: Some(0.1),
            counts: vec![vec![1]],
            off_tray: vec![1],
            landed_x: vec![vec![0.5]],
            slices: vec![record::SliceSample {
                t: 0.2,
                n: vec![1],
                u: vec![0.3],
            }],
            centroids: vec![[0.2, 0.1, 0.05, 0.3]],
            on_chute: Some([0.1, 0.4]),
            left: vec![[0, 1, 0]],
            last_t: Some(0.5),
            vtk: vec![(0.0, "particles_000000.vtp".into())],
            steps: 10,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn checkpoint_layout_has_its_version() {
        assert_eq!(
            framework::layout_fingerprint::<FiniteChute>(),
            <FiniteChute as framework::System>::LAYOUT_FINGERPRINT,
            "the finite chute's checkpoint layout changed: raise CHECKPOINT_VERSION and record \
             the new fingerprint"
        );
    }

    #[test]
    fn embedded_case_resolves() {
        let c = parse_case(FINITE_CHUTE_TOML, Path::new("finite_chute.toml")).unwrap();
        assert_eq!(c.flowing_count(), 4641 + 1455 + 119);
        assert_eq!((c.bins, c.tray_width), (20, 1.2));
        assert_eq!(c.large_small(), (2, 0));
    }
}
