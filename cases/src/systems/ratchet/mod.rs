//! The vibrated sawtooth ratchet of section 5.2 of the source on the case framework: a bed
//! of a binary mixture (by size, by density, or both) on a base of asymmetric teeth that
//! vibrates vertically; the asymmetry turns the vertical energy input into horizontal
//! transport, at a different speed for each species. The pipeline stages:
//!
//! - [`case`]: the case file's raw and resolved types ([`RATCHET_TOML`] the source's
//!   set-up); `resolve`: the raw file checked field by field into them ([`case::parse`]);
//! - [`build`]: the sawtooth of wall spheres, the walls, the placement;
//! - [`record`]: mean displacement and height of each species at every sample, spatial
//!   distributions, VTK frames;
//! - [`analyse`]: drift velocities with block-averaged errors, the distance of the source's
//!   Fig. 68, `E_s` of eq. 5.3, and the shape of a sweep over the tooth height.

pub mod analyse;
pub mod build;
pub mod case;
pub mod mesh;
pub mod record;
mod resolve;
pub mod sweep;

pub use analyse::RatchetSummary;
pub use case::{RATCHET_TOML, RatchetCase};
pub use record::RatchetRecorder;
pub use sweep::{SweepAnalysis, sweep_analysis};

use crate::framework::{self, CaseError, Control, Ctx, Schedule, Sizes, budget};
use std::path::{Path, PathBuf};

/// Why a ratchet run failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RatchetError {
    /// Set-up failed.
    #[error(transparent)]
    Setup(#[from] build::SetupError),
    /// The analysis failed.
    #[error(transparent)]
    Analysis(#[from] analyse::AnalysisError),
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

/// The vibrated ratchet as a framework system.
#[derive(Debug)]
pub struct Ratchet;

impl framework::System for Ratchet {
    const NAME: &'static str = "ratchet";
    const CHECKPOINT_VERSION: u32 = 1;
    const LAYOUT_FINGERPRINT: u64 = 0xd747b099d6f2402;
    type Engine = dem::System;
    type Case = RatchetCase;
    type Recorder = RatchetRecorder;
    type Summary = RatchetSummary;
    type Error = RatchetError;

    fn parse(text: &str, path: &Path) -> Result<RatchetCase, CaseError> {
        case::parse(text, path)
    }

    fn name(case: &RatchetCase) -> &str {
        &case.name
    }

    fn sizes(case: &RatchetCase) -> Sizes {
        let n = case.particle_count() as f64 + build::base_spheres(case).len() as f64;
        let samples = case.samples();
        let ns = case.species.len() as f64;
        let dists = samples
            .checked_div(case.distribution_every)
            .map_or(0.0, |k| (k + 1) as f64);
        let rec = 12.0 * case.particle_count() as f64
            + samples as f64 * (40.0 + 16.0 * ns)
            + dists * (40.0 + 4.0 * ns * case.bins as f64);
        let steps = samples as f64 * (case.sample_periods * case.steps_per_period()) as f64;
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
        case: &RatchetCase,
        ctx: &Ctx<'_>,
        _earlier: &[RatchetRecorder],
        progress: &mut dyn FnMut(&str),
    ) -> Result<(dem::System, RatchetRecorder), RatchetError> {
        if ctx.realisation == 0 {
            for w in &case.warnings {
                eprintln!("warning: {w}");
            }
        }
        progress("placing");
        let (sys, walls) = build::build(case, ctx.realisation)?;
        let mut rec = RatchetRecorder::new(case, &sys, walls);
        if case.vtk_every > 0 {
            rec.write_vtk(case, &sys, ctx.dir)?;
        }
        Ok((sys, rec))
    }

    fn schedule(case: &RatchetCase, _sys: &dem::System) -> Result<Schedule, RatchetError> {
        let samples = case.samples();
        Ok(Schedule {
            steps_per_sample: case.sample_periods * case.steps_per_period(),
            samples,
            // about every 5 % of a realisation
            checkpoint_every: (samples / 20).max(1),
        })
    }

    fn sample(
        case: &RatchetCase,
        rec: &mut RatchetRecorder,
        sys: &mut dem::System,
        ctx: &Ctx<'_>,
    ) -> Result<Control, RatchetError> {
        rec.sample(case, sys, ctx.dir)?;
        Ok(Control::Continue)
    }

    fn last_sample_time(rec: &RatchetRecorder) -> Option<f64> {
        rec.samples.last().map(|s| s.t)
    }

    fn finish(
        _case: &RatchetCase,
        rec: &mut RatchetRecorder,
        sys: &dem::System,
    ) -> Result<(), RatchetError> {
        rec.steps = sys.step_count();
        Ok(())
    }

    fn save(
        case: &RatchetCase,
        rec: &RatchetRecorder,
        ctx: &Ctx<'_>,
        _finished: bool,
    ) -> Result<(), RatchetError> {
        rec.write(case, ctx.dir)
    }

    fn analyse(
        case: &RatchetCase,
        recs: &[RatchetRecorder],
        dir: &Path,
        _progress: bool,
    ) -> Result<RatchetSummary, RatchetError> {
        let s = analyse::analyse(case, recs)?;
        let p = dir.join("drift.csv");
        crate::fsutil::write_atomic(&p, analyse::drift_csv(&s).as_bytes())
            .map_err(|source| RatchetError::Write { path: p, source })?;
        Ok(s)
    }

    fn summary_text(s: &RatchetSummary) -> String {
        analyse::summary_text(s)
    }

    fn layout_sample() -> RatchetRecorder {
        record::layout_sample()
    }

    /// The shape of the sweep in the terms of the source's Figs. 68-69 (minimum, switches
    /// of direction, opposite directions, largest difference) over the points with a
    /// numeric value: `ratchet_sweep.csv` and `ratchet_sweep.json` in the sweep folder.
    fn sweep_analysis(
        points: &[framework::SweepPoint<'_, Self>],
        dir: &Path,
        _progress: bool,
    ) -> Result<Option<String>, RatchetError> {
        let Some(key) = points.first().map(|p| p.key) else {
            return Ok(None);
        };
        let numeric: Vec<(f64, &RatchetSummary)> = points
            .iter()
            .filter_map(|p| p.value.map(|v| (v, p.summary)))
            .collect();
        let Some(a) = sweep_analysis(&numeric) else {
            return Ok(None);
        };
        let write = |name: &str, bytes: &[u8]| {
            let p = dir.join(name);
            crate::fsutil::write_atomic(&p, bytes)
                .map_err(|source| RatchetError::Write { path: p, source })
        };
        write("ratchet_sweep.csv", sweep::sweep_csv(&a, key).as_bytes())?;
        write(
            "ratchet_sweep.json",
            serde_json::to_string_pretty(&a)
                .expect("the sweep analysis serialises")
                .as_bytes(),
        )?;
        Ok(Some(sweep::sweep_text(&a, key)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use framework::System as _;

    #[test]
    fn checkpoint_layout_has_its_version() {
        assert_eq!(
            framework::layout_fingerprint::<Ratchet>(),
            Ratchet::LAYOUT_FINGERPRINT,
            "the ratchet's checkpoint layout changed: raise CHECKPOINT_VERSION and record the \
             new fingerprint"
        );
    }

    #[test]
    fn embedded_case_is_the_source_set_up() {
        let c = Ratchet::parse(RATCHET_TOML, Path::new("ratchet.toml")).unwrap();
        assert_eq!(c.teeth, 20);
        assert!((c.length / c.d - 60.0).abs() < 1e-9);
        assert!((c.width / c.d - 5.0).abs() < 1e-9);
        assert!((c.height / c.d - 100.0).abs() < 1e-9);
        // Gamma = 2.61 at 12 Hz: A = 2 d
        assert!(
            (c.amplitude / c.d - 2.0).abs() < 0.01,
            "{}",
            c.amplitude / c.d
        );
        // 50:50 v/v of 2:1, N_h = 10 = sum n_i d_i^2 / (L W): 1000 large, 8000 small
        assert_eq!((c.species[0].count, c.species[1].count), (1000, 8000));
        assert!(c.warnings.is_empty());
        assert!(
            c.dt() <= c.dt_limit() && c.steps_per_period() as f64 * c.dt() - c.period() < 1e-15
        );
    }

    #[test]
    fn bad_input_names_the_field() {
        let p = Path::new("r.toml");
        let err = |from: &str, to: &str| {
            let t = RATCHET_TOML.replace(from, to);
            assert_ne!(t, RATCHET_TOML, "{from}");
            Ratchet::parse(&t, p).unwrap_err().to_string()
        };
        let e = err("tooth_height = 0.78", "tooth_height = 120.0");
        assert!(
            e.contains("base.tooth_height") && e.contains("r.toml:"),
            "{e}"
        );
        let e = err("asymmetry = 0.9", "asymmetry = 1.0");
        assert!(e.contains("base.asymmetry") && e.contains("(0, 1)"), "{e}");
        let e = err("asymmetry = 0.9", "asymmetry = 0.0");
        assert!(e.contains("base.asymmetry"), "{e}");
        let e = err("tooth_height = 0.78", "tooth_height = 90.0");
        assert!(e.contains("box.height"), "{e}");
        let e = err("ends = \"periodic\"", "ends = \"open\"");
        assert!(e.contains("box.ends"), "{e}");
        let t = RATCHET_TOML.replace("gamma = 2.61", "gamma = 0.8");
        let c = Ratchet::parse(&t, p).unwrap();
        assert!(
            c.warnings.len() == 1 && c.warnings[0].contains("vibration.gamma"),
            "{:?}",
            c.warnings
        );
    }

    #[test]
    fn material_errors_point_at_the_field_as_in_the_chute() {
        // the ratchet reads `[materials.NAME]` through the same resolution as the chutes:
        // the error names the field and its line, with the allowed range
        let text = RATCHET_TOML.replace(
            "friction = 0.5\nrestitution",
            "friction = 12.0\nrestitution",
        );
        let e = Ratchet::parse(&text, Path::new("r.toml"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("r.toml:17"), "{e}");
        assert!(
            e.contains("materials.soft.friction") && e.contains("[0, 10]"),
            "{e}"
        );
        // and the seed's damping of the `elastic` model can be set (>= 0 Pa s)
        let text = RATCHET_TOML.replace("restitution = 0.7", "restitution = 0.7\ndamping = 20.0");
        let c = Ratchet::parse(&text, Path::new("r.toml")).unwrap();
        assert_eq!(c.materials[0].damping, 20.0);
        let text = RATCHET_TOML.replace("restitution = 0.7", "restitution = 0.7\ndamping = -1.0");
        let e = Ratchet::parse(&text, Path::new("r.toml"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("r.toml:19") && e.contains("materials.soft.damping"),
            "{e}"
        );
    }

    #[test]
    fn density_mixture_is_light_minus_heavy() {
        let text = RATCHET_TOML
            .replace("diameter = 1.125e-3", "diameter = 2.25e-3")
            .replace(
                "name = \"small\"\ndiameter = 2.25e-3\nmaterial = \"soft\"",
                "name = \"heavy\"\ndiameter = 2.25e-3\nmaterial = \"heavy\"",
            )
            .replace(
                "[contact]",
                "[materials.heavy]\nyoungs_modulus = 1.0e6\npoisson_ratio = 0.3\n\
                 density = 5000.0\nrestitution = 0.7\n\n[contact]",
            );
        let c = Ratchet::parse(&text, Path::new("r.toml")).unwrap();
        assert_eq!(c.density(1), 5000.0);
        // equal volumes of equal spheres: equal counts
        assert_eq!(c.species[0].count, c.species[1].count);
        assert_eq!(analyse::order(&c), (0, 1, "light - heavy".to_string()));
        let s = Ratchet::parse(RATCHET_TOML, Path::new("r.toml")).unwrap();
        assert_eq!(analyse::order(&s), (1, 0, "small - big".to_string()));
    }
}
